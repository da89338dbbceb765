"""``.meas``/``.measure`` cards → frozen :class:`MeasSpec` (evaluated by ``analog.measure``).

The forms of the ngspice 39 manual (chapter ".meas(ure)")::

    .meas tran|ac|dc|noise NAME TRIG out VAL=v [TD=t] [RISE=n|FALL=n|CROSS=n|...=LAST]
    +                           TARG out VAL=v [TD=t] [RISE=...]       (or TRIG AT=t)
    .meas ... NAME FIND out WHEN out2=v|out3 [TD=t] [RISE=...]   |   FIND out AT=x
    .meas ... NAME WHEN out=v|out2 [TD=t] [RISE=...]
    .meas ... NAME AVG|MIN|MAX|MIN_AT|MAX_AT|PP|RMS|INTEG out [TD=t] [FROM=x] [TO=x]
    .meas ... NAME DERIV out AT=x | WHEN ...     (ngspice 39 does not compute it: a warning)
    .meas ... NAME PARAM='expression of earlier measures and .params'

ngspice 39 runs on past a card it cannot evaluate (checked live): an unknown analysis
(``ac_cont``: "unrecognized analysis type"), an unknown function (``DUTY``: "no such function
as 'duty'") or an unbraced output it has no vector for (``P(R1)``: "no such vector as
'p(r1)'") is reported, that measurement is not printed, and the run goes on.  Such a card is
ignored here with a located warning, as :mod:`circuits.printcheck` does for ``.print``; a
braced expression it cannot parse stops ngspice ("fatal error"), and is refused here.

An ``out`` is an output expression (:mod:`circuits.outexpr`): a vector, ``par('…')``,
``{…}`` or an unbraced expression without blanks (``v(a)-v(b)``).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from .cards import CardError, Scope, expr_loc, is_value_token
from .errors import CircuitError, SourceLoc
from .expr import ExprError, parse_expr
from .lexer import Token
from .outexpr import parse_output_expr

#: The analyses a .meas card can name (noise: an extension, ngspice 39 refuses it).
MEAS_ANALYSES = ("tran", "ac", "dc", "noise")
FUNCTIONS = ("trig", "delay", "targ", "find", "when", "avg", "min", "max", "min_at", "max_at",
             "pp", "rms", "integ", "integral", "deriv", "derivative", "param", "expr")
#: In the ngspice 39 manual, but ngspice 39 computes them for no analysis (checked live).
REFUSED = ("err", "err1", "err2", "err3")
#: RISE/FALL/CROSS=LAST.
LAST = -2
_COUNTS = ("rise", "fall", "cross")
_VECTOR_IN = re.compile(r"[vi](db|m|p|r|i)?\s*\(|noise", re.IGNORECASE)


@dataclass(frozen=True)
class MeasCond:
    """Where a TRIG, TARG or WHEN condition holds: ``expr`` crossing ``val`` (or
    ``expr2``), counted by ``rise``/``fall``/``cross`` (``LAST``: the last one; all
    None: the first crossing either way), ignoring the scale below ``td``; or ``at``."""

    expr: str | None = None
    val: float | None = None
    expr2: str | None = None
    rise: int | None = None
    fall: int | None = None
    cross: int | None = None
    td: float = 0.0
    at: float | None = None


@dataclass(frozen=True)
class MeasSpec:
    """One ``.meas`` card.

    ``func`` is the lower-case function (``trig`` for TRIG/TARG and DELAY, ``integ``,
    ``deriv``, ``param``); ``expr`` the measured output expression; ``trig``/``targ``
    the TRIG and TARG conditions, ``when`` the WHEN condition of FIND/WHEN/DERIV;
    ``at``, ``from_``, ``to`` [scale units: s, Hz, V or A]; ``param`` the expression of
    PARAM=; ``text`` the card as written (for ngspice's "failed" line).
    """

    analysis: str
    name: str
    func: str
    expr: str | None = None
    trig: MeasCond | None = None
    targ: MeasCond | None = None
    when: MeasCond | None = None
    at: float | None = None
    from_: float | None = None
    to: float | None = None
    td: float = 0.0
    param: str | None = None
    text: str = ""
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)


@dataclass(frozen=True)
class _Item:
    text: str
    loc: SourceLoc
    tokens: tuple[Token, ...]


def _items(tokens: list[Token]) -> list[_Item]:
    """Tokens → blank-separated items; ``a = b`` joins into one ``a=b`` item."""
    groups: list[list[Token]] = []
    for t in tokens:
        prev = groups[-1][-1] if groups else None
        touching = (prev is not None and prev.loc.line == t.loc.line
                    and prev.loc.path == t.loc.path
                    and t.loc.col == prev.loc.col + len(_spelling(prev)))
        if prev is not None and (touching or t.text == "=" and t.kind == "punct"
                                 or prev.text == "=" and prev.kind == "punct"):
            groups[-1].append(t)
        else:
            groups.append([t])
    return [_Item("".join(_spelling(t) for t in g), g[0].loc, tuple(g)) for g in groups]


def _spelling(t: Token) -> str:
    return "{" + t.text + "}" if t.kind == "expr" else t.text


def _split_eq(item: _Item) -> tuple[str, str] | None:
    """``name=value`` at the top level (outside parentheses and braces), else None."""
    depth = 0
    for k, ch in enumerate(item.text):
        depth += ch in "({"
        depth -= ch in ")}"
        if ch == "=" and depth == 0:
            return item.text[:k], item.text[k + 1:]
    return None


class _Ignored(CircuitError):
    """A card ngspice 39 reports as failed and runs past: ignored with a warning."""


def _ignore(scope: Scope, loc: SourceLoc, card: str, message: str, ngspice_says: str) -> None:
    """Warn that the ``.meas`` card is ignored because of ``message``, as ngspice 39 (which
    reports ``ngspice_says``, prints no value for it and runs on) does, then stop reading it."""
    scope.sink.warning(loc, f"{card}: {message}; ngspice 39 reports \"{ngspice_says}\", "
                       "prints no value for it and runs on, so the card is ignored")
    raise _Ignored


def build_meas(tokens: list[Token], scope: Scope, params: frozenset[str]) -> MeasSpec | None:
    """Build the spec of a ``.meas`` card (``None`` after reporting an error or warning that
    it is ignored)."""
    try:
        return _meas(tokens, scope, params)
    except (CardError, _Ignored):
        return None


def _meas(tokens: list[Token], scope: Scope, params: frozenset[str]) -> MeasSpec:
    items = _items(tokens)
    card = tokens[0].text
    usage = (f"{card} needs: {card} tran|ac|dc|noise NAME TRIG|FIND|WHEN|AVG|MIN|MAX|PP|RMS|"
             "INTEG|MIN_AT|MAX_AT|DERIV|PARAM ...")
    if len(items) < 4:
        scope.fail(tokens[0].loc, usage)
    kind = items[1].text.lower()
    if kind not in MEAS_ANALYSES:
        _ignore(scope, items[1].loc, card, f"the analysis must be one of "
                f"{', '.join(MEAS_ANALYSES)}, got '{items[1].text}'",
                f"unrecognized analysis type '{kind}'")
    name = items[2].text.lower()
    if not name[0].isalpha() or not all(c.isalnum() or c == "_" for c in name):
        scope.fail(items[2].loc, f"{card}: the result name must be a name like t_rise, "
                   f"got '{items[2].text}'")
    text = " ".join(i.text for i in items).lower()
    head = items[3]
    eq = _split_eq(head)
    func = (eq[0] if eq else head.text).lower()
    if func in REFUSED:
        scope.fail(head.loc, f"{card} {name} {head.text}: ERR, ERR1, ERR2 and ERR3 are refused: "
                   "the ngspice 39 manual lists them but ngspice 39 does not compute them "
                   f"(\"function '{func}' currently not supported\"), so no reference defines "
                   "their numbers; measure the error as the RMS or INTEG of a difference, e.g. "
                   f"{card} tran {name} RMS par('v(a)-v(b)')")
    if func not in FUNCTIONS:
        _ignore(scope, head.loc, card, f"unknown measurement '{head.text}' (one of "
                "TRIG, FIND, WHEN, AVG, MIN, MAX, MIN_AT, MAX_AT, PP, RMS, INTEG, "
                "DERIV, PARAM)", f"no such function as '{func}'")
    base = dict(analysis=kind, name=name, text=text, loc=tokens[0].loc)
    rest = items[4:]
    if func in ("param", "expr"):
        if eq is None or not eq[1]:
            scope.fail(head.loc, f"{card} {name} PARAM needs '=expression', e.g. "
                       "PARAM='t2-t1'")
        return MeasSpec(func="param", param=_check_expr(eq[1], head, scope, params, True),
                        **base)
    if func in ("trig", "delay", "targ"):
        cut = next((k for k, i in enumerate(rest) if i.text.lower() == "targ"), None)
        if cut is None:
            scope.fail(head.loc, f"{card} {name} TRIG needs a TARG clause: TRIG out VAL=v "
                       "RISE=1 TARG out VAL=v RISE=1")
        trig = _cond(rest[:cut], head, scope, params, "TRIG")
        targ = _cond(rest[cut + 1:], rest[cut], scope, params, "TARG")
        return MeasSpec(func="trig", trig=trig, targ=targ, **base)
    if func == "when":
        return MeasSpec(func="when", when=_when(rest, head, scope, params), **base)
    if func == "integral":
        func = "integ"
    if func == "derivative":
        func = "deriv"
    if func == "deriv":
        scope.sink.warning(head.loc, f"{card} {name} {head.text}: ngspice 39 does not compute "
                           "DERIV (\"function 'deriv' currently not supported\"); computed "
                           "here as ngspice's deriv() vector (the parabola through three "
                           "neighbouring samples) read at AT or the WHEN crossing")
    if not rest:
        scope.fail(head.loc, f"{card} {name} {head.text}: the output to measure is missing")
    expr = _check_expr(rest[0].text, rest[0], scope, params, False)
    opts = rest[1:]
    if func in ("find", "deriv"):
        if opts and opts[0].text.lower() == "when":
            return MeasSpec(func=func, expr=expr, when=_when(opts[1:], opts[0], scope, params),
                            **base)
        nums = _options(opts, scope, ("at",) if func == "deriv" else ("at", "from", "to"))
        if "at" not in nums:
            scope.fail(head.loc, f"{card} {name} {head.text}: needs WHEN out=value or AT=x")
        return MeasSpec(func=func, expr=expr, at=nums["at"], **base)
    nums = _options(opts, scope, ("td", "from", "to"))
    return MeasSpec(func=func, expr=expr, from_=nums.get("from"), to=nums.get("to"),
                    td=nums.get("td", 0.0), **base)


def _check_expr(text: str, item: _Item, scope: Scope, params: frozenset[str],
                scalar: bool, meas: bool = True) -> str:
    """The expression of an output (``par('…')``, ``{…}`` or bare) or of PARAM=, checked."""
    body = text
    low = body.lower()
    if "@" in text and not scalar:
        from .printcheck import device_parameter
        scope.sink.warning(item.loc, f"{'.meas' if meas else '.four'}: "
                           f"{device_parameter(text)}; ngspice 39 " + (
                               "reads it when a .print, .save or .four card saves it, else "
                               "fails it (\"out of interval\")" if meas else "transforms it")
                           + "; the card is ignored")
        raise _Ignored
    if not meas and text.startswith("{"):
        # ngspice 39 reads each blank-separated word of .four as a vector: "{p(r6)" is none
        # (checked live, for {v(1)*2} too)
        call = text[:text.find(")") + 1].lower() if ")" in text else text.lower()
        _four_ignored(scope, item, f"the braced output '{text}' is not a vector",
                      call.split("(")[0], call)
    if low.startswith("par({") and low.endswith("})"):
        body = body[5:-2]
    elif body.startswith("{") and body.endswith("}"):
        body = body[1:-1]
    try:
        if scalar:  # its names (earlier measures, .params) are known when it is run
            parse_expr(body)
        else:
            parse_output_expr(body, params)
    except ExprError as exc:
        if meas and not scalar and body == text:  # unbraced: ngspice fails only this measurement
            _ignore(scope, item.loc, ".meas", f"in the output '{body}': {exc}",
                    f"no such vector as '{body.lower()}'")
        if not scalar and body == text:
            # ngspice 39 (checked live, exit 0): "no such function as p, or p(r1) is not
            # available", and it prints none of the card's outputs, not even the good ones
            _four_ignored(scope, item, f"in the output '{body}': {exc}",
                          body.split("(")[0].lower(), body.lower())
        tok = next((t for t in item.tokens if t.kind == "expr"), None)
        loc = expr_loc(tok, exc.offset) if tok is not None else item.loc.at_col(
            item.loc.col + exc.offset)
        scope.fail(loc, f"in the .meas output '{body}': {exc}")
    return body


def _four_ignored(scope: Scope, item: _Item, why: str, fn: str, call: str) -> None:
    """Warn that a ``.four`` card is ignored as ngspice 39 ignores it, then stop reading it."""
    scope.sink.warning(item.loc, f".four: {why}; ngspice 39 reports \"no such function as "
                       f"{fn}, or {call} is not available\", prints none of this card's "
                       "outputs and runs on, so the whole card is ignored")
    raise _Ignored


def _when(items: list[_Item], head: _Item, scope: Scope, params: frozenset[str]) -> MeasCond:
    if not items or _split_eq(items[0]) is None:
        scope.fail(head.loc, "WHEN needs out=value or out=out2 (e.g. WHEN v(out)=0.5)")
    lhs, rhs = _split_eq(items[0])
    expr = _check_expr(lhs, items[0], scope, params, False)
    val, expr2 = None, None
    rhs_token = _token(rhs, items[0])
    if rhs_token.kind == "expr" and not _VECTOR_IN.search(rhs) or is_value_token(rhs_token):
        val = scope.value(rhs_token, "WHEN value")[0]
    else:  # another output: WHEN v(a)=v(b)
        expr2 = _check_expr(rhs, items[0], scope, params, False)
    nums = _options(items[1:], scope, ("td", "from", "to") + _COUNTS)
    return MeasCond(expr, val, expr2, *(nums.get(c) for c in _COUNTS), td=nums.get("td", 0.0))


def _cond(items: list[_Item], head: _Item, scope: Scope, params: frozenset[str],
          clause: str) -> MeasCond:
    if not items:
        scope.fail(head.loc, f"{clause} needs an output and VAL= (or AT=)")
    eq = _split_eq(items[0])
    if eq is not None and eq[0].lower() not in ("at", "td"):  # Xyce's TRIG out=val
        _ignore(scope, items[0].loc, ".meas", f"{clause} {items[0].text} is the Xyce form; "
                f"write {clause} {eq[0]} VAL={eq[1]} RISE=1 (or FALL=, CROSS=)",
                f"no such vector as '{items[0].text.lower()}'")
    if eq is not None:  # TRIG AT=t
        nums = _options(items, scope, ("at", "td"))
        if "at" not in nums:
            scope.fail(items[0].loc, f"{clause} needs an output and VAL= (or AT=)")
        return MeasCond(at=nums["at"])
    expr = _check_expr(items[0].text, items[0], scope, params, False)
    nums = _options(items[1:], scope, ("val", "td") + _COUNTS)
    if "val" not in nums:
        scope.fail(items[0].loc, f"{clause} {items[0].text}: VAL= is missing (e.g. VAL=0.5)")
    counts = [nums.get(c) for c in _COUNTS]
    if all(c is None for c in counts):
        # ngspice 39: "at, rise, fall or cross must be given"
        scope.fail(items[0].loc, f"{clause} {items[0].text}: give RISE=, FALL= or CROSS= "
                   "(a number or LAST), as ngspice requires")
    return MeasCond(expr, nums["val"], None, *counts, td=nums.get("td", 0.0))


def _token(text: str, item: _Item) -> Token:
    if text.startswith("{") and text.endswith("}"):
        return Token(text[1:-1], "expr", item.loc)
    return Token(text, "word", item.loc)


def _options(items: list[_Item], scope: Scope, allowed: tuple[str, ...]) -> dict:
    out: dict = {}
    for item in items:
        if item.text.lower() == "last" and "cross" in allowed:  # a bare LAST: CROSS=LAST
            out.update(cross=LAST, rise=None, fall=None)
            continue
        eq = _split_eq(item)
        key = eq[0].lower() if eq else ""
        if eq is None or key not in allowed:
            what = f"'{eq[0]}='" if eq else f"'{item.text}'"
            scope.fail(item.loc, f"unexpected {what} here (expected "
                       f"{', '.join(a.upper() + '=' for a in allowed)})")
        if key in _COUNTS:
            if eq[1].lower() == "last":
                n = LAST
            else:
                v = scope.value(_token(eq[1], item), key.upper())[0]
                n = math.floor(v + 0.5)  # ngspice rounds: floor(x + 0.5)
                # ngspice 39 (com_measure2.c, checked live): -1 is "not given" (the first
                # crossing either way), -2 is LAST, below -2 a count no crossing reaches
                # (the measure fails); 0 gives a line through its first two steps
                # extrapolated to VAL, a number of its step sequence only: refused
                if n == 0:
                    scope.fail(item.loc, f"{key.upper()}= must be a count >= 1 or LAST "
                               f"(-1: the first crossing, -2: LAST), got '{eq[1]}'")
                if n == -1:
                    n = None
            for c in _COUNTS:  # the last of RISE/FALL/CROSS wins, as in ngspice
                out[c] = None
            out[key] = n
        else:
            out[key] = scope.value(_token(eq[1], item), key.upper())[0]
    return out


@dataclass(frozen=True)
class FourSpec:
    """``.four freq out1 out2 ...``: the Fourier series of each output [V or A] over the
    last period 1/freq [s] of the transient (ngspice 39's fourier.c)."""

    freq: float
    outputs: tuple[str, ...]
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)


def build_measure_card(tokens: list[Token], scope: Scope, params: frozenset[str]):
    """The spec of a ``.meas``/``.measure`` or ``.four``/``.fourier`` card, or None."""
    if not tokens[0].lower.startswith(".four"):
        return build_meas(tokens, scope, params)
    try:
        items = _items(tokens)
        if len(items) < 3:
            scope.fail(tokens[0].loc, f"{tokens[0].text} needs: {tokens[0].text} freq out1 "
                       "[out2 ...] (e.g. .four 1k v(out))")
        freq = scope.value(_token(items[1].text, items[1]), "fundamental frequency [Hz]")[0]
        if not freq > 0:
            scope.fail(items[1].loc, f"{tokens[0].text}: the fundamental frequency must be "
                       f"> 0 Hz, got {freq:g}")
        outs = tuple(_check_expr(i.text, i, scope, params, False, False) for i in items[2:])
        return FourSpec(freq, outs, loc=tokens[0].loc)
    except (CardError, _Ignored):
        return None
