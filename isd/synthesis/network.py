"""Mechanical networks of springs, dampers and inerters, as frozen objects.

A network is a two-terminal (ports ``p`` and ``n``) set of elements on named
nodes.  Element admittances (force/velocity): damper c [N·s/m] → c, spring
k [N/m] → k/s, inerter b [kg] → b·s.  In the force–current (mobility) analogy
a damper is a resistor R = 1/c, a spring an inductor L = 1/k and an inerter a
capacitor C = b, so the network's mechanical admittance T(s) is the electrical
admittance of the circuit.

Networks made by the synthesis routines are series–parallel and keep their
tree (:class:`Leaf`, :class:`Series`, :class:`Parallel`), which gives the
admittance by composition: :func:`fold_admittance` is the project's one
recursion (exact in :func:`tree_admittance`, numeric in :func:`evaluate_tree`;
the search's symbolic admittances use it too).  The independent nodal-analysis
check lives in the tests (``tests/oracles.py``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from types import MappingProxyType
from typing import Any, Callable, Iterable, Literal, Mapping, Sequence, Union

import numpy as np

from circuits.analogy import Damper, Inerter, MechanicalError, MechanicalNetwork, Spring
from circuits.analogy.mechanics import normal_node

__all__ = ["Kind", "UNITS", "ELEMENTS", "Element", "element", "Leaf", "Series", "Parallel",
           "Tree", "Network", "from_tree", "leaves", "with_values", "fold_admittance",
           "tree_admittance", "evaluate_tree"]

Kind = Literal["spring", "damper", "inerter"]
#: SI unit of each element value.
UNITS: dict[str, str] = {"spring": "N/m", "damper": "N*s/m", "inerter": "kg"}
_PREFIX = {"spring": "k", "damper": "c", "inerter": "b"}


#: The circuits.analogy element of each kind (they validate names, nodes and SI values).
ELEMENTS = {"spring": Spring, "damper": Damper, "inerter": Inerter}
#: An element of a synthesised network: circuits.analogy's spring, damper or inerter.
Element = Union[Spring, Damper, Inerter]


def element(kind: Kind, name: str, a: str, b: str, value: float) -> Element:
    """The spring k [N/m], damper c [N·s/m] or inerter b [kg] ``name`` between ``a`` and ``b``.

    Raises
    ------
    circuits.analogy.MechanicalError
        (a ``ValueError``) for an unknown kind, a value that is not positive and
        finite, an invalid name or node, or both ends on one node.
    """
    if kind not in ELEMENTS:
        raise MechanicalError(f"unknown element kind '{kind}'")
    return ELEMENTS[kind](name, a, b, float(value))


@dataclass(frozen=True)
class Leaf:
    """A single element in a series–parallel tree."""

    kind: Kind
    value: float
    name: str = ""


@dataclass(frozen=True)
class Series:
    """Elements or sub-networks in series (impedances add)."""

    parts: tuple


@dataclass(frozen=True)
class Parallel:
    """Elements or sub-networks in parallel (admittances add)."""

    parts: tuple


Tree = Union[Leaf, Series, Parallel]


def combine(parts: list[Tree], admittance: bool) -> Tree | None:
    """Parts extracted from an admittance (in parallel) or an impedance (in series) as one
    tree: None for no part, the part itself for one."""
    if not parts:
        return None
    if len(parts) == 1:
        return parts[0]
    return Parallel(tuple(parts)) if admittance else Series(tuple(parts))


def leaves(t: Tree) -> Iterable[Leaf]:
    """The leaves of a tree in tree (left-to-right) order."""
    if isinstance(t, Leaf):
        yield t
    else:
        for p in t.parts:
            yield from leaves(p)


def with_values(t: Tree, values: Mapping[str, float],
                typical: Mapping[str, float] | None = None) -> Tree:
    """The tree with leaf values replaced by leaf name [SI]; a leaf not named in
    ``values`` takes ``typical[kind]`` when given, else keeps its value."""
    if isinstance(t, Leaf):
        if t.name in values:
            return Leaf(t.kind, float(values[t.name]), t.name)
        return Leaf(t.kind, float(typical[t.kind]) if typical else t.value, t.name)
    return type(t)(tuple(with_values(p, values, typical) for p in t.parts))


def simplify(t: Tree) -> Tree:
    """Flatten nested series-in-series / parallel-in-parallel and drop 1-part groups."""
    if isinstance(t, Leaf):
        return t
    parts = []
    for p in (simplify(x) for x in t.parts):
        parts.extend(p.parts if type(p) is type(t) else (p,))
    return parts[0] if len(parts) == 1 else type(t)(tuple(parts))


# --------------------------------------------------------------------------- admittance
def fold_admittance(t: Tree, value: Callable[[Leaf], Any], s: Any, one: Any,
                    reduce: Callable[[Any, Any], tuple[Any, Any]] | None = None) -> tuple[Any, Any]:
    """The admittance (num, den) of a series–parallel tree: the project's one recursion.

    A damper c has admittance c, a spring k/s, an inerter b·s [N·s/m]; parallel
    admittances add, series impedances add.  The arithmetic is the caller's: exact
    polynomials (:func:`tree_admittance`, :func:`isd.search.symbolic.admittance_poly`)
    or complex arrays (:func:`evaluate_tree`).

    Parameters
    ----------
    t : Tree
    value : callable
        Leaf → its value in the arithmetic (a number, a constant polynomial, a symbol).
    s, one : object
        The Laplace variable and the unit of the arithmetic.
    reduce : callable, optional
        (num, den) → (num, den) with a common factor divided out, applied at every
        internal node.

    Returns
    -------
    (num, den)
        T(s) = num/den, not reduced unless ``reduce`` is given.
    """
    def rec(x: Tree):
        if isinstance(x, Leaf):
            v = value(x)
            if x.kind == "spring":
                return v, s
            return (v * s, one) if x.kind == "inerter" else (v, one)
        parts = [rec(p) for p in x.parts]
        n, d = parts[0]
        for n2, d2 in parts[1:]:
            if isinstance(x, Parallel):
                n, d = n * d2 + n2 * d, d * d2
            else:  # 1/Y = 1/Y1 + 1/Y2  →  Y = n n2 / (d n2 + d2 n)
                n, d = n * n2, d * n2 + d2 * n
        return reduce(n, d) if reduce is not None else (n, d)

    return rec(t)


def tree_admittance(t: Tree):
    """Exact admittance (num, den) of a tree as sympy ``Poly`` in ``s`` over QQ
    (element values taken as the exact rationals of their floats or Fractions)."""
    import sympy as sp

    s = sp.Symbol("s")
    return fold_admittance(t, lambda lf: sp.Poly(sp.Rational(lf.value), s, domain="QQ"),
                           sp.Poly(s, s, domain="QQ"), sp.Poly(1, s, domain="QQ"))


def evaluate_tree(t: Tree, s: np.ndarray | complex) -> np.ndarray:
    """Numeric admittance T(s) [N·s/m] of a tree at complex frequencies ``s`` [1/s]
    (an exact Fraction value is evaluated as its double)."""
    s = np.asarray(s, dtype=complex)
    num, den = fold_admittance(t, lambda lf: float(lf.value), s, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.broadcast_to(np.asarray(num / den, dtype=complex), s.shape).copy()


# --------------------------------------------------------------------------- network
@dataclass(frozen=True)
class Network:
    """A two-terminal mechanical network.

    The elements are :mod:`circuits.analogy`'s :class:`~circuits.analogy.Spring`,
    :class:`~circuits.analogy.Damper` and :class:`~circuits.analogy.Inerter`
    (``kind``, ``name``, ``nodes``, ``value`` in N/m, N·s/m, kg); the network
    adds the ports, the synthesis tree and the exact values.

    Attributes
    ----------
    elements : tuple of Spring, Damper or Inerter
    p, n : str
        Port nodes; T(s) is the admittance seen between them.
    tree : Tree or None
        The series–parallel structure, if known (not part of equality).
    exact : mapping of str to Fraction
        Element name → its exact value, where the synthesis computed one
        (closed forms on exact input); the element's ``value`` is its nearest
        double.  Exact admittances use it (not part of equality).
    """

    elements: tuple[Element, ...]
    p: str = "p"
    n: str = "n"
    tree: Tree | None = field(default=None, compare=False, repr=False)
    exact: Mapping[str, Fraction] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "elements", tuple(self.elements))
        for e in self.elements:
            if not isinstance(e, (Spring, Damper, Inerter)):
                raise MechanicalError(f"not a spring, damper or inerter: {e!r}")
        for port in ("p", "n"):
            object.__setattr__(self, port, normal_node(getattr(self, port), "port"))
        object.__setattr__(self, "exact", MappingProxyType(dict(self.exact)))

    def exact_value(self, name: str) -> Fraction | None:
        """The exact value of element ``name`` [SI], None when only its double is known."""
        return self.exact.get(name)

    def to_mechanical(self, title: str = "synthesised network T(s)") -> MechanicalNetwork:
        """The network as :class:`circuits.analogy.MechanicalNetwork` (same elements,
        names, nodes and values), whose writer gives every netlist of it."""
        return MechanicalNetwork(self.elements, title)

    def __len__(self) -> int:
        return len(self.elements)

    def counts(self) -> dict[str, int]:
        """Number of springs, dampers and inerters."""
        return {k: sum(e.kind == k for e in self.elements) for k in ("spring", "damper", "inerter")}

    @property
    def reactive(self) -> int:
        """Number of reactive elements (springs and inerters)."""
        return sum(e.kind != "damper" for e in self.elements)

    def values(self) -> dict[str, float]:
        """Element name → value (SI)."""
        return {e.name: e.value for e in self.elements}

    def nodes(self) -> tuple[str, ...]:
        """All nodes, ports first."""
        seen = [self.p, self.n]
        for e in self.elements:
            for x in e.nodes:
                if x not in seen:
                    seen.append(x)
        return tuple(seen)

    def admittance_poly(self):
        """Exact admittance as ``(num, den)`` sympy ``Poly`` in ``s`` over QQ (tree required).

        Raises
        ------
        ValueError
            The network has no series–parallel tree.
        """
        if self.tree is None:
            raise ValueError("the exact admittance needs the series-parallel tree "
                             "(build the network with from_tree)")
        return tree_admittance(self.tree)

    def admittance(self):
        """T(s) [N·s/m] as a sympy expression in ``s`` (exact rationals)."""
        n, d = self.admittance_poly()
        return n.as_expr() / d.as_expr()

    def evaluate(self, s: np.ndarray | complex) -> np.ndarray:
        """Numeric admittance at complex frequencies ``s`` [1/s] (tree required)."""
        if self.tree is None:
            raise ValueError("numeric evaluation needs the series-parallel tree")
        return evaluate_tree(self.tree, s)

    def subckt(self, name: str = "TNET", notes: Sequence[str] | None = None,
               comments: bool = True, width: int = 100) -> str:
        """``.subckt NAME p n`` in the mobility analogy (R = 1/c, L = 1/k, C = b),
        element values as ``params:`` with their mechanical names (written by
        :meth:`circuits.analogy.MechanicalNetwork.subckt_text`).

        Parameters
        ----------
        name : str
            The subcircuit name.
        notes : sequence of str, optional
            Comment lines above the block; by default one per element with its value.
        comments : bool
            Comment each card with its mechanical meaning.
        width : int
            The ``.subckt`` line is continued with ``+`` beyond this many characters.
        """
        mech = self.to_mechanical().renamed({self.p: "p", self.n: "n"})
        if notes is None:
            notes = [f"{e.kind} {e.name} = {e.value:.6g} {UNITS[e.kind]}" for e in self.elements]
        head = "".join(f"* {x}\n" for x in notes)
        return head + mech.subckt_text(name, ("p", "n"), comments=comments, width=width)

    def describe(self) -> str:
        """The structure as text, e.g. ``c11 ∥ [k11 — (c33 ∥ (c22 — b1))]``."""
        if self.tree is None:
            return ", ".join(f"{e.name}({e.a},{e.b})" for e in self.elements)
        return describe(self.tree)


def describe(t: Tree, top: bool = True) -> str:
    """Structure text of a tree: ``∥`` parallel, ``—`` series."""
    if isinstance(t, Leaf):
        return t.name or _PREFIX[t.kind]
    inner = (" ∥ " if isinstance(t, Parallel) else " — ").join(describe(p, False) for p in t.parts)
    return inner if top else ("(" + inner + ")" if isinstance(t, Parallel) else "[" + inner + "]")


def from_tree(tree: Tree, p: str = "p", n: str = "n") -> Network:
    """Place a series–parallel tree between ports ``p`` and ``n``.

    Leaves without a name get ``k1, k2 …``, ``c1 …``, ``b1 …`` in tree order
    (names already used by named leaves are skipped); internal nodes are
    ``i1, i2 …``.  Raises ``ValueError`` (:class:`circuits.analogy.MechanicalError`)
    for an element value that is not positive and finite.
    """
    tree = simplify(tree)
    taken = {lf.name for lf in leaves(tree) if lf.name}
    counter = {"spring": 0, "damper": 0, "inerter": 0}
    nodes = [0]
    out: list[Element] = []
    exact: dict[str, Fraction] = {}

    def name_of(lf: Leaf) -> str:
        if lf.name:
            return lf.name
        while True:
            counter[lf.kind] += 1
            cand = f"{_PREFIX[lf.kind]}{counter[lf.kind]}"
            if cand not in taken:
                taken.add(cand)
                return cand

    def place(t: Tree, a: str, b: str) -> Tree:
        if isinstance(t, Leaf):
            lf = Leaf(t.kind, t.value, name_of(t))
            out.append(element(lf.kind, lf.name, a, b, lf.value))
            if isinstance(lf.value, Fraction):
                exact[lf.name] = lf.value
            return lf
        if isinstance(t, Parallel):
            return Parallel(tuple(place(x, a, b) for x in t.parts))
        ends = [a]
        for _ in t.parts[:-1]:
            nodes[0] += 1
            ends.append(f"i{nodes[0]}")
        ends.append(b)
        return Series(tuple(place(x, ends[i], ends[i + 1]) for i, x in enumerate(t.parts)))

    named_tree = place(tree, p, n)
    return Network(tuple(out), p, n, named_tree, exact)
