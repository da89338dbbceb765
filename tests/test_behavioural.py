"""Behavioural sources (B, nonlinear E/G/F/H): parsing, derivative trees, the device group.

The group is checked against ngspice 39 live without any solver of ours: at
ngspice's own operating point the MNA residual ``G x + f(x) − B u`` must vanish (every
value, sign and stamp), and ngspice's AC analysis about that point, with the two
controls driven by 1 and j, gives each source's two partial derivatives (real and
imaginary part), which must equal our Jacobian — including ngspice's choices at the
kinks (abs, uramp, min/max ties, pwl corners, ?:).
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from analog.mna import assemble
from analog.ngspice import run
from analog.nonlinear.device import EvalContext, Index, groups_for
from circuits import parse_string
from circuits.behavioural import array_functions
from circuits.errors import NetlistError
from circuits.expr import parse_expr
from circuits.expr_array import evaluate_array
from circuits.expr_diff import derivative

A0, B0 = 0.0, -0.7  # the operating point: a at the kinks (0 is exact in a solve)
# (name, expression): each a B V= source on its own node, read as v(name)
EXPRESSIONS = [
    ("fric", "tanh(v(a,b)/0.1)*2"),
    ("absa", "abs(v(a))"), ("ramp", "uramp(v(a))"), ("step", "u(v(a))*v(b)"),
    ("mintie", "min(v(a), 0)"), ("maxtie", "max(0, v(a))"), ("minab", "min(v(b), v(a))"),
    ("corner", "pwl(v(a), -1,0, 0,1, 1,3) + pwl(v(b), -1,0, -0.5,1, 1,2)"), ("pwlout", "pwl(v(a)+5, -1,0, 1,3)"),
    ("tern", "v(a) >= 0 ? 2*v(a) + v(b) : 3*v(a)"),
    ("stop", "v(b) > 0.05 ? 1e4*(v(b)-0.05) : (v(b) < -0.05 ? 1e4*(v(b)+0.05) : 0)"),
    ("powb", "pow(v(b), 3)"), ("pwrb", "pwr(v(b), 2.5)"), ("caret", "v(b)^2 + v(b)**3"),
    ("powg", "pow(v(a)+2, v(b))"), ("pwrg", "pwr(v(b), v(a)+1.5)"), ("powc", "pow(2, v(b))"),
    ("u2", "u2(v(b)+1.2)"), ("smooth", "exp(v(b)) + ln(v(b)+3) + sqrt(v(b)+3) + log10(v(b)+3)"),
    ("trig", "sin(v(b)) + cos(v(b)) + tan(v(b)) + atan(v(b)) + sinh(v(b)) + cosh(v(b))"),
    ("inv", "asinh(v(b)) + acos(v(b)/3) + asin(v(b)/3) + atanh(v(b)/3) + acosh(v(b)+3)"),
    ("round", "floor(v(b)*3) + ceil(v(b)*3) + nint(v(b)*3) + sgn(v(b))"),
    ("logic", "(v(a) < 1 && v(b) > -3) || !v(a)"),
    ("quot", "v(b)/(1+v(a)^2) - v(a)/v(b)"),
    ("cur", "i(vi)*1k + v(a)*v(b)"), ("temp", "temper*v(b) + time"),
]
DECK = """behavioural sources at a point
.options reltol=1e-9 abstol=1e-15 vntol=1e-12
va a 0 dc {a0} ac 1
vb b 0 dc {b0} ac 1 90
ii 0 c dc 2m
vi c 0 dc 0
{sources}
bi1 n1 0 i=v(b)^2 m=2 tc1=0.01 tc2=1e-4 temp=50
r1 n1 0 1
bv6 n6 0 v=v(b)*3 m=3 tc1=0.02 dtemp=4
bv7 n7 0 v=v(b)*3 reciproctc=1 tc1=0.02 temp=40 dtemp=4
e2 n2 0 value={{v(a)*v(b) + 1}}
g3 n3 0 table {{v(b)}} = (-1,0) (0,1) (1,4)
r3 n3 0 1
e4 n4 0 poly(2) a 0 b 0 1 2 3 4 5 6 7
f5 n5 0 poly(1) vi 0 1 1k
r5 n5 0 1
.op
.ac lin 1 1 1
.end
"""


def _deck() -> str:
    sources = "\n".join(f"b{name} {name} 0 v={expr}" for name, expr in EXPRESSIONS)
    return DECK.format(a0=A0, b0=B0, sources=sources)


def _index(system) -> Index:
    return Index(node=system.node_row, branch=system.branch_row, size=system.size)


@pytest.mark.ngspice
def test_values_and_derivatives_are_ngspices_at_its_operating_point(ngspice):
    text = _deck()
    result = run(text)
    op, ac = result.plot("op").vectors, result.plot("ac").vectors
    net = parse_string(text)
    system = assemble(net, sparse=False)
    (group,) = groups_for(net.elements, _index(system))
    x = np.zeros(system.size)
    for node in system.nodes:
        x[system.node_row(node)] = op[f"v({node})"][0]
    for b in system.branches:
        x[system.branch_row(b)] = op.get(f"i({b.lower()})", [0.0])[0]
    loaded = group.load(x, EvalContext(), group.initial_state())
    f = np.zeros(system.size)
    np.add.at(f, loaded.f_rows, loaded.f_vals)
    residual = system.G @ x + f - system.B @ system.dc_vector()
    scale = np.abs(system.G) @ np.abs(x) + np.abs(f) + 1.0
    assert np.all(np.abs(residual) <= 1e-12 * scale), \
        {n: residual[system.node_row(n)] for n in system.nodes if abs(residual[system.node_row(n)]) > 1e-12}
    jac = np.zeros((system.size, system.size))
    np.add.at(jac, (loaded.j_rows, loaded.j_cols), loaded.j_vals)
    a, b = system.node_row("a"), system.node_row("b")
    for name, _ in EXPRESSIONS + [("n2", ""), ("n4", "")]:
        e = net.element(f"b{name}") if name[0] != "n" else net.element(f"e{name[1]}")
        k = system.branch_row(e.name)  # the branch row reads v(out) − F(x)
        ours = complex(-jac[k, a], -jac[k, b])
        assert ours == pytest.approx(ac[f"v({name})"][0], rel=1e-12, abs=1e-15), name
    for name, r in (("n1", 1.0), ("n3", 1.0)):  # I= sources into 1 Ω: v = −F
        k = system.node_row(name)
        ours = complex(jac[k, a], jac[k, b]) * -r
        assert ours == pytest.approx(ac[f"v({name})"][0], rel=1e-12, abs=1e-15), name


@pytest.mark.parametrize("text, x0, slope", [
    # exact slopes at the kinks, as ngspice 39 defines them (checked live above)
    ("abs(x)", 0.0, 0.0), ("uramp(x)", 0.0, 0.5), ("u(x)", 0.0, 0.0),
    ("min(x, 0)", 0.0, 0.0), ("min(0, x)", 0.0, 1.0), ("max(x, 0)", 0.0, 0.0),
    ("pwl(x, 0,0, 1,1, 2,4)", 1.0, 3.0), ("pwl(x, 0,0, 1,1, 2,4)", -5.0, 1.0),
    ("pwl(x, 0,0, 1,1, 2,4)", 9.0, 3.0), ("x >= 0 ? 2*x : 3*x", 0.0, 2.0),
    ("pow(x, 3)", -2.0, -12.0), ("pow(x, 1)", 0.0, 1.0), ("pwr(x, 3)", -2.0, 12.0),
    ("x^2", -3.0, -6.0), ("tanh(x/0.125)", 0.0, 8.0), ("u2(x)", 0.5, 1.0),
    ("sgn(x)*x", 0.0, 0.0), ("floor(x)+ceil(x)+nint(x)", 0.3, 0.0),
])
def test_derivative_at_kinks_is_exact(text, x0, slope):
    from circuits.behavioural import normalise

    tree = _normalised(text, normalise)
    d = derivative(tree, "#0")
    assert float(evaluate_array(d, {"#0": x0}, array_functions())) == slope


def _normalised(text, normalise):
    """``text`` in the variable x (read as control #0)."""
    class Ctl:
        terms = []

        def name(self, q, arg, off):
            from circuits.expr import Name
            return Name("#0", off)
    tree = parse_expr(re.sub(r"\bx\b", "v(x)", text))
    return normalise(tree, text, lambda n, o: 0.0, Ctl())


SMOOTH = ["tanh(x/0.1)*x^3", "exp(x)*sin(x) / (1 + x*x)", "pow(x+3, x)", "pwr(x, 2.5)",
          "sqrt(x+4) - ln(x+3) + log10(x+5)", "atan(x) + asinh(x) + cosh(x) + tan(x/2)",
          "acos(x/3) + asin(x/3) + atanh(x/3) + acosh(x+4)", "pow(2, x) * pwr(x, x+3)",
          "x > 0.1 ? x^4 : -x*x", "min(x, 0.2*x+0.1) + max(x*x, 0.5)"]


@pytest.mark.parametrize("text", SMOOTH)
def test_derivative_trees_agree_with_a_finite_difference(text):
    """A CHECK only (the derivative is exact): Richardson-extrapolated central
    differences at 200 points away from the kinks agree to 1e-8 relative."""
    from circuits.behavioural import normalise

    tree = _normalised(text, normalise)
    d = derivative(tree, "#0")
    xs = np.linspace(-0.93, 0.97, 200)
    funcs = array_functions()

    def f(v):
        return evaluate_array(tree, {"#0": v}, funcs)
    h = 1e-3
    fd1 = (f(xs + h) - f(xs - h)) / (2 * h)
    fd2 = (f(xs + h / 2) - f(xs - h / 2)) / h
    fd = (4 * fd2 - fd1) / 3  # O(h^4)
    exact = evaluate_array(d, {"#0": xs}, funcs)
    kink = np.zeros_like(xs, dtype=bool)
    for k in (0.1, 0.2 * xs + 0.1, np.sqrt(0.5)):  # the ?: and min/max switch points
        kink |= np.abs(xs - k) < 2 * h
    kink |= np.abs(xs - 0.125) < 2 * h  # min(x, 0.2x+0.1) tie
    assert np.allclose(exact[~kink], fd[~kink], rtol=1e-8, atol=1e-8)


def test_breakpoints_from_time_in_pwl_and_steps():
    net = parse_string("t\nb1 a 0 v=pwl(time, 0,0, 1m,1, 3m,1) + u(time-2m)\n"
                       "b2 b 0 i=uramp(time - 0.5m) * (time > 4m)\nr1 b 0 1\n.end\n")
    system = assemble(net)
    (group,) = groups_for(net.elements, _index(system))
    assert list(group.breakpoints(5e-3)) == pytest.approx([0.5e-3, 1e-3, 2e-3, 3e-3, 4e-3])


def test_sources_of_one_tree_are_one_part():
    cards = "\n".join(f"b{k} n{k} 0 i=tanh(v(n{k})/0.1)" for k in range(50))
    net = parse_string(f"t\n{cards}\n.end\n")
    system = assemble(net)
    (group,) = groups_for(net.elements, _index(system))
    (part,) = group.parts(27.0)
    x = np.linspace(-1, 1, system.size)
    loaded = group.load(x, EvalContext(), None)
    assert np.allclose(loaded.f_vals, np.tanh(x / 0.1), rtol=1e-15)
    assert np.allclose(loaded.j_vals, (1 - np.tanh(x / 0.1) ** 2) / 0.1, rtol=1e-14)


@pytest.mark.parametrize("card, col, words", [
    ("B1 x 0 v=limit(v(a), 0, 1)", 10, "has no limit()"),
    ("B1 x 0 v={table(v(a), 0, 0, 1, 1)}", 11, "has no table()"),
    ("B1 x 0 i=atan2(v(a), 1)", 10, "unknown function 'atan2' in a behavioural source"),
    ("B1 x 0 v=hertz*v(a)", 10, "'hertz' (the AC analysis frequency) is not supported"),
    ("B1 x 0 v=pwl(v(a), 0, 0, 1)", 10, "needs at least two (x, y) points"),
    ("B1 x 0 v=pwl(v(a), 1, 0, 0, 1)", 10, "the pwl() x values must increase"),
    ("B1 x 0 v=pwl(v(a), 0, v(a), 1, 1)", 23, "the pwl() points must be constants"),
    ("B1 x 0 v=sqrt(-1) + v(a)", 10, "not a finite number"),
    ("B1 x 0 v=ddt(v(a))", 10, "ddt()"),
    ("B1 x 0 q=v(a)", 8, "write B1 n+ n- V={expr} or I={expr}"),
    ("B1 x 0 i=v(a) foo=1", 15, "unexpected 'foo'"),
    ("E1 x 0 TABLE {v(a)} = (1,0) (0,1)", 30, "the x values must increase"),
    ("E1 x 0 TABLE {v(a)} = (1,0) (2)", 14, "TABLE needs (x, y) pairs, got 3 numbers"),
    ("G1 x 0 value={limit(v(a), 0, 1)}", 15, "has no limit()"),
])
def test_refusals_are_located(card, col, words):
    text = f"t\nva a 0 1\nrx x 0 1\n{card}\n.end\n"
    with pytest.raises(NetlistError) as err:
        parse_string(text, "deck.cir")
    msg = str(err.value)
    assert f"deck.cir:4:{col}:" in msg and words in msg, msg


def test_unbraced_expression_with_blanks_and_params():
    net = parse_string("t\n.param k=3\n.func sq(x) {x*x}\nva a 0 1\n"
                       "b1 y 0 v = k * sq(v(a)) + 1 tc1=0.5 dtemp=2\n.end\n")
    e = net.element("b1")
    assert e.key_text == "((3.0 * (#0 * #0)) + 1.0)" and e.tc1 == 0.5 and e.dtemp == 2
    assert e.factor(27.0) == 2.0 and not math.isnan(e.factor(27.0))


def test_written_back_the_sources_read_the_same():
    from circuits.writer import to_net

    text = ("t\nva a 0 1\nvb b 0 -2\nb1 y 0 i={v(a) > 0 ? -1.5e-3*v(a,b) : pwl(time, 0,1, 1m,-2)}"
            " m=2 tc1=1m temp=30 reciproctc=1\ne1 z 0 table {v(b)} = (0,0) (1,2)\n"
            "f1 w 0 poly(1) va 0 1 2\ng1 u 0 value={pow(v(b), 2.5)*i(vb)}\nr1 w 0 1\n.end\n")
    net = parse_string(text)
    back = parse_string(to_net(net))
    for name in ("b1", "e1", "f1", "g1"):
        a, b = net.element(name), back.element(name)
        assert (a.key_text, a.factor(27.0), a.terms) == (b.key_text, b.factor(27.0), b.terms)
