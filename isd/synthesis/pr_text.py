"""Formatting of positive-real certificates, and the study's Formula 11.

Split out of :mod:`isd.synthesis.positive_real` (which re-exports :func:`formula11`): numbers in
certificates are printed in words when they are not finite ("∞", "none"), never as
``inf``/``nan``/``nan+nanj``.
"""
from __future__ import annotations

import math
from fractions import Fraction
from typing import Sequence

__all__ = ["fmt_num", "fmt_complex", "json_value", "formula11"]


def fmt_num(v: float | None, spec: str = ".6g") -> str:
    """``v`` for a message: "∞"/"−∞" for infinities, "none" for a missing or NaN value."""
    if v is None:
        return "none"
    v = float(v)
    if math.isnan(v):
        return "none"
    if math.isinf(v):
        return "∞" if v > 0 else "−∞"
    return format(v, spec)


def fmt_complex(z: complex | None) -> str:
    """A root for a message: ``a+bj``, "s = ∞" style words for infinite parts, "none"
    when absent or not a number."""
    if z is None:
        return "none"
    z = complex(z)
    if math.isnan(z.real) or math.isnan(z.imag):
        return "none"
    if math.isinf(z.real) or math.isinf(z.imag):
        return "∞"
    return f"{z.real:.6g}{z.imag:+.6g}j"


def json_value(v):
    """A certificate field for JSON: complex → [re, im] (or None), Fraction → "p/q" text,
    ±inf → "∞"/"−∞", NaN → None; tuples element-wise."""
    if isinstance(v, complex):
        if math.isnan(v.real) or math.isnan(v.imag):
            return None
        return [json_value(v.real), json_value(v.imag)]
    if isinstance(v, Fraction):
        return str(v)
    if isinstance(v, float) and not math.isfinite(v):
        return None if math.isnan(v) else ("∞" if v > 0 else "−∞")
    if isinstance(v, tuple):
        return [json_value(x) for x in v]
    return v


def formula11(numerator: Sequence[float], denominator: Sequence[float]) -> tuple[bool, float, str]:
    """The study's Formula 11 for a biquadratic (A2 s² + A1 s + A0)/(B2 s² + B1 s + B0).

    Parameters
    ----------
    numerator, denominator : sequence of float, int or Fraction
        ``[A2, A1, A0]`` and ``[B2, B1, B0]`` (shorter lists are padded with
        leading zeros), N·s/m scaled consistently; taken exactly.

    Returns
    -------
    (holds, margin, detail)
        ``holds``: every coefficient ≥ 0 and A1·B1 ≥ (√(A2B0) − √(A0B2))²,
        decided exactly (L = A1B1 − A2B0 − A0B2 ≥ 0 or L² ≤ 4·A2B0·A0B2);
        ``margin`` = A1·B1 − (√(A2B0) − √(A0B2))² (float; −inf if a
        coefficient is negative).
    """
    a = [Fraction(x) for x in numerator]
    b = [Fraction(x) for x in denominator]
    if len(a) > 3 or len(b) > 3:
        raise ValueError("formula11: a biquadratic has at most three coefficients each")
    a = [Fraction(0)] * (3 - len(a)) + a
    b = [Fraction(0)] * (3 - len(b)) + b
    (a2, a1, a0), (b2, b1, b0) = a, b
    neg = [n for n, v in zip(("A2", "A1", "A0", "B2", "B1", "B0"), a + b) if v < 0]
    if neg:
        return False, -math.inf, f"negative coefficient(s) {', '.join(neg)}"
    u, v = a2 * b0, a0 * b2
    lhs = a1 * b1 - u - v
    holds = lhs >= 0 or lhs * lhs <= 4 * u * v
    margin = float(a1 * b1) - (math.sqrt(float(u)) - math.sqrt(float(v))) ** 2
    detail = (f"A1·B1 = {float(a1 * b1):.6g} vs (√(A2B0) − √(A0B2))² = "
              f"{(math.sqrt(float(u)) - math.sqrt(float(v))) ** 2:.6g}")
    return holds, margin, detail
