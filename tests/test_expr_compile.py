"""circuits.expr_compile: the compiled B-source trees against the tree evaluator
(circuits.expr_array.evaluate_array with the B-source functions), the second method.

Both apply the same IEEE operations in the same order, so where the elementary functions
are the same the values are equal to the last bit: every comparison below is exact
(``==``, NaN where the tree evaluator gives NaN).  The transcendental functions are the C
library's in the compiled function and numpy's in the tree evaluator; on a machine whose
numpy uses its own SIMD versions (AVX-512) the two differ by up to 2 ulp, so those are
compared exactly at the points where the two libraries agree on every function the trees
call, and within 2 ulp everywhere (the libraries' own difference, measured here too).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from circuits import parse_string
from circuits.behavioural import B_FUNCTIONS, PT_FUDGE, array_functions
from circuits.errors import NetlistError
from circuits.expr import Call, walk
from circuits.expr_array import evaluate_array
from circuits.expr_compile import compile_trees

#: the functions of B_FUNCTIONS whose numpy and C-library versions may differ
TRANSCENDENTAL = {"exp": (np.exp, math.exp), "ln": (np.log, math.log),
                  "log": (np.log, math.log), "log10": (np.log10, math.log10),
                  "sin": (np.sin, math.sin), "cos": (np.cos, math.cos),
                  "tan": (np.tan, math.tan), "atan": (np.arctan, math.atan),
                  "sinh": (np.sinh, math.sinh), "cosh": (np.cosh, math.cosh),
                  "tanh": (np.tanh, math.tanh), "asin": (np.arcsin, math.asin),
                  "acos": (np.arccos, math.acos), "asinh": (np.arcsinh, math.asinh),
                  "acosh": (np.arccosh, math.acosh), "atanh": (np.arctanh, math.atanh)}
#: values every input runs through: zeros of both signs, the kinks, huge and tiny numbers
SPECIAL = [0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 2.0, 1e-300, -1e-300, 1e300, -1e300, 1e308]


def source(expr: str):
    """The Behavioural element of ``B1 o 0 I={expr}`` with controls v(x), v(y), v(z)."""
    net = parse_string(f"t\nB1 o 0 I={{{expr}}}\nR1 o 0 1\nVx x 0 1\nVy y 0 1\nVz z 0 1\n"
                       ".end\n")
    return next(e for e in net.elements if e.name.lower() == "b1")


def trees_of(e):
    return (e.tree, *e.derivatives)


def both(e, point: list[float], time: float = 0.25):
    """(compiled values or None, the tree evaluator's values) at ``point``."""
    c = compile_trees(trees_of(e), len(e.terms))
    assert c is not None, e.text
    env = {f"#{k}": v for k, v in enumerate(point)}
    env.update(time=time, temper=27.0)
    ref = [float(evaluate_array(t, env, array_functions())) for t in trees_of(e)]
    return c.function(*point, time, 27.0), ref


def assert_same(e, point, time=0.25):
    got, ref = both(e, point, time)
    if got is None:  # declined: the tree evaluator's rules decide, and give NaN somewhere
        assert any(math.isnan(r) for r in ref), (e.text, point, ref)
        return
    for g, r in zip(got, ref):
        assert g == r, (e.text, point, got, ref)


def points(rng, n_controls: int, count: int, scale: float = 2.0) -> list[list[float]]:
    out = [[float(rng.choice(SPECIAL)) for _ in range(n_controls)] for _ in range(count // 4)]
    out += [rng.normal(0.0, scale, n_controls).tolist() for _ in range(count - len(out))]
    return out


EXACT_UNARY = ["abs", "sgn", "u", "uramp", "u2", "floor", "ceil", "nint", "sqrt", "eq0",
               "ne0", "gt0", "lt0", "ge0", "le0"]


def random_expr(rng, depth: int) -> str:
    """A random expression of the IEEE-exact part of the language."""
    if depth == 0 or rng.random() < 0.2:
        return str(rng.choice(["v(x)", "v(y)", "v(x,z)", "time", "0.5", "2", "1e-3", "3.25"]))
    kind = rng.integers(0, 7)
    a, b = random_expr(rng, depth - 1), random_expr(rng, depth - 1)
    if kind == 0:
        return f"({a} {rng.choice(['+', '-', '*', '/'])} {b})"
    if kind == 1:
        return f"{rng.choice(EXACT_UNARY)}({a})"
    if kind == 2:
        return f"{rng.choice(['min', 'max'])}({a}, {b})"
    if kind == 3:
        return f"({a} {rng.choice(['<', '<=', '>', '>=', '==', '!=', '&&', '||'])} {b})"
    if kind == 4:
        return f"({a} > {b} ? {random_expr(rng, depth - 1)} : {b})"
    if kind == 5:
        return f"pwl({a}, -1, 2, 0, -0.5, 0.5, 0.25, 3, 4)"
    return f"-({a})"


def test_random_trees_of_the_exact_operations_equal_the_tree_evaluator():
    rng = np.random.default_rng(19)
    tried = 0
    while tried < 150:
        try:
            e = source(random_expr(rng, 4))
        except NetlistError:  # a constant part that is not finite: refused when read
            continue
        tried += 1
        for p in points(rng, len(e.terms), 24):
            assert_same(e, p, time=float(rng.choice([0.0, 0.25, -1.0])))


@pytest.mark.parametrize("func", EXACT_UNARY + ["pwl"])
def test_each_exact_function_and_its_derivative(func):
    rng = np.random.default_rng(1)
    expr = "pwl(v(x)*v(y), -1, 2, 0, -0.5, 0.5, 0.25, 3, 4)" if func == "pwl" else \
        f"{func}(v(x)*v(y) - 0.5) * v(y)"
    e = source(expr)
    for p in points(rng, len(e.terms), 400):
        assert_same(e, p)
    for kink in (-1.0, 0.0, 0.5, 3.0):  # pwl's corners, the steps at 0: the right segment
        assert_same(e, [kink, 1.0])


@pytest.mark.parametrize("func", ["min", "max", "pow", "pwr"])
def test_the_two_argument_functions(func):
    rng = np.random.default_rng(2)
    e = source(f"{func}(v(x), v(y)) + {func}(v(x), 2) + {func}(3, v(y))")
    agree = 0
    for p in points(rng, 2, 400):
        got, ref = both(e, p)
        if func in ("pow", "pwr"):  # libm's pow or numpy's: exact where the two agree
            with np.errstate(all="ignore"):
                same = all(np.power(abs(a), b) == math.pow(abs(a), b)
                           for a, b in ((p[0], p[1]), (p[0], 2.0), (3.0, p[1]),
                                        (p[0], p[1] - 1), (p[0], 1.0))
                           if math.isfinite(np.power(abs(a), b)) and abs(a) > 0)
                same = same and all(np.log(v) == math.log(v) for v in (abs(p[0]), 3.0) if v)
            if not same:
                continue
        agree += 1
        assert_same(e, p)
    assert agree > 100


@pytest.mark.parametrize("func", sorted(TRANSCENDENTAL))
def test_each_transcendental_function_and_its_derivative(func):
    rng = np.random.default_rng(3)
    e = source(f"{func}(v(x)/v(y))")
    calls = {n.func for t in trees_of(e) for n in walk(t) if isinstance(n, Call)}
    pairs = [TRANSCENDENTAL[f] for f in calls if f in TRANSCENDENTAL]
    agree = 0
    for p in points(rng, 2, 600, scale=1.0):
        got, ref = both(e, p)
        # the B source's division is ngspice's PTdivide (the divisor moved off 0)
        u = p[0] / (p[1] + PT_FUDGE if p[1] >= 0 else p[1] - PT_FUDGE)
        with np.errstate(all="ignore"):
            lib = [(float(nf(u)), mf) for nf, mf in pairs]
        try:
            same = all(n == m(u) for n, m in lib)
        except (ValueError, OverflowError):
            same = True  # outside the domain: NaN for both
        if same:
            agree += 1
            assert_same(e, p)
        elif got is not None:  # the libraries' own difference, nowhere larger
            assert abs(got[0] - ref[0]) <= 2 * math.ulp(abs(ref[0])), (func, p)
    assert agree > 200


def test_every_function_of_the_language_is_compiled():
    names = [f for f in B_FUNCTIONS if f not in ("pwl", "ternary_fcn")]
    for f in names:
        arity = B_FUNCTIONS[f]
        e = source(f"{f}({', '.join(['v(x)', 'v(y)'][:arity])})")
        assert compile_trees(trees_of(e), len(e.terms)) is not None, f
    assert compile_trees(trees_of(source("v(x) > 0 ? pwl(v(y), 0, 0, 1, 1) : 1")), 2)


@pytest.mark.parametrize("expr, point", [
    ("1/v(x)", [0.0]), ("1/v(x)", [-0.0]), ("sqrt(v(x))", [-1.0]), ("ln(v(x))", [0.0]),
    ("exp(v(x))", [800.0]), ("1/(v(x)*1e200*v(x))", [1e100]),  # inf → 1/inf: NaN
    ("tanh(v(x)*1e300*v(x))", [1e10]), ("v(x) > 0 ? 1 : ln(v(x))", [1.0]),
    ("v(x) > 0 ? 1 : ln(v(x))", [-1.0]), ("pow(v(x), -1)", [0.0]), ("u(1/v(x))", [0.0]),
    ("sqrt(v(x))", [0.0]),  # value 0, derivative 1/(2·0): NaN in the derivative only
    ("acosh(v(x))", [0.5]), ("floor(v(x)*1e300*v(x))", [1e10]),
])
def test_values_that_are_not_finite_follow_the_tree_evaluator(expr, point):
    e = source(expr)
    got, ref = both(e, point)
    assert got is None or all(g == r for g, r in zip(got, ref))
    assert_same(e, point)


def test_the_library_sources_are_compiled_and_equal():
    from isd.seat.models import NETLISTS

    text = (NETLISTS / "lib" / "nonlinear.lib").read_text()
    net = parse_string("t\n" + text + "Vs s 0 1\nVb b 0 0\nXs s b endstop\nXf s b coulomb\n"
                       "Xd s b asymdamper\n.end\n")
    rng = np.random.default_rng(4)
    sources = [e for e in net.elements if type(e).__name__ == "Behavioural"]
    assert len(sources) == 4
    for e in sources:
        for p in points(rng, len(e.terms), 300, scale=0.05):
            got, ref = both(e, p)
            if "tanh" in e.text and got is not None:  # exact where tanh agrees
                u = (p[0] - p[1]) / 1e-3
                if np.tanh(u) != math.tanh(u):
                    continue
            assert_same(e, p)
