"""Negative RISE/FALL/CROSS counts, Xyce's ``TRIG out=val`` and unreadable ``.four``
outputs, against ngspice 39 live (one run)."""
import subprocess

import pytest

from analog.cli import main
from tests.test_measure import _parse

DECK = """negative counts
v1 in 0 sin(0 1 1k)
r1 in out 1k
c1 out 0 10n
.tran 10u 3m
.meas tran cm1 when v(out)=0.2 cross=-1
.meas tran cm2 when v(out)=0.2 cross=-2
.meas tran cm3 when v(out)=0.2 cross=-3
.meas tran rm2 when v(out)=0.2 rise=-2
.meas tran fm1 when v(out)=0.2 fall=-1
.meas tran rm16 when v(out)=0.2 rise=-1.6
.meas tran tt trig v(out) val=0.1 rise=-2 targ v(out) val=0.3 fall=-2
.meas tran ff find v(in) when v(out)=0.2 fall=-2
.meas tran xy trig v(out)=0.1 targ v(out)=0.3
.four 1k v(out) P(R1)
.four 1k v(out) I(R1)
.four 1k v(in)
.end
"""


@pytest.mark.ngspice
def test_negative_counts_xyce_trig_and_four_as_ngspice(ngspice, tmp_path, capsys):
    deck = tmp_path / "n.cir"
    deck.write_text(DECK)
    ref = subprocess.run([ngspice, "-b", str(deck)], capture_output=True, text=True,
                         timeout=60)
    assert main([str(deck)]) == 0
    cap = capsys.readouterr()
    theirs, ours = _parse(ref.stdout), _parse(cap.out)
    # -1: the first crossing; -2: LAST; -3: none (fails); -1.6 rounds to -2
    assert set(theirs) == set(ours) == {"cm1", "cm2", "rm2", "fm1", "rm16", "tt", "ff"}
    for name in theirs:  # the crossings interpolate between steps of 10 us (ngspice's own)
        assert ours[name][0] == pytest.approx(theirs[name][0], rel=2e-3, abs=1e-7), name
    assert "Error: measure  cm3  when(WHEN) : out of interval" in cap.err
    assert ref.stdout.count("Fourier analysis for") == cap.out.count("Fourier analysis for") == 1
    assert "Fourier analysis for v(in)" in cap.out
    for where, says in (("14:20", "TRIG v(out)=0.1 is the Xyce form; write TRIG v(out) VAL=0.1"),
                        ("15:17", "no such function as p, or p(r1) is not available"),
                        ("16:1", "r1 has no branch current")):
        assert f"n.cir:{where}: warning:" in cap.err and says in cap.err
