"""The adaptive transient (TR-BDF2 under local-error control, ``auto`` beyond the exact
solver's dense limit): its error estimate against the exact one-step error, against the
exact solver where a fixed step resolves nothing, and RLC power grids with decaps against
ngspice 39 at tight tolerances."""
from __future__ import annotations

import math
import time

import numpy as np
import pytest
from grids import rlc_grid

import analog.transient as transient
from analog.integrators import ERR_CONST, GAMMA, adaptive_trbdf2
from analog.mna import assemble
from analog.ngspice import run
from analog.transient import tran
from circuits import parse_string

TIGHT = ".options reltol=1e-6 abstol=1e-12 vntol=1e-9"


def test_the_error_estimate_is_the_one_step_error():
    """x' = −x, one step h from x = 1: the estimate → the exact error e^{−h} − x⁺ as h → 0
    (both O(h³); their ratio → 1 like 1 + O(h))."""
    deck = "decay\nR1 a 0 1\nC1 a 0 1 ic=1\n.tran 1 1 uic\n.end\n"
    system = assemble(parse_string(deck))
    x0 = np.ones(system.size)
    L = np.eye(system.size)
    for h in (0.04, 0.02):
        y, steps = adaptive_trbdf2(system, L, x0, np.array([0.0, h]), lambda k, f: np.zeros(0),
                                   rtol=0.0, atol=np.full(system.size, 1.0))
        assert steps == 1
        got = y[1, 0]
        # the filtered estimate: (C/(D·h) + G)⁻¹ (C/(D·h)) ERR_CONST·h³·x''' with x''' = −1
        d = (1 - GAMMA) / (2 - GAMMA)
        est = ERR_CONST * h ** 3 * -1.0 / (1 + d * h)
        assert abs((got - math.exp(-h)) / est - 1) <= 2 * h


def test_adaptive_resolves_what_the_fixed_step_cannot(monkeypatch):
    """A 5 GHz resonance (Q ≈ 2) sampled every 40 ps (five steps a period): the fixed step
    is off by percents (ngspice 39's default: 5 %); the adaptive one agrees with the exact
    solver to a fraction of reltol."""
    deck = """ringing LC
I1 0 a pulse(0 1m 100p 10p 10p 300p 1)
C1 a 0 1p
L1 a b 1n
R1 b 0 15
.tran 40p 3n
.print tran v(a) v(b) i(L1)
.end
"""
    net = parse_string(deck)
    probes = ["v(a)", "v(b)", "i(L1)"]
    ex = tran(net, probes=probes)
    assert ex.method == "exact"
    fixed = tran(net, probes=probes, method="trbdf2")
    monkeypatch.setattr(transient, "TRAN_EXACT_LIMIT", 2)
    auto = tran(net, probes=probes)
    assert auto.method == "adaptive"
    for p in probes:
        span = np.ptp(ex[p])
        assert np.abs(fixed[p] - ex[p]).max() / span > 0.01, p
        # local error 0.03·reltol per step; the global error stays below reltol = 1e-3
        assert np.abs(auto[p] - ex[p]).max() / span <= 1e-3, p


def test_the_step_grows_back_once_the_fast_transient_has_died():
    """An RC decay (τ = 1 µs) on a 10 µs grid: the first intervals are crossed in small
    steps; once the state has decayed (e^−100 by 100 µs) every interval is crossed in one
    step again (a halved step used to stay halved: two steps an interval to the end)."""
    deck = "decay\nR1 a 0 1k\nC1 a 0 1n ic=1\n.tran 10u 1m uic\n.end\n"
    system = assemble(parse_string(deck))
    t = np.linspace(0, 1e-3, 101)
    times: list[float] = []
    adaptive_trbdf2(system, np.eye(system.size), np.ones(system.size), t,
                    lambda k, f: np.zeros(0), rtol=3e-5, atol=np.full(system.size, 1e-12),
                    accepted=lambda time, x: times.append(time))
    late = [s for s in times if s > 1.0001e-4]
    assert len(late) == 90 and np.allclose(np.diff(late), 1e-5)


def test_a_static_circuit_takes_one_step_per_interval():
    """Sources constant, nothing moves: no estimate can fail, so no step is halved."""
    deck = "static\nV1 a 0 1\nR1 a b 1k\nC1 b 0 1n\nL1 b 0 1m\n.tran 1u 100u\n.end\n"
    system = assemble(parse_string(deck))
    t = np.linspace(0, 1e-4, 101)
    x0 = transient.initial_state(system, np.ones(1), False)
    _, steps = adaptive_trbdf2(system, np.eye(system.size), x0, t, lambda k, f: np.ones(1),
                               rtol=3e-5, atol=np.full(system.size, 1e-12))
    assert steps == 100


def _against_ngspice(n: int, ngspice: str) -> tuple[dict, float, float]:
    deck, probes = rlc_grid(n)
    tight, _ = rlc_grid(n, TIGHT, tmax="0.5p")
    t0 = time.perf_counter()
    ref = run(tight, executable=ngspice, timeout=600).tran
    t_ng = time.perf_counter() - t0
    net = parse_string(deck)
    t0 = time.perf_counter()
    ours = tran(net)
    t_ours = time.perf_counter() - t0
    assert ours.method == "adaptive"
    errs = {}
    for p in probes:
        want = np.interp(ours.time, ref["time"], ref[p])
        errs[p] = np.abs(ours[p] - want).max() / np.ptp(ref[p])
    return errs, t_ours, t_ng


@pytest.mark.slow
@pytest.mark.ngspice
@pytest.mark.parametrize("n", [10, 20])
def test_rlc_power_grid_agrees_with_tight_ngspice(n, ngspice):
    """10×10 (≈ 600 unknowns) and 20×20 (≈ 2 300) grids, 10 ps output step: the old fixed
    step of tstep was 5 % off on the 10×10; the default must be within 1e-3 of each range.

    ngspice runs at reltol 1e-6 with tmax 0.5 ps; its points are interpolated linearly
    onto ours (≤ h²·max|v''|/8, ~1e-5 of the range at 0.5 ps)."""
    errs, _, _ = _against_ngspice(n, ngspice)
    for p, err in errs.items():
        assert err <= 1e-3, f"{p}: {err:.2e} of its range"
