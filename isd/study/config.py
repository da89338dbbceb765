"""Configuration of the study (JSON or TOML), validated key by key.

Every problem is reported as ``ConfigError`` naming the key, the expected type or
range and its unit — never a traceback.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, fields
from functools import lru_cache

from circuits.cliutil import finite_number as _num
from isd.defaults import ITERATIONS, PARTICLES, ROAD_CLASS, SPEED_KMH, SPEED_RANGE_KMH
from isd.errors import InputError
from isd.ride.road import WHITE_NOISE, checked_class, checked_speed
from isd.validate import Keys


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
    params : overrides of netlists/lib/paper_params.lib (e.g. {"k1": 15000});
    nonlinear_duration [s] : length of each transient run of the seats with end-stops and
    friction (:mod:`isd.study.nonlinear`; 0: the section is not run), nonlinear_dt [s] :
    the road's PWL step and output step; endstop_gap [m], endstop_k [N/m], endstop_c
    [N·s/m] : the end-stops; friction_f0 [N], friction_v0 [m/s] : the linkage friction.
    """

    road_class: str = ROAD_CLASS
    speed_kmh: float = SPEED_KMH
    road_form: str = "standard"
    white_noise: str = "one-sided-unit"
    seed: int = 1
    particles: int = PARTICLES
    iterations: int = ITERATIONS
    weights: tuple[float, float, float] = (1 / 3, 1 / 3, 1 / 3)
    alphas: tuple[float, ...] = (0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.25, 1.5)
    sim_duration: float = 2000.0
    sim_dt: float = 2e-3
    params: dict[str, float] = field(default_factory=dict)
    nonlinear_duration: float = 100.0
    nonlinear_dt: float = 5e-3
    endstop_gap: float = 0.05
    endstop_k: float = 2e5
    endstop_c: float = 1e3
    friction_f0: float = 50.0
    friction_v0: float = 0.01

    def __post_init__(self):
        keys = Keys(ConfigError)  # load_config prefixes the file
        checked_class(keys, "road_class", self.road_class)
        checked_speed(keys, "speed_kmh", self.speed_kmh)
        keys.choice("road_form", self.road_form, ("standard", "paper"))
        keys.choice("white_noise", self.white_noise, WHITE_NOISE)
        keys.integer("seed", self.seed, 0, 2 ** 63 - 1)
        keys.integer("particles", self.particles, 2, 10000)
        keys.integer("iterations", self.iterations, 1, 100000)
        if not (isinstance(self.weights, tuple) and len(self.weights) == 3
                and all(_num(w) and w >= 0 for w in self.weights) and sum(self.weights) > 0):
            keys.fail("weights", "three numbers >= 0, not all zero", self.weights)
        if not (isinstance(self.alphas, tuple) and len(self.alphas) >= 1
                and all(_num(a) and a > 0 for a in self.alphas)):
            keys.fail("alphas", "a list of numbers > 0 (multiples of the passive SWS)",
                      self.alphas)
        duration = keys.number("sim_duration", self.sim_duration, unit="s", above=0.0)
        dt = keys.number("sim_dt", self.sim_dt, unit="s", above=0.0)
        if not dt < duration / 100:
            keys.fail("sim_dt", "< sim_duration/100 s", dt)
        if duration / dt > MAX_SIM_STEPS:
            keys.fail("sim_duration", f"at most {MAX_SIM_STEPS:.0e} steps of sim_dt (the time "
                      "cross-check holds every state at every step)", duration)
        if not isinstance(self.params, dict):
            keys.fail("params", "a table of parameter values", self.params)
        check_params(keys, self.params)
        nl = keys.number("nonlinear_duration", self.nonlinear_duration, 0.0, 1e5, "s")
        nl_dt = keys.number("nonlinear_dt", self.nonlinear_dt, 1e-5, 0.05, "s")
        if nl and not nl_dt <= nl / 100:
            keys.fail("nonlinear_dt", "<= nonlinear_duration/100 s", nl_dt)
        keys.number("endstop_gap", self.endstop_gap, unit="m", above=0.0)
        keys.number("endstop_k", self.endstop_k, unit="N/m", above=0.0)
        keys.number("endstop_c", self.endstop_c, 0.0, unit="N*s/m")
        keys.number("friction_f0", self.friction_f0, 0.0, unit="N")
        keys.number("friction_v0", self.friction_v0, unit="m/s", above=0.0)


def check_params(keys: Keys, params: dict) -> None:
    """Refuse ``.param`` overrides the study's netlists cannot take, naming ``params.NAME``.

    Rule: the name is a ``.param`` of every netlist of the study (the seats, the
    coupled vehicle + seat netlists, the quarter car); the value is a finite
    number; every bundled parameter is a positive physical constant (a stiffness,
    damping, mass, inertance or the motor constant), so an override is > 0 and
    within a factor :data:`PARAM_FACTOR` of the bundled value — beyond it the
    model is not a seat any more and its numbers leave double precision (k1 =
    1e308 overflows the state matrices).
    """
    if not params:
        return
    bundled = study_parameters()
    for name, value in params.items():
        key = f"params.{name}"
        if not isinstance(name, str) or name.lower() not in bundled:
            keys.fail(key, "", why="not a .param of the study's netlists (defined: "
                      f"{', '.join(sorted(bundled))})")
        v = keys.number(key, value, unit="(SI units)")
        own = bundled[name.lower()]
        if own > 0 and not own / PARAM_FACTOR <= v <= own * PARAM_FACTOR:
            keys.fail(key, f"a number in [{own / PARAM_FACTOR:.6g}, {own * PARAM_FACTOR:.6g}] "
                      f"(SI units: > 0 and within a factor {PARAM_FACTOR:g} of the bundled "
                      f"{own:.6g})", value)


@lru_cache(maxsize=1)
def study_parameters() -> dict[str, float]:
    """The ``.param`` names every netlist of the study defines, with their bundled values."""
    from isd.seat.models import COUPLED, SEATS, VEHICLE, load

    nets = [load(n) for n in (*SEATS.values(), *COUPLED.values(), VEHICLE)]
    common = set.intersection(*({p.name for p in n.params} for n in nets))
    return {p.name: p.value for p in nets[0].params if p.name in common}


#: How far a parameter override may move from the bundled value (both ways).
PARAM_FACTOR = 1e6


#: What each key of a study configuration holds (shown by ``python -m isd.study --help``).
KEYS = {
    "road_class": "ISO 8608 road class, one of A–H",
    "speed_kmh": f"vehicle speed [km/h], in [{SPEED_RANGE_KMH[0]:g}, {SPEED_RANGE_KMH[1]:g}]",
    "road_form": "'standard' (ISO 8608 constants) or 'paper' (the study's first-order road)",
    "white_noise": "convention of the road's white noise: " + ", ".join(WHITE_NOISE),
    "seed": "seed of the optimiser and the time simulation, an integer >= 0",
    "particles": "PSO particles, an integer in [2, 10000]",
    "iterations": "PSO iterations, an integer in [1, 100000]",
    "weights": "[w1, w2, w3] of Formula 9 (seat RMS, SWS, transmissibility), >= 0",
    "alphas": "SWS limits of the trade-off curve, multiples of the passive seat's SWS",
    "sim_duration": "length of the time-domain cross-check [s]",
    "sim_dt": "its step [s], < sim_duration/100, at most 5e6 steps",
    "params": "overrides of netlists/lib/paper_params.lib, e.g. {\"k1\": 15000} [SI units], "
              "each > 0 and within a factor 1e6 of its bundled value",
    "nonlinear_duration": "length of each transient run with end-stops and friction [s] "
                          "(after 5 s of settling; 0: not run; each 100 s run takes about "
                          "30 s of a core)",
    "nonlinear_dt": "the road's PWL step and the output step of those runs [s]",
    "endstop_gap": "free travel of the seat to each end-stop, ± [m]",
    "endstop_k": "stiffness of an end-stop beyond the free travel [N/m]",
    "endstop_c": "damping of an end-stop while in contact [N*s/m]",
    "friction_f0": "Coulomb friction of the seat linkage [N] (0: none)",
    "friction_v0": "width of the friction's stick band, F = f0*tanh(v/v0) [m/s]",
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


#: A bound that keeps a run finite: 5e6 steps of the time cross-check (~1 GB of states;
#: the default is 1e6).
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
    keys = Keys(ConfigError, path)
    keys.known(data, {f.name for f in fields(StudyConfig)})
    kw = dict(data)
    for key in ("weights", "alphas"):
        if key in kw:
            if not isinstance(kw[key], list):
                keys.fail(key, "a list of numbers", kw[key])
            kw[key] = tuple(kw[key])
    if "params" in kw:
        keys.table("params", kw["params"])
    try:
        return StudyConfig(**kw)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    except (TypeError, AttributeError) as exc:
        raise ConfigError(f"{path}: {exc}") from None
