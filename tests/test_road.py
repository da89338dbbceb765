"""ISO 8608 road model: PSDs, variances and realisations against closed forms."""
from __future__ import annotations

import math

import numpy as np
import pytest

from analog.stochastic import filter_variance
from isd.road import ISO_CLASSES, Road, class_bounds


def test_class_means_and_bounds():
    assert ISO_CLASSES["A"] == 16e-6 and ISO_CLASSES["C"] == 256e-6 and ISO_CLASSES["H"] == 16e-6 * 4 ** 7
    assert class_bounds("c") == (128e-6, 256e-6, 512e-6)
    with pytest.raises(ValueError, match="one of A, B"):
        class_bounds("Z")


def test_standard_form_reproduces_iso_psd_above_cutoff():
    road = Road.iso("C", 36.0)
    a, b = road.coefficients
    assert a == pytest.approx(2 * math.pi * 0.011 * 10) and b == pytest.approx(2 * math.pi * 0.1 * math.sqrt(256e-6 * 10))
    f = np.logspace(0, 1.5, 20)  # well above f_c = 0.11 Hz
    ratio = road.model_psd(f) / road.iso_psd(f)
    assert np.all(np.abs(ratio - 1) < (0.11 / f) ** 2 * 1.0001)
    check = road.band_check()
    assert check["cutoff_hz"] == pytest.approx(0.11)
    assert check["psd_ratio_at_f2"] == pytest.approx(1.0, abs=2e-5)


def test_variance_closed_form_lyapunov_and_integral():
    for form in ("standard", "paper"):
        for wn in ("one-sided-unit", "two-sided-unit"):
            road = Road.iso("D", 72.0, form=form, white_noise=wn)
            a, b = road.coefficients
            exact = b * b * road.psd_w / (4 * a)
            # the closed form is the implementation's own expression (same operations):
            # this pins the formula, the tolerance is only a margin
            assert road.displacement_variance() == pytest.approx(exact, rel=1e-14)
            assert filter_variance(road.displacement_filter()) == pytest.approx(exact, rel=1e-10)
            # ∫0^∞ b² S/(ω² + a²) df = b² S/(4a)
            f = np.linspace(0, 2e3, 2_000_001)
            integral = np.trapezoid(road.model_psd(f), f)
            tail = b * b * road.psd_w / (4 * math.pi ** 2 * 2e3)
            assert integral + tail == pytest.approx(exact, rel=1e-6)


def test_realisation_statistics_within_error():
    road = Road.iso("C", 36.0)
    t, z = road.realisation(4000.0, 0.05, np.random.default_rng(11))
    assert t[1] - t[0] == pytest.approx(0.05) and len(z) == 80001
    var = road.displacement_variance()
    # correlation time 1/a ≈ 1.45 s: about 1400 independent pieces → σ(var)/var ≈ 4 %
    assert abs(z.var() / var - 1) < 0.15
    again = road.realisation(4000.0, 0.05, np.random.default_rng(11))[1]
    np.testing.assert_array_equal(z, again)


def test_bad_road_inputs_name_the_field():
    with pytest.raises(ValueError, match="speed must be > 0 m/s"):
        Road(speed=0)
    with pytest.raises(ValueError, match="white_noise must be one of"):
        Road(white_noise="pink")
    with pytest.raises(ValueError, match="form must be"):
        Road(form="x")
