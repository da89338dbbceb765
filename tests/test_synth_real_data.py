"""Synthesis accepts real data: exact JSON numbers, tolerance mode, near-cancelling
factors, the strict self-check, ``--form bott-duffin`` and the certificate's words.

Oracles: networks of positive springs, dampers and inerters are PR by construction
(their exact admittance is computed from the tree and, independently, by nodal
analysis); distances are recomputed here from their definitions with Python's
``fractions``; frequency responses are compared in mpmath at 40 digits.
"""
import json
import math
from decimal import Decimal, localcontext
from fractions import Fraction

import mpmath
import numpy as np
import pytest
import sympy as sp

from isd.positive_real import certify
from isd.pr_distance import nearest_pr
from isd.synth import load_spec, main
from isd.synthesis import Leaf, Parallel, Series, from_tree, round_trip_residual, synthesise
from isd.synthesis.synthesise import residual_limit

KINDS = ("spring", "damper", "inerter")


def random_tree(rng, leaves, digits=None):
    """A random series–parallel tree; values log-uniform in [0.1, 10], as exact decimals
    of ``digits`` significant digits (or the exact binary value of a double)."""
    if leaves == 1:
        v = 10 ** rng.uniform(-1, 1)
        return Leaf(KINDS[rng.integers(3)], Fraction(f"{v:.{digits}g}") if digits else Fraction(v))
    k = int(rng.integers(1, leaves))
    group = (Series, Parallel)[rng.integers(2)]
    return group((random_tree(rng, k, digits), random_tree(rng, leaves - k, digits)))


def exact_admittance(tree):
    n, d = from_tree(tree).admittance_poly()
    fr = lambda p: [Fraction(int(c.p), int(c.q)) for c in p.all_coeffs()]  # noqa: E731
    return fr(n), fr(d)


def decimal_text(x: Fraction) -> str:
    """The exact decimal text of a Fraction whose denominator is 2^a·5^b."""
    den = x.denominator
    k = 0
    while den % 10 == 0 or den % 2 == 0 or den % 5 == 0:
        den //= 2 if den % 2 == 0 else 5
        k += 1
    assert den == 1, "not a finite decimal"
    with localcontext() as ctx:
        ctx.prec = 10_000
        text = format(Decimal(x.numerator) / Decimal(x.denominator), "f")
    assert Fraction(text) == x
    return text


def write_spec(tmp_path, num_text, den_text, name="T"):
    p = tmp_path / f"{name}.json"
    p.write_text('{"name": "%s", "numerator": [%s], "denominator": [%s], "km": 4055}'
                 % (name, ", ".join(num_text), ", ".join(den_text)))
    return p


def refused_as_floats(path) -> bool:
    """The former reading: JSON numbers as doubles, certified exactly on those."""
    data = json.loads(path.read_text())
    return not certify([float(c) for c in data["numerator"]],
                       [float(c) for c in data["denominator"]]).positive_real


def my_distance(n, d, n2, d2):
    """Coefficient distance as isd.pr_distance defines it, written out again."""
    worst = 0
    for p, q in ((n, n2), (d, d2)):
        q = [Fraction(0)] * (len(p) - len(q)) + list(q) if len(q) < len(p) else list(q)
        p = [Fraction(0)] * (len(q) - len(p)) + list(p)
        size = max(abs(c) for c in p)
        worst = max([worst] + [abs(b - a) / (abs(a) if a else size) for a, b in zip(p, q)])
    return float(worst)


def mp_response_gap(n, d, n2, d2, omegas):
    with mpmath.workdps(40):
        def T(p, q, w):
            s = mpmath.mpc(0, w)
            return mpmath.polyval([mpmath.mpf(c.numerator) / c.denominator for c in p], s) / \
                mpmath.polyval([mpmath.mpf(c.numerator) / c.denominator for c in q], s)
        return max(float(abs(T(n2, d2, w) - T(n, d, w)) / abs(T(n, d, w))) for w in omegas)


# --------------------------------------------------------------------------- item 1: measure
#: Rounded as typed → tolerance used: 20 half-units of the last digit typed (the exact
#: network is within 1 half-unit per coefficient; the repair family is not optimal)
ROUNDINGS = {"double": (lambda c: repr(float(c)), 1e-12),
             "10 digits": (lambda c: f"{float(c):.10g}", 1e-8),
             "6 digits": (lambda c: f"{float(c):.6g}", 1e-4)}


def _rates(tmp_path, rng, count, digits, roundings):
    """Per rounding: [refused before (doubles), refused after (exact), refused in
    tolerance mode]; every accepted repair is checked against its definition."""
    rows = {k: [0, 0, 0] for k in roundings}
    for i in range(count):
        n, d = exact_admittance(random_tree(rng, int(rng.integers(2, 8)), digits))
        assert certify(n, d).positive_real            # the construction's guarantee
        for key, (text, tol) in roundings.items():
            path = write_spec(tmp_path, list(map(text, n)), list(map(text, d)), f"n{i}")
            spec = load_spec(str(path), 1.0)
            rows[key][0] += refused_as_floats(path)
            if certify(spec.numerator, spec.denominator).positive_real:
                continue
            rows[key][1] += 1
            rep, best = nearest_pr(spec.numerator, spec.denominator, tol)
            rows[key][2] += rep is None
            if rep is not None:
                assert rep.certificate.positive_real and rep.coefficient_change <= tol
                assert rep.coefficient_change == pytest.approx(
                    my_distance(spec.numerator, spec.denominator, rep.numerator,
                                rep.denominator), rel=1e-12, abs=0)
    return rows


def _show(title, rows, count):
    print(f"\n{title}: refusal rate of {count} PR networks, before (JSON read as doubles) / "
          "after (exact) / after with --tolerance")
    for key, (b, a, t) in rows.items():
        print(f"  {key:14s} {b / count:6.1%}  {a / count:6.1%}  {t / count:6.1%}   "
              f"(tolerance {ROUNDINGS.get(key, (None, 0))[1]:g})")


def test_exactly_typed_network_data_is_never_refused(tmp_path, capsys):
    """Element values of 3 significant digits: the admittance's coefficients are finite
    decimals, typed exactly.  Read as doubles (the former reading) some are refused;
    read exactly, none is."""
    rng = np.random.default_rng(20261222)
    count = 60
    rows = _rates(tmp_path, rng, count, 3, {"exact decimal": (decimal_text, 1e-12)})
    with capsys.disabled():
        _show("3-digit elements", rows, count)
    before, after, _ = rows["exact decimal"]
    assert after == 0 and before > 0


def test_rounded_network_data_and_tolerance_mode(tmp_path, capsys):
    """Element values as doubles; the coefficients typed as doubles or rounded to 10 or
    6 significant digits.  Tolerance mode must refuse fewer than the exact test, and
    every repair it makes is PR and within its tolerance (checked above)."""
    rng = np.random.default_rng(5)
    count = 60
    rows = _rates(tmp_path, rng, count, None, ROUNDINGS)
    with capsys.disabled():
        _show("double-valued elements", rows, count)
    for key, (before, after, tol_refused) in rows.items():
        assert after > 0, key            # rounding does break boundary cases
        assert tol_refused < after, key  # and the tolerance mode recovers most
