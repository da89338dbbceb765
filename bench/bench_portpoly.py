"""The port-polynomial path against the Lyapunov path of the design loop, same run, medians.

1. PSO 40 × 200 (8 040 designs) on the study problem (six ``.param`` of the ISD network,
   rms.seat with sws ≤ passive), the whole ``pso()`` call, each path; the optima compared.
2. The 50 × 50 k1 × b0 map of head RMS: one ``DesignSpace.metrics()`` call, each path.
3. 8 040 random designs of the study box in one call: time, the share the polynomials
   accept, and the largest relative difference from the Lyapunov path.
Targets (issue 20): PSO ≤ 0.5 s, map ≤ 0.1 s.
Run:  python bench/bench_portpoly.py
"""
from __future__ import annotations

import statistics
import time

import numpy as np
from _common import environment, median_time

from isd.design.optimize import Constraint, Objective, Problem, Settings, pso
from isd.design.space import DesignSpace, Variable
from isd.ride.road import Road
from isd.seat.models import base_filter, load

VARIABLES = [Variable("c11", 10, 2e4), Variable("c22", 1, 2e4), Variable("c33", 0.1, 2e4),
             Variable("k11", 100, 1e6), Variable("b1", 1, 2000), Variable("b0", 0, 200, "linear")]


def main() -> int:
    print(environment())
    base = base_filter(Road.iso("C", 36.0))
    net = load("seat_isd_network")
    names = [v.name for v in VARIABLES]
    passive = DesignSpace(load("seat_passive"), base).metrics({}, ["seat", "base"]).row(0)
    objective = Objective((("rms.seat", 1.0),), (Constraint("sws", 1.0),))
    nominal = {p.name: p.value for p in net.params}
    paper = {n: nominal[n] for n in names}
    settings = Settings(40, 200)
    n_designs = settings.particles * (settings.iterations + 1)

    # 1. PSO --------------------------------------------------------------------------
    results = {}
    for label, poly, runs in (("polynomial", True, 7), ("lyapunov", False, 3)):
        space = DesignSpace(net, base, names, polynomial=poly)
        prob = Problem(space, VARIABLES, objective, passive)
        times, optima = [], []
        for seed in range(runs):
            t0 = time.perf_counter()
            r = pso(prob, np.random.default_rng(seed), settings, progress=False, init=[paper])
            times.append(time.perf_counter() - t0)
            optima.append(r)
        results[label] = (statistics.median(times), optima)
        print(f"1. PSO {settings.particles} x {settings.iterations} ({n_designs} designs), "
              f"{label}: median {statistics.median(times):.3f} s of {runs} "
              f"(min {min(times):.3f}, max {max(times):.3f})")
    tp, tl = results["polynomial"][0], results["lyapunov"][0]
    print(f"   ratio polynomial/lyapunov {tp / tl:.3f}; target <= 0.5 s: "
          f"{'met' if tp <= 0.5 else 'not met'}")
    diffs = [abs(a.objective - b.objective) / abs(b.objective)
             for a, b in zip(results["polynomial"][1], results["lyapunov"][1])]
    same = all(a.design == b.design for a, b in zip(results["polynomial"][1],
                                                    results["lyapunov"][1]))
    print(f"   same seeds: largest relative difference of the optimum's J {max(diffs):.1e}; "
          f"identical designs: {same}")

    # 2. k1 x b0 map ------------------------------------------------------------------
    K1, B0 = np.meshgrid(np.linspace(5e3, 25e3, 50), np.linspace(0.0, 120.0, 50), indexing="ij")
    grid = {"k1": K1.ravel(), "b0": B0.ravel()}
    maps = {}
    for label, poly in (("polynomial", True), ("lyapunov", False)):
        space = DesignSpace(net, base, ["k1", "b0"], polynomial=poly)
        maps[label] = (median_time(lambda: space.metrics(grid), repeat=7), space.metrics(grid))
        print(f"2. k1 x b0 map 50 x 50, one metrics() call, {label}: median "
              f"{maps[label][0] * 1e3:.1f} ms of 7")
    tp, tl = maps["polynomial"][0], maps["lyapunov"][0]
    a, b = maps["polynomial"][1], maps["lyapunov"][1]
    rel = max(float(np.nanmax(np.abs(a[k] - b[k]) / np.abs(b[k]))) for k in b.values)
    print(f"   ratio {tp / tl:.3f}; target <= 0.1 s: {'met' if tp <= 0.1 else 'not met'}; "
          f"largest relative difference {rel:.1e}")

    # 3. many random designs ----------------------------------------------------------
    rng = np.random.default_rng(3)
    X = rng.uniform(size=(n_designs, len(VARIABLES)))
    designs = {v.name: v.decode(X[:, i]) for i, v in enumerate(VARIABLES)}
    poly = DesignSpace(net, base, names)
    lyap = DesignSpace(net, base, names, polynomial=False)
    port = poly.port_polynomials()
    t_poly = median_time(lambda: poly.variances(designs), repeat=5)
    t_lyap = median_time(lambda: lyap.variances(designs), repeat=1)
    _, ok = port.variances(poly._port_values(port, designs), n_designs)
    a, b = poly.variances(designs), lyap.variances(designs)
    print(f"3. {n_designs} random designs in one call: polynomial {t_poly * 1e3:.1f} ms, "
          f"lyapunov {t_lyap * 1e3:.1f} ms (ratio {t_poly / t_lyap:.3f}); accepted by the "
          f"polynomials {ok.mean() * 100:.2f} %; largest relative difference "
          f"{np.nanmax(np.abs(a - b) / b):.1e}; fixed part check {port.check:.1e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
