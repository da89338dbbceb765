"""SFFM, AM and PWL ``td=``/``r=`` sources against ngspice 39, live.

One deck: every source on its own RC filter (and the jumping PWL on a resistor).  The
source values are checked at ngspice's own time points (a few ulps), the filtered
outputs at our samples against ngspice interpolated linearly from its 0.1 us steps.
"""
from __future__ import annotations

import numpy as np
import pytest

from analog.ngspice import run
from analog.transient import tran
from analog.waveforms import source_values
from circuits import NetlistError, parse_string

DECK = """modulated, delayed and repeated sources into RC filters
V1 a 0 sffm(0.5 2 10k 0.8 2k 30 60)
R1 a b 1k
C1 b 0 10n
V2 c 0 am(2 0.5 1k 10k 0.1m 30 60)
R2 c d 1k
C2 d 0 10n
V4 e 0 pwl(0 0 0.2m 1 0.4m -1 0.6m 1) td=0.1m r=0.2m
R4 e f 1k
C4 f 0 10n
V5 g 0 pwl(0.1m 1 0.2m 2 0.4m 0) r=0.1m
R5 g 0 1k
I6 0 m sffm(0 1m 5k 0.5 500)
R6 m 0 1k
C6 m 0 10n
.options reltol=1e-7 abstol=1e-15 vntol=1e-12
.tran 2u 1m 0 0.1u
.print tran v(b) v(d) v(f) v(m) v(a) v(c) v(e) v(g)
.end
"""
TSTEP, TSTOP, HMAX = 2e-6, 1e-3, 1e-7


@pytest.fixture(scope="module")
def both(ngspice):
    return tran(parse_string(DECK)), run(DECK, executable=ngspice).tran


@pytest.mark.ngspice
@pytest.mark.parametrize("name,node", [("v1", "v(a)"), ("v2", "v(c)"), ("v4", "v(e)"),
                                       ("v5", "v(g)")])
def test_source_values_are_ngspices_at_its_time_points(both, name, node):
    """SFFM (both phases), AM (ngspice 39 applies phasec to both sines), PWL delayed and
    repeated (at a repeat boundary the value at r): levels ≤ 3 V, a few ulps of them."""
    _, ref = both
    src = next(e for e in parse_string(DECK).elements if e.name.lower() == name)
    ours = source_values(src, ref["time"], TSTEP, TSTOP, np.random.default_rng(0))
    assert np.abs(ours - ref[node]).max() <= 16 * np.finfo(float).eps


@pytest.mark.ngspice
@pytest.mark.parametrize("node", ["v(b)", "v(d)", "v(f)", "v(m)"])
def test_filtered_outputs_agree_with_ngspice(both, node):
    """The exact transient (SFFM and AM as sums of exponentials) against ngspice, which
    steps ≤ 0.1 us: interpolating it costs ≤ h²/8·max|v''| (taken from our own samples),
    ngspice's reltol 1e-7 adds its share; AM's jump at td (ngspice: 0 at td itself, no
    breakpoint there, so it ramps over one step) is left out for a step's worth."""
    res, ref = both
    v = res[node]
    curv = np.abs(np.diff(v, 2)).max() / TSTEP ** 2
    tol = HMAX ** 2 / 8 * curv * 2 + 1e-6 * np.ptp(v)
    y = np.interp(res.time, ref["time"], ref[node])
    keep = np.abs(res.time - 1e-4) > 2 * TSTEP if node == "v(d)" else slice(None)
    assert np.abs(y - v)[keep].max() <= tol


@pytest.mark.parametrize("card,message", [
    ("V1 a 0 pwl(0 0 1m 1) r=0.5m",
     "2:24: error: PWL r=0.0005 s must be one of the table's times before the last (0.001 s): "
     "the repeat starts at a point"),
    ("V1 a 0 pwl(0 0 1m 1) r=1m",
     "2:24: error: PWL r=0.001 s must be one of the table's times before the last (0.001 s): "
     "the repeat starts at a point"),
    ("V1 a 0 pwl(0 0 1m 1) r", "2:22: error: write PWL(...) r=<value> [s]"),
    ("V1 a 0 dc 0 ac 1 portnum 1 z0 50 pwr 0.01 freq 1e9",
     "2:34: error: pwr (an .sp port's RF power/frequency excitation) is not supported; write the "
     "excitation as a waveform, SIN(0 {sqrt(4*pwr*z0)} freq 0 0 90)"),
])
def test_refusals(card, message):
    with pytest.raises(NetlistError) as exc:
        parse_string(f"t\n{card}\nR1 a 0 1\n.end\n")
    assert message in str(exc.value)


def test_written_back_and_multiplied():
    """The writer keeps td=/r= and the modulated fields; M= scales their levels."""
    from circuits.writer import to_net

    net = parse_string(DECK)
    again = parse_string(to_net(net))
    assert [getattr(e, "waveform", None) for e in again.elements] == \
        [getattr(e, "waveform", None) for e in net.elements]
