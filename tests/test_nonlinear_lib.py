"""The nonlinear mechanical library ``netlists/lib/nonlinear.lib``: its subcircuits run in
ngspice 39 as written, our transient reproduces ngspice's on decks using each, and the
closed forms of impacts, dry friction and asymmetric damping hold in both.

Analogy (force–current): node voltage = velocity [m/s], branch current = force [N].  The
end-stop's relative displacement is the voltage of its node ``x`` [m].
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import netlists
from analog.ngspice import run
from analog.nonlinear.tran import tran
from circuits import parse_string

LIB = netlists.lib("nonlinear.lib")
RELTOL, VNTOL, ABSTOL = 1e-6, 1e-9, 1e-12       # every deck's .options
TRTOL = 7.0                                    # ngspice's default trtol
OPTIONS = f".options reltol={RELTOL:g} abstol={ABSTOL:g} vntol={VNTOL:g}"


def deck(title: str, body: str, options: str = OPTIONS) -> str:
    return f"{title}\n.include {LIB}\n{body.strip()}\n{options}\n.end\n"


def both(text: str, probes: list[str]):
    """(ngspice's, ours) accepted time points and probes: ``{"time": …, probe: …}``."""
    ng = run(text).plot("tran")
    ours = tran(parse_string(text), at_steps=True, probes=probes)
    return ({"time": np.real(ng["time"]), **{p: np.real(ng[p]) for p in probes}},
            {"time": ours.time, **{p: ours[p] for p in probes}})


def steps_agree(ng: dict, ours: dict, probes: list[str]) -> None:
    """The same algorithm step by step: ngspice's accepted points to its reltol, each value
    within what its Newton test accepts (reltol·|v| + vntol, abstol for a current)."""
    assert len(ours["time"]) == len(ng["time"])
    np.testing.assert_allclose(ours["time"], ng["time"], rtol=RELTOL, atol=0)
    for p in probes:
        floor = VNTOL if p.startswith("v") else ABSTOL
        np.testing.assert_allclose(ours[p], ng[p], rtol=0,
                                   atol=RELTOL * np.max(np.abs(ng[p])) + floor, err_msg=p)


def agree_within_own_error(text: str, probes: list[str]) -> None:
    """Ours on ngspice's own time points (landed on) against ngspice's values, within
    what ngspice itself misses by at these options: its error estimated against its run
    at reltol/100, read at the same points (a monotone cubic through the sharper run)."""
    from scipy.interpolate import PchipInterpolator

    ng = run(text).plot("tran")
    sharp = run(text.replace(f"reltol={RELTOL:g}", f"reltol={RELTOL / 100:g}")).plot("tran")
    tn = np.real(ng["time"])
    ours = tran(parse_string(text), times=tn, probes=probes)
    for p in probes:
        ref = np.real(ng[p])
        best = PchipInterpolator(np.real(sharp["time"]), np.real(sharp[p]))(tn)
        own = np.max(np.abs(ref - best))
        # a tolerance that still means something: at most a few 1e-4 of the peak, largest
        # where a contact force jumps (c·v at the instant of impact)
        assert own < 2e-3 * np.max(np.abs(ref)), p
        assert np.max(np.abs(ours[p] - ref)) <= own, p


def crossings(t: np.ndarray, y: np.ndarray, level: float) -> np.ndarray:
    """Times where ``y`` crosses ``level``, linearly interpolated between points."""
    d = y - level
    k = np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1]))
    return t[k] - d[k] * (t[k + 1] - t[k]) / (d[k + 1] - d[k])


# --------------------------------------------------------------------------- end-stop
M, K_STOP, GAP, V0 = 10.0, 200e3, 25e-3, 1.0     # kg, N/m, m, m/s
TMAX = 10e-6                                      # s: the .tran step, also its tmax
IMPACT = deck("mass onto an undamped end-stop", f"""
C1 s 0 {M:g} ic={-V0:g}
X1 s 0 endstop gap={GAP:g} k={K_STOP:g} c=0
.tran {TMAX:g} 60m uic
""")


@pytest.mark.ngspice
@pytest.mark.parametrize("who", ["ngspice", "ours"])
def test_impact_into_an_undamped_stop_is_a_half_sine(ngspice, who):
    # A mass m at -v0 meets the stop at x = -gap, t1 = gap/v0; in contact
    # m·x'' = -k·(x + gap), so x = -gap - (v0/ω)·sin(ω(t - t1)) with ω = √(k/m): a half-sine
    # of duration π/ω and depth v0/ω, leaving at +v0 (no damping, energy conserved).
    ng, ours = both(IMPACT, ["v(s)", "v(x1.x)"])
    r = ng if who == "ngspice" else ours
    t, x, v = r["time"], r["v(x1.x)"], r["v(s)"]
    w = math.sqrt(K_STOP / M)
    edges = crossings(t, x, -GAP)
    assert len(edges) == 2
    # free flight at constant velocity is integrated exactly: contact to rounding
    assert edges[0] == pytest.approx(GAP / V0, rel=1e-9)
    # the trapezoidal rule's period error on an oscillator, (ω·h)²/12 at steps h ≤ tmax,
    # plus the truncation-error control's trtol·reltol
    phase = (w * TMAX) ** 2 / 12
    assert (edges[1] - edges[0]) * w / math.pi == pytest.approx(1.0, abs=phase + TRTOL * RELTOL)
    # the deepest sampled point: within reltol of the depth, and within the sampling
    # error (v0/ω)·(ω·h)²/8 of a sine's crest
    depth = V0 / w
    assert -x.min() - GAP == pytest.approx(depth, abs=RELTOL * GAP + depth * (w * TMAX) ** 2 / 8)
    # energy is conserved on each linear piece; the two kinks (contact edges) each cost at
    # most the step's truncation-error bound, trtol·reltol
    assert v[-1] == pytest.approx(V0, rel=2 * TRTOL * RELTOL)


G = 9.81
DROP = deck("mass dropped onto a damped end-stop", f"""
C1 m 0 {M:g} ic=0
Ig 0 m {-M * G:g}
X1 m 0 endstop gap={GAP:g} k={K_STOP:g} c=1k
.tran 1m 1 uic
""")


@pytest.mark.ngspice
def test_drop_onto_a_damped_stop_is_ngspices_and_settles_on_the_stop(ngspice):
    # the end-stop's force is piecewise linear, so Newton lands in two iterations and our
    # transient takes ngspice's steps until, at rest, rounding moves one step by 1e-6 s
    probes = ["v(m)", "v(x1.x)"]
    agree_within_own_error(DROP, probes)
    ng, ours = both(DROP, probes)
    for r in (ng, ours):
        t, x, v = r["time"], r["v(x1.x)"], r["v(m)"]
        # free fall to the first contact, x = -g·t²/2 and v = -g·t: a constant force, which
        # both integration orders follow exactly in v; x is off by g·h²/2 for each
        # backward-Euler step h, the first h₀ = t[0] (x = h₀·v(h₀) = -g·h₀²) and the few
        # far shorter ones after it, under g·h₀² in all
        free = x > -GAP
        free[np.argmin(free):] = False
        np.testing.assert_allclose(v[free], -G * t[free], rtol=1e-9, atol=0)
        np.testing.assert_allclose(x[free], -G * t[free] ** 2 / 2, rtol=1e-9,
                                   atol=G * t[0] ** 2)
        # the contact at √(2·gap/g), within the error of a chord of that parabola over a
        # step ≤ tmax, g·tmax²/8, divided by the speed of impact √(2·g·gap)
        speed = math.sqrt(2 * G * GAP)
        t1 = crossings(t, x, -GAP)[0]
        assert t1 == pytest.approx(math.sqrt(2 * GAP / G), abs=G * 1e-3 ** 2 / 8 / speed)
        # at rest on the stop: the weight m·g held by its spring, x = -gap - m·g/k; the
        # contact's decay e^(-c·t/2m) = e^(-50 t) has made the residue negligible by t = 1 s
        assert x[-1] == pytest.approx(-GAP - M * G / K_STOP, rel=RELTOL, abs=VNTOL)
        assert abs(v[-1]) < RELTOL


CLIP = f"""
C1 s 0 {M:g} ic={-V0:g}
X1 s 0 {{stop}} gap={GAP:g} k={K_STOP:g} c=5k
.tran {TMAX:g} 80m uic
"""
#: the same stop without the clip: a plain Kelvin–Voigt contact, which pulls on rebound
KELVIN_VOIGT = """
.subckt kelvin_voigt a b params: gap=25m k=200k c=1k
Bx 0 x I=v(a,b)
Cx x 0 1 ic=0
Rx x 0 1g
Bf a b I={v(x) > gap ? k*(v(x)-gap) + c*v(a,b) : (v(x) < -gap ? k*(v(x)+gap) + c*v(a,b) : 0)}
.ends kelvin_voigt
"""


@pytest.mark.ngspice
def test_the_stop_only_pushes(ngspice):
    # Overdamped contact (c = 5 kN·s/m, ζ = c/2√(km) ≈ 1.8): on the way out c·v opposes
    # k·(x + gap) and would win before the edge.  The clipped stop then lets go: the force
    # on the mass is never downward, so its velocity never decreases, and it leaves the
    # stop coasting.  Monotone to what a Newton point accepts, reltol·|v| + vntol.
    ng, ours = both(deck("clipped stop", CLIP.format(stop="endstop")), ["v(s)", "v(x1.x)"])
    for r in (ng, ours):
        v, x = r["v(s)"], r["v(x1.x)"]
        assert np.min(np.diff(v)) > -(RELTOL * V0 + VNTOL)
        assert x[-1] > -GAP and v[-1] > 0 and np.ptp(v[-10:]) < RELTOL * V0 + VNTOL
    # the check has teeth: without the clip the contact pulls the mass back (ngspice)
    kv = run(deck("unclipped", KELVIN_VOIGT + CLIP.format(stop="kelvin_voigt"))).plot("tran")
    assert np.min(np.diff(np.real(kv["v(s)"]))) < -10 * (RELTOL * V0 + VNTOL)


# --------------------------------------------------------------------------- friction
K_SPRING, F0, X0 = 10e3, 100.0, 0.105             # N/m, N, m
FRICTION_TMAX = 1e-3
FRICTION = deck("mass-spring with Coulomb friction", f"""
C1 s 0 {M:g}
L1 s 0 {1 / K_SPRING:g} ic={K_SPRING * X0:g}
X1 s 0 coulomb f0={F0:g} v0=1m
.tran {FRICTION_TMAX:g} 0.7 uic
""")


@pytest.mark.ngspice
@pytest.mark.parametrize("who", ["ngspice", "ours"])
def test_dry_friction_oscillator_loses_4f0_over_k_per_cycle_and_sticks(ngspice, who):
    # m·x'' + k·x + F0·sgn(x') = 0 from rest at x0: each half-cycle is a half-period
    # π√(m/k) of oscillation about ±F0/k, so every turning point is 2·F0/k nearer 0 than
    # the last (4·F0/k per cycle); the motion stops at the first turning point inside
    # the stick band |x| ≤ F0/k.  x0 = 0.105 m, F0/k = 0.01 m: turning points 0.085,
    # 0.065, 0.045, 0.025, 0.005 — then stuck.  The spring's current is k·x.
    ng, ours = both(FRICTION, ["v(s)", "i(l1)"])
    r = ng if who == "ngspice" else ours
    t, x, v = r["time"], r["i(l1)"] / K_SPRING, r["v(s)"]
    half = math.pi * math.sqrt(M / K_SPRING)
    band = F0 / K_SPRING
    w = math.sqrt(K_SPRING / M)
    # tanh's stick band (v0 = 1 mm/s against a peak 2.8 m/s) lowers the friction only
    # within ~v0 of each reversal: ΔE ≈ 0.8·F0·v0²/|x''| ≈ 1e-6 J, an amplitude change
    # ΔE/(k·x) ≈ 1e-9 m, far below what is asserted.  The sampled turning point lies within
    # max|x''|·tmax²/8 of the true one; its time within tmax and the trapezoidal period
    # error (ω·tmax)²/12 per half-period.
    accel = (K_SPRING * X0 + F0) / M
    sampled = accel * FRICTION_TMAX ** 2 / 8
    for n in range(1, 6):
        sel = (t > (n - 0.25) * half) & (t < (n + 0.25) * half)
        j = np.argmax((-1) ** n * x[sel])      # a crest (n even) or a trough (n odd)
        expected = (-1) ** n * (X0 - 2 * n * band)
        assert x[sel][j] == pytest.approx(expected, abs=sampled + RELTOL * X0), n
        if n < 5:   # the last one turns into a creep, not a crest
            phase = n * half * (w * FRICTION_TMAX) ** 2 / 12
            assert t[sel][j] == pytest.approx(n * half, abs=FRICTION_TMAX + phase), n
    # stuck in the band: the spring force k|x| < F0 only creeps through tanh's slope,
    # |v| ≈ v0·atanh(k|x|/F0) ≤ v0·atanh(1/2)
    after = t > 5 * half + 0.02
    assert np.all(np.abs(x[after]) <= band)
    assert np.all(np.abs(v[after]) <= 1e-3 * math.atanh(0.5) * (1 + 1e-3))


@pytest.mark.ngspice
def test_friction_oscillator_agrees_with_ngspice_within_its_own_error(ngspice):
    # tanh is smooth: each Newton's last update differs from ngspice's in rounding, and
    # the step sequences part at the reversals, where tanh turns sharply
    agree_within_own_error(FRICTION, ["v(s)", "i(l1)"])


# --------------------------------------------------------------------------- asymmetric damper
CC, CR, VAMP, FREQ = 500.0, 2000.0, 0.3, 2.0      # N·s/m, N·s/m, m/s, Hz
DAMPER_TMAX = 1e-3
DAMPER = deck("asymmetric damper under a sine velocity", f"""
Vd d 0 sin(0 {VAMP:g} {FREQ:g})
X1 d 0 asymdamper cc={CC:g} cr={CR:g}
Vb base 0 sin(0 {VAMP:g} {FREQ:g})
C1 seat 0 80
L1 seat base 50u
X2 seat base asymdamper cc={CC:g} cr={CR:g}
.tran {DAMPER_TMAX:g} 1
""")


@pytest.mark.ngspice
def test_asymmetric_damper_dissipates_the_mean_rate(ngspice):
    # v = V·sin ωt across the damper: F = cr·v while v > 0 (rebound), cc·v while v < 0
    # (compression); over a cycle ∫F·v dt = cr·V²·π/2ω + cc·V²·π/2ω = (cc+cr)/2·V²·π/ω.
    probes = ["v(d)", "i(vd)", "v(seat)", "i(l1)", "i(vb)"]
    ng, ours = both(DAMPER, probes)
    steps_agree(ng, ours, probes)             # piecewise linear: ngspice's steps
    w = 2 * math.pi * FREQ
    exact = (CC + CR) / 2 * VAMP ** 2 * math.pi / w
    for r in (ng, ours):
        t, v, force = r["time"], r["v(d)"], -r["i(vd)"]   # the source's current is -F
        one = (t >= 0.5 - 1e-12) & (t <= 1.0 + 1e-12)        # the second cycle
        p = force[one] * v[one]
        energy = float(np.sum((p[1:] + p[:-1]) / 2 * np.diff(t[one])))
        # the trapezoidal quadrature error: T·h²·max|P''|/12 with P'' ≤ 2ω²·cr·V²
        bound = (1 / FREQ) * DAMPER_TMAX ** 2 * 2 * w ** 2 * CR * VAMP ** 2 / 12
        assert energy == pytest.approx(exact, abs=bound + RELTOL * exact)
        # the rates: rebound when a moves away from b, compression towards it; the crest
        # sampled within (ω·h)²/8 of the peak
        crest = (w * DAMPER_TMAX) ** 2 / 8
        assert force.max() == pytest.approx(CR * VAMP, rel=crest)
        assert force.min() == pytest.approx(-CC * VAMP, rel=crest)
