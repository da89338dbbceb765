"""Exact stationary RMS (Lyapunov) for a batch of seat designs.

40 ISD designs (k1, b0 varied) of netlists/vehicle_seat_isd.net driven by an ISO 8608
class C road at 10 m/s through the first-order shaping filter.  Times the batched
modal solver (analog.stochastic.variance_batch) against scipy's Bartels–Stewart
solver called once per design, in the same run.  Run:  python bench/bench_stochastic.py
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from _common import NETLISTS, environment, median_time

from analog.mna import assemble
from analog.statespace import state_space
from analog.stochastic import ShapingFilter, augment, variance_batch
from circuits import Probe, parse_string

TEXT = (NETLISTS / "vehicle_seat_isd.net").read_text().replace(".include lib/", f".include {NETLISTS}/lib/")


def road_filter(u: float = 10.0, gq: float = 256e-6, n0: float = 0.1, n00: float = 0.011) -> ShapingFilter:
    """Road *velocity* from white noise (standard ISO 8608 first-order form)."""
    a = 2 * np.pi * n00 * u
    b = 2 * np.pi * n0 * np.sqrt(gq * u)
    # z' = -a z + b w  ->  u_road = z' = -a z + b w
    return ShapingFilter(np.array([[-a]]), np.array([[b]]), np.array([[-a]]), np.array([[b]]), 1.0)


def designs(n: int, rng: np.random.Generator):
    filt = road_filter()
    mats = []
    for k1, b0 in zip(rng.uniform(5e3, 25e3, n), rng.uniform(10, 70, n)):
        text = TEXT.replace("Lk1 base seat {1/k1}", f"Lk1 base seat {1 / k1}").replace(
            "Cb0 base seat {b0}", f"Cb0 base seat {b0}")
        system = assemble(parse_string(text))
        L = system.output_matrix([Probe("v", ("seat",)), Probe("v", ("xh.head",))])
        mats.append(augment(state_space(system), "Vroad", filt, L, derivative=True))
    n_state = max(A.shape[0] for A, _, _ in mats)
    assert all(A.shape[0] == n_state for A, _, _ in mats)
    A = np.stack([m[0] for m in mats])
    B = np.stack([m[1] for m in mats])
    C = np.stack([m[2] for m in mats])
    return A, B, C


def main() -> int:
    print(environment())
    A, B, C = designs(40, np.random.default_rng(7))
    batched = median_time(lambda: variance_batch(A, B, C), repeat=21)

    def one_by_one():
        return [np.einsum("pi,ij,pj->p", C[k], sla.solve_continuous_lyapunov(A[k], -0.5 * B[k] @ B[k].T), C[k])
                for k in range(len(A))]

    single = median_time(one_by_one, repeat=7)
    v1 = variance_batch(A, B, C)
    v2 = np.array(one_by_one())
    err = np.max(np.abs(v1 - v2) / v2)
    print(f"stationary RMS, {len(A)} designs x {A.shape[1]} states: batched {batched / len(A) * 1e6:.1f} us "
          f"per design (target <= 100 us); scipy one at a time {single / len(A) * 1e6:.1f} us per design; "
          f"ratio {single / batched:.1f}x; max relative difference {err:.1e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
