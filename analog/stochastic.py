"""Exact stationary response to filtered white noise (Lyapunov equation).

A random input ``u`` of a circuit is modelled as white noise ``w`` through a
linear shaping filter (e.g. an ISO 8608 road).  Convention: ``w`` has a
*one-sided* PSD ``psd`` [unit²/Hz], i.e. E[w(t)w(t+τ)] = (psd/2)·δ(τ).  For the
augmented system ``ξ' = A ξ + B w``, ``y = C ξ`` the stationary covariance
``P`` solves ``A P + P Aᵀ + (psd/2)·B Bᵀ = 0`` and ``var(y) = C P Cᵀ``; the
output's one-sided PSD is ``|H(j2πf)|²·psd`` and ∫₀^∞ of it equals ``var(y)``.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from .defaults import FEED_TOL, MODAL_COND_LIMIT, UNDRIVEN_TOL, ZERO_TOL
from .statespace import StateSpace


@dataclass(frozen=True)
class ShapingFilter:
    """``xf' = A xf + B w``, ``u = C xf + D w``; w white with one-sided PSD ``psd``.

    Shapes: A (q, q), B (q, 1), C (1, q), D (1, 1).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    psd: float = 1.0

    def transfer(self, freqs: np.ndarray) -> np.ndarray:
        """``u/w`` at ``j2πf``, shape (F,)."""
        s = 2j * np.pi * np.asarray(freqs, dtype=float)
        q = self.A.shape[0]
        out = np.empty(len(s), dtype=complex)
        for k, sk in enumerate(s):
            out[k] = (self.C @ np.linalg.solve(sk * np.eye(q) - self.A, self.B))[0, 0] + self.D[0, 0]
        return out


@dataclass(frozen=True, eq=False)
class Stationary:
    """Stationary random response.

    Attributes
    ----------
    variance : ndarray (p,)
        Output variances [unit²]; ``rms`` is their square root.
    covariance : ndarray (q + r, q + r)
        State covariance of the augmented system (filter states first).
    A, B, C : ndarray
        The augmented system (``y = C ξ``) the covariance belongs to.
    conserved : int
        Undriven modes at s = 0 removed from it (:func:`relax`).
    """

    variance: np.ndarray
    covariance: np.ndarray
    A: np.ndarray = field(repr=False)
    B: np.ndarray = field(repr=False)
    C: np.ndarray = field(repr=False)
    psd: float = 1.0
    conserved: int = 0

    @property
    def rms(self) -> np.ndarray:
        """Output RMS values [unit of each output]."""
        return np.sqrt(self.variance)

    def to_dict(self) -> dict:
        """``{"output": [k...], "variance": [unit²], "rms": [unit], "psd": w's one-sided PSD}``."""
        return {"output": list(range(len(self.variance))), "variance": self.variance.tolist(),
                "rms": self.rms.tolist(), "psd": float(self.psd)}

    def to_csv(self, path: str | os.PathLike) -> None:
        """``output,variance,rms``, one row per output."""
        from .results import write_csv_atomic
        write_csv_atomic(path, ["output", "variance", "rms"],
                         [np.arange(len(self.variance)), self.variance, self.rms])

    def plot(self, freqs: np.ndarray | None = None, ax=None):
        """One-sided output PSDs [unit²/Hz] on log axes (matplotlib, lazily)."""
        from .plotting import plot_stationary
        return plot_stationary(self, freqs, ax=ax)

    def output_psd(self, freqs: np.ndarray) -> np.ndarray:
        """One-sided output PSDs [unit²/Hz], shape (F, p)."""
        s = 2j * np.pi * np.asarray(freqs, dtype=float)
        lam, V = np.linalg.eig(self.A)
        Cv, Bv = self.C @ V, np.linalg.solve(V, self.B)
        H = np.einsum("pr,fr,r->fp", Cv, 1.0 / (s[:, None] - lam[None, :]), Bv[:, 0])
        return np.abs(H) ** 2 * self.psd


def augment(ss: StateSpace, source: str, filt: ShapingFilter, L: np.ndarray,
            derivative: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Filter in series with the circuit's input ``source``; outputs ``L x`` or ``L x'``.

    Returns ``(A, B, C)`` of ``ξ' = Aξ + Bw, y = Cξ`` with ``ξ = [xf; w_circuit]``.

    Raises
    ------
    ValueError
        If an output follows the white noise directly (its variance would be infinite).
    """
    j = [s.lower() for s in ss.system.inputs].index(source.lower())
    Cc, D = ss.derivative_output(L) if derivative else ss.output(L)
    q, r = filt.A.shape[0], ss.order
    A = np.zeros((q + r, q + r))
    A[:q, :q] = filt.A
    A[q:, :q] = ss.B[:, [j]] @ filt.C
    A[q:, q:] = ss.A
    B = np.vstack([filt.B, ss.B[:, [j]] @ filt.D])
    # u^(k) = C Af^k xf + Σ_{i<k} C Af^(k-1-i) Bf w^(i) + D w^(k)
    C = np.hstack([np.zeros((L.shape[0], q)), Cc])
    direct = np.zeros((L.shape[0], len(D) + 1))
    for k, Dk in enumerate(D):
        col = Dk[:, [j]]
        C[:, :q] += col @ filt.C @ np.linalg.matrix_power(filt.A, k)
        for i in range(k):
            direct[:, i] += (col @ filt.C @ np.linalg.matrix_power(filt.A, k - 1 - i) @ filt.B)[:, 0]
        direct[:, k] += (col @ filt.D)[:, 0]
    scale = np.abs(C).max(initial=0.0) * max(1.0, np.abs(B).max(initial=0.0))
    if np.any(np.abs(direct) > FEED_TOL * max(scale, 1e-300)):
        bad = np.nonzero(np.abs(direct).max(axis=1) > FEED_TOL * max(scale, 1e-300))[0]
        raise ValueError(f"output(s) {list(bad)} follow the white noise directly: their "
                         "stationary variance is infinite (add filtering or pick another output)")
    return A, B, C


def cascade(filt: ShapingFilter, ss: StateSpace, source: str, L: np.ndarray) -> ShapingFilter:
    """The filter followed by a circuit: white noise → one circuit output ``L x`` (1 row).

    The result drives another circuit, e.g. road → quarter car → seat base.
    The output must not follow the white noise directly.
    """
    if L.shape[0] != 1:
        raise ValueError("cascade takes one output row")
    A, B, C = augment(ss, source, filt, L)
    return ShapingFilter(A, B, C, np.zeros((1, 1)), filt.psd)


def filter_variance(filt: ShapingFilter, derivative: bool = False) -> float:
    """Stationary variance of a filter's output (or of its derivative) [unit²].

    The derivative ``C(Ax + Bw)`` needs ``C B = 0`` and ``D = 0`` (no white noise in it).
    """
    C = filt.C @ filt.A if derivative else filt.C
    if derivative and (np.any(np.abs(filt.C @ filt.B) > 1e-12 * np.abs(filt.C).max() * np.abs(filt.B).max())
                       or np.any(filt.D)):
        raise ValueError("the filter output's derivative contains white noise: infinite variance")
    if not derivative and np.any(filt.D):
        raise ValueError("the filter output contains white noise: infinite variance")
    P = sla.solve_continuous_lyapunov(filt.A, -0.5 * filt.psd * (filt.B @ filt.B.T))
    return float((C @ P @ C.T)[0, 0])


def solve_lyapunov(A: np.ndarray, Q: np.ndarray, refine: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """``A P + P Aᵀ + Q = 0`` by Bartels–Stewart with mixed-precision iterative refinement.

    Bartels–Stewart is backward stable, but on a stiff design (a 1e6 N/m spring beside
    a mode decaying at 0.02 1/s) its error relative to the slow part of ``P`` reaches
    ~1e-8.  Each refinement step computes the residual ``R = A P + P Aᵀ + Q`` in
    extended precision (``numpy.longdouble``: 64-bit mantissa on x86-64) and adds the
    solution ``X`` of ``A X + X Aᵀ + R = 0``; one step brings such designs to ~1e-11.
    (Where ``longdouble`` is plain double the step changes little.)

    Returns
    -------
    P : ndarray
        The (symmetrised) solution.
    X : ndarray
        The last correction: ``c X cᵀ`` estimates the error left in ``c P cᵀ`` before
        that step (an upper estimate of what remains).
    """
    P = sla.solve_continuous_lyapunov(A, -Q)
    X = np.zeros_like(P)
    Al, Ql = A.astype(np.longdouble), Q.astype(np.longdouble)
    for _ in range(refine):
        Pl = P.astype(np.longdouble)
        R = Al @ Pl + Pl @ Al.T + Ql
        X = sla.solve_continuous_lyapunov(A, -np.asarray(R, dtype=float))
        P = np.asarray(Pl + X.astype(np.longdouble), dtype=float)
    return 0.5 * (P + P.T), X




def relax(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """``ξ' = Aξ + Bw, y = Cξ`` without its undriven modes at s = 0 (the relaxed state).

    A loop of springs (inductors) conserves the loop's flux, i.e. an indeterminate
    preload; a cutset of inerters (capacitors) conserves a momentum (charge).
    Either makes ``A`` singular with ``ℓᵀ ξ`` constant for a left null vector
    ``ℓ`` that the noise does not reach (``ℓᵀ B = 0``).  The response is that of
    the relaxed state ``ℓᵀ ξ = 0`` (no preload, no trapped momentum) plus a
    constant, so the stationary variance is the relaxed system's.  The states
    are projected orthogonally onto ``ℓᵀ ξ = 0``: ``ξ = W η`` with orthonormal
    ``W`` (exact, since ``ℓᵀ A W = 0``).  Modes at s = 0 that the noise drives
    (a free mass pushed by a random force) are kept: they have no stationary
    response, and the stability test refuses them.

    Returns
    -------
    A, B, C : ndarray
        The relaxed system (unchanged when there is nothing to remove).
    removed : int
        The number of conserved modes removed.
    """
    n = A.shape[0]
    if n == 0 or not np.all(np.isfinite(A)):
        return A, B, C, 0
    Ab, (d, _) = sla.matrix_balance(A, permute=False, separate=True)  # Ab = D⁻¹ A D
    U, s, _ = np.linalg.svd(Ab)
    m = int(np.count_nonzero(s <= ZERO_TOL * max(s[0], 1e-300)))
    if m == 0:
        return A, B, C, 0
    ell = U[:, n - m:] / d[:, None]  # ℓᵀ A = 0
    drive = np.abs(ell.T @ B).max(axis=1)
    ell = ell[:, drive <= UNDRIVEN_TOL * np.maximum((np.abs(ell.T) @ np.abs(B)).max(axis=1), 1e-300)]
    m = ell.shape[1]
    if m == 0:
        return A, B, C, 0
    W = np.linalg.qr(ell, mode="complete")[0][:, m:]  # orthonormal basis of ℓᵀ ξ = 0
    return W.T @ A @ W, W.T @ B, C @ W, m


def stationary(ss: StateSpace, source: str, filt: ShapingFilter, L: np.ndarray,
               derivative: bool = False) -> Stationary:
    """Exact stationary variances of outputs ``L x`` (or ``L x'``) for a filtered-noise input.

    Undriven modes at s = 0 (spring loops, inerter cutsets) are relaxed first
    (:func:`relax`); ``Stationary.conserved`` counts them.
    """
    A, B, C = augment(ss, source, filt, L, derivative)
    A, B, C, removed = relax(A, B, C)
    if np.any(np.linalg.eigvals(A).real >= 0):
        raise ValueError("the system is not asymptotically stable: no stationary response")
    P = solve_lyapunov(A, 0.5 * filt.psd * (B @ B.T))[0]
    return Stationary(np.einsum("pi,ij,pj->p", C, P, C), P, A, B, C, filt.psd, removed)


def variance_batch(A: np.ndarray, B: np.ndarray, C: np.ndarray, psd: float = 1.0) -> np.ndarray:
    """Stationary output variances of many systems at once.

    Parameters
    ----------
    A : ndarray (N, n, n)
        Stable state matrices [1/s].
    B : ndarray (N, n, 1)
        White-noise input columns.
    C : ndarray (N, p, n)
        Output rows.
    psd : float
        One-sided PSD of the white noise [unit²/Hz].

    Returns
    -------
    ndarray (N, p)
        ``diag(C P Cᵀ)`` with ``A P + P Aᵀ + (psd/2) B Bᵀ = 0``, from one batched
        eigen-decomposition (``P̃_ij = -b̃_i b̃_j* q / (λ_i + λ_j*)`` in modal
        coordinates); systems with ill-conditioned modal bases are solved by
        Bartels–Stewart instead.  Unstable systems give NaN.
    """
    lam, V = np.linalg.eig(A)
    with np.errstate(all="ignore"):
        try:
            Vinv = np.linalg.inv(V)
        except np.linalg.LinAlgError:  # a defective system in the batch: no modal basis
            Vinv = np.full(V.shape, np.nan + 0j)
        Bt = (Vinv @ B.astype(complex))[..., 0]  # (N, n)
        Ct = C @ V  # (N, p, n)
        denom = lam[:, :, None] + np.conj(lam[:, None, :])
        Pt = -(0.5 * psd) * Bt[:, :, None] * np.conj(Bt[:, None, :]) / denom
        var = np.einsum("npi,nij,npj->np", Ct, Pt, np.conj(Ct)).real
        # 1-norm condition number of the modal basis (cheaper than an SVD per system)
        cond = np.abs(V).sum(axis=1).max(axis=1) * np.abs(Vinv).sum(axis=1).max(axis=1)
    stable = lam.real.max(axis=1) < 0
    for k in np.nonzero(~(cond < MODAL_COND_LIMIT) & stable)[0]:
        P = sla.solve_continuous_lyapunov(A[k], -0.5 * psd * (B[k] @ B[k].T))
        var[k] = np.einsum("pi,ij,pj->p", C[k], P, C[k])
    var[~stable] = np.nan  # no stationary response
    return var


def simulate(A: np.ndarray, B: np.ndarray, C: np.ndarray, psd: float, dt: float, steps: int,
             rng: np.random.Generator, burn_in: int = 0) -> np.ndarray:
    """Sampled time simulation of ``ξ' = Aξ + Bw, y = Cξ``, exact in distribution.

    Between samples the white noise (one-sided PSD ``psd``) is integrated exactly:
    ``ξ⁺ = Φ ξ + η`` with ``Φ = e^{A·dt}`` and ``η ~ N(0, Q_d)``,
    ``Q_d = ∫₀^dt e^{As} B (psd/2) Bᵀ e^{Aᵀs} ds`` (Van Loan).  The run starts at
    ξ = 0 and drops the first ``burn_in`` samples.  It is the time-domain
    cross-check of :func:`stationary`: sampling instead of a Lyapunov solve.

    Returns
    -------
    ndarray (steps, p)
        Output samples.
    """
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = 0.5 * psd * (B @ B.T)
    M[n:, n:] = A.T
    E = sla.expm(M * dt)
    Phi = E[n:, n:].T
    Qd = Phi @ E[:n, n:]
    Qd = 0.5 * (Qd + Qd.T)
    evals, evecs = np.linalg.eigh(Qd)
    G = evecs * np.sqrt(np.clip(evals, 0.0, None))[None, :]
    total = steps + burn_in
    noise = rng.standard_normal((total, n)) @ G.T
    x = np.zeros(n)
    out = np.empty((steps, C.shape[0]))
    CT = C.T
    for k in range(total):
        x = Phi @ x + noise[k]
        if k >= burn_in:
            out[k - burn_in] = x @ CT
    return out
