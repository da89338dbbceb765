"""Exact positive-real (PR) tests of a rational admittance T(s) = n(s)/d(s).

A mechanical admittance T(s) [N·s/m] (force F = T(s)·v for the relative
velocity v) is realisable by springs, dampers and inerters iff it is positive
real.  Every decision here is made on exact rationals (the binary value of each
float coefficient), never by sampling frequencies:

* common factors of n and d are cancelled exactly (gcd over Q);
* pole and zero locations: the axis factor gcd(p(s), p(−s)) holds every
  jω-axis root; the rest must be strictly Hurwitz (exact Routh array), the axis
  factor must have all its roots on the axis (exact real roots of its even part
  in y = s²) and be square-free (simple jω poles and zeros);
* residues of jω-axis poles: exact at s = 0 and ∞, by high-precision evaluation
  at the exact algebraic root elsewhere;
* Re T(jω) ≥ 0 for all ω: the even part of n(s)d(−s) is a polynomial P(x) in
  x = ω², and P ≥ 0 on [0, ∞) iff its leading coefficient is positive and its
  odd-multiplicity factors have no root in (0, ∞) (Sturm counting);
* biquadratics: the study's Formula 11, all A, B ≥ 0 and
  A1·B1 ≥ (√(A2·B0) − √(A0·B2))², decided without square roots;
* regularity (Jiang & Smith, IEEE TAC 2011): the minimum of Re T(jω) over ω is
  at ω = 0 or ω = ∞, i.e. P(x) − m·Q(x) ≥ 0 on [0, ∞) with Q = |d(jω)|² and
  m = min(Re T(0), Re T(∞)).  Jiang and Smith call T regular when this holds for
  T or for 1/T; both flags are reported.

Margins (the minimum of Re T(jω) and where it is) are computed numerically from
the critical points and reported for information only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

import numpy as np
import sympy as sp

from isd.synthesis.pr_text import fmt_complex, fmt_num, formula11, json_value

__all__ = ["Condition", "Certificate", "certify", "formula11", "coefficients",
           "strictly_hurwitz"]

_S = sp.Symbol("s")
_X = sp.Symbol("x")


@dataclass(frozen=True)
class Condition:
    """One PR condition: its name, whether it holds, a human-readable detail and
    an optional numeric margin (≥ 0 when it holds)."""

    name: str
    holds: bool
    detail: str = ""
    margin: float | None = None


@dataclass(frozen=True)
class Certificate:
    """The outcome of :func:`certify` for T(s) = n(s)/d(s) (admittance, N·s/m).

    Attributes
    ----------
    numerator, denominator : tuple of float
        The coefficients as given, highest power first.
    reduced_numerator, reduced_denominator : tuple of float
        After exact cancellation of common factors, leading denominator
        coefficient positive.
    positive_real : bool
        All conditions hold.
    conditions : tuple of Condition
        Every condition checked, in order.
    violated : str or None
        Name of the first violated condition.
    reason : str or None
        What is wrong, with the witness.
    witness_omega : float or None
        A frequency ω [rad/s] where Re T(jω) < 0 (Re condition violated).
    witness_value : float or None
        Re T(jω) there [N·s/m].
    witness_root : complex or None
        An offending pole or zero [1/s] (root-location condition violated).
    min_real_part : float
        min over ω ≥ 0 of Re T(jω) [N·s/m] (numeric margin).
    omega_at_min : float
        Where it is attained [rad/s] (``inf`` for ω → ∞).
    lossless : bool
        Re T(jω) ≡ 0 (springs and inerters only).
    jw_poles : tuple of float
        ω ≥ 0 [rad/s] of the jω-axis poles (``inf`` for a pole at s = ∞).
    formula11, formula11_margin : bool or None, float or None
        Study's Formula 11 (reduced degree ≤ 2 only): all coefficients ≥ 0 and
        A1·B1 ≥ (√(A2B0) − √(A0B2))²; margin = A1·B1 − (√(A2B0) − √(A0B2))².
    regular, regular_admittance, regular_impedance : bool or None
        min Re T(jω) at ω ∈ {0, ∞} (admittance), the same for 1/T (impedance),
        and their disjunction (Jiang–Smith); None when T is not PR.  A lossless T
        (Re T(jω) ≡ 0, and so Re 1/T) is regular: the minimum is reached everywhere.
    regular_margin : float or None
        min_ω Re T(jω) − min(Re T(0), Re T(∞)) [N·s/m] (0 when regular, < 0 if
        the minimum is inside).
    exact_numerator, exact_denominator : tuple of Fraction
        The reduced coefficients exactly (the same scaling as the float ones).
    """

    numerator: tuple[float, ...]
    denominator: tuple[float, ...]
    reduced_numerator: tuple[float, ...]
    reduced_denominator: tuple[float, ...]
    positive_real: bool
    conditions: tuple[Condition, ...]
    violated: str | None = None
    reason: str | None = None
    witness_omega: float | None = None
    witness_value: float | None = None
    witness_root: complex | None = None
    min_real_part: float = math.nan
    omega_at_min: float = math.nan
    lossless: bool = False
    jw_poles: tuple[float, ...] = ()
    formula11: bool | None = None
    formula11_margin: float | None = None
    regular: bool | None = None
    regular_admittance: bool | None = None
    regular_impedance: bool | None = None
    regular_margin: float | None = None
    exact_numerator: tuple[Fraction, ...] = ()
    exact_denominator: tuple[Fraction, ...] = ()

    def condition(self, name: str) -> Condition:
        """The condition called ``name`` (``KeyError`` listing the names)."""
        for c in self.conditions:
            if c.name == name:
                return c
        raise KeyError(f"no condition '{name}' (have: {', '.join(c.name for c in self.conditions)})")

    def to_dict(self) -> dict:
        """JSON-ready dictionary (complex as [re, im], exact rationals as "p/q" text,
        infinities as "∞", a missing or NaN value as null)."""
        j = json_value
        out = {k: j(getattr(self, k)) for k in self.__dataclass_fields__ if k != "conditions"}
        out["conditions"] = [{"name": c.name, "holds": c.holds, "detail": c.detail,
                              "margin": j(c.margin)} for c in self.conditions]
        return out

    def to_csv(self, path) -> None:
        """``condition,holds,margin,detail``, one row per condition (margin [N·s/m] or empty)."""
        from analog.results import write_csv_atomic
        margins = ["" if c.margin is None or not math.isfinite(c.margin) else f"{c.margin:.17g}"
                   for c in self.conditions]
        write_csv_atomic(path, ["condition", "holds", "margin", "detail"],
                         [[c.name for c in self.conditions],
                          [str(c.holds).lower() for c in self.conditions], margins,
                          [c.detail for c in self.conditions]])

    def plot(self, ax=None):
        """Re T(jω) [N·s/m] against ω [rad/s], its minimum marked (matplotlib, lazily)."""
        from isd.plotting import plot_certificate
        return plot_certificate(self, ax=ax)

    def to_text(self) -> str:
        """One line per condition, then the verdict."""
        lines = [f"  [{'ok' if c.holds else 'FAIL'}] {c.name}: {c.detail}" for c in self.conditions]
        if self.positive_real:
            verdict = "positive-real"
            if self.regular is not None:
                verdict += ", regular" if self.regular else ", not regular"
        else:
            verdict = f"NOT positive-real: {self.violated}: {self.reason}"
        return "\n".join(lines + [verdict])


# --------------------------------------------------------------------------- helpers
def coefficients(values: Sequence[float], what: str = "coefficients") -> tuple[float, ...]:
    """Validate polynomial coefficients (highest power first): finite real numbers,
    leading zeros stripped; ``ValueError`` naming ``what`` otherwise.  Integers and
    :class:`fractions.Fraction` values stay exact (any size); others become floats."""
    values = list(values) if not isinstance(values, (str, bytes)) else values
    if any(isinstance(v, bool) for v in values):
        raise ValueError(f"{what}: booleans are not coefficients")
    try:
        out = [v if isinstance(v, (int, Fraction)) else float(v) for v in values]
    except (TypeError, ValueError):
        raise ValueError(f"{what}: expected a list of numbers") from None
    if not out:
        raise ValueError(f"{what}: empty")
    if not all(math.isfinite(v) for v in out if isinstance(v, float)):
        raise ValueError(f"{what}: every coefficient must be finite")
    while len(out) > 1 and out[0] == 0.0:
        out.pop(0)
    return tuple(out)


def _poly(coeffs: Sequence[float], var: sp.Symbol = _S) -> sp.Poly:
    return sp.Poly([sp.Rational(c) for c in coeffs], var, domain="QQ")


def _fractions(p: sp.Poly) -> list[Fraction]:
    return [Fraction(int(c.p), int(c.q)) for c in map(sp.Rational, p.all_coeffs())]


def _floats(p: sp.Poly) -> tuple[float, ...]:
    return tuple(float(c) for c in p.all_coeffs())


def _mirror(p: sp.Poly) -> sp.Poly:
    """p(−s)."""
    c = p.all_coeffs()
    n = len(c) - 1
    return sp.Poly([a * (-1) ** (n - i) for i, a in enumerate(c)], p.gen, domain="QQ")


def _in_x(even: sp.Poly) -> sp.Poly:
    """An even polynomial E(s) written in x = ω² with s = jω: E(jω) = P(ω²)."""
    c = even.all_coeffs()[::-1]  # ascending powers of s
    return sp.Poly([c[2 * i] * (-1) ** i for i in range(len(c) // 2 + 1) if 2 * i < len(c)][::-1]
                   or [0], _X, domain="QQ")


def _even_part(a: sp.Poly, b: sp.Poly) -> sp.Poly:
    """Even part of a(s)·b(−s): its value at s = jω is Re[a(jω)·conj(b(jω))]."""
    return ((a * _mirror(b) + _mirror(a) * b) * sp.Rational(1, 2)).set_domain("QQ")


def strictly_hurwitz(p: sp.Poly) -> bool:
    """Exact Routh test: True iff p is strictly Hurwitz (all first-column entries
    non-zero with one sign)."""
    c = [Fraction(int(x.p), int(x.q)) for x in map(sp.Rational, p.all_coeffs())]
    if len(c) <= 1:
        return True
    rows = [c[0::2], c[1::2]]
    while len(rows[-1]) < len(rows[-2]):
        rows[-1].append(Fraction(0))
    sign = c[0] > 0
    for _ in range(len(c) - 2):
        a, b = rows[-2], rows[-1]
        if b[0] == 0 or (b[0] > 0) != sign:
            return False
        new = [(b[0] * a[i + 1] - a[0] * b[i + 1]) / b[0] for i in range(len(a) - 1)]
        rows.append(new + [Fraction(0)] * (len(b) - len(new)))
    last = rows[-1][0]
    return last != 0 and (last > 0) == sign


def _max_real_root(p: sp.Poly) -> complex | None:
    c = np.array(_floats(p))
    if len(c) < 2:
        return None
    r = np.roots(c)
    return complex(r[np.argmax(r.real)]) if len(r) else None


def _axis_split(p: sp.Poly) -> tuple[sp.Poly, sp.Poly]:
    """(axis factor a, rest h) with p = a·h: a = gcd(p(s), p(−s))."""
    a = sp.gcd(p, _mirror(p))
    return a, sp.quo(p, a)


def _locate(p: sp.Poly, what: str) -> tuple[str | None, complex | None, list[float], bool]:
    """Root location of p: (failure text or None, offending root, ω ≥ 0 of the
    jω-axis roots, all axis roots simple)."""
    a, h = _axis_split(p)
    if not strictly_hurwitz(h):
        r = _max_real_root(h)
        return f"{what} has a root in the right half-plane (s = {_fmt_c(r)})", r, [], True
    c = a.all_coeffs()[::-1]
    odd = a.degree() % 2 == 1
    if odd:  # a = s·(even)
        c = c[1:]
    u = sp.Poly([c[2 * i] for i in range(len(c) // 2 + 1) if 2 * i < len(c)][::-1] or [1],
                _X, domain="QQ")  # a(s) = s^odd · u(s²)
    roots = sp.real_roots(u) if u.degree() > 0 else []
    nonpos = [y for y in roots if y <= 0]
    if len(nonpos) < u.degree() or any(y > 0 for y in roots):
        r = _max_real_root(a)
        return f"{what} has a root in the right half-plane (s = {_fmt_c(r)})", r, [], True
    omegas = sorted({0.0 if y == 0 else float(sp.sqrt(-y).evalf(30)) for y in nonpos}
                    | ({0.0} if odd else set()))
    simple = sp.degree(sp.gcd(a, a.diff(_S))) == 0
    return None, None, omegas, simple


_fmt_c = fmt_complex


def _nonneg(p: sp.Poly) -> bool:
    """Exact: p(x) ≥ 0 for every x ≥ 0."""
    if p.is_zero:
        return True
    if p.LC() < 0:
        return False
    _, factors = sp.sqf_list(p)
    for f, mult in factors:
        if mult % 2 == 1 and f.degree() > 0:
            n = f.count_roots(0, None) - (1 if f.eval(0) == 0 else 0)
            if n > 0:
                return False
    return True


def _negative_point(p: sp.Poly) -> sp.Rational | None:
    """An exact rational x > 0 with p(x) < 0 (p not non-negative on [0, ∞))."""
    sqf = sp.sqf_part(p)
    # exact real roots evaluated to 60 digits separate any two roots of a float-born p
    xs = sorted({sp.Rational(str(sp.N(r, 60))) for r in sp.real_roots(sqf) if r >= 0}) \
        if sqf.degree() > 0 else []
    cands = [(a + b) / 2 for a, b in zip(xs, xs[1:])]
    if xs:
        cands += [xs[0] / 2, 2 * xs[-1] + 1]
    cands.append(sp.Rational(1))
    neg = [x for x in cands if x > 0 and p.eval(x) < 0]
    return min(neg, key=lambda x: float(p.eval(x))) if neg else None


def _critical_min(p: sp.Poly, q: sp.Poly) -> tuple[float, float]:
    """Numeric min over x ≥ 0 of p(x)/q(x) and ω = √x there (``inf`` at the end)."""
    pf, qf = np.array(_floats(p)), np.array(_floats(q))
    def r(x: float) -> float:
        return float(np.polyval(pf, x) / np.polyval(qf, x))
    dp, dq = p.degree(), q.degree()
    end = (float(p.LC() / q.LC()) if dp == dq else 0.0 if dp < dq else math.inf)
    best = (end, math.inf)
    q0 = np.polyval(qf, 0.0)
    if q0 != 0:
        best = min(best, (r(0.0), 0.0))
    w = (p.diff(_X) * q - p * q.diff(_X))
    if not w.is_zero and w.degree() > 0:
        for z in np.roots(np.array(_floats(w))):
            if abs(z.imag) <= 1e-9 * max(1.0, abs(z)) and z.real > 0 and np.polyval(qf, z.real) != 0:
                best = min(best, (r(z.real), math.sqrt(z.real)))
    return best[0], best[1]


def _ends(p: sp.Poly, q: sp.Poly) -> sp.Rational:
    """min(R(0), R(∞)) of R = p/q (exact; q has no root at 0 after reduction)."""
    g = sp.gcd(p, q)
    p, q = sp.quo(p, g), sp.quo(q, g)
    r0 = p.eval(0) / q.eval(0) if q.eval(0) != 0 else sp.oo
    rinf = (p.LC() / q.LC() if p.degree() == q.degree()
            else sp.Rational(0) if p.degree() < q.degree() else sp.oo)
    return min(r0, rinf)


def _reduced(numerator, denominator):
    """The validated coefficients and the exact n, d with common factors cancelled and
    d's leading coefficient positive."""
    num = coefficients(numerator, "numerator")
    den = coefficients(denominator, "denominator")
    if den == (0.0,):
        raise ValueError("denominator: identically zero")
    if num == (0.0,):
        raise ValueError("numerator: identically zero (T ≡ 0 needs no network)")
    n, d = _poly(num), _poly(den)
    g = sp.gcd(n, d)
    n, d = sp.quo(n, g), sp.quo(d, g)
    if d.LC() < 0:
        n, d = -n, -d
    return num, den, n, d


# --------------------------------------------------------------------------- the test
def certify(numerator: Sequence[float], denominator: Sequence[float]) -> Certificate:
    """Decide exactly whether T(s) = n(s)/d(s) is positive real.

    Parameters
    ----------
    numerator, denominator : sequence of float, int or Fraction
        Coefficients, highest power first (any degree; ≤ 8 is quick); floats are
        taken at their exact binary values, integers and fractions exactly.

    Returns
    -------
    Certificate
        Which conditions hold, margins, and for a failure the violated condition
        with a witness frequency or root.

    Raises
    ------
    ValueError
        Non-finite coefficients, a zero denominator or a zero numerator.
    """
    num, den, n, d = _reduced(numerator, denominator)
    top = max(abs(c) for c in d.all_coeffs())
    if not 1e-150 < top < 1e150:  # an exact common scale (T unchanged): float margins stay finite
        n, d = n.quo_ground(top), d.quo_ground(top)
    conds: list[Condition] = []
    fail: dict = {}

    def check(name: str, holds: bool, detail: str, margin: float | None = None, **why) -> None:
        conds.append(Condition(name, bool(holds), detail, margin))
        if not holds and not fail:
            fail.update(violated=name, **why)

    dn, dd = n.degree(), d.degree()
    check("degree", abs(dn - dd) <= 1, f"deg n = {dn}, deg d = {dd} (|difference| ≤ 1)",
          reason=f"degrees differ by {abs(dn - dd)} (a multiple "
                 f"{'pole' if dn > dd else 'zero'} at s = ∞)")
    pole_fail, pole_root, poles, poles_simple = _locate(d, "denominator")
    check("poles in closed left half-plane", pole_fail is None, pole_fail or "no pole with Re s > 0",
          reason=pole_fail, witness_root=pole_root)
    check("jω-axis poles simple", pole_fail is not None or poles_simple,
          "every pole on the jω axis is simple" if poles_simple else "a repeated jω-axis pole",
          reason="a repeated pole on the jω axis")
    residues_ok, res_detail, bad_root = _residues(n, d, poles if pole_fail is None else [])
    if dn == dd + 1:
        r_inf = n.LC() / d.LC()
        if r_inf <= 0:
            residues_ok, res_detail, bad_root = False, f"residue at s = ∞ is {fmt_num(float(r_inf))}", complex(math.inf)
        poles = poles + [math.inf]
    check("jω-axis residues positive", residues_ok, res_detail,
          reason=res_detail, witness_root=bad_root)
    P = _in_x(_even_part(n, d))
    Q = _in_x(_even_part(d, d))
    re_ok = _nonneg(P)
    lossless = P.is_zero
    m, w_at = (0.0, 0.0) if lossless else _critical_min(P, Q)
    why: dict = {}
    if not re_ok:
        xw = _negative_point(P)
        if xw is not None:
            w_num = math.sqrt(float(xw))
            why = dict(witness_omega=w_num, witness_value=float(P.eval(xw) / Q.eval(xw)),
                       reason=f"Re T(jω) = {float(P.eval(xw) / Q.eval(xw)):.6g} < 0 at ω = {w_num:.6g} rad/s")
            if w_at is not None and math.isfinite(w_at) and m < 0:
                xr = sp.Rational(w_at) ** 2
                if P.eval(xr) < 0 and Q.eval(xr) != 0:  # the numeric minimum, checked exactly
                    why = dict(witness_omega=w_at, witness_value=float(P.eval(xr) / Q.eval(xr)),
                               reason=f"Re T(jω) = {float(P.eval(xr) / Q.eval(xr)):.6g} < 0 "
                                      f"at ω = {w_at:.6g} rad/s")
    check("Re T(jω) ≥ 0", re_ok,
          "Re T(jω) ≡ 0 (lossless)" if lossless else f"min Re T(jω) = {fmt_num(m)} at ω = {fmt_num(w_at)} rad/s",
          margin=m, **why)
    zero_fail, zero_root, _zeros, zeros_simple = _locate(n, "numerator")
    check("zeros in closed left half-plane", zero_fail is None, zero_fail or "no zero with Re s > 0",
          reason=zero_fail, witness_root=zero_root)
    check("jω-axis zeros simple", zero_fail is not None or zeros_simple,
          "every zero on the jω axis is simple" if zeros_simple else "a repeated jω-axis zero",
          reason="a repeated zero on the jω axis")
    f11 = f11m = None
    if dn <= 2 and dd <= 2:
        f11, f11m, f11d = formula11(_fractions(n), _fractions(d))  # exact: equality cases hold
        check("Formula 11", f11, f11d, margin=f11m,
              reason="Formula 11 fails: " + f11d)
    pr = not fail
    reg = reg_a = reg_i = reg_m = None
    if pr and lossless:
        reg = reg_a = reg_i = True
        reg_m = 0.0
    elif pr:
        reg_a, reg_i, ma = _regularity(n, P, Q)
        reg = reg_a or reg_i
        reg_m = m - float(ma)
    return Certificate(num, den, _floats(n), _floats(d), pr, tuple(conds),
                       violated=fail.get("violated"), reason=fail.get("reason"),
                       witness_omega=fail.get("witness_omega"), witness_value=fail.get("witness_value"),
                       witness_root=fail.get("witness_root"), min_real_part=m, omega_at_min=w_at,
                       lossless=lossless, jw_poles=tuple(poles), formula11=f11, formula11_margin=f11m,
                       regular=reg, regular_admittance=reg_a, regular_impedance=reg_i,
                       regular_margin=reg_m, exact_numerator=tuple(_fractions(n)),
                       exact_denominator=tuple(_fractions(d)))


def _regularity(n: sp.Poly, P: sp.Poly, Q: sp.Poly) -> tuple[bool, bool, sp.Rational]:
    """(regular as an admittance, regular as an impedance, min(Re T(0), Re T(∞))) of a
    positive-real T = n/d with ``P(ω²) = Re T(jω)·|d(jω)|²`` and ``Q(ω²) = |d(jω)|²``."""
    ma = _ends(P, Q)
    reg_a = _nonneg((P - sp.Poly(ma, _X, domain="QQ") * Q).set_domain("QQ"))
    N = _in_x(_even_part(n, n))
    mi = _ends(P, N)
    reg_i = _nonneg((P - sp.Poly(mi, _X, domain="QQ") * N).set_domain("QQ"))
    return reg_a, reg_i, ma


def _residues(n: sp.Poly, d: sp.Poly, omegas: list[float]) -> tuple[bool, str, complex | None]:
    """Residues of n/d at its finite jω-axis poles: real and positive."""
    if not omegas:
        return True, "no pole on the jω axis", None
    dd = d.diff(_S)
    a, _ = _axis_split(d)
    parts = []
    # exact roots of the axis factor in y = s² give s = j√(−y); evaluate at 40 digits
    roots = [0] if d.eval(0) == 0 else []
    ca = a.all_coeffs()[::-1]
    if a.degree() % 2 == 1:
        ca = ca[1:]
    u = sp.Poly([ca[2 * i] for i in range(len(ca) // 2 + 1) if 2 * i < len(ca)][::-1] or [1],
                _X, domain="QQ")
    if u.degree() > 0:
        roots += [sp.I * sp.sqrt(-y) for y in sp.real_roots(u) if y < 0]
    for s0 in roots:
        res = complex(sp.N(n.as_expr().subs(_S, s0) / dd.as_expr().subs(_S, s0), 40))
        w = abs(complex(sp.N(s0, 20)))
        parts.append(f"ω = {w:.6g}: {res.real:.6g}")
        if not (res.real > 0 and abs(res.imag) <= 1e-20 * abs(res)):
            return False, f"residue at the pole s = ±j{w:.6g} is {fmt_complex(res)} (must be real > 0)", complex(0, w)
    return True, "residues " + ", ".join(parts), None
