"""TRNOISE's 1/f and random-telegraph (RTS) terms against closed forms and ngspice 39 live.

Oracles and their tolerances:

* 1/f: the sequence is a circular convolution of ``N`` white Gaussians (RMS ``namp``) with
  Kasdin's coefficients, so its DFT bins ``X_m = H_N(m)·W_m`` (``0 < m < N/2``) are
  independent complex Gaussians and each periodogram value ``P_m = 2·nt·|X_m|²/N`` is its
  mean times an Exp(1) variable.  The closed form of the mean is Kasdin's
  ``S(f) = 2·namp²·nt·(2 sin(π f nt))^(−α)``, up to the truncation of the filter at ``N``
  terms, whose relative effect on ``|H_N|²`` is at most ``b = 2·(2πm)^(α/2−1)/Γ(α/2)``.
  Over ``M`` bins, the mean of ``P_m/S`` is 1 within ``4/√M + b``; the least-squares slope
  of ``log P_m`` on ``log(2 sin(π f nt))`` is ``−α`` within four of its standard errors
  (``log Exp(1)`` has variance π²/6) plus ``b·(1 − α/2)``.
* RTS: dwell times are exponential, so the mean of ``K`` of them is its mean within
  ``4/√K`` relative, and the share longer than the mean is ``e^(−1)`` within four binomial
  standard errors.
* ngspice 39 seeds its generators from the process id: no two runs repeat, except the RTS
  times under ``.options seed=N``.  Its statistics are compared with ours run by run:
  the difference of the means over ``R`` runs each within ``5.04`` of Welch's standard
  errors (Student's t at two-sided 10⁻³ for 8 degrees of freedom), and the RTS dwell means
  within four of their standard errors from the counts.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

import circuits.elements as el
from analog.ngspice import run
from analog.transient import tran
from analog.trnoise import fft_length, noise_paths, one_over_f, trnoise_path
from circuits import NetlistError, parse_string
from circuits.writer import to_net, to_ngspice

NT = 1e-6


def _band(x: np.ndarray, nt: float, alpha: float, namp: float):
    """``(P/S, log(2 sin(π f nt)), log P)`` over ``1/64 ≤ f·nt ≤ 1/4`` of the one-sided
    periodogram of ``x`` against Kasdin's closed form ``S``, and the first bin's index."""
    n = len(x)
    m = np.arange(n // 64, n // 4 + 1)
    p = 2 * nt * np.abs(np.fft.rfft(x)[m]) ** 2 / n
    s = np.log(2 * np.sin(np.pi * m / n))
    return p / (2 * namp ** 2 * nt * np.exp(-alpha * s)), s, np.log(p), m[0]


@pytest.mark.parametrize("alpha", [0.5, 1.0])
def test_one_over_f_psd_level_and_slope(alpha):
    namp = 2e-3
    w = el.TrNoise(0.0, NT, alpha, namp)
    tstop = (2 ** 18 - 10) * NT
    assert fft_length(w, tstop) == 2 ** 18
    x = one_over_f(w, tstop, np.random.default_rng(11))
    ratio, s, logp, m0 = _band(x, NT, alpha, namp)
    big_m = len(ratio)
    b = 2 * (2 * math.pi * m0) ** (alpha / 2 - 1) / math.gamma(alpha / 2)
    assert abs(ratio.mean() - 1) <= 4 / math.sqrt(big_m) + b, (ratio.mean(), big_m, b)
    slope = np.polyfit(s, logp, 1)[0]
    se = math.sqrt(math.pi ** 2 / 6 / np.sum((s - s.mean()) ** 2))
    assert abs(slope + alpha) <= 4 * se + b * (1 - alpha / 2), (slope, se, b)


def test_one_over_f_term_starts_at_zero():
    """ngspice subtracts the first 1/f value: with no white term the source is 0 at t = 0
    and not after."""
    path = trnoise_path(el.TrNoise(0.0, NT, 1.0, 1e-3), NT, 1e-3, np.random.default_rng(3))
    assert path(0.0) == 0.0 and np.all(path.values[1:] != 0.0)


def _dwells(switches: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Completed dwells at level 0 (from 0 or an emission to a capture) and at ``rtsam``
    (capture to emission), from alternating switch times that start with a capture."""
    edges = np.concatenate([[0.0], switches])
    d = np.diff(edges)
    return d[0::2], d[1::2]


def _check_dwells(low: np.ndarray, high: np.ndarray, capt: float, emt: float):
    for d, tau in ((low, capt), (high, emt)):
        k = len(d)
        assert abs(d.mean() / tau - 1) <= 4 / math.sqrt(k), (d.mean(), tau, k)
        share, p = np.mean(d > tau), math.exp(-1)
        assert abs(share - p) <= 4 * math.sqrt(p * (1 - p) / k), (share, k)


def test_rts_dwell_times_and_levels():
    w = el.TrNoise(0.0, 0.0, 0.0, 0.0, 5e-3, 20e-6, 50e-6)
    path = trnoise_path(w, 1e-6, 0.5, np.random.default_rng(5))
    s = path.switches
    assert s[-2] <= 0.5 < s[-1]
    low, high = _dwells(s[:-1])
    assert len(low) > 5000
    _check_dwells(low, high, 20e-6, 50e-6)
    mid = (np.concatenate([[0.0], s[:-1]]) + s) / 2  # inside every dwell
    levels = path(mid)
    assert np.all(levels[0::2] == 0.0) and np.all(levels[1::2] == 5e-3)
    # ngspice's sides: at a capture already rtsam, at an emission still rtsam
    assert np.all(path(s[0:-1:2]) == 5e-3) and np.all(path(s[1:-1:2]) == 5e-3)


@pytest.mark.parametrize("extra", ["", "D1 1 0 dd\n.model dd d is=1e-30\n"])
def test_transient_breaks_at_the_rts_switches(extra):
    """Linear (exact) and ngspice-style (a diode makes the circuit nonlinear) transients
    both take the RTS jumps at the switch times, levels 0 and rtsam on either side."""
    deck = ("* rts\nV1 1 0 TRNOISE(0 0 0 0 5m 20u 50u)\nR1 1 0 1k\n" + extra
            + ".options seed=9\n.tran 1u 1m\n.end\n")
    net = parse_string(deck)
    every = noise_paths([net.element("V1")], 1e-6, 1e-3, np.random.default_rng(9))[0].switches
    s = every[(every > 2e-6) & (every < 1e-3 - 2e-6)]
    assert len(s) > 10
    gap = 1e-9
    t = np.sort(np.concatenate([s - gap, s, s + gap]))
    v = tran(net, probes=["v(1)"], times=t)["v(1)"].reshape(-1, 3)
    captures = np.isin(s, every[0::2])
    before = np.where(captures, 0.0, 5e-3)
    after = np.where(captures, 5e-3, 0.0)
    np.testing.assert_allclose(v[:, 0], before, atol=1e-12)
    np.testing.assert_allclose(v[:, 1], 5e-3, atol=1e-12)
    np.testing.assert_allclose(v[:, 2], after, atol=1e-12)


def test_writer_keeps_every_field():
    deck = ("* w\nV1 1 0 DC 0 TRNOISE(1m 1u 1 100u 15m 22u 50u)\nV2 2 0 TRNOISE(0 0 0 0 5m 18u 30u)\n"
            "V3 3 0 TRNOISE(1m 1u 0.5 2m)\nV4 4 0 TRNOISE(1m 1u)\nR1 1 2 1\nR2 2 3 1\nR3 3 4 1\n"
            "R4 4 0 1\n.tran 1u 1m\n.end\n")
    net = parse_string(deck)
    for text in (to_net(net), to_ngspice(net)):
        again = parse_string(text)
        for name in ("V1", "V2", "V3", "V4"):
            assert again.element(name).waveform == net.element(name).waveform, name
    assert net.element("V1").waveform == el.TrNoise(1e-3, 1e-6, 1.0, 1e-4, 15e-3, 22e-6, 50e-6)
    assert "TRNOISE(1m 1u 0 0)" in to_net(net)  # white noise keeps its 1/f fields spelled out


REFUSED = [
    ("TRNOISE(1 «-1u)", r"sample interval nt must be > 0 s"),
    ("TRNOISE(0 «0 1 1)", r"sample interval nt must be > 0 s"),
    ("TRNOISE(0 1u 1 «-1)", r"namp must be >= 0"),
    ("TRNOISE(0 1u «2 1)", r"nalpha must be in \(0, 2\)"),
    ("TRNOISE(0 1u «-0.5 1)", r"nalpha must be in \(0, 2\)"),
    ("TRNOISE(0 0 0 0 «-1m 1u 1u)", r"rtsam must be >= 0"),
    ("TRNOISE(0 0 0 0 1m «-1u 1u)", r"capture time rtscapt must be > 0 s"),
    ("TRNOISE(0 0 0 0 1m 1u «0)", r"emission time rtsemt must be > 0 s"),
    ("TRNOISE(0.05 8p «0 1.0 0.001)", r"nalpha must be in \(0, 2\) when namp is given"),
    ("«TRNOISE(0.05 8p 0 0 0.001)", r"capture time rtscapt must be > 0 s"),
    ("«TRNOISE(0 1u 0 0 1m 1u 1u 5)", r"TRNOISE takes 2 to 7 values"),
]


@pytest.mark.parametrize("card, pattern", REFUSED, ids=[c for c, _ in REFUSED])
def test_refused_values_are_located(card, pattern):
    text = "* t\nV1 a 0 " + card + "\nR1 a 0 1\n.end\n"
    col = text.split("\n")[1].index("«") + 1
    with pytest.raises(NetlistError) as info:
        parse_string(text.replace("«", ""))
    d = info.value.diagnostics[0]
    assert re.search(pattern, d.message), d.message
    assert (d.loc.line, d.loc.col) == (2, col), d.format()


# ---------------------------------------------------------------- ngspice 39 live

def _samples(t: np.ndarray, v: np.ndarray, tk: np.ndarray) -> np.ndarray:
    """Values at the sample times: ngspice breaks at each, and is linear between them."""
    return np.interp(tk, t, v)


def _welch_agree(a: list[float], b: list[float], t_crit: float = 5.04):
    a, b = np.asarray(a), np.asarray(b)
    se = math.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
    assert abs(a.mean() - b.mean()) <= t_crit * se, (a.mean(), b.mean(), se)


PROBES = ["v(1)", "v(2)", "v(3)"]


@pytest.mark.ngspice
def test_one_over_f_statistics_agree_with_ngspice(ngspice):
    """Level and slope of the 1/f band, for nalpha 1.0 and 1.7 and white + 1/f: ngspice's (5 runs, each
    seeded from its process id) and ours (5 seeds) agree within their run-to-run spread.
    At 1.7 both fall well below Kasdin's power law (the filter truncated to N terms in a
    circular convolution): that ours does too shows the same construction."""
    n_fft = 2 ** 14
    tstop = (n_fft - 10) * NT
    deck = (f"* 1/f\nV1 1 0 DC 0 TRNOISE(0 1u 1.0 1)\nV2 2 0 DC 0 TRNOISE(0 1u 1.7 1)\n"
            f"V3 3 0 DC 0 TRNOISE(1 1u 1.0 1)\nR1 1 0 1\nR2 2 0 1\nR3 3 0 1\n"
            f".tran 1u {tstop:.10g}\n.end\n")
    tk = NT * np.arange(round(tstop / NT) + 1)
    stats = {"ng": [], "us": []}
    for r in range(5):
        ng = run(deck, executable=ngspice).plot("tran")
        t = np.real(ng["time"])
        stats["ng"].append([_samples(t, np.real(ng[p]), tk) for p in PROBES])
        ours = tran(parse_string(deck), probes=PROBES, times=tk, rng=np.random.default_rng(100 + r))
        stats["us"].append([ours[p] for p in PROBES])
    for i, alpha in enumerate((1.0, 1.7, 1.0)):
        level, slope = {}, {}
        for who, runs in stats.items():
            bands = [_band(x[i], NT, alpha, 1.0) for x in runs]
            if i == 2:  # white samples of RMS 1 add 2·nt: P/S_total = P/S_1f · S_1f/S_total
                bands = [(b[0] / (1 + np.exp(alpha * b[1])),) + b[1:] for b in bands]
            level[who] = [np.mean(b[0]) for b in bands]
            slope[who] = [np.polyfit(b[1], b[2], 1)[0] for b in bands]
        _welch_agree(level["ng"], level["us"])
        _welch_agree(slope["ng"], slope["us"])
        if alpha == 1.7:
            assert max(level["ng"] + level["us"]) < 0.8


def _rts_switches(t: np.ndarray, v: np.ndarray, amp: float) -> np.ndarray:
    """Switch times from ngspice's points: a capture is the first point at ``amp`` after
    one at 0, an emission the last point at ``amp`` before one at 0."""
    up = np.abs(v - amp) < 1e-6 * amp
    k = np.flatnonzero(np.diff(up.astype(int)))
    return np.where(up[k + 1], t[k + 1], t[k])


@pytest.mark.ngspice
def test_rts_dwell_times_agree_with_ngspice(ngspice):
    deck = ("* rts\nV3 3 0 DC 0 TRNOISE(0 0 0 0 1 20u 50u)\nR3 3 0 1\n.tran 1u 100m\n.end\n")
    ng = run(deck, executable=ngspice).plot("tran")
    s_ng = _rts_switches(np.real(ng["time"]), np.real(ng["v(3)"]), 1.0)
    w = parse_string(deck).element("V3").waveform
    s_us = trnoise_path(w, 1e-6, 0.1, np.random.default_rng(21)).switches
    s_us = s_us[s_us <= 0.1]
    means = {}
    for who, s in (("ng", s_ng), ("us", s_us)):
        s = s[: len(s) // 2 * 2]
        low, high = _dwells(s)
        _check_dwells(low, high, 20e-6, 50e-6)
        means[who] = [(d.mean(), len(d)) for d in (low, high)]
    for (m_ng, k_ng), (m_us, k_us), tau in zip(means["ng"], means["us"], (20e-6, 50e-6)):
        assert abs(m_ng - m_us) <= 4 * tau * math.sqrt(1 / k_ng + 1 / k_us), (m_ng, m_us)


@pytest.mark.ngspice
def test_ngspice_repeats_only_its_rts_under_a_seed(ngspice):
    """ngspice 39 reseeds its uniform generator from ``.options seed=``, which the RTS
    times come from, but its Gaussian pool was filled from the process id: the white term
    differs from run to run even so."""
    deck = ("* seed\nV1 1 0 DC 0 TRNOISE(1 1u 0 0)\nV3 3 0 DC 0 TRNOISE(0 0 0 0 1 20u 50u)\n"
            "R1 1 0 1\nR3 3 0 1\n.options seed=7\n.tran 1u 2m\n.end\n")
    runs = [run(deck, executable=ngspice).plot("tran") for _ in range(2)]
    s = [_rts_switches(np.real(r["time"]), np.real(r["v(3)"]), 1.0) for r in runs]
    assert len(s[0]) > 20 and np.array_equal(s[0], s[1])
    tk = NT * np.arange(1, 2000)
    white = [_samples(np.real(r["time"]), np.real(r["v(1)"]), tk) for r in runs]
    assert not np.allclose(white[0], white[1])


@pytest.mark.ngspice
def test_dc_without_its_value_before_a_waveform_agrees_with_ngspice(ngspice):
    """``DC trnoise(...)`` (ngspice's rts-1.cir) and ``DC sin(...)``: the DC value is 0 and
    the waveform follows, in ngspice 39's transient as in ours."""
    deck = "* dc\nV1 1 0 DC sin(0.5 1 1k)\nR1 1 0 1\n.tran 10u 2m\n.end\n"
    ng = run(deck, executable=ngspice).plot("tran")
    t = np.real(ng["time"])
    ours = tran(parse_string(deck), probes=["v(1)"], times=t)
    np.testing.assert_allclose(ours["v(1)"], np.real(ng["v(1)"]), atol=1e-9)
    assert parse_string(deck).element("V1").dc == 0.0


@pytest.mark.ngspice
def test_dc_value_adds_to_trnoise_as_in_ngspice(ngspice):
    """ngspice 39 adds a TRNOISE source's DC value to its noise (``vsrcload.c``); the
    RTS levels show it exactly: DC and DC + rtsam."""
    deck = "* dc\nV1 1 0 DC 1 TRNOISE(0 0 0 0 1m 20u 50u)\nR1 1 0 1\n.tran 1u 1m\n.end\n"
    ng = np.real(run(deck, executable=ngspice).plot("tran")["v(1)"])
    ours = tran(parse_string(deck), probes=["v(1)"])["v(1)"]
    for v in (ng, ours):
        assert set(np.round(v, 12)) == {1.0, 1.001}
