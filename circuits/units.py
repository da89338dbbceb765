"""SPICE numeric values with SI scale suffixes.

SPICE meaning, case-insensitive: ``f`` 1e-15, ``p`` 1e-12, ``n`` 1e-9, ``u`` 1e-6,
``m`` 1e-3, ``k`` 1e3, ``meg`` 1e6, ``g`` 1e9, ``t`` 1e12, ``mil`` 25.4e-6.
Letters after the number and suffix are a unit and are ignored (``10uF``,
``2.5kOhm``, ``1Hz``). A bare upper-case ``M`` is milli, as in SPICE, and earns a
warning suggesting ``meg``, because lcapy and most people read it as mega.
"""
from __future__ import annotations

import math
import re
import sys
from decimal import MAX_EMAX, MIN_EMIN, Decimal, localcontext
from functools import lru_cache

from .errors import CircuitError

EXPONENT = {"f": -15, "p": -12, "n": -9, "u": -6, "m": -3, "k": 3, "meg": 6, "g": 9, "t": 12}
MIL = Decimal("25.4e-6")  # one thousandth of an inch, in metres

# ASCII only: SPICE has no Unicode digits, and IGNORECASE alone would let the
# Kelvin sign or a long s pass as suffix or unit letters.
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_SUFFIX = re.compile(r"(meg|mil|[fpnumkgt])?([a-z]*)", re.IGNORECASE | re.ASCII)


class ValueSyntaxError(CircuitError, ValueError):
    """Text is not a SPICE number."""


class ValueOverflowError(ValueSyntaxError):
    """Text is a SPICE number whose value lies beyond the float range (``1e400``)."""


#: What an overflow message says the float range is.
FLOAT_RANGE = f"|value| <= {sys.float_info.max:.4g}"


@lru_cache(maxsize=4096)  # a netlist repeats its values ("10", "1n"): 0.1 us a hit, 3 us a parse
def parse_value(text: str) -> tuple[float, str | None]:
    """Parse a SPICE number such as ``15k``, ``66.7u``, ``2meg`` or ``10uF``.

    As in SPICE, a letter right after the number is a scale suffix even when it
    looks like a unit: ``1F`` is 1e-15 (femto), not one farad.

    Parameters
    ----------
    text : str
        The token, without surrounding whitespace.

    Returns
    -------
    value : float
        The value in SI base units.
    warning : str or None
        A warning for suspicious but legal input (``1M`` read as milli).

    Raises
    ------
    ValueSyntaxError
        If ``text`` does not start with a number.
    ValueOverflowError
        If it is a number beyond the float range (a :class:`ValueSyntaxError`).
    """
    m = _NUMBER.match(text)
    if not m:
        raise ValueSyntaxError(f"expected a number, got {text!r}")
    rest = text[m.end():]
    sm = _SUFFIX.fullmatch(rest)
    if sm is None:
        raise ValueSyntaxError(f"unexpected characters {rest!r} after the number in {text!r}")
    suffix = sm.group(1)  # group 2 is a unit name, ignored as in SPICE
    warning = None
    value = _scaled(m.group(0), suffix.lower() if suffix else None)
    if suffix == "M":
        warning = (f"'{text}' is read as milli ({m.group(0)}e-3) as in SPICE; "
                   f"write '{m.group(0)}meg' for mega")
    if not math.isfinite(value):
        raise ValueOverflowError(f"{text!r} overflows the float range ({FLOAT_RANGE})")
    return value, warning


def _scaled(number: str, suffix: str | None) -> float:
    """``number`` times the suffix's scale, rounded once to the nearest double.

    The decimal exponent is shifted in the text (exact) and ``float`` rounds, so
    ``10u`` is exactly ``float("10e-6")``.  Exponents of ten or more digits are
    beyond any double (inf or 0) whatever the suffix, and are left to ``float``.
    """
    mant, _, exp = number.lower().partition("e")
    digits = exp.lstrip("+-").lstrip("0")
    if suffix is None or len(digits) > 9:
        return float(number)
    e = -int(digits or "0") if exp.startswith("-") else int(digits or "0")
    if suffix == "mil":  # 25.4e-6 = 254e-7: an exact decimal product
        with localcontext() as ctx:
            ctx.prec = len(mant) + 4
            ctx.Emax, ctx.Emin = MAX_EMAX, MIN_EMIN
            return float(Decimal(f"{mant}e{e}") * MIL)
    return float(f"{mant}e{e + EXPONENT[suffix]}")


def scale_suffix(text: str) -> str | None:
    """The scale suffix of a number token, lower case (``"15kOhm"`` → ``"k"``), or None."""
    m = _NUMBER.match(text)
    sm = _SUFFIX.fullmatch(text[m.end():]) if m else None
    return sm.group(1).lower() if sm and sm.group(1) else None


def is_number(text: str) -> bool:
    """True when ``text`` is a complete SPICE number (suffix and unit allowed)."""
    try:
        parse_value(text)
    except ValueSyntaxError:
        return False
    return True


_SUFFIX_OF_EXP = {-15: "f", -12: "p", -9: "n", -6: "u", -3: "m", 0: "", 3: "k", 6: "meg",
                  9: "g", 12: "t"}


def format_value(value: float) -> str:
    """Format a value so that :func:`parse_value` gives exactly the same float back.

    The shortest decimal of ``value`` is written with an engineering suffix when
    its mantissa falls in [1, 1000) (``15k``, ``66.7u``, ``1.3meg``), else in
    exponent notation.
    """
    value = float(value)
    if value == 0 or not math.isfinite(value):
        return repr(value)
    dec = Decimal(repr(value))
    exp3 = 3 * math.floor((dec.adjusted()) / 3)
    if exp3 in _SUFFIX_OF_EXP:
        mant = dec.scaleb(-exp3)
        text = format(mant.normalize(), "f")
        return text + _SUFFIX_OF_EXP[exp3]
    return repr(value)
