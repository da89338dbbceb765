"""Exact positive-real tests: closed forms, known cases, and dense-sampling oracles."""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rounding import EPS, rational_rel_bound

from isd.synthesis.positive_real import certify, formula11

STUDY = ((1.28e7, 4.86e9, 4.66e8), (2.03e4, 7.15e6, 7.35e5))


def re_on_grid(num, den, w):
    s = 1j * w
    return (np.polyval(num, s) / np.polyval(den, s)).real


def min_p_over_x(num, den):
    """min over ω > 0 of Re[n(jω)·conj(d(jω))]/ω² by dense log sampling and golden-section
    refinement in mpmath (40 digits)."""
    import mpmath

    with mpmath.workdps(40):
        def f(lw):
            w = mpmath.mpf(10) ** lw
            s = mpmath.mpc(0, w)
            return mpmath.re(mpmath.polyval(list(num), s) * mpmath.conj(mpmath.polyval(list(den), s))) / w ** 2
        grid = [mpmath.mpf(k) / 200 for k in range(-2000, 2001)]  # ω = 1e-10 … 1e10
        k = min(range(len(grid)), key=lambda i: f(grid[i]))
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
        g = (mpmath.sqrt(5) - 1) / 2
        for _ in range(150):
            a, b = hi - g * (hi - lo), lo + g * (hi - lo)
            lo, hi = (lo, b) if f(a) < f(b) else (a, hi)
        return float(f((lo + hi) / 2))


@pytest.mark.slow
def test_formula11_margin_oracle_on_random_biquadratics():
    rng = np.random.default_rng(11)
    for _ in range(5):
        num, den = tuple(10 ** rng.uniform(-2, 2, 3)), tuple(10 ** rng.uniform(-2, 2, 3))
        _, margin, _ = formula11(num, den)
        # the minimum is interior when a2b2·a0b0 > 0; P(x)/x there is a smooth minimum,
        # so the sampled-and-refined value has ~20 digits; the float margin has cancellation
        # bounded by |a1b1| + a2b0 + a0b2 times a few eps
        scale = num[1] * den[1] + num[0] * den[2] + num[2] * den[0]
        assert abs(margin - min_p_over_x(num, den)) <= 8 * EPS * scale


def test_study_is_pr_and_regular():
    c = certify(*STUDY)
    (a2, a1, a0), (b2, b1, b0) = STUDY
    assert c.positive_real and c.formula11
    # independent oracle: Re[n(jω)·conj(d(jω))] = P(ω²) = a2b2x² + (a1b1 − a2b0 − a0b2)x + a0b0,
    # and Formula 11's margin is min over x > 0 of P(x)/x; found here by sampling and
    # refining that minimum at 40 digits, without the closed form
    assert c.formula11_margin == pytest.approx(min_p_over_x(*STUDY), rel=1e-9)
    assert c.regular_admittance and c.regular
    # minimum of Re T at ω = ∞ equals A2/B2 (independent closed form): one division each
    assert c.min_real_part == pytest.approx(a2 / b2, rel=2 * EPS) and c.omega_at_min == math.inf
    # sampled in floats, Re T stays above it but for the rounding of Horner's rule
    w = np.logspace(-3, 5, 4001)
    T = np.polyval(STUDY[0], 1j * w) / np.polyval(STUDY[1], 1j * w)
    assert np.all(re_on_grid(*STUDY, w) >= a2 / b2 - rational_rel_bound(*STUDY, 1j * w) * np.abs(T))


@pytest.mark.parametrize("num, den, violated", [
    ((1, 0, 1), (1, 1), "Re T(jω) ≥ 0"),              # (s²+1)/(s+1): Re < 0 for ω > 1
    ((1,), (1, -1), "poles in closed left half-plane"),  # pole at s = +1
    ((1, 1), (1, 0, 1), "jω-axis residues positive"),    # residue (1+j)/2j at s = j
    ((1, 2, 3), (1, 0, 0), "jω-axis poles simple"),      # double pole at 0
    ((1, 0, 0), (1,), "degree"),                          # s²
    ((-1,), (1,), "Re T(jω) ≥ 0"),
    ((1, 0.1, 1), (1, 1, 4), "Re T(jω) ≥ 0"),
    ((1, 0, 2, 0, 1), (1, 1), "degree"),
])
def test_failures_name_condition_and_witness(num, den, violated):
    c = certify(num, den)
    assert not c.positive_real and c.violated == violated
    if violated == "Re T(jω) ≥ 0":
        assert re_on_grid(num, den, np.array([c.witness_omega]))[0] < 0
        assert c.witness_value < 0
    if violated == "poles in closed left half-plane":
        assert c.witness_root.real == pytest.approx(1.0)


def test_lossless_common_factor_and_jw_poles():
    c = certify((1, 0, 3, 0, 1), (1, 0, 2, 0))       # (s⁴+3s²+1)/(s³+2s)
    assert c.positive_real and c.lossless
    assert c.regular and c.regular_admittance and c.regular_impedance  # Re T ≡ 0: min everywhere
    assert c.jw_poles == pytest.approx((0.0, math.sqrt(2), math.inf))
    c = certify((1, 3, 2), (1, 4, 3))                  # (s+1)(s+2)/((s+1)(s+3))
    assert c.reduced_numerator == (1.0, 2.0) and c.reduced_denominator == (1.0, 3.0)
    c = certify((1, 0), (1, 0, 1))                     # s/(s²+1): residue 1/2 at ±j
    assert c.positive_real
    assert not certify((1, 0, 4), (1, 0, 1)).positive_real


def test_float_rounding_is_judged_exactly():
    # b1 — (k1 ∥ c1 ∥ k2) written in floats: the exact equality A1·B1 = A2·B0 of the
    # network is lost by rounding, and the exact test sees Re T < 0 near ω = 4.5e-9
    c = certify([0.20187705240871012, 12.286608338763356, 0.0, 0.0],
                [1.5017108261994752, 0.13443137579264838, 8.181740535132363, 0.0])
    assert not c.positive_real and c.violated == "Re T(jω) ≥ 0"
    assert 0 < c.witness_omega < 1e-6 and c.witness_value < 0


coef = st.floats(min_value=1e-3, max_value=1e3)


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.tuples(coef, coef, coef), st.tuples(coef, coef, coef))
def test_biquadratic_formula11_and_sampling_oracle(num, den):
    c = certify(num, den)
    f11, margin, _ = formula11(num, den)
    assert c.positive_real == f11            # Formula 11 ⇔ the general exact test
    w = np.concatenate([[0.0], np.logspace(-5, 5, 6001)])
    re = re_on_grid(num, den, w)
    scale = max(num) / min(den)
    if re.min() < -1e-9 * scale:
        assert not c.positive_real
    if c.positive_real:  # Re T ≥ 0 exactly: sampled, ≥ −(Horner's rounding of T)
        T = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
        assert np.all(re >= -rational_rel_bound(num, den, 1j * w) * np.abs(T))
        ends = min(num[2] / den[2], num[0] / den[0])
        if c.regular_admittance:
            assert re.min() >= ends * (1 - 1e-9)
        elif re.min() < ends * (1 - 1e-6):
            assert not c.regular_admittance
        if re.min() < ends * (1 - 1e-6):
            assert c.regular_admittance is False


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(-8, 8), min_size=3, max_size=5),
       st.lists(st.integers(-8, 8), min_size=3, max_size=5))
def test_any_rational_against_roots_and_grid(num, den):
    num, den = [x / 4 for x in num], [x / 4 for x in den]
    if all(x == 0 for x in num) or all(x == 0 for x in den):
        return
    c = certify(num, den)
    n, d = np.array(c.reduced_numerator), np.array(c.reduced_denominator)
    poles, zeros = np.roots(d), np.roots(n)
    grid = np.logspace(-4, 4, 4001) * (1 + 1e-7)  # off any integer-born pole
    with np.errstate(all="ignore"):
        re = re_on_grid(n, d, grid)
    if c.positive_real:
        assert np.all(poles.real <= 1e-6 * (1 + abs(poles))) and np.all(zeros.real <= 1e-6 * (1 + abs(zeros)))
        assert re[np.isfinite(re)].min() >= -1e-9 * max(1.0, np.abs(re[np.isfinite(re)]).max())
    elif c.violated == "Re T(jω) ≥ 0":
        assert re_on_grid(n, d, np.array([c.witness_omega]))[0] < 0
    elif c.violated == "poles in closed left half-plane":
        assert c.witness_root.real > 0 and np.min(np.abs(poles - c.witness_root)) < 1e-6 * (1 + abs(c.witness_root))


def test_certificate_to_dict_is_json_ready():
    import json

    d = certify((1, 0, 1), (1, 1)).to_dict()
    text = json.dumps(d)
    assert '"violated": "Re T(jω) ≥ 0"' in json.dumps(d, ensure_ascii=False) and text
    assert certify(*STUDY).to_text().endswith("positive-real, regular")


def test_bad_coefficients():
    with pytest.raises(ValueError, match="numerator"):
        certify([float("nan")], [1])
    with pytest.raises(ValueError, match="denominator"):
        certify([1], [0, 0])


def test_regular_alone_equals_the_certificates_decision():
    """The lean regularity decision against the full certificate's: a regular and a
    non-regular biquadratic, samples of a six-element family, a lossless T, a non-PR T."""
    from isd.search.enumerate import parse_expression
    from isd.search.regularity import coefficients_at
    from isd.synthesis.positive_real import certify
    from isd.synthesis.pr_regular import regular

    cases = [([1, 3, 1], [1, 1, 1]), ([1, 0.1, 1], [1, 10, 1]), ([1, 0, 1], [1, 0]),
             ([1, -1, 1], [1, 1, 1])]
    net = parse_expression("c ∥ (c + ((c + k) ∥ (k + b)))")
    rng = np.random.default_rng(3)
    for _ in range(6):
        values = {n: int(10 ** rng.uniform(0, 6)) for n in ("c1", "c2", "c3", "k1", "k2", "b1")}
        cases.append(coefficients_at(net, values))
    # all elements 1: not regular (the family's witness in the search)
    cases.append(coefficients_at(parse_expression("(c ∥ k) + (b ∥ (c + k))"),
                                 dict.fromkeys(("c1", "c2", "k1", "k2", "b1"), 1)))
    seen = set()
    for num, den in cases:
        cert = certify(num, den)
        want = cert.regular if cert.positive_real else None
        assert regular(num, den) == want, (num, den)
        seen.add(want)
    assert seen == {True, False, None}
