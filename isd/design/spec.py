"""The optimisation specification of ``python -m isd.optimize SPEC.toml``.

Example (every key is documented in ``python -m isd.optimize --help``):

.. code-block:: toml

    netlist = "seat_isd_network.net"      # relative to this file, or a bundled netlist
    reference = "seat_passive.net"        # the design the objective is normalised by

    [input]                               # ISO 8608 road, first-order model
    road_class = "C"
    speed_kmh = 36
    vehicle = "quarter_car.net"           # one-way; omit for a two-way netlist

    [variables]
    c11 = { low = 10, high = 2e4 }        # log scale by default
    b0  = { low = 0, high = 200, scale = "linear" }

    [objective]
    terms = { "rms.seat" = 1.0 }

    [[constraints]]
    metric = "sws"
    max = 1.0                             # × the reference's value

    [optimizer]
    method = "pso"                        # or "de"
    particles = 40
    iterations = 200
    seed = 1
    polish = true

Every problem is a :class:`isd.errors.SpecError` naming the key.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from isd.defaults import ITERATIONS, PARTICLES, PENALTY, ROAD_CLASS, SPEED_KMH
from isd.errors import SpecError
from isd.ride.road import WHITE_NOISE, checked_class, checked_speed
from isd.validate import Keys

TOP_KEYS = {"netlist", "reference", "input", "variables", "objective", "constraints",
            "optimizer", "roles", "params"}
INPUT_KEYS = {"road_class", "speed_kmh", "road_form", "white_noise", "vehicle"}
OPTIMIZER_KEYS = {"method", "particles", "iterations", "seed", "polish", "init"}


@dataclass(frozen=True)
class Spec:
    """A validated specification (paths resolved, SI units).

    Attributes
    ----------
    path : Path
    netlist, reference, vehicle : Path or None
    road : dict
        ``road_class``, ``speed_kmh`` [km/h], ``road_form``, ``white_noise``.
    variables : tuple of (name, low, high, scale)
    terms : tuple of (metric, weight)
    normalise : bool
    penalty : float
    constraints : tuple of (metric, max, relative)
    method : str
    particles, iterations, seed : int
    polish : bool
    init : bool
        Seed one particle with the netlist's own values.
    roles : dict
        Role overrides (see :meth:`isd.seat.roles.Roles.override`).
    params : dict
        ``.param`` overrides for every netlist of the spec.
    """

    path: Path
    netlist: Path
    reference: Path | None
    vehicle: Path | None
    road: dict
    variables: tuple[tuple[str, float, float, str], ...]
    terms: tuple[tuple[str, float], ...]
    normalise: bool = True
    penalty: float = PENALTY
    constraints: tuple[tuple[str, float, bool], ...] = ()
    method: str = "pso"
    particles: int = PARTICLES
    iterations: int = ITERATIONS
    seed: int = 1
    polish: bool = True
    init: bool = True
    roles: dict = field(default_factory=dict)
    params: dict = field(default_factory=dict)


def load_spec(path: str | os.PathLike) -> Spec:
    """Read and validate a TOML specification.

    Raises
    ------
    SpecError
        Naming the file and the key (``input.speed_kmh``, ``variables.c11.low``).
    """
    import tomllib

    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise SpecError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise SpecError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{path}: invalid TOML: {exc}") from None
    try:
        return _build(path, data)
    except SpecError as exc:
        raise SpecError(f"{path}: {exc}") from None


def _build(path: Path, data: dict) -> Spec:
    keys = Keys(SpecError)  # load_spec prefixes the file
    keys.known(data, TOP_KEYS)
    base = path.resolve().parent
    netlist = _netlist(keys, data.get("netlist"), "netlist", base, required=True)
    reference = _netlist(keys, data.get("reference"), "reference", base)
    inp = keys.table("input", data.get("input", {}))
    keys.known(inp, INPUT_KEYS, "input.")
    road_class = checked_class(keys, "input.road_class", inp.get("road_class", ROAD_CLASS))
    speed = checked_speed(keys, "input.speed_kmh", inp.get("speed_kmh", SPEED_KMH))
    form = keys.choice("input.road_form", inp.get("road_form", "standard"), ("standard", "paper"))
    noise = keys.choice("input.white_noise", inp.get("white_noise", "one-sided-unit"), WHITE_NOISE)
    vehicle = _netlist(keys, inp.get("vehicle"), "input.vehicle", base)
    variables = []
    vt = keys.table("variables", data.get("variables"), required=True)
    if not vt:
        keys.fail("variables", "", why="at least one design variable is needed")
    for name, v in vt.items():
        key = f"variables.{name}"
        v = keys.table(key, v)
        keys.known(v, {"low", "high", "scale"}, key + ".")
        if "low" not in v or "high" not in v:
            keys.fail(key, "", why="needs low and high (SI units of the parameter)")
        low = keys.number(f"{key}.low", v["low"], -1e30, 1e30)
        high = keys.number(f"{key}.high", v["high"], -1e30, 1e30)
        scale = keys.choice(f"{key}.scale", v.get("scale", "log" if low > 0 else "linear"),
                            ("log", "linear"))
        if not low < high:
            keys.fail(key, "", why=f"need low < high, got {low!r} and {high!r}")
        if scale == "log" and low <= 0:
            keys.fail(f"{key}.low", "> 0 for a log scale", low)
        variables.append((name.lower(), low, high, scale))
    obj = keys.table("objective", data.get("objective"), required=True)
    keys.known(obj, {"terms", "normalise", "penalty"}, "objective.")
    terms_t = keys.table("objective.terms", obj.get("terms"), required=True)
    terms = tuple((str(m), keys.number(f"objective.terms.{m}", w, 0.0, 1e12))
                  for m, w in terms_t.items())
    if not terms or sum(w for _, w in terms) <= 0:
        keys.fail("objective.terms", "", why="give at least one metric with a weight > 0")
    normalise = keys.boolean("objective.normalise", obj.get("normalise", True))
    penalty = keys.number("objective.penalty", obj.get("penalty", PENALTY), 0.0, 1e12)
    cons = []
    cl = data.get("constraints", [])
    if not isinstance(cl, list):
        keys.fail("constraints", "an array of tables ([[constraints]])", cl)
    for i, c in enumerate(cl):
        key = f"constraints[{i}]"
        c = keys.table(key, c)
        keys.known(c, {"metric", "max", "relative"}, key + ".")
        metric = keys.text(f"{key}.metric", c.get("metric"), "a metric name such as \"sws\"")
        cons.append((metric, keys.number(f"{key}.max", c.get("max"), 0.0, 1e30),
                     keys.boolean(f"{key}.relative", c.get("relative", True))))
    opt = keys.table("optimizer", data.get("optimizer", {}))
    keys.known(opt, OPTIMIZER_KEYS, "optimizer.")
    method = keys.choice("optimizer.method", opt.get("method", "pso"), ("pso", "de"))
    particles = keys.integer("optimizer.particles", opt.get("particles", PARTICLES), 2, 10_000)
    iterations = keys.integer("optimizer.iterations", opt.get("iterations", ITERATIONS), 1, 100_000)
    seed = keys.integer("optimizer.seed", opt.get("seed", 1), 0, 2 ** 63 - 1)
    polish = keys.boolean("optimizer.polish", opt.get("polish", True))
    init = keys.boolean("optimizer.init", opt.get("init", True))
    roles = keys.table("roles", data.get("roles", {}))
    params = keys.table("params", data.get("params", {}))
    for k, v in params.items():
        keys.number(f"params.{k}", v, -1e300, 1e300)
    needs_ref = normalise or any(rel for _, _, rel in cons)
    if needs_ref and reference is None:
        keys.fail("reference", "", why="a normalised objective or a relative constraint needs "
                  "a reference netlist (or set objective.normalise = false and relative = false)")
    return Spec(path, netlist, reference, vehicle,
                {"road_class": road_class, "speed_kmh": speed, "road_form": form,
                 "white_noise": noise}, tuple(variables), terms, normalise, penalty, tuple(cons),
                method, particles, iterations, seed, polish, init, dict(roles), dict(params))


def _netlist(keys: Keys, value, key: str, base: Path, required: bool = False) -> Path | None:
    if value is None:
        if required:
            keys.fail(key, "", why="missing (the path of a .net file)")
        return None
    if not isinstance(value, str) or not value:
        keys.fail(key, "a path string", value)
    p = Path(value)
    cand = p if p.is_absolute() else base / p
    if cand.is_file():
        return cand
    from isd.seat.models import NETLISTS
    if (NETLISTS / value).is_file():
        return NETLISTS / value
    keys.fail(key, "", why=f"no file '{value}' (looked in {base} and the bundled netlists/)")
