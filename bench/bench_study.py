"""The study's objective exactly (batched Lyapunov) vs by time simulation (medians, same run).

The PSO and the sensitivity map themselves are timed by bench_design.py.  Here:
the exact stationary metrics of one PSO iteration (40 designs of the six ISD
network parameters, ``DesignSpace.metrics``) against evaluating the same
designs by time simulation (100 s at 1 ms, exact discretisation) of the same
reduced systems, measured on 3 designs and extrapolated to a 40 × 200 PSO.
Run:  python bench/bench_study.py
"""
from __future__ import annotations

import statistics
import time

import numpy as np
from _common import environment, median_time

from analog.stochastic import simulate
from isd.design.space import DesignSpace, Variable
from isd.ride.road import Road
from isd.seat.models import base_filter, load

VARIABLES = [Variable("c11", 10, 2e4), Variable("c22", 1, 2e4), Variable("c33", 0.1, 2e4),
             Variable("k11", 100, 1e6), Variable("b1", 1, 2000), Variable("b0", 0, 200, "linear")]
PSO_DESIGNS = 40 * 201


def main() -> int:
    print(environment())
    base = base_filter(Road.iso("C", 36.0))
    space = DesignSpace(load("seat_isd_network"), base, [v.name for v in VARIABLES])
    X = np.random.default_rng(9).uniform(size=(40, len(VARIABLES)))
    designs = {v.name: v.decode(X[:, i]) for i, v in enumerate(VARIABLES)}
    t_exact = median_time(lambda: space.metrics(designs), repeat=15) / 40
    exact = space.metrics(designs)
    print(f"exact batched metrics (40 designs per call): {t_exact * 1e6:.0f} us/design (baseline)"
          f" -> {t_exact * PSO_DESIGNS:.2f} s for a 40 x 200 PSO")
    # the same reduced systems by time simulation: 100 s at 1 ms per design
    systems, _, _, bss = space.systems(designs)
    idx, A, B, C = systems[0]
    times, errors = [], []
    for j in range(3):
        t0 = time.perf_counter()
        y = simulate(A[j], B[j], C[j], bss.psd, 1e-3, 100_000, np.random.default_rng(j))
        times.append(time.perf_counter() - t0)
        k = int(idx[j])
        errors.append(abs(np.sqrt(np.mean(y[:, 0] ** 2)) / exact["rms.seat"][k] - 1))
    per_design = statistics.median(times)
    print(f"time simulation (100 s at 1 ms): {per_design:.3f} s/design -> "
          f"{per_design * PSO_DESIGNS / 3600:.2f} h for the same PSO; ratio "
          f"{per_design / t_exact:.0f}x; its seat-RMS sampling error {max(errors) * 100:.1f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
