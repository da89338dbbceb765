"""Modified nodal analysis: a netlist → the descriptor system ``G x + C dx/dt = B u``.

Unknowns ``x``: node voltages (ground excluded) in order of first appearance,
then one branch current per V, E, H and L element, in element order.  Inputs
``u``: one column per independent source, named by the source.  Elements stamp
themselves through :class:`MnaStamper`, the implementation of the public
:class:`circuits.elements.Stamper` protocol.

Sign conventions (SPICE): KCL rows sum currents *leaving* a node; a branch
current flows from the element's first node through it to the second; ``i(V1)``
is the current into V1's ``+`` terminal.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from itertools import chain
from typing import Sequence

import numpy as np
import scipy.sparse as sp

from circuits import GROUND, Netlist, Probe
from circuits.elements import Pulse, Resistor, Source
from circuits.temperature import DEFAULT_CELSIUS, circuit_temperature

from .defaults import SPARSE_THRESHOLD


class MnaStamper:
    """Collects stamps as COO triplets (local to one :func:`assemble` call)."""

    def __init__(self, nodes: Sequence[str], branches: Sequence[str], sources: Sequence[str],
                 small_signal: bool = False, temp: float = DEFAULT_CELSIUS,
                 tnom: float = DEFAULT_CELSIUS):
        self.small_signal = small_signal
        self.temp, self.tnom = temp, tnom  # [°C]: the elements' tc1/tc2 and thermal noise
        self.node_index = {n: i for i, n in enumerate(nodes)}
        offset = len(nodes)
        self.branch_index = {b.lower(): offset + i for i, b in enumerate(branches)}
        self.source_index = {s.lower(): i for i, s in enumerate(sources)}
        self.g: list[tuple[int, int, float]] = []
        self.c: list[tuple[int, int, float]] = []
        self.b: list[tuple[int, int, float]] = []
        self.noise: list[tuple[int | None, int | None, float, str]] = []

    def node(self, name: str) -> int | None:
        return None if name == GROUND else self.node_index[name]

    def branch(self, element: str) -> int:
        return self.branch_index[element.lower()]

    def add_g(self, row: int | None, col: int | None, value: float) -> None:
        if row is not None and col is not None and value != 0.0:
            self.g.append((row, col, value))

    def add_c(self, row: int | None, col: int | None, value: float) -> None:
        if row is not None and col is not None and value != 0.0:
            self.c.append((row, col, value))

    def add_b(self, row: int | None, source: str, value: float) -> None:
        if row is not None and value != 0.0:
            self.b.append((row, self.source_index[source.lower()], value))

    def add_noise(self, row_p: int | None, row_n: int | None, psd: float, element: str) -> None:
        self.noise.append((row_p, row_n, psd, element))


@dataclass(frozen=True, eq=False)
class MnaSystem:
    """The assembled descriptor system of a netlist.

    Attributes
    ----------
    G, C : ndarray or scipy.sparse.csr_matrix, shape (n, n)
        Static and dynamic matrices: ``G x + C dx/dt = B u``.
    B : ndarray, shape (n, m)
        Input matrix; column ``j`` belongs to source ``inputs[j]`` (unit value).
    nodes : tuple of str
        Node names of the first ``len(nodes)`` unknowns [V].
    branches : tuple of str
        Element names owning the remaining unknowns (branch currents) [A].
    inputs : tuple of str
        Independent sources in column order.
    noise_sources : tuple
        ``(row_p, row_n, psd [A²/Hz one-sided], element)`` thermal-noise currents.
    netlist : Netlist
        What was assembled.
    small_signal : bool
        Whether G holds the small-signal values (a resistor's ``ac=``) of the AC and
        noise analyses; see :func:`small_signal_system`.
    temp, tnom : float
        The circuit temperature and the nominal one [°C] it was stamped at.
    operating_point : ndarray or None
        For a nonlinear netlist's small-signal system, the DC solution [V, A] its ``G``
        and ``C`` were linearised about (:func:`analog.nonlinear.system.linearised`).
    """

    G: np.ndarray | sp.csr_matrix
    C: np.ndarray | sp.csr_matrix
    B: np.ndarray
    nodes: tuple[str, ...]
    branches: tuple[str, ...]
    inputs: tuple[str, ...]
    noise_sources: tuple[tuple[int | None, int | None, float, str], ...]
    netlist: Netlist = field(repr=False)
    small_signal: bool = False
    temp: float = DEFAULT_CELSIUS
    tnom: float = DEFAULT_CELSIUS
    operating_point: np.ndarray | None = field(default=None, repr=False)

    @property
    def size(self) -> int:
        return self.B.shape[0]

    @property
    def is_sparse(self) -> bool:
        return sp.issparse(self.G)

    @cached_property
    def band(self):
        """The :func:`analog.banded.plan` of the pattern of ``G`` and ``C`` (reverse
        Cuthill–McKee and the band it leaves), or None when that band is too wide;
        computed once per system."""
        from .banded import plan
        G, C = (self.G, self.C) if self.is_sparse else (sp.csr_matrix(self.G),
                                                        sp.csr_matrix(self.C))
        return plan(abs(G) + abs(C))

    @cached_property
    def _rows(self) -> tuple[dict[str, int], dict[str, int]]:
        offset = len(self.nodes)
        return ({n: i for i, n in enumerate(self.nodes)},
                {b.lower(): offset + i for i, b in enumerate(self.branches)})

    def node_row(self, node: str) -> int | None:
        """Index of a node voltage (None for ground); KeyError names the node."""
        node = node.lower()
        if node in (GROUND, "gnd"):
            return None
        try:
            return self._rows[0][node]
        except KeyError:
            raise KeyError(f"no node '{node}' in the circuit") from None

    def branch_row(self, element: str) -> int:
        """Index of the branch current of a V, E, H or L element."""
        try:
            return self._rows[1][element.lower()]
        except KeyError:
            raise KeyError(f"'{element}' has no branch current (only V, E, H and L "
                           "elements do)") from None

    def output_matrix(self, probes: Sequence[Probe]) -> np.ndarray:
        """Rows ``L`` with ``y = L x`` for ``v(a)``, ``v(a,b)``, ``i(X)`` probes."""
        out = np.zeros((len(probes), self.size))
        for k, p in enumerate(probes):
            if p.quantity == "v":
                a = self.node_row(p.args[0])
                if a is not None:
                    out[k, a] += 1.0
                if len(p.args) > 1:
                    b = self.node_row(p.args[1])
                    if b is not None:
                        out[k, b] -= 1.0
            elif p.quantity == "i":
                out[k, self.branch_row(p.args[0])] = 1.0
            else:
                raise ValueError(f"{p.text} is not a node voltage or branch current")
        return out

    def dense(self) -> tuple[np.ndarray, np.ndarray]:
        """``(G, C)`` as dense arrays."""
        if self.is_sparse:
            return self.G.toarray(), self.C.toarray()
        return self.G, self.C

    def source(self, name: str) -> Source:
        """The independent source element called ``name``."""
        return self._sources[name.lower()]

    @cached_property
    def _sources(self) -> dict[str, Source]:
        # the sources alone: the netlist's index of every element costs 0.17 s at 100 000
        return {e.name.lower(): e for e in self.netlist.elements if isinstance(e, Source)}

    def ac_vector(self) -> np.ndarray:
        """Complex input phasors from the sources' ``AC mag phase`` fields."""
        u = np.zeros(len(self.inputs), dtype=complex)
        for j, name in enumerate(self.inputs):
            s = self.source(name)
            u[j] = s.ac_mag * np.exp(1j * np.deg2rad(s.ac_phase))
        return u

    def dc_vector(self) -> np.ndarray:
        """Input values for the DC operating point (``DC`` or the waveform at t = 0).

        A PULSE without ``DC`` is evaluated at t = 0 as ngspice 39's ``.op`` does, with
        its step and stop time (the defaults of zero fields) both 0: a negative ``td``
        reaches into the train.
        """
        from .errors import AnalysisError
        from .waveforms import source_values

        u = np.empty(len(self.inputs))
        for j, name in enumerate(self.inputs):
            s = self.source(name)
            if s.dc is None and isinstance(s.waveform, Pulse):
                u[j] = source_values(s, np.zeros(1), 0.0, 0.0, np.random.default_rng(0))[0]
                if not np.isfinite(u[j]):
                    # ngspice 39 gets 0/0 here too and fails ("timestep too small")
                    raise AnalysisError(f"{name}: the PULSE at t = 0 of the operating point "
                                        "is in a ramp whose time is omitted or zero (0/0 "
                                        "in ngspice too); give it, or a DC value")
            else:
                u[j] = s.dc_value()
        return u


def assemble(netlist: Netlist, sparse: bool | None = None, small_signal: bool = False,
             temp: float | None = None) -> MnaSystem:
    """Assemble the MNA descriptor system of a netlist.

    Parameters
    ----------
    netlist : Netlist
        A parsed netlist (``circuits.parse_file``).
    sparse : bool, optional
        Force sparse (CSR) or dense matrices; by default sparse above
        :data:`SPARSE_THRESHOLD` unknowns.
    small_signal : bool
        Stamp the small-signal matrices of the AC and noise analyses (a resistor's
        ``ac=`` value) instead of the DC/transient ones.
    temp : float, optional
        Circuit temperature [°C]; by default the netlist's (``.temp``, ``.options temp=``,
        else 27 °C; :func:`circuits.temperature.circuit_temperature`).
    """
    nodes = netlist.nodes
    # one branch current per V, E, H and L; a T line has two (circuits.tline)
    branches = tuple(b for e in netlist.elements if e.n_branches
                     for b in ((e.name,) if e.n_branches == 1 else e.branch_names))
    sources = tuple(e.name for e in netlist.elements if isinstance(e, Source))
    own_temp, tnom = circuit_temperature(netlist)
    temp = own_temp if temp is None else temp
    st = MnaStamper(nodes, branches, sources, small_signal, temp, tnom)
    for e in netlist.elements:
        e.stamp(st)
    n, m = len(nodes) + len(branches), len(sources)
    if sparse is None:
        sparse = n > SPARSE_THRESHOLD

    def build(triplets):
        if not triplets:
            mat = sp.csr_matrix((n, n))
        else:
            # one flat pass over the (row, col, value) tuples: zip(*) and three tuple →
            # array conversions took 0.1 s a matrix at 100 000 elements
            rcv = np.fromiter(chain.from_iterable(triplets), float,
                              count=3 * len(triplets)).reshape(-1, 3)
            rc = rcv[:, :2].astype(np.intp)
            mat = sp.coo_matrix((rcv[:, 2], (rc[:, 0], rc[:, 1])), shape=(n, n)).tocsr()
        return mat if sparse else mat.toarray()

    B = np.zeros((n, m))
    for r, c, v in st.b:
        B[r, c] += v
    return MnaSystem(build(st.g), build(st.c), B, tuple(nodes), branches, sources,
                     tuple(st.noise), netlist, small_signal, temp, tnom)


#: Element classes (of ``circuits``) solved by :mod:`analog.nonlinear`: the keys of its
#: ``device.KINDS`` (a test keeps them equal), named here so that deciding the path
#: imports nothing of that package.
NONLINEAR_CLASSES = frozenset({"Diode", "VSwitch", "CSwitch", "Behavioural"})


def is_nonlinear(netlist: Netlist) -> bool:
    """Whether the netlist has an element that only the nonlinear solvers can solve."""
    return any(t.__name__ in NONLINEAR_CLASSES for t in netlist.element_types)


def require_linear(netlist: Netlist, analysis: str, why: str) -> None:
    """Refuse an analysis the nonlinear path does not provide yet, located at the first
    nonlinear element: ``path:line:col: .<analysis> of a nonlinear circuit …``."""
    first = next((e for e in netlist.elements if type(e).__name__ in NONLINEAR_CLASSES), None)
    if first is None:
        return
    from .errors import AnalysisError
    names = [e.name for e in netlist.elements if type(e).__name__ in NONLINEAR_CLASSES]
    more = f" (and {len(names) - 1} more)" if len(names) > 1 else ""
    raise AnalysisError(f"{first.loc.path}:{first.loc.line}:{first.loc.col}: .{analysis} of a "
                        f"nonlinear circuit ({first.name}{more}) is not supported yet: {why}")


def small_signal_system(system: MnaSystem) -> MnaSystem:
    """The system the AC and noise analyses solve: ``system`` itself unless a resistor
    has an ``ac=`` value, then the netlist re-assembled with it."""
    if system.small_signal or not any(e.ac is not None for e in system.netlist.elements
                                      if isinstance(e, Resistor)):
        return system
    return assemble(system.netlist, sparse=system.is_sparse, small_signal=True, temp=system.temp)
