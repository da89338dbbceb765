"""Resistors whose value reads ``v()``, ``i()`` or ``time``: ngspice 39's B sources.

ngspice 39 rewrites such an R card into ``bR n1 n2 i = v(n1, n2)/(EXPR) tc1= tc2= m=
reciproctc=1`` (inpcom.c); each deck here runs in both simulators at tight tolerances:

* a DC sweep point: each Newton stops within ``reltol·|x| + vntol`` of its limit, so the
  two solutions agree within twice that;
* a transient on ngspice's own time points: within twice our global error, measured
  against our run at ``reltol/100`` (the helper of ``tests/test_nonlinear_ngspice.py``).
"""
from __future__ import annotations

import numpy as np
import pytest

from analog.dc import dc
from analog.ngspice import run
from analog.transient import tran
from circuits import Resistor, parse_string
from circuits.behavioural import Behavioural
from circuits.errors import NetlistError

RELTOL, VNTOL = 1e-6, 1e-9
OPTIONS = f".options reltol={RELTOL:g} abstol=1e-12 vntol={VNTOL:g}\n"

DC_DECK = """solution-dependent resistors, m= and tc1/tc2 at 50 C
""" + OPTIONS + """.temp 50
vc c 0 2
rc c 0 1k
v1 1 0 2
r1 1 2 1
r2 2 0 r={1+2*v(c)} m=4
r3 2 3 {0.5*(1+v(c)*v(c))} tc1=0.01 tc2=1e-4
r4 3 0 1
.dc vc 0.5 3 0.25
.end
"""

TRAN_DECK = """a resistor that reads the time, and one whose temp= holds the value
""" + OPTIONS + """v1 1 0 sin(0 1 1k)
r1 1 2 {10 + 1000*exp(-(time - 0.5e-3)**2/1e-8)}
c1 2 0 1u
vq q 0 1.5
rq q 0 1
r5 2 0 1 temp={v(q)} dtemp=3
.tran 10u 2m
.end
"""


def test_parsed_as_b_sources():
    net = parse_string(DC_DECK)
    kinds = {e.name.lower(): type(e) for e in net.elements}
    assert kinds["br2"] is Behavioural and kinds["br3"] is Behavioural
    assert kinds["r1"] is Resistor  # a constant value stays a resistor
    r2 = next(e for e in net.elements if e.name.lower() == "br2")
    assert r2.kind == "i" and r2.m == 4 and r2.reciproctc


def test_dropped_fields_warn():
    (w,) = [w for w in parse_string(TRAN_DECK).warnings if "B source" in w.message]
    assert w.loc.line == 8 and w.message.endswith("ignored: 1, dtemp")


@pytest.mark.ngspice
def test_dc_sweep_against_ngspice():
    ng = run(DC_DECK).plot("dc")
    ours = dc(parse_string(DC_DECK))
    for p in ("v(2)", "v(3)", "i(v1)"):
        ref = np.real(ng[p])
        floor = 1e-12 if p.startswith("i(") else VNTOL
        np.testing.assert_allclose(ours[p], ref, rtol=2 * RELTOL, atol=2 * floor, err_msg=p)


@pytest.mark.ngspice
def test_time_dependent_resistor_against_ngspice():
    ng = run(TRAN_DECK).plot("tran")
    t = np.real(ng["time"])
    probes = ["v(2)", "i(v1)"]
    ours = tran(parse_string(TRAN_DECK), probes=probes, times=t)
    finer = tran(parse_string(TRAN_DECK.replace(f"reltol={RELTOL:g}", f"reltol={RELTOL / 100:g}")),
                 probes=probes, times=t)
    for p in probes:
        ref = np.real(ng[p])
        own = np.max(np.abs(ours[p] - finer[p]))
        diff = np.max(np.abs(ours[p] - ref))
        floor = 1e-12 if p.startswith("i(") else VNTOL
        assert diff <= 2 * own + RELTOL * np.max(np.abs(ref)) + floor, (p, diff, own)


def test_refused_forms_are_located():
    # hertz reads the AC frequency: no nonlinear device (ngspice reads 0 outside AC)
    with pytest.raises(NetlistError, match=r"<string>:3:\d+: .*r1 .*hertz"):
        parse_string("t\nv1 a 0 1\nr1 a 0 {1 + hertz}\n.op\n.end\n")
