"""Exact driving-point admittance and impedance of a port, or of a part of a circuit.

:func:`port_immittance` solves the port in exact arithmetic (:mod:`circuits.mna_exact`:
the elements' own MNA stamps, determinants over ``QQ[s]`` by sympy): every independent
source set to zero (voltage sources shorted, current sources opened), initial conditions
ignored, common factors of numerator and denominator cancelled.
:func:`format_immittance` prints ``Y(s)``, ``Z(s) = 1/Y(s)`` and their factored forms; it
is what ``python -m circuits immittance`` writes.

``only`` restricts the circuit to a part (:func:`circuits.selection.select`): some
elements, a subcircuit instance or definition, or the declared ``*@ network``.  The
immittance is that of those elements alone between the port's nodes: every other
element is removed (opened), the selected sources are zeroed as above.  A part that does
not touch ground is measured between its terminals.

Two forms:

* numeric (default): the values as typed (:mod:`circuits.exact`: ``1.5k`` is 1500,
  ``{1/c11}`` with ``c11=400`` is 1/400), so the coefficients are exact rationals
  wherever every value that enters them is; the result says which are
  (:attr:`Immittance.num_exact`).  Each denominator monic.
* symbolic: a value written as an expression of global ``.param`` names keeps that
  expression, so the symbols are the parameters (``Rc11 base seat {1/c11}``
  contributes ``c11``: a mechanical network reads directly in its damping, stiffness and
  inertance constants), through subcircuit parameters too (``X1 … transformer n={n}``);
  a value given as a number becomes a symbol named after its element (``R1 a b 1k`` →
  ``R1``).  Parameters named like sympy or lcapy names (``s``, ``t``, ``f``,
  ``gamma``...) are spelled ``p_<name>``.  Numerator and denominator are polynomials in
  ``s`` whose coefficients are polynomials in the symbols, each coefficient factored.

Units: ``Y`` in S and ``Z`` in Ω for an electrical netlist.  In the mobility
(force-current) analogy a voltage is a velocity and a current a force, so
``Y = F/v`` [N·s/m] is the mechanical admittance between the two points and
``Z = v/F`` [m/(N·s)].

An exact solution grows quickly with the circuit: :data:`MAX_ELEMENTS` and
:data:`MAX_SYMBOLIC_ELEMENTS` bound the size accepted; ``analog.immittance.admittance``
gives numeric coefficients of any size.

sympy is imported inside the functions (the command line starts without it).
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Sequence

from . import elements as el
from .errors import CircuitError
from .lcapy_writer import _lcapy_symbol_ok, _lcapy_twoports
from .netlist import Netlist

__all__ = ["Immittance", "PortError", "port_immittance", "format_immittance",
           "MAX_ELEMENTS", "MAX_SYMBOLIC_ELEMENTS"]

#: Most components (two-ports of the library count once) solved numerically.
MAX_ELEMENTS = 60
#: Most components solved with ``symbolic=True``.
MAX_SYMBOLIC_ELEMENTS = 10
#: Most inexact values kept apart (as symbols) to tell exact coefficients from others.
_MAX_TRACKED = 4

_SCALED = "a value is scaled by a float (tc1/tc2, m=, ac=, a port's z0): no coefficient is exact"
_ALL_INEXACT = f"more than {_MAX_TRACKED} values are inexact: no coefficient is counted exact"
_ADVICE = "for numeric coefficients of a larger circuit use analog.immittance.admittance"


class PortError(CircuitError, ValueError):
    """The port cannot be solved: unknown or equal nodes, a short circuit, too large a
    circuit, a singular one, or a selection (``only``) that cannot stand alone."""


@dataclass(frozen=True)
class Immittance:
    """``Y(s)`` of a port as a ratio of two polynomials in ``s``.

    Attributes
    ----------
    p, n : str
        Port nodes (netlist spelling); ``Y`` is the current driven into ``p``
        and out of ``n`` per volt of ``v(p) − v(n)``.
    num, den : tuple
        Coefficients of ``Y``, highest power of ``s`` first: floats when
        numeric (``den`` monic; units S·sᵏ per power), sympy expressions in the
        symbols when symbolic.  An open port is ``num == (0,)``, ``den == (1,)``.
    symbolic : bool
        Which form.
    symbols : dict
        Symbolic form: each symbol in the result → (value in SI units, where it
        comes from, e.g. ``".param c11"`` or ``"value of R1"``).
    sources : tuple of str
        The independent sources set to zero.
    exact_num, exact_den : tuple
        The same coefficients as sympy numbers (Rationals where exact) or, symbolic,
        expressions; ``num``/``den`` are these rounded once.
    num_exact, den_exact : tuple of bool
        Per coefficient: computed from exactly typed values only.
    inexact : tuple of str
        Why some values are not exact (empty when all are).
    only : tuple of str
        The names the circuit was restricted to (empty: the whole netlist).
    origin : str
        Where those names came from (``"--only"``, ``"*@ network at FILE:L:C"``).
    """

    p: str
    n: str
    num: tuple[Any, ...]
    den: tuple[Any, ...]
    symbolic: bool = False
    symbols: dict[str, tuple[float, str]] = field(default_factory=dict)
    sources: tuple[str, ...] = ()
    exact_num: tuple[Any, ...] = ()
    exact_den: tuple[Any, ...] = ()
    num_exact: tuple[bool, ...] = ()
    den_exact: tuple[bool, ...] = ()
    inexact: tuple[str, ...] = ()
    only: tuple[str, ...] = ()
    origin: str = ""

    @property
    def is_open(self) -> bool:
        """``Y ≡ 0``: no current can enter the port, ``Z`` is infinite."""
        return all(c == 0 for c in self.num)

    @property
    def expression(self) -> Any:
        """``Y(s)`` as one sympy expression in the symbol ``s`` (exact coefficients)."""
        import sympy

        s = sympy.Symbol("s")
        num, den = self.exact_num or self.num, self.exact_den or self.den
        return sympy.Poly(num, s).as_expr() / sympy.Poly(den, s).as_expr()

    def impedance(self) -> tuple[tuple[Any, ...], tuple[Any, ...]]:
        """Coefficients ``(num, den)`` of ``Z(s) = 1/Y(s)`` [Ω·sᵏ per power],
        normalised like ``Y``'s.

        Raises
        ------
        ZeroDivisionError
            The port is open (``Y ≡ 0``).
        """
        if self.is_open:
            raise ZeroDivisionError(f"the port {self.p}-{self.n} is open (Y = 0)")
        if self.symbolic:
            return _sign_normalised(self.den, self.num)
        lead = self.num[0]
        return tuple(c / lead for c in self.den), tuple(c / lead for c in self.num)

    def exact_impedance(self) -> tuple[tuple[Any, ...], tuple[Any, ...], tuple[bool, ...],
                                       tuple[bool, ...]]:
        """``Z``'s exact coefficients (numerator monic) and which are exact."""
        if self.symbolic:
            num, den = _sign_normalised(self.exact_den, self.exact_num)
            return num, den, self.den_exact, self.num_exact
        lead, ok = self.exact_num[0], self.num_exact[0]
        return (tuple(c / lead for c in self.exact_den), tuple(c / lead for c in self.exact_num),
                tuple(x and ok for x in self.den_exact), tuple(x and ok for x in self.num_exact))


def port_immittance(netlist: Netlist, p: str, n: str = "0", symbolic: bool = False,
                    only: Sequence[str] | None = None) -> Immittance:
    """Exact driving-point admittance ``Y(s)`` between nodes ``p`` and ``n``.

    Parameters
    ----------
    netlist : Netlist
        A parsed netlist; its independent sources are set to zero.
    p, n : str
        Port nodes, spelled as in the netlist (case-insensitive; ``gnd`` is
        ground ``0``).
    symbolic : bool
        False: numeric coefficients.  True: coefficients in the ``.param``
        names the values are written with, and element names for numeric
        values (see the module notes).
    only : sequence of str, optional
        Restrict the circuit to these elements, instances or definition (or
        ``["@network"]``, the declared network): :func:`circuits.selection.select`.
        Every other element is removed.

    Returns
    -------
    Immittance
        ``Y(s)`` [S; in the mobility analogy F/v, N·s/m], common factors
        cancelled.

    Raises
    ------
    PortError
        A port node is not in the netlist (or not a node of the selection), ``p`` and
        ``n`` are the same node, the circuit has more components than
        :data:`MAX_ELEMENTS` (or :data:`MAX_SYMBOLIC_ELEMENTS`), the port is
        short-circuited (``Y`` infinite), the circuit is singular, or a selection
        leaves the port open.  A name ``only`` does not know is a
        :class:`circuits.selection.SelectionError`.
    """
    from .selection import select

    p, n = _node(p), _node(n)
    known = ("0",) + netlist.nodes
    for x in (p, n):
        if x not in known:
            shown = ", ".join(known[:12]) + (", ..." if len(known) > 12 else "")
            raise PortError(f"unknown node '{x}' (nodes: {shown})")
    if p == n:
        raise PortError(f"the port nodes are the same node '{p}'")
    chosen = select(netlist, only) if only else None
    elements = chosen.elements if chosen else netlist.elements
    for e in elements:  # forms whose immittance is not a rational function held exactly
        if e.letter == "t":
            raise PortError(f"{e.loc}: {e.name} is a transmission line, whose immittance is "
                            "not rational in s; compute it numerically (.ac in python -m analog)")
        if hasattr(e, "terms"):
            raise PortError(f"{e.loc}: {e.name} is a VALUE/POLY source, whose gains are not "
                            "solved exactly; write one E/F/G/H per control with its gain")
    if chosen:
        for x in (p, n):
            if x not in chosen.nodes:
                raise PortError(f"--port: node '{x}' is not a node of the selected elements "
                                f"({chosen.origin}: {' '.join(chosen.names)}; their nodes: "
                                f"{', '.join(sorted(chosen.nodes))})")
    inside = _lcapy_twoports(netlist)  # library two-ports count as one component
    size = len({e.scope if e.scope in inside else e.key for e in elements})
    limit = MAX_SYMBOLIC_ELEMENTS if symbolic else MAX_ELEMENTS
    if size > limit:
        raise PortError(f"{size} components (two-ports counted once) is more than the "
                        f"{limit} the {'symbolic' if symbolic else 'exact'} solution accepts "
                        f"(its cost grows quickly with size); {_ADVICE}")
    sources = tuple(e.name for e in elements
                    if isinstance(e, el.Source) and e.scope not in inside)
    values, symbols, tracked, reasons = _values(netlist, elements, symbolic)
    y = _solve(netlist, elements, p, n, values, chosen is None)
    if y["scaled"]:
        reasons.append(_SCALED)
    num, den = y["num"], y["den"]
    if chosen and all(c == 0 for c in num):
        raise PortError(f"the selection ({chosen.origin}: {' '.join(chosen.names)}) leaves "
                        f"the port {p}-{n} open (Y = 0): no selected element joins its nodes")
    return _result(netlist, p, n, symbolic, num, den, symbols, tracked, reasons, sources,
                   chosen)


def format_immittance(result: Immittance, title: str = "") -> str:
    """``Y(s)`` and ``Z(s)`` as text, polynomials highest power first, and factored.

    Parameters
    ----------
    result : Immittance
    title : str
        First line (the netlist's title), omitted when empty.

    Returns
    -------
    str
        Lines ``Y(s) = N(s)/D(s)`` and ``Z(s) = 1/Y(s) = N(s)/D(s)``, each with
        its ``N(s) = …`` and ``D(s) = …`` in Python/sympy syntax (``**`` for
        powers; exact coefficients as sympy numbers such as ``63329/100``, the others
        as floats that read back exactly), which coefficients are exact, ``Y``
        factored over the rationals with its zeros and poles, the units, and for a
        symbolic result the value of every symbol.  An open port prints
        ``Y(s) = 0`` and ``Z(s) = infinite``.
    """
    r = result
    lines = [title] if title else []
    if r.only:
        lines.append(f"only: {' '.join(r.only)}   ({r.origin}; every other element removed, "
                     "i.e. opened)")
    killed = ", ".join(r.sources) if r.sources else "none in the netlist"
    lines.append(f"port: {r.p} - {r.n}   (Y = current into {r.p}, out of {r.n}, per volt "
                 f"of v({r.p}) - v({r.n}))")
    lines.append(f"independent sources set to zero: {killed}")
    lines.append("form: " + ("symbolic, common factors cancelled" if r.symbolic else
                             "numeric, common factors cancelled, denominators monic"))
    y_units = "[S; in the mobility analogy Y = F/v, N·s/m: a mechanical admittance]"
    z_units = "[Ω; in the mobility analogy Z = v/F, m/(N·s)]"
    if r.is_open:
        lines += [f"Y(s) = 0   {y_units}", "Z(s) = infinite   (the port is open)"]
    else:
        ynum, yden = _shown(r.exact_num, r.num_exact), _shown(r.exact_den, r.den_exact)
        znum, zden, znum_ok, zden_ok = r.exact_impedance()
        lines.append(f"Y(s) = N(s)/D(s)   {y_units}")
        lines += _poly_lines(ynum, yden)
        lines.append(f"Z(s) = 1/Y(s) = N(s)/D(s)   {z_units}")
        lines += _poly_lines(_shown(znum, znum_ok), _shown(zden, zden_ok))
        if not r.symbolic:
            lines.append(_exactness(r))
        from .immittance_text import factored_lines

        lines += factored_lines(r)
    if r.symbols:
        lines.append("symbols:")
        lines += [f"  {k} = {v!r}   ({origin})"
                  for k, (v, origin) in sorted(r.symbols.items(), key=lambda kv: kv[0].lower())]
    return "\n".join(lines) + "\n"


def _shown(coeffs: tuple[Any, ...], exact: tuple[bool, ...]) -> tuple[Any, ...]:
    """Exact rationals as they are, anything else as the float it rounds to."""
    return tuple(c if ok and (c.is_Rational or not c.is_number) else float(c)
                 for c, ok in zip(coeffs, exact))


def _exactness(r: Immittance) -> str:
    flags = r.num_exact + r.den_exact
    if all(flags):
        return "exact: every coefficient (rationals of the values as typed)"
    if not any(flags):
        head = "exact: none"
    else:
        def powers(ok: tuple[bool, ...]) -> str:
            top = len(ok) - 1
            return ", ".join(f"s**{top - i}" for i, x in enumerate(ok) if x) or "none"
        head = (f"exact: only the coefficients of N(s) {powers(r.num_exact)}; of D(s) "
                f"{powers(r.den_exact)} (the others are floats)")
    return head + "; " + "; ".join(dict.fromkeys(r.inexact))


# --------------------------------------------------------------------------- helpers
def _node(name: str) -> str:
    low = name.lower()
    return el.GROUND if low in ("0", "gnd") else low


def _values(netlist: Netlist, elements, symbolic: bool):
    """Element key → value for the exact solve; symbol → (value, origin); the symbols
    standing for inexact values (numeric form); the reasons values are inexact."""
    import sympy

    from .exact import exact_values

    symbols: dict[str, tuple[float, str]] = {}
    by_name: dict[str, Any] = {}
    if not symbolic:
        exact = exact_values(netlist, elements)
        bad = [k for k, v in exact.items() if not v.exact]
        values = {k: v.value for k, v in exact.items()}
        reasons = [exact[k].reason for k in bad]
        tracked: dict[Any, Any] = {}
        if len(bad) > _MAX_TRACKED:  # too many to tell apart: every coefficient inexact
            reasons.append(_ALL_INEXACT)
        else:  # a symbol each: a coefficient free of them is exact
            for i, k in enumerate(bad):
                sym = sympy.Symbol(f"_inexact{i}")
                tracked[sym], values[k] = values[k], sym
        return values, symbols, tracked, reasons
    glob = {p.name: p for p in netlist.params}

    def param(name: str):
        wanted = re.sub(r"\W", "_", name)
        sym = wanted if _lcapy_symbol_ok(wanted) else "p_" + wanted
        symbols.setdefault(sym, (glob[name].value, f".param {name}"))
        return by_name.setdefault(sym, sympy.Symbol(sym))

    found = exact_values(netlist, elements, symbol=param)
    values = {}
    for e in elements:
        v = found.get(e.key)
        if v is None:
            continue
        if v.exact and sympy.sympify(v.value).free_symbols:
            values[e.key] = v.value
            continue
        base = re.sub(r"\W", "_", e.name)
        sym, k = base, 2
        while sym in symbols or not _lcapy_symbol_ok(sym):
            sym, k = f"{base}_{k}", k + 1
        symbols[sym] = (float(e.value), f"value of {e.name}")
        values[e.key] = sympy.Symbol(sym)
    return values, symbols, {}, []


def _solve(netlist: Netlist, elements, p: str, n: str, values, whole: bool) -> dict:
    """Cancelled ``Y(s)`` as numerator and denominator coefficient tuples (sympy)."""
    import sympy

    from .mna_exact import ExactSolveError, port_admittance
    from .temperature import circuit_temperature

    temp, tnom = circuit_temperature(netlist)
    try:
        y, scaled = port_admittance(elements, p, n, values, temp, tnom)
    except ExactSolveError as exc:
        if exc.kind == "floating":
            where = exc.elements[0].loc
            advice = " (leave them out of --only)" if not whole else ""
            raise PortError(f"{where}: {exc}{advice}") from None
        if exc.kind == "short":
            raise PortError(str(exc)) from None
        from . import graph  # networkx: only to explain a failure

        found = [d.format() for d in graph.check(
            Netlist(netlist.title, tuple(elements), path=netlist.path), "ac")
            if d.severity == "error"]
        raise PortError(f"{exc}" + "".join("\n" + d for d in found)) from None
    s = sympy.Symbol("s")
    y = sympy.cancel(sympy.together(y))
    if y == 0:
        return {"num": (sympy.Integer(0),), "den": (sympy.Integer(1),), "scaled": scaled}
    top, bottom = sympy.fraction(y)
    return {"num": tuple(sympy.Poly(top, s).all_coeffs()),
            "den": tuple(sympy.Poly(bottom, s).all_coeffs()), "scaled": scaled}


def _result(netlist, p, n, symbolic, num, den, symbols, tracked, reasons, sources,
            chosen) -> Immittance:
    import sympy

    only = chosen.names if chosen else ()
    origin = chosen.origin if chosen else ""
    if symbolic:
        num, den = _sign_normalised(tuple(sympy.factor(c) for c in num),
                                    tuple(sympy.factor(c) for c in den))
        used = {str(x) for c in num + den for x in c.free_symbols}
        return Immittance(p, n, num, den, True, {k: v for k, v in symbols.items() if k in used},
                          sources, num, den, (True,) * len(num), (True,) * len(den),
                          tuple(reasons), only, origin)
    lead = den[0]
    num, den = (tuple(sympy.cancel(c / lead) for c in cs) for cs in (num, den))
    scaled = _SCALED in reasons or _ALL_INEXACT in reasons
    flags = [tuple(not scaled and not (c.free_symbols & tracked.keys()) for c in cs)
             for cs in (num, den)]
    if tracked:
        num, den = (tuple(c.xreplace(tracked) for c in cs) for cs in (num, den))
    return Immittance(p, n, tuple(float(c) for c in num), tuple(float(c) for c in den), False,
                      {}, sources, num, den, flags[0], flags[1], tuple(reasons), only, origin)


def _sign_normalised(num: tuple[Any, ...], den: tuple[Any, ...]) -> tuple[tuple, tuple]:
    """Both negated when the denominator's leading coefficient carries a minus sign."""
    if den[0].could_extract_minus_sign():
        return tuple(-c for c in num), tuple(-c for c in den)
    return num, den


def _poly_lines(num: tuple[Any, ...], den: tuple[Any, ...]) -> list[str]:
    return [f"  N(s) = {_poly_text(num)}", f"  D(s) = {_poly_text(den)}"]


def _poly_text(coeffs: tuple[Any, ...]) -> str:
    """``a*s**2 + b*s + c`` from coefficients highest first (zero terms omitted)."""
    terms = []
    degree = len(coeffs) - 1
    for i, c in enumerate(coeffs):
        k = degree - i
        if c == 0:
            continue
        power = "" if k == 0 else ("s" if k == 1 else f"s**{k}")
        if isinstance(c, float):
            sign, body = ("-" if c < 0 else "+"), repr(abs(c))
        else:
            neg = c.could_extract_minus_sign()
            sign, mag = ("-" if neg else "+"), (-c if neg else c)
            body = f"({mag})" if mag.is_Add and power else str(mag)
        if power and body in ("1", "1.0"):
            term = power
        else:
            term = body + ("*" + power if power else "")
        terms.append((sign, term))
    if not terms:
        return "0"
    first_sign, first = terms[0]
    text = ("-" if first_sign == "-" else "") + first
    return text + "".join(f" {sign} {term}" for sign, term in terms[1:])
