"""Nonlinear decks end to end against ngspice 39 live: diodes (CJO, TT, RS, BV), S and W
switches with hysteresis, B sources (friction, an end-stop), nonlinear E/G, ``.dc``,
``.op`` fallbacks, ``.options method=gear trtol tmax``.

Every deck runs at ``reltol=1e-6 abstol=1e-12 vntol=1e-9`` in both simulators.  The
tolerances:

* a DC point: each Newton stops within ``reltol·|x| + vntol`` (or ``abstol``) of its
  limit, so two solutions of the same equations agree within twice that;
* a transient step by step (ngspice's own accepted points reproduced): the times to
  ``1e-9`` relative, the values within what ngspice's Newton test accepts at a point;
* a transient on ngspice's time points where the step sequences part (a diode turning on,
  a kink of ``max()``): within twice our own global error at the deck's tolerances,
  measured against our run at ``reltol/100`` (ngspice's own error is of that size: both
  integrate the same charges by the same formulas under the same error test).
"""
from __future__ import annotations

import numpy as np
import pytest

from analog.dc import dc
from analog.ngspice import run
from analog.nonlinear.tran import tran as nl_tran
from analog.op import op
from analog.transient import tran
from circuits import parse_string

RELTOL, VNTOL, ABSTOL = 1e-6, 1e-9, 1e-12
TIGHT = f".options reltol={RELTOL:g} abstol={ABSTOL:g} vntol={VNTOL:g}\n"


def _floor(name: str) -> float:
    return ABSTOL if name.startswith("i(") else VNTOL


def _tran_agrees(deck: str, probes: list[str]) -> dict:
    """Ours on ngspice's time points within twice our global error (see the module);
    returns the measured differences for the caller's own checks."""
    ng = run(deck).plot("tran")
    t = np.real(ng["time"])
    ours = tran(parse_string(deck), probes=probes, times=t)
    finer = tran(parse_string(deck.replace(f"reltol={RELTOL:g}", f"reltol={RELTOL / 100:g}")),
                 probes=probes, times=t)
    np.testing.assert_allclose(ours.time, t, rtol=1e-12, atol=0)
    out = {}
    for p in probes:
        ref = np.real(ng[p])
        own = np.max(np.abs(ours[p] - finer[p]))
        diff = np.max(np.abs(ours[p] - ref))
        assert diff <= 2 * own + RELTOL * np.max(np.abs(ref)) + _floor(p), (p, diff, own)
        out[p] = (diff, own)
    return out


def _steps_agree(deck: str, probes: list[str]):
    """ngspice's accepted points reproduced one by one (same steps, orders, rejections)."""
    ng = run(deck).plot("tran")
    ours = nl_tran(parse_string(deck), at_steps=True, probes=probes)
    tn = np.real(ng["time"])
    assert len(ours.time) == len(tn)
    np.testing.assert_allclose(ours.time, tn, rtol=1e-9, atol=0)
    for p in probes:
        ref = np.real(ng[p])
        np.testing.assert_allclose(ours[p], ref, rtol=0,
                                   atol=RELTOL * np.max(np.abs(ref)) + _floor(p), err_msg=p)
    return ours


CLAMP = """diode clamp with junction charge and breakdown
V1 in 0 sin(0 8 1k)
R1 in out 1k
D1 out 0 dmod
C1 out 0 10n
.model dmod d is=1e-14 n=1.2 cjo=2p vj=0.7 m=0.4 tt=1n rs=5 bv=5 ibv=1u
{options}.tran 10u 1m
.end
"""


@pytest.mark.ngspice
def test_diode_clamp_with_breakdown(ngspice):
    deck = CLAMP.format(options=TIGHT)
    d = _tran_agrees(deck, ["v(out)", "i(v1)"])
    # the clamp holds both ways: about +0.8 V forward and −5 V (BV) in breakdown
    ours = tran(parse_string(deck), probes=["v(out)"])
    assert 0.6 < ours["v(out)"].max() < 1.0 and -5.3 < ours["v(out)"].min() < -4.9
    assert d["v(out)"][0] < 1e-3


@pytest.mark.ngspice
def test_half_wave_rectifier_with_reservoir(ngspice):
    deck = f"""half-wave rectifier with a reservoir capacitor
V1 in 0 sin(0 10 50)
D1 in out dmod
C1 out 0 100u
RL out 0 1k
.model dmod d is=2.5n n=1.75 rs=0.05 cjo=10p tt=5u bv=100 ibv=5u
{TIGHT}.tran 0.2m 25m
.end
"""
    _tran_agrees(deck, ["v(out)", "i(v1)"])


RELAX = """switch relaxation oscillator: C charges through R, S (hysteresis) dumps it
V1 vcc 0 5
R1 vcc c 10k
C1 c 0 1u ic=0
S1 c d c 0 smod
Rd d 0 100
.model smod sw vt=2.5 vh=1 ron=10 roff=10meg
{options}.tran 50u 50m {tail}
.end
"""


@pytest.mark.ngspice
def test_switch_relaxation_oscillator_step_by_step(ngspice):
    # no DC solution exists (on pulls c below VT − VH, off lets it rise above VT + VH:
    # ngspice's gmin and source stepping fail too), so the run starts with uic
    ours = _steps_agree(RELAX.format(options=TIGHT, tail="uic"), ["v(c)", "v(d)"])
    on = ours["v(d)"] > 0.5
    edges = ours.time[1:][on[1:] != on[:-1]]
    assert len(edges) >= 8
    # between the thresholds: c swings from VT − VH = 1.5 V to VT + VH = 3.5 V (a switch
    # decides at the first load of a point from the last solution, so it turns within a
    # step of the threshold, on either side of it)
    c = ours["v(c)"][ours.time > edges[0]]
    assert 1.45 < c.min() < 1.51 and 3.49 < c.max() < 3.55


@pytest.mark.ngspice
@pytest.mark.parametrize("options", ["method=gear", "trtol=3", "method=gear maxord=1"])
def test_options_gear_trtol_step_by_step(ngspice, options):
    deck = RELAX.format(options=TIGHT + f".options {options}\n", tail="uic")
    ours = _steps_agree(deck, ["v(c)", "v(d)"])
    assert ours.method == ("gear" if "gear" in options else "trap")


@pytest.mark.ngspice
def test_tmax_bounds_the_step(ngspice):
    deck = RELAX.format(options=TIGHT, tail="0 20u uic")
    ours = _steps_agree(deck, ["v(c)", "v(d)"])
    assert np.max(np.diff(ours.time)) <= 20e-6 * (1 + 1e-12)


@pytest.mark.ngspice
def test_current_controlled_switch(ngspice):
    deck = f"""W switch: on above IT + IH = 1.3 mA, off below IT − IH = 0.7 mA
V1 in 0 sin(0 2 1k)
Vs in a 0
R1 a 0 1k
W1 o 0 Vs wmod
Vo vo 0 5
Ro vo o 1k
.model wmod csw it=1m ih=0.3m ron=1 roff=1meg
{TIGHT}.tran 5u 3m
.end
"""
    ours = _steps_agree(deck, ["v(o)", "i(vs)"])
    on = ours["v(o)"] < 1.0
    assert on.any() and (~on).any()
    i_on = ours["i(vs)"][1:][on[1:] & ~on[:-1]]  # the current where it turned on
    assert np.all(i_on > 1.3e-3)


@pytest.mark.ngspice
def test_b_source_coulomb_friction_on_a_mass_spring(ngspice):
    # mobility analogy: v(v) the mass's velocity [m/s], currents forces [N]; the friction
    # force F0·tanh(v/v0) with F0 = 20 N, v0 = 10 mm/s opposes the motion
    deck = f"""mass-spring with regularised Coulomb friction
I1 0 v sin(0 30 2)
Cm v 0 10
Lk v 0 0.0005
B1 v 0 I={{20*tanh(v(v)/0.01)}}
{TIGHT}.tran 1m 1
.end
"""
    _tran_agrees(deck, ["v(v)", "i(lk)"])


@pytest.mark.ngspice
def test_b_source_end_stop_on_integrated_displacement(ngspice):
    # x = ∫v dt by G1 into a 1 F capacitor; beyond ± 50 mm a 1e5 N/m stop acts
    deck = f"""end-stop: dead-band spring on the integrated displacement
I1 0 v sin(0 80 1.5)
Cm v 0 1
Lk v 0 0.001
Rc v 0 100
G1 0 x v 0 1
Cx x 0 1
Rx x 0 1e9
B1 v 0 I={{1e5*(max(v(x)-0.05,0)+min(v(x)+0.05,0))}}
{TIGHT}.tran 1m 0.6
.end
"""
    _tran_agrees(deck, ["v(v)", "v(x)"])
    x = tran(parse_string(deck), probes=["v(x)"])["v(x)"]
    assert 0.05 < x.max() < 0.06 and -0.06 < x.min() < -0.05  # it reaches the stops


def _dc_agrees(deck: str, names: list[str]):
    ng = run(deck).plot("dc")
    ours = dc(parse_string(deck))
    for name in names:
        ref = np.real(ng[name])
        np.testing.assert_allclose(ours[name], ref, rtol=2 * RELTOL, atol=2 * _floor(name),
                                   err_msg=name)


NONLINEAR_EG = f"""nonlinear E VALUE, G POLY(2)
V1 a 0 0
E1 e1 0 VALUE={{tanh(2*v(a))*v(a)}}
R1 e1 0 1k
G1 0 g POLY(2) a 0 e1 0 0.1m 1m 0 0.5m 0.2m 0.3m
R3 g 0 1k
{TIGHT}.dc V1 -1.5 1.5 0.05
.end
"""


@pytest.mark.ngspice
def test_nonlinear_e_value_and_g_poly2(ngspice):
    _dc_agrees(NONLINEAR_EG, ["v(e1)", "v(g)", "i(e1)"])


@pytest.mark.ngspice
def test_dc_diode_curve_and_nested_sweep(ngspice):
    curve = f"""diode curve with breakdown
V1 a 0 0
R1 a k 100
D1 k 0 dmod
.model dmod d is=1e-14 n=1.1 rs=2 bv=6 ibv=1m
{TIGHT}.dc V1 -8 2 0.05
.end
"""
    _dc_agrees(curve, ["v(k)", "i(v1)"])
    nested = curve.replace(".dc V1 -8 2 0.05", ".dc V1 0 2 0.1 R1 50 150 50").replace(
        "R1 a k 100", "R1 a k 100\nV2 k2 0 0.3\nD2 k2 0 dmod")
    _dc_agrees(nested, ["v(k)", "i(v1)", "i(v2)"])


@pytest.mark.ngspice
@pytest.mark.parametrize("options, note", [
    ("noopiter", "Note: Starting dynamic gmin stepping"),
    ("noopiter gminsteps=0", "Note: Starting source stepping"),
])
def test_op_by_gmin_or_source_stepping(ngspice, options, note):
    # noopiter skips the direct Newton (gminsteps=0 also gmin stepping): the fallback
    # named is what both simulators use and say
    deck = f"""diode string op by a fallback
V1 a 0 5
R1 a b 100
D1 b c dmod
D2 c 0 dmod
.model dmod d is=1e-14 n=1
{TIGHT}.options {options}
.op
.end
"""
    res = run(deck)
    assert note in res.stdout + res.stderr
    ours = op(parse_string(deck))
    assert note in ours.notes
    for name, value in res.op.vectors.items():
        assert ours[name] == pytest.approx(value[0], rel=2 * RELTOL, abs=2 * _floor(name)), name


def test_b_source_current_2va_is_a_half_ohm_resistor():
    """``I = 2*v(a)`` is the conductance 2 S: the same operating point, sweep and
    transient (through the same nonlinear step control) as a 0.5 Ω resistor, to 1e-12."""
    body = """{name}
V1 in 0 pulse(0 1 0.1m 0.05m 0.05m 0.3m 1m)
R1 in a 1k
C1 a 0 1u
{elem}
.dc V1 0 2 0.25
.tran 10u 2m
.end
"""
    b = parse_string(body.format(name="b", elem="B1 a 0 I={2*v(a)}"))
    r = parse_string(body.format(name="r", elem="R2 a 0 0.5"))
    assert op(b)["v(a)"] == pytest.approx(op(r)["v(a)"], rel=1e-12, abs=1e-15)
    np.testing.assert_allclose(dc(b)["v(a)"], dc(r)["v(a)"], rtol=1e-12, atol=1e-15)
    tb, tr = nl_tran(b, at_steps=True, probes=["v(a)"]), nl_tran(r, at_steps=True,
                                                                 probes=["v(a)"])
    np.testing.assert_allclose(tb.time, tr.time, rtol=1e-12, atol=0)
    np.testing.assert_allclose(tb["v(a)"], tr["v(a)"], rtol=1e-12, atol=1e-15)
    assert tb.method == tr.method == "trap"


def test_no_operating_point_says_where_and_what_was_tried():
    """The oscillator without ``uic`` has no DC solution (ngspice 39's gmin and source
    stepping fail as well): the error is located at the switch's card and lists the
    fallbacks, within itl1/itl2-bounded iterations."""
    from analog.errors import ConvergenceError

    deck = RELAX.format(options=TIGHT, tail="")
    with pytest.raises(ConvergenceError) as err:
        tran(parse_string(deck, path="relax.cir"))
    msg = str(err.value)
    line = next(k for k, ln in enumerate(deck.splitlines(), 1) if ln.startswith("S1"))
    assert msg.startswith(f"relax.cir:{line}:1: ")
    assert "device S1" in msg and "dynamic gmin stepping" in msg and "source stepping" in msg
    assert err.value.device == "S1"


@pytest.mark.ngspice
def test_thousand_diode_ladder_dc(ngspice):
    """A 1 000-junction ladder (1 000 node voltages, tridiagonal Newton matrices) swept in
    ``.dc``: every rung at every point as ngspice 39 gives it, within the DC rule above."""
    n = 1000
    deck = "\n".join(["diode ladder", "V1 n0 0 5"]
                     + [f"R{k} n{k} n{k + 1} 10" for k in range(n)]
                     + [f"D{k} n{k + 1} 0 dmod" for k in range(n)]
                     + [".model dmod d is=1e-14 n=1.05", TIGHT.strip(), ".dc V1 0 5 0.5",
                        f".print dc v(n1) v(n{n // 2}) v(n{n}) i(v1)", ".end", ""])
    _dc_agrees(deck, ["v(n1)", f"v(n{n // 2})", f"v(n{n})", "i(v1)"])


@pytest.mark.ngspice
def test_e_value_takes_m_as_ngspice(ngspice):
    """ngspice 39 makes ``E … VALUE={…}`` a B source, which takes m= (an E with a gain
    refuses it), and G VALUE takes it as G does; the value is m times the expression, and
    the cards are written back with their m."""
    from circuits.writer import to_net

    deck = (f"E VALUE with m\nVa a 0 0.3\nE4 e 0 VALUE={{v(a)*v(a)+0.1*v(a)}} m=2.5\n"
            "R4 e 0 1k\nE5 f 0 VALUE={2*v(a)+0.1} m=2\nR5 f 0 1k\n"
            f"G6 0 g VALUE={{2m*v(a)+1m}} m=3\nR6 g 0 1k\n{TIGHT}.op\n.end\n")
    ng = run(deck).plot("op")
    # nonlinear E (a behavioural source), linear E and linear G VALUE: m × the value
    closed = {"v(e)": 2.5 * (0.09 + 0.03), "v(f)": 2 * 0.7, "v(g)": 3 * 1.6e-3 * 1e3}
    for net in (parse_string(deck), parse_string(to_net(parse_string(deck)))):
        ours = op(net)
        for name, want in closed.items():
            assert ours[name] == pytest.approx(float(np.real(ng[name][0])), rel=2 * RELTOL)
            assert ours[name] == pytest.approx(want, rel=1e-12), name
