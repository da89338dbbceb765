"""Symbolic derivatives of B-source expression trees (:mod:`circuits.expr` nodes).

The derivative of a behavioural source's expression with respect to one control is
itself a tree, built once when the circuit is read and evaluated at every Newton
iteration (compiled with the value into one function, :mod:`circuits.expr_compile`, or
vectorised by :func:`circuits.expr_array.evaluate_array` with
:func:`circuits.behavioural.array_functions`): the Jacobian is exact, no finite
differences.

The rules are ngspice 39's (``src/spicelib/parser/inpptree.c``, ``PTdifferentiate``),
including its choices where the function is not differentiable, all checked live
against ngspice's small-signal (AC) analysis:

* ``abs(u)' = sgn(u)·u'`` (0 at u = 0); ``sgn``, ``u``, ``floor``, ``ceil``, ``nint``,
  comparisons, ``&&``, ``||`` and ``!`` have derivative 0 everywhere;
* ``uramp(u)' = u(u)·u'`` (0.5 at u = 0, as ``u(0) = 0.5``);
* ``min(a, b)' = (a − b < 0 ? a' : b')`` and ``max(a, b)' = (a − b > 0 ? a' : b')``:
  on a tie the second argument's derivative;
* ``pwl(x, …)'`` is the slope of the segment that holds x, the right one at a corner,
  the first and last segments extended beyond the table;
* an E/G TABLE (:mod:`circuits.table`, rounded corners) has its exact slope, and that
  slope its curvature (piecewise constant);
* ``(c ? a : b)' = (c ? a' : b')``;
* ``pow(a, b)`` and ``a^b``/``a**b`` are ``|a|^b``: with b constant the derivative is
  ``b·pwr(a, b−1)·a'`` (signed), with a constant ``pow(a, b)·ln|a|·b'``, else
  ``pow(a, b)·(b·a'/a + b'·ln|a|)``; ``pwr(a, b) = sgn(a)·|a|^b`` likewise.

Constructors fold constants and drop zero terms (ngspice's ``mkb`` does the same, so
``0·x`` is 0 even where x would not be finite).  Controls are :class:`~circuits.expr.Name`
nodes whose name is given to :func:`derivative`.
"""
from __future__ import annotations

import math

from .expr import BinOp, Call, Name, Neg, Node, Num
from .table import CURVATURE, SLOPE, TABLE

__all__ = ["derivative", "has_name"]

_ZERO_DERIVATIVE = frozenset({"sgn", "u", "floor", "ceil", "nint", "eq0", "ne0", "gt0",
                              "lt0", "ge0", "le0", "pwl_derivative", CURVATURE})
_LOGICAL = frozenset({"==", "!=", "<", "<=", ">", ">=", "&&", "||"})


def _num(v: float) -> Num:
    return Num(float(v), 0)


def _is(n: Node, v: float) -> bool:
    return isinstance(n, Num) and n.value == v


def add(a: Node, b: Node) -> Node:
    if isinstance(a, Num) and isinstance(b, Num):
        return _num(a.value + b.value)
    if _is(a, 0.0):
        return b
    if _is(b, 0.0):
        return a
    return BinOp("+", a, b, 0)


def sub(a: Node, b: Node) -> Node:
    if isinstance(a, Num) and isinstance(b, Num):
        return _num(a.value - b.value)
    if _is(b, 0.0):
        return a
    if _is(a, 0.0):
        return neg(b)
    return BinOp("-", a, b, 0)


def mul(a: Node, b: Node) -> Node:
    if isinstance(a, Num) and isinstance(b, Num):
        return _num(a.value * b.value)
    if _is(a, 0.0) or _is(b, 0.0):
        return _num(0.0)
    if _is(a, 1.0):
        return b
    if _is(b, 1.0):
        return a
    return BinOp("*", a, b, 0)


def div(a: Node, b: Node) -> Node:
    if isinstance(a, Num) and isinstance(b, Num) and b.value != 0:
        return _num(a.value / b.value)
    if _is(a, 0.0):
        return a
    if _is(b, 1.0):
        return a
    return BinOp("/", a, b, 0)


def neg(a: Node) -> Node:
    if isinstance(a, Num):
        return _num(-a.value)
    if isinstance(a, Neg):
        return a.operand
    return Neg(a, 0)


def call(func: str, *args: Node) -> Node:
    return Call(func, tuple(args), 0)


def has_name(node: Node, name: str) -> bool:
    """True when ``node`` reads the variable ``name``."""
    from .expr import walk

    return any(isinstance(n, Name) and n.name == name for n in walk(node))


def _unary_slope(func: str, u: Node) -> Node:
    """d f(u) / du for the one-argument functions."""
    one = _num(1.0)
    sq = mul(u, u)
    if func == "abs":
        return call("sgn", u)
    if func == "acos":
        return div(_num(-1.0), call("sqrt", sub(one, sq)))
    if func == "acosh":
        return div(one, call("sqrt", sub(sq, one)))
    if func == "asin":
        return div(one, call("sqrt", sub(one, sq)))
    if func == "asinh":
        return div(one, call("sqrt", add(sq, one)))
    if func == "atan":
        return div(one, add(sq, one))
    if func == "atanh":
        return div(one, sub(one, sq))
    if func == "cos":
        return neg(call("sin", u))
    if func == "cosh":
        return call("sinh", u)
    if func == "exp":
        return call("exp", u)
    if func in ("ln", "log"):
        return div(one, u)
    if func == "log10":
        return div(_num(math.log10(math.e)), u)
    if func == "sin":
        return call("cos", u)
    if func == "sinh":
        return call("cosh", u)
    if func == "sqrt":
        return div(one, mul(_num(2.0), call("sqrt", u)))
    if func == "tan":
        t = call("tan", u)
        return add(one, mul(t, t))
    if func == "tanh":
        t = call("tanh", u)
        return sub(one, mul(t, t))
    if func == "uramp":
        return call("u", u)
    if func == "u2":
        return sub(call("u", u), call("u", sub(u, one)))
    raise ValueError(f"no derivative rule for {func}()")  # pragma: no cover - B_FUNCTIONS


def _power(func: str, a: Node, b: Node, da: Node, db: Node) -> Node:
    """pow(a, b) = |a|^b and pwr(a, b) = sgn(a)|a|^b, as ngspice 39 differentiates them."""
    other = "pwr" if func == "pow" else "pow"
    if isinstance(b, Num):
        return mul(mul(b, call(other, a, _num(b.value - 1.0))), da)
    whole = call(func, a, b)
    log_a = call("ln", call("abs", a))
    if isinstance(a, Num) and func == "pow":
        return mul(whole, mul(db, log_a))
    return mul(whole, add(mul(b, div(da, a)), mul(db, log_a)))


def derivative(node: Node, var: str) -> Node:
    """The tree of ``d node / d var`` (``var`` the name of a :class:`Name`), simplified.

    ``node`` must be a B-source tree (:func:`circuits.behavioural.normalise`): its
    powers written as ``pow()`` calls, its ``pwl`` points numbers.
    """
    if isinstance(node, Num):
        return _num(0.0)
    if isinstance(node, Name):
        return _num(1.0 if node.name == var else 0.0)
    if not has_name(node, var):
        return _num(0.0)
    if isinstance(node, Neg):
        return neg(derivative(node.operand, var))
    if isinstance(node, BinOp):
        if node.op in _LOGICAL:
            return _num(0.0)
        a, b = node.left, node.right
        da, db = derivative(a, var), derivative(b, var)
        if node.op == "+":
            return add(da, db)
        if node.op == "-":
            return sub(da, db)
        if node.op == "*":
            return add(mul(da, b), mul(a, db))
        if node.op == "/":
            return div(sub(mul(da, b), mul(a, db)), mul(b, b))
        return _power("pow", a, b, da, db)  # '**' (normalised away; kept for safety)
    assert isinstance(node, Call)
    f, args = node.func, node.args
    if f in _ZERO_DERIVATIVE:
        return _num(0.0)
    if f == "ternary_fcn":
        c, a, b = args
        return call("ternary_fcn", c, derivative(a, var), derivative(b, var))
    if f in ("min", "max"):
        a, b = args
        test = call("lt0" if f == "min" else "gt0", sub(a, b))
        return call("ternary_fcn", test, derivative(a, var), derivative(b, var))
    if f in ("pow", "pwr"):
        a, b = args
        return _power(f, a, b, derivative(a, var), derivative(b, var))
    if f == "pwl":
        return mul(call("pwl_derivative", *args), derivative(args[0], var))
    if f in (TABLE, SLOPE):
        return mul(call(SLOPE if f == TABLE else CURVATURE, *args), derivative(args[0], var))
    (u,) = args
    return mul(_unary_slope(f, u), derivative(u, var))
