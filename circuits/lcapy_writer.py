"""lcapy netlists of a circuit (:func:`to_lcapy`), for symbolic immittances and as an
independent oracle; the two-port library elements become lcapy's own ``TF``/``GY``.

Nothing here imports lcapy (or sympy) at module import time.
"""
from __future__ import annotations

import keyword
import math
import re
from typing import Callable, Literal, overload

from . import elements as el
from .expr import names, parse_expr
from .expr import render_expr as _render
from .lexer import card_text
from .netlist import Instance, Netlist, SubcktDef

#: The two-port library (``netlists/lib/twoports.lib``): ports, body as re-spelled by
#: :func:`circuits.lexer.card_text` in lower case, parameter, lcapy element, which
#: instance nodes it takes in order, and whether its value is √parameter.  lcapy's
#: ``TF a b c d T``: v(a,b) = T·v(c,d), i(c) = −T·i(a) (currents into a, c), i.e.
#: ``transformer`` with T = n; ``GY a b c d R``: v(c,d) = R·i(a), v(a,b) = −R·i(c),
#: i.e. ``gyrator``.  An instance becomes one element only if its definition matches.
TWO_PORT_BODIES: dict[str, tuple] = {
    "transformer": (("p1", "n1", "p2", "n2"), ("e1 p1 x p2 n2 {n}", "vsense x n1 0",
                    "f1 n2 p2 vsense {n}"), "n", "TF", (0, 1, 2, 3), False),
    "gyrator": (("p1", "n1", "p2", "n2"), ("g1 p1 n1 p2 n2 {1/r}", "g2 n2 p2 p1 n1 {1/r}"),
                "r", "GY", (0, 1, 2, 3), False),
    "motor": (("mp", "mn", "ep", "en"), ("e1 ep x mp mn {sqrt(km)}", "vsense x en 0",
              "f1 mn mp vsense {sqrt(km)}"), "km", "TF", (2, 3, 0, 1), True),
    "motor_fv": (("mp", "mn", "ep", "en"), ("g1 mp mn ep en {1/sqrt(km)}",
                 "g2 en ep mp mn {1/sqrt(km)}"), "km", "GY", (0, 1, 2, 3), True),
}

# lcapy 1.26 component types longer than one letter ('RV1' would be a potentiometer)
_LCAPY_LONGER = {"c": ("CCCS", "CCVS", "CPE", "Cable"), "f": ("FB", "FS"), "g": ("GY",),
                 "r": ("REL", "RV"), "v": ("VCCS", "VCVS", "VM")}
# Names lcapy reads as its own: domain variables, aliases and functions it adds to sympy's.
_LCAPY_RESERVED = frozenset(
    "s t f n k z j jw omega omega0 omega_0 Omega F W dt u h step delta abs rect tri trap "
    "sincn sincu psinc dtrect dsign ui us ramp rampstep".split())


def _is_twoport(s: SubcktDef) -> bool:
    spec = TWO_PORT_BODIES.get(s.name)
    body = tuple(" ".join(card_text(c.tokens).lower().split()) for c in s.body)
    return spec is not None and (s.ports, body, [n for n, _ in s.default_text]) == (
        spec[0], spec[1], [spec[2]])


class _Names:
    """An injective map of names onto lcapy-safe spellings."""

    def __init__(self) -> None:
        self.map: dict[str, str] = {"0": "0"}
        self.taken: set[str] = {"0"}

    def get(self, key: str, wanted: str) -> str:
        if key not in self.map:
            name, k = wanted, 2
            while name in self.taken:
                name, k = f"{wanted}_{k}", k + 1
            self.map[key] = name
            self.taken.add(name)
        return self.map[key]


def _lcapy_element_name(name: str) -> str:
    letter, rest = name[0].upper(), re.sub(r"\W", "_", name[1:])
    if any((letter + rest).startswith(t) for t in _LCAPY_LONGER.get(letter.lower(), ())):
        rest = "_" + rest
    return letter + rest


def _lcapy_symbol_ok(name: str) -> bool:
    import sympy  # lazily: only symbolic export needs sympy's namespace

    return not (keyword.iskeyword(name) or name in _LCAPY_RESERVED or name in sympy.__all__)


@overload
def to_lcapy(netlist: Netlist, symbolic: Literal[False] = ...) -> str: ...
@overload
def to_lcapy(netlist: Netlist, symbolic: Literal[True]) -> tuple[str, dict[str, float]]: ...


def to_lcapy(netlist: Netlist, symbolic: bool = False) -> str | tuple[str, dict[str, float]]:
    """Write lcapy (1.26) netlist text; load it with ``lcapy.Circuit(text)``.

    Parameters
    ----------
    netlist : Netlist
        A parsed netlist.
    symbolic : bool
        False: every value is a number.  True: each top-level element (and
        top-level two-port instance) whose value came from an expression that
        uses only global ``.param`` names is written as that expression in
        lcapy symbols; other values stay numeric.

    Returns
    -------
    str or (str, dict)
        With ``symbolic=False`` the text.  With ``symbolic=True`` a tuple
        ``(text, subs)`` where ``subs`` maps each lcapy symbol name used in the
        text to the value of its parameter (SI units), e.g.
        ``Circuit(text).impedance(1, 0).subs(subs)`` gives the numeric result.

    Notes
    -----
    Nodes: dots become underscores, ground stays ``0``; elements: the SPICE
    letter in upper case then the sanitised rest (``r.x1.r1`` → ``R_x1_r1``),
    made unique.  Parameters named like lcapy or sympy symbols (``s``, ``t``,
    ``f``, ``gamma``...) are written ``p_<name>``.  A source with an AC part
    becomes an s-domain source of value mag·exp(j·phase), so that
    ``Circuit(text)[node].V(s)`` is the AC response (a transfer function for
    ``AC 1``); any other source keeps its DC operating-point value.  Transient
    waveforms and L/C initial conditions are not exported.  Two-port library
    instances become one ``TF``/``GY`` element (:data:`TWO_PORT_BODIES`)
    unless another element reads a current inside it.
    """
    nodes, cpts, syms = _Names(), _Names(), _Names()
    glob = {p.name: p.value for p in netlist.params}
    subs: dict[str, float] = {}
    for e in netlist.elements:
        cpts.get(e.key, _lcapy_element_name(e.name))

    def node(n: str) -> str:
        return nodes.get(n, re.sub(r"\W", "_", n))

    def symbol(name: str) -> str:
        wanted = re.sub(r"\W", "_", name)
        s = syms.get(name, wanted if _lcapy_symbol_ok(wanted) else "p_" + wanted)
        subs[s] = glob[name]
        return s

    def value(x: float, expr: str | None, top: bool, wrap: Callable[[str], str] = str) -> str:
        if symbolic and top and expr is not None:
            tree = parse_expr(expr)
            if names(tree) <= glob.keys():
                return "{" + wrap(_render(tree, "sympy", symbol)) + "}"
        return repr(float(x))

    owners = _lcapy_twoports(netlist)
    written: set[str] = set()
    lines = [f"# {netlist.title}"] if netlist.title else []
    for e in netlist.elements:
        inst = owners.get(e.scope)
        if inst is not None:
            if inst.name not in written:
                written.add(inst.name)
                _, _, pname, kind, order, root = TWO_PORT_BODIES[inst.subckt]
                wrap = (lambda t: f"sqrt({t})") if root else str
                x = inst.param(pname)
                v = value(math.sqrt(x) if root else x, dict(inst.param_text).get(pname),
                          inst.scope == "", wrap)
                name = cpts.get("x:" + inst.name, kind + re.sub(r"\W", "_", inst.name))
                lines.append(f"{name} {' '.join(node(inst.nodes[k]) for k in order)} {v}")
            continue
        lines.append(_lcapy_card(e, cpts.map, node, value))
    text = "\n".join(lines) + "\n"
    return (text, subs) if symbolic else text


def _lcapy_twoports(netlist: Netlist) -> dict[str, Instance]:
    """Instances to write as TF/GY, keyed by instance path (= their elements' scope)."""
    lib = {s.name for s in netlist.subckts if _is_twoport(s)}
    found = {i.name: i for i in netlist.instances if i.subckt in lib}
    inside = {e.key: e.scope for e in netlist.elements if e.scope in found}
    for e in netlist.elements:  # keep the expansion if an outside element reads a current in it
        if e.scope not in found:
            for c in e.controls():
                found.pop(inside.get(c.lower(), ""), None)
    return found


def _lcapy_card(e: el.Element, cpt: dict[str, str], node: Callable[[str], str],
                value: Callable[..., str]) -> str:
    name, top = cpt[e.key], e.scope == ""
    if isinstance(e, el.Mutual):
        inductors = " ".join(cpt[x.lower()] for x in e.inductors)
        return f"{name} {inductors} {value(e.value, e.expr, top)}"
    n = [node(x) for x in e.nodes]
    if isinstance(e, (el.CurrentSource, el.VCCS)):
        n[0], n[1] = n[1], n[0]  # lcapy drives the current out of its first node
    if isinstance(e, el.Source):
        if e.ac_mag != 0 or e.ac_phase != 0:  # s-domain: node voltages V(s) = AC response
            phase = f"*exp(j*{e.ac_phase!r}*pi/180)" if e.ac_phase else ""
            spec = f"s {{{e.ac_mag!r}{phase}}}"
        else:
            spec = f"dc {float(e.dc_value())!r}"
        return f"{name} {n[0]} {n[1]} {spec}"
    if isinstance(e, (el.CCCS, el.CCVS)):
        return f"{name} {n[0]} {n[1]} {cpt[e.control.lower()]} {value(e.value, e.expr, top)}"
    return f"{name} {' '.join(n)} {value(e.value, e.expr, top)}"
