"""The ride-comfort study, end to end: ``python -m isd.study [--out DIR] [--seed N]``.

On the bundled default (the paper's parameters) it reads the models from
``netlists/`` (roles from their ``*@`` declarations), reproduces the study
(Table 5, acceleration PSDs, the sinusoidal sweep, the k1 × b0 sensitivity
map), optimises the seat's network values and b0 on the netlist itself
(:mod:`isd.design.space`, :mod:`isd.optimize`), repeats the comparison with the seat
loading the vehicle (two-way coupling, :mod:`isd.study.two_way`), checks the optimum by three further
methods, and writes a report.

Conventions (also written into ``summary.json``): mobility analogy; one-sided
PSDs; ISO 8608 road, first-order model with white noise of the configured
convention; exact stationary (Lyapunov) RMS values; accelerations unweighted
unless labelled Wk.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from analog.ac import ac
from analog.mna import assemble
from analog.statespace import state_space
from analog.stochastic import augment, filter_variance, simulate, stationary
from circuits import Probe
from isd.defaults import INTEGRAL_CHECK_RTOL, NETLIST_CHECK_RTOL, SIMULATION_CHECK_SIGMA
from isd.design import check
from isd.design import optimize as op
from isd.design.polish import polish
from isd.design.space import DesignSpace, Variable
from isd.errors import CheckError
from isd.ride.comfort import (
    append_filter,
    rms_with_error,
    stationary_variance,
    vdv,
    vdv_gaussian,
)
from isd.ride.comfort_metrics import FORMULA9_METRICS, formula9_terms
from isd.ride.road import Road
from isd.seat.models import SEATS, base_filter, load, netlist_metrics, seat_response
from isd.seat.roles import roles_of
from isd.study import two_way as coupled
from isd.study.config import StudyConfig

#: Table 5 of the study as printed: RMS [m/s²] passive, ISD, improvement [%].
PAPER_TABLE5 = {
    "head": (0.5982, 0.4855, 18.33), "upper_trunk": (0.5820, 0.4152, 27.59),
    "viscera": (0.7330, 0.4817, 34.24), "pelvis": (0.5500, 0.3533, 36.36),
    "seat": (0.4851, 0.4099, 16.33), "transmissibility": (0.7598, 0.6420, 15.78),
}
#: The study's search, written once: netlists/optimize_seat.toml (its [variables] are the
#: .params of seat_isd_network.net's network c11 ∥ [k11 — (c33 ∥ (c22 — b1))] and b0).
SPEC = "optimize_seat.toml"


def _variables() -> tuple[Variable, ...]:
    from isd.design.spec import load_spec
    from isd.seat.models import NETLISTS
    return tuple(Variable(*v) for v in load_spec(NETLISTS / SPEC).variables)


VARIABLES = _variables()
NETWORK = tuple(v.name for v in VARIABLES)
#: The "batched equals netlist" checks (:mod:`isd.design.check`), one per optimisation.
NETLIST_CHECKS = ("batched_vs_netlist_rel", "wk_optimum_batched_vs_netlist_rel",
                  "paper_objective_batched_vs_netlist_rel", "tradeoff_batched_vs_netlist_rel",
                  "two_way_batched_vs_netlist_rel")
#: Tolerances of the self-checks (relative; the simulation in standard errors); read-only.
CHECKS = MappingProxyType({**{name: NETLIST_CHECK_RTOL for name in NETLIST_CHECKS},
                           "integral_vs_exact_rel": INTEGRAL_CHECK_RTOL,
                           "simulation_sigma": SIMULATION_CHECK_SIGMA})


@dataclass(frozen=True)
class StudyResult:
    """Numbers of one study run (figures and files are written by isd.study.report)."""

    config: StudyConfig
    road: Road
    metrics: dict[str, dict]  # passive / paper_isd / mechatronic / optimized / optimized_wk
    paper_design: dict[str, float]
    optimized: op.OptimizationResult
    paper_objective: op.OptimizationResult
    tradeoff: list[dict]
    psd: dict[str, np.ndarray]
    sweep: dict[str, np.ndarray]
    sensitivity: dict[str, np.ndarray]
    checks: dict[str, float]
    timings: dict[str, float] = field(default_factory=dict)
    optimized_wk: op.OptimizationResult | None = None
    two_way: dict[str, dict] = field(default_factory=dict)
    transfer: dict[str, list[float]] = field(default_factory=dict)
    relaxed: dict | None = None  # the optimum with its bounds relaxed (relax_bounds)
    nonlinear: dict | None = None  # isd.study.nonlinear.section (nonlinear_duration > 0)


def run(config: StudyConfig = StudyConfig(), progress: bool | None = None,
        workers: int = 0) -> StudyResult:
    """Run the whole study (numerics only).

    ``workers``: the runs with end-stops (``nonlinear_duration`` > 0) on a local Dask
    cluster of that many processes (the ``search`` extra); 0: in this process.

    Raises
    ------
    CheckError
        When a self-check of the optimum exceeds its tolerance (:data:`CHECKS`).
    """
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    road = Road.iso(config.road_class, config.speed_kmh, form=config.road_form,
                    white_noise=config.white_noise)
    params = config.params or None
    base = base_filter(road, params)
    seats = {key: load(file, params) for key, file in SEATS.items()}
    reduced = {key: state_space(assemble(net)) for key, net in seats.items()}
    metrics = {key: seat_response(ss, base).to_dict() for key, ss in reduced.items()}
    isd_net = seats["paper_isd"]
    roles = roles_of(isd_net)
    roles.require("probes", "sws", "transmissibility")
    for part in ("seat", "head", "viscera"):
        if part not in roles.probes:
            raise CheckError(f"{isd_net.path}: the study needs a probe named '{part}' "
                             "(*@ probe seat=v(...) head=v(...) viscera=v(...))")
    paper_design = {n: isd_net.param(n) for n in NETWORK}
    timings["reproduce"] = time.perf_counter() - t0

    # --- optimisation on the netlist itself ----------------------------------------
    space = DesignSpace(isd_net, base, NETWORK)
    ref = netlist_metrics(reduced["passive"], base, roles_of(seats["passive"]), ["seat", "base"])
    settings = op.Settings(config.particles, config.iterations)
    rng = np.random.default_rng(config.seed)
    seat_obj = op.Objective((("rms.seat", 1.0),), (op.Constraint("sws", 1.0),))
    t1 = time.perf_counter()
    best = op.pso(op.Problem(space, VARIABLES, seat_obj, ref), rng, settings, progress, [paper_design])
    timings["pso"] = time.perf_counter() - t1
    best = polish(op.Problem(space, VARIABLES, seat_obj, ref), best)
    # an optimum on the box's edge is the box's, not the seat's: one more run shows where
    # it goes with those bounds relaxed (its own seed: the later runs are unchanged)
    relaxed = relax_bounds(space, best, seat_obj, ref, settings,
                           np.random.default_rng(config.seed + 2), progress)
    w = config.weights
    paper_obj = op.Objective(formula9_terms(w), tuple(op.Constraint(m, 1.0) for m in FORMULA9_METRICS))
    paper = op.pso(op.Problem(space, VARIABLES, paper_obj, ref), rng, settings, progress, [paper_design])
    wk_obj = op.Objective((("wk.seat", 1.0),), (op.Constraint("sws", 1.0),))
    best_wk = op.pso(op.Problem(space, VARIABLES, wk_obj, ref), rng, settings, progress,
                     [paper_design, best.design])
    tradeoff = []
    for alpha in config.alphas:
        obj = op.Objective((("rms.seat", 1.0),), (op.Constraint("sws", alpha),))
        r = op.pso(op.Problem(space, VARIABLES, obj, ref), rng, settings, progress,
                   [paper_design, best.design])
        again = netlist_metrics(load(SEATS["paper_isd"], {**config.params, **r.design}), base)
        tradeoff.append({"alpha": alpha, "seat_rms": r.metrics["rms.seat"], "sws": r.metrics["sws"],
                         "sws_limit": alpha * ref["sws"],
                         "reduction": 1 - r.metrics["rms.seat"] / ref["rms.seat"],
                         "feasible": r.feasible, "design": r.design,
                         "netlist_check_rel": check.batched_vs_netlist(r.metrics, again, obj.metrics)[0]})
    timings["optimisation"] = time.perf_counter() - t1

    # --- the optimum checked by the netlist path, a frequency integral, a simulation --
    t1 = time.perf_counter()
    opt_net = load(SEATS["paper_isd"], {**config.params, **best.design})
    opt_ss = state_space(assemble(opt_net))
    metrics["optimized"] = seat_response(opt_ss, base).to_dict()
    wk_net = load(SEATS["paper_isd"], {**config.params, **best_wk.design})
    metrics["optimized_wk"] = seat_response(wk_net, base).to_dict()
    checks = _cross_checks(opt_ss, base, best, config, np.random.default_rng(config.seed + 1), roles)
    checks["wk_optimum_batched_vs_netlist_rel"] = check.batched_vs_netlist(
        best_wk.metrics, {"wk.seat": metrics["optimized_wk"]["wk_rms"]["seat"]})[0]
    checks["paper_objective_batched_vs_netlist_rel"] = check.batched_vs_netlist(
        paper.metrics, netlist_metrics(load(SEATS["paper_isd"], {**config.params, **paper.design}),
                                       base))[0]
    checks["tradeoff_batched_vs_netlist_rel"] = max(
        (t["netlist_check_rel"] for t in tradeoff), default=0.0)
    timings["checks"] = time.perf_counter() - t1

    # --- figures' data: PSDs, sweeps, sensitivity map --------------------------------
    psd = _psds(reduced | {"optimized": opt_ss}, base, roles)
    sweep = _sweeps(seats | {"optimized": opt_net}, load("quarter_car", params), roles)
    t1 = time.perf_counter()
    sensitivity = _sensitivity(isd_net, base)
    timings["sensitivity_map"] = time.perf_counter() - t1

    # --- two-way coupling: the seat loads the vehicle body ----------------------------
    t1 = time.perf_counter()
    two_way = coupled.run(road, config, VARIABLES, paper_design, best.design, ref["sws"],
                          settings, rng, progress)
    timings["two_way"] = time.perf_counter() - t1
    checks.update(two_way.pop("check"))
    two_way["attribution"] = coupled.attribution(metrics["optimized"], metrics["passive"],
                                                 two_way)
    enforce(checks)  # before the runs with end-stops: minutes not spent on a failed study
    nonlinear = None
    if config.nonlinear_duration > 0:
        t1 = time.perf_counter()
        nonlinear = _nonlinear(config, {**seats, "optimized": opt_net}, progress, workers)
        timings["nonlinear"] = time.perf_counter() - t1
    timings["total"] = time.perf_counter() - t0
    result = StudyResult(config, road, metrics, paper_design, best, paper, tradeoff, psd, sweep,
                         sensitivity, checks, timings, best_wk, two_way,
                         _transfer(opt_net, roles), relaxed, nonlinear)
    return result


def relax_bounds(space, best: op.OptimizationResult, objective, ref, settings, rng,
                 progress=None) -> dict | None:
    """Re-optimise with the bounds ``best`` sits on relaxed, or None if it sits on none.

    A log-scale bound moves by :data:`isd.defaults.RELAX_FACTOR` (÷ a low, × a high); a
    linear one by one range width, never below 0 when the range starts at or above 0 (an
    element value cannot be negative: that bound is physical and stays, with that reason).

    Returns
    -------
    dict or None
        ``at_bounds`` (name → side), ``bounds`` (name → [low, high] of the relaxed run),
        ``reasons`` (name → why a bound was kept), ``result`` (OptimizationResult).
    """
    from isd.defaults import RELAX_FACTOR

    if not best.at_bounds:
        return None
    relaxed, bounds, reasons = [], {}, {}
    for v in VARIABLES:
        side, low, high = best.at_bounds.get(v.name), v.low, v.high
        if side == "low" and v.scale == "log":
            low = v.low / RELAX_FACTOR
        elif side == "high" and v.scale == "log":
            high = v.high * RELAX_FACTOR
        elif side == "low":
            low = v.low - (v.high - v.low) if v.low < 0 else max(0.0, v.low - (v.high - v.low))
            if low == v.low:
                reasons[v.name] = "an element value cannot be negative (passivity)"
        elif side == "high":
            high = v.high + (v.high - v.low)
        if side:
            bounds[v.name] = [low, high]
        relaxed.append(Variable(v.name, low, high, v.scale))
    if len(reasons) == len(best.at_bounds):
        return {"at_bounds": dict(best.at_bounds), "bounds": bounds, "reasons": reasons,
                "result": None}
    problem = op.Problem(space, relaxed, objective, ref)
    result = polish(problem, op.pso(problem, rng, settings, progress, [best.design]))
    return {"at_bounds": dict(best.at_bounds), "bounds": bounds, "reasons": reasons,
            "result": result}


def enforce(checks: dict[str, float]) -> None:
    """Raise :class:`CheckError` naming the first check beyond its tolerance (:data:`CHECKS`;
    the batched-vs-netlist ones through :func:`isd.design.check.require`)."""
    for name, tol in CHECKS.items():
        value = checks.get(name)
        if value is None:
            continue
        if name in NETLIST_CHECKS:
            check.require(name, value, tol)
        elif not value <= tol:
            raise CheckError(f"self-check '{name}' failed: {value:.3g} > {tol:g}")


def _transfer(net, roles) -> dict[str, list[float]]:
    """T(s) of the optimum's network (numerator, denominator, highest power first) [N·s/m]."""
    from isd.seat.networks_tf import declared_network_tf
    num, den = declared_network_tf(net)
    return {"numerator": [float(x) for x in num], "denominator": [float(x) for x in den]}


def _psds(reduced, base, roles) -> dict[str, np.ndarray]:
    """One-sided acceleration PSDs of seat and head [(m/s²)²/Hz] (Fig. 7)."""
    f = np.logspace(np.log10(0.05), np.log10(50.0), 800)
    out = {"freq": f}
    probes = [Probe.from_text(roles.probes[p]) for p in ("seat", "head")]
    for key in ("passive", "paper_isd", "optimized"):
        ss = reduced[key]
        st = stationary(ss, roles.source, base, ss.system.output_matrix(probes), derivative=True)
        out[key] = st.output_psd(f)
    return out


def _sweeps(nets, vehicle, roles) -> dict[str, np.ndarray]:
    """|a_part / a_base| for a harmonic base motion, and through the quarter car (Figs. 8–9)."""
    from isd.seat.transmissibility import transmissibility
    f = np.logspace(np.log10(0.5), np.log10(20.0), 976)
    out = {"freq": f}
    parts = ("head", "viscera", "seat")
    vroles = roles_of(vehicle)
    qc = ac(vehicle, f, probes=[vroles.output])[Probe.from_text(vroles.output).text]
    for key in ("passive", "paper_isd", "mechatronic", "optimized"):
        for part, t in transmissibility(nets[key], f, parts, roles).items():
            out[f"{key}.{part}"] = t
            out[f"road.{key}.{part}"] = np.abs(qc) * t
    return out


def _sensitivity(isd_net, base) -> dict[str, np.ndarray]:
    """Head RMS over a 50 × 50 k1 × b0 grid with the paper's T(s) (Figs. 10–11); the grid
    covers the paper's design (b0 = 87.93 kg, k1 = 15 kN/m)."""
    k1g, b0g = np.linspace(5e3, 25e3, 50), np.linspace(0.0, 120.0, 50)
    K1, B0 = np.meshgrid(k1g, b0g, indexing="ij")
    space = DesignSpace(isd_net, base, ["k1", "b0"])
    m = space.metrics({"k1": K1.ravel(), "b0": B0.ravel()})
    return {"k1": k1g, "b0": b0g, "head_rms": m["rms.head"].reshape(K1.shape),
            "paper": np.array([isd_net.param("k1"), isd_net.param("b0")])}


def _nonlinear(config: StudyConfig, seats: dict, progress=None, workers: int = 0) -> dict:
    """The seats with end-stops and friction (:func:`isd.study.nonlinear.section`), with
    the linear study's metrics of each seat on each of its roads."""
    from isd.seat.models import NETLISTS, VEHICLE
    from isd.study import nonlinear as nl

    lib = NETLISTS / "lib" / "nonlinear.lib"
    if not lib.is_file():
        raise CheckError(f"the nonlinear section needs {lib} (its endstop and coulomb "
                         "subcircuits)")
    params = config.params or None
    linear = {}
    for key, (cls, speed) in nl.SCENARIOS.items():
        base = base_filter(Road.iso(cls, speed, form=config.road_form,
                                    white_noise=config.white_noise), params)
        linear[key] = {d: seat_response(seats[d], base).to_dict() for d in nl.DESIGNS}
    say = (lambda text: print(text, flush=True)) if progress else None
    return nl.section(config, {d: seats[d] for d in nl.DESIGNS}, load(VEHICLE, params),
                      lib.read_text(encoding="utf-8"), linear, say, workers)


def _cross_checks(ss, base, best: op.OptimizationResult, config: StudyConfig, rng: np.random.Generator,
                  roles) -> dict:
    system = ss.system
    L = system.output_matrix([Probe.from_text(roles.probes["seat"])])
    exact = stationary(ss, roles.source, base, L, derivative=True)
    # (1) netlist path vs the batched evaluation of the optimiser
    batched_vs_netlist = check.batched_vs_netlist(best.metrics, {"rms.seat": float(exact.rms[0])})[0]
    # (2) frequency integral ∫ PSD df on a graded grid up to 200 Hz
    f = np.concatenate([np.linspace(0, 2, 4001)[:-1], np.linspace(2, 20, 9001)[:-1],
                        np.linspace(20, 200, 9001)])
    integral = float(np.sqrt(np.trapezoid(exact.output_psd(f)[:, 0], f)))
    # (3) a long seeded time simulation, exact in distribution; error from batch means.
    # The Wk-weighted seat acceleration rides along for the time-domain VDV.
    A, B, C = augment(ss, roles.source, base, L, derivative=True)
    A, B, C = append_filter(A, B, C, [0], "wk")
    wk_exact = float(np.sqrt(stationary_variance(A, B, C, base.psd)[1]))
    steps = int(config.sim_duration / config.sim_dt)
    sim = simulate(A, B, C, base.psd, config.sim_dt, steps, rng, burn_in=int(20 / config.sim_dt))
    y, yw = sim[:, 0], sim[:, 1]
    sim_rms, sim_err = rms_with_error(y)
    return {"exact_seat_rms": float(exact.rms[0]), "batched_vs_netlist_rel": float(batched_vs_netlist),
            "frequency_integral_seat_rms": integral,
            "integral_vs_exact_rel": abs(integral - exact.rms[0]) / exact.rms[0],
            "simulation_seat_rms": sim_rms, "simulation_std_error": sim_err,
            "simulation_sigma": abs(sim_rms - exact.rms[0]) / sim_err,
            "wk_seat_rms_exact": wk_exact, "wk_seat_rms_simulation": float(np.sqrt(np.mean(yw ** 2))),
            "vdv_wk_seat_simulation": float(vdv(yw, config.sim_dt)),
            "vdv_wk_seat_gaussian_expected": float(vdv_gaussian(wk_exact, config.sim_duration)),
            "vdv_duration_s": config.sim_duration,
            "base_rms_exact": float(np.sqrt(filter_variance(base, derivative=True)))}


def improvements(a: dict, b: dict) -> dict[str, float]:
    """Relative reductions [%] from design a to design b (RMS values and T)."""
    out = {part: 100 * (1 - b["rms"][part] / a["rms"][part]) for part in
           ("head", "upper_trunk", "viscera", "pelvis", "seat")}
    out["transmissibility"] = 100 * (1 - b["transmissibility"] / a["transmissibility"])
    out["sws"] = 100 * (1 - b["sws"] / a["sws"])
    return out


def paper_recomputed() -> dict[str, float]:
    """The study's improvements recomputed from its own Table 5 RMS values [%]."""
    return {k: 100 * (1 - v[1] / v[0]) for k, v in PAPER_TABLE5.items()}


def sweep_peaks(sweep: dict[str, np.ndarray], low: float = 8.0,
                prefix: str = "") -> dict[str, dict[str, float]]:
    """Low-frequency (< ``low`` Hz) resonance peak of each curve and its reduction [%].

    ``prefix="road."`` uses the curves for a harmonic road input.
    """
    f = sweep["freq"]
    band = f < low
    out: dict[str, dict[str, float]] = {}
    for part in ("head", "viscera", "seat"):
        pas = sweep[f"{prefix}passive.{part}"][band]
        isd = sweep[f"{prefix}paper_isd.{part}"][band]
        out[part] = {"passive_peak": float(pas.max()), "passive_f": float(f[band][pas.argmax()]),
                     "isd_peak": float(isd.max()), "isd_f": float(f[band][isd.argmax()]),
                     "reduction": 100 * (1 - isd.max() / pas.max())}
    return out

