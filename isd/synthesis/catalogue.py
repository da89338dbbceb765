"""Closed-form realisations of biquadratic and first-order admittances.

T(s) = (a2 s² + a1 s + a0)/(b2 s² + b1 s + b0) [N·s/m], all six coefficients
positive and no common factor.  Each form is a series–parallel network whose
element values are explicit functions of the coefficients; a form is valid for
T when every value comes out positive and finite.  Given ``fractions.Fraction``
coefficients, the rational forms (first order, families A–D) compute exactly, so
their networks realise T with no rounding at all; the Foster-type forms need the
square root of a discriminant and compute in floats.

Derivations (checked symbolically in ``tests/test_catalogue_symbolic.py``)
------------------------------------------------------------------
**Bilinear remainder** Y1 = (p1 s + p0)/(q1 s + q0), with y0 = p0/q0,
y∞ = p1/q1, pole −σp (σp = q0/q1) and zero −σz (σz = p0/p1):

* y∞ > y0 (inerter type):  V1  c ∥ (c' — b):  c = y0, c' = y∞ − y0, b = c'/σp
  (the pole of c'bs/(bs + c') is −c'/b);  V2  c' — (c ∥ b):  c' = y∞,
  1/c = 1/y0 − 1/y∞, b = c/σz (the zero of Y1 is the pole −c/b of Z1).
* y∞ < y0 (spring type):  V3  c ∥ (c' — k):  c = y∞, c' = y0 − y∞, k = c'·σp;
  V4  c' — (c ∥ k):  c' = y0, 1/c = 1/y∞ − 1/y0, k = c·σz.

**Families A–D** (the five-element networks with two reactive elements; one of
them applies to every regular biquadratic — extract a damper at the end where
Re T or Re 1/T is smallest, then the pole this creates, leaving a bilinear
remainder):

* A, min Re T at ω = ∞:  c1 = a2/b2;  T − c1 = (α1 s + α0)/D with
  α1 = a1 − c1 b1, α0 = a0 − c1 b0;  1/(T − c1) has the pole s·b2/α1 at ∞: a
  series spring k = α1/b2;  remainder Y1 = (α1 s + α0)/(β s + b0),
  β = b1 − b2 α0/α1.  Network c1 ∥ [k — Y1].  With V1 this is the study's
  Fig. 3 / Formula 13: c11 = a2/b2, k11 = α1/b2, c33 = α0/b0,
  c22 = α1/β − α0/b0, b1 = c22·β/b0.
* B, min Re T at ω = 0:  c1 = a0/b0;  T − c1 = s(α2 s + α1)/D,
  α2 = a2 − c1 b2, α1 = a1 − c1 b1;  pole of 1/(T − c1) at 0 with residue
  b0/α1: a series inerter b = α1/b0;  Y1 = (α2 s + α1)/(b2 s + γ),
  γ = b1 − b0 α2/α1.  Network c1 ∥ [b — Y1].
* C, min Re 1/T at ω = ∞:  a series damper c1 = a2/b2 (impedance 1/c1);
  1/T − 1/c1 = (β1 s + β0)/N, β1 = b1 − a1/c1, β0 = b0 − a0/c1; its inverse has
  the pole s·a2/β1: a parallel inerter b = a2/β1;  Y1 = (δ s + a0)/(β1 s + β0),
  δ = a1 − a2 β0/β1.  Network c1 — (b ∥ Y1).
* D, min Re 1/T at ω = 0:  series damper c1 = a0/b0;  1/T − 1/c1 =
  s(β2 s + β1)/N, β2 = b2 − a2/c1, β1 = b1 − a1/c1; a parallel spring
  k = a0/β1;  Y1 = (a2 s + a1 − a0 β2/β1)/(β2 s + β1).  Network c1 — (k ∥ Y1).

**Foster-type five-element forms** (real distinct poles):  T = y∞ +
ρ1/(s + p1) + ρ2/(s + p2) with ρi = r(−pi)/(b2 (pj − pi)),
r(s) = (a1 − y∞ b1) s + (a0 − y∞ b0).  ρ > 0: a branch c — k with k = ρ,
c = ρ/p;  ρ < 0: a branch c — b with c = −ρ/p, b = c/p, which also adds c to
y∞, so the parallel damper is y∞ − Σc (dropped when zero).  Dually for 1/T
(poles at the zeros of T): ρ > 0 a block c ∥ b with b = 1/ρ, c = p/ρ;
ρ < 0 a block c ∥ k with c = −p/ρ, k = p·c, adding 1/c to 1/T(∞).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from isd.synthesis.network import Leaf, Parallel, Series, Tree, leaves

__all__ = ["Form", "FIVE_ELEMENT", "five_element_forms", "first_order"]


@dataclass(frozen=True)
class Form:
    """A named closed-form realisation.

    Attributes
    ----------
    name : str
        CLI name, e.g. ``five-A1``.
    structure : str
        The topology, e.g. ``c11 ∥ [k11 — (c33 ∥ (c22 — b1))]``.
    build : callable
        ``build(num, den) -> Tree | None`` for biquadratic coefficient triples.
    """

    name: str
    structure: str
    build: Callable[[tuple, tuple], Tree | None]


def _ok(*values: float) -> bool:
    return all(math.isfinite(v) and v > 0 for v in values)


def _bilinear(p1: float, p0: float, q1: float, q0: float, variant: int,
              names: tuple[str, str, str]) -> Tree | None:
    """Y1 = (p1 s + p0)/(q1 s + q0) by variant V1–V4 (names: parallel damper,
    series damper, reactive element)."""
    if not _ok(p1, p0, q1, q0):
        return None
    y0, yinf, sp_, sz = p0 / q0, p1 / q1, q0 / q1, p0 / p1
    cp, cs, r = names
    if variant == 1 and yinf > y0:
        c, c2 = y0, yinf - y0
        b = c2 / sp_
        if _ok(c, c2, b):
            return Parallel((Leaf("damper", c, cp), Series((Leaf("damper", c2, cs), Leaf("inerter", b, r)))))
    if variant == 2 and yinf > y0:
        c2, c = yinf, 1 / (1 / y0 - 1 / yinf)
        b = c / sz
        if _ok(c, c2, b):
            return Series((Leaf("damper", c2, cs), Parallel((Leaf("damper", c, cp), Leaf("inerter", b, r)))))
    if variant == 3 and yinf < y0:
        c, c2 = yinf, y0 - yinf
        k = c2 * sp_
        if _ok(c, c2, k):
            return Parallel((Leaf("damper", c, cp), Series((Leaf("damper", c2, cs), Leaf("spring", k, r)))))
    if variant == 4 and yinf < y0:
        c2, c = y0, 1 / (1 / yinf - 1 / y0)
        k = c * sz
        if _ok(c, c2, k):
            return Series((Leaf("damper", c2, cs), Parallel((Leaf("damper", c, cp), Leaf("spring", k, r)))))
    return None


def _family(letter: str, variant: int) -> Callable[[tuple, tuple], Tree | None]:
    study = letter == "A" and variant == 1
    reactive2 = "b" if variant in (1, 2) else "k"
    first = {"A": "k", "B": "b", "C": "b", "D": "k"}[letter]
    second = reactive2 + ("2" if reactive2 == first else "1")
    names = ("c33", "c22", "b1") if study else ("c3", "c2", second)
    n1 = "c11" if study else "c1"
    r1 = "k11" if study else first + "1"

    def build(num: tuple, den: tuple) -> Tree | None:
        (a2, a1, a0), (b2, b1, b0) = num, den
        if not _ok(a2, a1, a0, b2, b1, b0):
            return None
        if letter == "A":
            c1 = a2 / b2
            al1, al0 = a1 - c1 * b1, a0 - c1 * b0
            if not _ok(c1, al1, al0):
                return None
            k = al1 / b2
            beta = b1 - b2 * al0 / al1
            y1 = _bilinear(al1, al0, beta, b0, variant, names)
            outer = Leaf("spring", k, r1)
        elif letter == "B":
            c1 = a0 / b0
            al2, al1 = a2 - c1 * b2, a1 - c1 * b1
            if not _ok(c1, al2, al1):
                return None
            b = al1 / b0
            gamma = b1 - b0 * al2 / al1
            y1 = _bilinear(al2, al1, b2, gamma, variant, names)
            outer = Leaf("inerter", b, r1)
        elif letter == "C":
            c1 = a2 / b2
            be1, be0 = b1 - a1 / c1, b0 - a0 / c1
            if not _ok(c1, be1, be0):
                return None
            b = a2 / be1
            delta = a1 - a2 * be0 / be1
            y1 = _bilinear(delta, a0, be1, be0, variant, names)
            outer = Leaf("inerter", b, r1)
        else:
            c1 = a0 / b0
            be2, be1 = b2 - a2 / c1, b1 - a1 / c1
            if not _ok(c1, be2, be1):
                return None
            k = a0 / be1
            y1 = _bilinear(a2, a1 - a0 * be2 / be1, be2, be1, variant, names)
            outer = Leaf("spring", k, r1)
        if y1 is None or not _ok(outer.value):
            return None
        if letter in "AB":
            return Parallel((Leaf("damper", c1, n1), Series((outer, y1))))
        return Series((Leaf("damper", c1, n1), Parallel((outer, y1))))

    return build


def _real_poles(b2: float, b1: float, b0: float) -> tuple[float, float] | None:
    disc = b1 * b1 - 4 * b2 * b0
    if not disc > 0:
        return None
    r = math.sqrt(disc)
    q = -0.5 * (b1 + math.copysign(r, b1))  # stable quadratic roots
    s1, s2 = q / b2, b0 / q
    return -s1, -s2  # p1, p2 > 0 (roots are −p)


def _partial_fractions(num: tuple, den: tuple) -> tuple[float, tuple[float, float], list[float]] | None:
    """num/den = f∞ + Σ ρ_i/(s + p_i) for real distinct poles −p_i (None otherwise):
    returns (f∞, (p1, p2), [ρ1, ρ2]); the Foster forms of T and of 1/T both use it."""
    (a2, a1, a0), (b2, b1, b0) = num, den
    if not _ok(a2, a1, a0, b2, b1, b0):
        return None
    poles = _real_poles(b2, b1, b0)
    if poles is None:
        return None
    finf = a2 / b2
    al1, al0 = a1 - finf * b1, a0 - finf * b0
    p1, p2 = poles
    return finf, poles, [(al0 - al1 * p1) / (b2 * (p2 - p1)), (al0 - al1 * p2) / (b2 * (p1 - p2))]


def _checked(t: Tree) -> Tree | None:
    """``t`` if every element value is positive and finite, else None: the Foster-type
    forms run in floats, where a near-cancelling pole and zero give a residue of
    round-off size (even −0.0)."""
    return t if _ok(*(lf.value for lf in leaves(t))) else None


def _foster_y(kinds: str) -> Callable[[tuple, tuple], Tree | None]:
    def build(num: tuple, den: tuple) -> Tree | None:
        split = _partial_fractions(num, den)
        if split is None:
            return None
        yinf, poles, rho = split
        branches, c0 = [], yinf
        got = "".join(sorted("k" if r > 0 else "b" for r in rho))
        if got != kinds:
            return None
        for i, (r, p) in enumerate(zip(rho, poles), start=1):
            if r > 0:
                branches.append(Series((Leaf("damper", r / p, f"c{i}"), Leaf("spring", r, f"k{i}"))))
            else:
                c = -r / p
                c0 -= c
                branches.append(Series((Leaf("damper", c, f"c{i}"), Leaf("inerter", c / p, f"b{i}"))))
        if c0 < -1e-12 * yinf:
            return None
        parts = ([Leaf("damper", c0, "c0")] if c0 > 1e-12 * yinf else []) + branches
        return _checked(Parallel(tuple(parts)))
    return build


def _foster_z(kinds: str) -> Callable[[tuple, tuple], Tree | None]:
    def build(num: tuple, den: tuple) -> Tree | None:
        split = _partial_fractions(den, num)  # the impedance 1/T
        if split is None:
            return None
        zinf, poles, rho = split
        got = "".join(sorted("b" if r > 0 else "k" for r in rho))
        if got != kinds:
            return None
        blocks, z0 = [], zinf
        for i, (r, p) in enumerate(zip(rho, poles), start=1):
            if r > 0:
                blocks.append(Parallel((Leaf("damper", p / r, f"c{i}"), Leaf("inerter", 1 / r, f"b{i}"))))
            else:
                c = -p / r
                z0 -= 1 / c
                blocks.append(Parallel((Leaf("damper", c, f"c{i}"), Leaf("spring", p * c, f"k{i}"))))
        if z0 < -1e-12 * zinf:
            return None
        parts = ([Leaf("damper", 1 / z0, "c0")] if z0 > 1e-12 * zinf else []) + blocks
        return _checked(Series(tuple(parts)))
    return build


_BILIN = {1: "(c3 ∥ (c2 — b))", 2: "[c2 — (c3 ∥ b)]", 3: "(c3 ∥ (c2 — k))", 4: "[c2 — (c3 ∥ k)]"}
_FAM = {"A": "c1 ∥ [k1 — {}]", "B": "c1 ∥ [b1 — {}]", "C": "c1 — (b1 ∥ {})", "D": "c1 — (k1 ∥ {})"}

#: The five-element, two-reactive-element forms, in preference order (the study's first).
FIVE_ELEMENT: tuple[Form, ...] = tuple(
    [Form("five-A1", "c11 ∥ [k11 — (c33 ∥ (c22 — b1))]", _family("A", 1))]
    + [Form(f"five-{f}{v}", _FAM[f].format(_BILIN[v]), _family(f, v))
       for f in "ABCD" for v in (1, 2, 3, 4) if (f, v) != ("A", 1)]
    + [Form("foster-y-kb", "c0 ∥ (c1 — k1) ∥ (c2 — b2)", _foster_y("bk")),
       Form("foster-y-kk", "c0 ∥ (c1 — k1) ∥ (c2 — k2)", _foster_y("kk")),
       Form("foster-y-bb", "c0 ∥ (c1 — b1) ∥ (c2 — b2)", _foster_y("bb")),
       Form("foster-z-kb", "c0 — (c1 ∥ k1) — (c2 ∥ b2)", _foster_z("bk")),
       Form("foster-z-kk", "c0 — (c1 ∥ k1) — (c2 ∥ k2)", _foster_z("kk")),
       Form("foster-z-bb", "c0 — (c1 ∥ b1) — (c2 ∥ b2)", _foster_z("bb"))])


def five_element_forms(num: tuple, den: tuple) -> list[tuple[Form, Tree]]:
    """Every valid closed form for a biquadratic with positive coefficients."""
    out = []
    for f in FIVE_ELEMENT:
        t = f.build(tuple(num), tuple(den))
        if t is not None:
            out.append((f, t))
    return out


def first_order(num: tuple, den: tuple) -> list[tuple[str, Tree]]:
    """Closed forms for degree ≤ 1 (reduced, denominator leading coefficient > 0):
    constant → damper; a0/(b1 s) → spring; a1 s/b0 → inerter;
    a0/(b1 s + b0) → spring — damper (c = a0/b0, k = a0/b1);
    (a1 s + a0)/b0 → inerter ∥ damper; a1 s/(b1 s + b0) → damper — inerter
    (c = a1/b1, b = a1/b0); (a1 s + a0)/(b1 s) → damper ∥ spring; otherwise the
    bilinear forms V1–V4.  Returns (name, tree) pairs, simplest first."""
    if len(num) > 2 or len(den) > 2:
        return []
    num = (0.0,) * (2 - len(num)) + tuple(num)
    den = (0.0,) * (2 - len(den)) + tuple(den)
    (a1, a0), (b1, b0) = num, den
    D, K, B = "damper", "spring", "inerter"
    cands: list[tuple[str, Tree | None]] = []
    if a1 == 0 and b1 == 0:
        cands.append(("damper", Leaf(D, a0 / b0, "c1") if _ok(a0 / b0) else None))
    elif a1 == 0 and b0 == 0:
        cands.append(("spring", Leaf(K, a0 / b1, "k1") if _ok(a0 / b1) else None))
    elif a0 == 0 and b1 == 0:
        cands.append(("inerter", Leaf(B, a1 / b0, "b1") if _ok(a1 / b0) else None))
    elif a1 == 0:
        c, k = a0 / b0, a0 / b1
        cands.append(("spring—damper", Series((Leaf(K, k, "k1"), Leaf(D, c, "c1"))) if _ok(c, k) else None))
    elif b1 == 0:
        b, c = a1 / b0, a0 / b0
        cands.append(("inerter∥damper", Parallel((Leaf(B, b, "b1"), Leaf(D, c, "c1"))) if _ok(b, c) else None))
    elif a0 == 0:
        c, b = a1 / b1, a1 / b0
        cands.append(("damper—inerter", Series((Leaf(D, c, "c1"), Leaf(B, b, "b1"))) if _ok(c, b) else None))
    elif b0 == 0:
        c, k = a1 / b1, a0 / b1
        cands.append(("damper∥spring", Parallel((Leaf(D, c, "c1"), Leaf(K, k, "k1"))) if _ok(c, k) else None))
    else:
        for v, nm in ((1, "c1 ∥ (c2 — b1)"), (2, "c2 — (c1 ∥ b1)"), (3, "c1 ∥ (c2 — k1)"),
                      (4, "c2 — (c1 ∥ k1)")):
            cands.append((f"bilinear-V{v} {nm}", _bilinear(a1, a0, b1, b0, v, ("c1", "c2", "k1" if v > 2 else "b1"))))
    return [(n, t) for n, t in cands if t is not None]
