"""Behavioural sources: ``B`` cards and the nonlinear ``E``/``G``/``F``/``H`` forms.

``Bname n+ n- V={expr}`` (a voltage, with a branch current) or ``I={expr}`` (a current
from n+ through the source to n-), also ``v=expr`` without braces, ``tc1= tc2= temp=
dtemp= reciproctc=`` and ``m=`` (I= only), as ngspice 39 reads them.  An E/G
``VALUE={…}`` that is not linear in its controls, an E/G ``TABLE {expr} = (x, y) …`` and a
``POLY(n)`` with a nonzero coefficient of order ≥ 2 become the same
:class:`Behavioural` element (the linear forms stay exact linear sources,
:mod:`circuits.controlled`).

The expression is ngspice's B-source language (``src/spicelib/parser/inpptree.c``),
not the ``.param`` one: ``pow(a, b)`` and ``a^b`` are ``|a|^b``, ``pwr(a, b)`` is
``sgn(a)·|a|^b``, ``u(0)`` is 0.5, and only the functions of :data:`B_FUNCTIONS`
exist (checked live).  :func:`normalise` turns the parsed tree into what the
nonlinear solver evaluates: parameters folded to numbers, ``v(a, b)`` as
``v(a) − v(b)``, each control a :class:`~circuits.expr.Name` ``#k`` (k its index in
:attr:`Behavioural.terms`), powers as ``pow()`` calls.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache
from typing import Any, Callable, ClassVar

from . import elements as el
from .controls import Control
from .controls import node_token as _node_token
from .errors import SourceLoc
from .expr import BinOp, Call, ExprError, Name, Neg, Node, Num, parse_expr, render_expr, walk
from .expr_diff import derivative
from .lexer import Token
from .table import CURVATURE, SLOPE, TABLE, table_function

#: The functions of ngspice 39's B-source expressions (inpptree.c's table; ``?:`` is
#: ``ternary_fcn``) → number of arguments (``None``: pwl's any even number + 1).
B_FUNCTIONS: dict[str, int | None] = {
    **{f: 1 for f in ("abs", "acos", "acosh", "asin", "asinh", "atan", "atanh", "cos",
                      "cosh", "exp", "ln", "log", "log10", "sgn", "sin", "sinh", "sqrt",
                      "tan", "tanh", "u", "uramp", "u2", "ceil", "floor", "nint", "eq0",
                      "ne0", "gt0", "lt0", "ge0", "le0")},
    "pow": 2, "pwr": 2, "min": 2, "max": 2, "ternary_fcn": 3, "pwl": None,
}
#: functions of the .param language that a B source does not have (ngspice 39 says
#: "no such function", or, for limit(), silently reads 0: checked live)
REFUSED_FUNCTIONS = {
    "limit": "ngspice 39's B source has no limit(): it evaluates limit(x, lo, hi) as 0 "
             "without a message; write min(max(x, lo), hi)",
    "table": "ngspice 39's B source has no table() ('no such function'); write pwl(x, "
             "x1, y1, x2, y2, ...) (it extends the end segments) or an E/G TABLE (flat "
             "beyond the ends, corners rounded)",
    "ddt": "ddt() (a time derivative inside an expression) is not supported; use a "
           "capacitor or inductor",
    "sdt": "sdt() (a time integral inside an expression) is not supported; use a "
           "capacitor or inductor",
}
HERTZ = ("'hertz' (the AC analysis frequency) is not supported in a behavioural source: "
         "ngspice 39 reads it as 0 outside AC, and a frequency-dependent source is not a "
         "nonlinear device; write the frequency response with R, L, C")
_TIME_NAMES = {"time": "time", "temper": "temper", "temperature": "temper"}
#: ngspice 39's PTfudge_factor at the default gmin = 1e-12 S (ifeval.c: gmin·1e-20)
PT_FUDGE = 1e-32
INSTANCE_PARAMS = ("tc1", "tc2", "temp", "dtemp", "reciproctc")


@cache
def array_functions() -> dict[str, tuple[Callable[..., Any], int | None]]:
    """numpy versions of :data:`B_FUNCTIONS`, ``pwl_derivative`` and the E/G TABLE's
    functions (:mod:`circuits.table`) with ngspice 39's values, for :func:`circuits.expr_array.evaluate_array`'s ``functions``."""
    import numpy as np

    def pwl(x, *pts, slope=False):
        xs, ys = np.array(pts[0::2], float), np.array(pts[1::2], float)
        # the segment [k, k+1] whose left end is the last point <= x (the first and the
        # last segments extended), as ngspice's bisection in PTpwl
        k = np.clip(np.searchsorted(xs, x, side="right") - 1, 0, len(xs) - 2)
        s = (ys[k + 1] - ys[k]) / (xs[k + 1] - xs[k])
        return s if slope else ys[k] + s * (x - xs[k])

    def divide(a, b):
        # PTdivide: the divisor moved away from 0 by PTfudge_factor = gmin·1e-20 (1e-32
        # at the default gmin), so 0/0 is 0 and x/0 a huge finite number (ptfuncs.c)
        return a / np.where(b >= 0, b + PT_FUDGE, b - PT_FUDGE)

    def step(x):
        return np.where(x > 0, 1.0, np.where(x < 0, 0.0, 0.5))

    table = {
        "u": (step, 1), "uramp": (lambda x: np.where(x < 0, 0.0, x), 1),
        "u2": (lambda x: np.clip(x, 0.0, 1.0), 1),
        "pow": (lambda a, b: np.power(np.abs(a), b), 2),
        "pwr": (lambda a, b: np.sign(a) * np.power(np.abs(a), b)
                + np.where(a == 0, np.power(0.0, b), 0.0), 2),
        "min": (lambda a, b: np.where(a > b, b, a), 2),
        "max": (lambda a, b: np.where(a > b, a, b), 2),
        "eq0": (lambda x: (x == 0).astype(float), 1), "ne0": (lambda x: (x != 0) * 1.0, 1),
        "gt0": (lambda x: (x > 0) * 1.0, 1), "lt0": (lambda x: (x < 0) * 1.0, 1),
        "ge0": (lambda x: (x >= 0) * 1.0, 1), "le0": (lambda x: (x <= 0) * 1.0, 1),
        "pwl": (pwl, None), "/": (divide, 2),
        "pwl_derivative": (lambda x, *pts: pwl(x, *pts, slope=True), None),
        TABLE: (table_function, None),
        SLOPE: (lambda x, *pts: table_function(x, *pts, order=1), None),
        CURVATURE: (lambda x, *pts: table_function(x, *pts, order=2), None),
    }
    return table


@dataclass(frozen=True)
class Behavioural(el.Element):
    """A behavioural source: ``kind`` ``"v"`` (a voltage, owning a branch current) or
    ``"i"`` (a current from n+ through the source to n-) equal to ``tree`` [V or A].

    ``nodes`` are n+ n- followed by the control nodes; ``terms`` the controls (``#k``
    in ``tree`` is ``terms[k]``); ``derivatives[k]`` is ``∂tree/∂#k``; ``text`` the
    expression as written; ``factor`` ngspice's temperature factor ``1 + tc1·ΔT +
    tc2·ΔT²`` (ΔT from 27 °C; its inverse with ``reciproctc=1``) times ``m``.
    """

    kind: str = "i"
    tree: Node = field(default=Num(0.0, 0), compare=False)
    derivatives: tuple[Node, ...] = field(default=(), compare=False)
    terms: tuple[Control, ...] = ()
    text: str = ""
    card: str = "b"
    form: str = ""
    tc1: float = 0.0
    tc2: float = 0.0
    temp: float | None = None
    dtemp: float = 0.0
    reciproctc: bool = False
    m: float = 1.0

    letter: ClassVar[str] = "b"
    description: ClassVar[str] = ("behavioural B<name> n+ n- V={expr} | I={expr} [tc1= tc2= "
                                  "temp= dtemp= reciproctc=] [m=]")

    @property
    def n_branches(self) -> int:  # type: ignore[override]
        return 1 if self.kind == "v" else 0

    @property
    def key_text(self) -> str:
        """The tree in ngspice syntax: equal for sources that compute alike."""
        return render_expr(self.tree, "ngspice")

    def controls(self) -> tuple[str, ...]:
        return tuple(c.args[0] for c in self.terms if c.quantity == "i")

    def card_text(self, number: Callable[[float], str]) -> str:
        """The card: ``B… V={…}``/``I={…}``, E/G ``VALUE={…}`` (the normalised tree, which
        reads back the same), an E/G TABLE as a TABLE, F/H as written (``form``)."""
        out = f"{self.name} {self.nodes[0]} {self.nodes[1]}"
        if self.card in "fh":
            return f"{out} {self.form}"
        controls = {f"#{k}": c.text for k, c in enumerate(self.terms)}
        # G, and E VALUE (a B source to ngspice 39), take m=; an E TABLE never has one
        m = f" m={number(self.m)}" if self.card in "ge" and self.m != 1.0 else ""

        def text(tree: Node) -> str:
            return render_expr(_renumber(tree, number), "ngspice", lambda n: controls.get(n, n))
        if isinstance(self.tree, Call) and self.tree.func == TABLE:
            inner, *pts = self.tree.args
            vals = [("-" if p.value < 0 else "") + number(abs(p.value)) for p in pts]
            pairs = " ".join(f"({a}, {b})" for a, b in zip(vals[0::2], vals[1::2]))
            return f"{out} TABLE {{{text(inner)}}} = {pairs}{m}"
        body = text(self.tree)
        if self.card == "b":
            keys = [f"{k}={number(getattr(self, k))}" for k in ("tc1", "tc2", "dtemp", "m")
                    if getattr(self, k) != (1.0 if k == "m" else 0.0)]
            keys += [f"temp={number(self.temp)}"] if self.temp is not None else []
            keys += ["reciproctc=1"] if self.reciproctc else []
            return " ".join([f"{out} {self.kind.upper()}={{{body}}}", *keys])
        return f"{out} VALUE={{{body}}}{m}"

    def factor(self, circuit_temp: float) -> float:
        """The temperature factor times ``m`` at the circuit temperature [°C]."""
        # ngspice 39 (asrcload.c): ΔT from 300.15 K, not TNOM; an instance temp= wins
        # over dtemp=; m scales V= as well as I= (checked live)
        t = circuit_temp + self.dtemp if self.temp is None else self.temp
        d = t - 27.0
        f = 1.0 + self.tc1 * d + self.tc2 * d * d
        return (1.0 / f if self.reciproctc else f) * self.m

    def stamp(self, s: el.Stamper) -> None:
        """Only the incidence of a V= source's branch: the expression is the device's."""
        if self.kind == "v":
            el._incidence(s, s.node(self.nodes[0]), s.node(self.nodes[1]),
                          s.branch(self.name))


class _Controls:
    """Collects the controls of one expression, in order of first appearance."""

    def __init__(self, text: str, nodes_of, rename, near: Token, expr_loc):
        self.text, self.nodes_of, self.rename, self.near = text, nodes_of, rename, near
        self.expr_loc = expr_loc
        self.index: dict[tuple[str, str], int] = {}
        self.terms: list[Control] = []

    def name(self, quantity: str, arg: str, offset: int) -> Name | None:
        """The variable of ``v(arg)`` or ``i(arg)`` (``None``: the ground node)."""
        if quantity == "v":
            arg = self.nodes_of([_node_token(self.near, arg)])[0]
            if arg == el.GROUND:
                return None
        else:
            arg = self.rename(arg)
        key = (quantity, arg if quantity == "v" else arg.lower())
        if key not in self.index:
            self.index[key] = len(self.terms)
            self.terms.append(Control(quantity, (arg,), 1.0,
                                      self.expr_loc(self.near, offset)))
        return Name(f"#{self.index[key]}", offset)


def _renumber(tree: Node, number: Callable[[float], str]) -> Node:
    """``tree`` with its numbers as ``number`` writes them (a writer's own format)."""
    if isinstance(tree, Num):
        return Name(number(tree.value), tree.offset) if tree.value >= 0 else \
            Neg(Name(number(-tree.value), tree.offset), tree.offset)
    if isinstance(tree, Neg):
        return Neg(_renumber(tree.operand, number), tree.offset)
    if isinstance(tree, BinOp):
        return BinOp(tree.op, _renumber(tree.left, number), _renumber(tree.right, number),
                     tree.offset)
    if isinstance(tree, Call):
        return Call(tree.func, tuple(_renumber(a, number) for a in tree.args), tree.offset)
    return tree


def _arg_name(a: Node, text: str) -> str:
    import re

    if isinstance(a, Name):
        return a.name
    if isinstance(a, Num):  # a numeric node name, as written
        return re.compile(r"[0-9A-Za-z_.]+").match(text, a.offset).group(0).lower()
    raise ExprError("v() and i() take node or element names, not an expression",
                    getattr(a, "offset", 0))


def _const(node: Node) -> bool:
    return not any(isinstance(n, Name) for n in walk(node))


def _fold(node: Node) -> Node:
    """A subtree without variables → its number, with the B-source semantics."""
    if isinstance(node, Num) or not _const(node):
        return node
    import numpy as np

    from .expr_array import evaluate_array
    value = float(evaluate_array(node, {}, array_functions()))
    if not np.isfinite(value):
        raise ExprError("this constant part of the expression is not a finite number "
                        "(ngspice 39 stops: 'out of range')", getattr(node, "offset", 0))
    return Num(value, getattr(node, "offset", 0))


def normalise(tree: Node, text: str, lookup, ctl: _Controls) -> Node:
    """The B-source tree of a parsed expression (see the module docstring)."""
    def go(n: Node) -> Node:
        if isinstance(n, Num):
            return n
        if isinstance(n, Name):
            if n.name in _TIME_NAMES:
                return Name(_TIME_NAMES[n.name], n.offset)
            if n.name == "hertz":
                raise ExprError(HERTZ, n.offset)
            return Num(lookup(n.name, n.offset), n.offset)  # a .param
        if isinstance(n, Neg):
            return _fold(Neg(go(n.operand), n.offset))
        if isinstance(n, BinOp):
            left, right = go(n.left), go(n.right)
            if n.op == "**":  # ngspice: a^b is pow(a, b) = |a|^b
                return _fold(Call("pow", (left, right), n.offset))
            return _fold(BinOp(n.op, left, right, n.offset))
        assert isinstance(n, Call)
        if n.func in ("v", "i"):
            if n.func == "i" and len(n.args) != 1:
                raise ExprError(f"i() takes one element name, got {len(n.args)}", n.offset)
            if n.func == "v" and len(n.args) not in (1, 2):
                raise ExprError(f"v() takes one or two nodes, got {len(n.args)}", n.offset)
            p, *q = [ctl.name(n.func, _arg_name(a, text), n.offset) for a in n.args]
            m = q[0] if q else None
            if m is None:
                return p if p is not None else Num(0.0, n.offset)
            return Neg(m, n.offset) if p is None else BinOp("-", p, m, n.offset)
        if n.func == TABLE:  # built by table_tree (its points numbers already)
            return _fold(Call(TABLE, (go(n.args[0]), *n.args[1:]), n.offset))
        if n.func in REFUSED_FUNCTIONS:
            raise ExprError(REFUSED_FUNCTIONS[n.func], n.offset)
        if n.func not in B_FUNCTIONS:
            raise ExprError(f"unknown function '{n.func}' in a behavioural source (ngspice "
                            f"39 has: {', '.join(sorted(set(B_FUNCTIONS) - {'ternary_fcn'}))})",
                            n.offset)
        arity = B_FUNCTIONS[n.func]
        args = tuple(go(a) for a in n.args)
        if arity is not None and len(args) != arity:
            raise ExprError(f"{n.func}() takes {arity} argument(s), got {len(args)}", n.offset)
        if n.func == "pwl":
            _check_pwl(args, n.offset)
        if n.func == "ternary_fcn" and isinstance(args[0], Num):  # ngspice's mkb folds it
            return args[1] if args[0].value != 0 else args[2]
        return _fold(Call(n.func, args, n.offset))

    return go(tree)


def _check_pwl(args: tuple[Node, ...], offset: int) -> None:
    pts = args[1:]
    if len(pts) < 4 or len(pts) % 2:
        raise ExprError(f"pwl(x, x1, y1, x2, y2, ...) needs at least two (x, y) points, "
                        f"got {len(pts)} numbers", offset)
    bad = next((p for p in pts if not isinstance(p, Num)), None)
    if bad is not None:
        raise ExprError("the pwl() points must be constants (ngspice 39: 'a const list')",
                        getattr(bad, "offset", offset))
    xs = [p.value for p in pts[0::2]]
    if any(b <= a for a, b in zip(xs, xs[1:])):
        raise ExprError("the pwl() x values must increase", offset)


def make(kind: str, text: str, tree: Node, *, name: str, out_nodes: tuple[str, ...],
         lookup, nodes_of, rename, near: Token, expr_loc, loc: SourceLoc, path: str,
         card: str, **params) -> Behavioural:
    """The :class:`Behavioural` element of a parsed expression (raises ExprError)."""
    ctl = _Controls(text, nodes_of, rename, near, expr_loc)
    b_tree = normalise(tree, text, lookup, ctl)
    derivs = tuple(derivative(b_tree, f"#{k}") for k in range(len(ctl.terms)))
    ctrl_nodes = tuple(dict.fromkeys(c.args[0] for c in ctl.terms
                                     if c.quantity == "v" and c.args[0] != el.GROUND))
    return Behavioural(name=name, nodes=out_nodes + ctrl_nodes, loc=loc, scope=path,
                       kind=kind, tree=b_tree, derivatives=derivs, terms=tuple(ctl.terms),
                       text=text, card=card, **params)


def build_b(tokens: list[Token], name: str, nodes_of, scope, loc: SourceLoc, path: str,
            rename: Callable[[str], str], expr_loc) -> Behavioural:
    """Build a ``B`` card (``scope.fail`` records a located error and aborts it)."""
    if len(tokens) < 5 or tokens[3].lower not in ("v", "i") or tokens[4].text != "=":
        at = tokens[3].loc if len(tokens) > 3 else tokens[-1].loc
        scope.fail(at, f"{tokens[0].text}: write {tokens[0].text} n+ n- V={{expr}} or "
                   "I={expr}")
    out_nodes = nodes_of(tokens[1:3])
    kind = tokens[3].lower
    rest = tokens[5:]
    # the expression runs to the first `key =` of an instance parameter (v=expr without
    # braces is several tokens)
    end = next((i for i in range(len(rest) - 1) if _is_key(rest, i)), len(rest))
    body, extra = rest[:end], rest[end:]
    if not body:
        scope.fail(tokens[4].loc, f"{tokens[0].text}: {tokens[3].text}= needs an expression")
    if len(body) == 1 and body[0].kind == "expr":
        etok, text = body[0], body[0].text
    else:  # unbraced: the source text from the first to the last token
        line, c0 = body[0].loc.text, body[0].loc.col - 1  # columns are 1-based
        last = body[-1]
        c1 = last.loc.col - 1 + len(last.text) + (2 if last.kind == "expr" else 0)
        text = line[c0:c1] if last.loc.line == body[0].loc.line else \
            " ".join(t.text for t in body)
        etok = Token(text, "word", body[0].loc)
    params: dict[str, Any] = {}
    i = 0
    while i < len(extra):  # key = value pairs
        key = extra[i]
        if (key.lower not in INSTANCE_PARAMS or i + 2 >= len(extra)
                or extra[i + 1].text != "="):
            scope.fail(key.loc, f"{tokens[0].text}: unexpected '{key.text}' (instance "
                       f"parameters: {', '.join(INSTANCE_PARAMS)}, m)")
        v = scope.value(extra[i + 2], f"{tokens[0].text} parameter '{key.lower}'")[0]
        params[key.lower] = (v != 0) if key.lower == "reciproctc" else v
        i += 3
    if "temp" in params and params.get("dtemp"):
        scope.sink.warning(tokens[0].loc, f"{tokens[0].text}: instance temp= given, dtemp= "
                           "ignored (as ngspice 39)")
    try:
        tree = parse_expr(text)
        if scope.funcs:
            from . import funcs
            if funcs.uses(tree, scope.funcs):
                tree = funcs.expand(tree, scope.funcs)
        return make(kind, text, tree, name=name, out_nodes=out_nodes, lookup=scope.lookup,
                    nodes_of=nodes_of, rename=rename, near=etok, expr_loc=expr_loc, loc=loc,
                    path=path, card="b", **params)
    except ExprError as exc:
        scope.fail(expr_loc(etok, exc.offset), f"{tokens[0].text} {tokens[3].text}=: {exc}")
    raise AssertionError  # pragma: no cover - scope.fail raised


def _is_key(toks: list[Token], i: int) -> bool:
    """Whether ``toks[i]`` starts a ``key = value`` (not part of ``==``, ``<=`` …)."""
    t, eq = toks[i], toks[i + 1]
    if eq.text != "=" or t.kind != "word" or not t.text.isidentifier():
        return False
    if i + 2 < len(toks) and toks[i + 2].text == "=":
        return False
    before = eq.loc.text[eq.loc.col - 2:eq.loc.col - 1] if eq.loc.col > 1 else ""
    return before not in ("<", ">", "!", "=")


def poly_tree(coefs: list[float], controls: list[Node]) -> Node:
    """SPICE's POLY(n) polynomial: p0 + Σ p_i x_i + Σ_{i≤j} p_ij x_i x_j + …, the terms
    of each degree in SPICE2's order (checked live: POLY(2) p3..p5 are x1², x1·x2, x2²)."""
    from itertools import combinations_with_replacement

    terms: list[tuple[int, ...]] = [()]
    degree = 1
    while len(terms) < len(coefs):
        terms.extend(combinations_with_replacement(range(len(controls)), degree))
        degree += 1
    out: Node = Num(coefs[0], 0)
    for p, combo in zip(coefs[1:], terms[1:]):
        if p == 0:
            continue
        t: Node = Num(p, 0)
        for j in combo:
            t = BinOp("*", t, controls[j], 0)
        out = BinOp("+", out, t, 0)
    return out


def table_tree(expr: Node, xs: list[float], ys: list[float]) -> Node:
    """E/G ``TABLE``: ``#table(expr, x1, y1, …, xn, yn)``, the table with ngspice 39's
    rounded corners and flat ends (:mod:`circuits.table`); one pair is the constant y1
    (inpcom.c then makes the card a voltage source, the expression unread)."""
    if len(xs) == 1:
        return Num(ys[0], 0)
    pts = [v for xy in zip(xs, ys) for v in xy]
    return Call(TABLE, (expr, *(Num(v, 0) for v in pts)), 0)
