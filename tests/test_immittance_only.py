"""``immittance --only``: a part of a netlist, exact rationals, the factored form.

Oracles, none of them the solver under test:

* the study's Formula 13, c11 ∥ [k11 in series with (c33 ∥ (c22 in series with b1))],
  built here as a series/parallel combination of the five elements' admittances from
  the values as typed in ``paper_params.lib`` (``Fraction`` of the ``.param`` text) and
  evaluated at a few s — exact equality, not a tolerance;
* :func:`analog.immittance.admittance` (eigenvalues, floats) on the shipped
  ``t_network.net``, the same network with its seat held still;
* the subcircuit selected with ``--only`` against the same subcircuit written as a file
  of its own.
"""
from __future__ import annotations

import re
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy

from analog.immittance import admittance
from circuits import parse_file, parse_string
from circuits.cli import main
from circuits.exact import exact_values
from circuits.immittance import PortError, port_immittance
from circuits.selection import SelectionError

ROOT = Path(__file__).resolve().parents[1]
SEAT = str(ROOT / "netlists" / "seat_isd_network.net")
S = sympy.Symbol("s")


def _run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(["immittance", *args])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def _typed(net, name: str) -> Fraction:
    """A .param as typed in the file (its text), read by Python's Fraction."""
    return Fraction(next(p.expr for p in net.params if p.name == name))


@pytest.fixture(scope="module")
def seat():
    return parse_file(SEAT)


@pytest.fixture(scope="module")
def network(seat):
    return port_immittance(seat, "base", "seat", only=["@network"])


def test_network_alone_is_formula_13_exactly(seat, network):
    c11, c22, c33, k11, b1 = (_typed(seat, x) for x in ("c11", "c22", "c33", "k11", "b1"))

    def formula_13(s: Fraction) -> Fraction:
        def series(*ys):
            return 1 / sum(1 / y for y in ys)
        inner = c33 + series(c22, b1 * s)  # c33 ∥ (c22 – b1)
        return c11 + series(k11 / s, inner)  # c11 ∥ (k11 – inner)

    assert all(network.num_exact + network.den_exact)
    assert all(c.is_Rational for c in network.exact_num + network.exact_den)
    for s in (Fraction(1), Fraction(7, 3), Fraction(50), Fraction(1, 1000)):
        got = network.expression.subs(S, sympy.Rational(s.numerator, s.denominator))
        want = formula_13(s)
        assert got == sympy.Rational(want.numerator, want.denominator), s
    assert network.only == ("Rc11", "Lk11", "Rc33", "Rc22", "Cb1")
    assert network.origin.startswith("*@ network at ") and network.sources == ()


def test_element_list_in_any_case_is_the_declared_network(seat, network):
    listed = port_immittance(seat, "BASE", "seat", only=["rc11", "LK11", "Rc33", "rC22", "Cb1"])
    assert (listed.exact_num, listed.exact_den) == (network.exact_num, network.exact_den)


def test_network_agrees_with_analog_on_the_shipped_t_network(network):
    num, den = admittance(parse_file(str(ROOT / "netlists" / "t_network.net")), "base", "0")
    num, den = np.asarray(num) / den[0], np.asarray(den) / den[0]
    assert np.allclose(network.num, num, rtol=1e-9, atol=0)
    assert np.allclose(network.den, den, rtol=1e-9, atol=0)


def test_subcircuit_equals_itself_written_as_a_file(tmp_path, seat):
    lib = ROOT / "netlists" / "lib"
    alone = tmp_path / "human.net"
    alone.write_text(f"the seated human alone\n.include {lib / 'paper_params.lib'}\n"
                     f".include {lib / 'human.lib'}\nXh seat seat_human\n.end\n")
    want = port_immittance(parse_file(str(alone)), "seat", "0")
    for name in ("Xh", "seat_human"):  # the instance, or its definition (one instance)
        got = port_immittance(seat, "seat", "0", only=[name])
        assert (got.exact_num, got.exact_den) == (want.exact_num, want.exact_den), name
    assert len(want.den) == 9 and all(want.num_exact + want.den_exact)


def test_values_are_exact_as_typed():
    net = parse_string("t\n.param c11=400 km=4055\nR1 p 0 1.5k\nR2 p 0 {1/c11}\n"
                       "E1 q 0 p 0 {sqrt(km)}\nR3 q 0 1\n.end\n")
    got = exact_values(net)
    assert got["r1"].value == 1500 and got["r2"].value == sympy.Rational(1, 400)
    assert got["e1"].value == sympy.sqrt(4055) and all(v.exact for v in got.values())
    r = port_immittance(net, "p", "0")
    assert r.exact_num == (sympy.Rational(1, 1500) + 400,) and r.num_exact == (True,)


def test_a_subcircuit_parameter_stays_exact():
    r = port_immittance(parse_file(str(ROOT / "netlists" / "transformer_match.net")), "pri", "0")
    assert r.exact_num == (sympy.Rational(1, 50) + sympy.Rational(16, 800),)  # 1/rsrc + n²/rload


def test_a_long_literal_is_inexact_and_said_so(tmp_path, capsys):
    path = tmp_path / "in.net"
    path.write_text("long literal\nR1 p 0 0.12345678901234567\nC1 p 0 2\n.end\n")
    r = port_immittance(parse_file(str(path)), "p", "0")
    assert r.exact_num[0] == 2 and r.num_exact == (True, False)
    code, out, _ = _run(capsys, str(path), "--port", "p", "0")
    assert code == 0
    assert "exact: only the coefficients of N(s) s**1; of D(s) s**0" in out
    assert "more than 15 significant digits" in out


def test_factored_form_reads_back_and_its_roots_are_analogs(capsys, network):
    code, out, err = _run(capsys, SEAT, "--port", "base", "seat", "--only", "@network")
    assert code == 0, err
    line = re.search(r"^factored over the rationals: Y\(s\) = (.*)$", out, re.M).group(1)
    assert sympy.simplify(sympy.sympify(line, locals={"s": S}) - network.expression) == 0
    num, den = admittance(parse_file(str(ROOT / "netlists" / "t_network.net")), "base", "0")
    for which, poly in (("zeros", num), ("poles", den)):
        shown = re.search(rf"^{which}: (.*)$", out, re.M).group(1)
        roots = sorted(float(x) for x in re.findall(r"s = ([^,]+)", shown))
        assert np.allclose(roots, sorted(np.roots(poly).real), rtol=1e-9), which
    assert "exact: every coefficient" in out and "only: Rc11 Lk11 Rc33 Rc22 Cb1" in out


def test_rational_roots_are_printed_exactly(tmp_path, capsys):
    path = tmp_path / "rc.net"
    path.write_text("series RC\nR1 p a 1\nC1 a 0 2\n.end\n")  # Y = 2s/(2s + 1)
    code, out, _ = _run(capsys, str(path), "--port", "p", "0")
    assert code == 0
    assert "zeros: s = 0 (exact)" in out and "poles: s = -1/2 (exact)" in out


BENCH = """bench
V1 p q 0
R1 p q 1
Vs a 0 0
Ra a 0 1
F1 p 0 Vs 2
Rb p 0 1
Lf m k 1
Rc q r 1
X1 p 0 half
X2 q 0 half
.subckt half a b
R1 a b 2
.ends half
.end
"""


@pytest.mark.parametrize("port, only, message", [
    (("p", "q"), ["Rx"], "--only Rx: no element, subcircuit instance or definition"),
    (("p", "q"), ["R"], "did you mean"),
    (("p", "q"), ["@network"], "declares no network"),
    (("p", "q"), ["Ra"], "--port: node 'p' is not a node of the selected elements"),
    (("p", "q"), ["V1", "R1"], "the port p-q is short-circuited"),
    (("p", "0"), ["Rb", "Lf", "Rb"], ":8:1: Lf (nodes k, m) have no connection"),
    (("p", "0"), ["F1", "Rb"], ":6:1: F1 reads Vs, which the selection leaves out"),
    (("p", "0"), ["half"], "the subcircuit 'half' has 2 instances (x1, x2)"),
    (("p", "q"), ["Rb", "Rc"], "leaves the port p-q open"),
])
def test_selection_errors_exit_2_located(tmp_path, capsys, port, only, message):
    path = tmp_path / "bench.net"
    path.write_text(BENCH)
    code, out, err = _run(capsys, str(path), "--port", *port, "--only", *only)
    assert code == 2 and out == "", out
    assert err.startswith("error: ") and message in err and "Traceback" not in err, err
    with pytest.raises((PortError, SelectionError)):
        port_immittance(parse_file(str(path)), *port, only=only)


def test_an_unknown_network_member_is_located_in_the_file(tmp_path, capsys):
    text = "declared\n*@ network R1 Rq\nR1 p 0 1\n.end\n"
    path = tmp_path / "net.net"
    path.write_text(text)
    code, _, err = _run(capsys, str(path), "--port", "p", "0", "--only", "@network")
    col = text.splitlines()[1].index("Rq") + 1
    assert code == 2 and f"{path}:2:{col}: no element" in err and "'Rq'" in err, err


def _agrees_with_analog(net, p: str, n: str, r) -> None:
    num, den = admittance(net, p, n)
    for x in (0.37j, 2.1 + 5j, 40j):
        got = np.polyval(r.num, x) / np.polyval(r.den, x)
        want = np.polyval(num, x) / np.polyval(den, x)
        assert abs(got - want) <= 1e-9 * abs(want), x


def test_the_motor_two_port_stays_exact_and_agrees_with_analog():
    """K = sqrt(km) on both sides of the motor: the algebraic number cancels to km."""
    net = parse_file(str(ROOT / "netlists" / "seat_mechatronic.net"))
    r = port_immittance(net, "base", "seat")
    assert all(r.num_exact + r.den_exact) and all(c.is_Rational for c in r.exact_num + r.exact_den)
    _agrees_with_analog(net, "base", "seat", r)


def test_coupling_and_temperature_scaling_against_analog():
    k = parse_string("mutual\nL1 a 0 1m\nL2 b 0 4m\nK1 L1 L2 0.9\nR2 b 0 50\nR1 a 0 1k\n.end\n")
    r = port_immittance(k, "a", "0")
    assert all(r.num_exact + r.den_exact)
    _agrees_with_analog(k, "a", "0", r)
    tc = parse_string("tc\nR1 a 0 1k tc1=0.01\nC1 a 0 1u\n.temp 50\n.end\n")
    r = port_immittance(tc, "a", "0")
    assert not any(r.num_exact + r.den_exact) and "scaled by a float" in r.inexact[0]
    _agrees_with_analog(tc, "a", "0", r)


def test_a_long_literal_in_a_param_is_read_as_typed():
    net = parse_string("t\n.param twopi=6.283185307179586\nR1 p 0 {twopi*1k}\n.end\n")
    assert exact_values(net)["r1"].value == sympy.Rational("6283.185307179586")
