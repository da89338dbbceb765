"""Fixed-step integrators on the MNA descriptor system ``C x' + G x = B u(t)``.

These work on the circuit itself (dense or sparse matrices), with no state-space
reduction, so they scale to circuits far beyond the exact solver's dense limit:
one LU factorisation per distinct step (sparse ``splu`` for sparse systems), then
two triangular solves per step.

* ``trap``: the trapezoidal rule (ngspice's default), second order, A-stable but
  not L-stable: modes much faster than the step ring (factor → −1 per step).
* ``gear2``: variable-step BDF2, second order, L-stable; restarted with a
  trapezoidal step after a step-size change beyond ×2.
* ``trbdf2``: TR-BDF2 with γ = 2 − √2 (a trapezoidal stage to ``t + γh``, then
  BDF2 through the three points): second order and L-stable, and both stages
  use the *same* matrix ``C/(h(1 − 1/√2)) + G``, so one factorisation serves the
  whole run.  The inputs at ``t + γh`` are exact (the linear parts interpolated,
  SIN/EXP parts evaluated).

Accuracy is that of a second-order method at the grid step ``h``: the error of
a mode λ is O((hλ)²) relative per unit time while ``h|λ| ≲ 1``; faster modes are
damped (trbdf2, gear2) rather than resolved.  Tests check the order (halving
``h`` divides the error by ≈ 4) against the exact solver.
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .mna import MnaSystem

#: TR-BDF2's intermediate point, as a fraction of the step.
GAMMA = 2.0 - math.sqrt(2.0)
#: Its BDF2 weight: both stages then solve with C/(D·h) + G.
_D = (1.0 - GAMMA) / (2.0 - GAMMA)


def _factorizer(system: MnaSystem) -> Callable:
    """``factor(matrix) -> solve`` for the system's storage (sparse LU or dense LU)."""
    if system.is_sparse:
        import scipy.sparse.linalg as spla

        def factor(M):
            lu = spla.splu(M.tocsc())
            return lu.solve
    else:
        import scipy.linalg as sla

        def factor(M):
            f = sla.lu_factor(M)
            return lambda rhs: sla.lu_solve(f, rhs)
    return factor


def fixed_step(system: MnaSystem, L: np.ndarray, x0: np.ndarray, u: np.ndarray,
               t: np.ndarray, method: str, u_mid: np.ndarray | None = None) -> np.ndarray:
    """Outputs ``L x`` (K, p) at the times ``t`` (K,) from the state ``x0`` at ``t[0]``.

    Parameters
    ----------
    u : ndarray (K, m)
        Source values at ``t``.
    method : {"trap", "gear2", "trbdf2"}
    u_mid : ndarray (K − 1, m), optional
        Source values at ``t[k] + γ·(t[k+1] − t[k])`` (``trbdf2`` only; default:
        linear interpolation).
    """
    G, C = system.G, system.C
    B = system.B
    factor = _factorizer(system)
    lus: dict[tuple, Callable] = {}

    def solve(kind: str, h: float, rho: float, make) -> Callable:
        key = (kind, h, rho)
        if key not in lus:
            lus[key] = factor(make())
        return lus[key]

    K = len(t)
    y = np.empty((K, L.shape[0]))
    x_prev, x = None, np.asarray(x0, dtype=float)
    y[0] = L @ x
    for k in range(1, K):
        # steps equal but for the rounding of t = k·h share one factorisation (and its h)
        h = float(f"{t[k] - t[k - 1]:.12g}")
        b0, b1 = B @ u[k - 1], B @ u[k]
        if method == "trbdf2":
            lu = solve("trbdf2", h, 0.0, lambda: C * (1.0 / (_D * h)) + G)
            bg = B @ (u_mid[k - 1] if u_mid is not None else (1 - GAMMA) * u[k - 1] + GAMMA * u[k])
            Cx = C @ x
            # trapezoid to t + γh (×2): (2C/(γh) + G) x_γ = (2C/(γh) − G) x + b_γ + b
            xg = lu(Cx * (1.0 / (_D * h)) - G @ x + bg + b0)
            # BDF2 through x, x_γ, x⁺
            c1, c2 = 1.0 / (GAMMA * (2.0 - GAMMA)), (1.0 - GAMMA) ** 2 / (GAMMA * (2.0 - GAMMA))
            x_new = lu(b1 + (c1 * (C @ xg) - c2 * Cx) * (1.0 / (_D * h)))
        else:
            rho = float(f"{h / (t[k - 1] - t[k - 2]):.12g}") if k > 1 else 1.0
            # BDF2 is restarted with a trapezoidal step after large step-size changes
            if method == "trap" or k == 1 or not 0.5 <= rho <= 2.0:
                lu = solve("trap", h, 0.0, lambda: C * (1.0 / h) + G * 0.5)
                x_new = lu(C @ x * (1.0 / h) - G @ x * 0.5 + 0.5 * (b0 + b1))
            else:
                # variable-step BDF2: a0 x_k + a1 x_{k-1} + a2 x_{k-2} = h x'_k
                a0 = (1 + 2 * rho) / (1 + rho)
                a1 = -(1 + rho)
                a2 = rho * rho / (1 + rho)
                lu = solve("bdf", h, rho, lambda: C * (a0 / h) + G)
                x_new = lu(b1 - C @ (a1 * x + a2 * x_prev) * (1.0 / h))
        x_prev, x = x, np.asarray(x_new).real
        y[k] = L @ x
    return y
