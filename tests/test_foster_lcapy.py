"""Our Foster forms (:func:`isd.synthesis.foster.foster`) against lcapy's.

lcapy (an independent symbolic circuit package) synthesises ``fosterI`` (series blocks
from the impedance's partial fractions) and ``fosterII`` (parallel branches from the
admittance's) with exact sympy element values.  In the force–current analogy our
damper c, spring k and inerter b are lcapy's R = 1/c, L = 1/k and C = b, and our
``foster(num, den, admittance=False)`` of an impedance Z is Foster I, ``foster(num, den,
admittance=True)`` of an admittance Y = 1/Z is Foster II.

For each test function the test checks

* that lcapy's network has the impedance Z exactly (sympy: the difference cancels to 0),
* where lcapy's form is physical (LC both forms, RC Foster I, RL Foster II — lcapy is not
  aware of the damper–spring / damper–inerter duals and returns negative elements for RC
  Foster II and RL Foster I), that ours has the same topology, the same number of elements
  of each kind and the same values: ours are floats rounded once from 60-digit work, so
  each is within eps of lcapy's exact value (two half-ulps);
* for every form, that our network's exact admittance (its float element values as exact
  rationals) equals 1/Z coefficient by coefficient to the rounding of those values: every
  coefficient is a sum of positive products of at most N element values (N = element
  count), each carrying eps/2, so after normalising by the leading denominator coefficient
  it is within 2·N·eps/2 = N·eps relative; and that all our values are positive.
"""
from __future__ import annotations

import pytest
import sympy as sp

lcapy = pytest.importorskip("lcapy")

from rounding import EPS  # noqa: E402

from isd.synthesis.foster import foster  # noqa: E402
from isd.synthesis.network import Leaf, Series  # noqa: E402

S = sp.Symbol("s")

# (name, impedance Z(s) as a sympy expression of S, kind): critical frequencies interlaced
CASES = [
    ("lossless, zero at 0", S * (S ** 2 + 4) / ((S ** 2 + 1) * (S ** 2 + 9)), "LC"),
    ("lossless, poles at 0 and inf", (S ** 2 + 1) * (S ** 2 + 9) / (S * (S ** 2 + 4)), "LC"),
    ("damper-inerter, pole at 0", (S + 1) * (S + 3) / (S * (S + 2)), "RC"),
    ("damper-inerter, finite at 0", 3 * (S + 2) / ((S + 1) * (S + 3)), "RC"),
    ("damper-spring, zero at 0", S * (S + 2) / ((S + 1) * (S + 3)), "RL"),
    ("damper-spring, pole at inf", S * (S + 3) / (S + 2), "RL"),
]
PHYSICAL = {("LC", "fosterI"), ("LC", "fosterII"), ("RC", "fosterI"), ("RL", "fosterII")}
LETTER = {"damper": "R", "spring": "L", "inerter": "C"}


def _lcapy_tree(net):
    """lcapy one-port → ("S"|"P", children) / ("R"|"L"|"C", exact value), same-type flattened."""
    name = type(net).__name__
    if name in ("R", "L", "C"):
        return name, sp.nsimplify(net.args[0])
    kind = {"Ser": "S", "Par": "P"}[name]
    out = []
    for a in net.args:
        t = _lcapy_tree(a)
        out.extend(t[1] if t[0] == kind else [t])
    return kind, out


def _our_tree(t):
    """Our tree → the same form, values as lcapy's element values (R = 1/c, L = 1/k, C = b)."""
    if isinstance(t, Leaf):
        v = sp.Rational(t.value)
        return LETTER[t.kind], (v if t.kind == "inerter" else 1 / v)
    kind = "S" if isinstance(t, Series) else "P"
    out = []
    for p in t.parts:
        c = _our_tree(p)
        out.extend(c[1] if c[0] == kind else [c])
    return kind, out


def _shape(t):
    if t[0] in ("R", "L", "C"):
        return t[0]
    return t[0], tuple(sorted((_shape(c) for c in t[1]), key=repr))


def _elements(t):
    if t[0] in ("R", "L", "C"):
        return [t]
    return [e for c in t[1] for e in _elements(c)]


def _impedance(t):
    """Exact impedance of a ("S"|"P", ...) tree of R, L, C."""
    if t[0] == "R":
        return t[1]
    if t[0] == "L":
        return t[1] * S
    if t[0] == "C":
        return 1 / (t[1] * S)
    parts = [_impedance(c) for c in t[1]]
    return sp.Add(*parts) if t[0] == "S" else 1 / sp.Add(*[1 / p for p in parts])


def _coeffs(expr):
    num, den = sp.fraction(sp.cancel(sp.together(expr)))
    n, d = sp.Poly(num, S).all_coeffs(), sp.Poly(den, S).all_coeffs()
    return [c / d[0] for c in n], [c / d[0] for c in d]


@pytest.mark.parametrize("form", ["fosterI", "fosterII"])
@pytest.mark.parametrize("name, Z, kind", CASES, ids=[c[0] for c in CASES])
def test_foster_forms_agree_with_lcapy(name, Z, kind, form):
    theirs = lcapy.impedance(sp.sstr(Z)).network(form)
    lt = _lcapy_tree(theirs)
    assert sp.cancel(_impedance(lt) - Z) == 0                      # lcapy's network is Z
    F = Z if form == "fosterI" else 1 / Z
    num, den = (sp.Poly(p, S).all_coeffs() for p in sp.fraction(sp.cancel(F)))
    tree = foster([float(c) for c in num], [float(c) for c in den], admittance=form == "fosterII")
    ot = _our_tree(tree)
    ours = _elements(ot)
    assert all(v > 0 for _, v in ours)
    assert ot[0] == ("S" if form == "fosterI" else "P") or len(ours) == 1
    # our exact admittance (values as rounded) against 1/Z, coefficient by coefficient
    got_n, got_d = _coeffs(1 / _impedance(ot))
    want_n, want_d = _coeffs(1 / Z)
    assert len(got_n) == len(want_n) and len(got_d) == len(want_d)
    tol = len(ours) * EPS
    for g, w in zip(got_n + got_d, want_n + want_d):
        assert abs(g - w) <= tol * abs(w), (name, form, g, w)
    if (kind, form) not in PHYSICAL:
        assert any(v < 0 for _, v in _elements(lt))     # lcapy's is not a passive network
        return
    assert _shape(ot) == _shape(lt), (name, form)
    mine = sorted(ours, key=lambda e: (e[0], float(e[1])))
    ref = sorted(_elements(lt), key=lambda e: (e[0], float(e[1])))
    assert [k for k, _ in mine] == [k for k, _ in ref]
    for (k, g), (_, w) in zip(mine, ref):
        assert abs(g - w) <= EPS * abs(w), (name, form, k, float(g), w)
