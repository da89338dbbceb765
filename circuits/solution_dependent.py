"""Resistors whose value reads the solution or the time: B sources, as ngspice 39 makes them.

ngspice 39 rewrites an ``R`` card before anything else reads it (``inp_compat`` in
``src/frontend/inpcom.c``): when the text after the nodes names ``v(``, ``i(``, ``time``,
``temper`` or ``hertz`` as a word of its own (``b_transformation_wanted``), the card

``Rname n1 n2 … {EXPR} …``  becomes  ``bRname n1 n2 i = v(n1, n2)/(EXPR) tc1= tc2= m=
reciproctc=1``

with EXPR the first braced expression after the nodes, wherever it stands (in
``temp={v(2)}`` too: Xyce's BUG_1203_SON deck, where ngspice 39's current is ``v/v(2)``).
Only ``tc1=``, ``tc2=`` and ``m=`` are carried over; every other field is dropped, which
draws a warning here.  The result is the :class:`~circuits.behavioural.Behavioural`
element of a ``B … I=`` card, named ``b`` + the card's name as in ngspice.  A value
without braces is ngspice's fatal "mal formed resistor instance" and a located error.
"""
from __future__ import annotations

import re
from typing import Callable

from . import behavioural
from .errors import SourceLoc
from .expr import BinOp, Call, ExprError, Name, parse_expr
from .lexer import Token

#: ``b_transformation_wanted``: v( or i( or the words temper, hertz, time, each not
#: preceded by an identifier character
_WANTED = re.compile(r"(?<![A-Za-z0-9_])(?:[vi]\(|(?:temper|hertz|time)(?![A-Za-z0-9_]))",
                     re.IGNORECASE)
#: the fields ngspice 39 carries over to the B source (``eval_tc``; m= is taken earlier)
_CARRIED = ("tc1", "tc2")


def _text(tok: Token) -> str:
    return "{" + tok.text + "}" if tok.kind == "expr" else tok.text


def wanted(tokens: list[Token]) -> bool:
    """Whether ngspice 39 makes this R card a B source (its fields after the nodes)."""
    for t in tokens[3:]:  # a loop, not any(): the common R card pays no generator
        if t.kind == "expr":
            return _WANTED.search(" ".join(_text(t) for t in tokens[3:])) is not None
    return False


def build_r(tokens: list[Token], name: str, nodes_of, scope, loc: SourceLoc, path: str,
            rename: Callable[[str], str], expr_loc) -> behavioural.Behavioural:
    """The B source of a solution-dependent ``R`` card (``scope.fail`` raises)."""
    rest = tokens[3:]
    etok = next(t for t in rest if t.kind == "expr")  # wanted() saw one
    if len(tokens) < 4 or any(t.kind != "word" for t in tokens[1:3]):
        scope.fail(tokens[0].loc, f"too few fields: expected {tokens[0].text} n1 n2 {{expr}}")
    params, dropped = {}, []
    i = 0
    while i < len(rest):
        t = rest[i]
        if i + 2 < len(rest) and rest[i + 1].text == "=" and t.kind == "word":
            if t.lower in _CARRIED:
                params[t.lower] = scope.value(rest[i + 2], f"{tokens[0].text} {t.lower}")[0]
            elif rest[i + 2] is not etok:
                dropped.append(t.text)
            i += 3
            continue
        if t is not etok and t.lower != "r":  # the keyword form `r={…}` is the value
            dropped.append(t.text)
        i += 1
    if dropped:
        scope.sink.warning(tokens[0].loc, f"{tokens[0].text}: its value reads the solution or "
                           "the time, so ngspice 39 makes it a B source that keeps only tc1=, "
                           f"tc2= and m=; ignored: {', '.join(dropped)}")
    n1, n2 = tokens[1].text, tokens[2].text
    try:
        value = parse_expr(etok.text)
        if scope.funcs:
            from . import funcs
            if funcs.uses(value, scope.funcs):
                value = funcs.expand(value, scope.funcs)
        # i = v(n1, n2)/(EXPR): the nodes as names, at the expression's start
        tree = BinOp("/", Call("v", (Name(n1.lower(), 0), Name(n2.lower(), 0)), 0), value, 0)
        return behavioural.make(
            "i", etok.text, tree, name=rename("b" + tokens[0].text),
            out_nodes=nodes_of(tokens[1:3]), lookup=scope.lookup, nodes_of=nodes_of,
            rename=rename, near=etok, expr_loc=expr_loc, loc=loc, path=path, card="b",
            reciproctc=True, **params)
    except ExprError as exc:
        scope.fail(expr_loc(etok, exc.offset), f"{tokens[0].text} (a B source in ngspice 39, "
                   f"its value reads the solution or the time): {exc}")
    raise AssertionError  # pragma: no cover - scope.fail raised
