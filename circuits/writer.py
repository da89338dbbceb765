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

import math
from dataclasses import fields as dc_fields
from typing import Callable

from . import elements as el
from .directives import AcSpec, NoiseSpec, OpSpec, PrintSpec, PzSpec, SensSpec, SpSpec, TranSpec
from .expr import parse_expr
from .expr import render_expr as _render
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
        return ("PWL(" + " ".join(f"{number_text(t)} {number_text(v)}" for t, v in zip(w.times, w.values))
                + ")" + (f" td={number_text(w.td)}" if w.td else "")
                + (f" r={number_text(w.r)}" if w.r is not None else ""))
    values = [getattr(w, f) for f in w.fields]
    defaults = {f.name: f.default for f in dc_fields(w)}
    n = len(values)
    # TRNOISE keeps its 1/f fields spelled out, TRNOISE(na nt 0 0), as ngspice documents it
    keep = 4 if isinstance(w, el.TrNoise) else w.required
    while n > keep and values[n - 1] == defaults[w.fields[n - 1]]:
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
    if hasattr(e, "card_text"):  # VALUE/POLY sources, T lines (circuits.controlled, .tline)
        return e.card_text(number_text)
    if isinstance(e, el.Source):
        return f"{e.name} {nodes}{_source_spec(e)}"
    if isinstance(e, (el.CCCS, el.CCVS)):
        return f"{e.name} {nodes} {e.control} {value}"
    ic = getattr(e, "ic", None)
    extra = f" ic={number_text(ic)}" if ic is not None else ""
    if isinstance(e, (el.Resistor, el.Capacitor, el.Inductor)):  # those not at their defaults
        defaults = {f.name: f.default for f in dc_fields(e)}
        for key in (k for k in type(e).options if k != "ic"):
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
        return (f".sp {spec.sweep} {spec.points} {number_text(spec.fstart)} "
                f"{number_text(spec.fstop)}" + (" 1" if spec.noise else ""))
    if isinstance(spec, SensSpec):
        tail = (f" ac {spec.sweep} {spec.points} {number_text(spec.fstart)} "
                f"{number_text(spec.fstop)}" if spec.sweep else "")
        return f".sens {spec.output.text}{tail}"
    if isinstance(spec, PzSpec):
        return f".pz {spec.in_p} {spec.in_n} {spec.out_p} {spec.out_n} {spec.input} {spec.which}"
    if spec.kind in ("dc", "tf"):  # circuits.dotcards_dc
        return spec.card()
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
        if ngspice and (p.analysis == "op" or p.analysis == "dc" and not any(
                a.kind == "dc" for a in netlist.analyses)):
            continue  # ngspice prints the operating point by itself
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
    for card, values in ((".ic", netlist.ic), (".nodeset", netlist.nodeset)):
        if values:
            lines.append(card + " " + " ".join(f"v({n})={number_text(v)}" for n, v in values))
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
            params += [("m", number_text(item.m))] if item.m != 1.0 else []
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
        Title line; the ``*@`` annotations (one line each); ``.param`` cards
        with their expression text; the ``.subckt``
        definitions the netlist instantiates (so no ``.include`` is needed);
        top-level elements (``{expr}`` values where the element has one, else
        exact numbers) and ``X`` instances in file order; analysis, ``.print``
        and ``.options`` cards; ``.end``.  ``parse_string`` of the result gives
        equal elements, analyses, prints, options, parameter values and
        annotations (keys and arguments; their lines are renumbered).
    """
    # an annotation on the title line is written with the title
    notes = "".join(a.text() + "\n" for a in netlist.annotations
                    if (a.loc.path, a.loc.line) != (netlist.path, 1))
    lines = [f".param {p.name}={_rhs(p.expr)}" for p in netlist.params]
    for s in _used_subckts(netlist):
        lines += _subckt_lines(s, lambda c: card_text(c.tokens), _rhs, netlist.subckts)
    lines += _top_cards(netlist, exprs=True) + _directives(netlist, ngspice=False) + [".end"]
    return netlist.title + "\n" + notes + "\n".join(_wrap(x) for x in lines) + "\n"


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


# the lcapy writer lives in its own module; re-exported here
from .lcapy_writer import TWO_PORT_BODIES, to_lcapy  # noqa: E402  (imports this module)
