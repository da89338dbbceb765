"""The factored form of an :class:`~circuits.immittance.Immittance`, with its zeros and
poles, as ``python -m circuits immittance`` prints it (and the page can show it).

sympy is imported inside the functions.
"""
from __future__ import annotations

from typing import Any

__all__ = ["factored_lines"]


def factored_lines(r) -> list[str]:
    """``Y(s)`` factored over the rationals (its irreducible factors), and its zeros and
    poles: exact when rational, else numerical (15 significant digits).

    Parameters
    ----------
    r : Immittance
        A result of :func:`circuits.immittance.port_immittance`.

    Returns
    -------
    list of str
        ``factored over the rationals: Y(s) = …`` (when every coefficient is an exact
        rational), ``zeros: s = …`` and ``poles: s = …``; nothing for a symbolic result,
        whose coefficients are factored already.
    """
    import sympy

    s = sympy.Symbol("s")
    num, den = sympy.fraction(r.expression)
    if r.symbolic:  # each coefficient is factored already
        return []
    if not all(r.num_exact + r.den_exact) or not all(
            c.is_Rational for c in r.exact_num + r.exact_den):
        return [f"zeros: {_roots(sympy.Poly(r.num, s))}", f"poles: {_roots(sympy.Poly(r.den, s))}"]
    lead = sympy.Poly(den, s).LC()
    top, bottom = _factored(num / lead, s), _factored(den / lead, s)
    below = "" if bottom == ["1"] else " / " + (bottom[0] if len(bottom) == 1 else
                                                 "(" + "*".join(bottom) + ")")
    out = [f"factored over the rationals: Y(s) = {'*'.join(top)}{below}"]
    out.append(f"zeros: {_roots(sympy.Poly(num, s))}")
    out.append(f"poles: {_roots(sympy.Poly(den, s))}")
    return out


def _factored(poly: Any, s: Any) -> list[str]:
    """``[K, (monic factor), …]``: each irreducible factor over the rationals made monic."""
    import sympy

    lead, factors = sympy.factor_list(poly, s)
    parts = []
    for f, k in factors:
        c = sympy.Poly(f, s).LC()
        lead *= c ** k
        body = str(sympy.expand(f / c))
        body = body if body == str(s) else f"({body})"
        parts.append(body + (f"**{k}" if k > 1 else ""))
    return ([str(lead)] if lead != 1 or not parts else []) + parts


def _roots(poly: Any) -> str:
    """``s = …`` for each root: rational roots exact, the others numerically."""
    import sympy

    if poly.degree() < 1:
        return "none"
    found = []
    exact = all(c.is_Rational for c in poly.all_coeffs())
    for f, k in (sympy.factor_list(poly)[1] if exact else [(poly, 1)]):
        if exact and f.degree() == 1:
            roots = [(-f.all_coeffs()[1] / f.all_coeffs()[0], True)]
        else:
            roots = [(x, False) for x in f.nroots(n=15)]
        for x, rational in roots:
            text = str(x) if rational else _number(x)
            found += [text + (" (exact)" if rational else "")] * k
    return ", ".join(f"s = {x}" for x in found)


def _number(x: Any) -> str:
    z = complex(x)
    if z.imag == 0:
        return f"{z.real:.15g}"
    sign = "+" if z.imag > 0 else "-"
    return f"{z.real:.15g} {sign} {abs(z.imag):.15g}*I"
