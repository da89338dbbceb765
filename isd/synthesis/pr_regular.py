"""Jiang and Smith's regularity alone, for many samples of one network family.

:func:`regular` is the decision of :func:`isd.synthesis.positive_real.certify` (its
``regular``) for a T(s) known to be positive real, on the same exact polynomials.
"""
from __future__ import annotations

from typing import Sequence

from isd.synthesis.positive_real import _even_part, _in_x, _nonneg, _reduced, _regularity

__all__ = ["regular"]


def regular(numerator: Sequence[float], denominator: Sequence[float]) -> bool | None:
    """Jiang and Smith's regularity of a T(s) known to be positive real, exactly.

    The decision of :func:`~isd.synthesis.positive_real.certify` (its ``regular``)
    without the root locations and residues, which a T of a passive network satisfies by
    construction: a few times
    faster, for deciding many samples of a network family.  ``Re T(jω) ≥ 0`` is still
    decided (exactly, as in :func:`~isd.synthesis.positive_real.certify`), as a check of
    the caller's claim.

    Parameters
    ----------
    numerator, denominator : sequence of float, int or Fraction
        Coefficients, highest power first.

    Returns
    -------
    bool or None
        True when min Re T(jω) or min Re 1/T(jω) is at ω = 0 or ∞ (a lossless T is
        regular); None when ``Re T(jω) < 0`` somewhere (T is not positive real).

    Raises
    ------
    ValueError
        As :func:`~isd.synthesis.positive_real.certify`.
    """
    _, _, n, d = _reduced(numerator, denominator)
    P = _in_x(_even_part(n, d))
    if P.is_zero:
        return True
    if not _nonneg(P):
        return None
    reg_a, reg_i, _ = _regularity(n, P, _in_x(_even_part(d, d)))
    return reg_a or reg_i
