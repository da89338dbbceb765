"""``.dc``, ``.tf`` and ``.temp`` cards → frozen specs (ngspice 39's forms, checked live).

``.dc NAME start stop incr [NAME2 start2 stop2 incr2]`` sweeps an independent V or I
source (its DC value), a resistor (its resistance) or ``TEMP`` [°C]; the second sweep is
the outer one.  ngspice 39 also refuses, while their meaning is exact, and so they are
taken here with a warning: a global ``.param`` as NAME, and the sweep forms
``NAME lin N start stop``, ``NAME dec|oct N start stop`` and ``NAME list v1 v2 ...``.
``.tf OUT SRC``: the DC transfer function from an independent source to ``v(a[,b])`` or
``i(Vx)``.  ``.temp T``: the circuit temperature [°C].
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from .cards import CardError, Scope, is_value_token
from .directives import Probe
from .errors import DiagnosticSink, SourceLoc
from .lexer import Token

#: ngspice's end test of a linear sweep: a value counts while it is no more than this
#: beyond ``stop`` (an absolute DBL_EPSILON·1e3, in the sweep's own unit; dctrcurv.c).
END_TOLERANCE = 2.220446049250313e-16 * 1e3
#: Most points of one ``.dc`` analysis (both sweeps together).
MAX_DC_POINTS = 10_000_000
FORMS = ("lin", "dec", "oct", "list")


@dataclass(frozen=True)
class DcSweep:
    """One swept variable of ``.dc``.

    Attributes
    ----------
    name : str
        Lower case: a source or resistor name, ``temp``, or a global ``.param``.
    form : {"step", "lin", "dec", "oct", "list"}
        ``step``: ngspice's ``start stop incr``; ``lin|dec|oct``: ``N start stop`` (N points
        in all, per decade, per octave); ``list``: the values given.
    start, stop, incr : float
        Values in the swept quantity's unit [V, A, Ω, °C or the parameter's]; ``incr`` is
        the increment of ``step`` and N of ``lin|dec|oct``.
    values : tuple of float
        The ``list`` values.
    kind : {"v", "i", "r", "temp", "param"}
        What ``name`` is, once the netlist is known.
    """

    name: str
    form: Literal["step", "lin", "dec", "oct", "list"] = "step"
    start: float = 0.0
    stop: float = 0.0
    incr: float = 0.0
    values: tuple[float, ...] = ()
    kind: str = ""
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)

    @property
    def scale(self) -> str:
        """ngspice's name of the sweep's scale (``v-sweep``, ``i-sweep``, ``res-sweep``,
        ``temp-sweep``; ``param-sweep`` for the form ngspice 39 refuses)."""
        return {"v": "v-sweep", "i": "i-sweep", "r": "res-sweep", "temp": "temp-sweep"}.get(
            self.kind, "param-sweep")

    def card(self) -> str:
        """The sweep as written on a ``.dc`` card."""
        if self.form == "list":
            return f"{self.name} list " + " ".join(f"{v:.17g}" for v in self.values)
        nums = (self.start, self.stop, self.incr) if self.form == "step" else (
            self.incr, self.start, self.stop)
        text = " ".join(f"{v:.17g}" for v in nums)
        return f"{self.name} {text}" if self.form == "step" else f"{self.name} {self.form} {text}"


@dataclass(frozen=True)
class DcSpec:
    """``.dc``: one or two sweeps, the first the inner one."""

    sweeps: tuple[DcSweep, ...]
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)

    kind = "dc"

    def card(self) -> str:
        return ".dc " + " ".join(s.card() for s in self.sweeps)


@dataclass(frozen=True)
class TfSpec:
    """``.tf v(a[,b])|i(Vx) SRC``: DC gain from source SRC to the output, SRC's input
    impedance and the output impedance [Ω] (ngspice 39's transfer function analysis)."""

    output: Probe
    source: str
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)

    kind = "tf"

    def card(self) -> str:
        return f".tf {self.output.text} {self.source}"


def build_dc_card(tokens: list[Token], scope: Scope):
    """The spec of a ``.dc``, ``.tf`` or ``.temp`` card, or None after its error."""
    try:
        return {".dc": build_dc, ".tf": build_tf, ".temp": build_temp}[tokens[0].lower](
            tokens, scope)
    except CardError:
        return None


def step_count(start: float, stop: float, incr: float) -> int:
    """Points of ngspice's ``start stop incr`` sweep without building them (an estimate
    within one of :func:`analog.dc.sweep_values`, for the size check)."""
    return int(max(0.0, (stop - start) / incr)) + 1


def build_dc(tokens: list[Token], scope: Scope) -> DcSpec:
    """Parse ``.dc`` (raises CardError after reporting to the scope's sink)."""
    sweeps: list[DcSweep] = []
    i = 1
    if len(tokens) < 2:
        scope.fail(tokens[0].loc, ".dc needs: NAME start stop incr [NAME2 start2 stop2 incr2] "
                   "(NAME: a V or I source, a resistor or TEMP)")
    while i < len(tokens):
        if len(sweeps) == 2:
            scope.fail(tokens[i].loc, f"unexpected '{tokens[i].text}': .dc takes at most two "
                       "sweeps (ngspice 39)")
        sweep, i = _sweep(tokens, i, scope)
        sweeps.append(sweep)
    total = 1
    for s in sweeps:
        total *= (len(s.values) if s.form == "list" else int(s.incr) if s.form == "lin"
                  else 1 if s.form in ("dec", "oct") else step_count(s.start, s.stop, s.incr))
    if total > MAX_DC_POINTS:
        scope.fail(tokens[0].loc, f".dc asks for {total:.3g} points, above the limit of "
                   f"{MAX_DC_POINTS:.0e}")
    return DcSpec(tuple(sweeps), loc=tokens[0].loc)


def _sweep(tokens: list[Token], i: int, scope: Scope) -> tuple[DcSweep, int]:
    name = tokens[i]
    if name.kind != "word" or is_value_token(name):
        scope.fail(name.loc, f"expected the name of a source, resistor, TEMP or .param to "
                   f"sweep, got '{name.text}'")
    form = tokens[i + 1].lower if i + 1 < len(tokens) else ""
    if form == "list":
        j = i + 2
        values = []
        while j < len(tokens) and is_value_token(tokens[j]):
            values.append(scope.value(tokens[j], f".dc {name.text} list value")[0])
            j += 1
        if not values:
            scope.fail(tokens[i + 1].loc, f".dc {name.text} list needs at least one value")
        _warn_form(scope.sink, tokens[i + 1], f"{name.text} list v1 v2 ...")
        return DcSweep(name.lower, "list", values=tuple(values), loc=name.loc), j
    k = i + 2 if form in FORMS else i + 1
    if len(tokens) < k + 3:
        syntax = "N start stop" if form in FORMS else "start stop incr"
        scope.fail(name.loc, f".dc {name.text}: expected {name.text} {syntax}")
    a, b, c = (scope.value(t, w)[0] for t, w in zip(tokens[k:k + 3], (
        ("points", "start", "stop") if form in FORMS else ("start", "stop", "increment"))))
    if form in FORMS:
        n, start, stop = a, b, c
        if n != int(n) or n < 1:
            scope.fail(tokens[k].loc, f"number of points must be a positive integer, got {n:g}")
        if form != "lin" and not 0 < start <= stop:
            scope.fail(tokens[k + 1].loc, f".dc {form} needs 0 < start <= stop, got {start:g} "
                       f"and {stop:g}")
        if form == "lin" and n < 2 and start != stop:
            scope.fail(tokens[k].loc, f".dc lin {n:g}: one point cannot reach from {start:g} "
                       f"to {stop:g} (give at least 2)")
        if form != "lin" and (stop / start) > 1e300 ** (1 / max(n, 1)):
            scope.fail(tokens[k].loc, f".dc {form} {n:g}: too many points")
        _warn_form(scope.sink, tokens[i + 1], f"{name.text} {form} N start stop")
        return DcSweep(name.lower, form, start, stop, n, loc=name.loc), k + 3
    start, stop, incr = a, b, c
    if incr == 0:
        # ngspice 39 adds 0 for ever and never ends the analysis (checked live)
        scope.fail(tokens[k + 2].loc, f".dc {name.text}: a zero increment never reaches "
                   f"stop (ngspice 39 loops for ever); give a non-zero incr")
    if (start - stop) * (1.0 if incr > 0 else -1.0) > END_TOLERANCE:
        scope.fail(tokens[k + 2].loc, f".dc {name.text} {start:g} {stop:g} {incr:g}: the "
                   f"increment leads away from stop, ngspice 39 computes no point (write "
                   f"incr {-incr:g}, or swap start and stop)")
    return DcSweep(name.lower, "step", start, stop, incr, loc=name.loc), k + 3


def _warn_form(sink: DiagnosticSink, tok: Token, written: str) -> None:
    sink.warning(tok.loc, f".dc {written}: ngspice 39 refuses this form (it reads "
                 f"'{tok.text}' as a device name); it is run here as written")


def build_tf(tokens: list[Token], scope: Scope) -> TfSpec:
    """Parse ``.tf OUT SRC``."""
    from .dotcards import parse_probe

    if len(tokens) < 3:
        scope.fail(tokens[0].loc, ".tf needs: v(out[,ref])|i(Vx) SRC (an independent V or I "
                   "source)")
    probe, i = parse_probe(tokens, 1, scope)
    if probe.modifier:
        scope.fail(tokens[1].loc, f".tf {probe.text}: no magnitude/phase modifiers (a DC "
                   "transfer is real)")
    if i >= len(tokens):
        scope.fail(tokens[-1].loc, ".tf needs the input source name after the output")
    src = tokens[i]
    if src.kind != "word" or src.lower[0] not in "vi":
        scope.fail(src.loc, f"the .tf input must be an independent V or I source, got "
                   f"'{src.text}'")
    if i + 1 < len(tokens):
        scope.fail(tokens[i + 1].loc, f"unexpected '{tokens[i + 1].text}' after the .tf source")
    return TfSpec(probe, src.text, loc=tokens[0].loc)


def build_temp(tokens: list[Token], scope: Scope) -> tuple[tuple[str, object], ...]:
    """``.temp T`` → the option entry ``("temp", T)`` [°C]."""
    if len(tokens) != 2:
        at = tokens[2].loc if len(tokens) > 2 else tokens[0].loc
        scope.fail(at, ".temp takes one temperature [°C] (ngspice 39 ignores '.temp T1 T2' "
                   "and runs at 27 °C); to run at several, write .dc TEMP start stop incr")
    t = scope.value(tokens[1], "temperature [°C]")[0]
    if t <= -273.15:
        scope.fail(tokens[1].loc, f".temp {t:g} °C is at or below absolute zero")
    return (("temp", t),)


def resolve_dc(spec: DcSpec, elements, params: set[str], sink: DiagnosticSink) -> DcSpec | None:
    """``spec`` with each sweep's kind, or None after reporting a name the netlist does
    not have (ngspice 39 looks for a resistor, then a V and an I source, then TEMP)."""
    from dataclasses import replace

    from . import elements as el

    by_key = {e.key: e for e in elements}
    out = []
    for s in spec.sweeps:
        e = by_key.get(s.name)
        kind = ("r" if isinstance(e, el.Resistor) else "v" if isinstance(e, el.VoltageSource)
                else "i" if isinstance(e, el.CurrentSource) else "")
        if not kind and e is None and s.name == "temp":
            kind = "temp"
        elif not kind and e is None and s.name in params:
            kind = "param"
            sink.warning(s.loc, f".dc {s.name}: ngspice 39 refuses a .param sweep ('not in the "
                         "circuit'); it is run here by re-evaluating the netlist at each value")
        if not kind:
            what = (f"'{s.name}' is a {type(e).__name__}" if e is not None else
                    f"no source, resistor or .param '{s.name}' in the netlist")
            sink.error(s.loc, f".dc: {what}; sweep an independent V or I source, a resistor, "
                       "TEMP or a global .param")
            return None
        if kind == "r" and _crosses_zero(s):
            sink.error(s.loc, f".dc {s.name}: the swept resistance reaches 0 Ω (a short): "
                       "sweep it on one side of zero, and use a 0 V source for a short")
            return None
        if kind == "temp" and min(_ends(s)) <= -273.15:
            sink.error(s.loc, ".dc TEMP reaches absolute zero (-273.15 °C)")
            return None
        out.append(replace(s, kind=kind))
    if len(out) == 2 and out[0].name == out[1].name:
        sink.error(out[1].loc, f".dc sweeps '{out[0].name}' twice; the second sweep needs "
                   "another variable")
        return None
    return replace(spec, sweeps=tuple(out))


def _ends(s: DcSweep) -> tuple[float, float]:
    return (min(s.values), max(s.values)) if s.form == "list" else (s.start, s.stop)


def _crosses_zero(s: DcSweep) -> bool:
    if s.form == "list":
        return 0.0 in s.values
    lo, hi = sorted(_ends(s))
    return lo <= 0.0 <= hi


def resolve_sweeps(analyses: tuple, elements, params: set[str], sink: DiagnosticSink) -> tuple:
    """The analyses with every ``.dc`` resolved (:func:`resolve_dc`; a bad one dropped after
    its error) and every ``.tf`` checked against the netlist."""
    from . import elements as el

    by_key = {e.key: e for e in elements}
    nodes = {n for e in elements for n in e.nodes}
    out = []
    for a in analyses:
        if isinstance(a, DcSpec):
            a = resolve_dc(a, elements, params, sink)
        elif isinstance(a, TfSpec):
            src = by_key.get(a.source.lower())
            p = a.output
            if not isinstance(src, el.Source):
                sink.error(a.loc, f".tf: input '{a.source}' is not an independent V or I "
                           "source of this netlist")
                a = None
            elif p.quantity == "v" and any(n != el.GROUND and n not in nodes for n in p.args):
                sink.error(a.loc, f".tf {p.text}: no node "
                           f"'{next(n for n in p.args if n != el.GROUND and n not in nodes)}'")
                a = None
            elif p.quantity == "i" and not isinstance(by_key.get(p.args[0]), el.VoltageSource):
                sink.error(a.loc, f".tf {p.text}: '{p.args[0]}' is not a voltage source; the "
                           "output current of .tf is that of a V source (ngspice 39)")
                a = None
        if a is not None:
            out.append(a)
    return tuple(out)
