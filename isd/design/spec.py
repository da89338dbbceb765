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

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from isd.errors import SpecError
from isd.ride.road import ISO_CLASSES, WHITE_NOISE

TOP_KEYS = {"netlist", "reference", "input", "variables", "objective", "constraints",
            "optimizer", "roles", "params"}
INPUT_KEYS = {"road_class", "speed_kmh", "road_form", "white_noise", "vehicle"}
OPTIMIZER_KEYS = {"method", "particles", "iterations", "seed", "polish", "init"}
#: Physical bounds of the inputs (beyond them a number is a typo, not a road).
SPEED_RANGE_KMH = (0.1, 500.0)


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
    penalty: float = 100.0
    constraints: tuple[tuple[str, float, bool], ...] = ()
    method: str = "pso"
    particles: int = 40
    iterations: int = 200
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
    _known(data, TOP_KEYS, "")
    base = path.resolve().parent
    netlist = _netlist(data.get("netlist"), "netlist", base, required=True)
    reference = _netlist(data.get("reference"), "reference", base)
    inp = _table(data.get("input", {}), "input")
    _known(inp, INPUT_KEYS, "input.")
    road_class = inp.get("road_class", "C")
    if not (isinstance(road_class, str) and road_class.upper() in ISO_CLASSES):
        raise SpecError(f"input.road_class: one of {', '.join(ISO_CLASSES)}, got {road_class!r}")
    speed = _number(inp.get("speed_kmh", 36.0), "input.speed_kmh", "km/h", *SPEED_RANGE_KMH)
    form = inp.get("road_form", "standard")
    if form not in ("standard", "paper"):
        raise SpecError(f"input.road_form: 'standard' or 'paper', got {form!r}")
    noise = inp.get("white_noise", "one-sided-unit")
    if noise not in WHITE_NOISE:
        raise SpecError(f"input.white_noise: one of {', '.join(WHITE_NOISE)}, got {noise!r}")
    vehicle = _netlist(inp.get("vehicle"), "input.vehicle", base)
    variables = []
    vt = _table(data.get("variables"), "variables", required=True)
    if not vt:
        raise SpecError("variables: at least one design variable is needed")
    for name, v in vt.items():
        key = f"variables.{name}"
        v = _table(v, key)
        _known(v, {"low", "high", "scale"}, key + ".")
        if "low" not in v or "high" not in v:
            raise SpecError(f"{key}: needs low and high (SI units of the parameter)")
        low = _number(v["low"], f"{key}.low", "", -1e30, 1e30)
        high = _number(v["high"], f"{key}.high", "", -1e30, 1e30)
        scale = v.get("scale", "log" if low > 0 else "linear")
        if scale not in ("log", "linear"):
            raise SpecError(f"{key}.scale: 'log' or 'linear', got {scale!r}")
        if not low < high:
            raise SpecError(f"{key}: need low < high, got {low!r} and {high!r}")
        if scale == "log" and low <= 0:
            raise SpecError(f"{key}.low: a log scale needs low > 0, got {low!r}")
        variables.append((name.lower(), low, high, scale))
    obj = _table(data.get("objective"), "objective", required=True)
    _known(obj, {"terms", "normalise", "penalty"}, "objective.")
    terms_t = _table(obj.get("terms"), "objective.terms", required=True)
    terms = tuple((str(m), _number(w, f"objective.terms.{m}", "", 0.0, 1e12))
                  for m, w in terms_t.items())
    if not terms or sum(w for _, w in terms) <= 0:
        raise SpecError("objective.terms: give at least one metric with a weight > 0")
    normalise = _bool(obj.get("normalise", True), "objective.normalise")
    penalty = _number(obj.get("penalty", 100.0), "objective.penalty", "", 0.0, 1e12)
    cons = []
    cl = data.get("constraints", [])
    if not isinstance(cl, list):
        raise SpecError("constraints: expected an array of tables ([[constraints]])")
    for i, c in enumerate(cl):
        key = f"constraints[{i}]"
        c = _table(c, key)
        _known(c, {"metric", "max", "relative"}, key + ".")
        if not isinstance(c.get("metric"), str):
            raise SpecError(f"{key}.metric: a metric name such as \"sws\"")
        cons.append((c["metric"], _number(c.get("max"), f"{key}.max", "", 0.0, 1e30),
                     _bool(c.get("relative", True), f"{key}.relative")))
    opt = _table(data.get("optimizer", {}), "optimizer")
    _known(opt, OPTIMIZER_KEYS, "optimizer.")
    method = opt.get("method", "pso")
    if method not in ("pso", "de"):
        raise SpecError(f"optimizer.method: 'pso' or 'de', got {method!r}")
    particles = _integer(opt.get("particles", 40), "optimizer.particles", 2, 10_000)
    iterations = _integer(opt.get("iterations", 200), "optimizer.iterations", 1, 100_000)
    seed = _integer(opt.get("seed", 1), "optimizer.seed", 0, 2 ** 63 - 1)
    polish = _bool(opt.get("polish", True), "optimizer.polish")
    init = _bool(opt.get("init", True), "optimizer.init")
    roles = _table(data.get("roles", {}), "roles")
    params = _table(data.get("params", {}), "params")
    for k, v in params.items():
        _number(v, f"params.{k}", "", -1e300, 1e300)
    needs_ref = normalise or any(rel for _, _, rel in cons)
    if needs_ref and reference is None:
        raise SpecError("reference: a normalised objective or a relative constraint needs a "
                        "reference netlist (or set objective.normalise = false and relative = false)")
    return Spec(path, netlist, reference, vehicle,
                {"road_class": road_class.upper(), "speed_kmh": speed, "road_form": form,
                 "white_noise": noise}, tuple(variables), terms, normalise, penalty, tuple(cons),
                method, particles, iterations, seed, polish, init, dict(roles), dict(params))


def _known(table: dict, known: set[str], prefix: str) -> None:
    unknown = sorted(set(table) - known)
    if unknown:
        raise SpecError(f"{prefix}{unknown[0]}: unknown key (known: {', '.join(sorted(known))})")


def _table(value, key: str, required: bool = False) -> dict:
    if value is None:
        if required:
            raise SpecError(f"{key}: missing (a table is required)")
        return {}
    if not isinstance(value, dict):
        raise SpecError(f"{key}: expected a table, got {type(value).__name__}")
    return value


def _netlist(value, key: str, base: Path, required: bool = False) -> Path | None:
    if value is None:
        if required:
            raise SpecError(f"{key}: missing (the path of a .net file)")
        return None
    if not isinstance(value, str) or not value:
        raise SpecError(f"{key}: expected a path string, got {value!r}")
    p = Path(value)
    cand = p if p.is_absolute() else base / p
    if cand.is_file():
        return cand
    from isd.seat.models import NETLISTS
    if (NETLISTS / value).is_file():
        return NETLISTS / value
    raise SpecError(f"{key}: no file '{value}' (looked in {base} and the bundled netlists/)")


def _number(value, key: str, unit: str, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SpecError(f"{key}: expected a number{' [' + unit + ']' if unit else ''}, got {value!r}")
    try:
        v = float(value)
    except OverflowError:
        raise SpecError(f"{key}: {str(value)[:20]}… is too large") from None
    if not math.isfinite(v) or not low <= v <= high:
        raise SpecError(f"{key}: expected a finite number in [{low:g}, {high:g}]"
                        f"{' ' + unit if unit else ''}, got {v!r}")
    return v


def _integer(value, key: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise SpecError(f"{key}: expected an integer in [{low}, {high}], got {value!r}")
    return value


def _bool(value, key: str) -> bool:
    if not isinstance(value, bool):
        raise SpecError(f"{key}: expected true or false, got {value!r}")
    return value
