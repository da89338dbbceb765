"""``.func name(args) = {expr}`` / ``.func name(args) expr``: user functions of expressions.

A call of a user function is expanded in place (its arguments substituted for its
parameters) before the expression is evaluated, so ``.param``, element values and
subcircuit parameters see ordinary expression trees, and an element's ``expr`` text
stays readable by every other consumer (writers, parametric sweeps).  A definition
that calls itself, directly or through others, is refused where it is defined; a call
with the wrong number of arguments where it is made.  Names in a body that are not its
parameters are ``.param`` names of the scope where the function is called (ngspice
39 likewise evaluates the substituted text there).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping

from .errors import DiagnosticSink, SourceLoc
from .expr import FUNCTIONS, BinOp, Call, ExprError, Name, Neg, Node, Num, parse_expr, walk
from .lexer import Card, Token

#: Nodes an expression may grow to by expanding calls (guards f(x)=g(x)+g(x), ... chains).
MAX_EXPANDED = 100_000


@dataclass(frozen=True)
class FuncDef:
    """One ``.func``: its parameter names (lower case) and its body's tree."""

    name: str
    params: tuple[str, ...]
    body: Node
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)

    @property
    def signature(self) -> str:
        return f"{self.name}({', '.join(self.params)})"


def func_defs(cards: list[Card], sink: DiagnosticSink,
              locate: Callable[[Token, int], SourceLoc]) -> dict[str, FuncDef]:
    """``.func`` cards → name → definition; errors reported, the card skipped.

    ``locate(token, offset)`` is the source location of a character of a token's text
    (:func:`circuits.cards.expr_loc`)."""
    defs: dict[str, FuncDef] = {}
    for card in cards:
        d = _definition(card, sink, locate)
        if d is None:
            continue
        if d.name in defs:
            sink.warning(card.tokens[1].loc, f".func {d.name} redefined (first at "
                         f"{defs[d.name].loc.relative_to(card.tokens[1].loc)}); the last wins")
        defs[d.name] = d
    for name in list(defs):
        cycle = _cycle(name, defs)
        if cycle:
            sink.error(defs[name].loc, "recursive .func: " + " -> ".join(cycle)
                       + " (a function may not call itself, directly or through others)")
            del defs[name]
    return defs


def _definition(card: Card, sink: DiagnosticSink,
                locate: Callable[[Token, int], SourceLoc]) -> FuncDef | None:
    toks = list(card.tokens)
    form = "write .func name(arg1, arg2) = {expression}"
    if len(toks) < 4 or toks[1].kind != "word" or toks[2].text != "(":
        sink.error((toks[1] if len(toks) > 1 else toks[0]).loc,
                   f".func needs a name, its arguments in parentheses and a body ({form})")
        return None
    name = toks[1].lower
    if name in FUNCTIONS:
        sink.error(toks[1].loc, f".func {toks[1].text}: '{name}' is a built-in function; "
                   "choose another name")
        return None
    params: list[str] = []
    i = 3
    while i < len(toks) and toks[i].text != ")":
        t = toks[i]
        if t.text != ",":
            if t.kind != "word" or not (t.text[0].isalpha() or t.text[0] == "_"):
                sink.error(t.loc, f".func {toks[1].text}: '{t.text}' cannot be an argument "
                           f"name ({form})")
                return None
            if t.lower in params:
                sink.error(t.loc, f".func {toks[1].text}: argument '{t.text}' is listed twice")
                return None
            params.append(t.lower)
        i += 1
    if i >= len(toks):
        sink.error(toks[2].loc, f".func {toks[1].text}: '(' is not closed ({form})")
        return None
    body = toks[i + 1:]
    if body and body[0].text == "=":
        body = body[1:]
    if not body:
        sink.error(toks[i].loc, f".func {toks[1].text} has no body ({form})")
        return None
    # the body as one expression text; braces and quotes become parentheses
    pieces, starts, pos = [], [], 0
    for t in body:
        piece = f"({t.text})" if t.kind == "expr" else t.text
        starts.append(pos + (1 if t.kind == "expr" else 0))
        pieces.append(piece)
        pos += len(piece) + 1
    text = " ".join(pieces)
    try:
        tree = parse_expr(text)
    except ExprError as exc:
        k = max(j for j, st in enumerate(starts) if st <= exc.offset or j == 0)
        sink.error(locate(body[k], max(0, exc.offset - starts[k])),
                   f".func {toks[1].text}: {exc}")
        return None
    return FuncDef(name, tuple(params), tree, toks[1].loc)


def _calls(node: Node) -> list[Call]:
    return [n for n in walk(node) if isinstance(n, Call)]


def _cycle(start: str, defs: Mapping[str, FuncDef]) -> list[str] | None:
    """A call chain from ``start`` back to itself, if any (depth-first, iterative)."""
    stack = [(start, [start])]
    seen: set[str] = set()
    while stack:
        name, path = stack.pop()
        for c in _calls(defs[name].body):
            if c.func == start:
                return path + [start]
            if c.func in defs and c.func not in seen:
                seen.add(c.func)
                stack.append((c.func, path + [c.func]))
    return None


def uses(tree: Node, funcs: Mapping[str, FuncDef]) -> bool:
    """True when ``tree`` calls a user function."""
    return bool(funcs) and any(c.func in funcs for c in _calls(tree))


def expand(tree: Node, funcs: Mapping[str, FuncDef]) -> Node:
    """``tree`` with every call of a user function replaced by its body.

    Raises
    ------
    ExprError
        A call with the wrong number of arguments, or an expansion beyond
        :data:`MAX_EXPANDED` nodes; the offset is the call's.
    """
    if not uses(tree, funcs):
        return tree
    budget = [MAX_EXPANDED]
    return _expand(tree, funcs, {}, None, budget)


def _expand(node: Node, funcs, env: dict[str, Node], at: int | None, budget: list[int]) -> Node:
    # ``at``: inside an inlined body every node takes the offset of the outermost call,
    # so an evaluation error (a division by zero in the body) points at that call
    budget[0] -= 1
    if budget[0] < 0:
        raise ExprError(f"the .func calls expand to more than {MAX_EXPANDED} terms",
                        at or 0)
    off = node.offset if at is None else at
    if isinstance(node, Num):
        return node if at is None else Num(node.value, off)
    if isinstance(node, Name):
        if node.name in env:
            return env[node.name]
        return node if at is None else Name(node.name, off)
    if isinstance(node, Neg):
        return Neg(_expand(node.operand, funcs, env, at, budget), off)
    if isinstance(node, BinOp):
        return BinOp(node.op, _expand(node.left, funcs, env, at, budget),
                     _expand(node.right, funcs, env, at, budget), off)
    args = tuple(_expand(a, funcs, env, at, budget) for a in node.args)
    f = funcs.get(node.func)
    if f is None:
        return Call(node.func, args, off)
    if len(args) != len(f.params):
        raise ExprError(f"function {f.signature} takes {len(f.params)} argument(s), got "
                        f"{len(args)}", off)
    return _expand(f.body, funcs, dict(zip(f.params, args)), off, budget)
