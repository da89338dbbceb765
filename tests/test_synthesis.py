"""Network synthesis: closed forms, the general engine, Foster/Cauer, round trips.

Oracles: the study's Formula 13 (written out independently in the test), exact
nodal analysis of the emitted network (independent of the series–parallel tree),
lcapy's admittance of the lcapy netlist, our MNA on the emitted netlist, and
numpy evaluation of T(s).
"""
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from oracles import nodal_admittance
from rounding import EPS, modal_rounding_bound, rational_rel_bound, tree_rounding_bound

from circuits import parse_file
from isd.synthesis import (
    FORMS,
    FormNotApplicable,
    Leaf,
    NotPositiveReal,
    Parallel,
    Series,
    from_tree,
    synthesise,
)
from isd.synthesis.netlists import mechanical_netlist
from isd.synthesis.positive_real import certify

#: The study's parameters, read by the parser (t2_*: Table 2 as printed).
PAPER = {p.name: p.value for p in parse_file(Path(__file__).resolve().parents[1] / "netlists"
                                             / "lib" / "paper_params.lib").params}
STUDY = (tuple(PAPER[f"t2_a{i}"] for i in (2, 1, 0)), tuple(PAPER[f"t2_b{i}"] for i in (2, 1, 0)))
S = 1j * np.logspace(-3, 3, 61) * 1.000123  # off the integer-born zeros


def f13(c11, c22, c33, k11, b1):
    """Formula 13 (BRIEF.md), typed in independently of isd.synthesis.mechatronic."""
    num = [b1 * c11 * (c22 + c33), c11 * c22 * c33 + (c11 + c22 + c33) * k11 * b1,
           k11 * c22 * (c11 + c33)]
    den = [b1 * (c22 + c33), c22 * c33 + k11 * b1, k11 * c22]
    return num, den


def rel_err(net, num, den, s=S):
    T = np.polyval(num, s) / np.polyval(den, s)
    return np.max(np.abs(net.evaluate(s) - T) / np.abs(T))


def realisation_error(net, num, den, s=S):
    """max |Y_net − T| in units of the two evaluations' rounding bound (tree and Horner):
    ≤ 1 when the network realises T.  Near the jω-axis zeros and poles of a lossless T
    that bound reaches ~4e-11 relative, elsewhere ~1e-14."""
    T = np.polyval(num, s) / np.polyval(den, s)
    tol = rational_rel_bound(num, den, s) * np.abs(T) + tree_rounding_bound(net.tree, s)
    return np.max(np.abs(net.evaluate(s) - T) / tol)


def test_study_gives_fig3_network_reproducing_table2():
    r = synthesise(*STUDY)
    assert r.form == "five-A1" and len(r.network) == 5 and r.network.reactive == 2
    assert r.network.describe() == "c11 ∥ [k11 — (c33 ∥ [c22 — b1])]"
    v = r.network.values()
    num, den = f13(v["c11"], v["c22"], v["c33"], v["k11"], v["b1"])
    scale = STUDY[1][0] / den[0]
    # sums of products of ≤ 3 rounded values (no cancellation), scaled: ≤ 9 roundings
    np.testing.assert_allclose(np.array(num) * scale, STUDY[0], rtol=8 * EPS, atol=0)
    np.testing.assert_allclose(np.array(den) * scale, STUDY[1], rtol=8 * EPS, atol=0)
    # exact rationals of the rounded values: every coefficient is a sum of positive products
    # of ≤ len(network) element values, each carrying eps/2, on both sides
    assert r.residual <= len(r.network) * EPS
    assert {n for n, _ in r.alternatives} >= {"five-A2", "foster-y-kb"}


def test_table3_values_are_recovered_from_exact_coefficients():
    t3 = {k: PAPER[k] for k in ("c11", "c22", "c33", "k11", "b1")}  # Table 3
    r = synthesise(*f13(**t3), form="five-A1")
    for k, v in t3.items():
        assert r.network.values()[k] == pytest.approx(v, rel=1e-9)


def test_tree_and_nodal_admittance_agree():
    r = synthesise(*STUDY)
    n1, d1 = r.network.admittance_poly()
    n2, d2 = nodal_admittance(r.network)
    assert sp.expand(n1.as_expr() * d2.as_expr() - n2.as_expr() * d1.as_expr()) == 0


def test_lcapy_oracle_on_study():
    import lcapy

    from circuits import parse_string
    from circuits.writer import to_lcapy

    r = synthesise(*STUDY)
    text = to_lcapy(parse_string(mechanical_netlist(r.network)))
    body = "\n".join(ln for ln in text.splitlines() if ln.startswith(("R", "L", "C")))
    Y = lcapy.Circuit(body.replace("seat", "0")).admittance("base", 0)
    expr = sp.sympify(str(Y.expr))
    f = sp.lambdify(list(expr.free_symbols), expr, "numpy")
    vals = f(S)
    T = np.polyval(STUDY[0], S) / np.polyval(STUDY[1], S)
    assert np.max(np.abs(vals - T) / np.abs(T)) < 1e-9


def test_mna_round_trip_with_source_sign():
    from analog.ac import ac
    from circuits import Probe, parse_string

    r = synthesise(*STUDY)
    f = np.logspace(-2, 3, 41)
    res = ac(parse_string(mechanical_netlist(r.network)), f, probes=["i(vbase)", "i(vseat)"])
    T = np.polyval(STUDY[0], 2j * np.pi * f) / np.polyval(STUDY[1], 2j * np.pi * f)
    # modal AC of the 5-element network against Horner's T: both within their rounding
    # bounds (the modal one including cond(V) for the eigen-decomposition), ~2e-14 relative
    assert res.method == "modal"
    system = res.system
    horner = rational_rel_bound(*STUDY, 2j * np.pi * f) * np.abs(T)
    for probe, sign in (("i(vbase)", -1), ("i(vseat)", 1)):   # i(V) = −T·1 (SPICE sign)
        tol = modal_rounding_bound(system, f, Probe.from_text(probe), conditioning=True) + horner
        assert np.all(np.abs(res[probe] - sign * T) <= tol), probe


@pytest.mark.parametrize("num, den, kinds", [
    ((3.0,), (1.0,), {"damper": 1}),
    ((2.0,), (1.0, 0.0), {"spring": 1}),
    ((2.0, 0.0), (1.0,), {"inerter": 1}),
    ((2.0, 5.0), (1.0, 0.0), {"damper": 1, "spring": 1}),          # damper ∥ spring
    ((2.0, 5.0), (1.0,), {"inerter": 1, "damper": 1}),             # inerter ∥ damper
    ((6.0,), (2.0, 3.0), {"spring": 1, "damper": 1}),              # spring — damper
    ((6.0, 0.0), (2.0, 3.0), {"damper": 1, "inerter": 1}),         # damper — inerter
    ((2.0, 10.0, 8.0), (1.0, 4.0, 3.0), {"damper": 2, "spring": 1}),  # common factor s+1
    ((1.0, 0.0, 4.0), (1.0, 0.0), {"spring": 1, "inerter": 1}),    # inerter ∥ spring
])
def test_degenerate_cases(num, den, kinds):
    r = synthesise(num, den)
    assert {k: v for k, v in r.network.counts().items() if v} == kinds
    assert r.residual <= len(r.network) * EPS and realisation_error(r.network, num, den) <= 1


def test_non_regular_biquadratic_uses_bott_duffin():
    num, den = (1.0, 1.0, 1.0), (1.0, 1.0, 4.0)
    c = certify(num, den)
    assert c.positive_real and not c.regular
    r = synthesise(num, den)
    assert r.form == "bott-duffin" and r.bott_duffin_cycles == 1
    assert len(r.network) == 8 + (c.min_real_part > 1e-12) and r.network.reactive == 6
    assert realisation_error(r.network, num, den) <= 1 and r.residual <= len(r.network) * EPS
    with pytest.raises(FormNotApplicable, match="not regular"):
        synthesise(num, den, form="extraction")
    with pytest.raises(FormNotApplicable):
        synthesise(num, den, form="five-A1")


def test_foster_and_cauer_on_lossless_and_rc():
    lc = ((1.0, 0.0, 10.0, 0.0, 9.0), (2.0, 0.0, 8.0, 0.0))       # (s²+1)(s²+9)/(2s(s²+4))
    for form in ("foster1", "foster2", "cauer1", "cauer2"):
        r = synthesise(*lc, form=form)
        assert r.network.counts()["damper"] == 0 and len(r.network) == 4
        assert realisation_error(r.network, *lc) <= 1
    # 2(s+1)(s+3)/((s+2)(s+4)): interlacing, zero nearest the origin → dampers and inerters;
    # its reciprocal's shape 2(s+2)(s+4)/((s+1)(s+3)) → dampers and springs
    for fn, absent in ((((2.0, 8.0, 6.0), (1.0, 6.0, 8.0)), "spring"),
                       (((2.0, 12.0, 16.0), (1.0, 4.0, 3.0)), "inerter")):
        for form in ("foster1", "foster2", "cauer1", "cauer2"):
            r = synthesise(*fn, form=form)
            assert r.network.counts()[absent] == 0 and r.network.reactive == 2 and len(r.network) <= 5
            assert realisation_error(r.network, *fn) <= 1
    with pytest.raises(FormNotApplicable, match="foster1"):
        synthesise(*STUDY, form="foster1")


def test_unknown_form_lists_forms():
    with pytest.raises(FormNotApplicable, match="known forms: auto"):
        synthesise(*STUDY, form="nope")
    assert "five-A1" in FORMS and "bott-duffin" in FORMS


def _random_tree(draw, leaves):
    if leaves == 1:
        kind = draw(st.sampled_from(["spring", "damper", "inerter"]))
        return Leaf(kind, draw(st.floats(min_value=0.1, max_value=10.0)))
    k = draw(st.integers(1, leaves - 1))
    group = draw(st.sampled_from([Series, Parallel]))
    return group((_random_tree(draw, k), _random_tree(draw, leaves - k)))


pos = st.floats(min_value=1e-2, max_value=1e2)


@pytest.mark.slow
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.tuples(pos, pos, pos), st.tuples(pos, pos, pos))
def test_random_biquadratics_synthesise_or_are_refused(num, den):
    c = certify(num, den)
    if not c.positive_real:
        with pytest.raises(NotPositiveReal):
            synthesise(num, den)
        return
    r = synthesise(num, den)
    assert all(e.value > 0 for e in r.network.elements)
    assert r.residual <= 1e-9
    assert rel_err(r.network, num, den) <= 1e-9
    if c.regular:
        assert len(r.network) <= 5 and r.bott_duffin_cycles == 0


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.tuples(pos, pos, pos), st.tuples(pos, pos, pos))
def test_random_non_pr_biquadratics_are_refused(num, den):
    # make Re T(jω1) < 0 at ω1 = 1: subtract more than Re T(j) from the numerator
    s = 1j
    re = (np.polyval(num, s) / np.polyval(den, s)).real
    shift = 1.5 * abs(re) + 1e-3
    bad = tuple(np.array(num) - (re + shift) * np.array(den))   # Re T'(j) = −shift < 0
    with pytest.raises(NotPositiveReal) as exc:
        synthesise(bad, den)
    cert = exc.value.certificate
    if cert.violated == "Re T(jω) ≥ 0":
        w = cert.witness_omega
        assert (np.polyval(bad, 1j * w) / np.polyval(den, 1j * w)).real < 0


@pytest.mark.slow
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_random_networks_of_higher_order_round_trip(data):
    """A network of positive elements is PR (the oracle); its exact admittance, given as
    exact rationals, must be synthesised — never refused — and the result must be
    exactly T: with every element value rational (preamble and extraction steps) the
    rational functions are identical; a step with an irrational value (an irrational
    jω-axis frequency or a Bott–Duffin cycle) rounds each value once, within the
    N·eps residual bound."""
    from fractions import Fraction

    from isd.synthesis.synthesise import residual_limit

    tree = _random_tree(data.draw, data.draw(st.integers(3, 7)))
    net = from_tree(tree)
    n, d = net.admittance_poly()
    num = [Fraction(int(c.p), int(c.q)) for c in n.all_coeffs()]
    den = [Fraction(int(c.p), int(c.q)) for c in d.all_coeffs()]
    assert certify(num, den).positive_real
    r = synthesise(num, den)
    assert r.residual <= residual_limit(r.network)
    if all(r.network.exact_value(e.name) is not None for e in r.network.elements):
        assert r.residual == 0
        for nn, dd in (r.network.admittance_poly(), nodal_admittance(r.network)):
            assert sp.cancel(nn.as_expr() / dd.as_expr() - n.as_expr() / d.as_expr()) == 0
    assert np.max(np.abs(r.network.evaluate(S) - net.evaluate(S)) / np.abs(net.evaluate(S))) <= 1e-9


def test_random_networks_are_synthesised_exactly():
    """Seeded random networks of 3-digit elements: every one that needs no Bott–Duffin
    cycle and is not lossless (Foster II runs at 60 digits) comes out with exact
    rational element values whose nodal admittance is T identically."""
    from fractions import Fraction

    rng = np.random.default_rng(3)

    def tree(leaves):
        if leaves == 1:
            return Leaf(("spring", "damper", "inerter")[rng.integers(3)],
                        Fraction(f"{10 ** rng.uniform(-1, 1):.3g}"))
        k = int(rng.integers(1, leaves))
        return (Series, Parallel)[rng.integers(2)]((tree(k), tree(leaves - k)))

    exact = 0
    for _ in range(20):
        n, d = from_tree(tree(int(rng.integers(3, 7)))).admittance_poly()
        num = [Fraction(int(c.p), int(c.q)) for c in n.all_coeffs()]
        den = [Fraction(int(c.p), int(c.q)) for c in d.all_coeffs()]
        r = synthesise(num, den)
        if r.certificate.lossless or r.bott_duffin_cycles:
            continue
        assert r.residual == 0 and all(r.network.exact_value(e.name) is not None
                                       for e in r.network.elements)
        nn, dd = nodal_admittance(r.network)
        assert sp.cancel(nn.as_expr() / dd.as_expr() - n.as_expr() / d.as_expr()) == 0
        exact += 1
    assert exact > 0
