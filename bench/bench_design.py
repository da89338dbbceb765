"""Benchmarks of the batched design loop (isd.design.space / isd.optimize), medians, same run.

1. PSO 40 × 200 (8 040 designs) on the study problem (six ``.param`` of the ISD
   network, rms.seat with sws ≤ passive), the whole ``pso()`` call.
2. The 50 × 50 k1 × b0 map of head RMS: one ``DesignSpace.metrics()`` call.
3. The one-design path (re-parse + ``netlist_metrics``) on a sample of designs,
   as the baseline of the batched cost per design.
4. The largest relative difference batched vs one-design on those designs.
5. ``Problem.value_and_gradient`` (adjoint) vs a central finite-difference
   gradient (Richardson-extrapolated), and ``polish()`` from the PSO optimum.
6. Where the time of one PSO iteration batch (40 designs) goes (cProfile).
Run:  python bench/bench_design.py
"""
from __future__ import annotations

import cProfile
import pstats
import statistics
import time

import numpy as np
from _common import ROOT, environment, median_time

from circuits.parametric import Parametric
from isd.design.optimize import Constraint, Objective, Problem, Settings, pso
from isd.design.polish import polish
from isd.design.space import DesignSpace, Variable
from isd.ride.road import Road
from isd.seat.models import base_filter, load, netlist_metrics

VARIABLES = [Variable("c11", 10, 2e4), Variable("c22", 1, 2e4), Variable("c33", 0.1, 2e4),
             Variable("k11", 100, 1e6), Variable("b1", 1, 2000), Variable("b0", 0, 200, "linear")]


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def one_design(par: Parametric, base, designs: list[dict]) -> tuple[float, float, list[dict]]:
    """Median seconds per design of re-parse + netlist_metrics, of the re-parse alone,
    and the metrics."""
    times, parse, rows = [], [], []
    for d in designs:
        t, m = timed(lambda: netlist_metrics(par.netlist_at(d), base))
        times.append(t)
        parse.append(timed(lambda: par.netlist_at(d))[0])
        rows.append(m)
    return statistics.median(times), statistics.median(parse), rows


def max_rel_diff(batched, rows: list[dict]) -> float:
    worst = 0.0
    for k, ref in enumerate(rows):
        for name, v in ref.items():
            worst = max(worst, abs(float(batched[name][k]) - v) / abs(v))
    return worst


def fd_gradient(prob: Problem, x: np.ndarray, h: float) -> np.ndarray:
    """Central differences at steps h and h/2, Richardson-extrapolated (O(h⁴))."""
    d = len(x)

    def central(step):
        X = np.repeat(x[None, :], 2 * d, axis=0)
        for i in range(d):
            X[2 * i, i] += step
            X[2 * i + 1, i] -= step
        J = prob.cost(X)
        return (J[0::2] - J[1::2]) / (2 * step)

    return (4 * central(h / 2) - central(h)) / 3


def main() -> int:
    print(environment())
    base = base_filter(Road.iso("C", 36.0))
    net = load("seat_isd_network")
    space = DesignSpace(net, base, [v.name for v in VARIABLES])
    passive = DesignSpace(load("seat_passive"), base).metrics({}, ["seat", "base"]).row(0)
    prob = Problem(space, VARIABLES, Objective((("rms.seat", 1.0),), (Constraint("sws", 1.0),)),
                   passive)
    nominal = {p.name: p.value for p in net.params}
    paper = {n: nominal[n] for n in prob.names}

    # 1. PSO ----------------------------------------------------------------
    settings = Settings(40, 200)
    n_designs = settings.particles * (settings.iterations + 1)
    runs = []
    for seed in range(5):
        t, r = timed(lambda: pso(prob, np.random.default_rng(seed), settings, progress=False,
                                 init=[paper]))
        runs.append(t)
    t_pso = statistics.median(runs)
    print(f"\n1. PSO {settings.particles} x {settings.iterations} ({n_designs} designs), whole pso():"
          f" median {t_pso:.3f} s of {len(runs)} (min {min(runs):.3f}, max {max(runs):.3f});"
          f" {n_designs / t_pso:.0f} designs/s; {t_pso / n_designs * 1e6:.0f} us/design")
    print(f"   target <= 0.5 s: {'met' if t_pso <= 0.5 else 'not met'}")
    print(f"   last run: J = {r.objective:.6f}, feasible {r.feasible}, seat RMS "
          f"-{100 * (1 - r.metrics['rms.seat'] / passive['rms.seat']):.2f} % vs passive, "
          f"sws/passive = {r.metrics['sws'] / passive['sws']:.6f}")

    # 2. k1 x b0 map --------------------------------------------------------
    mspace = DesignSpace(net, base, ["k1", "b0"])
    K1, B0 = np.meshgrid(np.linspace(5e3, 25e3, 50), np.linspace(0.0, 120.0, 50), indexing="ij")
    grid = {"k1": K1.ravel(), "b0": B0.ravel()}
    t_map = median_time(lambda: mspace.metrics(grid), repeat=7)
    m_map = mspace.metrics(grid)
    head = m_map["rms.head"].reshape(K1.shape)
    per_batched = t_map / K1.size
    print(f"\n2. k1 x b0 map 50 x 50 ({K1.size} designs, b0 = 0 column included), one metrics():"
          f" median {t_map:.3f} s of 7; {per_batched * 1e6:.0f} us/design")
    print(f"   target <= 0.2 s: {'met' if t_map <= 0.2 else 'not met'};"
          f" head RMS {np.nanmin(head):.4f}..{np.nanmax(head):.4f} m/s2,"
          f" {int(m_map.valid.sum())}/{K1.size} valid")

    # 3./4. one-design path on samples of both spaces -------------------------
    rng = np.random.default_rng(11)
    pick = rng.choice(K1.size, 20, replace=False)
    pick[0] = 0  # k1 = 5 kN/m, b0 = 0: the second structure
    map_designs = [{"k1": float(grid["k1"][k]), "b0": float(grid["b0"][k])} for k in pick]
    t_one, p_one, rows = one_design(Parametric(net, ["k1", "b0"]), base, map_designs)
    diff_map = max_rel_diff({n: v[pick] for n, v in m_map.values.items()}, rows)
    X = rng.uniform(size=(20, len(VARIABLES)))
    pso_designs = [{n: float(v[k]) for n, v in prob.decode(X).items()} for k in range(len(X))]
    t_one_pso, p_one_pso, rows_pso = one_design(Parametric(net, list(prob.names)), base, pso_designs)
    m_pso = space.metrics(prob.decode(X))
    diff_pso = max_rel_diff(m_pso.values, rows_pso)
    d40 = prob.decode(rng.uniform(size=(40, len(VARIABLES))))
    t_b40 = median_time(lambda: space.metrics(d40), repeat=21)
    print("\n3. one-design path (re-parse + netlist_metrics), median per design of 20:")
    print(f"   map designs:   {t_one * 1e3:.2f} ms/design (baseline; re-parse {p_one * 1e3:.2f});"
          f" batched 2500 {per_batched * 1e6:.0f} us/design -> ratio batched/one-design"
          f" {per_batched / t_one:.4f} ({t_one / per_batched:.0f}x faster)")
    print(f"   PSO designs:   {t_one_pso * 1e3:.2f} ms/design (baseline; re-parse"
          f" {p_one_pso * 1e3:.2f}); batched 40 (one PSO iteration) {t_b40 / 40 * 1e6:.0f} us/design"
          f" -> ratio {t_b40 / 40 / t_one_pso:.4f} ({t_one_pso * 40 / t_b40:.0f}x faster)")
    print(f"\n4. max relative difference batched vs one-design, all metrics: map sample "
          f"{diff_map:.2e}, PSO sample {diff_pso:.2e}  (<= 1e-9: "
          f"{'yes' if max(diff_map, diff_pso) <= 1e-9 else 'NO'})")

    # 5. gradient and polish ------------------------------------------------
    x = prob.encode(r.design)
    t_adj = median_time(lambda: prob.value_and_gradient(x), repeat=7)
    J, g = prob.value_and_gradient(x)
    print(f"\n5. gradient of J at the PSO optimum (d = {len(x)}, unit cube):")
    print(f"   adjoint value_and_gradient: median {t_adj * 1e3:.2f} ms/call")
    t_fd1 = median_time(lambda: [prob.cost(xi[None]) for xi in
                                 np.repeat(x[None, :], 2 * len(x), axis=0)], repeat=7)
    t_fdb = median_time(lambda: prob.cost(np.repeat(x[None, :], 2 * len(x), axis=0)), repeat=7)
    print(f"   central FD, 2d = {2 * len(x)} cost evaluations: {t_fd1 * 1e3:.2f} ms one at a time,"
          f" {t_fdb * 1e3:.2f} ms as one batch -> adjoint/FD {t_adj / t_fd1:.2f} (sequential),"
          f" {t_adj / t_fdb:.2f} (batched)")
    # FD is only meaningful where J is smooth: the PSO optimum sits on the sws
    # constraint's kink, so check there the penalty-free objective (the same J on
    # the feasible side), and the study objective at the (infeasible) paper design.
    smooth = Problem(space, VARIABLES, Objective((("rms.seat", 1.0),)), passive)
    checks = (("penalty-free J at the PSO optimum", smooth, x),
              ("study J at the paper design (sws "
               f"{float(space.metrics(paper)['sws'][0]) / passive['sws']:.3f} x passive)",
               prob, prob.encode(paper)))
    for label, pr, xc in checks:
        gc = pr.value_and_gradient(xc)[1]
        diffs = []
        for h in (1e-3, 1e-4, 1e-5):
            fd = fd_gradient(pr, xc, h)
            diffs.append(f"{h:.0e}: {(np.abs(gc - fd) / np.abs(gc)).max():.1e}")
        print(f"   {label}: max rel diff per component vs Richardson FD, step " + ", ".join(diffs))
    kink = fd_gradient(prob, x, 1e-4)
    print(f"   (study J at the PSO optimum, sws = {r.metrics['sws'] / passive['sws']:.6f} x passive:"
          f" FD across the kink differs by {(np.abs(g - kink) / np.abs(g)).max():.1e}, as expected)")
    times, pol = [], None
    for _ in range(5):
        t, pol = timed(lambda: polish(prob, r))
        times.append(t)
    info = pol.polish
    print(f"   polish() from the PSO optimum: median {statistics.median(times):.3f} s of 5;"
          f" J {r.objective:.9f} -> {pol.objective:.9f} (-{info['improvement']:.2e}),"
          f" {info['iterations']} iterations, {info['evaluations']} evaluations,"
          f" feasible {pol.feasible}; {info['message']}")

    # 6. profile of PSO iteration batches -------------------------------------
    Xs = []  # the cost() batches of one PSO run, replayed under the profiler
    prob.cost = lambda X: (Xs.append(np.array(X)), Problem.cost(prob, X))[1]
    pso(prob, np.random.default_rng(0), settings, progress=False, init=[paper])
    del prob.cost
    prof = cProfile.Profile()
    prof.enable()
    for Xb in Xs:
        prob.cost(Xb)
    prof.disable()
    st = pstats.Stats(prof)
    total = st.total_tt
    print(f"\n6. profile of prob.cost() on 40 designs (the {len(Xs)} batches of one PSO run): "
          f"{total / len(Xs) * 1e3:.2f} ms/batch under cProfile; top 8 by tottime:")
    rows = sorted(st.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:8]
    for (file, line, fn), (cc, nc, tt, ct, _) in rows:
        where = file.split("site-packages/")[-1].replace(f"{ROOT}/", "")
        print(f"   {tt / len(Xs) * 1e3:7.3f} ms {100 * tt / total:5.1f} %  {nc / len(Xs):6.1f} calls"
              f"  {fn} ({where}:{line})")
    cum = {}
    for (file, _, fn), (_, _, _, ct, _) in st.stats.items():
        for label, (suffix, name) in STAGES.items():
            if file.endswith(suffix) and fn == name:
                cum[label] = cum.get(label, 0.0) + ct
    print("   by stage (cumulative, ms/batch): " + ", ".join(
        f"{label} {cum[label] / len(Xs) * 1e3:.2f}" for label in STAGES if label in cum))
    # the same designs: per call vs all at once vs the circuit eigenproblems alone
    t_calls = median_time(lambda: [prob.cost(Xb) for Xb in Xs], repeat=3)
    every = prob.decode(np.concatenate(Xs))
    t_once = median_time(lambda: space.metrics(every), repeat=3)
    systems, _, _, bss = space.systems(every)
    q = bss.filter_order
    blocks = np.concatenate([np.ascontiguousarray(A[:, q:, q:]) for _, A, _, _ in systems])
    t_eig = median_time(lambda: np.linalg.eig(blocks), repeat=3)
    n = len(blocks)
    print(f"   the run's {n} designs: {len(Xs)} cost() calls {t_calls:.3f} s; one metrics() call"
          f" {t_once:.3f} s (so {(t_calls - t_once) / len(Xs) * 1e3:.2f} ms overhead per call);"
          f" numpy eig of their {blocks.shape[1]}x{blocks.shape[2]} circuit blocks alone"
          f" {t_eig:.3f} s ({t_eig / n * 1e6:.0f} us/design, {100 * t_eig / t_calls:.0f} % of the calls)")
    return 0


#: Stages of DesignSpace.metrics for the cumulative profile: label → (file suffix, function).
STAGES = {"element values": ("circuits/parametric.py", "elements"),
          "MNA stamping": ("analog/batch.py", "__call__"),
          "reduction": ("analog/reduction.py", "__call__"),
          "(its inverses)": ("analog/reduction.py", "_inverse"),
          "output rows": ("analog/lyapunov.py", "output_systems"),
          "(its DC-gain check)": ("analog/lyapunov.py", "dc_gain_vanishes"),
          "variances": ("analog/lyapunov.py", "cascade_variances"),
          "(its eig)": ("numpy/linalg/_linalg.py", "eig")}


if __name__ == "__main__":
    raise SystemExit(main())
