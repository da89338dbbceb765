"""Safe expressions: precedence, functions, suffixes, errors with offsets, no code execution.

Oracles are Python's own arithmetic on the same numbers (``math`` functions,
``**``), written out independently of the expression text, and ngspice 39
itself for the semantics the two programs must share.
"""
import builtins
import math
import re
import subprocess

import pytest
from rounding import EPS, NGSPICE_PRINT

from circuits.expr import FUNCTIONS, MAX_NESTING, ExprError, evaluate, names, parse_expr


def ev(text, **env):
    return evaluate(parse_expr(text), env)


@pytest.mark.parametrize("text, expected", [
    ("1+2*3", 7.0), ("(1+2)*3", 9.0), ("2*3+4*5", 26.0), ("10-4-3", 3.0), ("8/2/2", 2.0),
    ("8/(2/2)", 8.0), ("2*3^2", 18.0), ("2^3*2", 16.0), ("(2*3)^2", 36.0),
    ("1+2^3", 9.0), ("12/4*3", 9.0), ("1-2+3", 2.0), ("2**3", 8.0), ("2^0.5", 2 ** 0.5),
])
def test_precedence_and_left_associativity(text, expected):
    assert ev(text) == expected


@pytest.mark.parametrize("text, expected", [
    ("2^(3^2)", 2.0 ** 9), ("(2^3)^2", 64.0), ("2**(3**2)", 2.0 ** 9), ("4^(0.5^2)", 4 ** 0.25),
    ("2^3*2^2", 32.0), ("(2^(-1))^2", 0.25), ("-2^-2", -0.25), ("2^--1", 2.0),
])
def test_parenthesised_powers(text, expected):
    assert ev(text) == expected


@pytest.mark.parametrize("text, offset", [
    ("2^3^2", 3), ("2**3**2", 4), ("2^3**2", 3), ("2^-1^2", 4), ("a^b^c", 3), ("1+2^3^4", 5),
])
def test_chained_power_is_an_error_not_a_guess(text, offset):
    """ngspice 39 computes 2^3^2 = (2^3)^2 = 64, the mathematical reading is 2^(3^2) =
    512; a file must mean the same in both programs, so the chain needs parentheses."""
    with pytest.raises(ExprError, match="chained power .* add parentheses") as info:
        ev(text, a=1.0, b=2.0, c=3.0)
    assert info.value.offset == offset


@pytest.mark.parametrize("text, expected", [
    ("-3", -3.0), ("--3", 3.0), ("+3", 3.0), ("-+-3", 3.0), ("-(2+3)", -5.0), ("2*-3", -6.0),
    ("2--3", 5.0), ("-2^2", -4.0), ("(-2)^2", 4.0), ("2^-1", 0.5), ("-2**-2", -0.25),
    ("-2*-2", 4.0), ("1/-4", -0.25), ("-sqrt(4)", -2.0),
])
def test_unary_signs(text, expected):
    """A sign binds looser than ^ (-2^2 = -(2^2)) and tighter than * and /."""
    assert ev(text) == expected


@pytest.mark.parametrize("text, expected", [
    ("sqrt(16)", 4.0), ("sqrt(2)", math.sqrt(2)), ("exp(1)", math.e), ("ln(10)", math.log(10)),
    ("log(10)", math.log(10)), ("log10(1000)", 3.0), ("abs(-3)", 3.0), ("sin(pi/2)", 1.0),
    ("cos(0)", 1.0), ("tan(0.5)", math.tan(0.5)), ("atan(1)", math.pi / 4),
    ("sinh(1)", math.sinh(1)), ("cosh(1)", math.cosh(1)), ("tanh(0.5)", math.tanh(0.5)),
    ("pow(2, 10)", 1024.0), ("min(3, -1)", -1.0), ("max(3, -1)", 3.0),
    ("SQRT(4)", 2.0), ("Max(1,2)", 2.0), ("sqrt(sqrt(16))", 2.0), ("2*pi", 2 * math.pi),
    ("PI", math.pi), ("sqrt(1+3)*2", 4.0), ("max(1, min(5, 3))", 3.0),
])
def test_functions_and_pi(text, expected):
    assert ev(text) == expected


def test_every_function_is_tested_for_its_arity():
    for name, (_, arity) in FUNCTIONS.items():
        args = ", ".join(["0.5"] * (arity + 1))
        with pytest.raises(ExprError, match=rf"{name}\(\) takes {arity} argument"):
            ev(f"{name}({args})")


@pytest.mark.parametrize("text, offset", [
    ("sqrt(1, 2)", 0), ("1 + pow(2)", 4), ("2*min(1,2,3)", 2), ("max(1,2,3)", 0),
])
def test_arity_errors_point_at_the_function(text, offset):
    # (one-argument min/max is ngspice's max(x, 1): tests/test_print_ignored.py)
    with pytest.raises(ExprError, match="argument") as info:
        ev(text)
    assert info.value.offset == offset


@pytest.mark.parametrize("text, expected", [
    ("2k*3", 6e3), ("1meg/1k", 1e3), ("10u*1k", 10e-6 * 1e3), ("1m+1", 1.001),
    ("1e3k", 1e6), ("2.5e-3", 2.5e-3), ("1M", 1e-3), ("1MEG", 1e6), ("1kOhm*2", 2e3),
    (".5", 0.5), ("1/1meg", 1 / 1e6), ("15k^0.5", 15e3 ** 0.5),
])
def test_spice_suffixes_in_expressions(text, expected):
    assert ev(text) == expected


@pytest.mark.parametrize("text, offset", [("3mil", 0), ("2*1mil", 2), ("1MIL+1", 0),
                                          ("2milli", 0)])
def test_mil_suffix_is_an_error_inside_expressions(text, offset):
    """ngspice 39 reads 'mil' as milli inside .param and {}: refuse rather than differ."""
    with pytest.raises(ExprError, match="reads 'mil' as milli") as info:
        ev(text)
    assert info.value.offset == offset


def test_parameters_case_insensitive_and_dotted():
    assert ev("K1*2 + m", k1=3.0, m=1.0) == 7.0
    assert ev("x1.r / 2", **{"x1.r": 8.0}) == 4.0


def test_callable_environment_receives_the_offset():
    seen = []

    def lookup(name, offset):
        seen.append((name, offset))
        return 2.0

    assert evaluate(parse_expr("1 + alpha*Beta"), lookup) == 5.0
    assert seen == [("alpha", 4), ("beta", 10)]


def test_names_lists_parameters_but_not_constants_or_functions():
    assert names(parse_expr("a*b + sqrt(C) - pi + max(a, d^e)")) == {"a", "b", "c", "d", "e"}
    assert names(parse_expr("1+2")) == set()


@pytest.mark.parametrize("text, offset, message", [
    ("1/0", 1, "division by zero"), ("2 * 3 / (1-1)", 6, "division by zero"),
    ("1/0.0", 1, "division by zero"), ("sqrt(-1)", 0, "sqrt"), ("2*sqrt(-4)", 2, "sqrt"),
    ("ln(0)", 0, "ln"), ("log10(-1)", 0, "log10"), ("(-8)^(1/3)", 4, "undefined"),
    ("0^-1", 1, "undefined"), ("10^400", 2, "overflows the float range"), ("exp(1000)", 0, "exp"),
    ("1e300*1e300", 5, "overflows the float range"), ("foo(1)", 0, "unknown function 'foo'"),
    ("1 + bar", 4, "undefined parameter 'bar'"), ("(1+2", 4, "expected ')'"),
    ("1+2)", 3, "unexpected ')'"), ("((1)", 4, "expected ')'"), ("1 +", 3, "end of expression"),
    ("", 0, "empty"), ("   ", 0, "empty"), ("1 $ 2", 2, "unexpected character '$'"),
    ("2 3", 2, "unexpected '3'"), ("*2", 0, "expected a number"), ("sqrt()", 5, "got ')'"),
    ("1,2", 1, "unexpected ','"), ("1e999", 0, "overflows the float range"), ("max(1,)", 6, "got ')'"),
    ("1 +* 2", 3, "got '*'"),
])
def test_errors_carry_offsets(text, offset, message):
    with pytest.raises(ExprError, match=re.escape(message)) as info:
        ev(text)
    assert info.value.offset == offset


def test_unknown_function_lists_the_known_ones():
    with pytest.raises(ExprError, match="known: .*sqrt"):
        ev("sqrtt(2)")


def test_expr_error_is_a_value_error():
    assert issubclass(ExprError, ValueError)


UNSAFE = [
    "__import__('os')", "__import__", "__import__(os)", "a.__class__", "().__class__",
    "x.__class__.__bases__", "open('f')", "eval(1)", "exec(1)", "globals()", "os.system(1)",
    "[1]", "{1: 2}", "lambda: 1", "1 if 1 else 2", "a[0]", "a;b", "a = 1", "`1`", "f'x'",
    "\"s\"", "1 .real", "(1).real", "not 1", "1 and 2", "1 < 2 < 3", "1 = 1", "~1", "1 % 2",
    "1 // 2", "1 << 2", "__builtins__", "getattr(a, 'b')", "sqrt.__call__(4)",
]


@pytest.mark.parametrize("text", UNSAFE)
def test_nothing_outside_the_grammar_evaluates(text, monkeypatch):
    """No Python evaluation is reachable: these are all ExprErrors, and
    ``eval``/``exec``/``compile`` are never called."""

    def forbidden(*args, **kwargs):
        raise AssertionError("the expression evaluator must not call eval/exec/compile")

    for name in ("eval", "exec", "compile", "__import__"):
        monkeypatch.setattr(builtins, name, forbidden)
    try:
        with pytest.raises(ExprError):
            evaluate(parse_expr(text), {"a": 1.0, "x": 1.0})
    finally:
        monkeypatch.undo()


def test_attribute_like_names_are_just_undefined_parameters():
    with pytest.raises(ExprError, match="undefined parameter 'a.__class__'"):
        ev("a.__class__", a=1.0)


def test_nesting_limit():
    ok = "(" * MAX_NESTING + "1" + ")" * MAX_NESTING
    assert ev(ok) == 1.0
    deep = "(" * (MAX_NESTING + 1) + "1" + ")" * (MAX_NESTING + 1)
    with pytest.raises(ExprError, match="nested") as info:
        ev(deep)
    assert info.value.offset == MAX_NESTING
    for text in ("-" * 1000 + "1", "2^" + "-" * 1000 + "1", "2^(" * 1000 + "1" + ")" * 1000,
                 "sqrt(" * 1000 + "1" + ")" * 1000):
        with pytest.raises(ExprError, match="nested"):
            ev(text)


def test_long_chains_have_no_length_limit():
    assert ev("+".join(["1"] * 5000)) == 5000.0
    assert ev("*".join(["1"] * 5000) + "*2") == 2.0
    assert ev("-".join(["1"] * 5001)) == -4999.0


# Expressions both programs accept; ngspice 39 evaluates each in a .param.
SHARED = ["1+2*3", "(1+2)*3", "10-4-3", "8/2/2", "12/4*3", "2*3^2", "1+2*3^2", "2^3*2",
          "(2^3)^2", "2^(3^2)", "-2^2", "-2^-2", "2^-1", "(-2)^2", "2*-3", "2/-4", "--3", "2--3",
          "-sqrt(4)", "sqrt(2)", "exp(1)", "ln(10)", "log(10)", "log10(1000)", "abs(-3)",
          "sin(1)", "cos(1)", "tan(1)", "atan(1)", "sinh(1)", "cosh(1)", "tanh(1)", "pow(2,3)",
          "pow(2,0.5)", "min(3,-1)", "max(3,-1)", "1meg", "1MEG", "1M", "10u*1k", "1e3k",
          "1.5k*2", "10uF", "2.5kOhm", "1/(2*3.14159265358979*1k*1u)", "sqrt(15k/80)"]


@pytest.mark.ngspice
def test_shared_expressions_match_ngspice(ngspice, tmp_path):
    lines = ["expression cross-check"]
    for k, text in enumerate(SHARED):
        lines += [f".param p{k}={{{text}}}", f"V{k} n{k} 0 {{p{k}}}"]
    lines += ["R0 n0 0 1", ".control", "set numdgt=15", "op",
              "print " + " ".join(f"v(n{k})" for k in range(len(SHARED))), ".endc", ".end"]
    cir = tmp_path / "expr.cir"
    cir.write_text("\n".join(lines) + "\n")
    out = subprocess.run([ngspice, "-b", str(cir)], capture_output=True, text=True,
                         timeout=60).stdout
    got = {int(k): float(v) for k, v in re.findall(r"v\(n(\d+)\) = (\S+)", out)}
    assert len(got) == len(SHARED), out
    # ngspice prints 16 digits; each side rounds ≤ 8 times (≤ 5 operations and the
    # numbers' parsing, libm functions within an ulp)
    for k, text in enumerate(SHARED):
        assert ev(text) == pytest.approx(got[k], rel=NGSPICE_PRINT + 16 * EPS, abs=1e-300), text


NGSPICE_FUNCTIONS = """ngspice numparam functions and operators
V1 a1 0 {sgn(-3)}
V2 a2 0 {int(-2.7)}
V3 a3 0 {nint(2.5)}
V4 a4 0 {nint(-2.5)}
V5 a5 0 {nint(3.5)}
V6 a6 0 {ceil(-2.5)}
V7 a7 0 {asin(0.5) + acos(0.5) + arctan(1)}
V8 a8 0 {asinh(1) + acosh(2) + atanh(0.5)}
V9 a9 0 {pwr(-2,3)}
V10 a10 0 {sqr(-3) + pwr(-2,0.5)}
V11 a11 0 {1 > 2 ? 5 : 7}
V12 a12 0 {(2 >= 2) + (1 == 1) + (3 != 3) + (1 < 2)*10 + (2 <= 1)*100}
V13 a13 0 {(1 && 0) + (1 || 0)*2 + !0 * 4}
V14 a14 0 {int(2.7) + floor(2.5)}
V15 a15 0 {0 ? 1/0 : 3}
.op
.end
"""


@pytest.mark.ngspice
def test_ngspice_functions_and_operators_agree_with_ngspice(ngspice):
    """ngspice prints numparam values through ~15-digit text, so agreement is 1e-14."""
    from analog.ngspice import run
    from analog.op import op
    from circuits import parse_string

    ours = op(parse_string(NGSPICE_FUNCTIONS))
    ref = run(NGSPICE_FUNCTIONS, executable=ngspice).op
    for k in range(1, 16):
        assert ours[f"v(a{k})"] == pytest.approx(ref[f"v(a{k})"][0], rel=1e-14, abs=1e-14), k
    assert ours["v(a15)"] == 3.0  # the branch not taken (1/0) is never evaluated


def test_operator_precedence_and_arrays():
    import numpy as np

    from circuits.expr_array import evaluate_array
    assert ev("1 + 2 > 2 && 3 < 4") == 1.0      # + before >, > before &&
    assert ev("0 || 1 && 0") == 0.0             # && before ||
    assert ev("1 ? 2 : 0 ? 3 : 4") == 2.0       # the ternary nests to the right
    assert ev("-2 > -3") == 1.0 and ev("!(2 > 1)") == 0.0
    with pytest.raises(ExprError, match="chained comparisons"):
        ev("1 < 2 < 3")
    x = np.array([-1.0, 0.0, 2.0])
    got = evaluate_array(parse_expr("x > 0 ? sqrt(x) : sgn(x)"), {"x": x})
    np.testing.assert_array_equal(got, [-1.0, 0.0, np.sqrt(2.0)])
