"""Foster forms of lossless, damper–spring and damper–inerter functions.

Partial fractions of F (60 digits): F = K∞·s + Kc + K0/s + Σ K'·s/(s² + ω²)
+ Σ r/(s + σ).  *Foster I* expands the impedance 1/T (blocks in series),
*Foster II* the admittance T (branches in parallel).  When a real-pole residue
is negative the expansion of F/s is tried instead (F = s·G: terms r·s/(s + σ)).

Blocks, impedance side: K∞s → spring 1/K∞, Kc → damper 1/Kc, K0/s → inerter
1/K0, K's/(s²+ω²) → spring ω²/K' ∥ inerter 1/K', r/(s+σ) → damper σ/r ∥
inerter 1/r, r·s/(s+σ) → damper 1/r ∥ spring σ/r.  Admittance side: K∞s →
inerter K∞, Kc → damper Kc, K0/s → spring K0, K's/(s²+ω²) → spring K' —
inerter K'/ω², r/(s+σ) → damper r/σ — spring r, r·s/(s+σ) → damper r —
inerter r/σ.  (Cauer forms are the engine's ``cauer1``/``cauer2`` policies.)
"""
from __future__ import annotations

import mpmath
from mpmath import mp, mpf

from isd.synthesis.general import DPS, SynthesisFailure, _divmod, _eval, _roots, _trim, to_mpf
from isd.synthesis.network import Leaf, Parallel, Series, Tree

__all__ = ["foster"]

_TOL = mpf(10) ** -20


def _leaf(kind: str, v) -> Leaf:
    x = float(v)
    if not (x > 0 and x < float("inf")):
        raise SynthesisFailure(f"Foster form needs a {kind} of value {x!r}")
    return Leaf(kind, x)


def _expand(n: list, d: list):
    """(K∞, Kc, K0, [(ω², K')], [(σ, r)]) or None if a pole is off the axes."""
    n, d = _trim(n), _trim(d)
    kinf = mpf(0)
    q, rem = _divmod(n, d)
    q = _trim(q)
    if len(q) > 2:
        return None
    if len(q) == 2:
        kinf, kc = q
    else:
        kc = q[0]
    k0 = mpf(0)
    while d[-1] == 0:
        d = d[:-1]
        if d[-1] == 0:
            return None  # double pole at 0
        k0 = _eval(rem, 0) / _eval(d, 0)
        # remove K0/s: rem/(s·d) − K0/s = (rem − K0 d)/(s d)
        r = [a for a in rem]
        r = [mpf(0)] * (len(d) - len(r)) + r
        r = [a - k0 * b for a, b in zip(r, d)]
        rem = _trim(r[:-1] or [mpf(0)])
        break
    deriv = [c * (len(d) - 1 - i) for i, c in enumerate(d[:-1])]
    jw, real = [], []
    scale = max(abs(c) for c in d) * max(1, len(d))
    for p in _roots(d):
        slope = _eval(deriv, p)
        if abs(slope) <= _TOL * scale * max(1, abs(p)) ** (len(d) - 2):
            return None  # a repeated pole: no Foster form (its terms are simple poles)
        res = _eval(rem, p) / slope
        if abs(mpmath.re(p)) <= _TOL * abs(p) and mpmath.im(p) > 0:
            jw.append((mpmath.im(p) ** 2, 2 * mpmath.re(res)))
        elif abs(mpmath.im(p)) <= _TOL * abs(p) and mpmath.re(p) < 0:
            real.append((-mpmath.re(p), mpmath.re(res)))
        elif mpmath.im(p) < 0 and abs(mpmath.re(p)) <= _TOL * abs(p):
            continue
        else:
            return None
    return kinf, kc, k0, jw, real


def _blocks(terms, adm: bool, times_s: bool) -> list[Tree]:
    kinf, kc, k0, jw, real = terms
    out: list[Tree] = []
    if times_s:  # F = s·G: G's K∞ → F's s²?  not realisable; G's Kc → s term; G's K0 → constant
        if kinf != 0 or jw:
            raise SynthesisFailure("not a damper–spring/damper–inerter function")
        kinf, kc, k0 = kc, k0, mpf(0)
    if kinf:
        out.append(_leaf("inerter", kinf) if adm else _leaf("spring", 1 / kinf))
    if abs(kc) > 0:
        out.append(_leaf("damper", kc if adm else 1 / kc))
    if k0:
        out.append(_leaf("spring", k0) if adm else _leaf("inerter", 1 / k0))
    for w2, K in jw:
        out.append(Series((_leaf("spring", K), _leaf("inerter", K / w2))) if adm
                   else Parallel((_leaf("spring", w2 / K), _leaf("inerter", 1 / K))))
    for sig, r in real:
        if not times_s:
            out.append(Series((_leaf("damper", r / sig), _leaf("spring", r))) if adm
                       else Parallel((_leaf("damper", sig / r), _leaf("inerter", 1 / r))))
        else:
            out.append(Series((_leaf("damper", r), _leaf("inerter", r / sig))) if adm
                       else Parallel((_leaf("damper", 1 / r), _leaf("spring", sig / r))))
    return out


def foster(num, den, admittance: bool) -> Tree:
    """Foster form of F = num/den: admittance=True → Foster II of T (parallel
    branches), False → Foster I of the impedance (series blocks).

    Raises
    ------
    SynthesisFailure
        If F is not lossless, damper–spring or damper–inerter (a pole off the
        axes or a negative residue in both expansions).
    """
    with mp.workdps(DPS):
        n = _trim([to_mpf(c) for c in num])
        d = _trim([to_mpf(c) for c in den])
        last: Exception | None = None
        for times_s in (False, True):
            nn, dd = (n, d) if not times_s else (n, d + [mpf(0)])
            terms = _expand(nn, dd)
            if terms is None:
                last = SynthesisFailure("a pole off the real and imaginary axes, or a repeated pole (Foster terms are simple poles)")
                continue
            try:
                parts = _blocks(terms, admittance, times_s)
            except SynthesisFailure as exc:
                last = exc
                continue
            if parts:
                return parts[0] if len(parts) == 1 else (Parallel(tuple(parts)) if admittance
                                                         else Series(tuple(parts)))
        raise SynthesisFailure(f"no Foster form: {last}")
