"""`.meas` DERIV (computed, which ngspice 39 does not), the ERR refusal, `.meas noise`
through the command line, the heading of every analysis, and `.four`'s options."""
import math
import re
import subprocess

import numpy as np
import pytest

from analog.cli import main
from circuits import NetlistError, parse_string

_LINE = re.compile(r"^(\w+)\s+=\s+(\S+)", re.MULTILINE)
W = 2 * math.pi * 1e3  # the sine's angular frequency [rad/s]
H = 1e-6  # the output step [s] (ngspice's steps are at most tmax = H)
# a parabola's slope at a sample errs by h²/6·max|y'''|, its linear interpolation
# between samples by h²/8·max|y'''| more: for the unit sine y''' ≤ W³
DERIV_ERR = (1 / 6 + 1 / 8) * H ** 2 * W ** 3  # 0.072 V/s of 6283 V/s

DERIV = """deriv deck
V1 in 0 SIN(0 1 1k)
R1 in out 1k
C1 out 0 1u
.tran 1u 3m 0 1u
.meas tran d1 DERIV v(in) AT=0.5m
.meas tran d2 DERIV v(in) AT=0.1234567m
.meas tran d3 DERIV v(in) WHEN v(in)=0.5 RISE=2
.meas tran d4 DERIVATIVE v(out) WHEN v(out)=0.1 RISE=1
.meas tran r4 FIND par('(v(in)-v(out))/1m') WHEN v(out)=0.1 RISE=1
.end
"""
# ngspice's own derivative (its deriv() vector function, read by FIND as DERIV reads it)
ORACLE = DERIV.split(".meas")[0] + """.control
run
let dv = deriv(v(in))
meas tran d1 find dv at=0.5m
meas tran d2 find dv at=0.1234567m
meas tran d3 find dv when v(in)=0.5 rise=2
.endc
.end
"""


def _values(text: str) -> dict:
    return {m.group(1): float(m.group(2)) for m in _LINE.finditer(text)
            if m.group(2) != "failed"}


@pytest.mark.ngspice
def test_deriv_as_ngspice_deriv_and_closed_form(ngspice, tmp_path, capsys):
    deck = tmp_path / "d.cir"
    deck.write_text(DERIV)
    plain = subprocess.run([ngspice, "-b", str(deck)], capture_output=True, text=True,
                           timeout=60)
    # ngspice 39 computes no DERIV form (hence the warning here)
    assert plain.stderr.count("function 'deriv' currently not supported") == 3
    oracle = tmp_path / "o.cir"
    oracle.write_text(ORACLE)
    theirs = _values(subprocess.run([ngspice, "-b", str(oracle)], capture_output=True,
                                    text=True, timeout=60).stdout)
    assert main([str(deck)]) == 0
    cap = capsys.readouterr()
    ours = _values(cap.out)
    assert cap.err.count("ngspice 39 does not compute DERIV") == 4
    assert "d.cir:6:15: warning: .meas d1 DERIV" in cap.err
    for name in ("d1", "d2", "d3"):  # two grids, each within DERIV_ERR; 7 digits printed
        assert ours[name] == pytest.approx(theirs[name], abs=2 * DERIV_ERR + 1e-6 * W), name
    # closed form: d/dt sin(Wt) = W cos(Wt)
    assert ours["d1"] == pytest.approx(W * math.cos(W * 0.5e-3), abs=DERIV_ERR + 1e-6 * W)
    assert ours["d2"] == pytest.approx(W * math.cos(W * 0.1234567e-3),
                                       abs=DERIV_ERR + 1e-6 * W)
    # the second rising crossing of 0.5 is at (π/6 + 2π)/W, found within h²W/8·tan(π/6)
    # by linear interpolation, which moves W cos by W²/2 per second of it
    t3 = (math.pi / 6 + 2 * math.pi) / W
    assert ours["d3"] == pytest.approx(W * math.cos(W * t3),
                                       abs=DERIV_ERR + W ** 3 / 16 * H ** 2 + 1e-6 * W)
    # physics: C dv(out)/dt = (v(in) - v(out))/R; v(out)''' ≤ 0.16·W³ + 0.16/τ³
    assert ours["d4"] == pytest.approx(ours["r4"], abs=0.2 * DERIV_ERR + 1e-5 * ours["r4"])


def test_derivative_of_samples_is_exact_on_a_parabola():
    """The parabola through three samples is the data itself for a quadratic: exact
    slopes on an uneven grid, the ends included."""
    from analog.measure import derivative
    x = np.array([0.0, 0.1, 0.35, 0.4, 1.0, 1.7])
    np.testing.assert_allclose(derivative(x, 3 * x ** 2 - x + 2), 6 * x - 1, rtol=1e-12,
                               atol=1e-12)
    np.testing.assert_array_equal(derivative(x[:2], np.array([1.0, 2.0])), [10.0, 10.0])


@pytest.mark.parametrize("func", ["ERR", "err1", "ERR2", "ERR3"])
def test_err_measures_are_refused_with_the_reason(func):
    with pytest.raises(NetlistError) as exc:
        parse_string(f"t\nV1 a 0 1\nR1 a 0 1\n.meas tran e {func} v(a) v(a)\n.tran 1 2\n.end\n")
    text = str(exc.value)
    assert "<string>:4:14:" in text
    assert (f".meas e {func}: ERR, ERR1, ERR2 and ERR3 are refused: the ngspice 39 manual "
            "lists them but ngspice 39 does not compute them (\"function "
            f"'{func.lower()}' currently not supported\"), so no reference defines their "
            "numbers; measure the error as the RMS or INTEG of a difference, e.g. .meas tran "
            "e RMS par('v(a)-v(b)')") in text


def test_meas_noise_through_the_command_line(tmp_path, capsys):
    """ngspice 39 refuses `.meas noise`; here it is evaluated, printed and written. The
    RC's input-referred noise is the resistor's sqrt(4kTR) at every frequency, its output
    noise that over |1 + j2πfRC|."""
    deck = tmp_path / "n.cir"
    deck.write_text("""n
V1 in 0 AC 1
R1 in out 1k
C1 out 0 1u
.noise v(out) V1 lin 11 100 1.1k
.meas noise n500 FIND onoise AT=500
.meas noise nmax MAX onoise
.meas noise in500 FIND inoise AT=500
.meas noise ratio PARAM='n500/in500'
.end
""")
    en = math.sqrt(4 * 1.380649e-23 * 300.15 * 1e3)
    want = {"n500": en / abs(1 + 2j * math.pi * 500 * 1e-3),
            "nmax": en / abs(1 + 2j * math.pi * 100 * 1e-3), "in500": en}
    want["ratio"] = want["n500"] / en
    assert main([str(deck), "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "Measurements for Noise Analysis" in out
    printed = _values(out)
    rows = (tmp_path / "o" / "n.meas.csv").read_text().splitlines()
    assert rows[0] == "analysis,name,value,reason" and len(rows) == 5
    written = {r.split(",")[1]: float(r.split(",")[2]) for r in rows[1:]}
    assert all(r.startswith("noise,") for r in rows[1:])
    for name, value in want.items():  # a well-conditioned 2-node solve: rounding only
        assert written[name] == pytest.approx(value, rel=1e-12), name
        digits = 6 if name == "ratio" else 7  # PARAM prints %.5e, FIND and MAX %e
        assert printed[name] == pytest.approx(value, rel=5 * 10.0 ** -digits), name


@pytest.mark.ngspice
def test_the_heading_of_every_analysis(ngspice, tmp_path, capsys):
    """Once a deck has a .meas, each measured analysis prints the heading: .op + .tran
    with a .meas tran prints one, as ngspice 39; .ac then prints its own, empty."""
    deck = tmp_path / "h.cir"
    deck.write_text("h\nV1 in 0 DC 1 AC 1 SIN(0 1 1k)\nR1 in out 1k\nC1 out 0 1u\n.op\n"
                    ".tran 10u 1m\n.meas tran y FIND v(out) AT=0.5m\n.end\n")
    ref = subprocess.run([ngspice, "-b", str(deck)], capture_output=True, text=True,
                         timeout=60).stdout
    assert main([str(deck)]) == 0
    ours = capsys.readouterr().out
    for text in (ref, ours):
        assert text.count("Measurements for") == 1
        assert "\n  Measurements for Transient Analysis\n\n" in text
    assert _values(ours)["y"] == pytest.approx(_values(ref)["y"], rel=1e-3)
    deck.write_text(deck.read_text().replace(".op", ".ac dec 10 1 1k"))
    assert main([str(deck)]) == 0
    ours = capsys.readouterr().out
    assert "\n  Measurements for AC Analysis\n\n\n" in ours
    assert ours.count("Measurements for") == 2


FOUR = """four options
V3 sq 0 PULSE(-1 1 0 1u 1u 0.499m 1m)
.tran 1u 3m 0 1u
.options {}
.four 1k v(sq)
.end
"""


@pytest.mark.ngspice
@pytest.mark.parametrize("options, harmonics, grid", [
    ("nfreqs=5 fourgridsize=64", 5, 64), ("nfreqs=3.7 fourgridsize=64.6", 3, 64),
    ("nfreqs=0 fourgridsize=0", 10, 200), ("nfreqs=1", 1, 200)])
def test_four_options_as_ngspice(ngspice, tmp_path, capsys, options, harmonics, grid):
    deck = tmp_path / "f.cir"
    deck.write_text(FOUR.format(options))
    ref = subprocess.run([ngspice, "-b", str(deck)], capture_output=True, text=True,
                         timeout=60).stdout
    assert main([str(deck)]) == 0
    ours = capsys.readouterr().out
    head = (f"  No. Harmonics: {harmonics}, THD: ", f" %, Gridsize: {grid}, Interpolation "
            "Degree: 1")
    rows = []
    for text in (ref, ours):
        line = next(ln for ln in text.splitlines() if ln.startswith("  No. Harmonics"))
        assert line.startswith(head[0]) and line.endswith(head[1]), line
        rows.append([ln.split() for ln in text.splitlines()
                     if re.match(r"^ \d+\s", ln)])
    assert len(rows[0]) == len(rows[1]) == harmonics
    for theirs, mine in zip(*rows):
        # a square wave sampled on the same grid: the odd harmonics to the printed
        # digits; the even ones are rounding noise (< 1e-15) in both
        if float(theirs[2]) > 1e-12:
            assert mine[1:] == theirs[1:], (mine, theirs)


def test_four_options_must_be_numbers():
    with pytest.raises(NetlistError, match=r"<string>:3:17: .*option nfreqs needs a number"):
        parse_string("t\nV1 a 0 1\n.options nfreqs=many\n.four 1k v(a)\n.tran 1 2\n.end\n")


@pytest.mark.ngspice
def test_ac_windows_see_the_edge_samples_ngspice_sees(ngspice, tmp_path, capsys):
    """ngspice's "1 kHz" of dec 10 is 1000.0000000000036: TO=1k excludes it from AVG, MIN
    and PP (with 1000.0 exactly, AVG, MIN and PP all differed). Same grid, same lines."""
    deck = tmp_path / "w.cir"
    deck.write_text("""ac window
V1 in 0 AC 1
R1 in out 1k
C1 out 0 1u
.ac dec 10 1 100k
.meas ac g0 FIND v(out) AT=10
.meas ac av AVG vm(out) FROM=10 TO=1k
.meas ac av2 AVG vr(out) FROM=100 TO=10k
.meas ac mn MIN vm(out) FROM=10 TO=1k
.meas ac mx MAX_AT vi(out) FROM=1k TO=10k
.meas ac ig INTEG vm(out) FROM=100 TO=1k
.meas ac pp PP vm(out) FROM=10 TO=1k
.end
""")  # g0 first: ngspice 39 saves only the plain vectors its .meas cards name
    ref = subprocess.run([ngspice, "-b", str(deck)], capture_output=True, text=True,
                         timeout=60).stdout
    assert main([str(deck)]) == 0
    ours = capsys.readouterr().out
    pick = re.compile(r"^\w+ +=  .*$", re.MULTILINE)
    assert len(pick.findall(ref)) == 7
    assert pick.findall(ours) == pick.findall(ref)


def test_four_polydegree_other_than_one_is_named(tmp_path, capsys):
    deck = tmp_path / "p.cir"
    deck.write_text(FOUR.format("polydegree=2"))
    assert main([str(deck)]) == 0
    cap = capsys.readouterr()
    assert ("warning: .four: .options polydegree=2 is not supported; the last period is "
            "interpolated linearly (polydegree 1)") in cap.err
    assert "Interpolation Degree: 1" in cap.out
