"""Descriptor system → explicit state space, exactly (no frequency sampling).

The MNA pencil ``C x' = -G x + B u`` is split by an ordered generalized real Schur
(QZ) decomposition into its finite ("slow") part, an ordinary differential
equation ``w' = A w + B u``, and its infinite ("fast") part, which is algebraic
in the input and its derivatives.  The node voltages and branch currents are
then

    x = P w + Σ_k M_k u⁽ᵏ⁾ ,

where ``u⁽ᵏ⁾`` is the k-th time derivative of the input.  ``M_1`` is non-zero
only for circuits whose response follows the input's derivative (a voltage
source across a capacitor, a base-velocity source driving an inerter: the
force through an inerter follows the base acceleration).

Rows and columns are equilibrated first, because MNA matrices mix units
(conductances of 1e-3 S and capacitances of 22 F in a mechanical netlist).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.linalg as sla

from .defaults import FINITE_TOL, MODAL_COND_LIMIT, TRANSFER_CHUNK
from .errors import SingularCircuitError
from .mna import MnaSystem


@dataclass(frozen=True, eq=False)
class StateSpace:
    """Explicit state-space form of an MNA system.

    Attributes
    ----------
    A : ndarray (r, r)
        State matrix [1/s] of the finite modes.
    B : ndarray (r, m)
        Input matrix.
    P : ndarray (n, r)
        MNA unknowns from states: ``x = P w + Σ_k M[k] u⁽ᵏ⁾``.
    M : tuple of ndarray (n, m)
        Feed-through of the input (k = 0) and of its derivatives (k ≥ 1).
    W : ndarray (r, n)
        States from a consistent MNA vector: ``w = W x``.
    system : MnaSystem
    """

    A: np.ndarray
    B: np.ndarray
    P: np.ndarray
    M: tuple[np.ndarray, ...]
    W: np.ndarray
    system: MnaSystem = field(repr=False)

    @cached_property
    def modal(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """``(λ, V, V⁻¹B, cond(V))`` of ``A = V diag(λ) V⁻¹`` (computed once)."""
        lam, V = np.linalg.eig(self.A)
        if self.order == 0:
            return lam, V, self.B.astype(complex), 1.0
        cond = float(np.linalg.cond(V))
        Bv = np.linalg.solve(V, self.B) if np.isfinite(cond) else np.full(self.B.shape, np.nan)
        return lam, V, Bv, cond

    @property
    def order(self) -> int:
        """Number of states (finite modes)."""
        return self.A.shape[0]

    def output(self, L: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """For ``y = L x``: ``(C, (D0, D1, ...))`` with ``y = C w + Σ D_k u⁽ᵏ⁾``."""
        return L @ self.P, tuple(L @ m for m in self.M)

    def derivative_output(self, L: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """For ``y = L dx/dt`` (e.g. accelerations from velocities): ``(C, (D0, D1, ...))``."""
        C = L @ self.P
        D = [C @ self.B] + [L @ m for m in self.M]
        return C @ self.A, tuple(D)

    def transfer(self, freqs: np.ndarray, L: np.ndarray, derivative: bool = False) -> np.ndarray:
        """``H(j2πf)`` of outputs ``L x`` (or ``L x'``) per input, shape (F, p, m)."""
        C, D = self.derivative_output(L) if derivative else self.output(L)
        s = 2j * np.pi * np.asarray(freqs, dtype=float)
        lam, V, Bv, cond = self.modal
        if self.order == 0 or cond < MODAL_COND_LIMIT:
            Cv = C @ V
            H = np.empty((len(s), C.shape[0], self.B.shape[1]), dtype=complex)
            for j in range(self.B.shape[1]):
                CB = (Cv * Bv[None, :, j]).T  # (r, p): residues of input j
                # chunks keep the (F, r) resolvent in cache (fresh large arrays page-fault)
                for a in range(0, len(s), TRANSFER_CHUNK):
                    H[a:a + TRANSFER_CHUNK, :, j] = (
                        1.0 / (s[a:a + TRANSFER_CHUNK, None] - lam[None, :])) @ CB
        else:  # defective A (repeated poles of cascaded equal sections): no modal basis
            sI_A = s[:, None, None] * np.eye(self.order) - self.A[None]
            H = C[None] @ np.linalg.solve(sI_A, np.broadcast_to(self.B, (len(s),) + self.B.shape))
        for k, Dk in enumerate(D):
            if np.any(Dk):
                H += (s[:, None, None] ** k) * Dk[None]
        return H


def _equilibrate(A: np.ndarray, E: np.ndarray, iterations: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Ruiz scaling of the pencil: row and column factors making |A|+|E| entries O(1)."""
    n = A.shape[0]
    r, c = np.ones(n), np.ones(n)
    Mag = np.abs(A) + np.abs(E)
    for _ in range(iterations):
        S = r[:, None] * Mag * c[None, :]
        rm, cm = S.max(axis=1), S.max(axis=0)
        rm[rm == 0] = 1.0
        cm[cm == 0] = 1.0
        r /= np.sqrt(rm)
        c /= np.sqrt(cm)
    # powers of two keep the scaling exact in floating point
    return 2.0 ** np.round(np.log2(r)), 2.0 ** np.round(np.log2(c))


def _time_scale(A: np.ndarray, E: np.ndarray) -> float:
    """A power of two γ ≈ ‖A‖/‖E‖ of the equilibrated pencil (1 when E = 0)."""
    a, e = np.abs(A).max(initial=0.0), np.abs(E).max(initial=0.0)
    if a == 0 or e == 0:
        return 1.0
    return float(2.0 ** np.round(np.log2(a / e)))


def balance_pencil(A: np.ndarray, E: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Row and column scales and a time scale that make the pencil's entries near 1 at once.

    Curtis–Reid scaling in log space, with the time scale as one more unknown: the
    least-squares solution of ``log₂|aᵢⱼ| + ρᵢ + κⱼ = 0`` over the nonzeros of A and
    ``log₂|eᵢⱼ| + ρᵢ + κⱼ + τ = 0`` over those of E, rounded to integers (powers of two
    keep the scaling exact).  Why not Ruiz on ``|A| + |E|`` and then ``γ = ‖A‖/‖E‖``:
    that never trades the time scale against the row and column scales, so a stage pole
    far from the pencil's unit (a 1 GΩ ‖ 1 H stage: |λ| = 1e9 on a pencil whose entries
    are 1) stays a β/α of 1e-9, below the eps^(1/k) splitting of the index-k infinite
    modes around it, and QZ loses it.  The solution is invariant under any change of
    units (row, column or time scaling of the input), so stage values spread over many
    decades are each brought near 1 as far as one time scale allows.

    Returns
    -------
    r, c : ndarray, the row and column factors (powers of two)
    gamma : float, the time scale: the eigenvalues of ``(r A c, γ r E c)`` are λ/γ [rad/s]
    """
    import scipy.sparse as sp
    from scipy.sparse.linalg import lsqr
    n = A.shape[0]
    ia, ja = np.nonzero(A)
    ie, je = np.nonzero(E)
    na, ne = len(ia), len(ie)
    if n == 0 or na + ne == 0:
        return np.ones(n), np.ones(n), 1.0
    rows = np.concatenate([np.arange(na), np.arange(na), na + np.arange(ne), na + np.arange(ne),
                           na + np.arange(ne)])
    cols = np.concatenate([ia, n + ja, ie, n + je, np.full(ne, 2 * n)])
    M = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(na + ne, 2 * n + 1))
    rhs = -np.log2(np.abs(np.concatenate([A[ia, ja], E[ie, je]])))
    # the minimum-norm solution (the scaling has a null space: ρ + 1, κ − 1); it is
    # rounded to integers, so a residual of 1e-6 in log₂ is far below what matters
    x = np.round(lsqr(M, rhs, atol=1e-10, btol=1e-10, iter_lim=50 * (2 * n + 1))[0])
    gamma = float(2.0 ** x[2 * n]) if ne else 1.0
    return 2.0 ** x[:n], 2.0 ** x[n:2 * n], gamma


def structurally_singular(G, C) -> bool:
    """Whether the pencil ``G + sC`` is singular for *every* value of its nonzero entries:
    its sparsity pattern has no perfect matching of equations to unknowns (structural
    rank < n, :func:`scipy.sparse.csgraph.structural_rank`)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import structural_rank
    pattern = sp.csr_matrix((np.asarray(G) != 0) | (np.asarray(C) != 0), dtype=float)
    return structural_rank(pattern) < pattern.shape[0]


def state_space(system: MnaSystem) -> StateSpace:
    """Reduce an MNA system to explicit state space.

    Raises
    ------
    SingularCircuitError
        When the pencil ``G + sC`` is singular for every s (no unique response).
    """
    from .tline import has_lines
    if has_lines(system.netlist):
        from .errors import AnalysisError
        raise AnalysisError("a T line (transmission line) has no state-space form: its "
                            "transfer functions are not rational in s; use .ac or .tran")
    G, C = system.dense()
    n, m = G.shape[0], system.B.shape[1]
    if n and structurally_singular(G, C):
        # no assignment of values makes G + sC regular: decided by a bipartite matching
        # of unknowns to equations, before any numerical threshold enters
        from .diagnostics import explain
        raise explain(system, G + C, "ac")
    A0, E0 = -G, C
    r, c = _equilibrate(A0, E0)
    A = r[:, None] * A0 * c[None, :]
    E = r[:, None] * E0 * c[None, :]
    # time scaling t' = γ t (γ a power of two): the pencil (A, γE) has the circuit's own
    # time scale, so "infinite" (|β| ≤ FINITE_TOL·|α|) is relative to the circuit, and a
    # 1 Ω / 0.1 pF stage (1e13 rad/s) is a finite mode, not an algebraic one
    gamma = _time_scale(A, E)
    E = gamma * E
    Bt = r[:, None] * system.B
    if n == 0:
        z = np.zeros((0, 0))
        return StateSpace(z, np.zeros((0, m)), np.zeros((0, 0)), (np.zeros((0, m)),), z, system)

    def finite(alpha, beta):
        return np.abs(beta) > FINITE_TOL * np.abs(alpha)

    AA, BB, alpha, beta, Q, Z = sla.ordqz(A, E, sort=finite, output="real")
    # singular pencil: α and β both at the rounding level of their own matrix (after the
    # time scaling E may be far from O(1), so the levels are relative, not absolute)
    both_zero = (np.abs(alpha) <= 1e-13 * np.abs(AA).max(initial=0.0)) & \
                (np.abs(beta) <= 1e-13 * np.abs(BB).max(initial=0.0))
    if np.any(both_zero):
        from .diagnostics import explain
        raise explain(system, G + C, "ac")
    k = int(np.count_nonzero(finite(alpha, beta)))
    A11, A12, A22 = AA[:k, :k], AA[:k, k:], AA[k:, k:]
    E11, E12, E22 = BB[:k, :k], BB[:k, k:], BB[k:, k:]
    Bh = Q.T @ Bt
    if 0 < k < n:
        # decouple: A11 X + Y A22 = -A12, E11 X + Y E22 = -E12  (LAPACK tgsyl, L = -Y)
        X, Lm, scale, _, info = sla.lapack.dtgsyl(A11, A22, -A12, E11, E22, -E12)
        if info < 0 or scale == 0:
            raise SingularCircuitError("state-space reduction failed: the finite and infinite "
                                       "modes of the circuit cannot be separated")
        X, Y = X / scale, -Lm / scale
    else:
        X, Y = np.zeros((k, n - k)), np.zeros((k, n - k))
    B1 = Bh[:k] + Y @ Bh[k:]
    B2 = Bh[k:]
    # back to real time: d/dt = γ d/dt'
    As = gamma * np.linalg.solve(E11, A11) if k else np.zeros((0, 0))
    Bs = gamma * np.linalg.solve(E11, B1) if k else np.zeros((0, m))
    Z1, Z2 = Z[:, :k], Z[:, k:]
    P = c[:, None] * Z1
    P2 = c[:, None] * (Z1 @ X + Z2)
    M: list[np.ndarray] = []
    if n - k:
        N = np.linalg.solve(A22, E22)  # nilpotent
        F = -np.linalg.solve(A22, B2)
        scale_ref = max(np.abs(P2 @ F).max(initial=0.0), 1e-300)
        for j in range(n - k):
            Mk = P2 @ F / gamma ** j  # u^(j) in t' is γ^-j times the real-time derivative
            M.append(Mk)
            F = N @ F
            if np.abs(P2 @ F).max(initial=0.0) <= 1e-12 * scale_ref:
                break
    else:
        M.append(np.zeros((n, m)))
    W = (Z1.T - X @ Z2.T) / c[None, :] if k else np.zeros((0, n))
    return StateSpace(As, Bs, P, tuple(M), W, system)
