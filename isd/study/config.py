"""Configuration of the study (JSON or TOML), validated key by key.

Every problem is reported as ``ConfigError`` naming the key, the expected type or
range and its unit — never a traceback.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, fields

from circuits.cliutil import finite_number as _num
from circuits.cliutil import shown
from isd.errors import InputError
from isd.ride.road import ISO_CLASSES, WHITE_NOISE


class ConfigError(InputError):
    """A configuration file or value is invalid (the message names the key)."""


@dataclass(frozen=True)
class StudyConfig:
    """Settings of ``python -m isd.study`` (SI units unless a key says otherwise).

    road_class : ISO 8608 class A–H; speed_kmh : vehicle speed [km/h];
    road_form : "standard" | "paper" (first-order road model constants);
    white_noise : convention of the road's white noise (one-sided PSD 1 or 2);
    seed : PSO and time-simulation seed; particles, iterations : PSO size;
    weights : (w1, w2, w3) of Formula 9; alphas : SWS limits (× passive) of the
    trade-off curve; sim_duration [s], sim_dt [s] : time-domain cross-check;
    params : overrides of netlists/lib/paper_params.lib (e.g. {"k1": 15000}).
    """

    road_class: str = "C"
    speed_kmh: float = 36.0
    road_form: str = "standard"
    white_noise: str = "one-sided-unit"
    seed: int = 1
    particles: int = 40
    iterations: int = 200
    weights: tuple[float, float, float] = (1 / 3, 1 / 3, 1 / 3)
    alphas: tuple[float, ...] = (0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.25, 1.5)
    sim_duration: float = 2000.0
    sim_dt: float = 2e-3
    params: dict[str, float] = field(default_factory=dict)

    def __post_init__(self):
        _check(isinstance(self.road_class, str) and self.road_class.upper() in ISO_CLASSES, "road_class",
               f"one of {', '.join(ISO_CLASSES)}", self.road_class)
        _positive(self.speed_kmh, "speed_kmh", "km/h")
        _check(self.speed_kmh <= MAX_SPEED_KMH, "speed_kmh",
               f"a road vehicle's speed, <= {MAX_SPEED_KMH:g} km/h", self.speed_kmh)
        _check(isinstance(self.road_form, str) and self.road_form in ("standard", "paper"), "road_form", "'standard' or 'paper'",
               self.road_form)
        _check(isinstance(self.white_noise, str) and self.white_noise in WHITE_NOISE, "white_noise", f"one of {', '.join(WHITE_NOISE)}",
               self.white_noise)
        _check(isinstance(self.seed, int) and self.seed >= 0, "seed", "an integer >= 0", self.seed)
        _check(isinstance(self.particles, int) and 2 <= self.particles <= 10000, "particles",
               "an integer in [2, 10000]", self.particles)
        _check(isinstance(self.iterations, int) and 1 <= self.iterations <= 100000, "iterations",
               "an integer in [1, 100000]", self.iterations)
        _check(isinstance(self.weights, tuple) and len(self.weights) == 3 and all(_num(w) and w >= 0 for w in self.weights)
               and sum(self.weights) > 0, "weights", "three numbers >= 0, not all zero",
               self.weights)
        _check(isinstance(self.alphas, tuple) and len(self.alphas) >= 1 and all(_num(a) and a > 0 for a in self.alphas), "alphas",
               "a list of numbers > 0 (multiples of the passive SWS)", self.alphas)
        _positive(self.sim_duration, "sim_duration", "s")
        _positive(self.sim_dt, "sim_dt", "s")
        _check(isinstance(self.params, dict), "params", "an object of parameter values", self.params)
        _check(self.sim_dt < self.sim_duration / 100, "sim_dt", "< sim_duration/100 s", self.sim_dt)
        _check(self.sim_duration / self.sim_dt <= MAX_SIM_STEPS, "sim_duration",
               f"at most {MAX_SIM_STEPS:.0e} steps of sim_dt (the time cross-check holds every "
               "state at every step)", self.sim_duration)
        for k, v in self.params.items():
            _check(isinstance(k, str) and _num(v), f"params.{k}", "a finite number (SI units)", v)


#: What each key of a study configuration holds (shown by ``python -m isd.study --help``).
KEYS = {
    "road_class": "ISO 8608 road class, one of A–H",
    "speed_kmh": "vehicle speed [km/h], > 0 and <= 500",
    "road_form": "'standard' (ISO 8608 constants) or 'paper' (the study's first-order road)",
    "white_noise": "convention of the road's white noise: " + ", ".join(WHITE_NOISE),
    "seed": "seed of the optimiser and the time simulation, an integer >= 0",
    "particles": "PSO particles, an integer in [2, 10000]",
    "iterations": "PSO iterations, an integer in [1, 100000]",
    "weights": "[w1, w2, w3] of Formula 9 (seat RMS, SWS, transmissibility), >= 0",
    "alphas": "SWS limits of the trade-off curve, multiples of the passive seat's SWS",
    "sim_duration": "length of the time-domain cross-check [s]",
    "sim_dt": "its step [s], < sim_duration/100, at most 5e6 steps",
    "params": "overrides of netlists/lib/paper_params.lib, e.g. {\"k1\": 15000} [SI units]",
}


def config_help() -> str:
    """The configuration keys with their meaning and default, for ``--help``."""
    defaults = StudyConfig()
    lines = ["configuration keys (JSON or TOML; every key optional):"]
    for f in fields(StudyConfig):
        value = getattr(defaults, f.name)
        shown_default = (f"{list(value)}" if isinstance(value, tuple) else
                         "{}" if isinstance(value, dict) else f"{value!r}")
        if f.name == "weights":
            shown_default = "[1/3, 1/3, 1/3]"
        lines.append(f"  {f.name:<13} {KEYS[f.name]} (default {shown_default})")
    return "\n".join(lines)


def _check(ok: bool, key: str, expected: str, got) -> None:
    if not ok:
        raise ConfigError(f"config key '{key}': expected {expected}, got {shown(repr(got), 60)}")


def _positive(v, key: str, unit: str) -> None:
    _check(_num(v) and v > 0, key, f"a number > 0 [{unit}]", v)


#: Bounds that keep a run finite: the fastest road vehicles, and 5e6 steps of the time
#: cross-check (~1 GB of states; the default is 1e6).
MAX_SPEED_KMH = 500.0
MAX_SIM_STEPS = 5e6


def load_config(path: str | os.PathLike | None) -> StudyConfig:
    """Read a JSON or TOML file into a :class:`StudyConfig` (defaults when ``None``)."""
    if path is None:
        return StudyConfig()
    path = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        if path.endswith(".toml"):
            import tomllib
            data = tomllib.loads(raw.decode("utf-8"))
        else:
            data = json.loads(raw.decode("utf-8"))
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}:{exc.lineno}:{exc.colno}: invalid JSON: {exc.msg}") from None
    except RecursionError:
        raise ConfigError(f"{path}: invalid {'TOML' if path.endswith('.toml') else 'JSON'}: "
                          "nested too deeply") from None
    except Exception as exc:  # tomllib.TOMLDecodeError, UnicodeDecodeError
        raise ConfigError(f"{path}: invalid {'TOML' if path.endswith('.toml') else 'JSON'}: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the top level must be an object of settings")
    known = {f.name for f in fields(StudyConfig)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(f"{path}: unknown config key '{unknown[0]}' (known: {', '.join(sorted(known))})")
    kw = dict(data)
    for key in ("weights", "alphas"):
        if key in kw:
            _check(isinstance(kw[key], list), key, "a list of numbers", kw[key])
            kw[key] = tuple(kw[key])
    if "params" in kw:
        _check(isinstance(kw["params"], dict), "params", "an object of parameter values", kw["params"])
    try:
        return StudyConfig(**kw)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    except (TypeError, AttributeError) as exc:
        raise ConfigError(f"{path}: {exc}") from None
