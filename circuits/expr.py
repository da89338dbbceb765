"""Safe arithmetic for ``.param`` and ``{expression}`` values (no Python ``eval``).

Grammar (precedence low → high)::

    expr   := or ('?' expr ':' expr)?              (ngspice's ternary_fcn(c, a, b))
    or     := and ('||' and)*
    and    := cmp ('&&' cmp)*
    cmp    := sum (('==' | '!=' | '<' | '<=' | '>' | '>=') sum)?   (1 or 0)
    sum    := term (('+' | '-') term)*
    term   := unary (('*' | '/') unary)*
    unary  := ('+' | '-' | '!') unary | power      (!x is x == 0)
    power  := atom (('**' | '^') signed)?       (no chains: a^b^c is an error)
    signed := ('+' | '-') signed | atom
    atom   := NUMBER | NAME | NAME '(' expr (',' expr)* ')' | '(' expr ')'

A sign binds looser than a power (``-2^2`` is -4) and tighter than ``*`` and
``/``, as in ngspice 39.  ``a^b^c`` is rejected rather than given a meaning:
ngspice 39 evaluates it as ``(a^b)^c``, mathematics as ``a^(b^c)``, and a file
must compute the same in both programs; parentheses say which is meant.

Numbers take SPICE suffixes (``15k``, ``1meg``), except ``mil``: ngspice 39
reads ``2mil`` inside ``.param`` values and ``{expressions}`` as 2 milli, not
2 thousandths of an inch, so it is an error there.  Names are case-insensitive.
The constant ``pi`` and the functions in :data:`FUNCTIONS` are built in.
:func:`evaluate_array` evaluates the same trees for many designs at once (numpy).
Parentheses, signs and powers may nest at most :data:`MAX_NESTING` levels, so
no input can exhaust Python's recursion limit; long chains such as
``a+b+c+...`` are evaluated iteratively and have no length limit.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Callable, Iterator, Literal, Mapping, Union

from .errors import CircuitError
from .units import FLOAT_RANGE, ValueSyntaxError, parse_value, scale_suffix

FUNCTIONS: dict[str, tuple[Callable[..., float], int]] = {
    "sqrt": (math.sqrt, 1), "exp": (math.exp, 1), "ln": (math.log, 1), "log": (math.log, 1),
    "log10": (math.log10, 1), "abs": (abs, 1), "sin": (math.sin, 1), "cos": (math.cos, 1),
    "tan": (math.tan, 1), "atan": (math.atan, 1), "sinh": (math.sinh, 1),
    "cosh": (math.cosh, 1), "tanh": (math.tanh, 1), "pow": (math.pow, 2),
    "min": (min, 2), "max": (max, 2),
    # ngspice 39's numparam functions (values checked against ngspice itself): int
    # truncates, nint rounds half to even, pwr(x, y) = |x|^y, sqr(x) = x²
    "sgn": (lambda x: float((x > 0) - (x < 0)), 1), "int": (lambda x: float(math.trunc(x)), 1),
    "nint": (lambda x: float(round(x)), 1), "floor": (lambda x: float(math.floor(x)), 1),
    "ceil": (lambda x: float(math.ceil(x)), 1), "asin": (math.asin, 1), "acos": (math.acos, 1),
    "arctan": (math.atan, 1), "asinh": (math.asinh, 1), "acosh": (math.acosh, 1),
    "atanh": (math.atanh, 1), "pwr": (lambda x, y: math.pow(abs(x), y), 2),
    "sqr": (lambda x: x * x, 1),
    "ternary_fcn": (lambda c, a, b: a if c else b, 3),
}
#: Comparison and logical operators: their value is 1.0 (true) or 0.0.
LOGICAL = {"==": lambda a, b: a == b, "!=": lambda a, b: a != b, "<": lambda a, b: a < b,
           "<=": lambda a, b: a <= b, ">": lambda a, b: a > b, ">=": lambda a, b: a >= b,
           "&&": lambda a, b: (a != 0) & (b != 0), "||": lambda a, b: (a != 0) | (b != 0)}
CONSTANTS = {"pi": math.pi}
MAX_NESTING = 50
MIL_IN_EXPRESSION = ("'{text}': ngspice 39 reads 'mil' as milli inside .param values and "
                     "{{expressions}}; write the value in metres (1mil = 25.4u)")


class ExprError(CircuitError, ValueError):
    """A malformed or unevaluable expression; ``offset`` is 0-based in the text."""

    def __init__(self, message: str, offset: int = 0):
        super().__init__(message)
        self.offset = offset


class NotReal(ExprError):
    """The value is not a real number (``log10(-1)``, ``sqrt(-4)``, ``ln(0)``): ngspice 39
    makes it nan or ±inf and stops only where an element uses it (checked live)."""


@dataclass(frozen=True)
class Num:
    value: float
    offset: int


@dataclass(frozen=True)
class Name:
    name: str
    offset: int


@dataclass(frozen=True)
class Call:
    func: str
    args: tuple["Node", ...]
    offset: int


@dataclass(frozen=True)
class BinOp:
    op: str
    left: "Node"
    right: "Node"
    offset: int


@dataclass(frozen=True)
class Neg:
    operand: "Node"
    offset: int


Node = Union[Num, Name, Call, BinOp, Neg]

_TOKEN = re.compile(r"""
    (?P<ws>\s+)
  | (?P<num>(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?[a-zA-Z]*)
  | (?P<name>[A-Za-z_][A-Za-z0-9_.]*)
  | (?P<op>\*\*|==|!=|<=|>=|&&|\|\||[-+*/^(),<>!?:])
""", re.VERBOSE)


def _tokenize(text: str) -> list[tuple[str, str, int]]:
    tokens, pos = [], 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m:
            raise ExprError(f"unexpected character {text[pos]!r}", pos)
        kind = m.lastgroup
        if kind != "ws":
            tokens.append((kind, m.group(0), pos))
        pos = m.end()
    tokens.append(("end", "", len(text)))
    return tokens


class _Parser:
    def __init__(self, text: str):
        self.tokens = _tokenize(text)
        self.i = 0
        self.depth = 0

    def deeper(self, off: int) -> None:
        """Enter one nesting level (parenthesis, sign, exponent, call)."""
        self.depth += 1
        if self.depth > MAX_NESTING:
            raise ExprError(f"expression nested more than {MAX_NESTING} levels deep", off)

    def peek(self) -> tuple[str, str, int]:
        return self.tokens[self.i]

    def take(self) -> tuple[str, str, int]:
        tok = self.tokens[self.i]
        self.i += 1
        return tok

    def expect(self, value: str) -> None:
        kind, text, off = self.take()
        if text != value:
            got = "end of expression" if kind == "end" else repr(text)
            raise ExprError(f"expected {value!r}, got {got}", off)

    def parse(self) -> Node:
        node = self.expr()
        kind, text, off = self.peek()
        if kind != "end":
            raise ExprError(f"unexpected {text!r}", off)
        return node

    def expr(self) -> Node:
        node = self.lor()
        if self.peek()[1] == "?":
            _, _, off = self.take()
            self.deeper(off)
            yes = self.expr()
            self.expect(":")
            no = self.expr()
            self.depth -= 1
            node = Call("ternary_fcn", (node, yes, no), off)
        return node

    def lor(self) -> Node:
        node = self.land()
        while self.peek()[1] == "||":
            _, op, off = self.take()
            node = BinOp(op, node, self.land(), off)
        return node

    def land(self) -> Node:
        node = self.cmp()
        while self.peek()[1] == "&&":
            _, op, off = self.take()
            node = BinOp(op, node, self.cmp(), off)
        return node

    def cmp(self) -> Node:
        node = self.sum()
        if self.peek()[1] in ("==", "!=", "<", "<=", ">", ">="):
            _, op, off = self.take()
            node = BinOp(op, node, self.sum(), off)
            if self.peek()[1] in ("==", "!=", "<", "<=", ">", ">="):
                raise ExprError("chained comparisons a < b < c are ambiguous: add "
                                "parentheses or &&", self.peek()[2])
        return node

    def sum(self) -> Node:
        node = self.term()
        while self.peek()[1] in ("+", "-"):
            _, op, off = self.take()
            node = BinOp(op, node, self.term(), off)
        return node

    def term(self) -> Node:
        node = self.unary()
        while self.peek()[1] in ("*", "/"):
            _, op, off = self.take()
            node = BinOp(op, node, self.unary(), off)
        return node

    def unary(self) -> Node:
        kind, text, off = self.peek()
        if text in ("+", "-", "!"):
            self.take()
            self.deeper(off)
            operand = self.unary()
            self.depth -= 1
            if text == "!":
                return BinOp("==", operand, Num(0.0, off), off)
            return Neg(operand, off) if text == "-" else operand
        return self.power()

    def power(self) -> Node:
        node = self.atom()
        if self.peek()[1] in ("**", "^"):
            _, _, off = self.take()
            self.deeper(off)
            node = BinOp("**", node, self.signed(), off)
            self.depth -= 1
            kind, text, off2 = self.peek()
            if text in ("**", "^"):
                raise ExprError(f"a chained power a{text}b{text}c is ambiguous (ngspice 39 "
                                "computes (a^b)^c, mathematics a^(b^c)): add parentheses",
                                off2)
        return node

    def signed(self) -> Node:
        kind, text, off = self.peek()
        if text in ("+", "-"):
            self.take()
            self.deeper(off)
            operand = self.signed()
            self.depth -= 1
            return Neg(operand, off) if text == "-" else operand
        return self.atom()

    def atom(self) -> Node:
        kind, text, off = self.take()
        if kind == "num":
            if scale_suffix(text) == "mil":
                raise ExprError(MIL_IN_EXPRESSION.format(text=text), off)
            try:
                return Num(parse_value(text)[0], off)
            except ValueSyntaxError as exc:
                raise ExprError(str(exc), off) from None
        if kind == "name":
            if self.peek()[1] == "(":
                self.take()
                self.deeper(off)
                # f(): a .func without arguments (ngspice 39 takes them, checked live)
                empty = self.peek()[1] == ")" and text.lower() not in FUNCTIONS
                args = [] if empty else [self.expr()]
                while args and self.peek()[1] == ",":
                    self.take()
                    args.append(self.expr())
                self.expect(")")
                self.depth -= 1
                return Call(text.lower(), tuple(args), off)
            return Name(text.lower(), off)
        if text == "(":
            self.deeper(off)
            node = self.expr()
            self.expect(")")
            self.depth -= 1
            return node
        got = "end of expression" if kind == "end" else repr(text)
        raise ExprError(f"expected a number, name or '(', got {got}", off)


def parse_expr(text: str) -> Node:
    """Parse an expression into a tree; raises :class:`ExprError` with an offset."""
    if not text.strip():
        raise ExprError("empty expression", 0)
    return _Parser(text).parse()


PI_WARNING = ("'pi' is built in here but undefined in ngspice 39 expressions: this file will "
              "not run there unchanged (write 3.141592653589793, or let `python -m circuits "
              "convert --to ngspice` substitute it)")


#: ``max(x)`` and ``min(x)`` with one argument: ngspice 39's .param evaluator reads the
#: missing second argument as 1 (checked live: max(0.25) = 1, max(7) = 7, min(0.5) = 0.5,
#: min(2) = 1), so the same is done here, with :data:`ONE_ARGUMENT_WARNING`.
ONE_ARGUMENT_AS_TWO = {"max": 1.0, "min": 1.0}
ONE_ARGUMENT_WARNING = ("{f}() with one argument: ngspice 39 takes the missing second "
                        "argument as 1 ({f}(x) = {f}(x, 1)), and so is it here; write "
                        "{f}(x, y)")


def walk(node: Node) -> Iterator[Node]:
    """Every node of an expression tree, depth first, left to right (iterative: a long
    ``a+b+c+...`` chain is a deep tree)."""
    stack = [node]
    while stack:
        n = stack.pop()
        yield n
        if isinstance(n, Call):
            stack.extend(reversed(n.args))
        elif isinstance(n, BinOp):
            stack.extend((n.right, n.left))
        elif isinstance(n, Neg):
            stack.append(n.operand)


def one_argument_calls(node: Node) -> list[str]:
    """Names of the functions of :data:`ONE_ARGUMENT_AS_TWO` called with one argument."""
    return list(dict.fromkeys(n.func for n in walk(node) if isinstance(n, Call)
                              and n.func in ONE_ARGUMENT_AS_TWO and len(n.args) == 1))


def uses_constant(node: Node, name: str = "pi") -> bool:
    """True when the tree reads the built-in constant ``name``."""
    return name in names(node, constants=True)


def names(node: Node, constants: bool = False) -> set[str]:
    """Parameter names referenced by an expression tree (built-in constants only if asked)."""
    return {n.name for n in walk(node)
            if isinstance(n, Name) and (constants or n.name not in CONSTANTS)}


def evaluate(node: Node, env: Mapping[str, float] | Callable[[str, int], float]) -> float:
    """Evaluate an expression tree.

    Parameters
    ----------
    node : Node
        Tree from :func:`parse_expr`.
    env : mapping or callable
        Parameter values by lower-case name, or ``lookup(name, offset)``.
    """
    lookup = env if callable(env) else _mapping_lookup(env)
    return _eval(node, lookup)


def _mapping_lookup(env: Mapping[str, float]) -> Callable[[str, int], float]:
    def lookup(name: str, offset: int) -> float:
        if name not in env:
            raise ExprError(f"undefined parameter '{name}'", offset)
        return env[name]
    return lookup


def _eval(node: Node, lookup: Callable[[str, int], float]) -> float:
    if isinstance(node, Num):
        return node.value
    if isinstance(node, Name):
        if node.name in CONSTANTS:
            return CONSTANTS[node.name]
        return lookup(node.name, node.offset)
    if isinstance(node, Neg):
        return -_eval(node.operand, lookup)
    if isinstance(node, Call):
        if node.func in ("v", "i") and node.func not in FUNCTIONS:
            # ngspice 39 (checked live): fatal in a .param ("Undefined parameter [v]"); on
            # an R line it makes the element a behavioural (nonlinear) resistor
            raise ExprError(f"{node.func}() is a circuit quantity, unknown when this value "
                            "is computed before the analysis (ngspice 39 stops in a .param and "
                            "makes an element with it behavioural, i.e. nonlinear); write a "
                            "number, a .param, or a linear E/G source", node.offset)
        if node.func not in FUNCTIONS:
            known = ", ".join(sorted(FUNCTIONS))
            raise ExprError(f"unknown function '{node.func}' (known: {known})", node.offset)
        func, arity = FUNCTIONS[node.func]
        if node.func in ONE_ARGUMENT_AS_TWO and len(node.args) == 1:
            return func(_eval(node.args[0], lookup), ONE_ARGUMENT_AS_TWO[node.func])
        if len(node.args) != arity:
            raise ExprError(f"{node.func}() takes {arity} argument(s), got {len(node.args)}",
                            node.offset)
        if node.func == "ternary_fcn":  # only the chosen branch is evaluated
            chosen = node.args[1] if _eval(node.args[0], lookup) != 0 else node.args[2]
            return _eval(chosen, lookup)
        args = [_eval(a, lookup) for a in node.args]
        try:
            result = func(*args)
        except OverflowError:
            raise ExprError(f"{node.func}({', '.join(map(repr, args))}) overflows "
                            f"the float range ({FLOAT_RANGE})", node.offset) from None
        except ValueError:
            raise NotReal(f"{node.func}() is undefined for {', '.join(map(repr, args))}",
                            node.offset) from None
        return _finite(result, node.offset)
    # Walk down the left spine of a chain (a+b+c+... leans left and may be
    # long) in a loop; right operands nest at most MAX_NESTING levels.
    spine = []
    while isinstance(node, BinOp):
        spine.append(node)
        node = node.left
    acc = _eval(node, lookup)
    for op in reversed(spine):
        acc = _binop(op, acc, _eval(op.right, lookup))
    return acc


def _binop(node: BinOp, left: float, right: float) -> float:
    if node.op in LOGICAL:
        return 1.0 if LOGICAL[node.op](left, right) else 0.0
    try:
        if node.op == "+":
            result = left + right
        elif node.op == "-":
            result = left - right
        elif node.op == "*":
            result = left * right
        elif node.op == "/":
            result = left / right
        else:
            result = math.pow(left, right)
    except ZeroDivisionError:
        raise ExprError("division by zero", node.offset) from None
    except OverflowError:
        raise ExprError(f"{left!r} {node.op} {right!r} overflows the float range ({FLOAT_RANGE})",
                        node.offset) from None
    except ValueError:
        raise ExprError(f"{left!r} {node.op} {right!r} is undefined", node.offset) from None
    return _finite(result, node.offset)


def _finite(x: float, offset: int) -> float:
    if isinstance(x, complex):
        raise NotReal("result is complex, not a real number", offset)
    if math.isinf(x):
        raise ExprError(f"result overflows the float range ({FLOAT_RANGE})", offset)
    if math.isnan(x):
        raise NotReal("result is not a number (NaN)", offset)
    return float(x)


# --------------------------------------------------------------------------- rendering
_SYMPY_FUNCS = {"ln": "log", "abs": "Abs", "min": "Min", "max": "Max"}


def render_expr(node: Node, dialect: Literal["ngspice", "sympy"],
                symbol: Callable[[str], str] = lambda n: n) -> str:
    """Re-spell an expression tree, fully parenthesised, for ngspice (no ``pi``) or
    sympy/lcapy (other names for ``ln abs min max log10 pow``)."""
    def r(n: Node) -> str:
        if isinstance(n, Num):
            return repr(n.value)
        if isinstance(n, Name):
            if n.name == "pi":
                return "pi" if dialect == "sympy" else repr(math.pi)
            return symbol(n.name)
        if isinstance(n, Neg):
            return f"(-{r(n.operand)})"
        if isinstance(n, BinOp):
            return f"({r(n.left)} {n.op} {r(n.right)})"
        args = [r(a) for a in n.args]
        if dialect == "ngspice" and n.func == "ternary_fcn":  # B sources know only ?:
            return f"({args[0]} ? {args[1]} : {args[2]})"
        if dialect == "sympy" and n.func == "pow":
            return f"({args[0]} ** {args[1]})"
        if dialect == "sympy" and n.func == "log10":
            return f"log({args[0]}, 10)"
        func = _SYMPY_FUNCS.get(n.func, n.func) if dialect == "sympy" else n.func
        return f"{func}({', '.join(args)})"
    return r(node)

