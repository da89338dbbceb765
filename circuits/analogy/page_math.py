"""The teaching page's formula: the driving-point immittance at a chosen port, as MathML.

The port is ``--port P N`` if given, else the netlist's declared ``*@ sws A B``, else
the two outer nodes of its ``*@ network`` members, else the nodes of its first
independent source — that source removed, so the formula is what the source drives
(set to zero, a velocity source would short its own port).  The page says which.

The immittance is :func:`circuits.immittance.port_immittance` (exact), the one
``python -m circuits immittance`` prints, bounded by :data:`FORMULA_LIMIT` elements
(the solve's time grows quickly with size, and a 12th-order polynomial teaches
nothing): above it, a netlist that declares ``*@ network`` gets the formula of that
network alone (``--only @network``); else, or when the port cannot be solved, the
page says why instead.
sympy is imported inside the functions.
"""
from __future__ import annotations

import html
import re
from collections import Counter
from dataclasses import dataclass, replace

from .. import elements as el
from ..immittance import Immittance, PortError, port_immittance
from ..netlist import Netlist
from ..roles import declared_roles
from ..selection import NETWORK, SelectionError, select

__all__ = ["FORMULA_LIMIT", "Port", "Formula", "choose_port", "formula"]

#: Most netlist elements whose immittance the page solves (each solve ≲ 0.3 s here).
FORMULA_LIMIT = 12


@dataclass(frozen=True)
class Port:
    """The port of the formula.

    Attributes
    ----------
    p, n : str
        Nodes (netlist spelling); ``Y`` is the current into ``p`` per volt of
        ``v(p) − v(n)`` (mobility analogy: force [N] per velocity [m/s]).
    why : str
        How it was chosen (``--port``, ``*@ sws`` at path:line, first source…).
    removed : str or None
        The source left out of the solved circuit (the default port of a source).
    """

    p: str
    n: str
    why: str
    removed: str | None = None


@dataclass(frozen=True)
class Formula:
    """The immittance shown, or why not.

    Attributes
    ----------
    port : Port or None
    mathml : str
        A ``<math>`` element (``data-y`` holds Y(s) in sympy syntax, full precision),
        or empty.
    reason : str
        Why there is no formula (empty when there is one).
    result : Immittance or None
    scope : str
        Empty for the whole circuit, else which part was solved (the declared
        ``*@ network`` alone when the whole is above the limit).
    """

    port: Port | None
    mathml: str = ""
    reason: str = ""
    result: Immittance | None = None
    scope: str = ""


def _node(name: str) -> str:
    return el.GROUND if name.lower() in ("0", "gnd") else name.lower()


def choose_port(netlist: Netlist, port: tuple[str, str] | None = None) -> Port | None:
    """The port of the formula (see the module notes); None if the netlist offers none."""
    if port is not None:
        return Port(_node(port[0]), _node(port[1]), "chosen with --port")
    roles = declared_roles(netlist.annotations, strict=False)
    if roles.sws:
        loc = roles.locs["sws"]
        return Port(_node(roles.sws[0]), _node(roles.sws[1]),
                    f"declared by '*@ sws' ({loc.path}:{loc.line})")
    if roles.network:
        ends = _outer_nodes(netlist, {x.lower() for x in roles.network})
        if ends:
            loc = roles.locs["network"]
            return Port(*ends, f"the outer nodes of '*@ network' ({loc.path}:{loc.line})")
    src = next((e for e in netlist.elements if isinstance(e, el.Source) and not e.scope), None)
    if src is None:
        return None
    a, b = src.nodes[:2] if src.nodes[0] != el.GROUND else src.nodes[1::-1]
    return Port(a, b, f"the nodes of {src.name}, the first source, removed to show what it "
                "drives", src.key)


def _outer_nodes(netlist: Netlist, members: set[str]) -> tuple[str, str] | None:
    """The two nodes where the members meet the rest of the circuit, if exactly two."""
    inside = [e for e in netlist.elements
              if e.key in members or (e.scope and e.scope.split(".")[0] in members)]
    outside = [e for e in netlist.elements if e not in inside]
    touched = Counter(n for e in inside for n in e.nodes[:2])
    rest = {n for e in outside for n in e.nodes}
    ends = sorted(n for n in touched if n in rest or n == el.GROUND)
    return (ends[0], ends[1]) if len(ends) == 2 else None


def formula(netlist: Netlist, port: Port | None, limit: int = FORMULA_LIMIT) -> Formula:
    """``Y(s)`` at ``port`` as presentation MathML, or the reason there is none.

    Parameters
    ----------
    netlist : Netlist
    port : Port or None
    limit : int
        Most elements solved (after removing ``port.removed``).

    Returns
    -------
    Formula
        Never raises for a circuit it cannot solve: the reason is in ``reason``.
    """
    if port is None:
        return Formula(None, reason="no port: declare '*@ sws A B' or give --port P N")
    solved = netlist
    if port.removed:
        solved = replace(netlist, elements=tuple(e for e in netlist.elements
                                                 if e.key != port.removed))
    size, only, alone = len(solved.elements), None, ""
    if size > limit and declared_roles(netlist.annotations, strict=False).network:
        try:   # the declared network alone: the formula a student can read
            chosen = select(netlist, [NETWORK])
        except SelectionError as exc:
            return Formula(port, reason=str(exc))
        size, only = len(chosen.elements), [NETWORK]
        alone = f"of the declared network alone ({chosen.origin}: {' '.join(chosen.names)})"
    elif size > limit:
        kept, loads = _without_loads(solved, port)
        if loads:   # the suspension without the bodies it carries (the seated human)
            size, only = len(select(solved, kept).elements), kept
            alone = ("without the load " + ", ".join(loads) + ", hanging from one port node: "
                     f"the circuit between {port.p} and {port.n} alone")
    if size > limit:
        return Formula(port, reason=f"{size} elements: more than the {limit} this page solves "
                       "exactly (the exact solve grows quickly with size); run  python -m circuits "
                       f"immittance {netlist.path} --port {port.p} {port.n}")
    try:
        result = port_immittance(solved, port.p, port.n, only=only)
    except (PortError, SelectionError) as exc:
        return Formula(port, reason=str(exc))
    except Exception as exc:   # the solver's own failures: the page says so, never a traceback
        return Formula(port, reason=f"the port could not be solved: {exc}")
    return Formula(port, _mathml(result), result=result, scope=alone)


def _without_loads(netlist: Netlist, port: Port) -> tuple[list[str], list[str]]:
    """The top-level names to keep, and the subcircuit loads left out (``Xh (seat_human)
    on seat``): instances whose nodes, ground aside, are one port node only."""
    ends = {port.p, port.n} - {el.GROUND}
    loads = [i for i in netlist.instances if not i.scope
             and len(set(i.nodes) - {el.GROUND}) == 1 and set(i.nodes) - {el.GROUND} <= ends]
    if not loads:
        return [], []
    kept = [e.name for e in netlist.elements if not e.scope]
    kept += [i.name for i in netlist.instances if not i.scope and i not in loads]
    return kept, [f"{i.name} ({i.subckt}) on {i.nodes[0]}" for i in loads]


def _mathml(result: Immittance) -> str:
    """``Y(s) = N(s)/D(s)``: 6 significant digits shown (integers as they are), the exact
    expression in ``data-y``."""
    import sympy
    from sympy.printing.mathml import mathml

    s = sympy.Symbol("s")

    def shown(coeffs):
        deg = len(coeffs) - 1
        return sum((sympy.Integer(c) if sympy.sympify(c).is_integer else sympy.Float(c, 6))
                   * s ** (deg - k) for k, c in enumerate(coeffs) if c != 0)

    if result.is_open:
        body, exact = "<mn>0</mn>", "0"
    else:
        num, den = result.exact_num or result.num, result.exact_den or result.den
        body = _numeric_entities(mathml(sympy.Mul(shown(num), sympy.Pow(shown(den), -1),
                                                  evaluate=False), printer="presentation"))
        exact = str(result.expression)
    return ('<math xmlns="http://www.w3.org/1998/Math/MathML" display="block" '
            f'data-y="{html.escape(exact)}"><mrow><mi>Y</mi><mo>(</mo><mi>s</mi><mo>)</mo>'
            f"<mo>=</mo>{body}</mrow></math>")


def _numeric_entities(text: str) -> str:
    """Named entities (``&InvisibleTimes;``) as numeric ones: the page stays well-formed XML."""
    from html.entities import html5

    def one(m: re.Match) -> str:
        if m.group(1) in ("amp", "lt", "gt", "quot", "apos"):
            return m.group(0)
        chars = html5.get(m.group(1) + ";")
        return "".join(f"&#{ord(c)};" for c in chars) if chars else m.group(0)

    return re.sub(r"&([A-Za-z][A-Za-z0-9]*);", one, text)
