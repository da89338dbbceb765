"""Expression outputs of `.print`: named, computed and written as ngspice 39 does."""
import subprocess

import numpy as np
import pytest

from analog.cli import main
from analog.ngspice import run

DECK = """print expr
V1 in 0 SIN(0 1 1k) AC 1
R1 in out 1k
C1 out 0 1u
.tran 0.1m 2m
.ac dec 2 1 1k
.print tran par('v(in)*2') v(out) v(out)+1.5
.print ac par('v(out)*2') vdb(out)
.end
"""


def _csv(path):
    lines = path.read_text().splitlines()
    return lines[0].split(","), np.loadtxt(lines[1:], delimiter=",", ndmin=2)


@pytest.mark.ngspice
def test_print_expressions_as_ngspice(ngspice, tmp_path):
    deck = tmp_path / "p.cir"
    deck.write_text(DECK)
    printed = subprocess.run([ngspice, "-b", str(deck)], capture_output=True, text=True,
                             timeout=60).stdout
    ref = run(DECK)
    assert main([str(deck), "--out", str(tmp_path / "o")]) == 0
    head, tran = _csv(tmp_path / "o" / "p.tran.csv")
    # ngspice names par() outputs pa_00, pa_01... in deck order, a vector expression by
    # its text (its own .print table)
    assert "Index   time            pa_00           v(out)          v(out)+1.5" in printed
    assert head == ["time", "pa_00", "v(out)", "v(out)+1.5"]
    t = tran[:, 0]
    # the source's sine at the same times, doubled (rounding of 2π·f·t only)
    np.testing.assert_allclose(tran[:, 1], 2 * np.sin(2 * np.pi * 1e3 * t), rtol=0, atol=1e-15)
    assert np.array_equal(tran[:, 3], tran[:, 2] + 1.5)
    head, acv = _csv(tmp_path / "o" / "p.ac.csv")
    assert head[:3] == ["freq", "pa_01.re", "pa_01.im"]
    theirs = ref.ac.vectors["v(pa_01)"]  # the B source ngspice made of par('v(out)*2')
    np.testing.assert_allclose(acv[:, 1] + 1j * acv[:, 2], theirs, rtol=1e-12)


def test_braced_expression_and_raw(tmp_path, capsys):
    """`{…}` in .print: ngspice 39 refuses it ("no such function as {v,"); accepted here,
    named by its text, in the summary, the CSV and the rawfile."""
    from analog.rawfile import read_raw
    deck = tmp_path / "b.cir"
    deck.write_text("b\nV1 a 0 PWL(0 0 1 2)\nR1 a b 1\nR2 b 0 1\n.tran 0.25 1\n"
                    ".print tran {v(a)-v(b)} db(v(a)+1)\n.end\n")
    assert main([str(deck)]) == 0
    assert "v(a)-v(b)" in capsys.readouterr().out
    assert main([str(deck), "--out", str(tmp_path / "o")]) == 0
    head, tran = _csv(tmp_path / "o" / "b.tran.csv")
    assert head == ["time", "v(a)-v(b)", "db(v(a)+1)"]
    np.testing.assert_array_equal(tran[:, 1], tran[:, 0])  # v(a)=2t, v(b)=t
    np.testing.assert_allclose(tran[:, 2], 20 * np.log10(2 * tran[:, 0] + 1), rtol=1e-15)
    assert main([str(deck), "--out", str(tmp_path / "r"), "--format", "raw"]) == 0
    (plot,) = read_raw((tmp_path / "r" / "b.raw").read_bytes())
    np.testing.assert_array_equal(plot.vectors["v(a)-v(b)"], plot.vectors["time"])


@pytest.mark.parametrize("card, message", [
    (".print tran {v(nowhere)+1}", "no node 'nowhere'"),
    (".print tran {v(a)+*1}", "in the .print output"),
    (".print noise {onoise*2}", "expression outputs are for .print tran, ac and dc"),
])
def test_print_expressions_ngspice_cannot_read_are_ignored(card, message):
    """ngspice 39 warns "can't parse" and prints nothing of such a line (checked live:
    tests/test_print_ignored.py); the card is ignored with a warning at its output."""
    from circuits import parse_string
    net = parse_string(f"t\nV1 a 0 1\nR1 a 0 1\n{card}\n.tran 1 2\n.end\n")
    (w,) = [w for w in net.warnings if message in w.message]
    assert w.loc.line == 4 and "the card is ignored" in w.message and not net.prints


@pytest.mark.ngspice
def test_print_dc_expressions_as_ngspice(ngspice, tmp_path):
    text = ("d\nV1 in 0 DC 1\nR1 in out 1k\nR2 out 0 3k\n.dc V1 -2 2 0.5\n"
            ".print dc v(out)+1.5 par('v(in)-v(out)')\n.end\n")
    deck = tmp_path / "d.cir"
    deck.write_text(text)
    ref = run(text).plot("dc")
    assert main([str(deck), "--out", str(tmp_path / "o")]) == 0
    head, dcv = _csv(tmp_path / "o" / "d.dc.csv")
    assert head == ["v-sweep", "v(out)+1.5", "pa_00"]
    np.testing.assert_allclose(dcv[:, 2], ref.vectors["v(pa_00)"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(dcv[:, 1], ref.vectors["v(out)"] + 1.5, rtol=1e-12)
