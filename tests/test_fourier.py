"""`.four` as ngspice 39 computes and prints it, and against closed-form harmonics."""
import re
import subprocess

import numpy as np
import pytest

from analog.cli import main

DECK = """four
V1 in 0 SIN(0 1 1k)
V2 tri 0 PWL(0 0 0.25m 1 0.75m -1 1m 0 1.25m 1 1.75m -1 2m 0 2.25m 1 2.75m -1 3m 0)
V3 sq 0 PULSE(-1 1 0 1u 1u 0.499m 1m)
R1 sq out 1k
C1 out 0 0.1u
.tran 1u 3m 0 1u
.options reltol=1e-6
.four 1k v(in) v(tri) v(out)
.end
"""
_ROW = re.compile(r"^ (\d)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s*$")


def _tables(text: str) -> dict:
    out, name = {}, None
    for line in text.splitlines():
        if line.startswith("Fourier analysis for "):
            name = line[21:-1]
            out[name] = {"rows": []}
        elif name and "THD:" in line:
            out[name]["thd"] = float(line.split("THD:")[1].split("%")[0])
        elif name and _ROW.match(line):
            out[name]["rows"].append([float(v) for v in _ROW.match(line).groups()[1:]])
    return {k: (v["thd"], np.array(v["rows"])) for k, v in out.items()}


@pytest.mark.ngspice
def test_four_as_ngspice_and_closed_form(ngspice, tmp_path, capsys):
    deck = tmp_path / "f.cir"
    deck.write_text(DECK)
    ref = _tables(subprocess.run([ngspice, "-b", str(deck)], capture_output=True, text=True,
                                 timeout=60).stdout)
    assert main([str(deck), "--out", str(tmp_path / "o")]) == 0
    ours = _tables(capsys.readouterr().out)
    assert set(ref) == set(ours) == {"v(in)", "v(tri)", "v(out)"}
    for name in ref:
        thd, rows = ref[name]
        our_thd, our_rows = ours[name]
        assert our_rows.shape == rows.shape == (10, 5)
        np.testing.assert_array_equal(our_rows[:, 0], rows[:, 0])  # the harmonics [Hz]
        # harmonics above the interpolation noise of two different time grids (1e-4)
        big = rows[:, 1] > 1e-4
        # the RC output: two integrations within reltol 1e-6, printed to 6 digits
        np.testing.assert_allclose(our_rows[big, 1], rows[big, 1], rtol=1e-4)
        turn = (our_rows[big, 2] - rows[big, 2] + 180.0) % 360.0 - 180.0  # ±180° are one
        # both print 5 significant digits of a negative phase (1e-4 relative), plus the
        # integrations' 1e-3 degree
        assert np.all(np.abs(turn) <= 1e-4 * np.abs(rows[big, 2]) + 1e-3), turn
        if name != "v(in)":  # a sine's THD is the grids' interpolation noise (< 2e-4 %)
            assert our_thd == pytest.approx(thd, rel=1e-4)
        else:
            assert our_thd < 2e-4 and thd < 2e-4
    # closed form: a unit sine has magnitude 1, phase 0 (the grid interpolates a sine
    # linearly: error ≤ (2π·f·T/200)²/8 = 1.2e-4)
    _, sine = ours["v(in)"]
    assert sine[1, 1] == pytest.approx(1.0, abs=1.3e-4) and abs(sine[1, 2]) < 1e-3
    # a unit triangle has odd harmonics 8/(π²n²) (sign alternating: phase 0, -180, ...);
    # the 200 samples alias harmonics n ± 200k: |error| ≤ (8/π²)·2ζ(2)/191² = 7.3e-5
    _, tri = ours["v(tri)"]
    for n in (1, 3, 5, 7, 9):
        assert tri[n, 1] == pytest.approx(8 / (np.pi ** 2 * n ** 2), abs=7.3e-5)
    assert np.all(tri[[2, 4, 6, 8], 1] < 1e-12)
    csv = (tmp_path / "o" / "f.four.csv").read_text().splitlines()
    assert csv[0] == ("output,harmonic,freq,magnitude,phase_deg,norm_magnitude,"
                      "norm_phase_deg,thd_percent")
    assert len(csv) == 31 and csv[1].startswith("v(in),0,0,")


def test_four_refusals():
    from circuits import NetlistError, parse_string
    for card, message in ((".four 0 v(a)", "must be > 0 Hz"),
                          (".four 1k", "needs: .four freq out1")):
        with pytest.raises(NetlistError) as exc:
            parse_string(f"t\nV1 a 0 1\nR1 a 0 1\n{card}\n.tran 1 2\n.end\n")
        assert message in str(exc.value) and "<string>:4:" in str(exc.value)
