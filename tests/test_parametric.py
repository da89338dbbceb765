"""Vectorised element values (``circuits.parametric``) against re-parsing each design.

The oracle is the parser itself: ``Parametric.netlist_at(design)`` re-reads the
netlist with ``params=design``, and every vectorised value must equal that
netlist's value for the same design.  Tolerance: both paths perform the same
IEEE-754 double operations in the same order; ``+ - * /`` and ``sqrt`` are
correctly rounded and so agree bit for bit, and ``pow``/``exp``/``log``/trig
come from the C library in both on this build, but numpy may use its own SIMD
kernels (its ``tanh`` differs from libm's by up to 2 ulp here), and a one-ulp
difference can grow by the condition number of the operations after it.  A
relative 1e-14 (about 45 ulp) covers that, while a semantic error (a wrong
scope, a missed dependency) moves a value by far more: the designs vary the
parameters by tens of percent.  Where a sum cancels (``sinh(b) − cosh(c)`` of
magnitude 10 summing to 0.07), the ulps of its terms count against the terms'
magnitudes, not the result's (:func:`additive_scale`).
"""
import math
from pathlib import Path

import numpy as np
import pytest

from circuits import Mutual, NetlistError, parse_file, parse_string
from circuits import parametric as pm
from circuits.expr import FUNCTIONS, BinOp, ExprError, Neg, evaluate, parse_expr
from circuits.expr_array import evaluate_array
from circuits.parametric import Parametric, ParametricError

NETLISTS = Path(__file__).resolve().parent.parent / "netlists"
RTOL = 1e-14


def additive_scale(node, env) -> float:
    """Σ of the magnitudes of a tree's additive terms: the scale against which rounding
    of the terms (a few ulp each) shows in the value of a sum that cancels."""
    if isinstance(node, BinOp) and node.op in "+-":
        return additive_scale(node.left, env) + additive_scale(node.right, env)
    if isinstance(node, Neg):
        return additive_scale(node.operand, env)
    return abs(evaluate(node, env))


def make(text: str, variables, **kw) -> Parametric:
    return Parametric(parse_string(text, **kw), variables, text=text)


def random_designs(par: Parametric, n: int, seed: int, spread: float = 0.4) -> dict:
    rng = np.random.default_rng(seed)
    return {v: par.netlist.param(v) * rng.uniform(1 - spread, 1 + spread, n)
            for v in par.variables}


def assert_matches_reparse(par: Parametric, designs: dict, n: int) -> None:
    """Each design's vectorised values equal the re-parsed netlist's, element by element."""
    values = par.values(designs)
    assert set(values) == set(par.varying)
    for v in values.values():
        assert v.shape == (n,)
    for i in range(n):
        ref = par.netlist_at({k: float(np.broadcast_to(a, (n,))[i]) for k, a in designs.items()})
        for e, r in zip(par.netlist.elements, ref.elements):
            if not hasattr(e, "value"):
                continue
            got = values[e.key][i] if e.key in values else e.value
            assert got == pytest.approx(r.value, rel=RTOL, abs=0), (e.name, i)


# --------------------------------------------------------------------------- evaluate_array
EXPRESSIONS = ["a+b*c-a/b", "-a^2 + b**c", "sqrt(a)*exp(-b)", "ln(a)+log(b)+log10(c)",
               "abs(b-a)", "sin(a)+cos(b)+tan(c)", "atan(a)+sinh(b)-cosh(c)+tanh(a-b)",
               "pow(a, b) - pow(c, 0.5)", "min(a, b)*max(b, c)", "2k*a/(1+b)^2 + pi",
               "sqrt(a-b)", "1/(a-b)", "ln(b-c)", "pow(a-b, 0.5)", "a/(b-b)"]


@pytest.mark.parametrize("text", EXPRESSIONS)
def test_evaluate_array_equals_the_scalar_evaluator_per_design(text):
    rng = np.random.default_rng(7)
    env = {k: rng.uniform(0.1, 3.0, 400) for k in "abc"}
    got = evaluate_array(parse_expr(text), env)
    assert got.shape == (400,)
    tree = parse_expr(text)
    for i in range(400):
        try:
            want = evaluate(tree, {k: float(v[i]) for k, v in env.items()})
        except ExprError:
            assert math.isnan(got[i]), (text, i)  # refused by the scalar path: NaN here
        else:
            point = {k: float(v[i]) for k, v in env.items()}
            assert got[i] == pytest.approx(want, rel=RTOL, abs=RTOL * additive_scale(tree, point)), \
                (text, i)


def test_evaluate_array_has_a_twin_for_every_function_and_checks_arity():
    for name, (_, arity) in FUNCTIONS.items():
        arg = "1.5" if name == "acosh" else "0.5"  # acosh is defined from 1 on
        text = f"{name}({', '.join([arg] * arity)})"
        # numpy's vectorised elementary functions (SVML on AVX-512 CPUs) may differ from
        # libm's by a few ulps (numpy documents ≤ 4): the twins agree to that, not bitwise
        assert float(evaluate_array(parse_expr(text), {})) == pytest.approx(
            evaluate(parse_expr(text), {}), rel=8 * np.finfo(float).eps, abs=0)
        with pytest.raises(ExprError, match="argument"):
            evaluate_array(parse_expr(f"{name}({', '.join(['0.5'] * (arity + 1))})"), {})
    with pytest.raises(ExprError, match="unknown function 'foo'"):
        evaluate_array(parse_expr("foo(1)"), {})
    with pytest.raises(ExprError, match="undefined parameter 'x'"):
        evaluate_array(parse_expr("1+x"), {})


def test_a_non_finite_step_is_nan_even_when_later_steps_would_hide_it():
    """The scalar path raises at 1/0 and at exp(1000); pow(inf, 0) = 1 and 1/inf = 0 must
    not turn those designs back into finite values."""
    a = np.array([0.0, 2.0])
    for text in ("pow(1/a, 0)", "1/(1/a)", "min(1/a, 3)", "exp(-exp(1000*a))"):
        got = evaluate_array(parse_expr(text), {"a": a})
        assert math.isnan(got[0]) != math.isnan(got[1]), text
    assert np.isnan(evaluate_array(parse_expr("a*1"), {"a": np.array([np.inf])}))[0]


def test_min_and_max_keep_pythons_choice_between_signed_zeros():
    for text in ("min(a, b)", "max(a, b)", "min(b, a)", "max(b, a)"):
        got = float(evaluate_array(parse_expr(text), {"a": 0.0, "b": -0.0}))
        want = evaluate(parse_expr(text), {"a": 0.0, "b": -0.0})
        assert math.copysign(1, got) == math.copysign(1, want), text


def test_scalars_give_a_0d_array_and_long_chains_no_recursion():
    assert evaluate_array(parse_expr("1+2*3"), {}).shape == ()
    text = "+".join(["a"] * 5000)
    assert evaluate_array(parse_expr(text), {"a": np.ones(3)}).tolist() == [5000.0] * 3


# --------------------------------------------------------------------------- scoping
CHAIN = """chain of globals
.param a=2 b={a*k1} k1=3 c={sqrt(b)+pow(a, 2)}
.param unrelated=7
V1 in 0 ac 1
R1 in out {c}
C1 out 0 {1/(a*b)}
L1 out 0 {min(a, k1)*1m}
R2 out 0 {unrelated}
R3 out 0 1k
.ac dec 5 1 100
.print ac v(out)
"""


def test_chains_of_globals_are_re_evaluated_in_dependency_order():
    par = make(CHAIN, ["a", "K1"])
    assert par.variables == ("a", "k1")
    assert par.varying == ("r1", "c1", "l1")
    assert_matches_reparse(par, random_designs(par, 12, seed=1), 12)


def test_a_variable_left_out_keeps_its_definition_as_parse_file_does():
    par = make(CHAIN, ["a", "b"])  # b = a*k1 unless a design gives b
    designs = {"a": np.array([1.0, 4.0])}
    assert_matches_reparse(par, designs, 2)
    assert par.values(designs)["c1"].tolist() == [1 / (1.0 * 3.0), 1 / (4.0 * 12.0)]
    assert_matches_reparse(par, {"a": np.array([1.0, 4.0]), "b": 5.0}, 2)


HIERARCHY = """nested subcircuits
.param g=2 w=3 k=0.5
.subckt inner a params: p={g*10} q=1 r={p+q}
* p is a default: evaluated among the globals (g = 2), never the enclosing body's g
R1 a 0 {p*q}
R2 a 0 {r}
.ends
.subckt outer a params: s=1 t={s+w}
.param g={s*100} h={g+t}
* shadows the global g inside outer only
X1 a inner q={g}
X2 a inner
R3 a 0 {h+w}
C3 a 0 {pow(t, 2)*1u}
.ends
V1 n 0 ac 1
X0 n outer s={w*2}
Xd n outer
.ac dec 5 1 100
"""


def test_instance_params_body_params_and_defaults_resolve_through_the_chain():
    par = make(HIERARCHY, ["g", "w"])
    assert set(par.varying) == {f"r.{x}.x1.r1" for x in ("x0", "xd")} | {
        f"r.{x}.{y}.{r}" for x in ("x0", "xd") for y in ("x1", "x2") for r in ("r1", "r2")} | {
        "r.x0.r3", "c.x0.c3", "r.xd.r3", "c.xd.c3"}
    assert_matches_reparse(par, random_designs(par, 10, seed=2), 10)
    v = par.values({"g": 4.0, "w": 5.0})
    assert v["r.x0.x1.r1"][0] == 40 * 1000  # p = g*10 (global g), q = outer's g = s*100
    assert v["r.xd.x2.r1"][0] == 40


def test_a_variable_shadowed_everywhere_varies_nothing():
    text = "shadow\n.param g=1\n.subckt s a params: g=2\nR1 a 0 {g}\n.ends\nX1 n s\n"
    par = make(text, ["g"])
    assert par.varying == ()
    assert par.values({"g": [1.0, 2.0]}) == {}


def test_long_chains_of_globals_resolve_without_recursion():
    defs = "\n".join(f".param p{i}={{p{i - 1}+1}}" for i in range(1, 1500))
    par = make(f"chain\n.param p0=1\n{defs}\nR1 a 0 {{p1499}}\n", ["p0"])
    assert par.values({"p0": [1.0, 2.0]})["r1"].tolist() == [1500.0, 1501.0]


# --------------------------------------------------------------------------- the study's netlists
def test_seat_mechatronic_motor_instance_gains_follow_km():
    net = parse_file(NETLISTS / "seat_mechatronic.net")
    variables = [v for v in ("km", "b0", "k1", "m1") if any(p.name == v for p in net.params)]
    par = Parametric(net, variables)
    assert {"e.xm.e1", "f.xm.f1"} <= set(par.varying)  # {sqrt(km)} through km={km}
    assert_matches_reparse(par, random_designs(par, 8, seed=3), 8)


def test_seat_isd_network_matches_reparse():
    net = parse_file(NETLISTS / "seat_isd_network.net")
    par = Parametric(net, ["c11", "k11", "c22", "c33", "b1", "b0", "k1", "m1"])
    assert {"rc11", "lk11", "rc22", "rc33", "cb1", "cb0", "lk1", "c.xh.cm1"} <= set(par.varying)
    assert_matches_reparse(par, random_designs(par, 8, seed=4), 8)


def test_an_earlier_override_is_kept_by_every_design():
    net = parse_file(NETLISTS / "seat_isd_network.net", params={"k1": 20e3})
    par = Parametric(net, ["c11"])
    assert par.netlist_at({"c11": 700.0}).element("lk1").value == 1 / 20e3
    assert_matches_reparse(par, random_designs(par, 3, seed=5), 3)


# --------------------------------------------------------------------------- coupling
MUTUAL = """coupled inductors
.param la=1m lb=4m kc=0.5
V1 a 0 ac 1
L1 a 0 {la}
L2 b 0 {lb}
K1 L1 L2 {kc}
R1 b 0 1k
"""


def test_mutual_gets_the_inductances_of_its_inductors_as_arrays():
    par = make(MUTUAL, ["la"])
    assert par.varying == ("l1", "k1")  # K1's coupling is fixed, its L1 is not
    designs = {"la": np.array([1e-3, 2e-3, 3e-3])}
    assert par.values(designs)["k1"].tolist() == [0.5] * 3
    els = {e.key: e for e in par.elements(designs)}
    k = els["k1"]
    assert isinstance(k, Mutual)
    assert k.inductances[0].tolist() == [1e-3, 2e-3, 3e-3]
    assert k.inductances[1].tolist() == [4e-3] * 3
    assert els["l2"] is par.netlist.element("l2") and els["r1"] is par.netlist.element("r1")
    for i, la in enumerate(designs["la"]):
        ref = par.netlist_at({"la": la}).element("k1")
        assert (k.inductances[0][i], k.inductances[1][i]) == ref.inductances


def test_a_coupling_outside_0_1_is_nan_for_that_design():
    par = make(MUTUAL, ["kc"])
    v = par.values({"kc": [0.5, 1.0, 1.5, 0.0]})["k1"]
    assert v[:2].tolist() == [0.5, 1.0] and np.isnan(v[2:]).all()
    # as a netlist, |k| > 1 is valid (ngspice runs it) and draws a warning
    net = par.netlist_at({"kc": 1.5})
    assert any("|k| > 1" in w.message for w in net.warnings)


# --------------------------------------------------------------------------- shapes, NaN
def test_scalar_and_single_designs_give_shape_1():
    par = make(CHAIN, ["a", "k1"])
    for designs in ({"a": 3.0}, {"a": np.array([3.0])}, {"a": 3.0, "k1": np.array([3.0])}, {}):
        values = par.values(designs)
        assert all(v.shape == (1,) for v in values.values())
    assert par.values({})["r1"][0] == par.netlist.element("r1").value
    assert par.values({"a": np.array([])})["r1"].shape == (0,)


def test_invalid_designs_are_nan_only_where_the_parser_refuses():
    text = CHAIN.replace("R1 in out {c}", "R1 in out {sqrt(a-1)}")
    par = make(text, ["a", "k1"])
    a = np.array([2.0, 0.5, 3.0])
    v = par.values({"a": a})
    assert np.isnan(v["r1"]).tolist() == [False, True, False]
    assert np.isfinite(v["c1"]).all()
    assert par.valid({"a": a}).tolist() == [True, False, True]
    with pytest.raises(NetlistError, match="sqrt"):
        par.netlist_at({"a": 0.5})
    assert_matches_reparse(par, {"a": a[[0, 2]]}, 2)


def test_zero_resistance_and_unused_broken_parameters_are_invalid():
    text = "zero\n.param a=3 spare={1/(a-2)}\nR1 x 0 {a-1}\nC1 x 0 {a}\n"
    par = make(text, ["a"])
    a = np.array([1.0, 2.0, 3.0])
    assert np.isnan(par.values({"a": a})["r1"]).tolist() == [True, False, False]
    assert par.valid({"a": a}).tolist() == [False, False, True]  # spare fails at a=2
    for bad in (1.0, 2.0):
        with pytest.raises(NetlistError):
            par.netlist_at({"a": bad})


# --------------------------------------------------------------------------- refusals
def test_unknown_variable_lists_the_known_ones():
    with pytest.raises(ParametricError, match=r"'zz' is not a global \.param.*a, b, c, k1"):
        make(CHAIN, ["a", "zz"])
    with pytest.raises(ParametricError, match="'p' is not a global"):  # a subcircuit default
        make(HIERARCHY, ["p"])


@pytest.mark.parametrize("card, named", [
    ("V1 in 0 ac {k1}", "AC magnitude of V1"),
    ("V1 in 0 dc {k1/3} ac 1", "DC value of V1"),
    ("V1 in 0 ac 1 sin(0 {k1} 10)", "transient waveform of V1"),
])
def test_a_variable_in_a_source_is_refused_naming_it(card, named):
    text = CHAIN.replace("V1 in 0 ac 1", card)
    with pytest.raises(ParametricError, match=rf"variable 'k1' changes the {named}") as info:
        make(text, ["a", "k1"])
    assert info.value.diagnostics[0].loc.line == text.splitlines().index(card) + 1


def test_a_variable_in_an_analysis_card_or_an_initial_condition_is_refused():
    text = CHAIN.replace(".ac dec 5 1 100", ".ac dec 5 1 {100*a}")
    with pytest.raises(ParametricError, match=r"variable 'a' changes the \.ac card \(line 10\)"):
        make(text, ["a", "k1"])
    text = CHAIN.replace("L1 out 0 {min(a, k1)*1m}", "L1 out 0 1m ic={k1}")
    with pytest.raises(ParametricError, match=r"initial condition \(ic=\) of L1"):
        make(text, ["k1"])
    with pytest.raises(ParametricError, match=r"variable 'a' changes the \.options card"):
        make(CHAIN + ".options seed={a*10}\n", ["a", "k1"])


def test_a_variable_reaching_a_source_through_an_instance_is_refused():
    text = ("through\n.param amp=2\n.subckt drive a params: x=1\nV1 a 0 ac {x}\n.ends\n"
            "Xd n drive x={amp}\nR1 n 0 1k\n")
    with pytest.raises(ParametricError, match=r"AC magnitude of v\.xd\.v1"):
        make(text, ["amp"])


def test_bad_designs_are_refused():
    par = make(CHAIN, ["a", "k1"])
    with pytest.raises(ParametricError, match=r"'b' is not one of the variables \(a, k1\)"):
        par.values({"b": 1.0})
    with pytest.raises(ParametricError, match="different lengths"):
        par.values({"a": np.ones(3), "k1": np.ones(4)})
    with pytest.raises(ParametricError, match="shape"):
        par.values({"a": np.ones((2, 2))})
    with pytest.raises(ParametricError, match="given twice"):
        par.values({"a": 1.0, "A": 2.0})


def test_a_string_netlist_needs_its_text_to_be_checked():
    with pytest.raises(ParametricError, match="text="):
        Parametric(parse_string(CHAIN), ["a"])
    assert Parametric(parse_string(CHAIN), []).varying == ()


def test_the_self_check_catches_a_value_that_is_not_followed(monkeypatch):
    def slightly_off(node, env):  # 1e-12 relative: beyond rounding, as a missed scope would be
        return evaluate_array(node, env) * (1 + 1e-12)

    monkeypatch.setattr(pm, "evaluate_array", slightly_off)
    with pytest.raises(ParametricError, match="cannot follow how R1 depends") as info:
        make(CHAIN, ["a"])
    assert isinstance(info.value, NetlistError) and isinstance(info.value, ValueError)
