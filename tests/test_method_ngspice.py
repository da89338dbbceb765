"""``--method ngspice``: a linear transient integrated as ngspice 39 integrates it.

ngspice's default run carries its own truncation error (0.003–0.04 of the range on some
public decks, ``docs/public-decks.md``); the default here is the exact solution.  A user
who wants ngspice's own numbers asks for them: ngspice's DCtran (``analog.nonlinear.tran``)
with its tolerances, output at its accepted points.  Checked live on a deck of our own
(coupled inductors, a resonance ngspice's default step under-resolves): the same accepted
times, and values within what ngspice's Newton test accepts at a point
(``reltol·|x| + vntol``; the circuit is linear, so one iteration after the first is exact
and the two runs differ by rounding along the step sequence).
"""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from analog.errors import AnalysisError
from analog.ngspice import run
from analog.rawfile import read_raw
from analog.transient import tran
from circuits import parse_string

DECK = """coupled resonators at ngspice's default tolerances
V1 in 0 PULSE(0 1 10u 1u 1u 40u 100u)
R1 in a 50
L1 a 0 1m
L2 b 0 1m
K1 L1 L2 0.5
C1 a 0 100n
C2 b 0 100n
R2 b 0 2k
.tran 1u 300u
.end
"""
PROBES = ["v(a)", "v(b)"]


@pytest.mark.ngspice
def test_ngspice_steps_and_values_as_ngspice(tmp_path):
    ng = run(DECK).plot("tran")
    tn = np.real(ng["time"])
    ours = tran(parse_string(DECK), probes=PROBES, method="ngspice")
    assert len(ours.time) == len(tn)
    np.testing.assert_allclose(ours.time, tn, rtol=1e-9, atol=0)
    exact = tran(parse_string(DECK), probes=PROBES, times=tn)
    for p in PROBES:
        ref = np.real(ng[p])
        np.testing.assert_allclose(ours[p], ref, rtol=1e-3, atol=1e-6, err_msg=p)  # reltol, vntol
        # the default stays exact: ngspice's own error is well beyond that tolerance here
        assert np.max(np.abs(exact[p] - ref)) > 10 * np.max(np.abs(ours[p] - ref)), p
    # the command line writes the same accepted points into its rawfile
    src = tmp_path / "deck.cir"
    src.write_text(DECK)
    subprocess.run([sys.executable, "-m", "analog", str(src), "--method", "ngspice",
                    "--format", "raw", "-o", str(tmp_path)], check=True, capture_output=True)
    (plot,) = read_raw((tmp_path / "deck.raw").read_bytes())
    np.testing.assert_allclose(plot.vectors["time"].real, tn, rtol=1e-9, atol=0)


def test_t_lines_are_refused_in_ngspices_transient():
    deck = "t\nv1 1 0 pulse(0 1 0 1n 1n 5n)\nr1 1 2 50\nt1 2 0 3 0 z0=50 td=1n\n" \
           "r2 3 0 50\n.tran 0.1n 10n\n.end\n"
    with pytest.raises(AnalysisError, match="T lines are not supported"):
        tran(parse_string(deck), method="ngspice")
