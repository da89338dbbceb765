"""Exact transients for SIN and EXP sources, against closed forms and ngspice 39.

The exact solver takes a SIN (delay, damping, phase) or EXP source as a sum of complex
exponentials between its breakpoints, so its samples do not depend on the time step.
The closed forms below are solved by hand from each circuit's ODE (particular plus
homogeneous solution), including the resonant cases where the drive's exponent equals a
pole of the circuit (the response then grows like t·e^{λt}).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import analog.transient as transient
from analog.ngspice import run
from analog.op import op
from analog.transient import tran
from circuits import NetlistError, parse_string
from circuits.writer import to_net

RC_SIN = """RC low-pass driven by a delayed, damped sine with a phase
V1 in 0 SIN({vo} {va} {f} {td} {theta} {phase})
R1 in out {r}
C1 out 0 {c}
.tran {tstep} {tstop}
.print tran v(out)
.end
"""

RC_EXP = """RC low-pass driven by two exponential edges
V1 in 0 EXP({v1} {v2} {td1} {tau1} {td2} {tau2})
R1 in out 1k
C1 out 0 1u
.tran {tstep} 20m
.print tran v(out)
.end
"""

TANK = """parallel LC tank driven by a sine current at its own resonance
I1 0 top SIN(0 {amp} {f})
L1 top 0 {l}
C1 top 0 {c}
.tran {tstep} {tstop}
.print tran i(L1) v(top)
.end
"""


def rc_sine_closed_form(t, vo, va, f, td, theta, phase_deg, tau):
    """v' = (u − v)/τ from the DC state of the value before the delay, u = SIN."""
    phi = math.radians(phase_deg)
    u0 = vo + va * math.sin(phi)
    v = np.full_like(t, u0)
    s = t - td
    on = s > 0
    lam, sig = -1.0 / tau, complex(-theta, 2 * math.pi * f)
    c = -1j * va * np.exp(1j * phi)  # va e^{−θs} sin(ωs + φ) = Re(c e^{σs})
    # x = v − vo obeys x' = λx + Re(c e^{σs})/τ with x(0) = u0 − vo
    x = (u0 - vo) * np.exp(lam * s[on]) + (c / tau * (np.exp(sig * s[on]) - np.exp(lam * s[on]))
                                           / (sig - lam)).real
    v[on] = vo + x
    return v


@pytest.mark.parametrize("tstep", [2e-3, 0.37e-3, 0.05e-3])
@pytest.mark.parametrize("theta,phase", [(0.0, 0.0), (40.0, 30.0), (-15.0, -120.0)])
def test_sine_into_rc_matches_the_closed_form_at_any_step(tstep, theta, phase):
    p = dict(vo=0.5, va=2.0, f=50.0, td=3e-3, theta=theta, phase=phase, r=1e3, c=2e-6)
    net = parse_string(RC_SIN.format(**p, tstep=tstep, tstop=40e-3))
    res = tran(net)
    want = rc_sine_closed_form(res.time, p["vo"], p["va"], p["f"], p["td"], theta, phase,
                               p["r"] * p["c"])
    # a step of 2 ms is a tenth of the sine's period: linear joins would miss by ~5 %
    assert np.abs(res["v(out)"] - want).max() <= 1e-9 * np.ptp(want)


def test_omitted_or_zero_frequency_is_one_over_tstop():
    a = tran(parse_string(RC_SIN.format(vo=0, va=1, f=0, td=0, theta=0, phase=0, r=1e3, c=1e-6,
                                        tstep=1e-4, tstop=0.02)))
    want = rc_sine_closed_form(a.time, 0, 1, 50.0, 0, 0, 0, 1e-3)
    assert np.abs(a["v(out)"] - want).max() <= 1e-9


@pytest.mark.parametrize("tstep", [1e-3, 0.1e-3])
def test_exp_into_rc_with_resonant_time_constant(tstep):
    """τ1 = RC: the rising edge's exponent is the circuit's pole (response ∝ t·e^{−t/τ})."""
    net = parse_string(RC_EXP.format(v1=1, v2=-1, td1="2m", tau1="1m", td2="6m", tau2="2m",
                                     tstep=tstep))
    res = tran(net)
    t, tau, dv = res.time, 1e-3, -2.0
    want = np.ones_like(t)
    s1, s2 = t - 2e-3, t - 6e-3
    a, b = s1 > 0, s2 > 0
    # input dv·(1 − e^{−s/τ}) with τ = RC: step response minus the resonant part
    want[a] += dv * (1 - np.exp(-s1[a] / tau)) - dv * (s1[a] / tau) * np.exp(-s1[a] / tau)
    # input −dv·(1 − e^{−s/τ2}), τ2 = 2τ
    t2 = 2e-3
    resp = (1 - np.exp(-s2[b] / tau)) - (np.exp(-s2[b] / t2) - np.exp(-s2[b] / tau)) / (1 - tau / t2)
    want[b] -= dv * resp
    assert np.abs(res["v(out)"] - want).max() <= 1e-9 * np.ptp(want)


def test_lossless_tank_driven_at_resonance_grows_linearly():
    """iL'' + ω0² iL = ω0² I sin(ω0 t): iL = I/2·(sin ω0t − ω0 t cos ω0t) from rest."""
    l, c, amp = 1e-3, 1e-6, 0.1
    w0 = 1 / math.sqrt(l * c)
    f0 = w0 / (2 * math.pi)
    net = parse_string(TANK.format(amp=amp, f=f0, l=l, c=c, tstep=1 / f0 / 7, tstop=30 / f0))
    res = tran(net)
    t = res.time
    want = amp / 2 * (np.sin(w0 * t) - w0 * t * np.cos(w0 * t))
    assert np.abs(res["i(L1)"] - want).max() <= 1e-9 * np.ptp(want)
    # v = L iL' = L·I/2·ω0²·t·sin(ω0 t)
    vwant = l * amp / 2 * w0 ** 2 * t * np.sin(w0 * t)
    assert np.abs(res["v(top)"] - vwant).max() <= 1e-9 * np.ptp(vwant)


def test_capacitor_current_across_a_sine_source_is_the_exact_derivative():
    """i(V1) = −C·dv/dt: a feedthrough of the input's derivative (no state)."""
    deck = """C across a source
V1 a 0 SIN(0 1 1k 0.2m 300 45)
C1 a 0 1u
R1 a 0 1k
.tran 0.13m 5m
.print tran i(V1)
.end
"""
    res = tran(parse_string(deck))
    t = res.time
    s = t - 0.2e-3
    w, th, phi = 2 * math.pi * 1e3, 300.0, math.radians(45)
    dv = np.where(s > 0, np.exp(-th * np.maximum(s, 0)) * (w * np.cos(w * s + phi)
                                                           - th * np.sin(w * s + phi)), 0.0)
    v = np.where(s > 0, np.exp(-th * np.maximum(s, 0)) * np.sin(w * s + phi), math.sin(phi))
    want = -1e-6 * dv - v / 1e3
    # at the delay the derivative jumps; the sample there takes the slope from the right
    assert np.abs(res["i(V1)"] - want).max() <= 1e-9 * np.ptp(want)


def test_direct_recurrence_agrees_with_the_modal_one(monkeypatch):
    """The ill-conditioned-basis path (expm per step) takes the exponentials too."""
    deck = RC_SIN.format(vo=0.5, va=2, f=50, td=3e-3, theta=40, phase=30, r=1e3, c=2e-6,
                         tstep=1e-3, tstop=40e-3)
    modal = tran(parse_string(deck))
    monkeypatch.setattr(transient, "MODAL_COND_LIMIT", 0.0)
    direct = tran(parse_string(deck))
    want = rc_sine_closed_form(modal.time, 0.5, 2, 50, 3e-3, 40, 30, 2e-3)
    assert np.abs(direct["v(out)"] - want).max() <= 1e-9 * np.ptp(want)
    tank = TANK.format(amp=0.1, f=1 / (2 * math.pi * math.sqrt(1e-9)), l=1e-3, c=1e-6,
                       tstep=1e-5, tstop=2e-3)
    a = tran(parse_string(tank))
    monkeypatch.setattr(transient, "MODAL_COND_LIMIT", 1e8)
    b = tran(parse_string(tank))
    assert np.abs(a["i(L1)"] - b["i(L1)"]).max() <= 1e-9 * np.ptp(b["i(L1)"])


def test_samples_do_not_depend_on_the_step():
    deck = RC_EXP.format(v1=0, v2=1, td1="1.5m", tau1="0.7m", td2="9m", tau2="3m", tstep="1m")
    net = parse_string(deck)
    spec = net.analyses[0]
    coarse = tran(net)
    fine = tran(net, dataclasses.replace(spec, tstep=spec.tstep / 8))
    assert np.abs(fine["v(out)"][::8] - coarse["v(out)"]).max() <= 1e-12


def test_zero_order_hold_samples_the_waveform():
    """``hold="zoh"`` holds each sample (not exact): the documented difference is O(h)."""
    deck = RC_SIN.format(vo=0, va=1, f=50, td=0, theta=0, phase=0, r=1e3, c=1e-6,
                         tstep=1e-4, tstop=0.02)
    exact, held = tran(parse_string(deck)), tran(parse_string(deck), hold="zoh")
    gap = np.abs(exact["v(out)"] - held["v(out)"]).max()
    assert 1e-3 < gap < 0.1  # ω·h = 0.031: a held sine lags by about half a step


# ----------------------------------------------------------------------------- parsing
def test_exp_is_parsed_written_and_refused_when_malformed():
    net = parse_string(RC_EXP.format(v1=0, v2=5, td1="2m", tau1="1m", td2="0", tau2="0",
                                     tstep="1m"))
    assert "EXP(0 5 2m 1m)" in to_net(net)
    with pytest.raises(NetlistError, match=r":2:\d+: .*EXP takes 2 to 6 values"):
        parse_string("t\nV1 a 0 EXP(1)\nR1 a 0 1\n.end\n")


# ----------------------------------------------------------------------------- ngspice
# The transient against ngspice at its own time points: tests/golden/sine_exp_sources.cir
# (test_crosscheck.py), which also checks the EXP defaults of omitted and zero fields.


@pytest.mark.ngspice
def test_operating_point_of_a_sine_with_phase_agrees_with_ngspice(ngspice):
    deck = """sine with a phase, no DC value: the value at t = 0 sets the operating point
V1 a 0 SIN(0.5 2 1k 0 0 30)
R1 a b 1k
R2 b 0 3k
V2 c 0 EXP(-1 4 1m)
R3 c 0 1k
.op
.end
"""
    ref = run(deck, executable=ngspice)
    ours = op(parse_string(deck))
    opplot = ref.plot("op")
    assert ours["v(b)"] == pytest.approx(opplot["v(b)"][0], rel=1e-12)
    assert ours["v(b)"] == pytest.approx(0.75 * (0.5 + 2 * math.sin(math.radians(30))), rel=1e-12)
    assert ours["v(c)"] == pytest.approx(opplot["v(c)"][0], rel=1e-12) == -1.0


CORNERS = """capacitor across a PWL source: its current jumps at the corners
V1 a 0 PWL(0 0 1m 1 2m 1 3m -1 4m -1)
C1 a 0 1u
R1 a 0 1k
.tran 0.5m 5m
.print tran i(V1)
.end
"""


@pytest.mark.ngspice
def test_a_current_that_jumps_at_a_corner_is_reported_from_the_left(ngspice):
    """i(V1) = −C·dv/dt − v/R jumps at every PWL corner.  ngspice reports the sample at a
    corner as the end of the step that reaches it (and t = 0 as the DC state, at rest);
    so does the exact solver: −C·(slope before) − v/R."""
    res = tran(parse_string(CORNERS))
    ref = run(CORNERS, executable=ngspice).tran
    for corner, slope_before, v in ((0.0, 0.0, 0.0), (1e-3, 1e3, 1.0), (2e-3, 0.0, 1.0),
                                    (3e-3, -2e3, -1.0), (4e-3, 0.0, -1.0)):
        want = -1e-6 * slope_before - v / 1e3
        k = int(np.argmin(np.abs(res.time - corner)))
        j = int(np.argmin(np.abs(ref["time"] - corner)))
        assert res["i(V1)"][k] == pytest.approx(want, rel=1e-12, abs=1e-18), corner
        assert ref["i(v1)"][j] == pytest.approx(want, rel=1e-9, abs=1e-15), corner


# --------------------------------------------------------------------------- PULSE fields
PULSE_ON_R = """PULSE source on a resistor: v(in) is the waveform at ngspice's own time points
V1 in 0 PULSE({args})
R1 in 0 1k
.tran 0.1m 10m
.print tran v(in)
.end
"""

#: One deck per ngspice 39 rule (vsrcload.c): a zero or omitted tr/tf is tstep, a zero or
#: omitted pw/per is tstop, td may be negative, np > 0 ends the train (np ≤ 0 does not),
#: other negative fields are taken literally in ngspice's order of tests.
PULSE_RULES = {
    "pw_zero_is_tstop": "0 1 1m 1m 1m 0 4m",
    "pw_omitted_is_tstop": "0 1 1m 1m 1m",
    "tr_tf_zero_are_tstep": "0 1 1m 0 0 2m 4m",
    "per_zero_is_tstop": "0 1 1m 1m 1m 1m 0",
    "all_zero": "0 1 0 0 0 0 0 0",
    "td_negative": "0 1 -2.5m 1m 1m 0.5m 2m",
    "np_integer": "0 1 1m 1m 1m 1m 3m 2",
    "np_fractional": "1 -2 0.3m 2m 0.5m 0 3m 2.5",
    "np_zero_or_negative_repeat": "0 1 1m 1m 1m 1m 3m -2",
    "tf_negative": "0 1 1m 1m -1m 2m 4m",  # (a negative tr aborts ngspice: refused)
    "pw_negative": "0 1 1m 1m 1m -1m 4m",
    "per_negative": "0 1 1m 1m 1m 1m -4m",
}


@pytest.mark.ngspice
@pytest.mark.parametrize("args", PULSE_RULES.values(), ids=PULSE_RULES.keys())
def test_pulse_waveform_is_ngspices_at_its_time_points(ngspice, args):
    """The value of the source itself: exact (a few ulps) at every point ngspice took."""
    from analog.waveforms import source_values

    deck = PULSE_ON_R.format(args=args)
    ref = run(deck, executable=ngspice).tran
    src = next(e for e in parse_string(deck).elements if e.name.lower() == "v1")
    ours = source_values(src, ref["time"], 1e-4, 1e-2, np.random.default_rng(0))
    # levels up to 2 V: a few ulps of them
    assert np.abs(ours - ref["v(in)"]).max() <= 16 * np.finfo(float).eps


PULSE_RC = """RC low-pass driven by a PULSE, ngspice at a tight tolerance and a 2 us step
V1 in 0 PULSE({args})
R1 in out 1k
C1 out 0 1u
.options reltol=1e-7 abstol=1e-15 vntol=1e-12
.tran 0.1m 10m 0 2u
.print tran v(out)
.end
"""


@pytest.mark.ngspice
@pytest.mark.parametrize("args", PULSE_RULES.values(), ids=PULSE_RULES.keys())
def test_pulse_into_rc_agrees_with_ngspice(ngspice, args):
    """The exact transient against ngspice interpolated linearly to our samples.  With
    ngspice's step h ≤ 2 us and τ = 1 ms, interpolating costs ≤ h²/8·|v''| ≤ h²/(8 τ·min(tr,
    tf)) of a unit jump (5e-7), and a jump, which ngspice takes over one step, h/τ (2e-3)
    at the samples just after it, decaying as e^{−t/τ}: the bound is h/τ times the largest
    jump, |v2 − v1| ≤ 3 V."""
    deck = PULSE_RC.format(args=args)
    ref = run(deck, executable=ngspice).tran
    ours = tran(parse_string(deck))
    h = np.diff(ref["time"]).max()
    assert h <= 2e-6 * (1 + 1e-9)
    want = np.interp(ours.time, ref["time"], ref["v(out)"])
    assert np.abs(ours["v(out)"] - want).max() <= h / 1e-3 * 3


PULSE_OP = """operating point of a PULSE without DC: its value at t = 0
V1 a 0 PULSE({args})
R1 a 0 1k
.op
.end
"""


@pytest.mark.ngspice
@pytest.mark.parametrize("args, want", [("0 1 1m 1m 1m 1m 4m", 0.0), ("0 1 -1.5m 1m 1m 1m 4m", 1.0),
                                        ("0 1 -5m 1m 1m 1m 4m", 1.0), ("0 1 -2.5m 1m 1m 0.5m 2m", 0.5)])
def test_operating_point_of_a_pulse_with_negative_delay_agrees_with_ngspice(ngspice, args, want):
    """ngspice's .op evaluates the train at t = 0; a negative td reaches into it (the last
    deck wraps into its second period's rise: 0.5 V)."""
    deck = PULSE_OP.format(args=args)
    ref = run(deck, executable=ngspice).plot("op")["v(a)"][0]
    assert op(parse_string(deck))["v(a)"] == ref == want


def test_operating_point_inside_a_defaulted_ramp_is_refused():
    """tr omitted is tstep, 0 at an .op: ngspice divides 0/0 and fails ("timestep too small")."""
    from analog.errors import AnalysisError

    with pytest.raises(AnalysisError, match="V1: the PULSE at t = 0 .* omitted or zero"):
        op(parse_string(PULSE_OP.format(args="0 1 -0.05m")))


def test_outputs_at_arbitrary_times_are_the_exact_solution_there():
    """``tran(times=…)``: samples at irregular times (a simulator's own steps, a corner of
    the source among them, one repeated) are the closed form there, not interpolations
    of the output grid."""
    p = dict(vo=0.5, va=2.0, f=50.0, td=3e-3, theta=40.0, phase=30.0, r=1e3, c=2e-6)
    net = parse_string(RC_SIN.format(**p, tstep=2e-3, tstop=40e-3))
    times = np.sort(np.concatenate([[0.0, 3e-3, 3e-3, 40e-3],
                                    np.random.default_rng(1).uniform(0, 40e-3, 300)]))
    res = tran(net, method="exact", times=times)
    assert res.time.shape == times.shape
    np.testing.assert_allclose(res.time, times, rtol=0, atol=1e-9 * 2e-3)
    want = rc_sine_closed_form(times, p["vo"], p["va"], p["f"], p["td"], p["theta"],
                               p["phase"], p["r"] * p["c"])
    # linear joins of the 2 ms output grid would miss by ~5 % of the range
    assert np.abs(res["v(out)"] - want).max() <= 1e-9 * np.ptp(want)
