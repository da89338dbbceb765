"""The circuit graph as plain edge lists, for :func:`circuits.graph.check`.

networkx's graph views made the topology check 0.27 s at 10 000 elements and its import
0.15 s of every run; these lists, a breadth-first search and a union–find do the same
walks in linear time with no import.
"""
from __future__ import annotations

from typing import NamedTuple

from .elements import GROUND, Element, Mutual
from .netlist import Netlist


class Edge(NamedTuple):
    """One edge of the circuit graph (as :func:`circuits.graph.to_graph` has it)."""

    u: str
    v: str
    key: str
    element: Element
    kind: str
    role: str  # "branch" | "control"


def edges_of(netlist: Netlist) -> list[Edge]:
    """Every edge of the circuit graph, in element order: the one list both
    :func:`circuits.graph.to_graph` and :class:`Graph` read.

    A *branch* edge joins two terminals that carry current (a KCL connection), a
    *control* edge two pins that only sense a voltage (no current, as in ngspice's
    matrix, where they add no entry to the row of their nodes):

    * two-terminal elements and sources: ``n+``–``n-``; a T line also its second port;
    * E/G (linear, VALUE and POLY forms) and behavioural sources (B, nonlinear E/G):
      the output ``n+``–``n-``, a control edge per sensed voltage ``v(a[, b])``; a
      behavioural source's edge kind is ``e`` for ``V=`` and ``g`` for ``I=`` (a
      voltage- or current-defined controlled branch, as the checks need);
    * a diode: its junction, between its internal node and its cathode, and its
      ``RS`` (key ``<name>:rs``) between its anode and that node;
    * an S switch: the switched conductance ``n+``–``n-`` (``ROFF`` at the least:
      always a connection) and a control edge ``nc+``–``nc-``; a W switch its output.
    """
    new = tuple.__new__  # an Edge without NamedTuple's Python-level __new__
    out: list[Edge] = []
    add = out.append
    for e in netlist.elements:
        if isinstance(e, Mutual):  # couplings have no nodes
            continue
        letter = e.letter
        nodes = e.nodes
        kind = letter
        if letter == "b":
            kind = "e" if getattr(e, "kind", "i") == "v" else "g"
        internal = getattr(e, "internal", None) if letter == "d" else None
        if internal:
            add(new(Edge, (nodes[0], internal, f"{e.name}:rs", e, letter, "branch")))
            add(new(Edge, (internal, nodes[1], e.name, e, letter, "branch")))
        else:
            add(new(Edge, (nodes[0], nodes[1], e.name, e, kind, "branch")))
        terms = getattr(e, "terms", None)  # VALUE/POLY/behavioural sources' controls
        if terms is not None:
            for j, c in enumerate(t for t in terms if t.quantity == "v"):
                add(new(Edge, (c.args[0], c.args[1] if len(c.args) > 1 else GROUND,
                               f"{e.name}:ctrl{j}", e, kind, "control")))
        elif letter == "e" or letter == "g" or letter == "s":
            add(new(Edge, (nodes[2], nodes[3], f"{e.name}:ctrl", e, letter, "control")))
        elif letter == "t":  # a T line's second port (circuits.tline)
            add(new(Edge, (nodes[2], nodes[3], f"{e.name}:port2", e, letter, "branch")))
    return out


class Graph:
    """The circuit graph as plain edge lists: ``check`` walks it in linear time
    (networkx's views cost 0.27 s at 10 000 elements, this 20 ms), and the default
    path then never imports networkx."""

    def __init__(self, netlist: Netlist):
        self.nodes = [GROUND] + [n for n in netlist.nodes if n != GROUND]
        self.edges: list[Edge] = edges_of(netlist)
        incident: dict[str, list[Edge]] = {n: [] for n in self.nodes}
        for ed in self.edges:
            u, v = ed[0], ed[1]
            (incident.get(u) or incident.setdefault(u, [])).append(ed)
            if v != u:
                (incident.get(v) or incident.setdefault(v, [])).append(ed)
        self.incident = incident
        #: the kinds of its branch edges: a ``drop`` of kinds it has not changes nothing
        self.kinds = frozenset(ed[4] for ed in self.edges if ed[5] == "branch")
        self._parts: dict[frozenset, list[set[str]]] = {}

    def degree(self, n: str, drop: frozenset = frozenset(), branches: bool = False) -> int:
        """Edge ends at ``n`` (a self-loop counts twice, as in networkx)."""
        return sum(2 if ed.u == ed.v else 1 for ed in self.incident.get(n, ())
                   if not (branches and (ed.role != "branch" or ed.kind in drop)))

    def components(self, drop: frozenset = frozenset()) -> list[set[str]]:
        """Connected parts of the branch edges without the kinds in ``drop``, every node kept
        (breadth-first over the incidence lists; once per set of kinds actually dropped)."""
        key = frozenset(drop) & self.kinds
        if key not in self._parts:
            self._parts[key] = self._components(key)
        return self._parts[key]

    def _components(self, drop: frozenset) -> list[set[str]]:
        incident, seen, parts = self.incident, set(), []
        for start in incident:
            if start in seen:
                continue
            part, frontier = {start}, [start]
            while frontier:
                nxt = []
                for n in frontier:
                    for ed in incident[n]:
                        if ed[5] != "branch" or ed[4] in drop:
                            continue
                        m = ed[1] if ed[0] == n else ed[0]
                        if m not in part:
                            part.add(m)
                            nxt.append(m)
                frontier = nxt
            seen |= part
            parts.append(part)
        return parts

    def around(self, part: set[str]) -> list[Edge]:
        """Every edge with an end in ``part``, each once."""
        seen: dict[int, Edge] = {}
        for n in part:
            for ed in self.incident.get(n, ()):
                seen.setdefault(id(ed), ed)
        return list(seen.values())


class UnionFind:
    """Disjoint sets of node names (path halving, union by size)."""

    def __init__(self):
        self.parent: dict[str, str] = {}
        self.size: dict[str, int] = {}

    def find(self, x: str) -> str:
        parent = self.parent
        if x not in parent:
            parent[x], self.size[x] = x, 1
            return x
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    def union(self, a: str, b: str) -> bool:
        """Join the sets of ``a`` and ``b``; False if they were one already."""
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return False
        if self.size[ra] < self.size[rb]:
            ra, rb = rb, ra
        self.parent[rb] = ra
        self.size[ra] += self.size[rb]
        return True


def tree_path(forest: dict[str, dict[str, str]], u: str, v: str) -> list[str]:
    """The nodes of the one path from ``u`` to ``v`` in a forest (breadth-first)."""
    back, frontier = {u: u}, [u]
    while v not in back and frontier:
        nxt = []
        for a in frontier:
            for b in forest[a]:
                if b not in back:
                    back[b] = a
                    nxt.append(b)
        frontier = nxt
    path = [v]
    while path[-1] != u:
        path.append(back[path[-1]])
    return path[::-1]
