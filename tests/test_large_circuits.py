"""Circuits beyond the exact solver's dense limit: the automatic paths, against a closed-form
cascade, the exact solver on smaller copies, and ngspice 39 on a 10 000-element ladder."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import analog.transient as transient
from analog.ac import ac
from analog.mna import assemble
from analog.ngspice import run
from analog.transient import tran
from circuits import parse_file, parse_string

GOLDEN = Path(__file__).resolve().parent / "golden"
R, C = 10.0, 1e-9


def ladder(sections: int, cards: str, source: str = "dc 0 ac 1 pulse(0 1 0 20u 20u 200u 1)",
           r: float = R, c: float = C) -> str:
    lines = [f"RC ladder of {sections} sections", f"V1 n0 0 {source}"]
    for i in range(sections):
        lines += [f"R{i + 1} n{i} n{i + 1} {r:g}", f"C{i + 1} n{i + 1} 0 {c:g}"]
    return "\n".join(lines + [cards, ".end"]) + "\n"


def cascade(sections: int, freqs: np.ndarray, nodes: list[int]) -> dict[int, np.ndarray]:
    """v(n_k)/v(n_0) of the ladder from its admittances, section by section from the far end."""
    s = 2j * np.pi * freqs
    Y = [None] * (sections + 1)
    Y[sections] = s * C
    for i in range(sections - 1, 0, -1):
        Y[i] = s * C + 1.0 / (R + 1.0 / Y[i + 1])
    out, v = {}, np.ones_like(s)
    for i in range(1, sections + 1):
        v = v * (1.0 / Y[i]) / (R + 1.0 / Y[i])
        if i in nodes:
            out[i] = v
    return out


@pytest.mark.slow
def test_ac_of_a_10000_element_ladder_is_the_cascade():
    n = 5000
    net = parse_string(ladder(n, ".ac dec 20 1k 1meg"))
    res = ac(net, probes=[f"v(n{n})", f"v(n{n // 2})", "v(n1)"])
    assert res.method == "direct"  # the dense reduction would take minutes
    want = cascade(n, res.freqs, [1, n // 2, n])
    for k in (1, n // 2, n):
        got = res[f"v(n{k})"]
        # conditioning: each section's solve loses ~eps; 5000 in cascade
        assert np.abs(got - want[k]).max() <= 1e-9 * np.abs(want[k]).max() + 1e-12, k


def test_sparse_and_dense_integrators_agree_to_rounding():
    net = parse_string(ladder(60, ".tran 1u 300u"))
    sp_sys, de_sys = assemble(net, sparse=True), assemble(net, sparse=False)
    for method in ("trap", "gear2", "trbdf2"):
        a = tran(sp_sys, probes=["v(n60)", "v(n30)"], method=method)
        b = tran(de_sys, probes=["v(n60)", "v(n30)"], method=method)
        for p in ("v(n60)", "v(n30)"):
            # two LU orderings of a well-conditioned matrix (cond ~1e3) over 300 steps
            assert np.abs(a[p] - b[p]).max() <= 1e-11 * np.ptp(b[p]), (method, p)


@pytest.mark.slow
def test_auto_switches_to_adaptive_beyond_the_limit(monkeypatch):
    # sections of RC = 0.1 ms: h·max|λ| ≈ 4h/RC = 0.04 at the 1 µs step
    deck = ladder(40, ".tran 1u 2m", r=1e3, c=100e-9)
    probes = ["v(n1)", "v(n3)", "v(n8)"]
    exact = tran(parse_string(deck), probes=probes)
    assert exact.method == "exact"
    monkeypatch.setattr(transient, "TRAN_EXACT_LIMIT", 20)
    auto = tran(parse_string(deck), probes=probes)
    assert auto.method == "adaptive"
    # the fixed-step TR-BDF2 is second order: halving h divides its error by 4
    fixed = tran(parse_string(deck), probes=probes, method="trbdf2")
    spec = parse_string(deck).analyses[0]
    half = tran(parse_string(deck), dataclasses.replace(spec, tstep=0.5e-6), probes=probes,
                method="trbdf2")
    for p in probes:
        span = np.ptp(exact[p])
        assert span > 0.01, p
        # local error ≤ 0.03·reltol of the range per step; a decaying ladder does not
        # accumulate it
        assert np.abs(auto[p] - exact[p]).max() / span <= 1e-4, p
        err = np.abs(fixed[p] - exact[p]).max() / span
        err2 = np.abs(half[p][::2] - exact[p]).max() / span
        assert err <= 1e-4 and 3.5 <= err / err2 <= 4.5, (p, err, err2)


def test_trbdf2_damps_what_trap_rings_on():
    """stiff_rc: a 1 µs mode under a 1 ms step (h·|λ| = 1000).  The trapezoidal rule maps
    it to a factor ≈ −0.998 per step (it rings); TR-BDF2 is L-stable."""
    net = parse_file(GOLDEN / "stiff_rc.cir")
    system = assemble(net)
    ex = tran(system, probes=["v(n1)"], method="exact")["v(n1)"]
    span = np.ptp(ex)
    trap = np.abs(tran(system, probes=["v(n1)"], method="trap")["v(n1)"] - ex).max() / span
    trb = np.abs(tran(system, probes=["v(n1)"], method="trbdf2")["v(n1)"] - ex).max() / span
    assert trap > 3e-5 and trb < 1e-5 and trb < trap / 10


def test_fixed_step_takes_sine_inputs_at_the_inner_point():
    """TR-BDF2 evaluates SIN exactly at t + γh: halving h divides its error by 4."""
    deck = """RC on a sine
V1 in 0 SIN(0 1 1k 0.1m 100 20)
R1 in out 1k
C1 out 0 100n
.tran 20u 3m
.end
"""
    net = parse_string(deck)
    spec = net.analyses[0]
    ex = tran(net, probes=["v(out)"])["v(out)"]
    e1 = np.abs(tran(net, probes=["v(out)"], method="trbdf2")["v(out)"] - ex).max()
    half = tran(net, dataclasses.replace(spec, tstep=10e-6), probes=["v(out)"], method="trbdf2")
    e2 = np.abs(half["v(out)"][::2] - ex).max()
    assert 3.8 <= e1 / e2 <= 4.2


@pytest.mark.slow
@pytest.mark.ngspice
def test_10000_element_transient_agrees_with_ngspice(ngspice):
    """5000 sections, the default (adaptive sparse TR-BDF2, held to the deck's reltol 1e-6)
    against ngspice at the same tolerances.

    Ours is compared at ngspice's own time points through linear interpolation of our
    1 µs grid: its error is ≤ h²·max|v''|/8, ~1e-5 of the range for the 20 µs edges.
    """
    n = 5000
    deck = ladder(n, f".options reltol=1e-6 abstol=1e-15 vntol=1e-12\n"
                     f".tran 1u 600u\n.print tran v(n{n // 10}) v(n{n // 50})")
    ref = run(deck, executable=ngspice, timeout=300).tran
    ours = tran(parse_string(deck))
    assert ours.method == "adaptive"
    for p in (f"v(n{n // 10})", f"v(n{n // 50})"):
        want = ref[p]
        got = np.interp(ref["time"], ours.time, ours[p])
        err = np.abs(got - want).max() / np.ptp(want)
        assert err <= 2e-4, f"{p}: {err:.2e} of its range"
