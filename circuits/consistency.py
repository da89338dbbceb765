"""Checks across the cards of a flattened netlist (after every element is built):
controlling sources and couplings that name real elements, and outputs and analysis
ports that name real nodes and branches."""
from __future__ import annotations

import dataclasses

from . import elements as el
from .directives import NoiseSpec, PrintSpec, PzSpec, SensSpec, SpSpec
from .errors import DiagnosticSink, SourceLoc
from .lexer import Token

#: element kinds whose cards name no other element (their subclasses are checked)
_SELF_CONTAINED = frozenset({el.Resistor, el.Capacitor, el.Inductor, el.VoltageSource,
                             el.CurrentSource})


def cross_check(elements: list[el.Element], sink: DiagnosticSink,
                 tokens: dict[str, list[Token]]) -> list[el.Element]:
    def at(e: el.Element, k: int) -> SourceLoc:  # location of field k of e's card
        toks = tokens.get(e.key, [])
        return toks[k].loc if k < len(toks) else e.loc

    by_key: dict[str, el.Element] = {}
    for e in elements:
        first = by_key.setdefault(e.name.lower(), e)  # e.key, without a property call
        if first is not e:
            sink.error(e.loc, f"duplicate element name '{e.name}' (first defined at "
                       f"{first.loc.relative_to(e.loc)})")
    out: list[el.Element] = []
    for e in elements:
        if type(e) in _SELF_CONTAINED:  # names no other element: nothing to check
            out.append(e)
            continue
        if isinstance(e, (el.CCCS, el.CCVS)) or e.letter == "w":  # W: circuits.devices
            ctrl = by_key.get(e.control.lower())
            if not isinstance(ctrl, el.VoltageSource):
                what = "does not exist" if ctrl is None else f"is a {type(ctrl).__name__}"
                sink.error(at(e, 3), f"{e.name}: controlling element '{e.control}' {what}; "
                           "it must be a voltage source (V) through which the current flows")
        for c in getattr(e, "terms", ()):  # VALUE/POLY sources (circuits.controlled)
            ctrl = by_key.get(c.args[0].lower()) if c.quantity == "i" else None
            if c.quantity == "i" and (ctrl is None or ctrl.n_branches != 1):
                what = "does not exist" if ctrl is None else f"is a {type(ctrl).__name__}"
                sink.error(c.loc, f"{e.name}: i({c.args[0]}) reads a branch current, but "
                           f"'{c.args[0]}' {what}; name a V, E, H or L element")
        if isinstance(e, el.Mutual):
            inds = [by_key.get(n.lower()) for n in e.inductors]
            bad = [n for n, i in zip(e.inductors, inds) if not isinstance(i, el.Inductor)]
            if bad:
                what = ("does not exist" if by_key.get(bad[0].lower()) is None
                        else f"is a {type(by_key[bad[0].lower()]).__name__}")
                sink.error(at(e, 1 + e.inductors.index(bad[0])),
                           f"{e.name}: '{bad[0]}' {what}; K couples two inductors (L)")
                continue
            if inds[0] is inds[1]:
                sink.error(at(e, 2), f"{e.name}: couples '{e.inductors[0]}' with itself")
                continue
            e = dataclasses.replace(e, inductors=(inds[0].name, inds[1].name),
                                    inductances=(inds[0].value, inds[1].value),
                                    tcs=tuple((i.tc1, i.tc2, i.dtemp) for i in inds))
        out.append(e)
    return out


_BRANCH_KINDS = (el.VoltageSource, el.VCVS, el.CCVS, el.Inductor)


def _unreadable(probe, nodes, by_key) -> str | None:
    """Why ngspice 39 cannot read one ``.print`` output of this circuit (None: it can)."""
    if probe.quantity == "v":
        missing = [n for n in probe.args if n != el.GROUND and n not in nodes]
        return f"{probe.text}: no node '{missing[0]}' in the netlist" if missing else None
    if probe.quantity == "expr":
        from .outexpr import parse_output_expr
        for _, q in parse_output_expr(probe.args[1]).vectors:
            bad = ([n for n in q.args if n != el.GROUND and n not in nodes]
                   if q.quantity == "v" else [] if q.quantity == "noise" or
                   isinstance(by_key.get(q.args[0]), _BRANCH_KINDS) else [q.args[0]])
            if bad:
                return (f"{probe.args[1]}: no {'node' if q.quantity == 'v' else 'branch current'}"
                        f" '{bad[0]}' in the netlist")
    if probe.quantity == "i":
        e = by_key.get(probe.args[0])
        if not isinstance(e, _BRANCH_KINDS):
            what = "no such element" if e is None else f"{e.name} has no branch current"
            return f"{probe.text}: {what} (i() is of a V, E, H or L element)"
    return None


def check_outputs(elements: list[el.Element], analyses, prints: tuple[PrintSpec, ...],
                   sink: DiagnosticSink, output_locs: dict[int, list[SourceLoc]]
                   ) -> tuple[PrintSpec, ...]:
    """Check the outputs of the .print cards; a card with an output naming a node, element
    or branch current the circuit does not have is ignored with a warning (as ngspice 39:
    "can't parse ...: ignored", and nothing of the line is printed)."""
    nodes = {n for e in elements for n in e.nodes}
    by_key = {e.name.lower(): e for e in elements}  # e.key, without a property call
    kept_prints = []
    for p in prints:
        locs = output_locs.get(id(p), [])
        why = None
        for k, probe in enumerate(p.outputs):
            loc = locs[k] if k < len(locs) else p.loc
            why = _unreadable(probe, nodes, by_key)
            if why:
                break
        if why:
            # ngspice 39 prints nothing of the line (checked live): circuits.printcheck
            from .printcheck import unreadable
            unreadable(sink, loc, why)
        elif p.outputs:  # pz, sens, sp and tf cards list none: their analyses print all
            kept_prints.append(p)
    for a in analyses:
        if isinstance(a, SpSpec):
            ports = sorted((e.portnum, e.name) for e in elements
                           if getattr(e, "portnum", None) is not None)
            numbers = [p for p, _ in ports]
            if not ports:
                sink.error(a.loc, ".sp needs ports: voltage sources with 'portnum N'")
            elif numbers != list(range(1, len(numbers) + 1)):
                sink.error(a.loc, f".sp: ports must be numbered 1..{len(numbers)} once each, "
                           f"got {', '.join(f'{n} ({s})' for n, s in ports)}")
        if isinstance(a, SensSpec):
            p = a.output
            bad = ([n for n in p.args if n != el.GROUND and n not in nodes] if p.quantity == "v"
                   else [] if isinstance(by_key.get(p.args[0]), _BRANCH_KINDS) else [p.args[0]])
            if bad:
                sink.error(a.loc, f".sens {p.text}: no {'node' if p.quantity == 'v' else 'branch current'} "
                           f"'{bad[0]}' in the netlist")
        if isinstance(a, PzSpec):
            for n in (a.in_p, a.in_n, a.out_p, a.out_n):
                if n != el.GROUND and n not in nodes:
                    sink.error(a.loc, f".pz: no node '{n}' in the netlist")
        if isinstance(a, NoiseSpec):
            for n in (a.output, a.ref):
                if n != el.GROUND and n not in nodes:
                    sink.error(a.loc, f".noise: no node '{n}' in the netlist")
            src = by_key.get(a.source.lower())
            if not isinstance(src, el.Source):
                sink.error(a.loc, f".noise: input source '{a.source}' is not an independent "
                           "V or I source of this netlist")
    return tuple(kept_prints)


def check_fours(elements: list[el.Element], fours: tuple, sink: DiagnosticSink) -> tuple:
    """The ``.four`` cards whose outputs the circuit has; a card reading a node or branch
    current it does not have is ignored as a whole with a warning, as ngspice 39 does
    (checked live: "no such function as i, or i(r1) is not available", none of the card's
    outputs printed, exit 0)."""
    from .directives import Probe
    from .outexpr import parse_output_expr
    nodes = {n for e in elements for n in e.nodes}
    by_key = {e.name.lower(): e for e in elements}
    kept = []
    for f in fours:
        why = next((w for t in f.outputs for _, q in parse_output_expr(t).vectors
                    if q.quantity != "noise"
                    and (w := _unreadable(Probe(q.quantity, q.args), nodes, by_key))), None)
        if why:
            sink.warning(f.loc, f".four: {why}; ngspice 39 reports \"no such function ..., "
                         "or ... is not available\", prints none of this card's outputs and "
                         "runs on, so the whole card is ignored")
        else:
            kept.append(f)
    return tuple(kept)


def check_measures(elements: list[el.Element], measures: tuple, params: frozenset[str],
                   sink: DiagnosticSink) -> tuple:
    """The ``.meas`` cards whose vectors the circuit has.  ngspice 39 (checked live) reads a
    vector it lacks (``i(R1)`` of a resistor, ``v(9)``) written as it is as "no such vector",
    fails that measurement and runs on: the card is ignored with a warning.  Inside braces
    (a .param expression to ngspice: "Undefined parameter") or ``par('…')`` (a B source:
    "unknown controlling source") it stops, and the card is refused here.  ``params``: the
    .param names the expressions may read."""
    from .directives import Probe
    from .outexpr import parse_output_expr
    nodes = {n for e in elements for n in e.nodes}
    by_key = {e.name.lower(): e for e in elements}
    kept = []
    for m in measures:
        texts = [t for c in (m, m.trig, m.targ, m.when) if c is not None
                 for t in (getattr(c, "expr", None), getattr(c, "expr2", None)) if t]
        why = next(((w, q) for t in texts for _, q in parse_output_expr(t, params).vectors
                    if q.quantity != "noise"
                    and (w := _unreadable(Probe(q.quantity, q.args), nodes, by_key))), None)
        if why is None:
            kept.append(m)
            continue
        line = m.loc.text.lower()
        spelled = f"{why[1].quantity}{why[1].modifier}({','.join(why[1].args)})"
        at = line.replace(" ", "").find(spelled)
        col = _column_of(line, at) if at >= 0 else m.loc.col
        before = line[:col - 1]
        loc = m.loc.at_col(col)
        if before.count("{") > before.count("}"):
            sink.error(loc, f".meas: {why[0]}; inside braces ngspice 39 reads it as a "
                       ".param expression and stops (\"Undefined parameter\")")
        elif before.count("'") % 2:
            sink.error(loc, f".meas: {why[0]}; in par('…') ngspice 39 makes it a B source "
                       "and stops (\"unknown controlling source\")")
        else:
            sink.warning(loc, f".meas: {why[0]}; ngspice 39 reports \"no such vector as "
                         f"{spelled}\", prints no value for it and runs on, so the card is "
                         "ignored")
    return tuple(kept)


def _column_of(line: str, k: int) -> int:
    """The 1-based column of the ``k``-th non-blank character of ``line``."""
    seen = -1
    for col, ch in enumerate(line, 1):
        if ch != " ":
            seen += 1
            if seen == k:
                return col
    return 1
