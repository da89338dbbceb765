"""Stationary variances of many filter-driven systems, and their exact gradients.

Convention: white noise ``w`` of one-sided PSD ``psd`` [unit²/Hz], i.e.
E[w(t)w(t+τ)] = (psd/2)·δ(τ).  For ``ξ' = A ξ + B w``, ``y = C ξ`` the
stationary covariance solves ``A P + P Aᵀ + (psd/2) B Bᵀ = 0`` and
``var(y) = C P Cᵀ``.

The systems of a design loop are a fixed shaping filter (the first ``q``
states, e.g. road → vehicle body) driving a circuit: ``A`` is block
lower-triangular.  :func:`cascade_variances` uses that: the filter's block is
small, and the circuit's block is diagonalised on its own (a smaller
eigenproblem than the whole); every modal solution is checked by its Lyapunov
residual and replaced by Bartels–Stewart where the modal sums cancel.  Complex
steps do not pass through it (a real system's modal evaluation is complex, so
rounding reaches the imaginary part): derivatives use :func:`weighted_gradient`.

:func:`weighted_gradient` gives the exact gradient of ``Σ_i w_i var_i`` from the
two gramians: ``P`` (above) and ``Y`` with ``Aᵀ Y + Y A + Σ w_i c_iᵀ c_i = 0``:
``dJ = 2 tr(Y dA P) + tr(Y dQ) + 2 Σ_i w_i c_i P dc_iᵀ``.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import scipy.linalg as sla

from .defaults import DC_TOL, FEED_TOL, MODAL_COND_LIMIT, RESIDUAL_TOL, ZERO_MODE_TOL
from .reduction import BatchStateSpace

#: Output kinds: the quantity itself, its time derivative, its time integral.
KINDS = ("value", "rate", "integral")


def output_systems(bss: BatchStateSpace, L: np.ndarray, kinds: Sequence[str],
                   cache: dict | None = None):
    """``(indices, A, B, C)`` per structure group for outputs of the MNA unknowns.

    Parameters
    ----------
    bss : BatchStateSpace
    L : ndarray (p, n)
        Output rows over the MNA unknowns (``BatchSystem.output_matrix``).
    kinds : sequence of {"value", "rate", "integral"}
        Per row: ``L x`` (e.g. a velocity [m/s]), its time derivative
        (acceleration [m/s²]) or its time integral (displacement [m]; stationary
        only when the row has no DC gain from the noise, e.g. a relative
        displacement across a spring).

    Returns
    -------
    systems : list of (indices, A (g, r, r), B (g, r, 1), C (g, p, r))
    finite : ndarray (N, p) of bool
        False where an output has no finite stationary variance (it follows the
        white noise, or its integral drifts).
    cache : dict, optional
        Keeps the structural decisions (does an integral's DC gain vanish?) per
        structure across calls (a design loop passes the same dict each time).
    """
    L = np.asarray(L, dtype=float)
    kinds = list(kinds)
    if len(kinds) != L.shape[0] or any(k not in KINDS for k in kinds):
        raise ValueError(f"one kind per output row, each one of {', '.join(KINDS)}")
    q = bss.filter_order
    Lz = np.hstack([np.zeros((L.shape[0], q)), L])
    finite = np.zeros((bss.designs, L.shape[0]), dtype=bool)
    out = []
    cache = {} if cache is None else cache
    for idx, A, B, P, D, plan in bss.groups:
        CP = Lz @ P                                     # (g, p, r)
        aCP = np.abs(CP)
        aB = np.abs(B)
        # a direct white-noise path into the output (bound: the sum of magnitudes)
        ok = np.abs((Lz @ D)[..., 0]) <= FEED_TOL * np.maximum(
            (np.abs(Lz) @ np.abs(P) @ aB)[..., 0], 1e-300)
        C = np.empty_like(CP)
        for i, kind in enumerate(kinds):
            row = CP[:, i:i + 1]
            if kind == "value":
                C[:, i] = row[:, 0]
            elif kind == "rate":
                C[:, i] = (row @ A)[:, 0]
                feed = (row @ B)[:, 0, 0]           # must vanish: no noise in the derivative
                # ‖c‖₁‖B‖∞: rounding-level entries of B where the exact value is 0 are allowed
                bound = aCP[:, i].sum(axis=1) * aB.max(axis=(1, 2))
                ok[:, i] &= np.abs(feed) <= FEED_TOL * np.maximum(bound, 1e-300)
            else:
                CAinv, regular = _solve_rows(A, row)
                C[:, i] = CAinv[:, 0]               # ∫ y dt = C A⁻¹ ξ when the DC gain is zero
                ok[:, i] &= regular                 # a mode at s = 0 (e.g. a loop of springs)
                # whether the DC gain vanishes is structural: decided on the group's first design
                key = (id(plan), i, L[i].tobytes())
                if key not in cache:  # structural: decided on one regular design of the group
                    k0 = np.flatnonzero(regular & np.all(np.isfinite(A.real), axis=(1, 2)))
                    if not len(k0):
                        ok[:, i] = False
                        continue
                    cache[key] = (plan, dc_gain_vanishes(A[k0[0]].real, B[k0[0]].real,
                                                         row[k0[0]].real))
                ok[:, i] &= cache[key][1]
        finite[idx] = ok
        out.append((idx, A, B, C))
    return out, finite




def _solve_rows(A: np.ndarray, row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``row A⁻¹`` per system of a stack, and which systems have a regular ``A``."""
    At, rt = np.swapaxes(A, 1, 2), np.swapaxes(row, 1, 2)
    try:
        return np.swapaxes(np.linalg.solve(At, rt), 1, 2), np.ones(A.shape[0], dtype=bool)
    except np.linalg.LinAlgError:  # one singular A in the stack: one at a time
        out = np.full(row.shape, np.nan, dtype=np.result_type(A, row))
        regular = np.zeros(A.shape[0], dtype=bool)
        for k in range(A.shape[0]):
            try:
                out[k] = np.linalg.solve(At[k], rt[k]).T
                regular[k] = True
            except np.linalg.LinAlgError:
                pass
        return out, regular


def dc_gain_vanishes(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> bool:
    """Whether ``C (sI − A)⁻¹ B`` is zero at s = 0, so that the output's integral is stationary.

    The DC gain of, e.g., a relative velocity across a spring is zero exactly,
    but computes to rounding; it is compared with the transfer's magnitude at
    the system's natural frequencies |λ_k| (where it is large), not with 0.
    """
    n = A.shape[0]
    if n == 0:
        return True
    try:
        dc = abs((C @ np.linalg.solve(A, B))[0, 0])
    except np.linalg.LinAlgError:  # a mode at s = 0: no stationary integral
        return False
    lam = np.linalg.eigvals(A)
    peak = 0.0
    for w in np.unique(np.abs(lam)):
        peak = max(peak, abs((C @ np.linalg.solve(1j * w * np.eye(n) - A, B))[0, 0]))
    return bool(dc <= DC_TOL * peak)


def cascade_variances(A: np.ndarray, B: np.ndarray, C: np.ndarray, q: int,
                      psd: float = 1.0) -> np.ndarray:
    """Stationary output variances of block lower-triangular systems.

    Parameters
    ----------
    A : ndarray (N, n, n)
        ``[[Af, 0], [Asf, As]]`` with the filter block ``Af`` of order ``q``.
    B : ndarray (N, n, 1)
    C : ndarray (N, p, n)
    q : int
        Order of the driving filter (0: an unstructured system).
    psd : float
        One-sided PSD of the white noise [unit²/Hz].

    Returns
    -------
    ndarray (N, p)
        ``diag(C P Cᵀ)`` (imaginary rounding dropped for real input).  NaN where
        a system is not asymptotically stable.
    """
    complex_step = np.iscomplexobj(A) or np.iscomplexobj(B) or np.iscomplexobj(C)
    N, n = A.shape[0], A.shape[1]
    Q = 0.5 * psd * (B @ np.swapaxes(B, 1, 2))
    Af, Asf, As = A[:, :q, :q], A[:, q:, :q], A[:, q:, q:]
    Cf, Cs = C[:, :, :q], C[:, :, q:]
    with np.errstate(all="ignore"):
        if N > 1 and np.all(Af == Af[:1]):  # one driving filter for the whole batch
            lf, Vf, Vfi, cf = (np.broadcast_to(x, (N,) + x.shape[1:]) for x in _modal(Af[:1]))
        else:
            lf, Vf, Vfi, cf = _modal(Af)
        ls, Vs, Vsi, cs = _modal(As)
        # filter block
        Qh = Vfi @ Q[:, :q, :q] @ np.swapaxes(Vfi, 1, 2)
        Pff = Vf @ (-Qh / (lf[:, :, None] + lf[:, None, :])) @ np.swapaxes(Vf, 1, 2)
        # coupling block: As Psf + Psf Afᵀ = −(Asf Pff + Qsf)
        Rh = Vsi @ (Asf @ Pff + Q[:, q:, :q]) @ np.swapaxes(Vfi, 1, 2)
        Psf = Vs @ (-Rh / (ls[:, :, None] + lf[:, None, :])) @ np.swapaxes(Vf, 1, 2)
        # circuit block: As Pss + Pss Asᵀ = −(Asf Psfᵀ + Psf Asfᵀ + Qss)
        T = Asf @ np.swapaxes(Psf, 1, 2)
        Sh = Vsi @ (T + np.swapaxes(T, 1, 2) + Q[:, q:, q:]) @ np.swapaxes(Vsi, 1, 2)
        Z = -Sh / (ls[:, :, None] + ls[:, None, :])
        CsV = Cs @ Vs
        # diag(X M Yᵀ) as row sums: matmuls are much faster than 3-operand einsums here
        var = (((Cf @ Pff) * Cf).sum(-1) + 2 * ((Cs @ Psf) * Cf).sum(-1)
               + ((CsV @ Z) * CsV).sum(-1))
    # a mode at s = 0 within rounding (a loop of springs, a free mass) is not stable:
    # its sign is noise, so it is refused consistently rather than by chance
    stable = np.ones(N, dtype=bool)
    if q:
        stable &= lf.real.max(axis=1) < -ZERO_MODE_TOL * np.abs(Af).max(axis=(1, 2))
    if n - q:
        stable &= ls.real.max(axis=1) < -ZERO_MODE_TOL * np.abs(As).max(axis=(1, 2))
    well = (cf < MODAL_COND_LIMIT) & (cs < MODAL_COND_LIMIT)
    if not complex_step:
        var = var.real
        with np.errstate(all="ignore"):
            well &= _residual(As, Af, Asf, Q, q, Vs, Z, Psf, Pff, T) <= RESIDUAL_TOL
        for k in np.flatnonzero(stable & ~well):  # no reliable modal answer: Bartels–Stewart
            P = sla.solve_continuous_lyapunov(A[k], -Q[k])
            var[k] = np.einsum("pi,ij,pj->p", C[k], P, C[k])
    var = np.where(stable[:, None], var, np.nan)
    return var




def _residual(As, Af, Asf, Q, q, Vs, Z, Psf, Pff, T) -> np.ndarray:
    """Relative residuals (N,) of the coupling and circuit blocks' Lyapunov/Sylvester
    equations for the modal solution: ‖As X + X Afᵀ + R‖ / (‖As‖‖X‖ + ‖Af‖‖X‖ + ‖R‖)."""
    Pss = (Vs @ Z @ np.swapaxes(Vs, 1, 2)).real
    Psf, Pff, T = Psf.real, Pff.real, T.real

    def norm(M):
        return np.abs(M).max(axis=(1, 2), initial=0.0)

    rhs_ss = T + np.swapaxes(T, 1, 2) + Q[:, q:, q:]
    res_ss = As @ Pss + Pss @ np.swapaxes(As, 1, 2) + rhs_ss
    rel = norm(res_ss) / np.maximum(2 * norm(As) * norm(Pss) + norm(rhs_ss), 1e-300)
    if q:
        rhs_sf = Asf @ Pff + Q[:, q:, :q]
        res_sf = As @ Psf + Psf @ np.swapaxes(Af, 1, 2) + rhs_sf
        rel = np.maximum(rel, norm(res_sf) / np.maximum(
            (norm(As) + norm(Af)) * norm(Psf) + norm(rhs_sf), 1e-300))
    return np.where(np.isfinite(rel), rel, np.inf)


def _modal(M: np.ndarray):
    """Eigenvalues, eigenvectors, their inverse and the 1-norm condition number."""
    N, n = M.shape[0], M.shape[-1]
    if n == 0:
        z = np.zeros((N, 0, 0), dtype=complex)
        return np.zeros((N, 0), dtype=complex), z, z, np.ones(N)
    lam, V = np.linalg.eig(M)
    try:
        Vi = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        Vi = np.full(V.shape, np.nan + 0j)
    cond = np.abs(V).sum(axis=1).max(axis=1) * np.abs(Vi).sum(axis=1).max(axis=1)
    cond = np.where(np.isfinite(cond), cond, np.inf)
    return lam, V, Vi, cond


def variances(bss: BatchStateSpace, L: np.ndarray, kinds: Sequence[str],
              cache: dict | None = None) -> np.ndarray:
    """Exact stationary variances (N, p) of outputs (see :func:`output_systems`).

    Units: the outputs' squared (e.g. [m²/s⁴] for an acceleration).  NaN for
    designs that could not be reduced, are not asymptotically stable, or whose
    output has no finite stationary variance.  ``cache`` keeps per-structure decisions
    between calls (see :func:`output_systems`).
    """
    systems, finite = output_systems(bss, L, kinds, cache)
    return group_variances(systems, finite, bss)


def group_variances(systems, finite: np.ndarray, bss: BatchStateSpace) -> np.ndarray:
    """Stationary variances (N, p) of per-structure output systems.

    Parameters
    ----------
    systems : list of (indices, A, B, C)
        From :func:`output_systems` (possibly with filters appended to the outputs,
        e.g. a comfort weighting): the filter states of ``bss`` come first.
    finite : ndarray of bool (N, p)
        Which variances exist (NaN elsewhere).
    bss : BatchStateSpace
        Gives the noise filter's order and PSD.

    Returns
    -------
    ndarray (N, p)
        Variances [unit² of each output]; complex under a complex step.
    """
    complex_step = any(np.iscomplexobj(s[1]) for s in systems)
    var = np.full(np.shape(finite), np.nan, dtype=complex if complex_step else float)
    for idx, A, B, C in systems:
        var[idx] = cascade_variances(A, B, C, bss.filter_order, bss.psd)
    var[~finite] = np.nan
    return var


def weighted_gradient(A: np.ndarray, B: np.ndarray, C: np.ndarray, dA: np.ndarray,
                      dB: np.ndarray, dC: np.ndarray, weights: np.ndarray,
                      psd: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Variances of one system and the gradient of ``J = Σ_i w_i var_i`` (adjoint method).

    Parameters
    ----------
    A, B, C : ndarray (n, n), (n, 1), (p, n)
        The (real) system at the design.
    dA, dB, dC : ndarray (d, n, n), (d, n, 1), (d, p, n)
        Their derivatives with respect to d design variables.
    weights : ndarray (p,) or (f, p)
        ``∂J/∂var_i`` of one function, or of f functions.
    psd : float
        One-sided PSD of the white noise [unit²/Hz].

    Returns
    -------
    var : ndarray (p,)
    grad : ndarray (d,) or (f, d)
        ``dJ/dθ_k = 2 tr(Y dA_k P) + tr(Y dQ_k) + 2 Σ_i w_i c_i P dc_{i,k}ᵀ`` with
        the controllability gramian ``P`` and the weighted observability gramian
        ``Y`` (``Aᵀ Y + Y A + Cᵀ W C = 0``): one Lyapunov solve for ``P`` and
        one per function, whatever d.
    """
    W = np.asarray(weights, dtype=float)
    single = W.ndim == 1
    W = np.atleast_2d(W)
    Q = 0.5 * psd * (B @ B.T)
    P = sla.solve_continuous_lyapunov(A, -Q)
    P = 0.5 * (P + P.T)
    var = np.einsum("pi,ij,pj->p", C, P, C)
    dQ = 0.5 * psd * (dB @ B.T + B @ np.swapaxes(dB, 1, 2))
    grads = np.empty((W.shape[0], dA.shape[0]))
    for f, w in enumerate(W):
        Y = sla.solve_continuous_lyapunov(A.T, -(C.T * w) @ C)
        Y = 0.5 * (Y + Y.T)
        grads[f] = (2 * np.einsum("ij,kjl,li->k", Y, dA, P) + np.einsum("ij,kji->k", Y, dQ)
                    + 2 * np.einsum("p,pi,ij,kpj->k", w, C, P, dC))
    return var, (grads[0] if single else grads)
