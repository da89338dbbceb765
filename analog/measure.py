"""``.meas`` evaluated on the vectors of one analysis, with ngspice 39's rules.

Rules read in ngspice's ``src/frontend/com_measure2.c`` and checked live against
ngspice 39: a crossing is found between two samples and placed by linear
interpolation; the first sample at or after TD only sets the side (a crossing counts
from the second); AVG is the trapezoidal mean over the samples inside FROM..TO (no
interpolation at the ends); MIN/MAX take the samples inside FROM..TO (the later one of
equal values); RMS and INTEG interpolate the ends and integrate by Simpson's 3/8,
Simpson's 1/3 or the trapezoid rule by the widths of successive steps; in AC a plain
vector is read by its real part and ``vp`` in radians.

DERIV (AT= or WHEN): ngspice 39 computes none of its forms ("function 'deriv' currently
not supported", checked live), so it is computed here the way ngspice computes its own
``deriv()`` vector function (``cmath4.c``, ``dpolydegree`` 2): at each sample the slope of
the parabola through it and its two neighbours (the first and last samples: the end
parabolas), then read at AT (or the WHEN crossing) by linear interpolation, as FIND reads
a vector. On a step h the error is at most ``(1/6 + 1/8)·h²·max|y‴|``; the card warns
that ngspice 39 does not compute it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from circuits.dotcards_meas import LAST, MeasCond, MeasSpec

from .errors import AnalysisError

#: The heading ngspice prints before the measurements of each analysis.
HEADINGS = {"tran": "Transient", "ac": "AC", "dc": "DC", "noise": "Noise"}
Resolve = Callable[[str], np.ndarray]


class MeasFailure(AnalysisError):
    """A measurement that cannot be made; ``clause`` as ngspice names it (TRIG, AT...).

    Caught per measurement: the run goes on and prints the failure, as ngspice does."""

    def __init__(self, clause: str, reason: str):
        super().__init__(reason)
        self.clause = clause
        self.reason = reason


@dataclass(frozen=True)
class Measurement:
    """The outcome of one ``.meas`` card.

    ``value`` is None when it failed (``reason`` says why); ``extras`` are the
    labelled values ngspice prints after it (``targ``, ``trig``, ``at``, ``from``...).
    """

    spec: MeasSpec
    value: float | None
    extras: tuple[tuple[str, float], ...] = ()
    reason: str = ""
    clause: str = ""

    def line(self) -> str:
        """The line ngspice 39 prints for it (stdout), "" for a failed non-PARAM one."""
        name = f"{self.spec.name:<20s}="
        if self.spec.func == "param":
            return f"{name}   failed" if self.value is None else f"{name}  {self.value:.5e}"
        if self.value is None:
            return ""
        wide = self.spec.func in ("when", "rms", "integ")  # ngspice's "%.5e" forms
        num = (lambda v: f" {v:.5e}") if wide else (lambda v: f"{v:e}")
        text = f"{name}  {num(self.value)}"
        for label, v in self.extras:
            text += f" {label}=  {v:.5e}" if wide else f" {label}=  {v:e}"
        return text

    def error(self) -> str:
        """ngspice's error line for a failed measurement."""
        return f"Error: measure  {self.spec.name}  {self.spec.func}({self.clause}) : {self.reason}"


def measure_all(specs, kind: str, scale: np.ndarray, resolve: Resolve,
                params: Mapping[str, float]) -> list[Measurement]:
    """Every ``.meas`` of analysis ``kind``, in card order.

    Parameters
    ----------
    specs : sequence of MeasSpec
        The netlist's measures (those of other analyses are skipped).
    kind : str
        ``tran``, ``ac``, ``dc`` or ``noise``.
    scale : ndarray
        The real scale: time [s], frequency [Hz], the swept value [V, A, Ohm, °C].
    resolve : callable
        Output expression text → its real samples on ``scale`` (AC: as ngspice reads
        a complex vector).
    params : mapping
        The ``.param`` values; PARAM= expressions read them and the earlier results.
    """
    from circuits.expr import ExprError, evaluate, parse_expr
    env = dict(params)
    done: dict[str, Measurement] = {}
    mine = [s for s in specs if s.analysis == kind]
    # ngspice measures everything else first, then PARAM= in card order
    for spec in mine:
        if spec.func != "param":
            done[spec.name] = m = _one(spec, kind, np.asarray(scale, dtype=float), resolve)
            if m.value is not None:
                env[spec.name] = m.value
    out = []
    for spec in mine:
        if spec.func == "param":
            try:
                value = evaluate(parse_expr(spec.param), env)
                m = Measurement(spec, float(value))
                env[spec.name] = m.value
            except ExprError as exc:
                m = Measurement(spec, None, reason=str(exc), clause="PARAM")
            done[spec.name] = m
        out.append(done[spec.name])
    return out


def _one(spec: MeasSpec, kind: str, x: np.ndarray, resolve: Resolve) -> Measurement:
    try:
        if spec.func == "trig":
            trig = _at_or_when(spec.trig, kind, x, resolve, "TRIG")
            targ = _at_or_when(spec.targ, kind, x, resolve, "TARG")
            return Measurement(spec, targ - trig, (("targ", targ), ("trig", trig)))
        if spec.func == "when":
            return Measurement(spec, _when(spec.when, kind, x, resolve, "WHEN"))
        y = _values(resolve, spec.expr, "FIND" if spec.func == "find" else "TRIG")
        if spec.func in ("find", "deriv"):
            at = spec.at if spec.when is None else _when(spec.when, kind, x, resolve, "AT")
            if spec.func == "deriv":
                y = derivative(x, y)
            return Measurement(spec, _find_at(x, y, at, kind))
        lo, hi = _window(spec, kind)
        if spec.func in ("rms", "integ"):
            value, start, stop = _integral(x, y, lo, hi, spec.func == "rms")
            return Measurement(spec, value, (("from", start), ("to", stop)))
        if spec.func == "pp":
            (mn, _), (mx, _) = _extreme(x, y, lo, hi, kind, False), _extreme(x, y, lo, hi, kind,
                                                                               True)
            shown = (spec.from_ or 0.0, spec.to or 0.0) if kind != "dc" else (lo, hi)
            return Measurement(spec, mx - mn, (("from", shown[0]), ("to", shown[1])))
        if spec.func == "avg":
            value, after = _average(x, y, lo, hi, kind)
            return Measurement(spec, value, (("from", spec.from_ or 0.0), ("to", after)))
        value, at = _extreme(x, y, lo, hi, kind, spec.func.startswith("max"))
        if spec.func.endswith("_at"):
            return Measurement(spec, at, (("with", value),))
        return Measurement(spec, value, (("at", at),))
    except MeasFailure as f:
        return Measurement(spec, None, reason=f.reason, clause=f.clause)


def _values(resolve: Resolve, expr: str, clause: str) -> np.ndarray:
    try:
        return np.asarray(resolve(expr), dtype=float)
    except KeyError as exc:
        raise MeasFailure(clause, f"no such vector as '{expr}' ({exc.args[0]})") from None


def _window(spec: MeasSpec, kind: str) -> tuple[float, float]:
    """FROM..TO: in DC ±1e99 by default and ordered; elsewhere TO=0 means the end."""
    if kind == "dc":
        lo = -1e99 if spec.from_ is None else spec.from_
        hi = 1e99 if spec.to is None else spec.to
        return min(lo, hi), max(lo, hi)
    return spec.from_ or 0.0, spec.to or 0.0  # ngspice reads TD= here and ignores it


def _inside(x: np.ndarray, lo: float, hi: float, kind: str) -> np.ndarray:
    if kind == "dc":
        return (x >= lo) & (x <= hi)
    keep = x >= lo
    if hi != 0.0:  # ngspice stops at the first sample past TO
        past = np.nonzero(x > hi)[0]
        if past.size:
            keep[past[0]:] = False
    return keep


def _extreme(x, y, lo, hi, kind, is_max) -> tuple[float, float]:
    idx = np.nonzero(_inside(x, lo, hi, kind))[0]
    if idx.size == 0:
        raise MeasFailure("TRIG", "out of interval")
    v = y[idx]
    best = v.max() if is_max else v.min()
    k = idx[np.nonzero(v == best)[0][-1]]  # ngspice keeps the later of equal values
    return float(best), float(x[k])


def _average(x, y, lo, hi, kind) -> tuple[float, float]:
    keep = _inside(x, lo, hi, kind)
    idx = np.nonzero(keep)[0]
    if idx.size == 0:
        raise MeasFailure("TRIG", "out of interval")
    # what ngspice prints as to=: the sample it stopped at (dc: it reads every sample)
    past = np.nonzero(~keep & (np.arange(len(x)) > idx[-1]))[0]
    after = float(x[-1] if kind == "dc" or not past.size else x[past[0]])
    if idx.size == 1:
        return float(y[idx[0]]), after
    xs, ys = x[idx], y[idx]
    return float(np.sum(0.5 * (ys[1:] + ys[:-1]) * np.diff(xs)) / (xs[-1] - xs[0])), after


def _close(a: float, b: float) -> bool:
    """ngspice's AlmostEqualUlps(a, b, 100)."""
    return a == b or abs(a - b) <= 100 * abs(np.spacing(max(abs(a), abs(b))))


def _integral(x, y, lo, hi, rms) -> tuple[float, float, float]:
    xs, ys, start, stop = [], [], None, None
    for i in range(len(x)):
        xv, yv = x[i], y[i]
        if xv < lo:
            continue
        if hi != 0.0 and xv > hi:
            if not _close(xv, hi):
                yv = y[i - 1] + (y[i] - y[i - 1]) * (hi - x[i - 1]) / (x[i] - x[i - 1])
                xv = hi
            xs.append(xv)
            ys.append(yv)
            stop = xv
            break
        if start is None:
            if lo != 0.0 and i > 0 and not _close(xv, lo):
                yv = y[i - 1] + (y[i] - y[i - 1]) * (lo - x[i - 1]) / (x[i] - x[i - 1])
                xv = lo
            start = xv
        xs.append(xv)
        ys.append(yv)
    if start is None:
        raise MeasFailure("TRIG", "out of interval")
    yy = np.square(ys) if rms else np.asarray(ys)
    w = list(np.diff(xs)) + [0.0, 0.0]
    total, i, n = 0.0, 0, len(xs)
    while i < n - 1:
        if _close(w[i], w[i + 1]) and _close(w[i], w[i + 2]) and i + 3 < n:
            total += 3 * w[i] * (yy[i] + 3 * (yy[i + 1] + yy[i + 2]) + yy[i + 3]) / 8.0
            i += 3
        elif _close(w[i], w[i + 1]) and i + 2 < n:
            total += w[i] * (yy[i] + 4 * yy[i + 1] + yy[i + 2]) / 3.0
            i += 2
        else:
            total += w[i] * (yy[i] + yy[i + 1]) / 2
            i += 1
    stop = float(x[-1]) if stop is None else stop
    if rms:
        return math.sqrt(total / (stop - start)), float(start), float(stop)
    return float(total), float(start), float(stop)


def derivative(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """dy/dx at every sample [unit of y per unit of x], as ngspice's ``deriv()``: the
    slope at ``x[i]`` of the parabola through samples ``i-1, i, i+1`` (at the ends,
    through the first or last three); two samples: their slope.

    Raises
    ------
    MeasFailure
        Fewer than two samples, or two samples at the same ``x`` (no slope).
    """
    n = len(x)
    if n < 2:
        raise MeasFailure("DERIV", "fewer than two samples")
    if n == 2:
        return np.full(2, (y[1] - y[0]) / (x[1] - x[0]) if x[1] != x[0] else math.nan)
    # the parabola of samples j-1, j, j+1 (j = 1 … n-2), its slope at each of the three
    j = np.clip(np.arange(n), 1, n - 2)
    x0, x1, x2 = x[j - 1], x[j], x[j + 1]
    y0, y1, y2 = y[j - 1], y[j], y[j + 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        out = (y0 * (2 * x - x1 - x2) / ((x0 - x1) * (x0 - x2))
               + y1 * (2 * x - x0 - x2) / ((x1 - x0) * (x1 - x2))
               + y2 * (2 * x - x0 - x1) / ((x2 - x0) * (x2 - x1)))
    if not np.all(np.isfinite(out)):
        raise MeasFailure("DERIV", "two samples at the same scale value (no slope)")
    return out


def _find_at(x, y, at, kind) -> float:
    for i in range(1, len(x)):
        if (x[i - 1] <= at <= x[i]) or (kind == "dc" and x[i - 1] >= at >= x[i]):
            if x[i] == x[i - 1]:
                return float(y[i])
            return float(y[i - 1] + (at - x[i - 1]) * (y[i] - y[i - 1]) / (x[i] - x[i - 1]))
    raise MeasFailure("AT", "out of interval")


def _at_or_when(cond: MeasCond, kind, x, resolve, clause) -> float:
    if cond.at is not None:
        return cond.at
    return _when(cond, kind, x, resolve, clause)


def _when(cond: MeasCond, kind: str, x: np.ndarray, resolve: Resolve, clause: str) -> float:
    """The scale value of the requested crossing of ``cond.expr`` through VAL (or
    ``expr2``), as ngspice's com_measure_when."""
    y = _values(resolve, cond.expr, clause)
    y2 = (_values(resolve, cond.expr2, clause) if cond.expr2 is not None
          else np.full(len(x), cond.val))
    td = x[0] if kind == "dc" else cond.td
    default = cond.rise is None and cond.fall is None and cond.cross is None
    rise = -1 if cond.rise is None else cond.rise
    fall = -1 if cond.fall is None else cond.fall
    cross = -1 if cond.cross is None else cond.cross
    found, first = None, 0
    rises = falls = crosses = 0
    above = False
    px = py = py2 = 0.0
    for i in range(len(x)):
        xv, v, v2 = x[i], y[i], y2[i]
        if kind == "tran" and xv < td:
            continue
        if kind in ("ac", "noise") and xv < 0:
            continue
        if first > 1 and kind == "dc" and xv == td:  # a nested sweep starts again
            first = 1
        if first == 1:
            crosses = 0
            above = not v < v2
            if above and py <= v2 and v >= v2:
                rises = crosses = 1
        elif first > 1:
            pending = False
            if not above and v >= v2:
                above, crosses, rises = True, crosses + 1, rises + 1
                pending = fall != LAST
            elif above and v <= v2:
                above, crosses, falls = False, crosses + 1, falls + 1
                pending = rise != LAST
            at = px + _divide((py2 - py) * (xv - px), v - py - v2 + py2)
            if crosses == cross or rises == rise or falls == fall:
                return _crossing(at, clause)
            if pending:
                if default:
                    return _crossing(at, clause)
                if LAST in (cross, rise, fall):
                    found = float(at)
        first += 1
        px, py, py2 = xv, v, v2
    if found is None:
        raise MeasFailure(clause, "out of interval")
    return _crossing(found, clause)


def _divide(num: float, den: float) -> float:
    """C's division: 0/0 is NaN, x/0 infinite (ngspice then reports the NaN as a failure)."""
    if den:
        return num / den
    return math.nan if num == 0 or math.isnan(num) else math.copysign(math.inf, num)


def _crossing(at: float, clause: str) -> float:
    """A crossing between two equal samples (0/0, e.g. WHEN v(a)=v(b) while both are 0)
    is NaN in ngspice 39, which reports it "out of interval" (checked live)."""
    if math.isnan(at):
        raise MeasFailure(clause, "out of interval")
    return float(at)


def measure_probes(netlist, kind: str) -> list:
    """The vectors the ``.meas`` (and, for tran, ``.four``) cards of ``kind`` read, without
    modifiers (the transient computes only what is asked for)."""
    from circuits import Probe
    from circuits.outexpr import parse_output_expr
    known = frozenset(p.name for p in netlist.params)
    texts = [t for m in netlist.measures if m.analysis == kind
             for t in (m.expr, *(c.expr for c in (m.trig, m.targ, m.when) if c),
                       *(c.expr2 for c in (m.trig, m.targ, m.when) if c)) if t]
    if kind == "tran":
        texts += [t for f in netlist.fours for t in f.outputs]
    out: list = []
    for t in texts:
        for _, p in parse_output_expr(t, known).vectors:
            base = Probe(p.quantity, p.args)
            if p.quantity != "noise" and base not in out:
                out.append(base)
    return out


def resolver(kind: str, vector: Callable, params: Mapping[str, float]) -> Resolve:
    """Output expression text → real samples, from ``vector(Probe)`` (complex in AC).

    In AC a complex result is read by its real part, as ngspice's ``.meas`` reads a
    complex vector without a modifier (checked live: FIND v(out) gives Re v(out)).
    """
    from circuits.expr_array import evaluate_array
    from circuits.outexpr import parse_output_expr, vector_functions
    known = frozenset(params)

    def resolve(text: str) -> np.ndarray:
        e = parse_output_expr(text, known)
        vals = {name: vector(p) for name, p in e.vectors}

        def lookup(name: str, offset: int):
            return vals[name] if name in vals else params[name]
        out = evaluate_array(e.tree, lookup, vector_functions())
        return np.real(out) if np.iscomplexobj(out) else out
    return resolve


def run_measures(netlist, kind: str, scale: np.ndarray, vector: Callable,
                 rows: list, out=None, err=None) -> list[Measurement]:
    """Evaluate, print (as ngspice: a heading, the result lines; errors to ``err``) and
    add ``(analysis, name, value, reason)`` rows for the CSV.

    ngspice 39 prints the heading whenever it measures and the deck has any ``.meas``
    card, measured or not by this analysis (checked live: ``.op`` + ``.ac`` with a
    ``.meas ac`` prints it after the ``.op``, with no line), so every tran, ac, dc and
    noise analysis prints it here once the netlist has a ``.meas``; nothing without one.
    """
    import sys
    if not netlist.measures:
        return []
    out = out or sys.stdout
    err = err or sys.stderr
    params = {p.name: p.value for p in netlist.params}
    results = measure_all(netlist.measures, kind, scale, resolver(kind, vector, params), params)
    print(f"\n  Measurements for {HEADINGS[kind]} Analysis\n", file=out)
    for m in results:
        if m.value is None and m.spec.func != "param":
            print(m.error(), file=err)
            print(f" {m.spec.text} failed!\n", file=err)
        else:
            print(m.line(), file=out)
        rows.append((kind, m.spec.name, m.value, m.reason))
    print("", file=out)
    return results


def meas_csv(rows: list) -> bytes:
    """``analysis,name,value,reason`` (a failed measurement: no value, its reason)."""
    import csv
    import io
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(["analysis", "name", "value", "reason"])
    for kind, name, value, reason in rows:
        w.writerow([kind, name, "" if value is None else f"{value:.17g}", reason])
    return buf.getvalue().encode()
