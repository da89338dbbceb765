"""Road scenarios of the network search: an ISO 8608 road class at a speed.

A scenario file is JSON or TOML (chosen by the ``.json`` / ``.toml`` suffix)::

    # TOML                                  // JSON
    [[scenarios]]                           [{"name": "C36", "road_class": "C",
    name = "C36"                              "speed_kmh": 36}]
    road_class = "C"
    speed_kmh = 36

JSON may also be an object ``{"scenarios": [...]}``.  ``name`` defaults to
``<class><speed>`` (``C36``); names must be unique.  Errors name the file and
the key (``scenarios[1].speed_kmh``).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from isd.errors import InputError

#: ISO 8608 classes the search accepts (those of :data:`isd.ride.road.ISO_CLASSES`).
ROAD_CLASSES = "ABCDEFGH"
#: The default scenarios: classes B, C, D at 36, 72, 108 km/h.
DEFAULT_CLASSES = ("B", "C", "D")
DEFAULT_SPEEDS = (36.0, 72.0, 108.0)
_KEYS = ("name", "road_class", "speed_kmh")


class ScenarioError(InputError):
    """A scenario file or entry is invalid (the message names the key)."""


@dataclass(frozen=True)
class Scenario:
    """One road scenario.

    Attributes
    ----------
    name : str
        Unique label (a row key of the results).
    road_class : str
        ISO 8608 class ``A`` … ``H`` (class-mean roughness).
    speed_kmh : float
        Vehicle speed [km/h], > 0.
    """

    name: str
    road_class: str
    speed_kmh: float

    def to_dict(self) -> dict[str, Any]:
        """Plain data (what a task carries)."""
        return {"name": self.name, "road_class": self.road_class, "speed_kmh": self.speed_kmh}


def default_scenarios() -> list[Scenario]:
    """Classes B, C, D × 36, 72, 108 km/h, named ``B36`` … ``D108``."""
    return [Scenario(f"{c}{v:g}", c, v) for c in DEFAULT_CLASSES for v in DEFAULT_SPEEDS]


def scenario_from(entry: Any, where: str) -> Scenario:
    """A :class:`Scenario` from a mapping; ``where`` prefixes error messages.

    Raises
    ------
    ScenarioError
        Naming ``where.<key>`` for a missing, unknown or invalid key.
    """
    if not isinstance(entry, dict):
        raise ScenarioError(f"{where}: a scenario is a table with keys {', '.join(_KEYS)}, "
                            f"got {type(entry).__name__}")
    unknown = sorted(set(entry) - set(_KEYS))
    if unknown:
        raise ScenarioError(f"{where}.{unknown[0]}: unknown key (known: {', '.join(_KEYS)})")
    for key in ("road_class", "speed_kmh"):
        if key not in entry:
            raise ScenarioError(f"{where}.{key}: missing")
    road_class = entry["road_class"]
    if not isinstance(road_class, str) or road_class.strip().upper() not in ROAD_CLASSES:
        raise ScenarioError(f"{where}.road_class: an ISO 8608 class A-H, got {road_class!r}")
    speed = entry["speed_kmh"]
    if isinstance(speed, bool) or not isinstance(speed, (int, float)) \
            or not (math.isfinite(speed) and speed > 0):
        raise ScenarioError(f"{where}.speed_kmh: a speed > 0 km/h, got {speed!r}")
    road_class, speed = road_class.strip().upper(), float(speed)
    name = entry.get("name", f"{road_class}{speed:g}")
    if not isinstance(name, str) or not name.strip():
        raise ScenarioError(f"{where}.name: a non-empty string, got {name!r}")
    return Scenario(name.strip(), road_class, speed)


def load_scenarios(path: str | Path) -> list[Scenario]:
    """The scenarios of a JSON or TOML file (see the module docstring).

    Raises
    ------
    ScenarioError
        The file is unreadable, malformed, empty, or an entry is invalid.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ScenarioError(f"{path}: not UTF-8 text") from None
    suffix = path.suffix.lower()
    if suffix == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ScenarioError(f"{path}:{exc.lineno}:{exc.colno}: invalid JSON: {exc.msg}") \
                from None
    elif suffix == ".toml":
        import tomllib
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ScenarioError(f"{path}: invalid TOML: {exc}") from None
    else:
        raise ScenarioError(f"{path}: a scenario file ends in .json or .toml")
    if isinstance(data, dict):
        extra = sorted(set(data) - {"scenarios"})
        if extra:
            raise ScenarioError(f"{path}: {extra[0]}: unknown key (the file holds 'scenarios')")
        if "scenarios" not in data:
            raise ScenarioError(f"{path}: scenarios: missing (a list of tables with keys "
                                f"{', '.join(_KEYS)})")
        data = data["scenarios"]
    if not isinstance(data, list) or not data:
        raise ScenarioError(f"{path}: scenarios: a non-empty list of tables with keys "
                            f"{', '.join(_KEYS)}")
    out: list[Scenario] = []
    for i, entry in enumerate(data):
        sc = scenario_from(entry, f"{path}: scenarios[{i}]")
        if any(o.name == sc.name for o in out):
            raise ScenarioError(f"{path}: scenarios[{i}].name: {sc.name!r} is used twice")
        out.append(sc)
    return out
