"""Dot cards (``.ac .tran .noise .op .print .options``) → frozen specs."""
from __future__ import annotations

import math

from .cards import CardError, Scope, is_value_token
from .directives import (
    AcSpec,
    NoiseSpec,
    OpSpec,
    PrintSpec,
    Probe,
    PzSpec,
    SensSpec,
    SpSpec,
    TranSpec,
)
from .lexer import Token

SWEEPS = ("dec", "oct", "lin")
#: Most frequencies of one sweep, and most output times of one transient.
MAX_POINTS = 10_000_000
#: Options that must be numbers (ngspice reads them as such).
NUMERIC_OPTIONS = ("seed", "reltol", "abstol", "vntol", "gmin", "temp", "tnom", "itl1", "itl2",
                   "itl4", "trtol", "chgtol", "pivtol", "pivrel", "nfreqs", "fourgridsize",
                   "polydegree")
#: ngspice options that add an element at every node (they change a linear circuit's answer).
SHUNT_OPTIONS = {"rshunt": "resistor", "cshunt": "capacitor"}
PRINT_ANALYSES = ("ac", "tran", "noise", "op", "dc", "pz", "sens", "sp", "tf")
_PROBE_HEADS = {f"{q}{m}": (q, m) for q in "vi" for m in ("", "m", "p", "r", "i", "db")}


def build_directive(tokens: list[Token], scope: Scope):
    """Build the spec of an analysis, ``.print`` or ``.options`` card (or ``None``)."""
    head = tokens[0].lower
    try:
        if head == ".ac":
            return _ac(tokens, scope)
        if head == ".tran":
            return _tran(tokens, scope)
        if head == ".noise":
            return _noise(tokens, scope)
        if head == ".op":
            if len(tokens) > 1:
                scope.fail(tokens[1].loc, ".op takes no arguments")
            return OpSpec(loc=tokens[0].loc)
        if head == ".pz":
            return _pz(tokens, scope)
        if head == ".sens":
            return _sens(tokens, scope)
        if head == ".sp":
            kind, pts, f1, f2 = _sweep(tokens, 1, scope, ".sp")
            noise = False
            if len(tokens) > 5:  # ngspice 39's donoise flag (analog.spnoise)
                flag = scope.value(tokens[5], ".sp noise flag")[0]
                if flag not in (0.0, 1.0):
                    scope.fail(tokens[5].loc, f".sp noise flag must be 0 or 1, got {flag:g} "
                               "(write .sp dec|oct|lin N fstart fstop [1])")
                noise = flag == 1.0
            if len(tokens) > 6:
                scope.fail(tokens[6].loc, f"unexpected '{tokens[6].text}' after the .sp noise "
                           "flag (write .sp dec|oct|lin N fstart fstop [1])")
            return SpSpec(kind, pts, f1, f2, noise, loc=tokens[0].loc)
        if head in (".print", ".plot"):  # .plot: a line-printer plot in ngspice, same outputs
            return _print(tokens, scope)
        if head in (".options", ".option", ".opt"):
            return _options(tokens, scope)
    except CardError:
        return None
    raise AssertionError(head)  # pragma: no cover


def _sweep(tokens: list[Token], i: int, scope: Scope, card: str) -> tuple[str, int, float, float]:
    if len(tokens) < i + 4:
        scope.fail(tokens[0].loc, f"{card} needs: dec|oct|lin points fstart fstop")
    kind = tokens[i].lower
    if kind not in SWEEPS:
        scope.fail(tokens[i].loc, f"sweep type must be dec, oct or lin, got '{tokens[i].text}'")
    pts = scope.value(tokens[i + 1], "number of points")[0]
    if pts != int(pts) or pts < 1:
        scope.fail(tokens[i + 1].loc, f"number of points must be a positive integer, got {pts:g}")
    f1 = scope.value(tokens[i + 2], "start frequency [Hz]")[0]
    f2 = scope.value(tokens[i + 3], "stop frequency [Hz]")[0]
    if kind != "lin" and f1 <= 0:
        scope.fail(tokens[i + 2].loc, f"a {kind} sweep needs fstart > 0 Hz, got {f1:g}")
    if f1 < 0:
        scope.fail(tokens[i + 2].loc, f"fstart must be >= 0 Hz, got {f1:g}")
    if f2 < f1:
        scope.fail(tokens[i + 3].loc, f"fstop ({f2:g} Hz) is below fstart ({f1:g} Hz)")
    total = pts if kind == "lin" else pts * math.log(f2 / f1) / math.log(10.0 if kind == "dec"
                                                                         else 2.0) + 1
    if total > MAX_POINTS:
        scope.fail(tokens[i + 1].loc, f"{card} {kind} {pts:g} {f1:g} {f2:g} asks for {total:.3g} "
                   f"frequencies, above the limit of {MAX_POINTS:.0e}")
    return kind, int(pts), f1, f2


def _ac(tokens: list[Token], scope: Scope) -> AcSpec:
    kind, pts, f1, f2 = _sweep(tokens, 1, scope, ".ac")
    if len(tokens) > 5:
        scope.fail(tokens[5].loc, f"unexpected '{tokens[5].text}' after .ac sweep")
    if kind == "dec" and math.floor(pts * math.log10(f2 / f1)) < 1:
        # ngspice 39 stretches a .ac dec step to end at fstop, from floor(N·decades) steps:
        # with none it computes no point (analog.sweep)
        scope.fail(tokens[4].loc, f".ac dec {pts}: the span {f1:g} .. {f2:g} Hz is shorter than "
                   f"one step (1/{pts} decade); ngspice 39 computes no point for it (use more "
                   "points per decade or a wider span)")
    return AcSpec(kind, pts, f1, f2, loc=tokens[0].loc)


def _pz(tokens: list[Token], scope: Scope) -> PzSpec:
    if len(tokens) != 7:
        scope.fail(tokens[0].loc, ".pz needs: in+ in- out+ out- vol|cur pol|zer|pz")
    nodes = []
    for t in tokens[1:5]:
        if t.kind != "word":
            scope.fail(t.loc, f"expected a node name, got '{t.text}'")
        nodes.append("0" if t.lower in ("0", "gnd") else t.lower)
    if tokens[5].lower not in ("vol", "cur"):
        scope.fail(tokens[5].loc, f".pz input must be vol or cur, got '{tokens[5].text}'")
    if tokens[6].lower not in ("pol", "zer", "pz"):
        scope.fail(tokens[6].loc, f".pz asks for pol, zer or pz, got '{tokens[6].text}'")
    if nodes[0] == nodes[1]:
        scope.fail(tokens[2].loc, ".pz: the input port's two nodes are the same")
    return PzSpec(*nodes, tokens[5].lower, tokens[6].lower, loc=tokens[0].loc)


def _sens(tokens: list[Token], scope: Scope) -> SensSpec:
    if len(tokens) < 2:
        scope.fail(tokens[0].loc, ".sens needs an output: .sens v(a[,b])|i(Vx) [ac dec N f1 f2]")
    probe, i = parse_probe(tokens, 1, scope)
    if probe.modifier:
        scope.fail(tokens[1].loc, f".sens {probe.text}: no magnitude/phase modifiers")
    if i == len(tokens):
        return SensSpec(probe, loc=tokens[0].loc)
    if tokens[i].lower != "ac":
        scope.fail(tokens[i].loc, f"expected 'ac' and a sweep after the .sens output, got "
                   f"'{tokens[i].text}' (a DC sweep of .sens is not supported)")
    kind, pts, f1, f2 = _sweep(tokens, i + 1, scope, ".sens ac")
    if len(tokens) > i + 5:
        scope.fail(tokens[i + 5].loc, f"unexpected '{tokens[i + 5].text}' after the .sens sweep")
    return SensSpec(probe, kind, pts, f1, f2, loc=tokens[0].loc)


def _tran(tokens: list[Token], scope: Scope) -> TranSpec:
    args = tokens[1:]
    uic = bool(args) and args[-1].lower == "uic"
    if uic:
        args = args[:-1]
    if not 2 <= len(args) <= 4:
        scope.fail(tokens[0].loc, ".tran needs: tstep tstop [tstart [tmax]] [uic]")
    names = ("tstep [s]", "tstop [s]", "tstart [s]", "tmax [s]")
    vals = [scope.value(t, n)[0] for t, n in zip(args, names)]
    tstep, tstop = vals[0], vals[1]
    tstart = vals[2] if len(vals) > 2 else 0.0
    tmax = vals[3] if len(vals) > 3 else None
    if tstep <= 0:
        scope.fail(args[0].loc, f"tstep must be > 0 s, got {tstep:g}")
    if tstart < 0 or tstart >= tstop:
        scope.fail(args[min(2, len(args) - 1)].loc,
                   f"need 0 <= tstart < tstop, got tstart={tstart:g} s, tstop={tstop:g} s")
    if tmax is not None and tmax <= 0:
        scope.fail(args[3].loc, f"tmax must be > 0 s, got {tmax:g}")
    if (tstop - tstart) / tstep > MAX_POINTS:
        scope.fail(args[0].loc, f".tran {tstep:g} {tstop:g}: {(tstop - tstart) / tstep:.3g} output "
                   f"steps, above the limit of {MAX_POINTS:.0e} (raise tstep)")
    return TranSpec(tstep, tstop, tstart, tmax, uic, loc=tokens[0].loc)


def parse_probe(tokens: list[Token], i: int, scope: Scope) -> tuple[Probe, int]:
    """Parse ``v(a)``, ``v(a,b)``, ``vdb(a)``, ``i(V1)`` starting at token ``i``."""
    head = tokens[i]
    if head.text.startswith("@"):
        from .printcheck import device_parameter
        scope.fail(head.loc, device_parameter(head.text))
    if head.lower not in _PROBE_HEADS or i + 1 >= len(tokens) or tokens[i + 1].text != "(":
        scope.fail(head.loc, f"expected an output like v(node), v(a,b) or i(Vname), "
                   f"got '{head.text}'")
    q, mod = _PROBE_HEADS[head.lower]
    j = i + 2
    args: list[str] = []
    while j < len(tokens) and tokens[j].text != ")":
        if tokens[j].text != ",":
            args.append(tokens[j].lower)
        j += 1
    if j >= len(tokens):
        scope.fail(head.loc, f"'{head.text}(' is not closed")
    if not (1 <= len(args) <= (2 if q == "v" else 1)):
        scope.fail(head.loc, f"{head.text}() takes {'one or two nodes' if q == 'v' else 'one element'}")
    if q == "v":
        args = ["0" if a == "gnd" else a for a in args]
    return Probe(q, tuple(args), mod), j + 1


def _noise(tokens: list[Token], scope: Scope) -> NoiseSpec:
    if len(tokens) < 2:
        scope.fail(tokens[0].loc, ".noise needs: v(out[,ref]) SRC dec|oct|lin N fstart fstop")
    probe, i = parse_probe(tokens, 1, scope)
    if probe.quantity != "v" or probe.modifier:
        scope.fail(tokens[1].loc, ".noise output must be v(out) or v(out,ref)")
    if i >= len(tokens):
        scope.fail(tokens[-1].loc, ".noise needs the input source name after the output")
    src = tokens[i]
    if src.kind != "word" or src.lower[0] not in "vi":
        scope.fail(src.loc, f"the .noise input must be a V or I source, got '{src.text}'")
    kind, pts, f1, f2 = _sweep(tokens, i + 1, scope, ".noise")
    summary = None
    if len(tokens) > i + 5:
        summary = int(scope.value(tokens[i + 5], "points per summary")[0])
    if len(tokens) > i + 6:
        scope.fail(tokens[i + 6].loc, f"unexpected '{tokens[i + 6].text}'")
    ref = probe.args[1] if len(probe.args) > 1 else "0"
    return NoiseSpec(probe.args[0], ref, src.text, kind, pts, f1, f2, summary, loc=tokens[0].loc)


def _print(tokens: list[Token], scope: Scope) -> PrintSpec | None:
    """A ``.print``/``.plot`` card; one that ngspice 39 cannot read is ignored with a
    warning (ngspice never stops for it: :mod:`circuits.printcheck`)."""
    mark = len(scope.sink.items)
    try:
        return _print_card(tokens, scope)
    except CardError:
        from .printcheck import ignore_card
        ignore_card(scope.sink, mark, tokens[0].lower)
        return None


def _print_card(tokens: list[Token], scope: Scope) -> PrintSpec | None:
    if len(tokens) >= 2 and tokens[1].lower in _PROBE_HEADS:
        # ngspice 39 ignores a .print without its analysis ("no nodes given")
        scope.sink.warning(tokens[1].loc, f"{tokens[0].text} without an analysis type "
                           f"({', '.join(PRINT_ANALYSES)}) is ignored, as in ngspice")
        return None
    if len(tokens) < 3:
        scope.fail(tokens[0].loc, f"{tokens[0].text} needs an analysis type and at least one output")
    kind = tokens[1].lower
    if kind not in PRINT_ANALYSES:
        scope.fail(tokens[1].loc, f".print analysis must be one of {', '.join(PRINT_ANALYSES)}, "
                   f"got '{tokens[1].text}'")
    outputs: list[Probe] = []
    i = 2
    if kind == "tf":
        _tf_print_warnings(tokens, scope.sink)
        return PrintSpec(kind, (), loc=tokens[0].loc)
    if kind in ("pz", "sens", "sp"):
        # every pole, zero, sensitivity or port parameter is printed and written anyway
        if not (len(tokens) == 3 and tokens[2].lower == "all"):
            scope.sink.warning(tokens[2].loc, f"{tokens[0].text} {kind}: the {kind} analysis "
                               "always reports all its results; the list is ignored")
        return PrintSpec(kind, (), loc=tokens[0].loc)
    while i < len(tokens):
        if kind == "noise" and tokens[i].lower in ("onoise", "inoise"):
            outputs.append(Probe("noise", (tokens[i].lower,)))
            i += 1
            continue
        if kind == "noise" and tokens[i].lower == "all":  # ngspice 39 -b's own form: both
            outputs += [Probe("noise", (n,)) for n in ("onoise", "inoise")
                        if Probe("noise", (n,)) not in outputs]
            i += 1
            continue
        expr = _expression(tokens, i, scope, kind)
        if expr is not None:
            outputs.append(expr[0])
            i = expr[1]
            continue
        start = tokens[i]
        probe, i = parse_probe(tokens, i, scope)
        if probe.modifier and kind not in ("ac",):
            scope.fail(start.loc, f"{probe.text}: magnitude/phase modifiers are for .print ac")
        outputs.append(probe)
    return PrintSpec(kind, tuple(outputs), loc=tokens[0].loc)


#: How the names of ``.tf``'s three results begin or end (ngspice 39's tfanal.c).
TF_RESULT_NAMES = ("transfer_function", "#input_impedance", "output_impedance_at_",
                   "#output_impedance")


def _tf_print_warnings(tokens: list[Token], sink) -> None:
    """``.print tf OUT…``, as ngspice 39 (checked live): it prints its three results
    whatever the card says, a table of them for ``all``, and ignores an output that is not
    one of them ("can't parse 'b': ignored" for ``v(b)``).  Here ``.tf`` always prints and
    writes all three; ``all`` and the results' own names pass silently, anything else is
    ignored with a located warning."""
    i = 2
    while i < len(tokens):
        start, text = tokens[i], tokens[i].lower
        i += 1
        if i < len(tokens) and tokens[i].text == "(":  # v(a,b), output_impedance_at_v(b)
            while i < len(tokens) and tokens[i].text != ")":
                text += tokens[i].lower
                i += 1
            text += ")" if i < len(tokens) else ""
            i += 1
        if text == "all" or any(text.startswith(n) or n in text for n in TF_RESULT_NAMES):
            continue
        sink.warning(start.loc, f".print tf {text}: not a result of .tf (transfer_function, "
                     "<src>#input_impedance, output_impedance_at_v(...) or "
                     "<vx>#output_impedance); ignored, as ngspice 39 does: .tf prints and "
                     "writes all three (write .print tf all)")


def print_output_tokens(tokens: list[Token], scope: Scope) -> list[Token]:
    """The first token of each output of a well-formed ``.print`` card, in order
    (for messages that point at one output)."""
    out: list[Token] = []
    i = 2
    if len(tokens) > 1 and tokens[1].lower in ("pz", "sens", "sp", "tf"):
        return out  # their outputs are not probes (see _print)
    while i < len(tokens):
        out.append(tokens[i])
        if tokens[i].lower == "all":  # stands for onoise and inoise (see _print)
            out.append(tokens[i])
            i += 1
        elif tokens[i].lower in ("onoise", "inoise"):
            i += 1
        else:
            from .outexpr import expression_output
            found = expression_output(tokens, i)
            i = found[2] if found else parse_probe(tokens, i, scope)[1]
    return out


def _expression(tokens: list[Token], i: int, scope: Scope, kind: str):
    """An expression output (``{…}``, ``par('…')``, ``v(a)-v(b)``) → (Probe, next index)."""
    from .expr import ExprError
    from .outexpr import expression_output, parse_output_expr
    found = expression_output(tokens, i)
    if found is None:
        return None
    column, text, end = found
    if kind not in ("tran", "ac", "dc"):
        scope.fail(tokens[i].loc, f".print {kind} '{text}': expression outputs are for "
                   ".print tran, ac and dc (print the plain outputs here)")
    try:
        parse_output_expr(text, frozenset())
    except ExprError as exc:
        scope.fail(tokens[i].loc, f"in the .print output '{text}': {exc}")
    return Probe("expr", (column, text)), end


def _options(tokens: list[Token], scope: Scope) -> tuple[tuple[str, object], ...]:
    out: list[tuple[str, object]] = []
    i = 1
    while i < len(tokens):
        tok = tokens[i]
        if tok.kind != "word":
            scope.fail(tok.loc, f"unexpected '{tok.text}' in .options")
        if tok.lower in SHUNT_OPTIONS:
            scope.fail(tok.loc, f"option {tok.lower} (a {SHUNT_OPTIONS[tok.lower]} from every "
                       "node to ground) is not supported: write those elements into the netlist")
        if tok.lower == "savecurrents":  # ngspice 39 writes i(@r1[i]), i(@c1[i])... (live)
            scope.sink.warning(tok.loc, "option savecurrents: ngspice 39 saves each device's "
                               "current (@r1[i], @c1[i], ...); those are not outputs of this "
                               "simulator, so the option is ignored (read a current through a "
                               "0 V source, i(Vx))")
        if i + 1 < len(tokens) and tokens[i + 1].text == "=":
            if i + 2 >= len(tokens):
                scope.fail(tokens[i + 1].loc, f"option '{tok.text}=' needs a value")
            val_tok = tokens[i + 2]
            value: object = (scope.value(val_tok, f"option {tok.lower}")[0]
                             if is_value_token(val_tok) else val_tok.lower)
            if tok.lower in NUMERIC_OPTIONS and not isinstance(value, float):
                scope.fail(val_tok.loc, f"option {tok.lower} needs a number, got '{val_tok.text}'")
            if tok.lower == "seed" and (value != int(value) or value < 0 or value >= 2 ** 63):
                scope.fail(val_tok.loc, f"option seed needs a whole number in 0 .. 2^63 - 1, "
                           f"got {value:g}")
            out.append((tok.lower, value))
            i += 3
            # a list value (`breakpoints=1ms,2ms` of other simulators): ngspice 39 ignores an
            # option it does not know, so the first item is kept and the rest skipped
            while i + 1 < len(tokens) and tokens[i].text == ",":
                i += 2
        else:
            out.append((tok.lower, True))
            i += 1
    return tuple(out)
