"""Exact driving-point admittance and impedance of a port, solved by lcapy.

:func:`port_immittance` writes the netlist with :func:`circuits.writer.to_lcapy`,
lets lcapy solve it exactly (``Circuit.admittance``: every independent source
set to zero, voltage sources shorted and current sources opened; initial
conditions ignored) and puts ``Y(s)`` in normalised rational form with sympy.
:func:`format_immittance` prints ``Y(s)`` and ``Z(s) = 1/Y(s)``; it is what
``python -m circuits immittance`` writes.

Two forms:

* numeric (default): exact rational coefficients from the netlist's values,
  rounded once to floats at the end; common factors of numerator and
  denominator cancelled; each denominator monic.
* symbolic: a value written in the netlist as an expression of global
  ``.param`` names keeps that expression, so the symbols are the parameters
  (``Rc11 base seat {1/c11}`` contributes ``c11``: a mechanical network reads
  directly in its damping, stiffness and inertance constants); a value given
  as a number becomes a symbol named after its element (``R1 a b 1k`` →
  ``R1``).  Parameters named like lcapy or sympy names (``s``, ``t``, ``f``,
  ``gamma``...) are spelled ``p_<name>``.  Numerator and denominator are
  polynomials in ``s`` whose coefficients are polynomials in the symbols,
  with no common factor, each coefficient factored.

Units: ``Y`` in S and ``Z`` in Ω for an electrical netlist.  In the mobility
(force-current) analogy a voltage is a velocity and a current a force, so
``Y = F/v`` [N·s/m] is the mechanical admittance between the two points and
``Z = v/F`` [m/(N·s)].

lcapy's exact solution grows quickly with the circuit (about 5 s for 60
numeric components, or for 10 symbolic ones, on a ladder):
:data:`MAX_ELEMENTS` and :data:`MAX_SYMBOLIC_ELEMENTS` bound the size accepted;
``analog.immittance.admittance`` gives numeric coefficients of any size.

lcapy and sympy are imported inside the functions that need them.
"""
from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field
from typing import Any

from . import elements as el
from .errors import CircuitError
from .lcapy_writer import _lcapy_symbol_ok, _lcapy_twoports, to_lcapy
from .netlist import Netlist

__all__ = ["Immittance", "PortError", "port_immittance", "format_immittance",
           "MAX_ELEMENTS", "MAX_SYMBOLIC_ELEMENTS"]

#: Most lcapy components (two-ports count once, as TF/GY) solved numerically.
MAX_ELEMENTS = 60
#: Most lcapy components solved with ``symbolic=True``.
MAX_SYMBOLIC_ELEMENTS = 10

_ADVICE = "for numeric coefficients of a larger circuit use analog.immittance.admittance"


class PortError(CircuitError, ValueError):
    """The port cannot be solved: unknown or equal nodes, a short circuit, too
    large a circuit, or a circuit lcapy cannot solve."""


class _Unsolvable(CircuitError):
    """lcapy's reason for failing on a circuit whose port is not short-circuited."""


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
    """

    p: str
    n: str
    num: tuple[Any, ...]
    den: tuple[Any, ...]
    symbolic: bool = False
    symbols: dict[str, tuple[float, str]] = field(default_factory=dict)
    sources: tuple[str, ...] = ()

    @property
    def is_open(self) -> bool:
        """``Y ≡ 0``: no current can enter the port, ``Z`` is infinite."""
        return all(c == 0 for c in self.num)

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


def port_immittance(netlist: Netlist, p: str, n: str = "0",
                    symbolic: bool = False) -> Immittance:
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

    Returns
    -------
    Immittance
        ``Y(s)`` [S; in the mobility analogy F/v, N·s/m], common factors
        cancelled.

    Raises
    ------
    PortError
        A port node is not in the netlist (or lies inside a two-port written
        as one TF/GY element), ``p`` and ``n`` are the same node, the circuit
        has more components than :data:`MAX_ELEMENTS` (or
        :data:`MAX_SYMBOLIC_ELEMENTS`), the port is short-circuited (``Y``
        infinite), or lcapy cannot solve the circuit.
    """
    p, n = _node(p), _node(n)
    for e in netlist.elements:  # forms lcapy's rational solution cannot hold
        where = f"{e.loc.path}:{e.loc.line}:{e.loc.col}"
        if e.letter == "t":
            raise PortError(f"{where}: {e.name} is a transmission line, whose immittance is "
                            "not rational in s; compute it numerically (.ac in python -m analog)")
        if hasattr(e, "terms"):
            raise PortError(f"{where}: {e.name} is a VALUE/POLY source, which is not written "
                            "for lcapy; write one E/F/G/H per control with its gain")
    known = ("0",) + netlist.nodes
    for x in (p, n):
        if x not in known:
            shown = ", ".join(known[:12]) + (", ..." if len(known) > 12 else "")
            raise PortError(f"unknown node '{x}' (nodes: {shown})")
    if p == n:
        raise PortError(f"the port nodes are the same node '{p}'")
    if symbolic:
        text, subs = to_lcapy(netlist, symbolic=True)
        text, symbols = _element_symbols(text, subs, netlist)
    else:
        text, symbols = to_lcapy(netlist), {}
    size = sum(1 for line in text.splitlines() if line and not line.startswith("#"))
    limit = MAX_SYMBOLIC_ELEMENTS if symbolic else MAX_ELEMENTS
    if size > limit:
        raise PortError(f"{size} components (two-ports counted once) is more than the "
                        f"{limit} the {'symbolic' if symbolic else 'exact'} solution accepts "
                        f"(its cost grows quickly with size); {_ADVICE}")
    lp, ln = _lcapy_node(p, netlist), _lcapy_node(n, netlist)
    inside = _lcapy_twoports(netlist)  # their sense sources are not in the lcapy text
    sources = tuple(e.name for e in netlist.elements
                    if isinstance(e, el.Source) and e.scope not in inside)
    try:
        num, den = _solve(text, lp, ln, p, n, symbolic)
    except _Unsolvable as exc:
        from . import graph  # networkx: only to explain a failure

        found = [d.format() for d in graph.check(netlist, "ac") if d.severity == "error"]
        raise PortError(f"lcapy cannot solve the circuit: {exc}"
                        + "".join("\n" + d for d in found)) from None
    used = set().union(*(c.free_symbols for c in num + den)) if symbolic else set()
    names = {str(x) for x in used}
    return Immittance(p, n, num, den, symbolic,
                      {k: v for k, v in symbols.items() if k in names}, sources)


def format_immittance(result: Immittance, title: str = "") -> str:
    """``Y(s)`` and ``Z(s)`` as text, polynomials highest power first.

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
        powers; numbers written so that they read back exactly), the units, and
        for a symbolic result the value of every symbol.  An open port prints
        ``Y(s) = 0`` and ``Z(s) = infinite``.
    """
    r = result
    lines = [title] if title else []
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
        lines.append(f"Y(s) = N(s)/D(s)   {y_units}")
        lines += _poly_lines(r.num, r.den)
        lines.append(f"Z(s) = 1/Y(s) = N(s)/D(s)   {z_units}")
        lines += _poly_lines(*r.impedance())
    if r.symbols:
        lines.append("symbols:")
        lines += [f"  {k} = {v!r}   ({origin})"
                  for k, (v, origin) in sorted(r.symbols.items(), key=lambda kv: kv[0].lower())]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- helpers
def _node(name: str) -> str:
    low = name.lower()
    return el.GROUND if low in ("0", "gnd") else low


def _lcapy_node(node: str, netlist: Netlist) -> str:
    """The lcapy spelling of a node (the writer's: non-word characters → ``_``)."""
    if node == el.GROUND:
        return node
    wanted = re.sub(r"\W", "_", node)
    clash = [x for x in netlist.nodes if x != node and re.sub(r"\W", "_", x) == wanted]
    if clash:
        raise PortError(f"nodes '{node}' and '{clash[0]}' are both '{wanted}' in lcapy's "
                        "spelling: rename one of them")
    return wanted


#: lcapy element names whose last token is not a value: independent sources.
_SOURCE = re.compile(r"^[VI]")


def _element_symbols(text: str, subs: dict[str, float],
                     netlist: Netlist) -> tuple[str, dict[str, tuple[float, str]]]:
    """Replace each numeric component value in symbolic lcapy text by a symbol named
    after its component; returns the text and symbol → (value, origin)."""
    by_param = {}
    for p in netlist.params:
        wanted = re.sub(r"\W", "_", p.name)
        by_param[wanted if wanted in subs else "p_" + wanted] = p.name
    symbols = {k: (v, f".param {by_param.get(k, k)}") for k, v in subs.items()}
    lines = []
    for line in text.splitlines():
        head, _, last = line.rpartition(" ")
        if line.startswith("#") or _SOURCE.match(line) or last.endswith("}") or not head:
            lines.append(line)
            continue
        name = line.split(" ", 1)[0]
        sym, k = name, 2
        while sym in symbols or not _lcapy_symbol_ok(sym):
            sym, k = f"{name}_{k}", k + 1
        symbols[sym] = (float(last), f"value of {name}")
        lines.append(f"{head} {{{sym}}}")
    return "\n".join(lines) + "\n", symbols


def _solve(text: str, lp: str, ln: str, p: str, n: str,
           symbolic: bool) -> tuple[tuple[Any, ...], tuple[Any, ...]]:
    """lcapy's ``Y(s)`` of the port, as normalised coefficient tuples."""
    import sympy

    from .lazy import require

    lcapy = require("lcapy", "symbolic", "the exact immittance (lcapy)")
    from lcapy.sym import ssym

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # lcapy warns that big solutions take a while
        cct = lcapy.Circuit(text)
        missing = [y for x, y in ((lp, p), (ln, n)) if y != "0" and x not in cct.nodes]
        if missing:
            raise PortError(f"node '{missing[0]}' is inside a two-port written as one TF/GY "
                            "element: use one of the two-port's terminals")
        try:
            y = sympy.sympify(cct.admittance(lp, ln).sympy)
        except ValueError as exc:
            y = None
            try:
                short = sympy.simplify(cct.impedance(lp, ln).sympy) == 0
            except ValueError:
                short = False
            if not short:
                raise _Unsolvable(" ".join(str(exc).split())) from None
    if y is None or y.has(sympy.zoo, sympy.oo, sympy.nan):
        raise PortError(f"the port {p}-{n} is short-circuited (Y infinite): a voltage "
                        "source (set to zero) or a wire joins its nodes")
    y = sympy.cancel(sympy.together(y))
    if y == 0:
        return (0.0 if not symbolic else sympy.Integer(0),), (1.0 if not symbolic else
                                                              sympy.Integer(1),)
    top, bottom = sympy.fraction(y)
    num = tuple(sympy.Poly(top, ssym).all_coeffs())
    den = tuple(sympy.Poly(bottom, ssym).all_coeffs())
    if symbolic:
        return _sign_normalised(tuple(sympy.factor(c) for c in num),
                                tuple(sympy.factor(c) for c in den))
    lead = den[0]
    return tuple(float(c / lead) for c in num), tuple(float(c / lead) for c in den)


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
