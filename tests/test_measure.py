"""`.meas` evaluated as ngspice 39 evaluates it (live), and its refusals."""
import re
import subprocess

import numpy as np
import pytest

from analog.cli import main
from circuits import NetlistError, parse_string

# A PWL input (linear between its corners: interpolation of v(in) is exact in both
# programs, which both step on the corners) into an RC low-pass (tau = 1 ms).
DECK = """meas deck
V1 in 0 PWL(0 0 1m 0 2m 1 4m 1 5m 0 7m 0 8m 1 10m 1 11m 0)
V2 ref 0 0.5
R1 in out 1k
C1 out 0 1u
.tran 2u 14m 0 2u
.options reltol=1e-6
.meas tran tdelay TRIG v(in) VAL=0.5 RISE=1 TARG v(out) VAL=0.5 RISE=1
.meas tran tlast TRIG v(in) VAL=0.5 RISE=LAST TARG v(out) VAL=0.5 FALL=LAST
.meas tran tat TRIG AT=1m TARG v(out) VAL=0.3 CROSS=3
.meas tran ttd TRIG v(in) VAL=0.5 TD=5m RISE=1 TARG v(out) VAL=0.5 RISE=2
.meas tran yfind FIND v(out) WHEN v(in)=0.25 FALL=2
.meas tran ywhen WHEN v(out)=0.4 FALL=1
.meas tran yw2 WHEN v(out)=v(ref) RISE=2
.meas tran yeq WHEN v(out)=v(in)
.meas tran yat FIND v(out) AT=2.5m
.meas tran ypar FIND par('v(in)*2+1') AT=1.5m
.meas tran ymax MAX v(out) FROM=1.1m TO=6.9m
.meas tran ymin MIN v(out) FROM=5.1m TO=6.9m
.meas tran ymaxat MAX_AT v(out)
.meas tran ypp PP v(out)
.meas tran yrms RMS v(in) FROM=1.5m TO=4.5m
.meas tran yint INTEG v(in) FROM=1.5m TO=4.5m
.meas tran yavg AVG v(in) FROM=1.5m TO=4.5m
.meas tran yp PARAM='yint*2+ymax'
.meas tran yder DERIV v(out) AT=2.5m
.meas tran yfail FIND v(out) WHEN v(out)=5
.end
"""
_LINE = re.compile(r"^(\w+)\s+=\s+(\S+)((?:\s+\w+=\s+\S+)*)\s*$")
H = 2e-6  # the output step: our samples lie on it, ngspice's within it


def _parse(text: str) -> dict:
    out = {}
    for line in text.splitlines():
        m = _LINE.match(line)
        if m and m.group(2) != "failed":
            extras = dict(re.findall(r"(\w+)=\s+(\S+)", m.group(3)))
            out[m.group(1)] = (float(m.group(2)), {k: float(v) for k, v in extras.items()})
    return out


@pytest.mark.ngspice
def test_tran_measures_as_ngspice(ngspice, tmp_path, capsys):
    deck = tmp_path / "m.cir"
    deck.write_text(DECK)
    # ngspice -b without -r: with a rawfile ngspice 39 skips .meas
    ref = subprocess.run([ngspice, "-b", str(deck)], capture_output=True, text=True,
                         timeout=60)
    theirs = _parse(ref.stdout)
    assert main([str(deck)]) == 0
    cap = capsys.readouterr()
    ours = _parse(cap.out)
    assert set(theirs) | {"yder"} == set(ours) == {"yder",
        "tdelay", "tlast", "tat", "ttd", "yfind", "ywhen", "yw2", "yat", "ypar", "ymax",
        "ymin", "ymaxat", "ypp", "yrms", "yint", "yavg", "yp"}
    # crossings of v(out): linear interpolation between samples h apart errs by at most
    # h²/8·max|v''| = h²/8/tau² [V], i.e. that over the slope in time; v(in) is exact
    dv = H ** 2 / 8 / 1e-3 ** 2
    for name in ("tdelay", "tlast", "tat", "ttd", "ywhen", "yw2"):
        slope = 200.0  # |dv/dt| >= 200 V/s at each crossing measured here
        assert ours[name][0] == pytest.approx(theirs[name][0], abs=10 * dv / slope), name
    for name in ("yfind", "yat", "ypar"):
        assert ours[name][0] == pytest.approx(theirs[name][0], abs=10 * dv), name
    # sample-based MIN/MAX/PP: both sample the extremum of a smooth wave within h
    # (error ≤ h·|v'| near a corner: 1e3 V/s·h)
    for name in ("ymax", "ymin", "ypp"):
        assert ours[name][0] == pytest.approx(theirs[name][0], abs=1e3 * H), name
    assert ours["ymaxat"][0] == pytest.approx(theirs["ymaxat"][0], abs=H)
    # RMS/INTEG interpolate the window ends: exact on the piecewise-linear v(in) up to
    # Simpson's rule across a corner (error ≤ h·|v'|·h per corner)
    for name in ("yrms", "yint"):
        assert ours[name][0] == pytest.approx(theirs[name][0], abs=1e3 * H * H * 10), name
    # AVG takes the samples inside FROM..TO: the window differs by < h at each end
    assert ours["yavg"][0] == pytest.approx(theirs["yavg"][0], abs=2 * H / 3e-3)
    assert ours["yp"][0] == pytest.approx(theirs["yint"][0] * 2 + theirs["ymax"][0],
                                          rel=1e-5)
    # failures: ngspice's messages, the run goes on
    # DERIV: ngspice 39 fails it; here it is computed (test_deriv_*) with a warning
    assert "function 'deriv' currently not supported" in ref.stderr
    assert "ngspice 39 does not compute DERIV" in cap.err
    assert "Error: measure  yfail  find(AT) : out of interval" in cap.err
    # v(out) = v(in) while both are 0: ngspice 39 interpolates 0/0 and fails it
    assert "Error: measure  yeq  when(WHEN) : out of interval" in cap.err
    assert "Measurements for Transient Analysis" in cap.out


@pytest.mark.ngspice
def test_ac_measures_as_ngspice(ngspice, tmp_path, capsys):
    deck = tmp_path / "a.cir"
    # vp in radians and a bare v(out) by its real part: as ngspice 39 prints them
    deck.write_text("""ac meas
V1 in 0 AC 1
R1 in out 1k
C1 out 0 1u
.ac dec 10 1 100k
.meas ac gre FIND v(out) AT=10
.meas ac gdb FIND vdb(out) AT=159.15
.meas ac gm FIND vm(out) AT=159.15
.meas ac gp FIND vp(out) AT=159.15
.meas ac gi FIND vi(out) AT=159.15
.meas ac f3db WHEN vdb(out)=-3
.meas ac mx MAX vm(out) FROM=10 TO=900
.meas ac ig INTEG vm(out) FROM=10 TO=900
.meas ac bw PARAM='f3db*2'
.end
""")
    ref = subprocess.run([ngspice, "-b", str(deck)], capture_output=True, text=True,
                         timeout=60)
    theirs = _parse(ref.stdout)
    assert main([str(deck)]) == 0
    ours = _parse(capsys.readouterr().out)
    assert set(theirs) == {"gre", "gdb", "gm", "gp", "gi", "f3db", "mx", "ig", "bw"}
    for name in theirs:  # the same frequencies: the same interpolations, printed digits
        assert ours[name][0] == pytest.approx(theirs[name][0], rel=2e-6, abs=1e-12), name


@pytest.mark.ngspice
def test_dc_measures_as_ngspice(ngspice, tmp_path, capsys):
    """.meas dc on a divider: the same sweep values as ngspice (its accumulated steps, so
    1.5 lies just past TO=1.5), hence the same lines to the printed digit."""
    deck = tmp_path / "d.cir"
    deck.write_text("""dc meas
V1 in 0 DC 1
R1 in out 1k
R2 out 0 3k
.dc V1 -2 2 0.1
.meas dc q FIND v(out) AT=1.55
.meas dc w WHEN v(out)=0.6
.meas dc mx MAX v(out) FROM=-1 TO=1.5
.meas dc av AVG v(out) FROM=-1.05 TO=1.55
.meas dc ig INTEG v(out) FROM=-1.05 TO=1.55
.meas dc e FIND par('v(in)*v(out)') AT=0.5
.meas dc pp PP v(out)
.meas dc td TRIG v(in) VAL=-1 RISE=1 TARG v(out) VAL=1 RISE=1
.end
""")
    ref = subprocess.run([ngspice, "-b", str(deck)], capture_output=True, text=True,
                         timeout=60).stdout
    assert main([str(deck)]) == 0
    ours = capsys.readouterr().out
    theirs = [ln for ln in ref.splitlines() if _LINE.match(ln)]
    assert len(theirs) == 8
    assert theirs == [ln for ln in ours.splitlines() if _LINE.match(ln)]


def test_noise_measure_closed_form(capsys):
    """ngspice 39 refuses `.meas noise` ("unrecognized analysis type"); here it is
    evaluated: the RC's output noise at f is sqrt(4kTR)/|1 + j2πfRC|."""
    from analog.measure import measure_all, resolver
    n = parse_string("""n
V1 in 0 AC 1
R1 in out 1k
C1 out 0 1u
.noise v(out) V1 lin 11 0 1k
.meas noise n500 FIND onoise AT=500
.end
""")
    f = np.linspace(0, 1e3, 11)
    k, T = 1.380649e-23, 300.15
    on = np.sqrt(4 * k * T * 1e3) / np.abs(1 + 2j * np.pi * f * 1e-3)
    (m,) = measure_all(n.measures, "noise", f, resolver("noise", lambda p: on, {}), {})
    assert m.value == on[5]


@pytest.mark.parametrize("card, message", [
    (".meas tran x TRIG v(a) VAL=1 TARG v(a) VAL=2", "give RISE=, FALL= or CROSS="),
    (".meas tran x TRIG v(a) VAL=1 RISE=1", "needs a TARG clause"),
    (".meas tran x FIND v(a)", "needs WHEN out=value or AT=x"),
    (".meas tran x MAX v(a) FROM=1 BAR=2", "unexpected 'BAR='"),
    (".meas tran x WHEN v(a)=1 RISE=0", "must be a count >= 1 or LAST"),
])
def test_meas_refusals(card, message):
    with pytest.raises(NetlistError) as exc:
        parse_string(f"t\nV1 a 0 1\nR1 a 0 1\n{card}\n.tran 1 2\n.end\n")
    assert message in str(exc.value)
    assert "<string>:4:" in str(exc.value)


def test_meas_csv(tmp_path):
    deck = tmp_path / "c.cir"
    deck.write_text("c\nV1 a 0 PWL(0 0 1 1)\nR1 a 0 1\n.tran 0.1 1\n"
                    ".meas tran h WHEN v(a)=0.5\n.meas tran z WHEN v(a)=2\n.end\n")
    assert main([str(deck), "--out", str(tmp_path / "o")]) == 0
    text = (tmp_path / "o" / "c.meas.csv").read_text().splitlines()
    assert text[0] == "analysis,name,value,reason"
    assert text[1] == "tran,h,0.5,"
    assert text[2] == "tran,z,,out of interval"


@pytest.mark.ngspice
def test_unevaluable_meas_cards_are_ignored_as_ngspice(ngspice, tmp_path, capsys):
    """ngspice 39 reports P(R1), DUTY and AC_CONT measures as failed and runs on (live)."""
    deck = tmp_path / "u.cir"
    deck.write_text("unevaluable meas\nV1 in 0 dc 0 ac 1\nR1 in out 1k\nC1 out 0 1u\n"
                    ".ac dec 10 10 100k\n.meas ac a2 max v(out)\n.meas ac a7 max P(R1)\n"
                    ".meas ac_cont a8 max v(out)\n.meas ac d2 duty v(out) on=1 off=2\n.end\n")
    ref = subprocess.run([ngspice, "-b", str(deck)], capture_output=True, text=True,
                         timeout=60)
    assert main([str(deck)]) == 0
    cap = capsys.readouterr()
    assert set(_parse(ref.stdout)) == set(_parse(cap.out)) == {"a2"}
    assert _parse(cap.out)["a2"][0] == pytest.approx(_parse(ref.stdout)["a2"][0], rel=1e-6)
    for where, says in (("7:17", "no such vector as 'p(r1)'"),
                        ("8:7", "unrecognized analysis type 'ac_cont'"),
                        ("9:13", "no such function as 'duty'")):
        assert f"u.cir:{where}: warning:" in cap.err and says in cap.err
