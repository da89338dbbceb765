"""The circuit as a graph, and topology checks that explain singular circuits.

:func:`to_graph` turns a netlist into a :class:`networkx.MultiGraph` keyed by
element name, so parallel elements (spring ∥ damper ∥ inerter) need no dummy
nodes.  :func:`check` finds, before any matrix is built, the topologies that
make the modified-nodal-analysis (MNA) matrix singular, and names the elements
and lines responsible:

* a part of the circuit with no connection to ground (its potential floats);
* a loop of voltage-defined branches (V, E, H): the loop current is undetermined;
* a cut-set of current-defined branches (I, G, F): the potential of the nodes
  behind it is undetermined.

At DC an inductor is a short and a capacitor open, so loops with inductors and
cut-sets with capacitors appear too.  They are warnings: the DC solution
(:func:`analog.op.solve_dc`) takes the *relaxed* state — no flux around such a
loop (a loop of springs carries no preload), no net charge on the capacitors
around such nodes — unless an independent source drives the loop with a DC
voltage or the cut-set with a DC current: then there is no DC operating point
(an error; a transient can still start from ``ic=`` values with ``uic``).

A loop is harmless when it holds a controlled source (E, H) *and* one of its
branch currents is read by an F or H: the branch equations are then independent
and the loop current is fixed, as when a voltage source drives the primary of
the ideal transformer of ``netlists/lib/twoports.lib``.  Dually, a cut-set is
harmless when it holds a controlled source (G, F) *and* a controlling pin (E, G)
senses the potential behind it, e.g. a capacitor on that transformer's
secondary at DC.  Both follow from the structure of the MNA matrix (rows and
columns that sum to zero), so they hold for any non-degenerate element values.
"""
from __future__ import annotations

import os
from typing import TYPE_CHECKING, Iterable, Literal

from .directives import Analysis, TranSpec
from .elements import GROUND, Element, Mutual
from .errors import Diagnostic, Severity, SourceLoc
from .netlist import Netlist
from .topology import Graph as _Graph
from .topology import UnionFind as _UnionFind
from .topology import edges_of
from .topology import tree_path as _tree_path

if TYPE_CHECKING:  # networkx is imported by to_graph and summary only (0.15 s)
    import networkx as nx

AnalysisName = Literal["op", "ac", "tran", "noise", "ngspice"]
ANALYSES = ("op", "ac", "tran", "noise", "ngspice", "dc", "tf")

VOLTAGE_DEFINED = frozenset("veh")   # branch voltage set by the element
CURRENT_DEFINED = frozenset("igf")   # branch current set by the element
_NGSPICE = "operating point ngspice solves before .ac, .noise and .tran"

Edge = tuple[str, str, str]          # (node, node, key)

#: What the DC solution does with an undetermined loop current / island voltage.
RELAXED_LOOP = ("the relaxed state is used (no flux around the loop: no preload in a loop "
                "of springs); give the inductors ic= values and use uic to start elsewhere")
RELAXED_CUTSET = ("the relaxed state is used (no net charge on the capacitors around it: no "
                  "momentum trapped behind inerters); give ic= values and use uic to start "
                  "elsewhere")


def to_graph(netlist: Netlist) -> nx.MultiGraph:
    """Build the circuit graph.

    Parameters
    ----------
    netlist : Netlist
        A parsed netlist.

    Returns
    -------
    networkx.MultiGraph
        Nodes are the circuit nodes plus ground ``"0"`` (node attribute
        ``ground``, true only for ``"0"``).  Each element's output branch is an
        edge keyed by the element name, ``G.edges[a, b, "R1"]``, with attributes
        ``element`` (the frozen element), ``kind`` (its SPICE letter) and
        ``role="branch"``.  E, G and S elements add an edge ``"<name>:ctrl"``
        between their controlling nodes with ``role="control"`` (those pins
        draw no current); VALUE, POLY and behavioural sources one ``"<name>:ctrlK"``
        per sensed voltage; a diode with ``RS`` two branch edges through its internal
        node (:func:`circuits.topology.edges_of` says which and why).  K couplings have no nodes; they are listed in
        ``G.graph["couplings"]`` (a tuple of :class:`~circuits.elements.Mutual`).
    """
    import networkx as nx

    g = nx.MultiGraph(title=netlist.title)
    g.add_node(GROUND, ground=True)
    g.add_nodes_from(netlist.nodes, ground=False)
    for ed in edges_of(netlist):
        g.add_edge(ed.u, ed.v, key=ed.key, element=ed.element, kind=ed.kind, role=ed.role)
    couplings = [e for e in netlist.elements if isinstance(e, Mutual)]
    g.graph["couplings"] = tuple(couplings)
    return g


def summary(netlist: Netlist) -> dict:
    """Counts describing a netlist.

    Returns
    -------
    dict
        ``nodes``: number of nodes other than ground; ``elements``: number of
        elements per SPICE letter (sorted); ``components``: connected parts of
        the graph of branches, the one holding ground included.
    """
    import networkx as nx

    g = to_graph(netlist)
    kinds: dict[str, int] = {}
    for e in netlist.elements:
        kinds[e.letter] = kinds.get(e.letter, 0) + 1
    return {"nodes": len(netlist.nodes), "elements": dict(sorted(kinds.items())),
            "components": nx.number_connected_components(_branches(g))}


def check(netlist: Netlist, analysis: AnalysisName | Analysis | None = None
          ) -> tuple[Diagnostic, ...]:
    """Topology diagnostics: errors that make the circuit singular, and warnings.

    Parameters
    ----------
    netlist : Netlist
        The circuit to check.
    analysis : {"op", "ac", "tran", "noise", "ngspice"}, analysis spec or None
        What will be run.  ``None`` checks for every analysis card of the
        netlist (``.ac`` if it has none).  ``"op"`` and a transient without
        ``uic`` need the DC operating point, where inductors are shorts and
        capacitors open; ``"tran"`` counts as with ``uic`` only if every
        ``.tran`` card of the netlist has it (a :class:`TranSpec` is taken as
        is).  ``"ac"`` and ``"noise"`` do not.  ``"ngspice"`` applies the DC
        checks, because ngspice solves an operating point before every
        ``.ac``, ``.noise`` and ``.tran`` without ``uic``.

    Returns
    -------
    tuple of Diagnostic
        Errors first, then warnings, each in source order; each carries the
        location of the (first) element it names.
    """
    labels = _dc_labels(netlist, analysis)
    ctx = _Context(netlist)
    ctx.check_connectivity()
    ctx.check_loops(labels)
    ctx.check_cutsets(labels)
    ctx.check_pins()
    ranked = sorted(dict.fromkeys(ctx.out), key=lambda r: (r[1].severity != "error", r[0],
                                                           r[1].message))
    return tuple(d for _, d in ranked)


def _dc_labels(netlist: Netlist, analysis) -> list[str]:
    """Which requested analyses need the DC operating point (empty: none)."""
    if analysis is None:
        specs = list(netlist.analyses) or ["ac"]
    elif isinstance(analysis, str):
        if analysis not in ANALYSES:
            raise ValueError(f"unknown analysis {analysis!r}; expected one of "
                             f"{', '.join(ANALYSES)} or None")
        if analysis == "ngspice":
            return [_NGSPICE]
        if analysis == "tran":
            trans = [a for a in netlist.analyses if isinstance(a, TranSpec)]
            specs = [TranSpec(1.0, 1.0, uic=bool(trans) and all(a.uic for a in trans))]
        else:
            specs = [analysis]
    else:
        specs = [analysis]
    labels = []
    for s in specs:
        kind = s if isinstance(s, str) else s.kind
        # .dc and .tf solve the DC circuit as .op does
        if kind in ("op", "dc", "tf") or (isinstance(s, TranSpec) and not s.uic):
            labels.append(f".{kind}")
    return list(dict.fromkeys(labels))


def relaxed_directions(diagnostics: Iterable[Diagnostic]) -> list[Diagnostic]:
    """The warnings of :func:`check` about DC loops and cut-sets whose state the DC solution
    takes relaxed (one undetermined direction each)."""
    return [d for d in diagnostics if d.severity == "warning"
            and d.message.endswith((RELAXED_LOOP, RELAXED_CUTSET))]


def _branches(g: "nx.MultiGraph", drop: Iterable[str] = ()) -> "nx.MultiGraph":
    """View of the branch edges, all nodes kept, without the kinds in ``drop``."""
    import networkx as nx

    drop = frozenset(drop)
    return nx.subgraph_view(g, filter_edge=lambda u, v, k: g.edges[u, v, k]["role"] == "branch"
                            and g.edges[u, v, k]["kind"] not in drop)


class _Context:
    """State of one :func:`check` call: the graph, element order, the findings."""

    def __init__(self, netlist: Netlist):
        self.netlist, self.g = netlist, _Graph(netlist)
        self.by_key = {ed.key: ed for ed in self.g.edges}
        self.order = {e.name: i for i, e in enumerate(netlist.elements)}
        self.out: list[tuple[int, Diagnostic]] = []   # (file position, diagnostic)
        self.floating: set[str] = set()
        self.instances = {i.name: i for i in netlist.instances}

    # -- formatting
    def ref(self, e: Element) -> str:
        """``R1 (line 4)``; elements of included files and subcircuits say where."""
        where = f"line {e.loc.line}"
        if e.loc.path != self.netlist.path:
            where += f" of {os.path.basename(e.loc.path)}"
        inst = self.instances.get(e.scope.split(".")[0]) if e.scope else None
        if inst is not None:
            where += f", in {inst.local_name} at line {inst.loc.line}"
        return f"{e.name} ({where})"

    def refs(self, elements: Iterable[Element]) -> tuple[Element | None, str]:
        """The first element in file order, and the list of all."""
        es = sorted(set(elements), key=lambda e: self.order[e.name])
        return (es[0] if es else None), _capped([self.ref(e) for e in es])

    def emit(self, at: Element | None, message: str, severity: Severity = "error") -> None:
        """Record a diagnostic located at element ``at`` (the first one if None)."""
        es = self.netlist.elements
        at = at if at is not None else (es[0] if es else None)
        loc = at.loc if at is not None else SourceLoc(self.netlist.path)
        self.out.append((self.order[at.name] if at is not None else -1,
                         Diagnostic(loc, message, severity)))

    def driving(self, elements: Iterable[Element], letter: str) -> str:
        """The independent sources (V or I) among ``elements`` with a non-zero DC value
        (``DC``, or the waveform at t = 0), as a phrase; "" when there is none."""
        live = [e for e in elements if e.letter == letter and getattr(e, "dc_value", None)
                and e.dc_value() != 0.0]
        return self.refs(live)[1] if live else ""

    @staticmethod
    def nodes_phrase(nodes: Iterable[str]) -> str:
        ns = sorted(nodes)
        names = _capped([f"'{n}'" for n in ns])
        return f"node {names} has" if len(ns) == 1 else f"nodes {names} have"

    def elements_of(self, edges: Iterable[Edge]) -> list[Element]:
        return [self.by_key[k].element for _, _, k in edges]

    # -- checks
    def check_connectivity(self) -> None:
        """No ground at all, or parts with no path to ground."""
        if not self.netlist.elements:
            return   # the parser already warns about an empty netlist
        if self.g.degree(GROUND, branches=True) == 0:
            self.emit(None, "no element is connected to ground (node 0): every node "
                      "voltage is undetermined")
            self.floating = set(self.g.incident) - {GROUND}
            return
        for part in _in_order(self.g.components()):
            if GROUND in part:
                continue
            self.floating |= part
            edges = self.g.around(part)
            first, names = self.refs(ed.element for ed in edges if ed.role == "branch")
            if first is not None:
                self.emit(first, f"{self.nodes_phrase(part)} no connection to ground: the part "
                          f"made of {names} floats")
            else:   # only controlling pins, which draw no current: an empty KCL row
                first, names = self.refs(ed.element for ed in edges)
                self.emit(first, f"{self.nodes_phrase(part)} no connection to ground: only "
                          f"the controlling pins of {names} touch it")

    def check_loops(self, labels: list[str]) -> None:
        """Loops of voltage-defined branches, and at DC of those and inductors."""
        sensed = {c.lower() for e in self.netlist.elements if e.letter in "fhb"
                  for c in e.controls()}

        def edges(kinds: Iterable[str], unsensed: bool) -> list[Edge]:
            es = [(ed.u, ed.v, ed.key) for ed in self.g.edges
                  if ed.role == "branch" and ed.kind in kinds
                  and not (unsensed and ed.key.lower() in sensed)]
            return sorted(es, key=lambda e: self.order[e[2]])

        found: set[frozenset[str]] = set()
        # Singular if the loop's branch rows cancel (no E/H in it) or its
        # currents' columns cancel (no branch current read by F/H).
        for cycle in (_cycles([], edges("v", False))
                      + _cycles([], edges(VOLTAGE_DEFINED, True))):
            self.loop_error(cycle, found, "")
        if labels:
            dc = f" (needed by {_join(labels)})"
            for seed, extra in ((edges("v", False), edges("l", False)),
                                (edges(VOLTAGE_DEFINED, True), edges("l", True))):
                for cycle in _cycles(seed, extra):
                    self.loop_error(cycle, found, dc)

    def loop_error(self, cycle: list[Edge], found: set, dc: str) -> None:
        key = frozenset(k for _, _, k in cycle)
        if key in found:
            return
        found.add(key)
        elements = self.elements_of(cycle)
        first, names = self.refs(elements)
        if dc:
            what = ("inductors" if all(e.letter == "l" for e in elements)
                    else "voltage-defined branches and inductors")
            driven = self.driving(elements, "v")
            if driven:
                self.emit(first, f"loop of {what} {names} is a short circuit at DC and "
                          f"{driven} drives it with a DC voltage: no DC operating point (the "
                          f"loop current grows without bound){dc}; start the transient from "
                          "ic= values with uic")
            else:
                self.emit(first, f"loop of {what} {names} is a short circuit at DC: its "
                          f"current is not fixed by the circuit{dc}; {RELAXED_LOOP}", "warning")
        else:
            self.emit(first, f"loop made only of voltage-defined branches {names}: "
                      "its current is undetermined")

    def check_cutsets(self, labels: list[str]) -> None:
        """Nodes reached only through current-defined branches (at DC, also C)."""
        reported: list[set[str]] = []
        passes = [("", CURRENT_DEFINED)]
        if labels:
            passes.append((f" (needed by {_join(labels)})", CURRENT_DEFINED | {"c"}))
        for dc, drop in passes:
            for island in _in_order(self.g.components(frozenset(drop))):
                if GROUND in island or island & self.floating:
                    continue
                if any(island <= r for r in reported):
                    continue
                cut = [(ed.u, ed.v, ed.key) for ed in self.g.around(island)
                       if (ed.u in island) != (ed.v in island)]
                branch = [e for e in cut if self.by_key[e[2]].role == "branch"]
                controlled = any(self.by_key[e[2]].kind in "gf" for e in branch)
                sensed = len(branch) < len(cut)
                if controlled and sensed:
                    continue   # KCL rows and node columns both stay independent
                reported.append(island)
                first, names = self.refs(self.elements_of(branch))
                driven = self.driving(self.elements_of(branch), "i") if dc else ""
                if dc and driven:
                    self.emit(first, f"{self.nodes_phrase(island)} no DC path to ground "
                              f"(only {names}) and {driven} drives "
                              f"{'it' if len(island) == 1 else 'them'} with a DC current: no DC "
                              f"operating point (the charge grows without bound){dc}; start the "
                              "transient from ic= values with uic")
                elif dc:
                    self.emit(first, f"{self.nodes_phrase(island)} no DC path to ground: "
                              f"{'it is' if len(island) == 1 else 'they are'} reached only "
                              f"through {names}{dc}; {RELAXED_CUTSET}", "warning")
                else:
                    self.emit(first, f"{self.nodes_phrase(island)} no path to ground except "
                              f"through current-defined branches {names}: "
                              "the voltage is undetermined")

    def check_pins(self) -> None:
        """Warnings: nodes with a single pin, elements shorted onto one node."""
        for n, ends in self.g.incident.items():
            # degree 1: one edge, not a self-loop (which counts twice, as in networkx)
            if n != GROUND and len(ends) == 1 and ends[0].u != ends[0].v:
                d, = ends
                pin = " control" if d.role == "control" else ""
                self.emit(d.element, f"node '{n}' has only one connection "
                          f"({self.ref(d.element)}{pin} pin)", "warning")
        for d in self.g.edges:
            if d.u == d.v:
                pins = "controlling pins" if d.role == "control" else "pins"
                self.emit(d.element, f"{self.ref(d.element)} has both {pins} on "
                          f"node '{d.u}'", "warning")


def _in_order(parts: list[set[str]]) -> list[set[str]]:
    """Parts by their sorted node names (a connected circuit's one part: as it is)."""
    return parts if len(parts) < 2 else sorted(parts, key=sorted)


def _cycles(seed: list[Edge], edges: list[Edge]) -> list[list[Edge]]:
    """Fundamental cycles closed by ``edges`` on top of the forest spanned by ``seed``.

    Union-find tracks connectivity; a spanning forest gives each cycle's path.
    Parallel edges and self-loops are cycles too.
    """
    uf, forest = _UnionFind(), {}
    cycles = []
    for i, (u, v, k) in enumerate(seed + edges):
        if uf.union(u, v):
            forest.setdefault(u, {})[v] = k
            forest.setdefault(v, {})[u] = k
        elif i >= len(seed):
            path = _tree_path(forest, u, v) if u != v else [u]
            cycles.append([(a, b, forest[a][b]) for a, b in zip(path, path[1:])]
                          + [(u, v, k)])
    return cycles


#: Most names a diagnostic lists: a message stays a line a user reads (a 20 000-node
#: island would otherwise print a megabyte), and the rest are counted.
LIST_LIMIT = 10


def _capped(names: list[str]) -> str:
    """``a, b, c`` — or the first :data:`LIST_LIMIT` and ``… and N more``."""
    if len(names) <= LIST_LIMIT:
        return ", ".join(names)
    return ", ".join(names[:LIST_LIMIT]) + f", … and {len(names) - LIST_LIMIT} more"


def _join(labels: list[str]) -> str:
    """``the .op analysis``, ``the .op and .tran analyses``, or the ngspice phrase."""
    if labels == [_NGSPICE]:
        return "the " + _NGSPICE
    return f"the {' and '.join(labels)} analys{'is' if len(labels) == 1 else 'es'}"
