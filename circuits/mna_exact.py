"""The driving-point admittance of a port in exact arithmetic: a small MNA solved by sympy.

The elements stamp themselves (:meth:`circuits.elements.Element.stamp`, the same stamps
``analog.mna`` assembles numerically) into a :class:`_Stamper` that keeps sympy
expressions: every element's value is first replaced by a symbol of its own, so the
stamps' arithmetic stays symbolic, and the symbols are then replaced by the values the
caller gives (exact rationals, or expressions of ``.param`` symbols).  ``A(s) = G + s·C``
over the unknowns (node voltages, then branch currents) is augmented by a unit voltage
source across the port; with ``M`` that augmented matrix, Cramer's rule gives the
current the source drives into ``p``::

    Y(s) = −det A(s) / det M(s)

(the test source's own diagonal cofactor is ``det A``).  Both determinants are computed
fraction-free over ``QQ[s]`` (or over the rational functions of the symbols) by sympy's
``DomainMatrix``.  ``det M ≡ 0`` with ``det A ≢ 0`` is a short-circuited port; both
identically zero a singular circuit; ``det A ≡ 0`` alone an open port (Y = 0).

A part of the circuit with no galvanic connection to ground leaves its voltages
undetermined.  The part that holds the port is measured between its two terminals (its
``n`` terminal is taken as the reference), any other such part is an error.

sympy is imported inside the functions.
"""
from __future__ import annotations

from collections import defaultdict
from dataclasses import replace
from typing import Any, Mapping, Sequence

from . import elements as el
from .errors import CircuitError

__all__ = ["ExactSolveError", "port_admittance", "S"]

#: Name of the Laplace variable in every result.
S = "s"
#: Floats the stamps themselves write (incidences ±1, the ½ of M = k·√(L1·L2)); any other
#: float in the matrix is a value the stamp scaled (tc1/tc2, m=, ac=), hence inexact.
_STAMP_CONSTANTS = (1.0, -1.0, 0.5)


class ExactSolveError(CircuitError, ValueError):
    """The port has no finite admittance or the circuit is singular.

    Attributes
    ----------
    kind : str
        ``"short"`` (Y infinite), ``"singular"`` (no solution at any s) or
        ``"floating"`` (a part with no connection to ground nor to the port).
    elements : tuple of Element
        The elements concerned (the floating part), else empty.
    """

    def __init__(self, message: str, kind: str, elements: Sequence[el.Element] = ()):
        super().__init__(message)
        self.kind = kind
        self.elements = tuple(elements)


class _Stamper:
    """Collects ``G`` and ``C`` of the Stamper protocol as sympy expressions."""

    small_signal = True

    def __init__(self, alias: Mapping[str, str], index: Mapping[str, int],
                 branches: Mapping[str, int], temp: float, tnom: float):
        self.alias, self.index, self.branches = alias, index, branches
        self.temp, self.tnom = temp, tnom
        self.g: dict[tuple[int, int], Any] = defaultdict(int)
        self.c: dict[tuple[int, int], Any] = defaultdict(int)

    def node(self, name: str) -> int | None:
        name = self.alias.get(name, name)
        return None if name == el.GROUND else self.index[name]

    def branch(self, element: str) -> int:
        return self.branches[element.lower()]

    def add_g(self, row, col, value) -> None:
        if row is not None and col is not None:
            self.g[row, col] += value

    def add_c(self, row, col, value) -> None:
        if row is not None and col is not None:
            self.c[row, col] += value

    def add_b(self, row, source, value) -> None:  # independent sources are zeroed
        pass

    def add_noise(self, row_p, row_n, psd, element) -> None:
        pass


def _galvanic(e: el.Element) -> tuple[str, ...]:
    """The nodes an element joins by a current path (a control pair carries none)."""
    if isinstance(e, (el.VCVS, el.VCCS)):
        return e.nodes[:2]
    return () if isinstance(e, el.Mutual) else e.nodes


def _reference(elements: Sequence[el.Element], p: str, n: str) -> dict[str, str]:
    """Node → ground for the part that holds the port when it does not touch ground;
    raises for any other part that does not."""
    parent: dict[str, str] = {}

    def find(x: str) -> str:
        parent.setdefault(x, x)
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    def join(a: str, b: str) -> None:
        parent[find(a)] = find(b)

    join(p, n)  # the port's test source
    for e in elements:
        nodes = _galvanic(e)
        for x in nodes[1:]:
            join(nodes[0], x)
    ground = find(el.GROUND)
    if find(p) == ground:
        alias = {}
    else:
        alias = {n: el.GROUND}
        ground = find(p)
    loose = [e for e in elements if _galvanic(e) and find(_galvanic(e)[0]) not in
             (ground, find(el.GROUND))]
    if loose:
        nodes = sorted({x for e in loose for x in _galvanic(e)})
        raise ExactSolveError(f"{', '.join(e.name for e in loose)} (nodes {', '.join(nodes)}) "
                              "have no connection to ground nor to the port: their voltages "
                              "are undetermined", "floating", loose)
    return alias


def port_admittance(elements: Sequence[el.Element], p: str, n: str,
                    values: Mapping[str, Any], temp: float = 27.0,
                    tnom: float = 27.0) -> tuple[Any, bool]:
    """``Y(s)`` of the port ``p``–``n`` of ``elements``, every independent source zeroed.

    Parameters
    ----------
    elements : sequence of Element
        The circuit (flattened).  Current sources are opened, voltage sources shorted; no
        transmission line and no VALUE/POLY source (their values are not rational in s).
    p, n : str
        Port nodes (lower case, ground ``"0"``), ``p != n``.
    values : mapping
        Element key → its value as a sympy expression (exact number or expression of
        symbols), for every element with a value; a K coupling's entry is its factor k.
    temp, tnom : float
        TEMP and TNOM [°C] for the elements' tc1/tc2.

    Returns
    -------
    (sympy.Expr, bool)
        ``Y(s)`` [S; F/v in N·s/m in the mobility analogy] as a rational function of the
        symbol ``s``, not yet cancelled; and whether the stamps scaled any value by a
        float (tc1/tc2, ``m=``, ``ac=``, a port's z0), which makes the result inexact.

    Raises
    ------
    ExactSolveError
        A short-circuited port, a singular circuit, or a part floating apart.
    """
    import sympy
    from sympy.polys.matrices import DomainMatrix

    kept = [e for e in elements if not isinstance(e, el.CurrentSource)]
    alias = _reference(kept, p, n)
    nodes: dict[str, int] = {}
    for e in kept:
        for x in e.nodes:
            x = alias.get(x, x)
            if x != el.GROUND:
                nodes.setdefault(x, len(nodes))
    for x in (p, n):
        x = alias.get(x, x)
        if x != el.GROUND:
            nodes.setdefault(x, len(nodes))
    branches = {}
    for e in kept:
        if e.n_branches:
            branches[e.key] = len(nodes) + len(branches)
    size = len(nodes) + len(branches)
    st = _Stamper(alias, nodes, branches, temp, tnom)
    symbol = {}
    for i, e in enumerate(kept):
        if e.key in values:
            x = symbol[e.key] = sympy.Symbol(f"_v{i}")
            if isinstance(e, el.Mutual):
                ls = tuple(symbol.get(name.lower()) or values[name.lower()]
                           for name in e.inductors)
                e = replace(e, value=x, inductances=ls)
            else:
                e = replace(e, value=x)
        e.stamp(st)
    s = sympy.Symbol(S)
    a = sympy.zeros(size + 1, size + 1)
    for (r, c), v in st.g.items():
        a[r, c] += v
    for (r, c), v in st.c.items():
        a[r, c] += s * v
    for x, sign in ((p, 1), (n, -1)):  # the unit test source's incidence
        k = st.node(x)
        if k is not None:
            a[k, size] += sign
            a[size, k] += sign
    floats = set().union(*(v.atoms(sympy.Float) for v in a if not v.is_Integer))
    scaled = any(float(f) not in _STAMP_CONSTANTS for f in floats)
    a = a.xreplace({f: sympy.Rational(repr(float(f))) for f in floats})
    given, back = {}, {}
    for k in symbol:  # an irrational value (sqrt(km), pi) is solved as a symbol of its own:
        v = sympy.sympify(values[k])  # determinants over QQ[s, x] stay fast, EX would not
        if not _rational_function(v):
            v = back.setdefault(v, sympy.Dummy(f"irrational{len(back)}"))
        given[symbol[k]] = v
    a = a.xreplace(given)
    det_m = _det(DomainMatrix, a)
    det_a = _det(DomainMatrix, a[:size, :size]) if size else sympy.Integer(1)
    if back:
        inverse = {d: v for v, d in back.items()}
        det_m, det_a = (sympy.expand(x.xreplace(inverse)) for x in (det_m, det_a))
    if det_m == 0:
        if det_a == 0:
            raise ExactSolveError("the circuit is singular at every s", "singular")
        raise ExactSolveError(f"the port {p}-{n} is short-circuited (Y infinite): a "
                              "voltage source (set to zero) or a wire joins its nodes", "short")
    return -det_a / det_m, scaled


def _rational_function(v: Any) -> bool:
    """A rational function of symbols with rational coefficients (a Rational included)."""
    import sympy

    if v.is_Rational:
        return True
    syms = sorted(v.free_symbols, key=str)
    if not syms:
        return False
    top, bottom = sympy.fraction(sympy.together(v))
    try:
        return all(sympy.Poly(x, *syms).domain.is_QQ or sympy.Poly(x, *syms).domain.is_ZZ
                   for x in (top, bottom))
    except sympy.PolynomialError:
        return False


def _det(domain_matrix, m) -> Any:
    dm = domain_matrix.from_Matrix(m)
    return dm.domain.to_sympy(dm.det())
