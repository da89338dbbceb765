"""``i(X)`` of an element without a branch of its own, read on an element card, as ngspice 39
reads it: through a 0 V source put in series with X.

ngspice 39 rewrites the deck before anything else reads it (``inp_meas_current`` in
``src/frontend/inpcom.c``): on every card that is not a dot card, each ``i(X)`` whose ``i``
follows an operator, ``{``, ``=`` or a blank and whose ``X`` does not begin with ``v``
becomes ``i(v_X)``; then the card of ``X`` at the same level (the top level, or the body of
the subcircuit holding the reference) gets its first node ``n1`` renamed ``n1_vmeas_K`` and
a card ``v_X n1 n1_vmeas_K 0`` after it.  ``K`` counts the references matched so far, in
deck order.  So ``i(v_X)`` is the current into X's first node, and the rawfile holds the
vectors ``v(n1_vmeas_K)`` and ``i(v_X)`` (checked live).  A linear ``E`` or ``H`` card (no
``=``, no ``POLY``) has its branch read as it is.  Dot cards (``.print``, ``.meas``,
``.four``) are not rewritten: there ngspice has no vector ``i(R1)``.

A reference whose ``X`` is not at that level (``i(x1.r1)`` from the top) is left as
written, so the card that reads it is refused with its location (ngspice 39 stops too:
"unknown controlling source v_x1.r1").
"""
from __future__ import annotations

import re

from .errors import SourceLoc
from .lexer import Card, Token

#: is_arith_char of ngspice's src/misc/string.c, and the other characters inp_meas_current
#: accepts before ``i(``
_BEFORE = set("+-*/()<>?:|&^!%\\{=") | {" ", "\t"}
_I_PAREN = re.compile(r"[iI]\(")
_IN_EXPR = re.compile(r"i\(\s*([^()\s]+)\s*\)", re.IGNORECASE)


def _refs(card: Card) -> list[tuple[int, int, int, str]]:
    """``(token index, start, end, name)`` of each reference ngspice converts on a card:
    ``start:end`` spans the name in an ``expr`` token's text, or ``end`` is -1 and
    ``start`` the index of the name's word token (``i`` ``(`` ``name`` ``)``)."""
    toks = card.tokens
    out = []
    for k, t in enumerate(toks[1:], 1):
        if t.kind == "expr":
            for m in _IN_EXPR.finditer(t.text):
                before = t.text[m.start() - 1] if m.start() else "{"
                if before in _BEFORE and not m.group(1).lower().startswith("v"):
                    out.append((k, m.start(1), m.end(1), m.group(1)))
        elif (t.kind == "word" and t.text[-1:] in ("i", "I") and k + 3 < len(toks)
              and toks[k + 1].text == "(" and _touch(t, toks[k + 1])
              and toks[k + 2].kind == "word" and toks[k + 3].text == ")"):
            if len(t.text) > 1:
                before = t.text[-2]
            else:
                col = t.loc.col
                before = t.loc.text[col - 2] if col > 1 else " "
            if before in _BEFORE and not toks[k + 2].lower.startswith("v"):
                out.append((k + 2, 0, -1, toks[k + 2].text))
    return out


def _may_read(card: Card) -> bool:
    """Whether the card's source lines spell ``i(`` (a cheap test before :func:`_refs`)."""
    if card.words is not None:  # a line of words only: no parenthesis at all
        return False
    toks = card.tokens
    first, last = toks[0].where, toks[-1].where
    if first.line == last.line and first.path == last.path:
        return _I_PAREN.search(first.text) is not None
    return any(_I_PAREN.search(t.where.text) for t in toks)


def _touch(a: Token, b: Token) -> bool:
    la, lb = a.loc, b.loc
    return la.line == lb.line and lb.col == la.col + len(a.text)


def _rename_words(toks: list[Token], words: list[int]) -> list[Token]:
    """``v_`` put before the word tokens ``words``, in the tokens and in their source line
    (an unbraced B expression is read from the line), later columns of the line shifted."""
    out = list(toks)
    for k in sorted(words, key=lambda k: -toks[k].loc.col):
        at = out[k].loc
        text = at.text[:at.col - 1] + "v_" + at.text[at.col - 1:]
        for j, t in enumerate(out):
            tl = t.loc
            if tl.line == at.line and tl.path == at.path:
                col = tl.col + (2 if tl.col > at.col else 0)
                where = SourceLoc(tl.path, tl.line, col, text)
                out[j] = t._replace(text="v_" + t.text if j == k else t.text,
                                    where=where, col=col)
    return out


def _linear_eh(card: Card) -> bool:
    """An E or H card ngspice 39 keeps as a linear source (its branch is read as it is)."""
    if card.head[0] not in "eh":
        return False
    toks = card.tokens
    return (not any(t.text == "=" for t in toks)
            and not (len(toks) > 3 and toks[3].lower.startswith("poly")))


def _levels(cards: list[Card]) -> list[int]:
    """The subcircuit holding each card: the index of its ``.subckt`` card (-1: top)."""
    out, stack = [], []
    for i, c in enumerate(cards):
        if c.head == ".ends" and stack:
            stack.pop()
            out.append(stack[-1] if stack else -1)
            continue
        out.append(stack[-1] if stack else -1)
        if c.head == ".subckt":
            stack.append(i)
    return out


def insert_meas_sources(cards: list[Card]) -> list[Card]:
    """The deck with ngspice 39's 0 V sources for ``i(X)`` of element cards (see the
    module text); the cards themselves when no card reads such a current."""
    refs = [(i, r) for i, c in enumerate(cards) if c.head[:1] not in ".*" and _may_read(c)
            for r in _refs(c)]
    if not refs:
        return cards
    cards = list(cards)
    level = _levels(cards)
    after: dict[int, Card] = {}  # device card index -> its 0 V source card
    renamed: dict[int, dict[int, list[tuple[int, int]]]] = {}
    sn = 0
    for i, (k, start, end, name) in refs:
        lname = name.lower()
        dev = next((j for j, c in enumerate(cards) if level[j] == level[i]
                    and c.head == lname and c.head[:1] != "."), None)
        if dev is None:
            continue
        if _linear_eh(cards[dev]):
            continue
        renamed.setdefault(i, {}).setdefault(k, []).append((start, end))
        dtoks = list(cards[dev].tokens)
        if len(dtoks) < 3:
            continue
        node = dtoks[1]
        if "_vmeas" not in node.text.lower():
            dtoks[1] = node._replace(text=f"{node.text}_vmeas_{sn}")
            cards[dev] = Card(tuple(dtoks))
            head = dtoks[0]
            after.setdefault(dev, Card((head._replace(text="v_" + head.text), node,
                                        dtoks[1], head._replace(text="0"))))
        sn += 1
    for i, by_tok in renamed.items():
        toks = list(cards[i].tokens)
        words = []
        for k, spans in by_tok.items():
            t = toks[k]
            if spans[0][1] == -1:
                words.append(k)
                continue
            text = t.text
            for start, _ in sorted(spans, reverse=True):
                text = text[:start] + "v_" + text[start:]
            toks[k] = t._replace(text=text)
        cards[i] = Card(tuple(_rename_words(toks, words)))
    out = []
    for j, c in enumerate(cards):
        out.append(c)
        if j in after:
            out.append(after[j])
    return out
