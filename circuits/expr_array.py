"""Expressions evaluated for many designs at once (numpy): :func:`evaluate_array`.

The same trees and the same operations in the same order as
:func:`circuits.expr.evaluate`; numpy is imported only when an array is evaluated, so
reading netlists does not load it.  Re-exported by :mod:`circuits.expr`.
"""
from __future__ import annotations

from functools import cache
from typing import TYPE_CHECKING, Any, Callable, Mapping

from .expr import (
    CONSTANTS,
    FUNCTIONS,
    LOGICAL,
    BinOp,
    Call,
    ExprError,
    Name,
    Neg,
    Node,
    Num,
    _mapping_lookup,
)

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import ArrayLike

@cache
def _array_functions() -> dict[str, Callable[..., Any]]:
    """numpy twins of :data:`FUNCTIONS` (numpy is imported here, not with the module,
    so that reading netlists does not load it)."""
    import numpy as np

    def py_min(a, b):  # Python's min(a, b) keeps a unless b < a (so min(0.0, -0.0) is 0.0)
        return np.where(b < a, b, a)

    def py_max(a, b):
        return np.where(b > a, b, a)

    table = {"sqrt": np.sqrt, "exp": np.exp, "ln": np.log, "log": np.log, "log10": np.log10,
             "abs": np.abs, "sin": np.sin, "cos": np.cos, "tan": np.tan, "atan": np.arctan,
             "sinh": np.sinh, "cosh": np.cosh, "tanh": np.tanh, "pow": np.power,
             "min": py_min, "max": py_max, "sgn": np.sign, "int": np.trunc, "nint": np.rint,
             "floor": np.floor, "ceil": np.ceil, "asin": np.arcsin, "acos": np.arccos,
             "arctan": np.arctan, "asinh": np.arcsinh, "acosh": np.arccosh,
             "atanh": np.arctanh, "pwr": lambda x, y: np.power(np.abs(x), y),
             "sqr": lambda x: x * x,
             "ternary_fcn": lambda c, a, b: np.where(c != 0, a, b)}
    assert table.keys() == FUNCTIONS.keys()  # a new scalar function needs its twin here
    return table


def evaluate_array(node: Node,
                   env: Mapping[str, ArrayLike] | Callable[[str, int], ArrayLike],
                   functions: Mapping[str, tuple[Callable[..., Any], int]] | None = None
                   ) -> np.ndarray:
    """Evaluate an expression tree for many designs at once.

    The same operations in the same order as :func:`evaluate`, on numpy arrays
    that broadcast against each other.  Where :func:`evaluate` would raise for
    a design (division by zero, ``sqrt`` of a negative number, an overflow, a
    non-finite intermediate value), that design's result is NaN instead: a
    non-finite value anywhere makes the rest of its evaluation NaN, even
    through operations that would map it back to a finite number
    (``pow(nan, 0)``, ``1/inf``).

    Parameters
    ----------
    node : Node
        Tree from :func:`parse_expr`.
    env : mapping or callable
        Parameter values by lower-case name, or ``lookup(name, offset)``; each
        value is a float or an array (one entry per design).
    functions : mapping, optional
        Further functions, name → (numpy callable, arity or ``None`` for any number):
        the vector functions of output expressions
        (:func:`circuits.outexpr.vector_functions`), the B-source functions
        (:func:`circuits.behavioural.array_functions`).  They take precedence over
        :data:`FUNCTIONS` of the same name.

    Returns
    -------
    numpy.ndarray
        Float array of the broadcast shape of the values read (0-d when all are
        scalars); NaN for the designs that :func:`evaluate` would refuse.

    Raises
    ------
    ExprError
        For errors that do not depend on the values: an unknown function, a
        wrong number of arguments, an undefined parameter.
    """
    import numpy as np

    lookup = env if callable(env) else _mapping_lookup(env)
    with np.errstate(all="ignore"):  # invalid designs become NaN, silently
        out = np.asarray(_eval_array(node, lookup, functions or {}))
        return out if np.iscomplexobj(out) else out.astype(float)


def _clean(result: Any, *inputs: Any) -> Any:
    """``result`` with NaN wherever it or an input is not finite.

    Inputs are already clean (finite or NaN), so only their NaNs need carrying.
    """
    import numpy as np

    result = np.asarray(result)
    if not np.iscomplexobj(result):  # complex: a complex step, kept as it is
        result = result.astype(float)
    bad = ~np.isfinite(result)
    for a in inputs:
        bad = bad | np.isnan(a)
    return np.where(bad, np.nan, result) if bad.any() else result


def _eval_array(node: Node, lookup: Callable[[str, int], Any],
                extra: Mapping[str, tuple[Callable[..., Any], int]]) -> Any:
    import numpy as np

    if isinstance(node, Num):
        return np.asarray(node.value)
    if isinstance(node, Name):
        if node.name in CONSTANTS:
            return np.asarray(CONSTANTS[node.name])
        return _clean(lookup(node.name, node.offset))
    if isinstance(node, Neg):
        return -_eval_array(node.operand, lookup, extra)
    if isinstance(node, Call) and node.func in extra:
        fn, arity = extra[node.func]
        if arity is not None and len(node.args) != arity:  # None: any number (pwl)
            raise ExprError(f"{node.func}() takes {arity} argument(s), got {len(node.args)}",
                            node.offset)
        args = [_eval_array(a, lookup, extra) for a in node.args]
        return _clean(fn(*args), *args)
    if isinstance(node, Call):
        if node.func not in FUNCTIONS:
            known = ", ".join(sorted(FUNCTIONS))
            raise ExprError(f"unknown function '{node.func}' (known: {known})", node.offset)
        arity = FUNCTIONS[node.func][1]
        if len(node.args) != arity:
            raise ExprError(f"{node.func}() takes {arity} argument(s), got {len(node.args)}",
                            node.offset)
        args = [_eval_array(a, lookup, extra) for a in node.args]
        if node.func == "ternary_fcn":  # a NaN in the branch not taken does not matter
            return _clean(_array_functions()[node.func](*args), args[0])
        return _clean(_array_functions()[node.func](*args), *args)
    spine = []  # the left spine of a long chain, in a loop as in _eval
    while isinstance(node, BinOp):
        spine.append(node)
        node = node.left
    acc = _eval_array(node, lookup, extra)
    for op in reversed(spine):
        right = _eval_array(op.right, lookup, extra)
        if op.op == "+":
            result = acc + right
        elif op.op == "-":
            result = acc - right
        elif op.op == "*":
            result = acc * right
        elif op.op == "/":  # a B source's division (``extra["/"]``) is ngspice's own
            result = extra["/"][0](acc, right) if "/" in extra else acc / right
        elif op.op in LOGICAL:
            result = LOGICAL[op.op](acc, right).astype(float)
        else:
            result = np.power(acc, right)
        acc = _clean(result, acc, right)
    return acc
