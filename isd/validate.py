"""Validation of configuration values (JSON and TOML), one idiom for every reader.

The study's configuration, the optimiser's specification, the search's
scenarios and ``T.json`` are all read through :class:`Keys`, so a bad value is
reported the same way everywhere — the file, the key and what it must be::

    study.json: key 'speed_kmh': must be a number in [0.1, 500] km/h, got 900

Each reader raises its own :class:`isd.errors.InputError` subclass (commands
exit 2 on it).  The road class and the speed range, which several readers
share, are checked by :func:`isd.ride.road.checked_class` and
:func:`isd.ride.road.checked_speed` on top of these helpers.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NoReturn

from isd.errors import InputError

_SHOWN = 60  # characters of a bad value shown in a message


def shown_value(value: object) -> str:
    """A bad value for a message: its repr, shortened when long (a 5 000-digit number)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10 ** 60:
        return f"an integer of {len(str(abs(value)))} digits"
    text = getattr(value, "text", None)  # a number that remembers how it was written
    text = text if isinstance(text, str) else repr(value)
    return text if len(text) <= _SHOWN else f"{text[:_SHOWN - 16]}… ({len(text)} characters)"


@dataclass(frozen=True)
class Keys:
    """The checks of one configuration file.

    Parameters
    ----------
    error : type of InputError
        What the reader raises (its message names the key).
    where : str
        The file, prefixed to every message (empty: no prefix).
    """

    error: type[InputError] = InputError
    where: str = ""

    def fail(self, key: str, expected: str, got: Any = ..., why: str = "") -> NoReturn:
        """Raise ``where: key 'KEY': must be EXPECTED, got VALUE`` (or ``: WHY``)."""
        text = f"key '{key}': " + (why or f"must be {expected}")
        if got is not ...:
            text += f", got {shown_value(got)}"
        raise self.error(f"{self.where}: {text}" if self.where else text)

    def number(self, key: str, value: Any, low: float = -math.inf, high: float = math.inf,
               unit: str = "", *, above: float | None = None) -> float:
        """A finite real number in ``[low, high]`` (and ``> above`` if given), as float.

        Booleans are not numbers; an integer beyond the float range is refused,
        not rounded to infinity.
        """
        span = (f"> {above:g}" if above is not None and high == math.inf else
                f"in [{low:g}, {high:g}]" if low > -math.inf or high < math.inf else "")
        expected = " ".join(x for x in ("a finite number", span, unit) if x)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, expected, value)
        try:
            v = float(value)
        except OverflowError:
            self.fail(key, expected, value)
        if not (math.isfinite(v) and low <= v <= high and (above is None or v > above)):
            self.fail(key, expected, value)
        return v

    def integer(self, key: str, value: Any, low: int, high: int) -> int:
        """An integer (not a bool) in ``[low, high]``."""
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            self.fail(key, f"an integer in [{low}, {high}]", value)
        return value

    def boolean(self, key: str, value: Any) -> bool:
        """``true`` or ``false``."""
        if not isinstance(value, bool):
            self.fail(key, "true or false", value)
        return value

    def choice(self, key: str, value: Any, options: tuple[str, ...] | Mapping[str, Any]) -> str:
        """One of ``options`` (strings, compared exactly)."""
        if not isinstance(value, str) or value not in options:
            self.fail(key, "one of " + ", ".join(repr(o) for o in options), value)
        return value

    def text(self, key: str, value: Any, what: str = "a non-empty string") -> str:
        """A non-empty string (stripped)."""
        if not isinstance(value, str) or not value.strip():
            self.fail(key, what, value)
        return value.strip()

    def table(self, key: str, value: Any, required: bool = False) -> dict:
        """A table (JSON object); ``{}`` when absent and not required."""
        if value is None:
            if required:
                self.fail(key, "given", why="missing (a table is required)")
            return {}
        if not isinstance(value, dict):
            self.fail(key, "a table", value)
        return value

    def known(self, table: Mapping[str, Any], known: set[str] | tuple[str, ...],
              prefix: str = "") -> None:
        """Refuse the first key of ``table`` that is not in ``known`` (sorted)."""
        unknown = sorted(str(k) for k in set(table) - set(known))
        if unknown:
            self.fail(prefix + unknown[0], "",
                      why=f"unknown key (known: {', '.join(sorted(known))})")
