"""E/G ``VALUE={expr}`` and ``POLY(n)`` on E, F, G, H: linear forms against ngspice 39
live (op, ac and tran from one run), and the refusals of nonlinear forms."""
import numpy as np
import pytest

from analog.ac import ac
from analog.ngspice import run
from analog.op import op
from analog.transient import tran
from circuits import parse_string
from circuits.errors import NetlistError
from circuits.writer import to_net, to_ngspice

# every spelling ngspice 39 takes (checked live): VALUE=, value = , VALUE {…}, vol= on E,
# cur= on G;
# controls v(a), v(a,b), i(V) and i(E) (ngspice measures an E's current too);
# corners of the PULSE on multiples of tstep, so both sides are exact at the samples
DECK = """linear controlled sources
.param k=2 off=1
V1 a 0 DC 2 AC 1 PULSE(0 2 1u 1u 1u 2u 10u)
V2 b 0 DC 3 AC 0.5 90
R1 a 0 1k
R2 b 0 1k
E1 o1 0 VALUE={k*v(a) - v(a,b) + off}
E2 o2 0 value = {3*v(b)/2 + 0.5 - (v(a) - 2*v(b))*4}
E3 o3 0 vol='v(a)*4 + k*k'
G1 0 o4 cur={2m*v(a)+1m}
G2 0 o5 VALUE={i(V2)*3 + i(E1)}
E4 o6 0 POLY(2) a 0 b 0 0.5 2 3
F1 0 o7 POLY(2) V1 V2 1m 2 3
H1 o8 0 POLY(1) V1 1 1k
G3 0 o9 POLY(2) (a,0) (b,a) 0 1m -2m 0 0
E5 o10 0 VALUE {v(o1)/4}
R4 o4 0 1k
R5 o5 0 1k
R7 o7 0 1k
R9 o9 0 1k
R1o o1 0 1k
Rf o10 f 1k
Cf f 0 1n
.op
.ac dec 5 1k 1meg
.tran 0.5u 8u
.dc V2 0 3 1.5
.save all
.end
"""
OUTS = [f"v(o{k})" for k in range(1, 11)]


@pytest.mark.ngspice
def test_value_and_poly_agree_with_ngspice(ngspice):
    net = parse_string(DECK)
    ref = run(DECK, executable=ngspice)
    x = op(net)
    for o in OUTS:  # a direct solve of a well-conditioned 20-unknown system
        assert x[o] == pytest.approx(ref.op[o][0], rel=1e-12, abs=1e-15), o
    pac = ref.plot("ac")
    r = ac(net, pac.vectors["frequency"].real, probes=OUTS + ["v(f)"])
    for o in OUTS + ["v(f)"]:
        assert np.allclose(r[o], pac.vectors[o], rtol=1e-9, atol=1e-15), o
    from analog.dc import dc
    pdc, rdc = ref.plot("dc"), dc(net)
    for o in OUTS:
        assert np.allclose(rdc[o], pdc.vectors[o].real, rtol=1e-12, atol=1e-14), o
    back = run(to_ngspice(net), executable=ngspice).op  # as written back, for ngspice
    for o in OUTS:
        assert back[o][0] == pytest.approx(ref.op[o][0], rel=1e-12, abs=1e-15), o
    pt = ref.plot("tran")
    rt = tran(net)
    for o in OUTS[:-1]:  # algebraic outputs: piecewise linear, exact on both sides
        ours = np.interp(pt.vectors["time"], rt.time, rt[o])
        assert np.allclose(ours, pt.vectors[o], rtol=0, atol=1e-9), o


def test_decomposition_is_exact_and_written_back():
    net = parse_string(DECK)
    e2 = net.element("E2")
    assert e2.dc == 0.5
    assert {c.text: c.gain for c in e2.terms} == {"v(b)": 1.5 + 8.0, "v(a)": -4.0}
    back = parse_string(to_net(net))
    assert op(back)["v(o2)"] == op(net)["v(o2)"]
    assert back.element("F1").terms == net.element("F1").terms


@pytest.mark.parametrize("card, tree", [
    # nonlinear in the controls: a behavioural source (circuits.behavioural), the tree
    # with its controls numbered #0, #1 ... in order of appearance
    ("E9 x 0 VALUE={v(a)*v(b)}", "(#0 * #1)"),
    ("E9 x 0 VALUE={1 + sin(v(a))}", "(1.0 + sin(#0))"),
    ("E9 x 0 VALUE={2/v(a)}", "(2.0 / #0)"),
    ("E9 x 0 VALUE={v(a)**2}", "pow(#0, 2.0)"),
    ("G9 x 0 cur={time*1m}", "(time * 0.001)"),
    ("E9 x 0 VALUE={v(a) > 1}", "(#0 > 1.0)"),
    ("E9 x 0 POLY(1) a 0 0 1 0.5", "((0.0 + (1.0 * #0)) + ((0.5 * #0) * #0))"),
    ("F9 x 0 POLY(2) V1 V1 0 1 1 0 0 3", "(((0.0 + (1.0 * #0)) + (1.0 * #0)) + ((3.0 * #0) * #0))"),
    ("E9 x 0 TABLE {v(a)} = (0,0) (1,1)", "#table(#0, 0.0, 0.0, 1.0, 1.0)"),
])
def test_nonlinear_forms_are_behavioural_sources(card, tree):
    text = f"t\nV1 a 0 1\nR1 a 0 1\nR2 x 0 1\n{card}\n.end\n"
    e = parse_string(text, "deck.cir").elements[-1]
    assert type(e).__name__ == "Behavioural" and e.key_text == tree
    assert e.kind == ("v" if card[0] in "EH" else "i")


@pytest.mark.parametrize("card, words", [
    ("E9 x 0 VALUE={max(0,i(R1))}", "i(r1) reads a branch current, but 'r1' is a Resistor"),
    ("E9 x 0 VALUE={i(Vnone)}", "'vnone' does not exist"),
    ("E9 x 0 VALUE={k*v(a)}", "undefined parameter 'k'"),
    ("E9 x 0 VALUE=", "VALUE needs an expression"),
    ("E9 x 0 LAPLACE {v(a)} = {1/(1+s)}", "LAPLACE is not taken by ngspice 39"),
    ("E9 x 0 VALUE={2*v(a)} 3", "unexpected '3' after the VALUE expression"),
    ("E9 x 0 POLY(0) a 0 1", "POLY(n) needs a positive integer n"),
    ("E9 x 0 POLY(2) a 0 1", "POLY(2) needs 2 node pairs"),
    ("E9 x 0 POLY(2) a 0 1 2", "POLY(2) needs its coefficients p0 p1 ..."),
])
def test_malformed_forms_are_located(card, words):
    text = f"t\nV1 a 0 1\nR1 a 0 1\nR2 x 0 1\n{card}\n.end\n"
    with pytest.raises(NetlistError) as err:
        parse_string(text, "deck.cir")
    assert "deck.cir:5:" in str(err.value) and words in str(err.value), str(err.value)


def test_exact_immittance_refuses_a_value_source():
    from circuits.immittance import PortError, port_immittance

    with pytest.raises(PortError, match=r"deck.cir:7:1: E1 is a VALUE/POLY source, whose gains are "
                       "not solved exactly"):
        port_immittance(parse_string(DECK, "deck.cir"), "o1")


SUB = """VALUE inside a subcircuit: its parameters, nodes and i() names are the instance's
.subckt amp in out k=2
Vs in x 0
Rx x 0 1k
E1 out 0 VALUE={k*v(in) + 1k*i(Vs) - v(x, 0)}
G1 0 out POLY(1) (in, x) 0 1m
.ends
V1 a 0 DC 1
X1 a o amp k=3
X2 a p amp
R2 o 0 1k
R3 p 0 1k
.op
.end
"""


@pytest.mark.ngspice
def test_value_inside_a_subcircuit(ngspice):
    ref = run(SUB, executable=ngspice).op
    x = op(parse_string(SUB))
    for o in ("v(o)", "v(p)"):
        assert x[o] == pytest.approx(ref[o][0], rel=1e-12), o


@pytest.mark.parametrize("card", [".tf v(o1) E1", ".noise v(o1) E1 dec 1 1 10"])
def test_a_value_source_is_no_analysis_input(card):
    with pytest.raises(NetlistError, match=r"input must be an? (independent )?V or I source"):
        parse_string(DECK.replace(".end", card + "\n.end"))
