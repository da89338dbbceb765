"""AC small-signal analysis: solve ``(G + jωC) X = B U`` over a frequency grid."""
from __future__ import annotations

from typing import Sequence

import numpy as np

from circuits import AcSpec, Netlist, Probe

from .defaults import (
    AC_CHUNK,
    AUTO_RTOL,
    LU_FIXED,
    LU_PER_NNZ,
    MODAL_ALWAYS_BELOW,
    MODAL_COND_LIMIT,
    MODAL_N3,
    SPARSE_SOLVE_ABOVE,
)
from .diagnostics import explain
from .mna import MnaSystem, assemble, is_nonlinear, small_signal_system
from .results import AcResult
from .sweep import reltol_of, sweep_frequencies


def ac(circuit: Netlist | MnaSystem, freqs: np.ndarray | AcSpec | None = None,
       u: np.ndarray | None = None, method: str = "auto",
       probes: Sequence[Probe | str] | None = None) -> AcResult:
    """AC analysis.

    Parameters
    ----------
    circuit : Netlist or MnaSystem
        The circuit (assembled on the fly when a netlist is given).
    freqs : array_like [Hz], AcSpec, or None
        The frequency grid; by default the netlist's first ``.ac`` card.
    u : array_like, complex, optional
        Input phasors, one per source in ``system.inputs``; by default the
        sources' ``AC mag phase`` values.
    method : {"auto", "modal", "direct"}
        ``modal``: exact state-space form per independent block, evaluated in
        modal coordinates (fast; blocks with identical matrices are reduced once);
        ``direct``: solve ``G + jωC`` at every frequency; ``auto``: modal, checked
        pointwise against direct solves at the sweep's ends and where the most
        attenuated outputs are smallest, falling back to direct when any output
        differs by more than :data:`AUTO_RTOL` or the modal basis is ill-conditioned
        (``result.method`` says which was used).
    probes : sequence of Probe or str, optional
        Compute only these outputs (``v(a)``, ``v(a,b)``, ``i(V1)``); by default
        every node voltage and branch current (``result.x``).

    Returns
    -------
    AcResult

    Raises
    ------
    SingularCircuitError
        When ``G + jωC`` is singular at some frequency, with the reason.
    """
    system = circuit if isinstance(circuit, MnaSystem) else assemble(circuit)
    if system.operating_point is None and is_nonlinear(system.netlist):
        # about the DC operating point: G + ∂f/∂x, C + ∂q/∂x (analog.nonlinear.system)
        from .nonlinear.op import small_signal
        system = small_signal(system)[0]
    system = small_signal_system(system)
    if freqs is None:
        specs = [a for a in system.netlist.analyses if isinstance(a, AcSpec)]
        if not specs:
            raise ValueError("no .ac card in the netlist and no frequencies given")
        freqs = specs[0]
    if isinstance(freqs, AcSpec):
        freqs = sweep_frequencies(freqs.sweep, freqs.points, freqs.fstart, freqs.fstop, "ac",
                                  reltol_of(system.netlist))
    freqs = np.atleast_1d(np.asarray(freqs, dtype=float))
    uu = system.ac_vector() if u is None else np.asarray(u, dtype=complex)
    plist = [p if isinstance(p, Probe) else Probe.from_text(p) for p in probes] if probes else None
    L = system.output_matrix([Probe(p.quantity, p.args) for p in plist]) if plist else None
    if method not in ("auto", "modal", "direct"):
        raise ValueError(f"unknown AC method {method!r} (known: auto, modal, direct)")
    y, used = None, "direct"
    from .tline import lines
    if lines(system):  # a T line is not rational in s: no state-space form (analog.tline)
        if method == "modal":
            raise ValueError("the modal AC method needs a rational circuit; a T line "
                             "(transmission line) is not: use method='direct'")
        method = "direct"
    if method == "auto" and not _modal_pays(system, len(freqs)):
        method = "direct"
    if method in ("auto", "modal"):
        y = _modal(system, freqs, uu, L, strict=method == "modal", verify=method == "auto")
        used = "modal"
    if y is None:
        used = "direct"
        y = solve_ac(system, freqs, system.B @ uu, L)
    if plist is None:
        return AcResult(freqs, y, system, method=used)
    return AcResult(freqs, None, system, {Probe(p.quantity, p.args).text: y[:, k]
                                          for k, p in enumerate(plist)}, method=used)


def _modal_pays(system: MnaSystem, n_freqs: int) -> bool:
    """Whether the modal path is expected to be cheaper than direct solves at
    ``n_freqs`` points (see :data:`MODAL_N3`): structure, not timing, decides.  A circuit
    on the banded path is judged by its band (the LU fills at most ``ldab`` entries a
    column: no factorisation is needed to know); any other by the fill of one
    factorisation of ``G + jC`` (ω = 1 rad/s)."""
    n = system.size
    if n <= MODAL_ALWAYS_BELOW:
        return True
    band = _band(system)
    if band is not None:
        nnz = n * band.ldab
    else:
        import scipy.sparse as sp
        import scipy.sparse.linalg as spla
        G, C = (system.G, system.C) if system.is_sparse else (sp.csr_matrix(system.G),
                                                             sp.csr_matrix(system.C))
        try:
            lu = spla.splu((G + 1j * C).tocsc())
            nnz = lu.L.nnz + lu.U.nnz
        except RuntimeError:  # singular at that frequency: let the paths themselves decide
            return True
    direct = n_freqs * (LU_FIXED + LU_PER_NNZ * nnz)
    modal = MODAL_N3 * n ** 3 + 24 * (LU_FIXED + LU_PER_NNZ * nnz)  # + its verification
    return modal < direct


def _band(system: MnaSystem):
    """The :func:`analog.banded.plan` of a circuit that direct solves would take on the
    banded path (sparse-solve sized, no T line), else None."""
    if not (system.is_sparse or system.size > SPARSE_SOLVE_ABOVE):
        return None
    from .tline import lines
    if lines(system):  # T lines add stamps of their own
        return None
    return system.band


def _verified(system: MnaSystem, freqs: np.ndarray, H: np.ndarray, sel: np.ndarray,
              max_checks: int = 24) -> bool:
    """Check a block's modal transfer ``H`` (F, p, m) pointwise against direct solves at
    the sweep's ends and where the most attenuated entries are smallest (where a
    reduced model loses relative accuracy first)."""
    mag = np.abs(H).reshape(len(freqs), -1)
    peak = mag.max(axis=0)
    live = np.flatnonzero(peak > 0)
    if not len(live):
        return True
    depth = mag[:, live].min(axis=0) / peak[live]
    worst = live[np.argsort(depth)[: max_checks - 2]]
    idx = np.unique(np.concatenate([[0, len(freqs) - 1], np.argmin(mag[:, worst], axis=0)]))
    ref = solve_ac(system, freqs[idx], system.B.astype(complex))  # (k, n, m)
    ref = np.einsum("pn,knm->kpm", sel, ref).reshape(len(idx), -1)
    floor = 1e-13 * peak[None, :]  # below this an entry is zero to working precision
    err = np.abs(H.reshape(len(freqs), -1)[idx] - ref) / np.maximum(np.abs(ref), floor + 1e-300)
    return bool(np.all(err <= AUTO_RTOL))


def _modal(system: MnaSystem, freqs: np.ndarray, u: np.ndarray, L: np.ndarray | None,
           strict: bool, verify: bool = False) -> np.ndarray | None:
    """Outputs ``L x(jω)`` (every unknown when L is None) from the exact state-space
    form, block by block; None if not applicable.  Blocks with identical matrices
    share one reduction."""
    from .blocks import split
    from .statespace import state_space

    full = L is None
    x = np.zeros((len(freqs), system.size if full else L.shape[0]), dtype=complex)
    reduced: dict[str, object] = {}
    try:
        for block in split(system):
            if not len(block.inputs):
                continue
            Lb = None if full else L[:, block.rows]
            rows = block.rows if full else np.flatnonzero(np.any(Lb != 0, axis=1))
            if not len(rows):
                continue
            if block.key not in reduced:
                ss = state_space(block.system)
                if ss.order and not ss.modal[3] < MODAL_COND_LIMIT:
                    raise ArithmeticError("ill-conditioned modal basis")
                reduced[block.key] = (ss, {})
            ss, cache = reduced[block.key]
            sel = np.eye(block.system.size) if full else Lb[rows]
            key = "full" if full else sel.tobytes()
            if key not in cache:
                H = ss.transfer(freqs, sel)  # (F, p_b, m_b)
                if verify and not _verified(block.system, freqs, H, sel):
                    return None
                cache[key] = H
            x[:, rows] += cache[key] @ u[block.inputs]
    except ArithmeticError:
        if strict:
            raise
        return None
    if not np.all(np.isfinite(x)):
        if strict:
            raise explain(system, system.G, "ac")
        return None
    return x


def solve_ac(system: MnaSystem, freqs: np.ndarray, rhs: np.ndarray,
             L: np.ndarray | None = None) -> np.ndarray:
    """Solve ``(G + j2πf C) x = rhs`` for every frequency; rhs of shape (n,) or (n, k).

    Returns shape (F, n) or (F, n, k); with an output matrix ``L`` (p, n), only the
    outputs ``L x``: shape (F, p) or (F, p, k).
    """
    w = 2.0 * np.pi * np.asarray(freqs, dtype=float)
    if system.is_sparse or system.size > SPARSE_SOLVE_ABOVE:
        return _solve_sparse(system, w, rhs, L)
    from .tline import add_ac, lines
    lines_ = lines(system)
    G, C = system.dense()
    vector = rhs.ndim == 1
    R = rhs[:, None] if vector else rhs
    out = np.empty((len(w),) + R.shape, dtype=complex)
    for start in range(0, len(w), AC_CHUNK):
        ws = w[start:start + AC_CHUNK]
        M = G[None, :, :] + 1j * ws[:, None, None] * C[None, :, :]
        if lines_:
            add_ac(system, ws, M)
        try:
            out[start:start + len(ws)] = np.linalg.solve(M, np.broadcast_to(R, (len(ws),) + R.shape))
        except np.linalg.LinAlgError:
            bad = _first_singular(M)
            raise explain(system, M[bad], "ac") from None
    if not np.all(np.isfinite(out)):
        raise explain(system, G + 1j * w[0] * C, "ac")
    if L is not None:
        out = np.einsum("pn,fnk->fpk", L, out)
    return out[..., 0] if vector else out


def _first_singular(M: np.ndarray) -> int:
    for k in range(M.shape[0]):
        if np.linalg.matrix_rank(M[k]) < M.shape[1]:
            return k
    return 0


def _solve_sparse(system: MnaSystem, w: np.ndarray, rhs: np.ndarray,
                  L: np.ndarray | None) -> np.ndarray:
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from .banded import solve_pencil
    from .tline import ac_sparse, lines
    G, C = sp.csr_matrix(system.G, dtype=complex), sp.csr_matrix(system.C, dtype=complex)
    lines_ = lines(system)
    band = _band(system)
    if band is not None:  # narrow after RCM: banded LU, no symbolic analysis per point
        out, bad = solve_pencil(band, G, C, w, rhs, L)
        if bad < 0:
            return out
        raise explain(system, (G + 1j * w[bad] * C).tocsc(), "ac")
    R = rhs.astype(complex)
    out = np.empty((len(w),) + ((system.size,) if L is None else (L.shape[0],)) + rhs.shape[1:],
                   dtype=complex)
    for k, wk in enumerate(w):
        M = (G + 1j * wk * C + (ac_sparse(system, wk) if lines_ else 0)).tocsc()
        try:
            lu = spla.splu(M)
        except RuntimeError:
            raise explain(system, M, "ac") from None
        x = lu.solve(R)
        out[k] = x if L is None else L @ x
    return out
