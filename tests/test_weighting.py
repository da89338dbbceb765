"""ISO 2631-1 weightings: tabulated factors, transfer function ≡ state space, minimality."""
from decimal import Decimal

import numpy as np
import pytest
import scipy.linalg as sla
from rounding import EPS, lu_solve_bound, rational_rel_bound

from isd.ride.weighting import PARAMETERS, weighting

# ISO 2631-1:1997 Table 3 (principal weightings) and Table 4 (additional weightings): weighting
# factors × 1000 at the nominal one-third-octave centre frequencies, as printed
# (strings keep the printed precision; the tolerance is half a unit of the last digit).
NOMINAL = [0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8, 1, 1.25, 1.6, 2, 2.5,
           3.15, 4, 5, 6.3, 8, 10, 12.5, 16, 20, 25, 31.5, 40, 50, 63, 80, 100, 125, 160,
           200, 250, 315, 400]
TABLE3_WK = ("31.2 48.6 79.0 121 182 263 352 418 459 477 482 484 494 531 631 804 967 1039 1054 "
             "1036 988 902 768 636 513 405 314 246 186 132 88.7 54.0 28.5 15.2 7.90 3.98 1.95")
TABLE3_WD = ("62.4 97.3 158 243 365 530 713 853 944 992 1011 1008 968 890 776 642 512 409 323 "
             "253 212 161 125 100 80.0 63.2 49.4 38.8 29.5 21.1 14.1 8.63 4.55 2.43 1.26 0.64 0.31")
# Table 4, Wc, 0.5 Hz to 80 Hz
TABLE4_WC = ("843 929 972 991 1000 1007 1012 1017 1022 1024 1013 974 891 776 647 512 409 325 "
             "256 199 156 118 84.4")

# Entries of the printed tables that the Annex A formulas do not reproduce to the printed
# rounding (every other entry of Tables 3 and 4 does, to half a unit of its last digit):
# Wk at 1.25 Hz and 16 Hz evaluate to 484.55 and 768.70, printed 484 and 768: the formula
# rounded as the standard rounds (to the printed digits) is exactly one unit above the print.
ONE_UNIT_BELOW = {("wk", 1.25), ("wk", 16)}
# Wd at 10 Hz is printed 212, but above f4 = 2 Hz Wd is a velocity weighting: f·|Wd(f)| is
# ≈ ω4·(1 + (f4/f)²·(1 − 1/(2·Q4²))/2) · |band limit|, which *decreases* with f (Q4 = 0.63, the
# band-limit's low-pass falls too), so 10·Wd(10) lies between 12.5·Wd(12.5) and 8·Wd(8) —
# the printed neighbours 161 and 253, each ± half a unit.  The formula's 201.7 does; 212 does not.
MISPRINT = {("wd", 10): ((8, "253"), (12.5, "161"))}


def _half_unit(printed: str) -> float:
    return 0.5 * 10.0 ** Decimal(printed).as_tuple().exponent


def _cases():
    for name, text, freqs in (("wk", TABLE3_WK, NOMINAL), ("wd", TABLE3_WD, NOMINAL),
                              ("wc", TABLE4_WC, NOMINAL[7:30])):
        values = text.split()
        assert len(values) == len(freqs)
        for f, v in zip(freqs, values):
            yield name, f, v


@pytest.mark.parametrize("name,freq,printed", list(_cases()))
def test_tabulated_weighting_factors(name, freq, printed):
    got = 1000 * weighting(name).magnitude(np.array([freq]))[0]
    value, half_unit = float(printed), _half_unit(printed)
    if (name, freq) in MISPRINT:
        assert abs(got - value) > 10 * half_unit  # the printed value is not the curve's
        lo_hi = [f * (float(v) + sign * _half_unit(v)) for f, v in MISPRINT[(name, freq)]
                 for sign in (-1, 1)]
        assert min(lo_hi) <= freq * got <= max(lo_hi)
        assert not min(lo_hi) <= freq * value <= max(lo_hi)
    elif (name, freq) in ONE_UNIT_BELOW:
        # rounded to the printed digits, the formula's value is the printed one plus one unit
        assert value + half_unit <= got < value + 3 * half_unit
    else:
        assert abs(got - value) <= half_unit


def test_exact_band_frequencies_do_not_reproduce_the_table():
    # the table is evaluated at the nominal frequencies, not at 10^(x/10)
    exact = 10.0 ** (np.arange(-10, 27) / 10.0)
    vals = np.array([float(v) for v in TABLE3_WK.split()])
    got = 1000 * weighting("wk").magnitude(exact)
    assert np.sum(np.abs(got - vals) > 0.01 * vals) > 5


@pytest.mark.parametrize("name", sorted(PARAMETERS))
@pytest.mark.parametrize("part", ["total", "band", "weighting"])
def test_state_space_matches_transfer_function(name, part):
    w = weighting(name, part)
    A, B, C, D = w.state_space()
    assert A.shape == (w.order, w.order) and w.order == len(w.denominator) - 1
    f = np.logspace(-3, 3.5, 400)
    s = 2j * np.pi * f
    M = s[:, None, None] * np.eye(w.order) - A
    X = np.array([np.linalg.solve(Mk, B)[:, 0] for Mk in M])
    H_ss = X @ C[0] + D[0, 0]
    H_tf = np.polyval(w.numerator, s) / np.polyval(w.denominator, s)
    # where |H| is tiny (down to 2e-16 for Wf) the floor is the paths' own rounding
    # (Horner's for the expanded polynomials, Skeel's for (sI − A)⁻¹B, each section's
    # quadratics), not a fixed atol that would exceed |H| itself
    floor = (rational_rel_bound(w.numerator, w.denominator, s) * np.abs(H_tf)
             + lu_solve_bound(M, X) @ np.abs(C[0]) + EPS * abs(D[0, 0]))
    sections = sum(rational_rel_bound((q.b2, q.b1, q.b0), (1.0, q.omega / q.q, q.omega ** 2), s)
                   for q in w.sections) * np.abs(H_tf)
    assert np.all(np.abs(H_ss - H_tf) <= 1e-9 * np.abs(H_tf) + floor)
    assert np.all(np.abs(w.response(f) - H_tf) <= 1e-9 * np.abs(H_tf) + floor + sections)
    assert np.all(np.abs(w.magnitude(f) - np.abs(H_tf)) <= 1e-9 * np.abs(H_tf) + floor + sections)
    # state-space poles are the roots of the denominator
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A)),
                               np.sort_complex(np.roots(w.denominator)), rtol=1e-8)


@pytest.mark.parametrize("name", sorted(PARAMETERS))
def test_realisation_is_minimal(name):
    A, B, C, _ = weighting(name).state_space()
    # minimal ⇔ controllability and observability Gramians positive definite (A is stable)
    Wc = sla.solve_continuous_lyapunov(A, -B @ B.T)
    Wo = sla.solve_continuous_lyapunov(A.T, -C.T @ C)
    hsv = np.sqrt(np.abs(np.linalg.eigvals(Wc @ Wo)))
    assert hsv.min() > 1e-9 * hsv.max()
    # and no root of the numerator cancels a pole
    w = weighting(name)
    zeros, poles = np.roots(w.numerator), np.roots(w.denominator)
    if len(zeros):
        gap = np.abs(zeros[:, None] - poles[None, :]).min()
        assert gap > 1e-3 * np.abs(poles).min()


def test_parts_compose_and_band_limiting_is_butterworth():
    f = np.logspace(-2, 3, 200)
    total = weighting("wk").response(f)
    # the same sections' values multiplied in another grouping: ≤ 2·eps per complex product
    k = len(weighting("wk").sections)
    np.testing.assert_allclose(total, weighting("wk", "band").response(f)
                               * weighting("wk", "weighting").response(f), rtol=4 * (k + 1) * EPS)
    s = 2j * np.pi * f
    w1, w2 = 2 * np.pi * 0.4, 2 * np.pi * 100.0
    hh = s ** 2 / (s ** 2 + np.sqrt(2) * w1 * s + w1 ** 2)
    hl = w2 ** 2 / (s ** 2 + np.sqrt(2) * w2 * s + w2 ** 2)

    def quadratics(s):  # both sides evaluate these two biquadratics, each to this bound
        return (rational_rel_bound((1.0, 0.0, 0.0), (1.0, np.sqrt(2) * w1, w1 ** 2), s)
                + rational_rel_bound((w2 ** 2,), (1.0, np.sqrt(2) * w2, w2 ** 2), s))
    np.testing.assert_allclose(weighting("wd", "band").response(f), hh * hl,
                               rtol=np.max(2 * quadratics(s)) + 16 * EPS)
    # Butterworth: |H| = 1/√2 at the corner frequencies
    assert weighting("wk", "band").magnitude(np.array([0.4]))[0] == pytest.approx(
        np.sqrt(0.5) * abs(w2 ** 2 / (-(w1 ** 2) + np.sqrt(2) * w2 * 1j * w1 + w2 ** 2)),
        rel=2 * quadratics(1j * w1) + 16 * EPS)


def test_wk_weighting_without_band_limit_asymptotes():
    # K·Ht·Hs: DC gain (f5/f6)² (upward step below f5), velocity-proportional (∝ 1/f) far above f4
    w = weighting("wk", "weighting")
    p = PARAMETERS["wk"]
    assert w.magnitude(np.array([1e-6]))[0] == pytest.approx((p.f5 / p.f6) ** 2, rel=1e-9)
    hi = w.magnitude(np.array([1e4, 2e4]))
    assert hi[0] / hi[1] == pytest.approx(2.0, rel=1e-3)
    assert hi[0] == pytest.approx(p.f4 ** 2 / (p.f3 * 1e4), rel=1e-3)


def test_strictly_proper_and_si_units():
    # the total weighting has no feed-through: a_w follows a only through the filter states
    for name in PARAMETERS:
        _, _, _, D = weighting(name).state_space()
        assert D[0, 0] == 0.0


def test_names_case_insensitive_and_errors():
    assert weighting("WK").name == "wk"
    with pytest.raises(ValueError, match="known: wk, wd"):
        weighting("wz")
    with pytest.raises(ValueError, match="known: total, band, weighting"):
        weighting("wk", "all")
