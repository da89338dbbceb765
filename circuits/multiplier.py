"""The ``m=`` multiplier of element and ``X`` instance cards, as ngspice 39 reads it.

``m`` stands for ``m`` identical elements in parallel: a resistance ``R/m``, an
inductance ``L/m``, a capacitance ``C·m``, a transconductance or current gain ``·m``
(G, F) and a current source's every value ``·m`` (I).  ngspice 39 takes ``m=`` on
R, L, C, G, F, I, B and X cards and on ``E … VALUE={…}`` (a B source to ngspice), and
refuses it on the other E cards, H, V and K ("unknown parameter (m)"), as this module does.

Inside a subcircuit ngspice 39 appends ``m=<the instance's m>`` to every card that
takes one (``listing expand`` shows ``r.x1.r2 a 0 1k m=2 m=3``), and the last ``m=``
wins: an element's own ``m=`` and a nested ``X``'s ``m=`` are replaced by the
multiplier of the top-level instance (1 when it has none).  Checked live
(tests/test_cards_ngspice.py); it is surprising, so a replaced ``m=`` draws a warning.
It does so only to a subcircuit that some ``X`` card with ``m=`` instantiates
(:func:`enabled`; ngspice's ``inp_fix_subckt_multiplier``): in any other, an element's own
``m=`` stands (Xyce's ISSUE_267/test_a0.cir, ``R1 A B 0.5 M=5`` in a subcircuit no
instance multiplies, is 0.1 Ω in ngspice 39).
"""
from __future__ import annotations

from dataclasses import replace

from . import elements as el
from .lexer import Token

#: Element letters that take ``m=`` in ngspice 39 (X instances too, see the parser).
TAKES_M = "rlcgfib"
_NO_M = {"e": "VCVS", "h": "CCVS", "v": "voltage source", "k": "coupling"}


def take(tokens: list[Token], scope, inherited: float | None) -> tuple[list[Token], float]:
    """Strip ``m=value`` from an element card → (the other tokens, the multiplier).

    ``inherited`` is the multiplier of the enclosing top-level instance (``None`` at top
    level); inside a subcircuit it replaces the card's own ``m=``, as ngspice 39 does.
    """
    for t in tokens:  # the common card has no key=value at all: nothing to strip
        if t.text == "=":
            break
    else:
        return tokens, (1.0 if inherited is None else inherited)
    letter = tokens[0].lower[0]
    out: list[Token] = [tokens[0]]
    m, m_tok = 1.0, None
    i = 1
    while i < len(tokens):
        t = tokens[i]
        if (t.kind == "word" and t.lower == "m" and i + 2 < len(tokens)
                and tokens[i + 1].text == "="):
            if letter not in TAKES_M and not _behavioural_e(tokens):
                scope.fail(t.loc, f"{tokens[0].text}: ngspice 39 takes no m= on a "
                           f"{_NO_M.get(letter, 'this element')} ({letter.upper()}) card "
                           "('unknown parameter (m)'); scale its value instead")
            m, m_tok = value_of(tokens[i + 2], scope, tokens[0].text), t
            i += 3
            continue
        out.append(t)
        i += 1
    if inherited is not None:
        if m_tok is not None and m != inherited:
            scope.sink.warning(m_tok.loc, f"m={m:g} on {tokens[0].text} inside a subcircuit is "
                               f"replaced by the instance's multiplier m={inherited:g}, as "
                               "ngspice 39 does; put m= on the X card")
        m = inherited
    return out, m


def _behavioural_e(tokens: list[Token]) -> bool:
    """``E … VALUE={…}``: ngspice 39 makes it a B source, which takes ``m=`` (checked live:
    ``E4 e 0 VALUE={v(a)*v(a)} m=2`` gives 2·v(a)²), where a linear E refuses it."""
    return tokens[0].lower[0] == "e" and any(t.kind == "word" and t.lower == "value"
                                             for t in tokens[1:])


def value_of(tok: Token, scope, owner: str) -> float:
    """The value of an ``m=`` field: a number or expression > 0."""
    m = scope.value(tok, "multiplier m")[0]
    if not m > 0:
        scope.fail(tok.loc, f"{owner}: the multiplier m must be > 0, got {m:g}")
    return m


def apply(e: el.Element | None, m: float) -> el.Element | None:
    """The element ``e`` scaled as ``m`` of it in parallel."""
    if e is None or m == 1.0:
        return e
    if isinstance(e, el.Resistor):
        return replace(e, m=m)
    if isinstance(e, el.Inductor):
        return replace(e, value=e.value / m, expr=_scaled(e.expr, "/", m))
    if isinstance(e, (el.Capacitor, el.VCCS, el.CCCS)):
        return replace(e, value=e.value * m, expr=_scaled(e.expr, "*", m))
    if type(e).__name__ == "Behavioural":  # circuits.behavioural: V= and I= alike
        return replace(e, m=m)
    if type(e).__name__ in ("LinearVoltage", "LinearCurrent"):  # circuits.controlled
        # E/G VALUE and F POLY linear in their controls: the offset and every gain ×m
        return replace(e, dc=(e.dc or 0.0) * m,
                       terms=tuple(replace(c, gain=c.gain * m) for c in e.terms))
    if isinstance(e, el.CurrentSource):
        return replace(e, dc=None if e.dc is None else e.dc * m, ac_mag=e.ac_mag * m,
                       waveform=_waveform(e.waveform, m))
    raise AssertionError(type(e).__name__)  # pragma: no cover - take() refused the rest


def _scaled(expr: str | None, op: str, m: float) -> str | None:
    return None if expr is None else f"({expr}){op}({m!r})"


def _waveform(w: el.Waveform | None, m: float) -> el.Waveform | None:
    """Every level of a waveform ×m (times unchanged)."""
    if w is None:
        return None
    if isinstance(w, (el.Sin, el.Sffm)):
        return replace(w, vo=w.vo * m, va=w.va * m)
    if isinstance(w, (el.Exp, el.Pulse)):
        return replace(w, v1=w.v1 * m, v2=w.v2 * m)
    if isinstance(w, el.Pwl):
        return replace(w, values=tuple(v * m for v in w.values))
    if isinstance(w, el.Am):  # VA·(VO + sin)·sin: VO is relative
        return replace(w, va=w.va * m)
    return replace(w, na=w.na * m, namp=w.namp * m, rtsam=w.rtsam * m)  # TrNoise: every term


def enabled(top, subckts) -> set[str]:
    """Names (lower case, unqualified) of the subcircuits whose elements take the
    instance's multiplier: those an ``X`` card with ``m=`` instantiates, and, since
    ngspice appends ``m={m}`` to every ``X`` card inside such a subcircuit, those the
    ``X`` cards of an enabled one instantiate (to a fixed point)."""
    def calls(cards):
        for card in cards:
            if card.head[:1] != "x":
                continue
            toks = card.tokens
            rest = [t for t in toks[1:] if t.lower != "params:"]
            k = next((i for i in range(len(rest) - 1) if rest[i + 1].text == "="), len(rest))
            if k >= 1:
                has_m = any(rest[i].lower == "m" for i in range(k, len(rest) - 1)
                            if rest[i + 1].text == "=")
                yield rest[k - 1].lower, has_m

    bodies = {}
    for name, sub in subckts.items():
        bodies.setdefault(name.rpartition("/")[2], []).extend(sub.body)
    out = {target for target, has_m in calls(top) if has_m}
    for body in bodies.values():
        out |= {target for target, has_m in calls(body) if has_m}
    todo = list(out)
    while todo:
        for target, _ in calls(bodies.get(todo.pop(), ())):
            if target not in out:
                out.add(target)
                todo.append(target)
    return out


def inherit(outer: float | None, inst_m: float, sub_name: str, enabled: set[str]) -> float | None:
    """The multiplier an ``X`` instance hands its subcircuit's cards: the top-level
    instance's ``m`` (its own at top level) where the subcircuit is :func:`enabled`, else
    ``None``: its elements keep their own ``m=``, as ngspice 39."""
    if sub_name.rpartition("/")[2] not in enabled:
        return None
    return inst_m if outer is None else outer
