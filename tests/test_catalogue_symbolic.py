"""The closed forms of :mod:`isd.synthesis.catalogue`, derived and inverted symbolically.

For every form the test builds the series–parallel network its ``structure`` string
declares, with symbolic element values (sympy), and computes its admittance as a rational
function of s.  It then draws exact random rational element values (seeded
``numpy.random.Generator``), expands that admittance into the biquadratic's exact rational
coefficients, and runs the catalogue's own ``build`` on them **in exact arithmetic**: the
``math`` functions the module calls (``sqrt``, ``copysign``, ``isfinite``) are replaced
by sympy's, and the float literals of its code (``1.0``, ``0.5``) are read as the exact
binary rationals they are, for the duration of the call, so every coefficient and
element-value formula is evaluated on exact rationals and algebraic numbers.  The form must return

* a network of the declared topology,
* whose exact admittance equals the biquadratic (``cancel`` of the difference is 0), and
* whose element values are exactly the drawn ones (the inversion is unique for a
  five-element, two-reactive form: five values for five normalised coefficients).

The study's Formula 13 (BRIEF: the admittance of c11 ∥ [k11 — (c33 ∥ (c22 — b1))]) is
compared with the symbolic admittance of ``five-A1`` as an expression, element values free.
"""
from __future__ import annotations

import re
import types

import numpy as np
import pytest
import sympy as sp

from isd.synthesis import catalogue as cat
from isd.synthesis.network import Leaf, Parallel, Series

S = sp.Symbol("s")
KIND = {"c": "damper", "k": "spring", "b": "inerter"}

EXACT_MATH = types.SimpleNamespace(
    sqrt=sp.sqrt,
    copysign=lambda x, y: abs(x) if y >= 0 else -abs(x),
    isfinite=lambda v: bool(sp.sympify(v).is_finite),
)


# --------------------------------------------------------------------------- structures
def parse_structure(text: str):
    """``"c1 ∥ [k1 — (c3 ∥ (c2 — b))]"`` → nested ``("P"|"S", [children])`` / element names."""
    tokens = re.findall(r"[a-z]\d*|∥|—|[\[\]()]", text)
    assert "".join(tokens) == re.sub(r"\s+", "", text), text
    pos = 0

    def expr():
        nonlocal pos
        items, ops = [atom()], set()
        while pos < len(tokens) and tokens[pos] in "∥—":
            ops.add(tokens[pos])
            pos += 1
            items.append(atom())
        assert len(ops) <= 1, f"mixed ∥ and — without brackets in {text!r}"
        if not ops:
            return items[0]
        return ("P" if ops == {"∥"} else "S", items)

    def atom():
        nonlocal pos
        tok = tokens[pos]
        pos += 1
        if tok in "([":
            inner = expr()
            assert tokens[pos] in ")]"
            pos += 1
            return inner
        return tok

    tree = expr()
    assert pos == len(tokens), text
    return tree


def names_of(tree) -> list[str]:
    return [tree] if isinstance(tree, str) else [n for c in tree[1] for n in names_of(c)]


def admittance(tree, values):
    """Admittance of a parsed structure: damper c, spring k/s, inerter b·s."""
    if isinstance(tree, str):
        v = values[tree]
        return {"damper": v, "spring": v / S, "inerter": v * S}[KIND[tree[0]]]
    parts = [admittance(c, values) for c in tree[1]]
    if tree[0] == "P":
        return sp.Add(*parts)
    return 1 / sp.Add(*[1 / p for p in parts])


def shape(tree):
    """Canonical topology (kinds only, nested same-type groups flattened, children sorted)
    of a parsed structure or of a catalogue tree."""
    if isinstance(tree, str):
        return KIND[tree[0]]
    if isinstance(tree, Leaf):
        return tree.kind
    if isinstance(tree, (Parallel, Series)):
        tree = ("P" if isinstance(tree, Parallel) else "S", list(tree.parts))
    kind, children = tree
    flat = []
    for c in children:
        sc = shape(c)
        if isinstance(sc, tuple) and sc[0] == kind:
            flat.extend(sc[1])
        else:
            flat.append(sc)
    return (kind, tuple(sorted(flat, key=repr)))


def tree_admittance(tree):
    if isinstance(tree, Leaf):
        v = tree.value
        return {"damper": v, "spring": v / S, "inerter": v * S}[tree.kind]
    parts = [tree_admittance(p) for p in tree.parts]
    if isinstance(tree, Parallel):
        return sp.Add(*parts)
    return 1 / sp.Add(*[1 / p for p in parts])


def leaves(tree):
    if isinstance(tree, Leaf):
        return [tree]
    return [x for p in tree.parts for x in leaves(p)]


def coefficients(Y):
    """Exact (num, den) coefficient tuples, highest power first, of a rational Y(s)."""
    num, den = sp.fraction(sp.cancel(sp.together(Y)))
    return tuple(sp.Poly(num, S).all_coeffs()), tuple(sp.Poly(den, S).all_coeffs())


def random_values(names, rng):
    """Exact positive rationals p/q with p in 1..999 and q in 1..99 (seeded)."""
    return {n: sp.Rational(int(rng.integers(1, 1000)), int(rng.integers(1, 100))) for n in names}


def _exact(m):
    """Exact arithmetic inside the catalogue: sympy's math, and every float literal of its
    code (1.0, 0.5, 1e-12) taken as the exact binary rational it is, not a 15-digit Float."""
    from sympy.core.sympify import converter
    m.setattr(cat, "math", EXACT_MATH)
    m.setitem(converter, float, lambda x: sp.Rational(x))


def exact_build(form, num, den, monkeypatch):
    with monkeypatch.context() as m:
        _exact(m)
        return form.build(num, den)


# --------------------------------------------------------------------------- tests
def test_formula13_is_the_admittance_of_the_study_network():
    form = cat.FIVE_ELEMENT[0]
    assert form.name == "five-A1"
    tree = parse_structure(form.structure)
    c11, c22, c33, k11, b1 = sp.symbols("c11 c22 c33 k11 b1", positive=True)
    sym = {"c11": c11, "c22": c22, "c33": c33, "k11": k11, "b1": b1}
    assert sorted(names_of(tree)) == sorted(sym)
    Y = admittance(tree, sym)
    # BRIEF, Formula 13 (the s-factors of the middle terms restored)
    f13 = ((b1 * c11 * (c22 + c33) * S ** 2 + (c11 * c22 * c33 + (c11 + c22 + c33) * k11 * b1) * S
            + k11 * c22 * (c11 + c33))
           / (b1 * (c22 + c33) * S ** 2 + (c22 * c33 + k11 * b1) * S + k11 * c22))
    assert sp.cancel(Y - f13) == 0


@pytest.mark.slow
@pytest.mark.parametrize("form", cat.FIVE_ELEMENT, ids=lambda f: f.name)
def test_each_form_inverts_its_own_admittance_exactly(form, monkeypatch):
    tree = parse_structure(form.structure)
    names = names_of(tree)
    assert len(names) == len(set(names)), form.structure
    # symbolic admittance: a biquadratic in s with coefficients polynomial in the values
    sym = {n: sp.Symbol(n, positive=True) for n in names}
    num_s, den_s = sp.fraction(sp.cancel(sp.together(admittance(tree, sym))))
    assert sp.Poly(num_s, S).degree() == 2 and sp.Poly(den_s, S).degree() == 2, form.name
    rng = np.random.default_rng(20240 + cat.FIVE_ELEMENT.index(form))
    for trial in range(3):
        values = random_values(names, rng)
        num, den = coefficients(admittance(tree, values))
        assert len(num) == 3 and len(den) == 3 and all(c > 0 for c in num + den), (form.name, values)
        # the symbolic coefficients at these values are the same polynomials (up to a common factor)
        at = {sym[n]: v for n, v in values.items()}
        assert sp.cancel(num_s.subs(at) * sp.Poly(den, S).as_expr()
                         - den_s.subs(at) * sp.Poly(num, S).as_expr()) == 0
        built = exact_build(form, num, den, monkeypatch)
        assert built is not None, (form.name, values)
        assert shape(built) == shape(tree), form.name
        T = sp.Poly(num, S).as_expr() / sp.Poly(den, S).as_expr()
        assert sp.cancel(tree_admittance(built) - T) == 0, form.name
        got = sorted((leaf.kind, sp.nsimplify(sp.simplify(leaf.value))) for leaf in leaves(built))
        want = sorted((KIND[n[0]], v) for n, v in values.items())
        assert [k for k, _ in got] == [k for k, _ in want]
        for (kind, g), (_, w) in zip(got, want):
            assert sp.simplify(g - w) == 0, (form.name, kind, g, w)


FIRST_ORDER = [  # (structure, the name first_order gives it)
    ("c1", "damper"), ("k1", "spring"), ("b1", "inerter"),
    ("k1 — c1", "spring—damper"), ("b1 ∥ c1", "inerter∥damper"),
    ("c1 — b1", "damper—inerter"), ("c1 ∥ k1", "damper∥spring"),
    ("c1 ∥ (c2 — b1)", "bilinear-V1 c1 ∥ (c2 — b1)"), ("c2 — (c1 ∥ b1)", "bilinear-V2 c2 — (c1 ∥ b1)"),
    ("c1 ∥ (c2 — k1)", "bilinear-V3 c1 ∥ (c2 — k1)"), ("c2 — (c1 ∥ k1)", "bilinear-V4 c2 — (c1 ∥ k1)"),
]


@pytest.mark.parametrize("structure, name", FIRST_ORDER, ids=[n for _, n in FIRST_ORDER])
def test_first_order_forms_invert_exactly(structure, name, monkeypatch):
    tree = parse_structure(structure)
    rng = np.random.default_rng(8 + FIRST_ORDER.index((structure, name)))
    for trial in range(3):
        values = random_values(names_of(tree), rng)
        num, den = coefficients(admittance(tree, values))
        with monkeypatch.context() as m:
            _exact(m)
            found = dict(cat.first_order(num, den))
        assert name in found, (structure, found.keys())
        built = found[name]
        assert shape(built) == shape(tree)
        T = sp.Poly(num, S).as_expr() / sp.Poly(den, S).as_expr()
        assert sp.cancel(tree_admittance(built) - T) == 0
        got = sorted((leaf.kind, sp.nsimplify(leaf.value)) for leaf in leaves(built))
        want = sorted((KIND[n[0]], v) for n, v in values.items())
        assert got == want, (structure, got, want)
