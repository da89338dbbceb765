"""The ``T.json`` reader: the admittance T(s) that ``python -m isd.synth`` synthesises.

One JSON object; numbers are read exactly as typed (decimal text → rational, so
0.1 is 1/10, not the nearest double).  Keys (see ``python -m isd.synth --help``):
``name``, ``numerator`` and ``denominator`` (highest power of s first, order
<= 8, N*s/m), ``b0`` [kg], ``km`` [H*N/m], ``units``.

Coefficients (the rule, checked before any work):

* each is a finite number within the double range, |c| <= 1.8e308 (the
  netlists, plots and self-checks carry doubles);
* a nonzero one is at least the smallest normal double, 2.2e-308 (smaller
  underflows to 0 or loses its digits in double precision);
* a nonzero one is at least :data:`MIN_RELATIVE` times the largest coefficient
  of its polynomial: beyond 40 decades the double-precision network and its
  self-check cannot resolve it (measured on the study's T(s): a leading
  coefficient 2e-40 × the largest still synthesises, 2e-50 × fails
  numerically), and exact arithmetic on such decimals takes minutes (1e-99999
  ran 41 s before failing with exit 3).

Every problem is a :class:`TJsonError` naming the file and the key.
"""
from __future__ import annotations

import json
import math
import os
import re
import sys
from dataclasses import dataclass
from fractions import Fraction

from isd.errors import InputError
from isd.validate import Keys, shown_value

__all__ = ["TSpec", "TJsonError", "load_tjson", "default_km", "MIN_RELATIVE"]

_KEYS = ("name", "numerator", "denominator", "b0", "km", "units")
_MAX_ORDER = 8
_UNITS = ("N*s/m", "N·s/m", "Ns/m", "N s/m")
_DBL_MAX = Fraction(sys.float_info.max)
_DBL_MIN = Fraction(sys.float_info.min)  # the smallest normal double
#: A nonzero coefficient's least size relative to the largest of its polynomial.
MIN_RELATIVE = Fraction(1, 10 ** 40)


class TJsonError(InputError):
    """Malformed T.json; the message names the file, key and reason."""


@dataclass(frozen=True)
class TSpec:
    """Validated contents of T.json.

    Attributes
    ----------
    name : str
        Names the output folder.
    numerator, denominator : tuple of Fraction (or float)
        T(s) [N*s/m], highest power first (the decimal text exactly).
    b0 : float
        Physical inerter in parallel [kg].
    km : float
        Motor constant Km [H*N/m].
    """

    name: str
    numerator: tuple
    denominator: tuple
    b0: float
    km: float


class _Decimal(Fraction):
    """A JSON decimal read exactly, remembering its text (for messages)."""

    __slots__ = ("text",)

    def __new__(cls, text: str):
        self = super().__new__(cls, text)
        self.text = text
        return self


class _Constant(float):
    """JSON's Infinity, -Infinity or NaN, remembering its text (labelled as written)."""

    def __new__(cls, text: str):
        self = super().__new__(cls, text)
        self.text = text
        return self


def _in_range(v: object) -> bool:
    """A JSON number that is finite within the double range."""
    if isinstance(v, bool) or not isinstance(v, (int, float, Fraction)):
        return False
    if isinstance(v, (int, Fraction)):
        return abs(v) <= _DBL_MAX
    return math.isfinite(v)


def default_km() -> float:
    """Default motor constant Km [H·N/m]: the study's, ``.param km`` of
    ``netlists/lib/paper_params.lib``."""
    from isd.synthesis.mechatronic import km_study  # lazily: the library file is read on first use

    return km_study()


def load_tjson(path: str, km_override: float | None = None) -> TSpec:
    """Read and validate T.json.

    Parameters
    ----------
    path : str
        The file.
    km_override : float, optional
        ``--km`` [H*N/m]: replaces the file's ``km``.

    Raises
    ------
    TJsonError
        Naming the file and the key (``path: key 'numerator': …``).
    """
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as exc:
        raise TJsonError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise TJsonError(f"{path}: not UTF-8 text") from None
    try:
        # numbers exactly as typed: "0.1" is 1/10, not the double nearest to it
        data = json.loads(text, parse_constant=_Constant, parse_float=_Decimal)
    except json.JSONDecodeError as exc:
        raise TJsonError(f"{path}:{exc.lineno}:{exc.colno}: invalid JSON: {exc.msg}") from None
    except RecursionError:
        raise TJsonError(f"{path}: invalid JSON: nested too deeply") from None
    except ValueError:  # json's only other refusal: an integer beyond Python's digit limit
        raise TJsonError(f"{path}: invalid JSON: a number has more than "
                         f"{sys.get_int_max_str_digits()} digits") from None
    if not isinstance(data, dict):
        raise TJsonError(f"{path}: the top level must be a JSON object with keys "
                         f"{', '.join(_KEYS)}")
    keys = Keys(TJsonError, path)
    keys.known(data, _KEYS)
    stem = os.path.splitext(os.path.basename(path))[0]
    name = data.get("name", stem)
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.-]+", name) or name in (".", ".."):
        keys.fail("name", "a non-empty string of letters, digits, '_', '.', '-'", name)
    coeffs = {key: _coefficients(keys, key, data) for key in ("numerator", "denominator")}
    b0 = data.get("b0", 0.0)
    if not _in_range(b0) or b0 < 0:
        keys.fail("b0", "a finite number >= 0 (physical inerter [kg])", b0)
    if "km" in data and not (_in_range(data["km"]) and data["km"] > 0):
        keys.fail("km", "a finite number > 0 (motor constant Km [H*N/m])", data["km"])
    if km_override is not None:
        if not (math.isfinite(km_override) and km_override > 0):
            raise TJsonError(f"--km: must be a finite number > 0, got {km_override!r}")
        km = km_override
    elif "km" in data:
        km = float(data["km"])
    else:
        try:
            km = default_km()
        except (OSError, LookupError) as exc:
            keys.fail("km", "", why=f"not given, and its default is unavailable: {exc}")
    units = data.get("units", "N*s/m")
    if units not in _UNITS:
        keys.fail("units", "N*s/m (T(s) is an admittance)", units)
    spec = TSpec(name, coeffs["numerator"], coeffs["denominator"], float(b0), float(km))
    why = _b0_unrepresentable(spec)
    if why:
        keys.fail("b0", "", why=why)
    return spec


def _coefficients(keys: Keys, key: str, data: dict) -> tuple[Fraction, ...]:
    """One polynomial of T.json by the rule of the module docstring."""
    if key not in data:
        keys.fail(key, "", why="missing (a list of coefficients, highest power first)")
    v = data[key]
    if not isinstance(v, list) or not v:
        keys.fail(key, "a non-empty list of numbers, highest power first", v)
    if len(v) > _MAX_ORDER + 1:
        keys.fail(key, "", why=f"{len(v)} coefficients: order {len(v) - 1} exceeds {_MAX_ORDER}")
    for i, c in enumerate(v):
        if not _in_range(c):
            keys.fail(f"{key}[{i}]", "a finite number within the float range (|c| <= 1.8e308)", c)
        if c != 0 and abs(c) < _DBL_MIN:
            keys.fail(f"{key}[{i}]", "", why=f"{shown_value(c)} underflows in double precision "
                      "(a nonzero coefficient is >= 2.2e-308)")
    if all(c == 0 for c in v):
        keys.fail(key, "", why="all coefficients are zero")
    largest = max(abs(Fraction(c)) for c in v)
    for i, c in enumerate(v):
        if c != 0 and abs(Fraction(c)) < MIN_RELATIVE * largest:
            keys.fail(f"{key}[{i}]", "", why=f"{shown_value(c)} is below 1e-40 × the largest "
                      f"coefficient ({float(largest):.6g}): too small to resolve in double "
                      "precision (drop it, write 0, or rescale T)")
    return tuple(Fraction(c) for c in v)


def _b0_unrepresentable(spec: TSpec) -> str | None:
    """Why b0 cannot be represented next to T on the mechatronic bench, or None.

    The bench's force is b0·jω + T(jω) in doubles; T is resolved in that sum only to
    eps·b0·ω absolute.  We require T to be resolved to 1e-6 relative at every
    frequency of the self-check band (0.01 Hz – 1 kHz), otherwise the electrical
    network cannot be verified (or meaningfully simulated) at all."""
    import numpy as np

    from isd.synthesis.outputs import BODE_FREQS

    if spec.b0 == 0:
        return None
    s = 2j * np.pi * BODE_FREQS
    with np.errstate(all="ignore"):
        t = np.abs(np.polyval([float(c) for c in spec.numerator], s)
                   / np.polyval([float(c) for c in spec.denominator], s))
        ratio = np.finfo(float).eps * spec.b0 * np.abs(s) / t
    ratio = np.where(np.isfinite(ratio), ratio, np.inf)
    k = int(np.argmax(ratio))
    if ratio[k] > 1e-6:
        return (f"{spec.b0:g} kg is too large next to T(s): at f = {BODE_FREQS[k]:.3g} Hz "
                f"b0·ω = {spec.b0 * abs(s[k]):.3g} N*s/m against |T| = {t[k]:.3g} N*s/m, so "
                "T would be lost in the double-precision rounding of b0·jω + T (needs "
                "eps·b0·ω <= 1e-6·|T| over 0.01 Hz – 1 kHz)")
    return None
