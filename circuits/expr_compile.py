"""B-source trees compiled to one Python function of scalars: :func:`compile_trees`.

A behavioural source's value and its exact partial derivatives (the trees of
:mod:`circuits.expr_diff`) are evaluated at every Newton iteration.  Walking the trees
with :func:`circuits.expr_array.evaluate_array` costs numpy's per-call overhead at every
node, which dominates a circuit with a few sources; here the trees are written once as
the source text of one function (shared subtrees computed once, ``math`` on floats) and
``compile()``-d.

The numbers are the tree evaluator's, with its rules:

* every operation is the one :func:`~circuits.expr_array.evaluate_array` applies with
  :func:`circuits.behavioural.array_functions` (``pow(a, b) = |a|^b``, ``u(0) = 0.5``, a
  tie of ``min``/``max``, ``pwl``'s segment search and its extended end segments);
  IEEE-exact operations (``+ − × ÷``, ``sqrt``, comparisons, ``pwl``, ``floor`` …) give
  the same bits, the transcendental functions are the C library's (correctly rounded in
  most cases) where numpy may use its own SIMD versions (within 2 ulp on AVX-512);
* the tree evaluator makes a result NaN when any value it computes is not finite (a
  division by zero, ``sqrt`` of a negative number, an overflow), except in the branch of
  ``?:`` not taken.  The compiled function never decides that itself: where a value is
  not finite, or ``math`` raises, it returns ``None`` and the caller evaluates the trees
  (the one implementation of those rules).  A value that is not finite can only be made
  finite again by a few operations (``1/inf``, ``tanh(inf)``, a comparison …); their
  operands and the results are tested (``t - t`` is nonzero only for ±inf and NaN).
"""
from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass
from typing import Any, Callable, Sequence

from .behavioural import PT_FUDGE
from .errors import CircuitError
from .expr import CONSTANTS, BinOp, Call, Name, Neg, Node, Num

__all__ = ["Compiled", "compile_trees"]

#: math functions of one argument: name in the tree → name in the generated code
_MATH1 = {"sqrt": "sqrt", "exp": "exp", "ln": "log", "log": "log", "log10": "log10",
          "sin": "sin", "cos": "cos", "tan": "tan", "atan": "atan", "sinh": "sinh",
          "cosh": "cosh", "tanh": "tanh", "asin": "asin", "acos": "acos",
          "asinh": "asinh", "acosh": "acosh", "atanh": "atanh"}
#: functions that keep a value that is not finite not finite, or raise on it: their
#: argument needs no test (every other function's does)
_PROPAGATE = frozenset({"sqrt", "ln", "log", "log10", "abs", "sin", "cos", "tan", "sinh",
                        "cosh", "asin", "acos", "asinh", "acosh", "atanh"})
_COMPARE = {"==", "!=", "<", "<=", ">", ">="}
#: one-argument forms written inline ({a} the argument)
_INLINE1 = {
    "abs": "abs({a})",
    "sgn": "(1.0 if {a} > 0.0 else (-1.0 if {a} < 0.0 else 0.0))",
    "u": "(1.0 if {a} > 0.0 else (0.0 if {a} < 0.0 else 0.5))",
    "uramp": "(0.0 if {a} < 0.0 else {a})",
    "u2": "(0.0 if {a} < 0.0 else (1.0 if {a} > 1.0 else {a}))",
    # numpy's floor/ceil/rint keep the sign of a zero result (the argument's)
    "floor": "copysign(float(floor({a})), {a})",
    "ceil": "copysign(float(ceil({a})), {a})",
    "nint": "copysign(float(round({a})), {a})",
    "eq0": "(1.0 if {a} == 0.0 else 0.0)", "ne0": "(1.0 if {a} != 0.0 else 0.0)",
    "gt0": "(1.0 if {a} > 0.0 else 0.0)", "lt0": "(1.0 if {a} < 0.0 else 0.0)",
    "ge0": "(1.0 if {a} >= 0.0 else 0.0)", "le0": "(1.0 if {a} <= 0.0 else 0.0)",
}


class _NotCompilable(CircuitError, ValueError):
    """A tree this module does not write (the tree evaluator takes it)."""


@dataclass(frozen=True)
class Compiled:
    """The compiled trees.

    Attributes
    ----------
    function : callable
        ``function(x0, …, x(k−1), time, temper)`` → tuple of the trees' values (floats),
        or ``None`` where the tree evaluator must decide (see the module).
    names : tuple of str
        The variables, in the order of the arguments (``#0`` …, ``time``, ``temper``).
    source : str
        The generated text (for reading and for tests).
    """

    function: Callable[..., tuple[float, ...] | None]
    names: tuple[str, ...]
    source: str


def _pwl_function(xs: tuple[float, ...], ys: tuple[float, ...], slope: bool):
    """pwl(x, …) (or its slope) as :func:`circuits.behavioural.array_functions` computes
    it: the segment whose left end is the last point ≤ x, the end segments extended."""
    last = len(xs) - 2
    slopes = tuple((ys[k + 1] - ys[k]) / (xs[k + 1] - xs[k]) for k in range(last + 1))

    if slope:
        def pwl_slope(x: float) -> float:
            k = bisect_right(xs, x) - 1
            return slopes[0 if k < 0 else (last if k > last else k)]
        return pwl_slope

    def pwl(x: float) -> float:
        k = bisect_right(xs, x) - 1
        k = 0 if k < 0 else (last if k > last else k)
        return ys[k] + slopes[k] * (x - xs[k])
    return pwl


class _Writer:
    """Writes the trees as straight-line code, one temporary per distinct subtree."""

    def __init__(self, variables: dict[str, str]):
        self.variables = variables
        self.lines: list[str] = []
        self.namespace: dict[str, Any] = {}
        self.scopes: list[dict[Any, str]] = [{}]
        self.count = 0
        self.keys: dict[int, Any] = {}
        self.checked: list[set[str]] = [set(variables.values())]

    def key(self, node: Node) -> Any:
        """A key equal for equal subtrees (offsets ignored, -0.0 apart from 0.0)."""
        k = self.keys.get(id(node))
        if k is None:
            if isinstance(node, Num):
                k = ("n", node.value, math.copysign(1.0, node.value))
            elif isinstance(node, Name):
                k = ("v", node.name)
            elif isinstance(node, Neg):
                k = ("-", self.key(node.operand))
            elif isinstance(node, BinOp):
                k = (node.op, self.key(node.left), self.key(node.right))
            else:
                k = ("f", node.func, *(self.key(a) for a in node.args))
            self.keys[id(node)] = k
        return k

    def line(self, text: str, depth: int) -> None:
        self.lines.append("    " * depth + text)

    def temp(self, expr: str, depth: int) -> str:
        name = f"t{self.count}"
        self.count += 1
        self.line(f"{name} = {expr}", depth)
        return name

    def finite(self, atom: str, depth: int) -> None:
        """Return None unless ``atom`` is finite (once per atom and scope)."""
        if atom[0] == "(" or atom[0].isdigit() or any(atom in s for s in self.checked):
            return
        self.line(f"if {atom} - {atom}: return None", depth)
        self.checked[-1].add(atom)

    def const(self, value: Any) -> str:
        name = f"c{len(self.namespace)}"
        self.namespace[name] = value
        return name

    def write(self, node: Node, depth: int) -> str:
        """The atom (a temporary, a variable or a number) holding ``node``'s value."""
        key = self.key(node)
        for scope in self.scopes:
            if key in scope:
                return scope[key]
        atom = self._write(node, depth)
        self.scopes[-1][key] = atom
        return atom

    def _write(self, node: Node, depth: int) -> str:
        if isinstance(node, Num):
            if not math.isfinite(node.value):
                raise _NotCompilable("a number that is not finite")
            return f"({node.value!r})"
        if isinstance(node, Name):
            if node.name in self.variables:
                return self.variables[node.name]
            if node.name in CONSTANTS:
                return f"({float(CONSTANTS[node.name])!r})"
            raise _NotCompilable(f"unknown variable {node.name}")
        if isinstance(node, Neg):
            return self.temp(f"-{self.write(node.operand, depth)}", depth)
        if isinstance(node, BinOp):
            a, b = self.write(node.left, depth), self.write(node.right, depth)
            if node.op in "+-*":
                return self.temp(f"{a} {node.op} {b}", depth)
            if node.op == "/":
                self.finite(b, depth)  # x/inf = 0
                # ngspice's PTdivide, as the tree evaluator's: the divisor moved off 0
                d = self.temp(f"({b} + {PT_FUDGE!r} if {b} >= 0.0 else {b} - {PT_FUDGE!r})",
                              depth)
                return self.temp(f"{a} / {d}", depth)
            if node.op == "**":  # the .param language's power (B trees use pow())
                self.finite(a, depth), self.finite(b, depth)
                return self.temp(f"pow({a}, {b})", depth)
            self.finite(a, depth), self.finite(b, depth)
            if node.op in _COMPARE:
                return self.temp(f"(1.0 if {a} {node.op} {b} else 0.0)", depth)
            if node.op in ("&&", "||"):
                word = "and" if node.op == "&&" else "or"
                return self.temp(f"(1.0 if ({a} != 0.0 {word} {b} != 0.0) else 0.0)", depth)
            raise _NotCompilable(f"operator {node.op}")
        assert isinstance(node, Call)
        f = node.func
        if f == "ternary_fcn" and len(node.args) == 3:
            return self._ternary(node, depth)
        if f in ("pwl", "pwl_derivative"):
            return self._pwl(node, depth)
        args = [self.write(a, depth) for a in node.args]
        if f not in _PROPAGATE:
            for a in args:
                self.finite(a, depth)
        if len(args) == 1 and f in _MATH1:
            return self.temp(f"{_MATH1[f]}({args[0]})", depth)
        if len(args) == 1 and f in _INLINE1:
            return self.temp(_INLINE1[f].format(a=args[0]), depth)
        if len(args) == 2 and f in ("min", "max"):
            a, b = args
            keep = (b, a) if f == "min" else (a, b)  # np.where(a > b, …) of array_functions
            return self.temp(f"({keep[0]} if {a} > {b} else {keep[1]})", depth)
        if len(args) == 2 and f == "pow":
            return self.temp(f"pow(abs({args[0]}), {args[1]})", depth)
        if len(args) == 2 and f == "pwr":  # sgn(a)·|a|^b + (a == 0 ? 0^b : 0)
            a, b = args
            s = self.temp(_INLINE1["sgn"].format(a=a), depth)
            return self.temp(f"{s} * pow(abs({a}), {b}) + (pow(0.0, {b}) if {a} == 0.0 "
                             "else 0.0)", depth)
        raise _NotCompilable(f"function {f}() with {len(args)} argument(s)")

    def _ternary(self, node: Call, depth: int) -> str:
        c, a, b = node.args
        cond = self.write(c, depth)
        self.finite(cond, depth)
        out = f"t{self.count}"
        self.count += 1
        self.line(f"if {cond} != 0.0:", depth)
        for branch, head in ((a, None), (b, "else:")):
            if head:
                self.line(head, depth)
            self.scopes.append({})
            self.checked.append(set())
            atom = self.write(branch, depth + 1)
            self.line(f"{out} = {atom}", depth + 1)
            self.scopes.pop()
            self.checked.pop()
        return out

    def _pwl(self, node: Call, depth: int) -> str:
        pts = node.args[1:]
        if len(pts) < 4 or len(pts) % 2 or not all(isinstance(p, Num) for p in pts):
            raise _NotCompilable("pwl() without constant points")
        vals = tuple(float(p.value) for p in pts)  # type: ignore[union-attr]
        fn = self.const(_pwl_function(vals[0::2], vals[1::2], node.func == "pwl_derivative"))
        x = self.write(node.args[0], depth)
        self.finite(x, depth)
        return self.temp(f"{fn}({x})", depth)


_GLOBALS = {name: getattr(math, name) for name in
            ("sqrt", "exp", "log", "log10", "sin", "cos", "tan", "atan", "sinh", "cosh",
             "tanh", "asin", "acos", "asinh", "acosh", "atanh", "floor", "ceil", "copysign",
             "pow")}


def compile_trees(trees: Sequence[Node], n_controls: int) -> Compiled | None:
    """One function computing all ``trees`` (a B source's value and derivatives).

    Parameters
    ----------
    trees : sequence of Node
        B-source trees (:func:`circuits.behavioural.normalise`) reading ``#0`` …
        ``#(n_controls − 1)``, ``time`` and ``temper``.
    n_controls : int

    Returns
    -------
    Compiled or None
        ``None`` for a tree this module does not write (one deeper than Python's
        recursion allows, a function outside the B-source language): the tree evaluator
        takes it.
    """
    names = tuple(f"#{k}" for k in range(n_controls)) + ("time", "temper")
    variables = {n: (f"x{k}" if n.startswith("#") else n) for k, n in enumerate(names)}
    w = _Writer(variables)
    try:
        atoms = [w.write(t, 2) for t in trees]
    except (_NotCompilable, RecursionError):
        return None
    args = ", ".join(variables[n] for n in names)
    checks = [f"        if {v} - {v}: return None" for v in variables.values()]
    outs = [f"        if {a} - {a}: return None" for a in dict.fromkeys(atoms)
            if not a.startswith("(")]
    ret = ", ".join(atoms) + ("," if len(atoms) == 1 else "")
    source = "\n".join([f"def compiled({args}):", "    try:", *checks, *w.lines, *outs,
                        f"        return ({ret})",
                        "    except (ArithmeticError, ValueError):", "        return None",
                        ""])
    namespace = dict(_GLOBALS, **w.namespace)
    exec(compile(source, "<b-source>", "exec"), namespace)  # noqa: S102 - our own text
    return Compiled(namespace["compiled"], names, source)
