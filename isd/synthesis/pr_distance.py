"""Tolerance mode: the nearest positive-real function to coefficients that are not PR.

Coefficients typed with a few significant digits (or rounded to doubles) can sit
just outside the PR set when the network they came from is on its boundary: a
lossless part, Re T(jω) touching zero, a biquadratic on Formula 11's equality, a
pole and zero that cancel.  :func:`nearest_pr` searches a small family of PR
repairs and returns the one with the smallest relative coefficient change, if it
is within the tolerance.

"Nearest" here means the smallest *coefficient distance* among these candidates,
each decided PR by the exact certificate (:func:`isd.synthesis.positive_real.certify`):

1. **root projection** — zeros and poles are computed at 60 digits; a zero and a
   pole closer than ``tol·|pole|`` are both moved to their midpoint (an exact
   common factor, which the certificate cancels: "near-common factor
   cancelled"; this candidate is preferred whenever it is within the tolerance,
   even if T is PR as given); a root with Re r > −tol·|r| (just left of, on, or right of the
   jω axis) is moved onto the axis (onto 0 if also |Im r| ≤ tol·|r|).  The
   polynomials are rebuilt with their leading coefficients, in exact rationals;
2. **lift** — on the original or the projected function, the smallest ε found
   with T + ε (n + ε·d: a parallel damper ε) or 1/(1/T + ε) (d + ε·n: a series
   damper 1/ε) PR; ε starts at the numeric −min Re T(jω) (resp. Re 1/T) and is
   raised by factors until the exact certificate agrees.

Coefficient distance: ``max_i |c'_i − c_i|/|c_i|`` over every non-zero coefficient
of n and d (the same scaling kept), and ``|c'_i|/max_j |c_j|`` for a coefficient
that was zero (relative to the size of its polynomial).  The frequency-response
distance ``max |T'(jω) − T(jω)|/|T(jω)|`` over a logarithmic grid spanning the
roots' magnitudes (three decades beyond each side) is reported too.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

import mpmath
import sympy as sp
from mpmath import mp, mpf

from isd.synthesis.positive_real import Certificate, certify

__all__ = ["Repair", "nearest_pr", "coefficient_distance", "response_distance"]

_DPS = 60


@dataclass(frozen=True)
class Repair:
    """The PR function :func:`nearest_pr` chose.

    Attributes
    ----------
    numerator, denominator : tuple of Fraction
        Its coefficients (highest power first, same degree and scaling as given).
    coefficient_change : float
        Relative coefficient distance to the given T (see the module text).
    response_change : float
        max over the grid of |T'(jω) − T(jω)| / |T(jω)|.
    omega_range : (float, float)
        The grid's ends [rad/s].
    steps : tuple of str
        What was changed, in words (empty when T was PR and nothing cancelled).
    certificate : Certificate
        The exact certificate of the repaired function (PR).
    """

    numerator: tuple[Fraction, ...]
    denominator: tuple[Fraction, ...]
    coefficient_change: float
    response_change: float
    omega_range: tuple[float, float]
    steps: tuple[str, ...]
    certificate: Certificate

    @property
    def changed(self) -> bool:
        """True when the function differs from the given one."""
        return bool(self.steps)

    def to_text(self) -> str:
        """One line: what moved and by how much."""
        if not self.changed:
            return "tolerance mode: T(s) used as given (no change needed)"
        lo, hi = self.omega_range
        return (f"tolerance mode: {'; '.join(self.steps)}; relative coefficient change "
                f"{self.coefficient_change:.3g}, max |ΔT(jω)|/|T(jω)| = "
                f"{self.response_change:.3g} over ω = {lo:.3g}…{hi:.3g} rad/s")


def _frac(x) -> Fraction:
    """The exact rational value of an mpf (its binary mantissa and exponent)."""
    sign, man, exp, _ = mpf(x)._mpf_  # man_exp drops the sign
    if not man:
        return Fraction(0)
    v = Fraction(int(man)) * (Fraction(2) ** int(exp))
    return -v if sign else v


def _mp(c: Fraction):
    return mpf(c.numerator) / c.denominator


def coefficient_distance(a: Sequence[Fraction], b: Sequence[Fraction],
                         a2: Sequence[Fraction], b2: Sequence[Fraction]) -> float:
    """Relative distance of (a2, b2) from (a, b), coefficient by coefficient (module text);
    highest power first, the shorter of two polynomials padded with leading zeros."""
    worst = Fraction(0)
    for p, q in ((a, a2), (b, b2)):
        m = max(len(p), len(q))  # a lift or a residue fix may raise the degree
        p = [Fraction(0)] * (m - len(p)) + list(p)
        q = [Fraction(0)] * (m - len(q)) + list(q)
        big = max(abs(c) for c in p)
        for c, c2 in zip(p, q):
            worst = max(worst, abs(c2 - c) / (abs(c) if c != 0 else big))
    return float(worst)


def _roots(p: list[Fraction]) -> tuple[int, list]:
    """(k, roots) with p = s^k·q, roots of q at 60 digits."""
    k = 0
    p = list(p)
    while len(p) > 1 and p[0] == 0:
        p.pop(0)
    while len(p) > 1 and p[-1] == 0:
        p, k = p[:-1], k + 1
    if len(p) < 2:
        return k, []
    c = [_mp(x) for x in p]
    try:
        r = mpmath.polyroots(c, maxsteps=400, extraprec=4 * _DPS)
    except mpmath.libmp.libhyper.NoConvergence:
        r = mpmath.polyroots(c, maxsteps=2000, extraprec=10 * _DPS, error=False)
    return k, [mpmath.mpc(x) for x in r]


def _rebuild(lead: Fraction, k: int, roots: list) -> list[Fraction]:
    """lead·s^k·Π(s − r) in exact rationals; complex roots in conjugate pairs (Im > 0 kept)."""
    poly = [lead]

    def times(f: list[Fraction]) -> None:
        nonlocal poly
        out = [Fraction(0)] * (len(poly) + len(f) - 1)
        for i, a in enumerate(poly):
            for j, b in enumerate(f):
                out[i + j] += a * b
        poly = out

    for r in roots:
        if r.imag == 0:
            times([Fraction(1), -_frac(r.real)])
        elif r.imag > 0:
            times([Fraction(1), -2 * _frac(r.real), _frac(r.real) ** 2 + _frac(r.imag) ** 2])
    return poly + [Fraction(0)] * k


def _pair_up(roots: list) -> list:
    """Roots with complex ones as exact conjugates (the Im < 0 partner dropped, the Im > 0
    one kept; a root with |Im| below 1e-40 relative is real)."""
    out = []
    for r in roots:
        if abs(r.imag) <= mpf(10) ** -40 * abs(r):
            out.append(mpmath.mpc(r.real, 0))
        elif r.imag > 0:
            out.append(r)
    return out


def _real_residues(n: list[Fraction], d: list[Fraction], axis_zeros: list, kn: int,
                   pole_omegas: list) -> tuple[list[Fraction], int]:
    """Make the residue of n/d real at each jω-axis pole pair s² + w (w exact): add
    t·g to n with g = (d/(s² + w))·A, A the axis factors of n (kept, and g vanishes at
    every other axis pole, so their residues stay).  The residue n(jω)/(2jω·q(jω)) is
    real iff n ≡ K·s·q (mod s² + w) for a real K: with n ≡ α s + β, q ≡ γ s + δ and
    g ≡ γ' s + δ', s·q ≡ δ s − γ w, so t = −(αγw + βδ)/(γ'γw + δ'δ)."""
    s = sp.Symbol("s")
    N, D = sp.Poly(n, s, domain="QQ"), sp.Poly(d, s, domain="QQ")
    A = sp.Poly(s ** kn, s, domain="QQ")
    for z in axis_zeros:
        if z.imag > 0:
            A *= sp.Poly([1, 0, sp.Rational(_frac(z.imag) ** 2)], s, domain="QQ")
    fixed = 0
    for w in pole_omegas:
        f = sp.Poly([1, 0, sp.Rational(_frac(w) ** 2)], s, domain="QQ")
        q, r = sp.div(D, f)
        if not r.is_zero:
            continue
        al, be = _lin(sp.rem(N, f))
        gq, dq = _lin(sp.rem(q, f))
        w2 = f.all_coeffs()[2]
        tt, g = 0, None
        # g = q·A, or s·q·A when q·A's remainder is already along the real-residue
        # direction (no t can then help); the lower degree first, n's degree kept if possible
        for h in sorted((q * A, q * A * sp.Poly(s, s, domain="QQ")),
                        key=lambda h: (h.degree() > N.degree(), h.degree())):
            gg, dg = _lin(sp.rem(h, f))
            den = gg * gq * w2 + dg * dq
            if den != 0:
                tt, g = -(al * gq * w2 + be * dq) / den, h
                break
        if tt != 0:
            N = N + g * tt
            fixed += 1
    return [Fraction(int(c.p), int(c.q)) for c in map(sp.Rational, N.all_coeffs())], fixed


def _lin(p) -> tuple:
    c = p.all_coeffs()
    c = [sp.Rational(0)] * (2 - len(c)) + c
    return c[0], c[1]


def _project(n: list[Fraction], d: list[Fraction], tol: float, steps: list[str]):
    """Root projection (module text, step 1); returns the rebuilt (n, d)."""
    t = mpf(tol)
    kn, zn = _roots(n)
    kd, zd = _roots(d)
    zn, zd = _pair_up(zn), _pair_up(zd)
    cancelled, used = 0, set()
    for i, z in enumerate(zn):
        near = [(abs(z - p), j) for j, p in enumerate(zd) if j not in used
                and abs(z - p) <= t * abs(p) and (z.imag == 0) == (p.imag == 0)]
        if near:
            j = min(near)[1]
            used.add(j)
            zn[i] = zd[j] = (z + zd[j]) / 2
            cancelled += 1
    snapped = 0
    for roots in (zn, zd):
        for i, r in enumerate(roots):
            if r.real > -t * abs(r) and r != 0:
                # a root already on the axis (|Re| at 60-digit round-off) is not "moved"
                snapped += abs(r.real) > mpf(10) ** -40 * abs(r)
                roots[i] = mpmath.mpc(0, 0) if abs(r.imag) <= t * abs(r) else mpmath.mpc(0, r.imag)
    axis_poles = [r for r in zd if r.real == 0 and r != 0]
    if not cancelled and not snapped and not axis_poles:
        return None
    # a root moved to 0 joins the s^k factor
    kn += sum(1 for r in zn if r == 0)
    kd += sum(1 for r in zd if r == 0)
    n2 = _rebuild(n[0], kn, [r for r in zn if r != 0])
    d2 = _rebuild(d[0], kd, [r for r in zd if r != 0])
    fixed = 0
    if axis_poles:
        n2, fixed = _real_residues(n2, d2, [r for r in zn if r.real == 0], kn,
                                   [r.imag for r in axis_poles])
    if cancelled:
        steps.append(f"{cancelled} near-common pole–zero factor{'s' if cancelled > 1 else ''} "
                     f"(within {tol:g} relative) made common and cancelled")
    if snapped:
        steps.append(f"{snapped} root{'s' if snapped > 1 else ''} within {tol:g} of the jω axis "
                     "moved onto it")
    if fixed:
        steps.append(f"the residue{'s' if fixed > 1 else ''} at {fixed} jω-axis pole pair"
                     f"{'s' if fixed > 1 else ''} made real (numerator adjusted)")
    return n2, d2


def _lift(n: list[Fraction], d: list[Fraction], cert: Certificate, on_impedance: bool,
          tol: float):
    """Smallest ε found with n + ε·d (or d + ε·n) PR; None if none within 60 tries."""
    a, b = (d, n) if on_impedance else (n, d)
    if on_impedance:
        ci = certify(d, n) if any(n) else None
        m = None if ci is None else ci.min_real_part
    else:
        m = cert.min_real_part
    if m is None or not math.isfinite(m) or m >= 0:
        m = -0.0
    scale = max(abs(float(x)) for x in a) / max(abs(float(x)) for x in b)
    # a floor far below the tolerance, for a minimum that is a round-off zero
    eps = Fraction(-m) * (1 + Fraction(1, 10 ** 6)) + Fraction(scale) * Fraction(tol) / 1000
    pad = [Fraction(0)] * (len(b) - len(a))
    a = pad + list(a)
    b = [Fraction(0)] * (len(a) - len(b)) + list(b)
    for _ in range(60):
        a2 = [x + eps * y for x, y in zip(a, b)]
        nn, dd = (b, a2) if on_impedance else (a2, b)
        c = certify(nn, dd)
        if c.positive_real:
            return nn, dd, eps
        eps *= 2
    return None


def response_distance(n, d, n2, d2, points: int = 600) -> tuple[float, tuple[float, float]]:
    """max |T2 − T|/|T| on s = jω, ω log-spaced over the roots' range ± three decades
    (60-digit evaluation); returns (distance, (ω_lo, ω_hi))."""
    with mp.workdps(30):
        mags = [abs(r) for p in (n, d) for r in _roots(list(p))[1] if abs(r) > 0]
        lo = float(min(mags)) / 1e3 if mags else 1e-3
        hi = float(max(mags)) * 1e3 if mags else 1e3
        worst = 0.0
        for w in mpmath.linspace(mpmath.log10(lo), mpmath.log10(hi), points):
            s = mpmath.mpc(0, mpf(10) ** w)
            t = mpmath.polyval([_mp(c) for c in n], s) / mpmath.polyval([_mp(c) for c in d], s)
            t2 = mpmath.polyval([_mp(c) for c in n2], s) / mpmath.polyval([_mp(c) for c in d2], s)
            if t != 0:
                worst = max(worst, float(abs(t2 - t) / abs(t)))
    return worst, (lo, hi)


def nearest_pr(numerator: Sequence, denominator: Sequence, tolerance: float
               ) -> tuple[Repair | None, float]:
    """The nearest PR function found within ``tolerance`` (module text).

    Parameters
    ----------
    numerator, denominator : sequence of Fraction, int or float
        T(s) = n(s)/d(s) [N·s/m], highest power first (floats taken exactly).
    tolerance : float
        Largest relative coefficient change accepted (> 0, < 1).

    Returns
    -------
    (repair, best)
        ``repair`` is None when no candidate is PR within the tolerance; ``best`` is
        the smallest coefficient distance of a PR candidate found (``inf`` if none).
    """
    if not 0 < tolerance < 1:
        raise ValueError(f"tolerance must be in (0, 1), got {tolerance!r}")
    n = [Fraction(c) for c in numerator]
    d = [Fraction(c) for c in denominator]
    while len(n) > 1 and n[0] == 0:
        n.pop(0)
    while len(d) > 1 and d[0] == 0:
        d.pop(0)
    cands: list[tuple[float, list, list, list[str]]] = []
    with mp.workdps(_DPS):
        cert = certify(n, d)
        steps: list[str] = []
        proj = _project(n, d, tolerance, steps)
        bases = [(n, d, [], cert)]
        if proj is not None:
            bases.append((proj[0], proj[1], steps, certify(*proj)))
        for bn, bd, bsteps, bc in bases:
            if bc.positive_real:
                cands.append((coefficient_distance(n, d, bn, bd), bn, bd, bsteps))
                continue
            if bc.violated != "Re T(jω) ≥ 0":
                continue
            for imp in (False, True):
                got = _lift(bn, bd, bc, imp, tolerance)
                if got is not None:
                    nn, dd, eps = got
                    what = (f"series damper 1/ε added (1/T + ε, ε = {float(eps):.3g} m/(N·s))"
                            if imp else f"parallel damper ε added (T + ε, ε = {float(eps):.3g} N·s/m)")
                    pad_n = [Fraction(0)] * (len(nn) - len(n)) + n
                    pad_d = [Fraction(0)] * (len(dd) - len(d)) + d
                    cands.append((coefficient_distance(pad_n, pad_d, nn, dd), nn, dd, bsteps + [what]))
    if not cands:
        return None, math.inf
    # a near-common factor within the tolerance is cancelled even when T is PR as given:
    # the exact T then needs the pair realised to round-off, which no network of
    # double-valued elements reproduces
    cancel = [c for c in cands if c[0] <= tolerance and any("cancelled" in x for x in c[3])]
    dist, bn, bd, bsteps = min(cancel or cands, key=lambda c: c[0])
    if dist > tolerance:
        return None, dist
    pad_n = [Fraction(0)] * (len(bn) - len(n)) + n
    pad_d = [Fraction(0)] * (len(bd) - len(d)) + d
    resp, band = response_distance(pad_n, pad_d, bn, bd)
    return Repair(tuple(bn), tuple(bd), dist, resp, band, tuple(bsteps), certify(bn, bd)), dist
