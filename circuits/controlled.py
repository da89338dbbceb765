"""Controlled sources written as a linear function of their controls.

``E``/``G`` with ``VALUE={expr}`` (also ``value = {…}``, ``vol='…'`` on E and ``cur='…'``
on G, ngspice 39's spellings, which it turns into a B source) and ``POLY(n)`` on E, F, G
and H (ngspice 39 runs these through its XSPICE ``spice2poly`` model).  An expression
linear in its controls is decomposed exactly, through the tree of :mod:`circuits.expr`,
into gains on node voltages ``v(a)``, ``v(a,b)`` and branch currents ``i(Vx)`` plus a
constant, and stays a linear source (the exact linear path).  A product of two
controls, a function of a control, ``time``, a nonzero POLY coefficient of order ≥ 2 or
a ``TABLE`` makes the card a nonlinear behavioural source instead
(:class:`circuits.behavioural.Behavioural`, ngspice 39's own translation to a B source).

The constant is what an independent source of the same kind would add, so
:class:`LinearControlled` is a :class:`~circuits.elements.Source` whose DC value is that
constant (no AC part, no waveform): every analysis then treats it exactly as ngspice
does (at DC and in transient it is there, in AC and noise it is not).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Callable, ClassVar

from . import elements as el
from .controls import Control
from .controls import node_token as _node_token
from .errors import CircuitError, SourceLoc
from .expr import (
    FUNCTIONS,
    BinOp,
    Call,
    ExprError,
    Name,
    Neg,
    Node,
    Num,
    evaluate,
    parse_expr,
    render_expr,
    walk,
)
from .lexer import Token

NONLINEAR = "it is a behavioural source"  # (LinearityError never reaches a user)
#: keywords that introduce the expression: E and G both take VALUE; ngspice 39 also
#: takes ``vol`` on E and ``cur`` on G (its B-source spellings)
KEYWORDS = {"e": ("value", "vol"), "g": ("value", "cur")}


@dataclass(frozen=True)
class LinearControlled(el.Source):
    """``offset + Σ gain·control`` as the voltage (E, H) or current (G, F) of a source.

    ``nodes`` are the output nodes ``n+ n-`` followed by the control nodes (so that they
    are nodes of the circuit); ``dc`` holds the offset; ``form`` is the card's text
    after the output nodes, as written (for writers and messages).
    """

    terms: tuple[Control, ...] = ()
    form: str = ""
    card: str = "e"  # the letter as written: e g f h

    unit: ClassVar[str] = ""

    def controls(self) -> tuple[str, ...]:
        return tuple(c.args[0] for c in self.terms if c.quantity == "i")

    def card_text(self, number: Callable[[float], str]) -> str:
        """The card in canonical form: ``VALUE={...}`` (E, G) or ``POLY(n)`` (F, H),
        values written by ``number`` (which must round-trip floats)."""
        out = " ".join(self.nodes[:2])
        if self.card in "fh":
            srcs = " ".join(c.args[0] for c in self.terms)
            coefs = " ".join(number(x) for x in (self.dc or 0.0, *(c.gain for c in self.terms)))
            return f"{self.name} {out} POLY({len(self.terms)}) {srcs} {coefs}"
        parts = [number(self.dc or 0.0)] + [f"{number(c.gain)}*{c.text}" for c in self.terms]
        return f"{self.name} {out} VALUE={{{' + '.join(parts)}}}"

    def _rows(self, s: el.Stamper, c: Control) -> list[tuple[int | None, float]]:
        """(column, coefficient) of one control in the unknown vector."""
        if c.quantity == "i":
            return [(s.branch(c.args[0]), c.gain)]
        out = [(s.node(c.args[0]), c.gain)]
        if len(c.args) > 1:
            out.append((s.node(c.args[1]), -c.gain))
        return out


@dataclass(frozen=True)
class LinearVoltage(LinearControlled):
    """E ``VALUE``/``POLY`` and H ``POLY``: ``v(n+,n-) = offset + Σ gain·control``."""

    letter: ClassVar[str] = "e"
    n_branches: ClassVar[int] = 1
    description: ClassVar[str] = ("E/H       E<name> n+ n- VALUE={linear expr} | "
                                  "POLY(n) controls p0 p1..pn")

    def stamp(self, s: el.Stamper) -> None:
        a, b, k = s.node(self.nodes[0]), s.node(self.nodes[1]), s.branch(self.name)
        el._incidence(s, a, b, k)
        for c in self.terms:
            for col, g in self._rows(s, c):
                s.add_g(k, col, -g)
        s.add_b(k, self.name, 1.0)


@dataclass(frozen=True)
class LinearCurrent(LinearControlled):
    """G ``VALUE``/``POLY`` and F ``POLY``: ``offset + Σ gain·control`` flows from n+
    through the source to n-."""

    letter: ClassVar[str] = "g"
    description: ClassVar[str] = ("G/F       G<name> n+ n- VALUE={linear expr} | "
                                  "POLY(n) controls p0 p1..pn")

    def stamp(self, s: el.Stamper) -> None:
        a, b = s.node(self.nodes[0]), s.node(self.nodes[1])
        for c in self.terms:
            for col, g in self._rows(s, c):
                s.add_g(a, col, g)
                s.add_g(b, col, -g)
        s.add_b(a, self.name, -1.0)
        s.add_b(b, self.name, 1.0)


class LinearityError(ExprError):
    """The expression is not linear in its controls (``offset`` locates the term)."""


# --------------------------------------------------------------------------- decomposition
Lookup = Callable[[str, int], float]
Linear = tuple[float, dict[tuple[str, tuple[str, ...]], tuple[float, int]]]


def decompose(text: str, lookup: Lookup) -> tuple[float, list[tuple[str, tuple[str, ...], float, int]]]:
    """``text`` → (constant, [(quantity, args, gain, offset), ...]), exactly.

    Parameters are evaluated through ``lookup``; ``v(a)``, ``v(a,b)`` and ``i(X)`` are
    the controls (node names lower case, ``gnd`` read as ground).  Raises
    :class:`~circuits.expr.ExprError` (a :class:`LinearityError` for a nonlinear term)
    with the offset of the offending term in ``text``.
    """
    const, gains = _linear(parse_expr(text), text, lookup)
    return const, [(q, args, g, off) for (q, args), (g, off) in gains.items()]


def _has_control(node: Node) -> bool:
    """True when the tree reads a circuit quantity (``v()``, ``i()``) or ``time``."""
    return any((isinstance(n, Call) and n.func in ("v", "i"))
               or (isinstance(n, Name) and n.name == "time") for n in walk(node))


_NUM_TEXT = re.compile(r"[0-9A-Za-z_.]+")


def _control(n: Call, text: str) -> tuple[str, tuple[str, ...]]:
    args = []
    for a in n.args:
        if isinstance(a, Name):
            args.append(a.name)
        elif isinstance(a, Num):  # a numeric node name: its text as written (v(1), v(01))
            args.append(_NUM_TEXT.match(text, a.offset).group(0).lower())
        else:
            raise ExprError(f"{n.func}() takes node or element names, not an expression",
                            getattr(a, "offset", n.offset))
    if n.func == "i" and len(args) != 1:
        raise ExprError(f"i() takes one element name, got {len(args)}", n.offset)
    if n.func == "v" and len(args) not in (1, 2):
        raise ExprError(f"v() takes one or two nodes, got {len(args)}", n.offset)
    if n.func == "v":
        args = [el.GROUND if a == "gnd" else a for a in args]
        if args[-1] == el.GROUND and len(args) == 2:
            args = args[:1]
    return n.func, tuple(args)


def _linear(node: Node, text: str, lookup: Lookup) -> Linear:
    if not _has_control(node):
        return evaluate(node, lookup), {}
    if isinstance(node, Name):  # `time`: the only control that is a bare name
        raise LinearityError(f"'time' makes the source a function of time; {NONLINEAR} "
                             "(write a V or I source with a waveform)", node.offset)
    if isinstance(node, Call):
        if node.func in ("v", "i"):
            key = _control(node, text)
            return 0.0, {key: (1.0, node.offset)}
        what = "ternary" if node.func == "ternary_fcn" else f"{node.func}()"
        if node.func == "ternary_fcn" and not _has_control(node.args[0]):
            chosen = node.args[1] if evaluate(node.args[0], lookup) != 0 else node.args[2]
            return _linear(chosen, text, lookup)
        known = node.func in FUNCTIONS
        raise LinearityError(f"{what} of a control is not linear; {NONLINEAR}" if known
                             else f"unknown function '{node.func}'", node.offset)
    if isinstance(node, Neg):
        c, g = _linear(node.operand, text, lookup)
        return -c, {k: (-v, o) for k, (v, o) in g.items()}
    assert isinstance(node, BinOp)
    # a long a+b+c chain leans left: walk its spine in a loop, not by recursion
    spine = []
    while isinstance(node, BinOp) and node.op in "+-":  # (no control test here: O(n²))
        spine.append(node)
        node = node.left
    if isinstance(node, BinOp) and _has_control(node):
        acc = _product(node, text, lookup)
    else:
        acc = _linear(node, text, lookup)
    for op in reversed(spine):
        right = _linear(op.right, text, lookup)
        acc = _add(acc, right, -1.0 if op.op == "-" else 1.0)
    return acc


def _add(a: Linear, b: Linear, sign: float) -> Linear:
    gains = dict(a[1])
    for k, (v, o) in b[1].items():
        old = gains.get(k, (0.0, o))
        gains[k] = (old[0] + sign * v, old[1])
    return a[0] + sign * b[0], gains


def _product(node: BinOp, text: str, lookup: Lookup) -> Linear:
    """``*``, ``/`` and every other operator with a control on one side."""
    if node.op == "*" or node.op == "/":
        lc, rc = _has_control(node.left), _has_control(node.right)
        if node.op == "*" and lc and rc:
            raise LinearityError(f"a product of two controls is not linear; {NONLINEAR}",
                                 node.offset)
        if node.op == "/" and rc:
            raise LinearityError(f"dividing by a control is not linear; {NONLINEAR}",
                                 node.offset)
        lin, scale_node = (node.left, node.right) if lc else (node.right, node.left)
        scale = evaluate(scale_node, lookup)
        if node.op == "/":
            if scale == 0:
                raise ExprError("division by zero", node.offset)
            scale = 1.0 / scale
        c, g = _linear(lin, text, lookup)
        return c * scale, {k: (v * scale, o) for k, (v, o) in g.items()}
    what = {"**": "a power"}.get(node.op, f"'{node.op}'")
    raise LinearityError(f"{what} of a control is not linear; {NONLINEAR}", node.offset)


# --------------------------------------------------------------------------- cards
def is_linear_form(tokens: list[Token]) -> bool:
    """Whether an E/F/G/H card uses ``VALUE=`` (or ``vol=``/``cur=``) or ``POLY(n)``."""
    if len(tokens) <= 3:
        return False
    word = tokens[3].lower
    return word in ("poly", "table", *REFUSED) or word in KEYWORDS.get(tokens[0].lower[0], ())


#: E/G forms ngspice 39 takes (or refuses) that are not linear sources here
REFUSED = {
    "laplace": ("LAPLACE is not taken by ngspice 39 (a fatal error there); write the "
                "transfer function as an R, L, C network"),
}


class _Nonlinear(CircuitError):
    """Internal: the card is not linear; build a behavioural source from ``tree``."""

    def __init__(self, tree: Node, text: str, near: Token):
        self.tree, self.text, self.near = tree, text, near


def build(tokens: list[Token], name: str, nodes_of, scope, loc: SourceLoc, path: str,
          rename: Callable[[str], str], expr_loc):
    """Build the element of an E/F/G/H card in VALUE, POLY or TABLE form: a
    :class:`LinearControlled` if it is linear in its controls, else a
    :class:`circuits.behavioural.Behavioural`.
"""
    try:
        return _build(tokens, name, nodes_of, scope, loc, path, rename, expr_loc)
    except _Nonlinear as nl:
        from . import behavioural
        letter = tokens[0].lower[0]
        try:
            return behavioural.make("v" if letter in "eh" else "i", nl.text, nl.tree,
                                    name=name, out_nodes=nodes_of(tokens[1:3]),
                                    lookup=scope.lookup, nodes_of=nodes_of, rename=rename,
                                    near=nl.near, expr_loc=expr_loc, loc=loc, path=path,
                                    card=letter, form=" ".join(t.text for t in tokens[3:]))
        except ExprError as exc:
            scope.fail(expr_loc(nl.near, exc.offset), f"{tokens[0].text} {tokens[3].text}: "
                       f"{exc}")


def _build(tokens: list[Token], name: str, nodes_of, scope, loc: SourceLoc, path: str,
           rename: Callable[[str], str], expr_loc) -> LinearControlled:
    """Build the element of an E/F/G/H card in VALUE or POLY form.

    ``scope`` is the card builder's :class:`circuits.cards.Scope` (its ``fail`` records
    a located error and aborts the card); ``expr_loc(token, offset)`` locates a
    character of an expression token.
    """
    letter = tokens[0].lower[0]
    out_nodes = nodes_of(tokens[1:3])
    kw = tokens[3]
    common = dict(name=name, loc=loc, scope=path, card=letter,
                  form=" ".join(t.text for t in tokens[3:]))
    if kw.lower in REFUSED:
        scope.fail(kw.loc, f"{tokens[0].text}: {REFUSED[kw.lower]}")
    if kw.lower == "table":
        _table(tokens, scope)
    if kw.lower == "poly":
        offset, terms = _poly(tokens, nodes_of, scope, rename)
    else:
        rest = tokens[4:]
        if rest and rest[0].text == "=":
            rest = rest[1:]
        if not rest or rest[0].kind != "expr":
            scope.fail(kw.loc, f"{kw.text} needs an expression: write "
                       f"{tokens[0].text} n+ n- {kw.text}={{...}}")
        etok = rest[0]
        if len(rest) > 1:
            scope.fail(rest[1].loc, f"unexpected '{rest[1].text}' after the {kw.text} "
                       "expression")
        try:
            offset, raw = decompose(etok.text, scope.lookup)
        except LinearityError:
            raise _Nonlinear(parse_expr(etok.text), etok.text, etok) from None
        except ExprError as exc:
            scope.fail(expr_loc(etok, exc.offset), f"{tokens[0].text} {kw.text}: {exc}")
        terms = []
        for q, args, gain, off in raw:
            if q == "i":
                args = (rename(args[0]),)
            else:
                args = tuple(nodes_of([_node_token(etok, a) for a in args]))
                args = args[:1] if len(args) == 2 and args[1] == el.GROUND else args
            terms.append(Control(q, args, gain, expr_loc(etok, off)))
    cls = LinearVoltage if letter in "eh" else LinearCurrent
    ctrl_nodes = tuple(n for c in terms if c.quantity == "v" for n in c.args)
    return cls(nodes=out_nodes + ctrl_nodes, dc=offset, terms=tuple(terms), **common)


def _poly(tokens: list[Token], nodes_of, scope, rename) -> tuple[float, list[Control]]:
    """``POLY(n) controls... p0 p1 ...``: n node pairs (E, G) or n sources (F, H)."""
    letter = tokens[0].lower[0]
    kw = tokens[3]
    rest = tokens[4:]
    if len(rest) < 3 or rest[0].text != "(" or rest[2].text != ")":
        scope.fail(kw.loc, "write POLY(n) with the number of controls n in parentheses")
    try:
        n = int(rest[1].text)
    except ValueError:
        n = 0
    if n < 1:
        scope.fail(rest[1].loc, f"POLY(n) needs a positive integer n, got '{rest[1].text}'")
    rest = [t for t in rest[3:] if t.text != ","]
    per = 2 if letter in "eg" else 1
    what = "node pairs" if per == 2 else "controlling voltage sources"
    body = [t for t in rest if not (t.kind == "punct" and t.text in "()")]
    if len(body) < per * n:
        at = (rest[-1] if rest else rest or tokens[-1]).loc
        scope.fail(at, f"POLY({n}) needs {n} {what}, got fewer")
    ctrl_toks, coef_toks = body[:per * n], body[per * n:]
    if not coef_toks:
        scope.fail(ctrl_toks[-1].loc, f"POLY({n}) needs its coefficients p0 p1 ... after "
                   f"the {what}")
    coefs = [scope.value(t, f"POLY coefficient p{k}")[0] for k, t in enumerate(coef_toks)]
    if any(coefs[n + 1:]):  # products of the controls: a behavioural source
        from .behavioural import poly_tree
        if per == 2:
            xs = [Call("v", (Name(ctrl_toks[2 * j].lower, 0), Name(ctrl_toks[2 * j + 1].lower, 0)),
                       0) for j in range(n)]
        else:
            xs = [Call("i", (Name(scope.name(t, "a controlling voltage source"), 0),), 0)
                  for t in ctrl_toks]
        tree = poly_tree(coefs, xs)
        raise _Nonlinear(tree, render_expr(tree, "ngspice"), kw)
    terms = []
    for j in range(n):
        gain = coefs[j + 1] if j + 1 < len(coefs) else 0.0
        if per == 2:
            a, b = nodes_of(ctrl_toks[2 * j:2 * j + 2])
            args = (a,) if b == el.GROUND else (a, b)
            terms.append(Control("v", args, gain, ctrl_toks[2 * j].loc))
        else:
            t = ctrl_toks[j]
            src = rename(scope.name(t, "a controlling voltage source"))
            terms.append(Control("i", (src,), gain, t.loc))
    return coefs[0], terms


def _table(tokens: list[Token], scope) -> None:
    """``TABLE {expr} = (x0, y0) (x1, y1) ...`` → :class:`_Nonlinear` (ngspice 39's
    inpcom.c: :mod:`circuits.table`, x increasing; a single pair is the constant y0)."""
    from .behavioural import table_tree
    kw, rest = tokens[3], tokens[4:]
    if not rest or rest[0].kind != "expr":
        scope.fail(kw.loc, f"{tokens[0].text}: write TABLE {{expr}} = (x0, y0) (x1, y1) ...")
    etok = rest[0]
    body = [t for t in rest[1:] if not (t.kind == "punct" and t.text in "(),=")
            and t.text not in ("=", ",")]
    if len(body) < 2 or len(body) % 2:
        scope.fail(etok.loc, f"{tokens[0].text} TABLE needs (x, y) pairs, got "
                   f"{len(body)} numbers")
    vals = [scope.value(t, "TABLE point")[0] for t in body]
    xs, ys = vals[0::2], vals[1::2]
    for k in range(1, len(xs)):
        if not xs[k] > xs[k - 1]:
            scope.fail(body[2 * k].loc, f"{tokens[0].text} TABLE: the x values must increase "
                       f"({xs[k]:g} after {xs[k - 1]:g})")
    try:
        tree = parse_expr(etok.text)
    except ExprError as exc:
        scope.fail(etok.loc.at_col(etok.loc.col + 1 + exc.offset), f"{tokens[0].text} "
                   f"TABLE: {exc}")
    raise _Nonlinear(table_tree(tree, xs, ys), etok.text, etok)
