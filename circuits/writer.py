"""Netlist → text: the canonical ``.net`` file, an ngspice 39 ``.cir``, an lcapy netlist.

:func:`to_net` writes a netlist back as this project's SPICE subset so that
``parse_string(to_net(n))`` gives back the same elements, analyses, outputs,
options and parameter values (values are written with
:func:`~circuits.units.format_value`, which round-trips every float exactly;
PWL points read from a file are written inline).

:func:`to_ngspice` writes a self-contained deck for ``ngspice -b``.  The
flattened form writes every element at top level under its hierarchical name
(``e.x1.e1`` on nodes ``x1.mid``); ngspice 39 accepts those names verbatim
(checked by running it: element letters, F/H control and K inductor names
with dots all resolve, and ngspice's own expansion uses the same names), so
nothing is renamed.  ngspice 39 limits handled: no ``pi`` in its expressions
(written as a number); no ``.print op`` (dropped: the operating point is
printed anyway); ``.print noise`` only as ``.print noise all``; no ground in
``v(a,0)`` inside ``.print``; and an analysis is skipped ("no data saved")
unless ``.save all`` lists the printed vectors, which is added.

:func:`to_lcapy` writes lcapy 1.26 netlist text.  lcapy's current sources and
VCCSs drive current *out of* their first node, the opposite of SPICE, so their
output nodes are swapped; E, F, H, V and K read as in SPICE.  Two-port library
instances become one ``TF``/``GY`` element (:data:`TWO_PORT_BODIES`); the motor
is ``transformer(ep en mp mn, √km)`` and ``motor_fv`` is ``gyrator(mp mn ep en, √km)``.

Nothing here imports lcapy (or sympy) at module import time.
"""
from __future__ import annotations

import keyword
import math
import re
from dataclasses import fields as dc_fields
from typing import Callable, Literal, overload

from . import elements as el
from .directives import AcSpec, NoiseSpec, OpSpec, PrintSpec, PzSpec, SensSpec, SpSpec, TranSpec
from .expr import BinOp, Name, Neg, Node, Num, names, parse_expr
from .lexer import Card, Token, card_text
from .netlist import Instance, Netlist, SubcktDef
from .units import format_value, is_number

__all__ = ["to_net", "to_ngspice", "to_lcapy", "analysis_card", "number_text", "waveform_text",
           "TWO_PORT_BODIES"]

_WIDTH = 100  # continue longer cards on '+' lines


# --------------------------------------------------------------------------- shared pieces
def number_text(x: float) -> str:
    """A SPICE number that parses back to exactly ``x``."""
    return "0" if x == 0 and math.copysign(1.0, x) > 0 else format_value(x)


def _rhs(text: str) -> str:
    """A parameter right-hand side: numbers as they are, anything else in braces."""
    return text if is_number(text) else "{" + text + "}"


def _wrap(line: str) -> str:
    """Split a long card at spaces outside braces into ``+`` continuation lines."""
    pieces: list[str] = []
    depth = 0
    for word in line.split(" "):
        if depth > 0:
            pieces[-1] += " " + word
        else:
            pieces.append(word)
        depth += word.count("{") - word.count("}")
    out = [[pieces[0]]]  # each line: at least two pieces (never a lone card head)
    for piece in pieces[1:]:
        if len(out[-1]) > 1 and len(" ".join(out[-1])) + 3 + len(piece) > _WIDTH:
            out.append([])
        out[-1].append(piece)
    return "\n+ ".join(" ".join(line) for line in out)


def waveform_text(w: el.Waveform) -> str:
    """``SIN(...)``, ``EXP(...)``, ``PULSE(...)`` (trailing defaults omitted), ``PWL(...)`` or ``TRNOISE(...)``."""
    if isinstance(w, el.Pwl):
        return "PWL(" + " ".join(f"{number_text(t)} {number_text(v)}" for t, v in zip(w.times, w.values)) + ")"
    values = [getattr(w, f) for f in w.fields]
    defaults = {f.name: f.default for f in dc_fields(w)}
    n = len(values)
    # TRNOISE keeps its 1/f fields spelled out, TRNOISE(na nt 0 0), as ngspice documents it
    while (n > w.required and values[n - 1] == defaults[w.fields[n - 1]]
           and not isinstance(w, el.TrNoise)):
        n -= 1
    if any(v is None for v in values[:n]):
        missing = w.fields[values.index(None)]
        raise ValueError(f"{w.keyword.upper()}: '{missing}' is omitted but a later field is "
                         "given; SPICE fields are positional")
    return f"{w.keyword.upper()}(" + " ".join(number_text(v) for v in values[:n]) + ")"


def _source_spec(e: el.Source) -> str:
    parts = []
    if e.dc is not None:
        parts.append(f"DC {number_text(e.dc)}")
    if e.ac_mag != 0 or e.ac_phase != 0:
        parts.append(f"AC {number_text(e.ac_mag)}" + (f" {number_text(e.ac_phase)}" if e.ac_phase else ""))
    if e.waveform is not None:
        parts.append(waveform_text(e.waveform))
    if getattr(e, "portnum", None) is not None:
        parts.append(f"portnum {e.portnum} z0 {number_text(e.z0)}")
    return "".join(" " + p for p in parts)


def _spice_card(e: el.Element, exprs: bool) -> str:
    """One element card; values as ``{expr}`` when ``exprs`` and the element has one."""
    expr = getattr(e, "expr", None)
    value = "{" + expr + "}" if exprs and expr is not None else number_text(getattr(e, "value", 0.0))
    if isinstance(e, el.Mutual):
        return f"{e.name} {e.inductors[0]} {e.inductors[1]} {value}"
    nodes = " ".join(e.nodes)
    if isinstance(e, el.Source):
        return f"{e.name} {nodes}{_source_spec(e)}"
    if isinstance(e, (el.CCCS, el.CCVS)):
        return f"{e.name} {nodes} {e.control} {value}"
    ic = getattr(e, "ic", None)
    extra = f" ic={number_text(ic)}" if ic is not None else ""
    if isinstance(e, el.Resistor):  # instance parameters that differ from their defaults
        defaults = {f.name: f.default for f in dc_fields(e)}
        for key in el.Resistor.options:
            v = getattr(e, key)
            if v != defaults[key]:
                extra += f" {key}={int(v) if isinstance(v, bool) else number_text(v)}"
    return f"{e.name} {nodes} {value}{extra}"


def analysis_card(spec: AcSpec | TranSpec | NoiseSpec | OpSpec) -> str:
    """The SPICE card of an analysis spec, e.g. ``.ac dec 10 1 100k``."""
    if isinstance(spec, AcSpec):
        return f".ac {spec.sweep} {spec.points} {number_text(spec.fstart)} {number_text(spec.fstop)}"
    if isinstance(spec, TranSpec):
        args = [spec.tstep, spec.tstop]
        if spec.tstart != 0 or spec.tmax is not None:
            args.append(spec.tstart)
        if spec.tmax is not None:
            args.append(spec.tmax)
        return ".tran " + " ".join(map(number_text, args)) + (" uic" if spec.uic else "")
    if isinstance(spec, NoiseSpec):
        out = spec.output if spec.ref == "0" else f"{spec.output},{spec.ref}"
        card = (f".noise v({out}) {spec.source} {spec.sweep} {spec.points} "
                f"{number_text(spec.fstart)} {number_text(spec.fstop)}")
        return card + (f" {spec.pts_per_summary}" if spec.pts_per_summary is not None else "")
    if isinstance(spec, OpSpec):
        return ".op"
    if isinstance(spec, SpSpec):
        return f".sp {spec.sweep} {spec.points} {number_text(spec.fstart)} {number_text(spec.fstop)}"
    if isinstance(spec, SensSpec):
        tail = (f" ac {spec.sweep} {spec.points} {number_text(spec.fstart)} "
                f"{number_text(spec.fstop)}" if spec.sweep else "")
        return f".sens {spec.output.text}{tail}"
    if isinstance(spec, PzSpec):
        return f".pz {spec.in_p} {spec.in_n} {spec.out_p} {spec.out_n} {spec.input} {spec.which}"
    raise TypeError(f"not an analysis spec: {spec!r}")


def _print_card(p: PrintSpec, ngspice: bool = False) -> str:
    outs = [o.text for o in p.outputs]
    if ngspice:  # ngspice 39 cannot parse a ground reference inside .print: v(a,0) -> v(a)
        outs = [f"{o.quantity}{o.modifier}({o.args[0]})" if o.args[1:] == ("0",) else t
                for o, t in zip(p.outputs, outs)]
    return f".print {p.analysis} " + " ".join(outs)


def _directives(netlist: Netlist, ngspice: bool) -> list[str]:
    lines = [analysis_card(a) for a in netlist.analyses]
    prints, saved = [], {}
    for p in netlist.prints:
        if ngspice and p.analysis in ("op", "dc"):
            continue  # no .dc sweep here; ngspice prints the operating point by itself
        if ngspice and p.analysis == "noise":
            if ".print noise all" not in prints:
                prints.append(".print noise all")  # the only form ngspice 39 -b accepts
            continue
        prints.append(_print_card(p, ngspice))
        for o in p.outputs:
            saved.update((f"{o.quantity}({a})", None) for a in o.args if a != "0")
    if ngspice and prints:
        # ngspice 39 -b skips an analysis ("no data saved") when a vector is printed for two
        # analyses, or for one besides .noise, unless 'all' and the printed vectors are saved
        lines.append(" ".join([".save all", *saved]))
    lines += prints
    if netlist.options:
        opts = [k if v is True else f"{k}={number_text(v) if isinstance(v, float) else v}"
                for k, v in netlist.options]
        lines.append(".options " + " ".join(opts))
    return lines


def _used_subckts(netlist: Netlist) -> list[SubcktDef]:
    """The used top-level definitions; a nested one (``parent/name``) is written inside
    its parent by :func:`_subckt_lines`."""
    used = {i.subckt for i in netlist.instances}
    return [s for s in netlist.subckts if s.name in used and "/" not in s.name]


def _subckt_lines(s: SubcktDef, body: Callable[[Card], str],
                  rhs: Callable[[str], str], defs: tuple[SubcktDef, ...] = ()) -> list[str]:
    local = s.name.rpartition("/")[2]
    head = f".subckt {local} {' '.join(s.ports)}"
    if s.default_text:
        head += " params: " + " ".join(f"{n}={rhs(t)}" for n, t in s.default_text)
    inner = [line for d in defs if d.name.rpartition("/")[0] == s.name
             for line in _subckt_lines(d, body, rhs, defs)]
    return [head, *inner, *(body(c) for c in s.body), f".ends {local}"]


def _top_items(netlist: Netlist) -> list[el.Element | Instance]:
    """Top-level elements and ``X`` instances in file order (an instance stands where
    its first expanded element stood), so re-parsing keeps the element order."""
    tops = {i.name: i for i in netlist.instances if i.scope == ""}
    by_length = sorted(tops, key=len, reverse=True)
    items: list[el.Element | Instance] = []
    placed: set[str] = set()
    for e in netlist.elements:
        if e.scope == "":
            items.append(e)
            continue
        owner = next((n for n in by_length if e.scope == n or e.scope.startswith(n + ".")), None)
        if owner is not None and owner not in placed:
            placed.add(owner)
            items.append(tops[owner])
    items.extend(i for n, i in tops.items() if n not in placed)  # instances without elements
    return items


def _top_cards(netlist: Netlist, exprs: bool) -> list[str]:
    """Top-level element and ``X`` cards: expression text (``.net``) or numbers (ngspice)."""
    cards = []
    for item in _top_items(netlist):
        if isinstance(item, Instance):
            params = ([(k, _rhs(t)) for k, t in item.param_text] if exprs
                      else [(k, number_text(v)) for k, v in item.params])
            cards.append(f"{item.local_name or item.name} {' '.join(item.nodes)} {item.subckt}"
                         + "".join(f" {k}={v}" for k, v in params))
        else:
            cards.append(_spice_card(item, exprs))
    return cards


# --------------------------------------------------------------------------- .net
def to_net(netlist: Netlist) -> str:
    """Write a netlist as canonical ``.net`` text.

    Parameters
    ----------
    netlist : Netlist
        A parsed (or constructed) netlist.

    Returns
    -------
    str
        Title line; ``.param`` cards with their expression text; the ``.subckt``
        definitions the netlist instantiates (so no ``.include`` is needed);
        top-level elements (``{expr}`` values where the element has one, else
        exact numbers) and ``X`` instances in file order; analysis, ``.print``
        and ``.options`` cards; ``.end``.  ``parse_string`` of the result gives
        equal elements, analyses, prints, options and parameter values.
    """
    lines = [f".param {p.name}={_rhs(p.expr)}" for p in netlist.params]
    for s in _used_subckts(netlist):
        lines += _subckt_lines(s, lambda c: card_text(c.tokens), _rhs, netlist.subckts)
    lines += _top_cards(netlist, exprs=True) + _directives(netlist, ngspice=False) + [".end"]
    return netlist.title + "\n" + "\n".join(_wrap(x) for x in lines) + "\n"


# --------------------------------------------------------------------------- ngspice
def to_ngspice(netlist: Netlist, flatten: bool = True) -> str:
    """Write a self-contained ngspice 39 deck (run it with ``ngspice -b``).

    Parameters
    ----------
    netlist : Netlist
        A parsed netlist.
    flatten : bool
        True: every element at top level under its hierarchical name, with
        numeric values (no ``.param``, no ``.subckt``).  False: numeric
        ``.param`` cards, the used ``.subckt`` definitions inlined (their
        expressions re-spelled for ngspice), top-level elements with numeric
        values and ``X`` instances with numeric parameters.

    Returns
    -------
    str
        The deck, ending with the analysis, ``.print`` and ``.options`` cards.
    """
    lines: list[str] = []
    if flatten:
        lines += [_spice_card(e, exprs=False) for e in netlist.elements]
    else:
        lines += [f".param {p.name}={number_text(p.value)}" for p in netlist.params]
        for s in _used_subckts(netlist):
            lines += _subckt_lines(s, _ngspice_body_card, _ngspice_rhs, netlist.subckts)
        lines += _top_cards(netlist, exprs=False)
    lines += _directives(netlist, ngspice=True) + [".end"]
    return (netlist.title or "untitled") + "\n" + "\n".join(_wrap(x) for x in lines) + "\n"


def _ngspice_rhs(text: str) -> str:
    return text if is_number(text) else "{" + _render(parse_expr(text), "ngspice") + "}"


def _ngspice_body_card(card: Card) -> str:
    """A ``.subckt`` body card with every expression in ngspice's dialect."""
    toks = list(card.tokens)
    for i, t in enumerate(toks):
        after_eq = card.head == ".param" and i > 0 and toks[i - 1].text == "="
        if t.kind == "expr" or (after_eq and t.kind == "word" and not is_number(t.text)):
            toks[i] = Token(_render(parse_expr(t.text), "ngspice"), "expr", t.loc)
    return card_text(toks)


# --------------------------------------------------------------------------- expressions
_SYMPY_FUNCS = {"ln": "log", "abs": "Abs", "min": "Min", "max": "Max"}


def _render(node: Node, dialect: Literal["ngspice", "sympy"],
            symbol: Callable[[str], str] = lambda n: n) -> str:
    """Re-spell an expression tree, fully parenthesised, for ngspice (no ``pi``) or
    sympy/lcapy (other names for ``ln abs min max log10 pow``)."""
    def r(n: Node) -> str:
        if isinstance(n, Num):
            return repr(n.value)
        if isinstance(n, Name):
            if n.name == "pi":
                return "pi" if dialect == "sympy" else repr(math.pi)
            return symbol(n.name)
        if isinstance(n, Neg):
            return f"(-{r(n.operand)})"
        if isinstance(n, BinOp):
            return f"({r(n.left)} {n.op} {r(n.right)})"
        args = [r(a) for a in n.args]
        if dialect == "sympy" and n.func == "pow":
            return f"({args[0]} ** {args[1]})"
        if dialect == "sympy" and n.func == "log10":
            return f"log({args[0]}, 10)"
        func = _SYMPY_FUNCS.get(n.func, n.func) if dialect == "sympy" else n.func
        return f"{func}({', '.join(args)})"
    return r(node)


# --------------------------------------------------------------------------- lcapy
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
