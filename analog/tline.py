"""Lossless transmission lines (:class:`circuits.tline.TransmissionLine`) in each analysis.

The line's own stamp is its DC form (ngspice's: ``i1 = −i2``, ``v1 − v2 = gmin·Z0·i1``), so
the operating point and ``.sens`` at DC need nothing here.  Two analyses replace its two
branch rows:

* **AC** — the exact chain matrix at every frequency, ``θ = ω·TD``::

      v1 − cos θ · v2 + j Z0 sin θ · i2 = 0
      i1 − j sin θ / Z0 · v2 + cos θ · i2 = 0

  (``i1``, ``i2`` flow into ``n1`` and ``n3``), which at θ = 0 is the DC form;
  :func:`add_ac` adds the difference to ``G + jωC``.
* **Transient** — the method of characteristics (Branin): each port is ``Z0`` in series
  with the wave that left the other port ``TD`` earlier,
  ``v1(t) − Z0 i1(t) = v2(t − TD) + Z0 i2(t − TD)`` and the same with the ports
  swapped.  The delayed waves are read quadratically between accepted points
  (:mod:`analog.tline_history`), never across a corner, which is exact for
  piecewise-linear waves when their corners are time points: so every source corner,
  carried along every path of lines (:func:`delayed_breaks`), is a breakpoint, and no
  step is longer than TD (the delayed time is then always in the past).  The stepping is
  TR-BDF2 under local-error control (:func:`analog.integrators.adaptive_trbdf2`).

The line is not rational in ``s``: ``.pz`` refuses it (as ngspice 39: "Transmission lines
not supported").
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from circuits.tline import TransmissionLine

from .mna import MnaSystem

#: Most time steps a line's delay may force (tstop/TD): beyond, the run is refused.
MAX_LINE_STEPS = 2e6
#: Most delayed breakpoints set (source corners carried along the paths of lines); beyond
#: it the later corners are not time points, and the reads across them not exact.
MAX_DELAYED_BREAKS = 200_000
#: Most lines on a path a corner is followed along (each adds at least the shortest TD).
MAX_PATH_STEPS = 10_000

_CACHE: "weakref.WeakKeyDictionary[MnaSystem, tuple]" = weakref.WeakKeyDictionary()


@dataclass(frozen=True)
class LineRows:
    """Where one line sits in the unknown vector (``None``: ground)."""

    line: TransmissionLine
    n1: int | None
    n2: int | None
    n3: int | None
    n4: int | None
    k1: int
    k2: int

    def wave(self, x: np.ndarray, port: int) -> float:
        """The wave ``v + Z0·i`` leaving the line's interior at ``port`` (1 or 2) [V]."""
        p, n, k = (self.n1, self.n2, self.k1) if port == 1 else (self.n3, self.n4, self.k2)
        v = (x[p] if p is not None else 0.0) - (x[n] if n is not None else 0.0)
        return v + self.line.z0 * x[k]


def has_lines(netlist) -> bool:
    """Whether a netlist holds a T line."""
    return TransmissionLine in netlist.element_types


def lines(system: MnaSystem) -> tuple[LineRows, ...]:
    """The T lines of a system (cached per system)."""
    if not has_lines(system.netlist):
        return ()
    if system not in _CACHE:
        out = []
        for e in system.netlist.elements:
            if isinstance(e, TransmissionLine):
                n1, n2, n3, n4 = (system.node_row(n) for n in e.nodes)
                k1, k2 = (system.branch_row(b) for b in e.branch_names)
                out.append(LineRows(e, n1, n2, n3, n4, k1, k2))
        _CACHE[system] = tuple(out)
    return _CACHE[system]


def _ac_entries(rows: LineRows, w: np.ndarray) -> list[tuple[int, int | None, np.ndarray]]:
    """(row, col, values over ``w``) to add to the DC stamp for the chain matrix."""
    th = w * rows.line.td
    c, s, z0 = np.cos(th), np.sin(th), rows.line.z0
    one_c = 2.0 * np.sin(th / 2) ** 2  # 1 − cos θ without cancellation at small θ
    # the DC stamp's gmin·Z0 is not in ngspice's AC rows (traacld.c): taken out again
    return [(rows.k1, rows.k1, rows.line.dc_resistance + 0 * w),
            (rows.k1, rows.n3, one_c), (rows.k1, rows.n4, -one_c),
            (rows.k1, rows.k2, 1j * z0 * s), (rows.k2, rows.k2, c - 1.0 + 0j),
            (rows.k2, rows.n3, -1j * s / z0), (rows.k2, rows.n4, 1j * s / z0)]


def add_ac(system: MnaSystem, w: np.ndarray, M: np.ndarray) -> None:
    """Add the lines' chain-matrix rows to dense ``M`` (F, n, n) at ``w`` [rad/s]."""
    for rows in lines(system):
        for r, col, vals in _ac_entries(rows, w):
            if col is not None:
                M[:, r, col] += vals


def ac_sparse(system: MnaSystem, w: float):
    """The lines' chain-matrix rows at one ``w`` [rad/s] as a sparse matrix to add."""
    import scipy.sparse as sp

    r, c, v = [], [], []
    for rows in lines(system):
        for row, col, vals in _ac_entries(rows, np.array([w])):
            if col is not None:
                r.append(row)
                c.append(col)
                v.append(vals[0])
    return sp.csr_matrix((v, (r, c)), shape=(system.size, system.size), dtype=complex)


def z0_sensitivity(system: MnaSystem, line: TransmissionLine, w: float, lam: np.ndarray,
                   x: np.ndarray) -> complex:
    """``∂y/∂Z0 = −λᵀ (∂M/∂Z0) x`` of one line at ``w`` [rad/s] (``.sens``'s ``<T>_z0``):
    of the chain-matrix rows only ``j Z0 sin θ`` and ``∓j sin θ / Z0`` hold Z0.  At DC
    (``w = 0``) the line is a lossless wire and the derivative is 0 exactly."""
    rows = next(r for r in lines(system) if r.line is line)
    s, z0 = math.sin(w * line.td), line.z0
    out = lam[rows.k1] * 1j * s * x[rows.k2]
    for col, sign in ((rows.n3, 1.0), (rows.n4, -1.0)):
        if col is not None:
            out += lam[rows.k2] * sign * 1j * s / z0 ** 2 * x[col]
    return -out


def solve_adjoint(system: MnaSystem, freqs: np.ndarray, l: np.ndarray) -> np.ndarray:
    """Rows of ``M(ω)⁻¹`` selected by ``l`` (F, n), ``M = G + jωC`` with the lines' chain
    matrices: the noise analysis's adjoint (its transposed system cannot carry them)."""
    w = 2.0 * np.pi * np.asarray(freqs, dtype=float)
    out = np.empty((len(w), system.size), dtype=complex)
    if system.is_sparse:
        import scipy.sparse.linalg as spla
        for k, wk in enumerate(w):
            M = system.G + 1j * wk * system.C + ac_sparse(system, wk)
            out[k] = spla.splu(M.T.tocsc()).solve(l.astype(complex))
        return out
    G, C = system.dense()
    for a in range(0, len(w), 64):
        ws = w[a:a + 64]
        M = G[None, :, :] + 1j * ws[:, None, None] * C[None, :, :]
        add_ac(system, ws, M)
        rhs = np.broadcast_to(l.astype(complex)[:, None], (len(ws), system.size, 1))
        out[a:a + len(ws)] = np.linalg.solve(np.swapaxes(M, 1, 2), rhs)[..., 0]
    return out


def refuse_pz(circuit) -> None:
    """``.pz`` of a circuit with a T line: refused, as ngspice 39 refuses it."""
    for e in circuit.elements:
        if isinstance(e, TransmissionLine):
            from .errors import AnalysisError
            raise AnalysisError(f"{e.loc.path}:{e.loc.line}:{e.loc.col}: .pz: {e.name} is a "
                                "transmission line, whose transfer functions are not rational "
                                "in s (no finite set of poles and zeros; ngspice 39 also "
                                "refuses: 'Transmission lines not supported'); use .ac")


# --------------------------------------------------------------------------- transient
def _components(system: MnaSystem) -> Callable[[str], int | None]:
    """``comp(node)``: which part of the circuit a node is in once the T lines are cut
    (``None``: ground).  A corner in a node's waveform is a corner of every node of its
    part at the same instant; only a line carries it on, ``TD`` later.  Ground holds
    no wave, so it joins nothing; an element joins all its nodes and those of the
    elements whose currents it reads (F, H, K, POLY)."""
    parent: dict[str, str] = {}

    def find(a: str) -> str:
        while parent.setdefault(a, a) != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    def join(nodes) -> None:
        live = [n for n in nodes if system.node_row(n) is not None]
        for a in live[1:]:
            parent[find(a)] = find(live[0])

    by_name = {e.name.lower(): e for e in system.netlist.elements}
    for e in system.netlist.elements:
        if isinstance(e, TransmissionLine):
            join(e.nodes[:2])  # each port's two nodes carry the port's one current
            join(e.nodes[2:])
            continue
        ctrl = [n for c in e.controls() if c.lower() in by_name for n in by_name[c.lower()].nodes]
        join(tuple(e.nodes) + tuple(ctrl))
    return lambda n: find(n) if system.node_row(n) is not None else None


def delayed_breaks(system: MnaSystem, spec, breaks: np.ndarray) -> np.ndarray:
    """The sources' corners carried through the graph of lines, up to ``tstop`` [s].

    A corner at time ``t`` in a part of the circuit (:func:`_components`) reaches the
    other port of every line at that part at ``t + TD`` and, reflected, both ports at
    each further ``TD``: so corners arrive at every sum of the delays along a path of
    lines (``TD1 + TD2``, ``2·TD1 + TD2``, …).  t = 0 is a corner everywhere (the start).
    The sets are grown a path step at a time until nothing new arrives before ``tstop``,
    at most :data:`MAX_DELAYED_BREAKS` corners in all (earliest first): beyond, the
    later corners are not time points and the reads across them are no longer exact.
    """
    from .waveforms import breakpoints

    tstop = spec.tstop
    comp = _components(system)
    known: dict[object, np.ndarray] = {}

    def seed(c, times) -> None:
        if c is not None:
            known[c] = np.concatenate([known.get(c, np.zeros(0)), times])
    edges = []
    for r in lines(system):
        a = next((comp(n) for n in r.line.nodes[:2] if comp(n) is not None), None)
        b = next((comp(n) for n in r.line.nodes[2:] if comp(n) is not None), None)
        if a is not None and b is not None:
            edges.append((a, b, r.line.td))
            seed(a, np.zeros(1))
            seed(b, np.zeros(1))
    for name in system.inputs:
        src = system.source(name)
        corners = breakpoints(src, spec.tstep, tstop)
        for n in src.nodes:
            seed(comp(n), corners[(corners >= 0) & (corners < tstop)])
    quantum = 1e-12 * tstop  # corners this close are one
    keys = {c: np.unique(np.round(v / quantum)) for c, v in known.items()}
    for a, b, _ in edges:
        keys.setdefault(a, np.zeros(0))
        keys.setdefault(b, np.zeros(0))
    frontier = {c: k * quantum for c, k in keys.items()}
    budget = MAX_DELAYED_BREAKS
    out = [np.asarray(breaks, dtype=float)]
    for _ in range(MAX_PATH_STEPS):
        arrive: dict[object, list[np.ndarray]] = {}
        for a, b, td in edges:
            count = math.floor(tstop / td)
            for src, dst in ((a, b), (b, a)):
                f = frontier.get(src)
                if f is None or not len(f):
                    continue
                k = np.arange(1, min(count, budget // len(f) + 1) + 1)
                # odd multiples of TD reach the far port, even ones (reflected) this one
                t = (f[:, None] + td * k[None, :]).ravel()
                odd = np.tile(k % 2 == 1, len(f))
                arrive.setdefault(dst, []).append(t[odd & (t < tstop)])
                arrive.setdefault(src, []).append(t[~odd & (t < tstop)])
        frontier = {}
        for c, parts in arrive.items():
            t = np.concatenate(parts)
            key = np.round(t / quantum)
            fresh = ~np.isin(key, keys[c])
            key, first = np.unique(key[fresh], return_index=True)  # earliest first
            key, t = key[:budget], t[fresh][first][:budget]
            if len(t):
                frontier[c] = t
                keys[c] = np.union1d(keys[c], key)
                out.append(t)
                budget -= len(t)
        if not frontier or budget <= 0:
            break
    return np.concatenate(out)


def line_grid(system: MnaSystem, spec, method: str, breaks: np.ndarray):
    """``(method, spec, breakpoints)`` of a transient with T lines: the stepping method
    (only it can hold a delay), the step limited to the shortest TD (the delayed time is
    then always in the past) and the delayed corners (:func:`delayed_breaks`)."""
    if method not in ("auto", "adaptive"):
        from .errors import AnalysisError
        raise AnalysisError(f"transient method '{method}' cannot hold the delay of a T line "
                            "(transmission line): use --method adaptive (the default "
                            "'auto' chooses it)")
    shortest = min(lines(system), key=lambda r: r.line.td).line
    td = shortest.td
    if spec.tstop / td > MAX_LINE_STEPS:
        from .errors import AnalysisError
        loc = shortest.loc
        raise AnalysisError(f"{loc.path}:{loc.line}:{loc.col}: {shortest.name}: TD = {td:g} s "
                            f"is {spec.tstop / td:.3g} times shorter than the run "
                            f"(tstop = {spec.tstop:g} s), and no step may be longer than TD: "
                            f"more than {MAX_LINE_STEPS:.0e} steps; shorten the .tran or "
                            "model the line as a wire (a 0 V source) if its delay does not "
                            "matter")
    return ("adaptive", replace(spec, tmax=min(spec.tmax or td, td)),
            delayed_breaks(system, spec, breaks))


def step_lines(system: MnaSystem, L: np.ndarray, x0: np.ndarray, t: np.ndarray,
               source: Callable[[int, float], np.ndarray], rtol: float, atol: np.ndarray,
               uic: bool, breaks: np.ndarray) -> np.ndarray:
    """Outputs ``L x`` at ``t`` of a circuit with T lines, by adaptive TR-BDF2 with the
    method of characteristics.

    TR-BDF2's error control sees the circuit, not the history: the quadratic read of a
    delayed wave errs by ``h³/(9√3)·|w'''|`` between time points
    (:mod:`analog.tline_history`).  So each step is also held to that read error,
    estimated from the four newest waves (third differences, except across a
    breakpoint, where a corner is exact): ``rtol`` of each wave's range plus the node
    tolerance (waves are volts), through the integrator's ``check``.
    """
    from .integrators import adaptive_trbdf2

    marks = np.unique(np.append(np.asarray(breaks, dtype=float), 0.0))  # t = 0: a corner
    stepped, delayed, check, accept = characteristics(system, source, t, x0, uic, marks,
                                                      rtol, float(np.max(atol)))
    y, _ = adaptive_trbdf2(stepped, L, x0, t, delayed, rtol, atol, accept, check)
    return y


def _wave_map(rows: tuple[LineRows, ...]) -> Callable[[np.ndarray], np.ndarray]:
    """``wave(x)``: the waves ``v + Z0 i`` (2·lines,) leaving both ports of every line,
    in the order the ports read them (port 2's, then port 1's: three gathers; a ground
    node reads as 0 through a zero sign)."""
    pos, neg, br, z0 = [], [], [], []
    for q in rows:
        for p, m, k in ((q.n3, q.n4, q.k2), (q.n1, q.n2, q.k1)):
            pos.append(p)
            neg.append(m)
            br.append(k)
            z0.append(q.line.z0)
    s_p = np.array([p is not None for p in pos], dtype=float)
    s_n = np.array([m is not None for m in neg], dtype=float)
    pi = np.array([p or 0 for p in pos])
    ni = np.array([m or 0 for m in neg])
    ki, zz = np.array(br), np.array(z0)

    def wave(x: np.ndarray) -> np.ndarray:
        return s_p * x[pi] - s_n * x[ni] + zz * x[ki]
    return wave


def characteristics(system: MnaSystem, source: Callable[[int, float], np.ndarray],
                    t: np.ndarray, x0: np.ndarray, uic: bool, marks: np.ndarray,
                    rtol: float, atol: float):
    """The system, inputs and step hooks of the method of characteristics.

    Returns the system with each line's rows in transient form (``v1 − Z0 i1 = E1``) and
    two more input columns per line (``E1``, ``E2``), a ``source(k, f)`` that appends the
    delayed waves to the circuit's inputs, ``check(t, x)``, the read error of a
    candidate step over its tolerance (``rtol`` of each wave's range plus ``atol`` [V]),
    and ``accept(t, x)``, which records each step in the history
    (:class:`analog.tline_history.WaveHistory`, ``marks`` its corners).
    With ``uic`` the waves before t = 0 come from the lines' ``IC=`` (as ngspice 39:
    ``E1 = v2 + Z0·i2`` of the IC), else from the operating point ``x0``.
    """
    import scipy.sparse as sp

    from .tline_history import WaveHistory

    rows = lines(system)
    n, m = system.size, system.B.shape[1]
    r, c, v = [], [], []
    for q in rows:
        z0 = q.line.z0
        # row k1 from v1 − v2 = gmin·Z0·i1 to v1 − Z0 i1; row k2 from i1 + i2 = 0 to v2 − Z0 i2
        for row, col, val in ((q.k1, q.n3, 1.0), (q.k1, q.n4, -1.0),
                              (q.k1, q.k1, q.line.dc_resistance - z0),
                              (q.k2, q.k1, -1.0), (q.k2, q.k2, -1.0 - z0),
                              (q.k2, q.n3, 1.0), (q.k2, q.n4, -1.0)):
            if col is not None:
                r.append(row)
                c.append(col)
                v.append(val)
    dG = sp.csr_matrix((v, (r, c)), shape=(n, n))
    G = (system.G + dG).tocsr() if system.is_sparse else system.G + dG.toarray()
    B = np.zeros((n, m + 2 * len(rows)))
    B[:, :m] = system.B
    for j, q in enumerate(rows):
        B[q.k1, m + 2 * j] = 1.0
        B[q.k2, m + 2 * j + 1] = 1.0
    names = tuple(f"{q.line.name}#e{p}" for q in rows for p in (1, 2))
    stepped = replace(system, G=G, B=B, inputs=system.inputs + names)
    wave = _wave_map(rows)
    if uic:
        w0 = np.array([[q.line.ic[2] + q.line.z0 * q.line.ic[3],
                        q.line.ic[0] + q.line.z0 * q.line.ic[1]] for q in rows]).ravel()
    else:
        w0 = wave(x0)
    hist = WaveHistory(w0, np.array([q.line.td for q in rows]), marks, rtol, atol)
    u = np.empty(m + 2 * len(rows))

    def delayed(k: int, f: float) -> np.ndarray:
        tau = t[k] + f * (t[k + 1] - t[k]) if f else t[k]
        u[:m] = source(k, f)
        u[m:] = hist.at(tau)
        return u

    last = [None, None]  # the waves of the step just checked: accept reuses them

    def check(tk: float, x: np.ndarray) -> float:
        last[0], last[1] = x, wave(x)
        return hist.read_ratio(tk, last[1])

    def accept(tk: float, x: np.ndarray) -> None:
        hist.accept(tk, last[1] if last[0] is x else wave(x))

    return stepped, delayed, check, accept
