"""Jiang–Smith regularity of network families, against a closed form and a frequency grid."""
from __future__ import annotations

import numpy as np
import pytest

from isd.search import networks, parse_expression
from isd.search.enumerate import expression
from isd.search.regularity import coefficients_at, family_regularity
from isd.search.symbolic import mcmillan_degree, symbol_names


def real_parts(num, den, omega):
    """Re T(jω) and Re 1/T(jω) on a grid (floating point, independent of the certificate)."""
    s = 1j * omega
    t = np.polyval(np.array(num, dtype=float), s) / np.polyval(np.array(den, dtype=float), s)
    return t.real, (1 / t).real


def interior_dip(values):
    """How far the grid's minimum lies below the smaller end value, relative to the range."""
    lo = min(values[0], values[-1])
    span = max(np.ptp(values), 1e-300)
    return (lo - values.min()) / span


@pytest.mark.slow
def test_first_order_families_are_regular():
    """Closed form: a bilinear T = (a s + b)/(c s + d) has Re T(jω) = (bd + ac ω²)/(d² + c² ω²),
    monotonic in ω², so its minimum is at ω = 0 or ∞: every family of McMillan degree ≤ 1
    is regular on every sample."""
    first = [n for k in range(1, 5) for n in networks(k) if mcmillan_degree(n) <= 1]
    assert len(first) > 10
    for net in first:
        reg = family_regularity(net, samples=8)
        assert reg.regular and reg.witness is None, expression(net)


def test_a_witness_is_non_regular_on_a_frequency_grid():
    """(c ∥ k) + (b ∥ (c + k)) reaches non-regular functions: at the witness values both
    Re T(jω) and Re 1/T(jω) dip below their values at ω → 0 and ω → ∞ on a dense grid."""
    net = parse_expression("(c ∥ k) + (b ∥ (c + k))")
    reg = family_regularity(net)
    assert not reg.regular and set(reg.witness) == set(symbol_names(net))
    num, den = coefficients_at(net, reg.witness)
    omega = np.logspace(-9, 9, 40001)
    re_t, re_z = real_parts(num, den, omega)
    assert interior_dip(re_t) > 1e-6 and interior_dip(re_z) > 1e-6


def test_regular_samples_have_their_minimum_at_the_ends():
    """A family found regular: at its first samples the grid minimum of Re T(jω) or of
    Re 1/T(jω) sits at an end (to the grid's resolution)."""
    net = parse_expression("c ∥ (k + (c ∥ (c + b)))")  # the study's Fig. 3 network
    assert family_regularity(net).regular
    rng = np.random.default_rng(3)
    omega = np.logspace(-9, 9, 40001)
    for _ in range(6):
        values = {n: int(round(10 ** rng.uniform(0, 6))) for n in symbol_names(net)}
        re_t, re_z = real_parts(*coefficients_at(net, values), omega)
        assert min(interior_dip(re_t), interior_dip(re_z)) <= 1e-9


def test_integer_coefficients_are_exact():
    """By hand: c ∥ (k + b) has T = c + k b s/(b s² + k) = (c b s² + k b s + c k)/(b s² + k);
    at c = 2, k = 3, b = 5 that is (10 s² + 15 s + 6)/(5 s² + 3), in integers."""
    num, den = coefficients_at(parse_expression("c ∥ (k + b)"), {"c1": 2, "k1": 3, "b1": 5})
    assert all(isinstance(c, int) for c in num + den)
    s = np.array([0.3 + 1j, 2.0, 0.1 - 0.7j])  # equal as functions (up to a common factor)
    np.testing.assert_allclose(np.polyval(num, s) / np.polyval(den, s),
                               (10 * s ** 2 + 15 * s + 6) / (5 * s ** 2 + 3), rtol=1e-14)


@pytest.mark.parametrize("scale", [1, 10 ** 400])
def test_certify_takes_integers_of_any_size(scale):
    from isd.synthesis.positive_real import certify

    net = parse_expression("(c ∥ k) + (b ∥ (c + k))")
    num, den = coefficients_at(net, family_regularity(net).witness)
    cert = certify([scale * c for c in num], [scale * c for c in den])
    assert cert.positive_real and cert.regular is False


@pytest.mark.parametrize("expr", ["c + (k ∥ b)", "c ∥ (k + b)", "k ∥ (c + b)", "k + (k ∥ b)",
                                  "b ∥ (k + b) ∥ (k + b)"])
def test_passive_networks_are_certified_from_their_stored_values(expr):
    """A network of positive elements is passive, so its T(s) is positive real: the exact
    certificate from float values taken as rationals says so, also where an equality of
    the family (A1·B1 = (√(A2B0) − √(A0B2))² for c + (k ∥ b)) or a lossless T(s) (poles
    and zeros on the jω axis) would be lost to float coefficients; and the subcircuit's
    own T(s) (MNA) matches."""
    from circuits import parse_string
    from isd.search.enumerate import subckt
    from isd.search.exact_mna import exact_admittance
    from isd.search.regularity import exact_certificate

    net = parse_expression(expr)
    rng = np.random.default_rng(11)
    values = {n: float(10 ** rng.uniform(0, 6)) * (1 + 1e-9 * np.pi) for n in symbol_names(net)}
    tf = exact_admittance(parse_string("T\n" + subckt(net, values=values) + "Xt p 0 TNET\n.end\n"))
    cert, mismatch = exact_certificate(net, values, tf)
    assert cert.positive_real and mismatch is None, (cert.violated, mismatch)
    if cert.formula11 is not None:
        assert cert.formula11


@pytest.mark.parametrize("expr, values", [
    # search optima whose float T(s) (poles and zeros as eigenvalues) was 2e-9 off
    ("c + k + (k ∥ (b + (c ∥ k)))",
     {"c1": 2105.5706993211193, "k1": 926172.4944329258, "k2": 100.0, "b1": 159.38443757018538,
      "c2": 1.0000000000000067, "k3": 160249.47609479987}),
    ("c + b + ((c + k) ∥ (k + b))",
     {"c1": 2106.5086797460704, "b1": 170.84670594359997, "c2": 1.0000000000000004,
      "k1": 1000000.0, "k2": 135288.29244341262, "b2": 1999.9999999999882}),
])
def test_the_subcircuit_check_is_exact_and_sees_a_changed_value(expr, values):
    """The stored subcircuit's T(s) from its exact MNA equals the network's to rounding of
    its stamps; a subcircuit whose values are all 1e-7 off is caught."""
    from circuits import parse_string
    from isd.defaults import TF_CHECK_RTOL
    from isd.search.enumerate import subckt
    from isd.search.exact_mna import exact_admittance
    from isd.search.regularity import exact_certificate

    net = parse_expression(expr)

    def stored(vals):
        return exact_admittance(parse_string("T\n" + subckt(net, values=vals)
                                             + "Xt p 0 TNET\n.end\n"))

    cert, mismatch = exact_certificate(net, values, stored(values))
    assert cert.positive_real and mismatch is None
    # every value × (1 + 1e-7) scales T(s) by that factor (each admittance k/s, c, b·s does)
    changed = {name: v * (1 + 100 * TF_CHECK_RTOL) for name, v in values.items()}
    _, mismatch = exact_certificate(net, values, stored(changed))
    assert mismatch is not None and mismatch.endswith("differs from the network's by 1.00e-07")
