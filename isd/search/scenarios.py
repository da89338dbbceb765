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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from isd.errors import InputError
from isd.ride.road import checked_class, checked_speed
from isd.validate import Keys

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
        Vehicle speed [km/h], in :data:`isd.defaults.SPEED_RANGE_KMH`.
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


def scenario_from(entry: Any, key: str, keys: Keys = Keys(ScenarioError)) -> Scenario:
    """A :class:`Scenario` from a mapping; ``key`` (``scenarios[1]``) prefixes its keys.

    Raises
    ------
    ScenarioError
        Naming ``key.<name>`` for a missing, unknown or invalid value.
    """
    if not isinstance(entry, dict):
        keys.fail(key, f"a table with keys {', '.join(_KEYS)}", entry)
    keys.known(entry, _KEYS, key + ".")
    for name in ("road_class", "speed_kmh"):
        if name not in entry:
            keys.fail(f"{key}.{name}", "", why="missing")
    road_class = checked_class(keys, f"{key}.road_class", entry["road_class"])
    speed = checked_speed(keys, f"{key}.speed_kmh", entry["speed_kmh"])
    name = keys.text(f"{key}.name", entry.get("name", f"{road_class}{speed:g}"))
    return Scenario(name, road_class, speed)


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
    keys = Keys(ScenarioError, str(path))
    if isinstance(data, dict):
        keys.known(data, ("scenarios",))
        if "scenarios" not in data:
            keys.fail("scenarios", "", why=f"missing (a list of tables with keys "
                                           f"{', '.join(_KEYS)})")
        data = data["scenarios"]
    if not isinstance(data, list) or not data:
        keys.fail("scenarios", f"a non-empty list of tables with keys {', '.join(_KEYS)}", data)
    out: list[Scenario] = []
    for i, entry in enumerate(data):
        sc = scenario_from(entry, f"scenarios[{i}]", keys)
        if any(o.name == sc.name for o in out):
            keys.fail(f"scenarios[{i}].name", "", why=f"{sc.name!r} is used twice")
        out.append(sc)
    return out


#: Frequencies [Hz] at which two drives' spectra are compared (the seat's band and beyond).
_GROUP_FREQS = tuple(float(f) for f in (0.01, 0.03, 0.1, 0.3, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0,
                                          100.0, 1000.0))


def equivalent_groups(scenarios: list[Scenario], vehicle: str, passive: str
                      ) -> list[list[Scenario]]:
    """The scenarios in groups whose seat-base velocity spectra differ by a constant factor
    only, each group in the given order (its first scenario is its representative).

    A seat is linear and the search's objective and working-space limit are relative to the
    passive seat on the same road, so such scenarios have the same optimum: every variance
    scales by the one factor.  This is decided from the drives themselves (one-sided PSD
    times ``|H(j2πf)|²`` at :data:`_GROUP_FREQS`), not assumed: ISO 8608 classes at one
    speed differ only in their roughness Gd(n0) and fall into one group; another road form
    or vehicle is grouped only where its spectra are proportional too.
    """
    import numpy as np

    from isd.defaults import SCENARIO_GROUP_RTOL
    from isd.search.task import _context

    f = np.array(_GROUP_FREQS)
    spectra = []
    for sc in scenarios:
        drive = _context(vehicle, passive, sc.road_class, float(sc.speed_kmh))[0]
        spectra.append(drive.psd * np.abs(drive.transfer(f)) ** 2)
    groups: list[tuple[np.ndarray, list[Scenario]]] = []
    for sc, S in zip(scenarios, spectra):
        for ref, members in groups:
            ratio = S / ref
            if np.all(np.isfinite(ratio)) and np.ptp(ratio) <= SCENARIO_GROUP_RTOL * ratio.mean():
                members.append(sc)
                break
        else:
            groups.append((S, [sc]))
    return [members for _, members in groups]
