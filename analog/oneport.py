"""The designed one-port of a netlist and its admittance polynomials, per design.

A design loop that varies the values of some two-terminal R, L, C elements changes one
*one-port* when those elements (with any fixed R, L, C element that touches only their
inner nodes) meet the rest of the circuit at two nodes.  :func:`find_one_port` finds it;
:meth:`OnePort.admittance` gives its admittance ``Y(s) = Ny(s) / Dy(s)`` for N designs at
once by Kirchhoff's matrix-tree theorem,

    ``Y = τ(G) / τ(G / ab)``,

``τ`` the sum over spanning trees of the product of the element admittances (``1/R``,
``1/(sL)``, ``sC``), ``G / ab`` the one-port's graph with its terminals merged (its
spanning trees are the 2-forests separating them).  The trees are enumerated once from
the structure; per design each coefficient is a sum of products of positive values (no
cancellation: relative rounding ≤ (edges + trees) · eps), analytic in the values, so
complex steps pass through.
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from typing import Mapping, Sequence

import numpy as np

from circuits import GROUND, Netlist
from circuits.elements import Capacitor, Inductor, Mutual, Resistor

from .errors import AnalogError

#: Element kinds of a one-port and the power of s in their admittance.
_POWER = {"r": 0, "l": -1, "c": 1}


class NotOnePort(AnalogError, ValueError):
    """The varying elements do not form one R, L, C one-port (the reason is the message)."""


@dataclass(frozen=True)
class OnePort:
    """R, L, C elements between two terminal nodes, with inner nodes of their own.

    Attributes
    ----------
    terminals : tuple of two str
        The port's nodes ``(a, b)`` (``b`` may be ground); ``Y`` is the current from a
        to b through the one-port per volt of ``v(a) − v(b)``.
    keys : tuple of str
        The members' element keys, in netlist order.
    kinds : tuple of str
        ``"r"``, ``"l"`` or ``"c"`` per member.
    inner : tuple of str
        Nodes touched by members only.
    trees, forests : ndarray of int (T, k)
        Member indices of the spanning trees of the one-port's graph and of the graph with
        its terminals merged.
    num_map, den_map : ndarray (T, K)
        Which coefficient of ``Ny`` (``Dy``) each tree's product adds to.
    """

    terminals: tuple[str, str]
    keys: tuple[str, ...]
    kinds: tuple[str, ...]
    inner: tuple[str, ...]
    trees: np.ndarray
    forests: np.ndarray
    num_map: np.ndarray
    den_map: np.ndarray

    @property
    def order(self) -> int:
        """Number of coefficients of ``Ny`` and ``Dy``."""
        return self.num_map.shape[1]

    def admittance(self, values: Mapping[str, np.ndarray], n: int) -> tuple[np.ndarray, np.ndarray]:
        """``(Ny, Dy)`` (N, K) of N designs, ascending powers of s.

        Parameters
        ----------
        values : mapping
            Member key → value [Ω, H, F] per design (N,) or scalar (broadcast).
        n : int
            N.
        """
        cols = []
        for key, kind in zip(self.keys, self.kinds):
            v = np.broadcast_to(np.asarray(values[key]), (n,))
            cols.append(v if kind == "c" else 1.0 / v)
        w = np.stack(cols, axis=1)
        with np.errstate(all="ignore"):  # an empty product (a tree of no edges) is 1
            num = np.prod(w[:, self.trees], axis=2) @ self.num_map
            den = np.prod(w[:, self.forests], axis=2) @ self.den_map
        return num, den


def find_one_port(netlist: Netlist, varying: Sequence[str], keep: Sequence[str] = ()) -> OnePort:
    """The one-port formed by the ``varying`` elements (see the module docstring).

    Parameters
    ----------
    netlist : Netlist
    varying : sequence of str
        Keys of the elements whose values change between designs.
    keep : sequence of str
        Nodes the caller reads or drives (probes, working space, sources): never inner.

    Raises
    ------
    NotOnePort
        Saying why (a member that is not a plain R, L or C, a coupled inductor, more than
        two terminals, no varying element).
    """
    keys = {k.lower() for k in varying}
    if not keys:
        raise NotOnePort("no element varies")
    elements = {e.key: e for e in netlist.elements}
    coupled = {i.lower() for e in netlist.elements if isinstance(e, Mutual) for i in e.inductors}
    protected = {GROUND} | {n.lower() for n in keep}
    for e in netlist.elements:
        if not _plain(e) or e.key in coupled:
            protected.update(n.lower() for n in e.nodes)
    members = set(keys)
    for k in members:
        if k not in elements:
            raise NotOnePort(f"no element '{k}'")
        if not _plain(elements[k]) or k in coupled:
            raise NotOnePort(f"{elements[k].name} is not a plain R, L or C element")
    touching: dict[str, set[str]] = {}
    for e in netlist.elements:
        for node in e.nodes:
            touching.setdefault(node.lower(), set()).add(e.key)
    while True:  # absorb fixed plain elements at the members' unprotected nodes
        nodes = {n.lower() for k in members for n in elements[k].nodes}
        grow = {k for n in nodes - protected for k in touching[n] - members
                if _plain(elements[k]) and k not in coupled}
        if not grow:
            break
        members |= grow
    nodes = {n.lower() for k in members for n in elements[k].nodes}
    terminals = sorted(n for n in nodes if n in protected or touching[n] - members)
    if len(terminals) != 2:
        raise NotOnePort(f"the varying elements meet the circuit at {len(terminals)} nodes "
                         f"({', '.join(terminals)}), not two")
    order = [e.key for e in netlist.elements if e.key in members]
    a, b = (terminals[1], terminals[0]) if terminals[0] == GROUND else tuple(terminals)
    inner = tuple(sorted(nodes - {a, b}))
    index = {a: 0, b: 1, **{n: 2 + i for i, n in enumerate(inner)}}
    edges = [(index[elements[k].nodes[0].lower()], index[elements[k].nodes[1].lower()])
             for k in order]
    kinds = tuple(elements[k].letter for k in order)
    trees = _spanning(edges, len(index), merge=False)
    forests = _spanning(edges, len(index), merge=True)
    if not len(forests):
        raise NotOnePort("an inner node of the varying elements reaches neither terminal")
    powers = [[sum(_POWER[kinds[i]] for i in t) for t in trees],
              [sum(_POWER[kinds[i]] for i in f) for f in forests]]
    low = min(min(p, default=0) for p in powers)
    size = max(max(p, default=0) for p in powers) - low + 1
    maps = []
    for p in powers:
        m = np.zeros((len(p), size))
        m[np.arange(len(p)), np.asarray(p, dtype=int) - low] = 1.0
        maps.append(m)
    return OnePort((a, b), tuple(order), kinds, inner,
                   np.array(trees, dtype=int).reshape(len(trees), len(index) - 1),
                   np.array(forests, dtype=int).reshape(len(forests), len(index) - 2),
                   maps[0], maps[1])


def _plain(e) -> bool:
    """A two-terminal R, L or C whose stamp is its value alone (no m=, tc, ac=, dtemp)."""
    if not isinstance(e, (Resistor, Inductor, Capacitor)):
        return False
    if getattr(e, "tc1", 0.0) or getattr(e, "tc2", 0.0) or getattr(e, "dtemp", 0.0):
        return False
    return getattr(e, "m", 1.0) == 1.0 and getattr(e, "ac", None) is None


def _spanning(edges: list[tuple[int, int]], nodes: int, merge: bool) -> list[tuple[int, ...]]:
    """Edge-index sets of the spanning trees (of the graph with nodes 0 and 1 merged)."""
    def root(parent, x):
        while parent[x] != x:
            x = parent[x]
        return x

    size = nodes - 1 - (1 if merge else 0)
    out = []
    for combo in combinations(range(len(edges)), size):
        parent = list(range(nodes))
        if merge:
            parent[1] = 0
        ok = True
        for i in combo:
            u, v = root(parent, edges[i][0]), root(parent, edges[i][1])
            if u == v:
                ok = False
                break
            parent[u] = v
        if ok:
            out.append(combo)
    return out
