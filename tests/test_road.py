"""ISO 8608 road model: PSDs, variances and realisations against closed forms."""
from __future__ import annotations

import numpy as np
import pytest
from rounding import EPS

from analog.stochastic import filter_variance
from isd.ride.road import ISO_CLASSES, Road, class_bounds

# ISO 8608:1995, Table 1: degree of roughness Gd(n0) [10⁻⁶ m³] at n0 = 0.1 cycle/m, per class:
# lower limit, geometric mean, upper limit ("-" where the standard prints none).  Integers,
# printed exactly: parsing them is the only rounding (half an ulp each).
ISO_8608_TABLE1 = {"A": ("-", "16", "32"), "B": ("32", "64", "128"), "C": ("128", "256", "512"),
                   "D": ("512", "1024", "2048"), "E": ("2048", "4096", "8192"),
                   "F": ("8192", "16384", "32768"), "G": ("32768", "65536", "131072"),
                   "H": ("131072", "262144", "-")}


def test_class_means_and_bounds():
    assert list(ISO_CLASSES) == list(ISO_8608_TABLE1)
    for cls, row in ISO_8608_TABLE1.items():
        got = class_bounds(cls.lower())
        assert ISO_CLASSES[cls] == got[1]
        for value, printed in zip(got, row):
            if printed != "-":   # product (×1e-6) and parse: two roundings
                assert value == pytest.approx(float(printed) * 1e-6, rel=2 * EPS, abs=0), (cls, printed)
    assert Road.iso("C", 36.0).gd == pytest.approx(256e-6, rel=2 * EPS)
    with pytest.raises(ValueError, match="one of A, B"):
        class_bounds("Z")


def _chunk_psd_ratio(z, dt, band, reference, chunks):
    """Welch's one-sided PSD of ``z`` over each of ``chunks`` consecutive pieces, divided by
    ``reference(f)`` and averaged over the frequency band: (mean, standard error) over the
    pieces (independent: each lasts many correlation times)."""
    import scipy.signal as sig

    ratios = []
    for piece in np.array_split(z, chunks):
        f, p = sig.welch(piece, fs=1 / dt, nperseg=1024)
        keep = (f >= band[0]) & (f <= band[1])
        ratios.append(np.mean(p[keep] / reference(f[keep])))
    ratios = np.array(ratios)
    return ratios.mean(), ratios.std(ddof=1) / np.sqrt(chunks)


@pytest.mark.parametrize("white_noise, level", [("one-sided-unit", 1.0), ("two-sided-unit", 2.0)])
def test_realisation_has_the_iso_8608_class_psd_above_cutoff(white_noise, level):
    """A seeded realisation's spectrum (Welch) against ISO 8608's definition for class C,
    Gd(n) = Gd(n0)·(n/n0)^-2 with Gd(n0) = 256e-6 m³ from Table 1 (not the product's constant),
    at speed u (f = n·u, G(f) = Gd(n)/u).  Only the white-noise convention with one-sided
    PSD 1 reproduces the class; the two-sided-unit one doubles it.

    Systematic deviations, bounded: the model's cut-off f_c = n00·u = 0.11 Hz (BRIEF,
    Formula 15) lowers the PSD by ≤ (f_c/f)² = 0.3 % at 2 Hz; sampling at 200 Hz aliases
    ≤ 2·(π²/6)·(4/196)² = 0.14 % at 4 Hz onto the band; Welch's Hann window (second moment
    1/3 bin²) smooths the convex f⁻² spectrum upwards by ≈ ½·(P''/P)·df²/3 = (df/f)² ≤ 0.95 %
    at 2 Hz (df = 200/1024 Hz).  Statistical: 4 standard errors."""
    u, gd_n0, n0 = 10.0, 256e-6, 0.1
    road = Road.iso("C", 3.6 * u, white_noise=white_noise)
    dt, duration = 0.005, 3000.0
    t, z = road.realisation(duration, dt, np.random.default_rng(2608))
    assert t[1] - t[0] == pytest.approx(dt) and len(z) == 600001
    iso = lambda f: gd_n0 * (f / u / n0) ** -2 / u  # noqa: E731
    mean, se = _chunk_psd_ratio(z, dt, (2.0, 4.0), iso, 60)
    assert se / level < 0.02                           # a meaningful test, not a vacuous one
    bias = (0.11 / 2.0) ** 2 + 0.0014 + (200 / 1024 / 2.0) ** 2
    assert abs(mean / level - 1) <= 4 * se / level + bias, (mean, se)
    again = road.realisation(duration, dt, np.random.default_rng(2608))[1]
    np.testing.assert_array_equal(z, again)
    # the model's own PSD function agrees with the same definition above the cut-off, to the
    # cut-off's (f_c/f)² and a few roundings
    f = np.array([2.0, 5.0, 20.0])
    assert np.all(np.abs(road.model_psd(f) / (level * iso(f)) - 1) <= (0.11 / f) ** 2 + 8 * EPS)
    assert road.band_check()["cutoff_hz"] == pytest.approx(0.11, rel=4 * EPS)


def _euler_maruyama_variance(a, b, psd_w, dt, n, rng, batches=40):
    """ż = −a z + b w with E[w(t) w(t')] = (psd_w/2)·δ(t − t') (one-sided PSD psd_w), by
    Euler–Maruyama from z = 0, first tenth dropped: (mean of z², its batch-means standard
    error).  The scheme's stationary variance is b²·psd_w/(2(2a − a²dt)): relative bias a·dt/2."""
    import scipy.signal as sig

    dw = rng.standard_normal(n) * np.sqrt(psd_w / 2 * dt)
    z = sig.lfilter([b], [1.0, -(1 - a * dt)], dw)[n // 10:]
    sq = np.array([piece.mean() for piece in np.array_split(z * z, batches)])
    return sq.mean(), sq.std(ddof=1) / np.sqrt(batches)


def test_variance_against_simulation_lyapunov_and_integral():
    """displacement_variance() against three other computations of the same process: an
    Euler–Maruyama simulation of the SDE written from its coefficients and the declared
    intensity of w (4 standard errors + the scheme's a·dt/2 bias), the Lyapunov solution of
    analog.stochastic (another code path: two solves of a 1×1 system, ≤ 16 roundings),
    and the quadrature of model_psd (trapezoid + the f⁻² tail; its error estimated by
    halving the grid)."""
    rng = np.random.default_rng(38)
    for form in ("standard", "paper"):
        for wn in ("one-sided-unit", "two-sided-unit"):
            road = Road.iso("D", 72.0, form=form, white_noise=wn)
            a, b = road.coefficients
            var = road.displacement_variance()
            dt = 0.01
            mean, se = _euler_maruyama_variance(a, b, road.psd_w, dt, 500_000, rng)
            assert se < 0.05 * mean
            assert abs(mean / var - 1) <= 4 * se / mean + a * dt / 2, (form, wn, mean / var)
            assert filter_variance(road.displacement_filter()) == pytest.approx(var, rel=16 * EPS)

            fmax = 2e3
            # beyond fmax the PSD is c/(ω² + a²) ≤ c/ω²: ∫ = fmax·PSD(fmax) to (a/(2π·fmax))²
            tail = road.model_psd(fmax) * fmax
            tail_err = tail * (a / (2 * np.pi * fmax)) ** 2

            def quad(n):
                f = np.linspace(0, fmax, n)
                return np.trapezoid(road.model_psd(f), f) + tail
            fine, coarse = quad(2_000_001), quad(1_000_001)
            # + the pairwise sum's rounding, log2(n)·eps
            tol = 4 * abs(fine - coarse) + tail_err + 21 * EPS * fine
            assert abs(fine - var) <= tol, (form, wn, fine / var - 1)


def test_bad_road_inputs_name_the_field():
    with pytest.raises(ValueError, match="speed must be > 0 m/s"):
        Road(speed=0)
    with pytest.raises(ValueError, match="white_noise must be one of"):
        Road(white_noise="pink")
    with pytest.raises(ValueError, match="form must be"):
        Road(form="x")
