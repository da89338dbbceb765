"""Synthesis of any positive-real function: Foster preamble, extraction, Bott–Duffin.

The function is handled alternately as an admittance Y (elements in parallel)
and an impedance Z = 1/Y (elements in series), in 60-digit arithmetic
(mpmath), with every zero that a step creates imposed exactly:

1. *Preamble* (Foster): a pole at s = ∞, at s = 0 or a pair at ±jω0 is removed
   as one element or a spring–inerter pair.  Admittance side: pole at ∞ →
   inerter b = K, at 0 → spring k = K, K·s/(s² + ω0²) → spring k = K in series
   with inerter b = K/ω0².  Impedance side: pole at ∞ → spring k = 1/K, at 0 →
   inerter b = 1/K, K·s/(s² + ω0²) → spring k = ω0²/K ∥ inerter b = 1/K.
   A zero on the axis (or at 0, ∞) sends the function to the other side.
2. *Extraction*: if min Re F(jω) is at ω = 0 or ∞, that end value is a damper
   (parallel on the admittance side, series on the impedance side) and F − F(end)
   gets an exact zero there; if instead Re(1/F) has its minimum at an end, the
   other side is taken.  This realises every regular function without a
   transformer or a bridge (for biquadratics: the five-element networks).
3. *Bott–Duffin* (Bott & Duffin 1949, via Richards' theorem): otherwise the
   interior minimum m at ω0 is removed as a damper, leaving a minimum impedance
   Z with Z(jω0) = jX.  For X > 0 (X < 0) choose k > 0 with Z(k) = k·X/ω0
   (Z(k) = −1/(k·ω0·X... i.e. Z(k)·k·C0 = 1, C0 = −1/(ω0 X)), so that
   R(s) = (k Z(s) − s Z(k))/(k Z(k) − s Z(s)) (PR, the factor s − k cancelled)
   has a zero (pole) at ±jω0, and
   Z = [Z(k)·R ∥ inerter 1/(k Z(k))] — [spring k/Z(k) ∥ Z(k)/R];
   both branches lose two degrees in the next preamble.  Series–parallel, no
   transformer; a biquadratic takes 8 elements (+1 damper for m > 0).

``policy`` "cauer1"/"cauer2" always extracts at ω = ∞/0 (continued fractions,
the Cauer forms for lossless, damper–spring and damper–inerter functions).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

import mpmath
from mpmath import mp, mpf

from isd.errors import IsdError
from isd.synthesis.network import Leaf, Parallel, Series, Tree, combine

__all__ = ["SynthesisFailure", "realise", "EngineStats", "to_mpf"]

DPS = 60
_AXIS_TOL = mpf(10) ** -11  # |Re r|/|r| below which a root is taken as on the jω axis: float
# input resolves structure only to ~1e-16, so nearer roots are round-off of an axis pair
_END_TOL = mpf(10) ** -10   # relative slack for "the minimum is at an end" and for cancellation
_MAX_STEPS = 400
_ZERO_TOL = mpf(10) ** -45


class SynthesisFailure(IsdError, ArithmeticError):
    """The procedure met a value it cannot realise (non-PR input or round-off)."""


@dataclass
class EngineStats:
    """Counts of what the engine did (mutable, owned by one call)."""

    bott_duffin: int = 0
    steps: int = 0
    notes: list[str] = field(default_factory=list)


# --------------------------------------------------------------------------- polynomials
def to_mpf(c):
    """A coefficient (float, int or Fraction) as an mpf at the working precision (a
    Fraction is divided in DPS digits, not rounded to a double first)."""
    if isinstance(c, Fraction):
        return mpf(c.numerator) / c.denominator
    return mpf(c) if isinstance(c, int) else mpf(float(c))


def _trim(p: list) -> list:
    i = 0
    while i < len(p) - 1 and p[i] == 0:
        i += 1
    return p[i:]


def _clean(p: list) -> list:
    """Coefficients below 1e-45 of the largest are round-off of an exact zero (60-digit
    work on double-precision input): set them to zero, so structural zeros are seen."""
    big = max(abs(c) for c in p)
    return _trim([c if abs(c) > _ZERO_TOL * big else mpf(0) for c in p])


def _zero(p: list) -> bool:
    return all(c == 0 for c in p)


def _add(p: list, q: list, trim: bool = True) -> list:
    n = max(len(p), len(q))
    p = [mpf(0)] * (n - len(p)) + p
    q = [mpf(0)] * (n - len(q)) + q
    out = [a + b for a, b in zip(p, q)]
    return _trim(out) if trim else out


def _minus(p: list, q: list) -> list:
    """p − q (aligned, untrimmed) with cancellation to round-off set to exactly zero:
    |p_i − q_i| ≤ 1e-10·(|p_i| + |q_i|) is noise of double-precision input (amplified by
    earlier cancellations), and an
    extraction decided within that slack must leave the exact zero it implies."""
    n = max(len(p), len(q))
    p = [mpf(0)] * (n - len(p)) + p
    q = [mpf(0)] * (n - len(q)) + q
    return [mpf(0) if abs(a - b) <= _END_TOL * (abs(a) + abs(b)) else a - b for a, b in zip(p, q)]


def _scale(p: list, c) -> list:
    return [c * a for a in p]


def _mul(p: list, q: list) -> list:
    out = [mpf(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            out[i + j] += a * b
    return _trim(out)


def _divmod(p: list, q: list) -> tuple[list, list]:
    p = list(p)
    if len(p) < len(q):
        return [mpf(0)], p
    out = []
    for i in range(len(p) - len(q) + 1):
        c = p[i] / q[0]
        out.append(c)
        for j, b in enumerate(q):
            p[i + j] -= c * b
    return out, _trim(p[len(out):]) if len(p) > len(out) else [mpf(0)]


def _quo(p: list, q: list) -> list:
    """p/q for q known to divide p (the remainder is round-off and dropped)."""
    return _trim(_divmod(p, q)[0])


def _eval(p: list, x):
    acc = 0
    for c in p:
        acc = acc * x + c
    return acc


def _roots(p: list) -> list:
    p = _trim(p)
    if len(p) < 2:
        return []
    try:
        return list(mpmath.polyroots(p, maxsteps=400, extraprec=4 * DPS))
    except mpmath.libmp.libhyper.NoConvergence:
        return list(mpmath.polyroots(p, maxsteps=2000, extraprec=10 * DPS, error=False))


def _mirror(p: list) -> list:
    n = len(p) - 1
    return [c * (-1) ** (n - i) for i, c in enumerate(p)]


def _in_x(e: list) -> list:
    """Even polynomial in s → polynomial in x = ω² (s = jω)."""
    c = e[::-1]
    return _trim([c[2 * i] * (-1) ** i for i in range(len(c) // 2 + 1) if 2 * i < len(c)][::-1]
                 or [mpf(0)])


def _re_parts(n: list, d: list) -> tuple[list, list]:
    """P(x), Q(x) with Re(n/d)(jω) = P(ω²)/Q(ω²)."""
    ev = _scale(_add(_mul(n, _mirror(d)), _mul(_mirror(n), d)), mpf(1) / 2)
    return _in_x(ev), _in_x(_mul(d, _mirror(d)))


def _deriv(p: list) -> list:
    n = len(p) - 1
    return _trim([c * (n - i) for i, c in enumerate(p[:-1])]) if n > 0 else [mpf(0)]


def _interior_min(n: list, d: list) -> tuple[object, object] | None:
    """(min value, x = ω²) of Re F(jω) over critical points x > 0, or None."""
    P, Q = _re_parts(n, d)
    W = _add(_mul(_deriv(P), Q), _scale(_mul(P, _deriv(Q)), -1))
    best = None
    for r in _roots(W):
        if abs(mpmath.im(r)) <= mpf(10) ** -20 * max(1, abs(r)) and mpmath.re(r) > 0:
            x = mpmath.re(r)
            qx = _eval(Q, x)
            if qx != 0:
                v = _eval(P, x) / qx
                if best is None or v < best[0]:
                    best = (v, x)
    return best


def _axis_roots(p: list) -> list:
    """ω0 > 0 of root pairs ±jω0 of p."""
    out = []
    for r in _roots(p):
        if mpmath.im(r) > 0 and abs(mpmath.re(r)) <= _AXIS_TOL * abs(r):
            out.append(mpmath.im(r))
    return out


# --------------------------------------------------------------------------- elements
def _leaf(kind: str, value) -> Leaf:
    v = float(value)
    if not (v > 0 and v < float("inf")):
        raise SynthesisFailure(f"{kind} value {v!r} is not positive and finite")
    return Leaf(kind, v)


def _pole_inf(K, adm: bool) -> Tree:
    return _leaf("inerter", K) if adm else _leaf("spring", 1 / K)


def _pole_zero(K, adm: bool) -> Tree:
    return _leaf("spring", K) if adm else _leaf("inerter", 1 / K)


def _pole_jw(K, w2, adm: bool) -> Tree:
    if adm:
        return Series((_leaf("spring", K), _leaf("inerter", K / w2)))
    return Parallel((_leaf("spring", w2 / K), _leaf("inerter", 1 / K)))


def _damper(g, adm: bool) -> Tree:
    return _leaf("damper", g if adm else 1 / g)


# --------------------------------------------------------------------------- the engine
def realise(num, den, admittance: bool = True, policy: str = "auto",
            stats: EngineStats | None = None) -> Tree:
    """Realise a PR function as a series–parallel tree.

    Parameters
    ----------
    num, den : sequence of float
        Coefficients, highest power first, of the admittance (``admittance=True``)
        or impedance.
    policy : {"auto", "cauer1", "cauer2"}
        Extraction policy (see the module text).
    stats : EngineStats, optional
        Filled with the number of Bott–Duffin steps.

    Raises
    ------
    SynthesisFailure
        If a step produces a non-positive element (the input is not PR, or the
        policy does not apply to it).
    """
    stats = stats if stats is not None else EngineStats()
    with mp.workdps(DPS):
        n = _trim([to_mpf(c) for c in num])
        d = _trim([to_mpf(c) for c in den])
        t = _realise(n, d, admittance, policy, stats)
    if t is None:
        raise SynthesisFailure("nothing to realise (zero function)")
    return t


def _realise(n: list, d: list, adm: bool, policy: str, st: EngineStats) -> Tree | None:
    parts: list[Tree] = []

    def done(extra: Tree | None = None) -> Tree | None:
        return combine(parts + ([extra] if extra is not None else []), adm)

    while True:
        st.steps += 1
        if st.steps > _MAX_STEPS:
            raise SynthesisFailure("no progress (step limit)")
        n, d = _trim(n), _trim(d)
        if _zero(n):
            return done()
        if _zero(d):
            raise SynthesisFailure("division by a zero polynomial")
        while n[-1] == 0 and d[-1] == 0 and len(n) > 1 and len(d) > 1:
            n, d = n[:-1], d[:-1]
        lead = d[0]
        n, d = _clean(_scale(n, 1 / lead)), _clean(_scale(d, 1 / lead))
        if _zero(n):
            return done()
        dn, dd = len(n) - 1, len(d) - 1
        if dn == 0 and dd == 0:
            return done(_damper(n[0], adm))
        if dn > dd + 1:
            raise SynthesisFailure("multiple pole at infinity")
        if dn == dd + 1:  # pole at infinity
            K = n[0]
            if not K > 0:
                raise SynthesisFailure("negative residue at infinity")
            parts.append(_pole_inf(K, adm))
            n = _trim(_minus(n, _mul([K, mpf(0)], d))[1:] or [mpf(0)])
            if policy == "cauer1":  # a ladder: the next element is on the other side
                return done(None if _zero(n) else _realise(d, n, not adm, policy, st))
            continue
        if d[-1] == 0:  # pole at zero
            q = d[:-1]
            K = n[-1] / q[-1]
            if not K > 0:
                raise SynthesisFailure("negative residue at s = 0")
            parts.append(_pole_zero(K, adm))
            r = _minus(n, _scale(q, K))
            r[-1] = mpf(0)
            n, d = (r[:-1] if len(r) > 1 else [mpf(0)]), q
            if policy == "cauer2":
                return done(None if _zero(n) else _realise(d, n, not adm, policy, st))
            continue
        jw = _axis_roots(d)
        if jw:  # pole pair at ±jω0
            w2 = jw[0] ** 2
            q = _quo(d, [mpf(1), mpf(0), w2])
            s0 = mpmath.mpc(0, jw[0])
            K = mpmath.re(_eval(n, s0) / (s0 * _eval(q, s0)))
            if not K > 0:
                raise SynthesisFailure("negative residue on the jω axis")
            parts.append(_pole_jw(K, w2, adm))
            n, d = _quo(_trim(_minus(n, _mul([K, mpf(0)], q))), [mpf(1), mpf(0), w2]), q
            continue
        if dn < dd or n[-1] == 0 or _axis_roots(n):  # a zero on the axis: the other side
            return done(_realise(d, n, not adm, policy, st))
        f0, finf = n[-1] / d[-1], n[0] / d[0]
        if policy == "cauer1" or policy == "cauer2":
            at_inf = policy == "cauer1"
            if (finf > f0) if at_inf else (f0 > finf):  # that end is not the minimum here
                return done(_realise(d, n, not adm, policy, st))
        else:
            end = min(f0, finf)
            inner = _interior_min(n, d)
            if inner is None or inner[0] >= end * (1 - _END_TOL):
                at_inf = finf <= f0
            else:
                other = _interior_min(d, n)
                if other is None or other[0] >= min(d[-1] / n[-1], d[0] / n[0]) * (1 - _END_TOL):
                    return done(_realise(d, n, not adm, policy, st))
                m, x0 = inner
                if m > end * _END_TOL:
                    parts.append(_damper(m, adm))
                    n = _add(n, _scale(d, -m))
                st.bott_duffin += 1
                z = (d, n) if adm else (n, d)
                return done(_bott_duffin(z[0], z[1], mpmath.sqrt(x0), policy, st))
        g = finf if at_inf else f0
        if not g > 0:
            raise SynthesisFailure(f"non-positive damper at ω = {'∞' if at_inf else 0}")
        parts.append(_damper(g, adm))
        r = _minus(n, _scale(d, g))
        if at_inf:
            r[0] = mpf(0)
        else:
            r[-1] = mpf(0)
        n = _trim(r)


def _bott_duffin(zn: list, zd: list, w0, policy: str, st: EngineStats) -> Tree:
    """One Bott–Duffin cycle on a minimum impedance zn/zd with Re Z(jω0) = 0."""
    s0 = mpmath.mpc(0, w0)
    X = mpmath.im(_eval(zn, s0) / _eval(zd, s0))
    if X == 0:
        raise SynthesisFailure("minimum impedance with Z(jω0) = 0")
    if X > 0:
        g = _add(zn, _scale(_mul([X / w0, mpf(0)], zd), -1))       # Z(k) = k·L0
    else:
        g = _add(_mul([-1 / (w0 * X), mpf(0)], zn), _scale(zd, -1))  # k·C0·Z(k) = 1
    ks = [mpmath.re(r) for r in _roots(g)
          if abs(mpmath.im(r)) <= mpf(10) ** -20 * abs(r) and mpmath.re(r) > 0]
    if not ks:
        raise SynthesisFailure("no positive k for the Bott–Duffin cycle")
    k = min(ks, key=lambda v: abs(mpmath.log(v / w0)))  # the best-scaled choice
    zk = _eval(zn, k) / _eval(zd, k)
    rn = _add(_scale(zn, k), _scale(_mul([zk, mpf(0)], zd), -1))
    rd = _add(_scale(zd, k * zk), _scale(_mul([mpf(1), mpf(0)], zn), -1))
    rn, rd = _quo(rn, [mpf(1), -k]), _quo(rd, [mpf(1), -k])  # Richards: s − k cancels
    a = _realise(_scale(rn, zk), rd, False, policy, st)       # impedance Z(k)·R
    b = _realise(_scale(rd, zk), rn, False, policy, st)       # impedance Z(k)/R
    left = Parallel((a, _leaf("inerter", 1 / (k * zk))))
    right = Parallel((_leaf("spring", k / zk), b))
    return Series((left, right))
