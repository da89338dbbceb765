"""Exact values of a netlist's elements, as sympy numbers, for the exact immittance.

The parser keeps every value as a float (what the numerical layer needs) and the text of
its expression.  An exact solution needs the value as *typed*: ``1.5k`` is 1500,
``{1/c11}`` with ``.param c11=400`` is 1/400, not the float nearest to it.  This module
evaluates the same expression trees (:mod:`circuits.expr`) in exact arithmetic:

* a number literal is the decimal it was typed as: in an expression or a ``.param``
  its text is read exactly (digits, exponent, SPICE suffix).  An element's plain
  value (``R1 a b 1.5k``) is known as a float only; a float read from a decimal of at
  most 15 significant digits prints back (Python's shortest ``repr``) as exactly that
  decimal (15 ≤ DBL_DIG), so ``Rational(repr(x))`` recovers it.  One with 16 or more
  significant digits may not; it is taken as the float's own decimal, marked *inexact*;
* a name is a ``.param`` (its defining text, evaluated the same way, recursively) or a
  parameter of the subcircuit instance the element belongs to (the instance's text, else
  the definition's default, evaluated in the instance's own scope);
* ``+ - * / ^ **``, ``sqrt``, ``pow``, ``sqr``, ``abs``, ``exp``, ``ln``/``log`` and ``pi``
  stay exact (``sqrt(4055)`` is the algebraic number, not a float); any other function
  (``min``, ``nint``, comparisons, the ternary…) makes the value inexact.

Each exact value is checked against the parser's float (relative 1e-12): a value the
parser scaled further (an instance's ``m=``, a parameter override) or a scope this module
reads differently falls back to the float, marked inexact, never a wrong exact number.

sympy is imported inside the functions.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Callable

from . import elements as el
from .errors import CircuitError
from .expr import BinOp, Call, ExprError, Name, Neg, Num, parse_expr
from .netlist import Netlist
from .units import _NUMBER, scale_suffix

__all__ = ["ExactValue", "exact_values", "literal"]

#: Significant digits up to which a float's shortest repr is the decimal it was read from.
EXACT_DIGITS = 15
#: Relative agreement required between the exact value and the parser's float.
AGREEMENT = 1e-12


@dataclass(frozen=True)
class ExactValue:
    """One element's value in exact arithmetic.

    Attributes
    ----------
    value : sympy.Expr
        The value in SI units (a Rational when typed as decimals and ratios of them).
    exact : bool
        False when ``value`` is only the rational of the parser's float.
    reason : str
        Why it is inexact ("" when exact).
    """

    value: Any
    exact: bool = True
    reason: str = ""


#: SPICE scale suffixes as exact decimals (``circuits.units`` reads the same ones).
_SCALE = {None: "1", "f": "1e-15", "p": "1e-12", "n": "1e-9", "u": "1e-6", "m": "1e-3",
          "k": "1e3", "meg": "1e6", "g": "1e9", "t": "1e12", "mil": "25.4e-6"}


class _Inexact(CircuitError):
    """This value cannot be had exactly; the message says why."""


def literal(x: float) -> tuple[Any, bool]:
    """A number literal's exact value and whether it is exactly the typed decimal.

    Parameters
    ----------
    x : float
        The float the parser read.

    Returns
    -------
    (sympy.Rational, bool)
        ``Rational(repr(x))``, and True when ``repr(x)`` has at most
        :data:`EXACT_DIGITS` significant digits (then it is the typed decimal).
    """
    import sympy

    text = repr(float(x))
    mantissa = text.lower().split("e")[0].replace("-", "").replace(".", "").lstrip("0")
    return sympy.Rational(text), len(mantissa.rstrip("0")) <= EXACT_DIGITS


def exact_values(netlist: Netlist, elements=None,
                 symbol: Callable[[str], Any] | None = None) -> dict[str, ExactValue]:
    """Exact values of the elements that carry one (R, L, C, E, F, G, H, K gains).

    Parameters
    ----------
    netlist : Netlist
        Supplies the ``.param``s, instances and definitions the expressions read.
    elements : iterable of Element, optional
        Which elements (default: all of the netlist's).
    symbol : callable, optional
        Given, a global ``.param`` is not replaced by its value but by
        ``symbol(name)`` (a sympy Symbol): the value is then an expression of the
        parameters, checked against the float with the parameters' values put in.

    Returns
    -------
    dict
        Element key → :class:`ExactValue`.  A K coupling's value is its factor k; its
        inductances are those of its inductors' entries.
    """
    ev = _Evaluator(netlist, symbol)
    out: dict[str, ExactValue] = {}
    for e in netlist.elements if elements is None else elements:
        if isinstance(e, (el.TwoTerminal, el.Mutual, el.VCVS, el.VCCS, el.CCCS, el.CCVS)):
            out[e.key] = ev.element(e)
    return out


class _Evaluator:
    def __init__(self, netlist: Netlist, symbol: Callable[[str], Any] | None = None):
        self.symbol = symbol
        self.at: dict[Any, float] = {}  # symbol → its parameter's value, for the check
        self.globals = {p.name: p for p in netlist.params}
        self.instances = {i.name: i for i in netlist.instances}
        self.defaults = {s.name: dict(s.default_text) for s in netlist.subckts}
        self.memo: dict[tuple[str, str], Any] = {}

    def element(self, e: el.Element) -> ExactValue:
        import sympy

        x = float(e.value)
        try:
            if e.expr is None:
                value, ok = literal(x)
                if not ok:
                    raise _Inexact(f"{e.name}'s value has more than {EXACT_DIGITS} "
                                   "significant digits")
            else:
                value = self.text(e.expr, e.scope)
            got = complex(sympy.N(sympy.sympify(value).subs(self.at), 20))
            if got.imag != 0 or abs(got.real - x) > AGREEMENT * abs(x):
                raise _Inexact(f"{e.name}'s value is scaled beyond its expression "
                               "(m=, an override)")
        except (_Inexact, RecursionError, ExprError, TypeError, ValueError, ZeroDivisionError) \
                as exc:
            reason = str(exc) if isinstance(exc, _Inexact) else f"{e.name}'s value"
            return ExactValue(literal(x)[0], False, reason)
        return ExactValue(value)

    def text(self, text: str, scope: str) -> Any:
        text = text.strip().strip("{}'\"")
        tree = parse_expr(text)
        return _exact(tree, lambda name: self.name(name, scope), text)

    def name(self, name: str, scope: str) -> Any:
        key = (scope, name)
        if key not in self.memo:
            self.memo[key] = self._resolve(name, scope)
        return self.memo[key]

    def _resolve(self, name: str, scope: str) -> Any:
        while scope:  # the instance's parameters, then the enclosing instances', then globals
            inst = self.instances.get(scope)
            if inst is None:
                break
            given = dict(inst.param_text)
            if name in given:
                return self.text(given[name], inst.scope)
            default = self.defaults.get(inst.subckt, {})
            if name in default:
                return self.text(default[name], scope)
            scope = inst.scope
        p = self.globals.get(name)
        if p is None:
            raise _Inexact(f"'{name}' is not a parameter this evaluation can read")
        if self.symbol is not None:
            sym = self.symbol(name)
            self.at[sym] = p.value
            return sym
        return self.text(p.expr, "")


def _typed(text: str, at: int, x: float) -> Any | None:
    """The number literal at offset ``at`` of ``text`` read exactly, or None when it does
    not read back as the parser's float ``x``."""
    import sympy

    m = _NUMBER.match(text, at)
    if m is None:
        return None
    letters = re.match(r"[A-Za-z]*", text[m.end():]).group(0)  # as the expression lexer
    suffix = scale_suffix(m.group(0) + letters)
    value = sympy.Rational(m.group(0)) * sympy.Rational(_SCALE.get(suffix, "1"))
    return value if abs(float(value) - x) <= AGREEMENT * abs(x) else None


def _exact(node, lookup: Callable[[str], Any], text: str = "") -> Any:
    import sympy

    funcs = {"sqrt": sympy.sqrt, "exp": sympy.exp, "ln": sympy.log, "log": sympy.log,
             "abs": sympy.Abs, "sqr": lambda a: a * a, "pow": lambda a, b: a ** b}

    def r(n):
        if isinstance(n, Num):
            typed = _typed(text, n.offset, n.value) if text else None
            if typed is not None:
                return typed
            value, ok = literal(n.value)
            if not ok:
                raise _Inexact(f"the literal {n.value!r} has more than {EXACT_DIGITS} digits")
            return value
        if isinstance(n, Name):
            return sympy.pi if n.name == "pi" else lookup(n.name)
        if isinstance(n, Neg):
            return -r(n.operand)
        if isinstance(n, BinOp):
            a, b = r(n.left), r(n.right)
            if n.op == "+":
                return a + b
            if n.op == "-":
                return a - b
            if n.op == "*":
                return a * b
            if n.op == "/":
                if b == 0:
                    raise _Inexact("a division by zero")
                return a / b
            if n.op in ("^", "**"):
                return a ** b
            raise _Inexact(f"the operator '{n.op}' is not evaluated exactly")
        if isinstance(n, Call) and n.func in funcs:
            return funcs[n.func](*(r(a) for a in n.args))
        raise _Inexact(f"{getattr(n, 'func', '?')}() is not evaluated exactly")

    return r(node)

