"""The general engine's rational steps in exact arithmetic.

For T with rational coefficients, every step of the Foster preamble and of the
damper extraction at ω = 0/∞ (:mod:`.general`, steps 1–2) stays rational, except
a jω-axis pole pair whose ω0² is irrational.  :func:`realise_exact` runs those
steps on sympy polynomials over Q and returns a tree whose element values are
exact ``Fraction`` s — its admittance equals T with no rounding at all — or None
when a step would need an irrational value or a Bott–Duffin cycle (the 60-digit
engine takes over).  Decisions are exact: "min Re F(jω) at an end" is
P(x) − m·Q(x) ≥ 0 on [0, ∞) by Sturm counting (:mod:`isd.synthesis.positive_real`).
"""
from __future__ import annotations

from fractions import Fraction

import sympy as sp

from isd.errors import IsdError
from isd.synthesis.network import Leaf, Parallel, Series, Tree, combine
from isd.synthesis.positive_real import _even_part, _in_x, _nonneg

__all__ = ["realise_exact"]

_S = sp.Symbol("s")
_X = sp.Symbol("x")
_MAX_STEPS = 200


def _fr(c) -> Fraction:
    c = sp.Rational(c)
    return Fraction(int(c.p), int(c.q))


def _leaf(kind: str, v) -> Leaf:
    v = _fr(v)
    if not v > 0:
        raise ArithmeticError(f"exact step gave {kind} {v}")  # not PR: cannot happen
    return Leaf(kind, v)


def _poly(c) -> sp.Poly:
    return sp.Poly([sp.Rational(x) for x in c], _S, domain="QQ")


def _min_at_end(n: sp.Poly, d: sp.Poly) -> str | None:
    """"0" or "inf" if min over ω of Re(n/d)(jω) is at that end (exactly), else None
    (n, d without a pole or zero at 0 or ∞ on the axis: equal degrees, n(0), d(0) ≠ 0)."""
    f0, finf = n.eval(0) / d.eval(0), n.LC() / d.LC()
    m = min(f0, finf)
    P, Q = _in_x(_even_part(n, d)), _in_x(_even_part(d, d))
    if _nonneg((P - sp.Poly(m, _X, domain="QQ") * Q).set_domain("QQ")):
        return "inf" if finf <= f0 else "0"
    return None


def _rational_axis_pair(d: sp.Poly) -> sp.Rational | None:
    """ω0² of a factor s² + ω0² of d with ω0² rational > 0, or None."""
    for f, _ in sp.factor_list(d)[1]:
        c = f.all_coeffs()
        if f.degree() == 2 and c[1] == 0 and c[2] / c[0] > 0:
            return c[2] / c[0]
    return None


def _lin(p: sp.Poly) -> tuple:
    """(α, β) of a polynomial α s + β of degree ≤ 1."""
    c = p.all_coeffs()
    c = [sp.Rational(0)] * (2 - len(c)) + c
    return c[0], c[1]


def _has_axis_factor(p: sp.Poly) -> bool:
    g = sp.gcd(p, sp.Poly(p.as_expr().subs(_S, -_S), _S, domain="QQ"))
    return g.degree() > 0


def realise_exact(num, den, admittance: bool = True) -> Tree | None:
    """Realise n/d (exact rationals, PR) by preamble and extraction, exactly.

    Parameters
    ----------
    num, den : sequence of Fraction or int
        Coefficients, highest power first, of the admittance (``admittance=True``)
        or impedance.

    Returns
    -------
    Tree or None
        Element values as ``Fraction``; None when an irrational step or a
        Bott–Duffin cycle is needed.
    """
    steps = [0]
    try:
        return _realise(_poly(num), _poly(den), admittance, steps)
    except _Irrational:
        return None


class _Irrational(IsdError):
    """Internal: the exact extraction needs an irrational value (the caller falls back)."""


def _realise(n: sp.Poly, d: sp.Poly, adm: bool, steps: list) -> Tree | None:
    parts: list[Tree] = []

    def done(extra: Tree | None = None) -> Tree | None:
        return combine(parts + ([extra] if extra is not None else []), adm)

    while True:
        steps[0] += 1
        if steps[0] > _MAX_STEPS:
            raise _Irrational
        if n.is_zero:
            return done()
        g = sp.gcd(n, d)
        n, d = sp.quo(n, g), sp.quo(d, g)
        lead = d.LC()
        n, d = n.quo_ground(lead), d.quo_ground(lead)
        dn, dd = n.degree(), d.degree()
        if dn == 0 and dd == 0:
            return done(_leaf("damper", n.LC() if adm else 1 / n.LC()))
        if dn == dd + 1:  # pole at ∞: inerter K (admittance) or spring 1/K (impedance)
            K = n.LC()
            parts.append(_leaf("inerter", K) if adm else _leaf("spring", 1 / K))
            n = n - sp.Poly(K * _S, _S, domain="QQ") * d
            continue
        if d.eval(0) == 0:  # pole at 0: spring K or inerter 1/K
            q = sp.quo(d, sp.Poly(_S, _S, domain="QQ"))
            K = n.eval(0) / q.eval(0)
            parts.append(_leaf("spring", K) if adm else _leaf("inerter", 1 / K))
            n = sp.quo(n - q * K, sp.Poly(_S, _S, domain="QQ"))
            d = q
            continue
        if _has_axis_factor(d):  # pole pair ±jω0
            w2 = _rational_axis_pair(d)
            if w2 is None:
                raise _Irrational
            f = sp.Poly(_S ** 2 + w2, _S, domain="QQ")
            q = sp.quo(d, f)
            # K s/(s² + w2) removed: n − K·s·q ≡ 0 mod f, with n ≡ α s + β, q ≡ γ s + δ
            # and s² ≡ −w2: α = K·δ, β = −K·γ·w2
            al, be = _lin(sp.rem(n, f))
            ga, de = _lin(sp.rem(q, f))
            K = al / de if de != 0 else -be / (ga * w2)
            parts.append(Series((_leaf("spring", K), _leaf("inerter", K / w2))) if adm
                         else Parallel((_leaf("spring", w2 / K), _leaf("inerter", 1 / K))))
            r = n - sp.Poly(K * _S, _S, domain="QQ") * q
            n, d = sp.quo(r, f), q
            continue
        if dn < dd or n.eval(0) == 0 or _has_axis_factor(n):  # a zero on the axis
            return done(_realise(d, n, not adm, steps))
        end = _min_at_end(n, d)
        if end is None:
            if _min_at_end(d, n) is not None:
                return done(_realise(d, n, not adm, steps))
            raise _Irrational  # an interior minimum: a Bott–Duffin cycle
        gval = n.LC() / d.LC() if end == "inf" else n.eval(0) / d.eval(0)
        parts.append(_leaf("damper", gval if adm else 1 / gval))
        n = n - d * gval
