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
            # MNA matrices are structurally symmetric but for sources and controlled
            # sources: an ordering of A + Aᵀ with diagonal pivots preferred fills less
            # and solves 2-3x faster than COLAMD (0.1 against 0.27 ms on the 20x20 grid)
            lu = spla.splu(M.tocsc(), permc_spec="MMD_AT_PLUS_A",
                           options=dict(SymmetricMode=True))
            return lu.solve
    else:
        from scipy.linalg import lapack

        def factor(M):
            # LAPACK's getrf/getrs straight: scipy.linalg.lu_solve's checks and array-API
            # wrapper cost ~50 µs a call, 10× the solve of a 100-unknown system
            M = np.asarray(M, dtype=float)
            getrf, getrs = lapack.get_lapack_funcs(("getrf", "getrs"), (M,))
            lu, piv, info = getrf(M)
            if info > 0:  # as lu_factor: a warning, and the solves give inf/nan
                import warnings

                from scipy.linalg import LinAlgWarning
                warnings.warn(f"Diagonal number {info} is exactly zero. Singular matrix.",
                              LinAlgWarning, stacklevel=2)
            return lambda rhs: getrs(lu, piv, rhs)[0]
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


#: TR-BDF2's local error (computed minus exact) is ERR_CONST·h³·x''' + O(h⁴), γ = 2 − √2.
ERR_CONST = (3 * GAMMA ** 2 - 4 * GAMMA + 2) / (12 * (2 - GAMMA))
#: Deepest halving of a grid interval (a step of 2⁻³⁰ of it is accepted as it is).
MAX_LEVEL = 30


def adaptive_trbdf2(system: MnaSystem, L: np.ndarray, x0: np.ndarray, t: np.ndarray,
                    source: Callable[[int, float], np.ndarray], rtol: float,
                    atol: np.ndarray, accepted: Callable[[float, np.ndarray], None] | None = None,
                    check: Callable[[float, np.ndarray], float] | None = None
                    ) -> tuple[np.ndarray, int]:
    """TR-BDF2 under local-truncation-error control; outputs ``L x`` (K, p) at ``t`` (K,).

    Each grid interval ``[t[k], t[k+1]]`` (output times and source breakpoints are grid
    points) is crossed in steps ``h = (t[k+1] − t[k])/2ʲ``: a step is rejected and
    the level ``j`` raised while its estimated error exceeds, in some unknown ``i``,
    ``rtol·span_i + atol[i]`` (``span_i``: the range of ``x_i`` so far, so the error
    is a fraction of how far each waveform moves); ``j`` drops by one where the
    error would still pass at twice the step and the position allows it.  The step
    sizes are therefore few, and each keeps its factorisation for the whole run.

    The error estimate needs no history (so source corners need no restart): the
    derivatives ``C x' = B u − G x`` at the step's three points give ``h³ C x'''``
    and one more solve with the step's matrix turns it into the error of ``x``,
    damped (as Hosea and Shampine's TR-BDF2 estimate) for modes far beyond ``1/h``.

    Parameters
    ----------
    source : callable
        ``source(k, f)`` → the inputs (m,) at ``t[k] + f·(t[k+1] − t[k])``.
    rtol : float
        Local error allowed per step as a fraction of each unknown's range so far.
    atol : ndarray (n,)
        Absolute floor per unknown [V or A].
    accepted : callable, optional
        ``accepted(time, x)`` after each accepted step: the history a delayed input of
        ``source`` reads (the method of characteristics of :mod:`analog.tline`).
    check : callable, optional
        ``check(time, x)`` of a step that passed its local-error test: another error of
        it over its tolerance, ``h³``-like (the read of a delayed wave), which joins the
        local error's ratio (> 1 rejects and shortens the step as that would).

    Returns
    -------
    y : ndarray (K, p)
    steps : int
        Accepted steps.
    """
    G, C, B = system.G, system.C, system.B
    factor = _factorizer(system)
    lus: dict[float, Callable] = {}
    c1, c2 = 1.0 / (GAMMA * (2.0 - GAMMA)), (1.0 - GAMMA) ** 2 / (GAMMA * (2.0 - GAMMA))
    K = len(t)
    y = np.empty((K, L.shape[0]))
    x = np.asarray(x0, dtype=float)
    lo, hi = x.copy(), x.copy()
    y[0] = L @ x
    steps, level, h_prev, F0 = 0, 0, None, None
    # work vectors of the step (the same arithmetic, in place: at 50 000 unknowns a
    # fresh array per operation was a fifth of the transient's time); F1 and F0 swap
    # buffers when a step is accepted
    rhs, tmp, hist, Fg, F1 = (np.empty(len(x)) for _ in range(5))
    for k in range(K - 1):
        H = float(t[k + 1] - t[k])
        if h_prev is not None:
            # keep the step size that worked across grid intervals of another length
            level = max(0, math.ceil(math.log2(H / h_prev) - 1e-9))
        pos = 0
        if F0 is None:
            Cx, F0 = C @ x, B @ source(0, 0.0) - G @ x
            # rows without C are constraints (C x' = 0 there): a uic state that violates
            # them jumps in the first step, which is no truncation error to halve for
            F0[np.asarray(abs(C).sum(axis=1)).ravel() == 0] = 0.0
        while pos < 1 << level:
            h = H / (1 << level)
            key = float(f"{h:.12g}")
            if key not in lus:
                lus[key] = factor(C * (1.0 / (_D * h)) + G)
            lu = lus[key]
            s = 1.0 / (_D * h)
            bg = B @ source(k, (pos + GAMMA) / (1 << level))
            u1 = source(k, (pos + 1) / (1 << level))
            b1 = B @ u1
            # trapezoid to t + γh, then BDF2 through x, x_γ, x⁺, both with C/(D·h) + G;
            # C x' = B u − G x at the new points follows from the stage equations
            # (no products with G): F_γ = C (x_γ − x)/(D·h) − F0, F⁺ = C x⁺/(D·h) − rhs
            # (the solves of a real system return real arrays: no conversions per step)
            np.multiply(Cx, s, out=rhs)
            rhs += F0
            rhs += bg
            xg = lu(rhs)
            Cxg = C @ xg
            np.multiply(Cxg, c1 * s, out=hist)
            np.multiply(Cx, c2 * s, out=tmp)
            hist -= tmp
            np.add(b1, hist, out=rhs)
            x1 = lu(rhs)
            Cx1 = C @ x1
            np.subtract(Cxg, Cx, out=Fg)
            Fg *= s
            Fg -= F0
            np.multiply(Cx1, s, out=F1)
            F1 -= hist
            # the error estimate 2h·ERR_CONST·((F1 − Fg)/(1 − γ) − (Fg − F0)/γ), through C/(D·h)
            e = 2.0 * h * ERR_CONST * s
            np.subtract(F1, Fg, out=rhs)
            rhs *= e / (1.0 - GAMMA)
            np.subtract(Fg, F0, out=tmp)
            tmp *= e / GAMMA
            rhs -= tmp
            err = lu(rhs)
            np.subtract(hi, lo, out=tmp)
            tmp *= rtol
            tmp += atol
            np.abs(err, out=err)
            err /= tmp
            ratio = float(err.max())
            if check is not None and ratio <= 1.0:
                ratio = max(ratio, check(float(t[k]) + (pos + 1) * h, x1))
            if ratio > 1.0 and level < MAX_LEVEL:
                # the error goes as h³: halve as often as that says, at least once
                up = min(max(1, math.ceil(math.log2(ratio) / 3.0 + 0.1)), MAX_LEVEL - level)
                level, pos = level + up, pos << up
                continue
            x, Cx, F0, F1 = x1, Cx1, F1, F0
            np.minimum(lo, x, out=lo)
            np.maximum(hi, x, out=hi)
            steps += 1
            pos += 1
            h_prev = h
            if accepted is not None:
                accepted(float(t[k]) + pos * h, x)
            # twice the step multiplies the error by 8: grow only with a margin of 2 on that
            if ratio < 1.0 / 16.0 and level > 0 and pos % 2 == 0:
                level, pos = level - 1, pos // 2
                # the next interval starts from the grown step: with h_prev left at the
                # step just taken, a step halved once stayed halved for the whole run
                # (2 224 steps where 1 000 pass, on the 10 000-element RC ladder)
                h_prev = H / (1 << level)
        y[k + 1] = L @ x
    return y, steps
