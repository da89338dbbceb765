"""DC operating point: ``G x = B u_dc`` (capacitors open, inductors short)."""
from __future__ import annotations

import numpy as np

from circuits import Netlist

from .defaults import RCOND_SINGULAR, RELAX_DENSE_LIMIT, RELAX_TOL
from .diagnostics import explain
from .mna import MnaSystem, assemble, is_nonlinear
from .results import OpResult


def op(circuit: Netlist | MnaSystem, u: np.ndarray | None = None) -> OpResult:
    """DC operating point.

    Parameters
    ----------
    circuit : Netlist or MnaSystem
    u : array_like, optional
        Source values [V or A] in ``system.inputs`` order; by default each
        source's DC value (or its waveform at t = 0, as ngspice).

    Raises
    ------
    SingularCircuitError
        E.g. a node reached only through capacitors ("no DC path to ground").
    ConvergenceError
        A nonlinear circuit (:mod:`analog.nonlinear.op`) without a DC solution found.
    """
    system = circuit if isinstance(circuit, MnaSystem) else assemble(circuit)
    if is_nonlinear(system.netlist):  # diodes, switches, B sources: Newton (ngspice's CKTop)
        from .nonlinear.op import op as nonlinear_op
        return nonlinear_op(system, u)
    uu = system.dc_vector() if u is None else np.asarray(u, dtype=float)
    return OpResult(solve_dc(system, system.B @ uu, "op"), system)


def solve_dc(system: MnaSystem, rhs: np.ndarray, analysis: str = "op") -> np.ndarray:
    """Solve ``G x = rhs``; raise :class:`SingularCircuitError` naming the cause.

    A loop of inductors (springs) or a node reached only through capacitors
    (inerters, masses) leaves ``G`` singular although the circuit is sound: the
    loop current or the island's voltage is not fixed at DC.  Those directions
    (found by the topology checks of :func:`circuits.graph.check`, which warn about
    them) get the *relaxed* state: for every left null vector ``ℓ`` of ``G`` the
    conserved quantity ``ℓᵀ C x`` — the flux around the loop, the net charge on the
    island's capacitors — is zero, as in a circuit brought from rest to its DC
    sources.  A DC source that drives such a loop or island has no DC solution.
    """
    if system.size == 0:
        return np.zeros(0)
    if system.is_sparse:
        try:
            import scipy.sparse.linalg as spla
            return spla.splu(system.G.tocsc()).solve(rhs)
        except RuntimeError:
            if system.size > RELAX_DENSE_LIMIT:
                raise explain(system, system.G, analysis) from None
        G, C = system.G.toarray(), system.C.toarray()
    else:
        G, C = system.G, system.C
    # MNA rows mix units (1e-12 S leaks beside 1e4 S shunts): decide the rank, and solve, on
    # the equilibrated matrix R·G·K, whose rows and columns each peak in [0.5, 1]
    r, k = _equilibration(G)
    Gs = r[:, None] * G * k[None, :]
    U, s, Vh = np.linalg.svd(Gs)
    if s[-1] > RCOND_SINGULAR * s[0]:
        return k * np.linalg.solve(Gs, r * rhs)
    return _relaxed(system, G, C, (U, s, Vh), r, k, rhs, analysis)


def _equilibration(G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row then column scalings (powers of 2, so exact) that bring each row's and each
    column's largest entry of ``G`` into [0.5, 1]; all-zero rows and columns keep 1."""
    def power2(m: np.ndarray) -> np.ndarray:
        out = np.ones_like(m)
        nz = m > 0
        out[nz] = 2.0 ** -np.ceil(np.log2(m[nz]))
        return out

    a = np.abs(G)
    r = power2(a.max(axis=1, initial=0.0))
    k = power2((r[:, None] * a).max(axis=0, initial=0.0))
    return r, k




def _relaxed(system, G, C, svd, r, k, rhs, analysis: str) -> np.ndarray:
    """The relaxed DC solution of a structurally singular ``G`` (see :func:`solve_dc`).

    ``svd`` is that of the equilibrated ``Gs = R·G·K``: left null vectors of ``G`` are
    ``ℓ = R·ℓs``, right ones ``K·ns``, and ``x = K·Gs⁺·R·b`` solves ``G x = b`` on the range."""
    from circuits.graph import check, relaxed_directions

    diags = check(system.netlist, analysis)
    if any(d.severity == "error" for d in diags):
        raise explain(system, G, analysis)
    m = len(relaxed_directions(diags))
    U, s, Vh = svd
    n = len(s)
    # the structural count of undetermined directions must match a clear numerical gap
    gap = (m == n and s[0] == 0.0) or (0 < m < n and s[n - m - 1] > RCOND_SINGULAR * s[0] >= s[n - m])
    if not gap:
        raise explain(system, G, analysis)
    rb = r * rhs
    if np.abs(U[:, n - m:].T @ rb).max() > RELAX_TOL * max(np.linalg.norm(rb), 1e-300):
        raise explain(system, G, analysis)  # a DC source drives the loop or the island
    L = r[:, None] * U[:, n - m:]
    N = k[:, None] * Vh[n - m:].T
    x = k * (Vh[:n - m].T @ ((U[:, :n - m].T @ rb) / s[:n - m]))
    M = L.T @ C @ N
    if np.linalg.cond(M) > 1.0 / RCOND_SINGULAR:  # singular at every frequency, not just DC
        raise explain(system, G, analysis)
    return x - N @ np.linalg.solve(M, L.T @ C @ x)


