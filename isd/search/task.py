"""One task of the network search: optimise one network on one road scenario.

The seat is ``netlists/seat_tnet.net`` (spring k1 ∥ inerter b0 ∥ network T(s)
between base and seat, the five-DOF human above) with its ``.include`` files
inlined (:func:`seat_template`), so a task's netlist text runs anywhere; the
network's ``.subckt TNET`` (:func:`isd.search.enumerate.subckt`) replaces the
library class.  Search parameters carry the prefix ``t_`` (``t_c1``, ``t_k1``,
``t_b1`` for the network's elements, ``t_b0`` for the seat's inerter) so that
they never clash with the human's c2…c5, k2…k5 or the seat's k1.

:func:`evaluate` is a pure function of plain data (a task dictionary, see
:func:`make_task`) that never raises: it runs on a Dask worker or in the
calling process with identical results, since the PSO seed derives from the
search seed, the network and the scenario (:func:`task_seed`).

Objective (the study's): seat RMS acceleration [m/s²] relative to the passive
seat, with SWS ≤ the passive seat's SWS; Formula 9's
J = (BA/BAp + SWS/SWSp + T/Tp)/3 is recorded at the optimum.
"""
from __future__ import annotations

import hashlib
import json
import math
import re
import time
import warnings
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping, Sequence

from isd.defaults import (
    NETLIST_CHECK_RTOL,
    PARTICLES,
    SEARCH_ITERATIONS,
    SEARCH_POLISH_ITERATIONS,
    SEARCH_POLISH_STALL,
)
from isd.search.enumerate import (
    element_names,
    element_values,
    expression,
    parse_expression,
    size,
    subckt,
)

#: Prefix of the search's global parameters.
PREFIX = "t_"
#: The seat inerter's design parameter.
B0 = PREFIX + "b0"
#: Element ranges per kind (log scale): dampers [N·s/m], springs [N/m], inerters [kg].
RANGES = {"c": (1.0, 2.0e4), "k": (100.0, 1.0e6), "b": (1.0, 2000.0)}
#: The seat inerter's range [kg] (linear: it may vanish).
B0_RANGE = (0.0, 200.0)
#: A seat inerter below this [kg] is removed (set to 0): the batched evaluator loses
#: accuracy on nearly vanishing elements (a polish may stop a rounding error off the bound).
B0_ZERO = 1e-6
#: Default optimiser settings (read-only).
SETTINGS = MappingProxyType({"particles": PARTICLES, "iterations": SEARCH_ITERATIONS, "polish": True})
#: Where the network block goes in a seat template.
MARKER = "* TNET-BLOCK"
_XT = re.compile(r"^(Xt\s+\S+\s+\S+\s+)tnet_\w+\s*$", re.I | re.M)
_CB0 = re.compile(r"^(Cb0\s+\S+\s+\S+\s+)\{b0\}\s*$", re.I | re.M)
_INCLUDE = re.compile(r"^\.include\s+(\S+)\s*$", re.I | re.M)


# --------------------------------------------------------------------------- netlist texts
def inline(path: str | Path, skip: tuple[str, ...] = ()) -> str:
    """A netlist file's text with its ``.include`` files inlined (their comment
    lines dropped); includes whose file name is in ``skip`` become :data:`MARKER`."""
    path = Path(path)

    def body(m: re.Match) -> str:
        target = Path(m.group(1))
        if target.name in skip:
            return MARKER
        target = target if target.is_absolute() else path.parent / target
        lines = [ln for ln in inline(target).splitlines() if ln.strip() and not ln.startswith("*")]
        return "\n".join([f"* --- {m.group(1)}"] + lines)

    return _INCLUDE.sub(body, path.read_text(encoding="utf-8"))


def seat_template(path: str | Path | None = None) -> str:
    """The self-contained seat text with :data:`MARKER` where the network goes.

    Parameters
    ----------
    path : path, optional
        A seat netlist like ``netlists/seat_tnet.net`` (the default): an
        ``Xt A B tnet_<class>`` line, a ``Cb0 A B {b0}`` line and an
        ``.include`` of ``networks.lib``.

    Raises
    ------
    ValueError
        The netlist lacks one of those lines.
    """
    from isd.design.networks import LIBRARY_FILE, SEAT_FILE
    from isd.seat.models import NETLISTS

    path = Path(path) if path is not None else NETLISTS / SEAT_FILE
    text = inline(path, skip=(LIBRARY_FILE,))
    if MARKER not in text or not _XT.search(text) or not _CB0.search(text):
        raise ValueError(f"{path}: need '.include ...{LIBRARY_FILE}', 'Xt A B tnet_<class>' and "
                         "'Cb0 A B {b0}' lines to place a searched network")
    text = _XT.sub(lambda m: m.group(1) + "TNET", text, count=1)
    text = _CB0.sub(lambda m: m.group(1) + "{" + B0 + "}", text, count=1)
    return text.replace("*@ transmissibility", "*@ network Xt\n*@ transmissibility", 1)


def render(template: str, tnet: str, b0: float, parameters: Mapping[str, float] | None = None,
           title: str | None = None) -> str:
    """A seat netlist: the template with a network subcircuit and b0.

    Parameters
    ----------
    template : str
        From :func:`seat_template`.
    tnet : str
        The ``.subckt TNET p n params: …`` … ``.ends`` text.
    b0 : float
        The seat inerter [kg] (global ``.param t_b0``).
    parameters : mapping, optional
        Element name → value: the instance sets each element to a global
        ``.param t_<name>`` of that value (the design variables); without it
        the subcircuit's own defaults hold.
    title : str, optional
        Replaces the first line.
    """
    parameters = dict(parameters or {})
    block = [f".param {B0}={b0!r}"] + [f".param {PREFIX}{n}={v!r}" for n, v in parameters.items()]
    block.append(tnet.rstrip("\n"))
    text = template.replace(MARKER, "\n".join(block), 1)
    if parameters:
        args = " ".join(f"{n}={{{PREFIX}{n}}}" for n in parameters)
        text = re.sub(r"^(Xt\s+\S+\s+\S+\s+TNET)\s*$", lambda m: f"{m.group(1)} {args}", text,
                      count=1, flags=re.I | re.M)
    if title is not None:
        text = title + "\n" + text.partition("\n")[2]
    return text


def task_seed(seed: int, network: str, scenario: str) -> int:
    """The PSO seed of one task: 63 bits of SHA-256 of the search seed, the network
    expression and the scenario name (the same in every process)."""
    digest = hashlib.sha256(f"{int(seed)}\x00{network}\x00{scenario}".encode()).digest()
    return int.from_bytes(digest[:8], "big") >> 1


def make_task(network: str, scenario: Mapping[str, Any], template: str, vehicle: str, passive: str,
              settings: Mapping[str, Any], seed: int,
              also: Sequence[Mapping[str, Any]] = ()) -> dict[str, Any]:
    """The plain-data task of :func:`evaluate`.

    Parameters
    ----------
    network : str
        Expression (:func:`isd.search.enumerate.expression`).
    scenario : mapping
        ``name``, ``road_class``, ``speed_kmh`` [km/h].
    template, vehicle, passive : str
        Self-contained netlist texts: the seat template, the vehicle that turns
        the road into the seat's base velocity, the passive reference seat.
    settings : mapping
        ``particles``, ``iterations``, ``polish``.
    seed : int
        The search seed.
    also : sequence of mapping
        Scenarios that share ``scenario``'s optimum (their drives differ from its by a
        constant gain: :func:`isd.search.scenarios.equivalent_groups`): the optimum is
        evaluated on each, one row per scenario.
    """
    return {"network": network, "scenario": dict(scenario), "template": template,
            "vehicle": vehicle, "passive": passive, "settings": {**SETTINGS, **settings},
            "seed": task_seed(seed, network, scenario["name"]),
            "also": [dict(sc) for sc in also]}


# --------------------------------------------------------------------------- evaluation
def evaluate(task: Mapping[str, Any]) -> dict[str, Any]:
    """Run one task; never raises.

    Returns
    -------
    dict
        ``{"ok": True, "row": {...}, "rows": [...]}`` (the columns of
        :mod:`isd.search.store`: the task's scenario first, then each of ``also``)
        or ``{"ok": False, "network", "scenario", "error", "seconds"}``.
    """
    from circuits.lazy import require

    require("threadpoolctl", "search", "the network search")
    from threadpoolctl import threadpool_limits

    t0 = time.perf_counter()
    try:
        # the same in any process: one BLAS thread (the summation order of a multithreaded
        # BLAS changes the last digits) and every warning recorded, whatever the filters
        with threadpool_limits(limits=1), warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            rows = _optimise(task, t0)
        found = json.dumps(sorted({f"{w.category.__name__}: {w.message}" for w in caught}))
        for row in rows:
            row["warnings"] = found
        return {"ok": True, "row": rows[0], "rows": rows}
    except Exception as exc:  # reported per task, never a traceback
        from circuits.cliutil import interrupted

        if interrupted(exc):  # Ctrl-C inside an import: the run stops, the task is not failed
            raise KeyboardInterrupt from exc
        return {"ok": False, "network": task.get("network"),
                "scenario": (task.get("scenario") or {}).get("name"),
                "error": f"{type(exc).__name__}: {exc}", "seconds": time.perf_counter() - t0}


@lru_cache(maxsize=16)
def _context(vehicle: str, passive: str, road_class: str, speed_kmh: float):
    """(drive filter, passive reference metrics) of a scenario."""
    from circuits import parse_string
    from isd.ride.road import Road
    from isd.seat.models import netlist_metrics, vehicle_filter
    from isd.seat.roles import roles_of

    car = parse_string(vehicle)
    drive = vehicle_filter(Road.iso(road_class, speed_kmh), car, roles_of(car))
    seat = parse_string(passive)
    return drive, netlist_metrics(seat, drive, roles_of(seat))


def problem_of(task: Mapping[str, Any]):
    """The optimisation problem of a task (:class:`isd.design.optimize.Problem`): the seat
    with the task's network, the scenario's drive, the passive seat as the reference."""
    from circuits import parse_string
    from isd.design.optimize import Constraint, Objective, Problem
    from isd.design.space import DesignSpace, Variable
    from isd.seat.roles import roles_of

    sc = task["scenario"]
    net = parse_expression(task["network"])
    drive, ref = _context(task["vehicle"], task["passive"], sc["road_class"],
                          float(sc["speed_kmh"]))
    variables = [Variable(PREFIX + n, *RANGES[n[0]]) for n in element_names(net)]
    variables.append(Variable(B0, *B0_RANGE, "linear"))
    # SWS ≤ limit × the passive seat's (the search: 1; isd.search.front: others)
    limit = float(task["settings"].get("sws_limit", 1.0))
    objective = Objective((("rms.seat", 1.0),), (Constraint("sws", limit),))
    # candidates are parsed from their text: nothing is written to disk
    design_text = render(task["template"], subckt(net), 0.5 * sum(B0_RANGE), element_values(net))
    seat = parse_string(design_text)
    space = DesignSpace(seat, drive, [v.name for v in variables], roles_of(seat),
                        text=design_text)
    return Problem(space, variables, objective, ref)


def _optimise(task: Mapping[str, Any], t0: float) -> list[dict[str, Any]]:
    """The task's rows: its scenario's optimum, then that design on each scenario of
    ``task["also"]`` (scenarios whose drive differs from it by a constant gain only, so that
    they share the optimum: :func:`isd.search.scenarios.equivalent_groups`)."""
    import numpy as np

    from isd.design.optimize import Settings, pso
    from isd.design.polish import polish

    st = task["settings"]
    problem = problem_of(task)
    result = pso(problem, np.random.default_rng(task["seed"]),
                 Settings(int(st["particles"]), int(st["iterations"])), progress=False)
    if st.get("polish", True):
        result = polish(problem, result, maxiter=SEARCH_POLISH_ITERATIONS,
                        stall=SEARCH_POLISH_STALL)
    if 0.0 < result.design[B0] < B0_ZERO:
        result = _at(problem, result, {**result.design, B0: 0.0})
    # the stored metrics: the optimum alone, reduced by a plan built on itself (in the
    # swarm it may have joined a plan whose pivots suit another design less well)
    with problem.space.own_plans():
        result = _at(problem, result, result.design)
    common = _network_columns(task, result.design)
    rows = [_row(task, task["scenario"], problem, result, common, t0, None)]
    for other in task.get("also", ()):
        t1 = time.perf_counter()
        sub = problem_of({**task, "scenario": other})
        with sub.space.own_plans():
            moved = _at(sub, result, result.design)
        rows.append(_row(task, other, sub, moved, common, t1, task["scenario"]["name"]))
    return rows


def _network_columns(task: Mapping[str, Any], design: Mapping[str, float]) -> dict[str, Any]:
    """What a row holds of the network at ``design``, whatever the road: the subcircuit, the
    one-design netlist, the exact PR certificate, the regularity and the McMillan degree."""
    from circuits import parse_string
    from isd.search.exact_mna import exact_admittance
    from isd.search.regularity import exact_certificate, family_regularity
    from isd.search.symbolic import mcmillan_degree
    from isd.seat.networks_tf import declared_network

    net = parse_expression(task["network"])
    expr, names = expression(net), element_names(net)
    values = {n: design[PREFIX + n] for n in names}
    tnet = subckt(net, values=values)
    final = parse_string(render(task["template"], tnet, design[B0],
                                title=f"ISD seat, searched network T(s) = {expr}"))
    cert, mismatch = exact_certificate(net, values, exact_admittance(declared_network(final)))
    family = family_regularity(net)
    return {"net": net, "expr": expr, "values": values, "tnet": tnet, "final": final,
            "cert": cert, "mismatch": mismatch, "family": family,
            "mcmillan": mcmillan_degree(net)}


def _judged(problem, result, final, drive, response, rel: float, tol: float, what: str):
    """A re-check beyond its tolerance, settled by the exact H2 integral
    (:func:`isd.search.response.settle`): ``(result, response, rel, tol)``, unchanged when
    the re-check passed."""
    from isd.search.response import settle

    if rel <= tol:
        return result, response, rel, tol
    result, response, rel = settle(problem, result, final, drive,
                                   f"{what} by {rel:.2g} (allowed {tol:.2g})")
    return result, response, rel, max(tol, NETLIST_CHECK_RTOL)


def _row(task: Mapping[str, Any], sc: Mapping[str, Any], problem, result, common: Mapping,
         t0: float, optimised_in: str | None) -> dict[str, Any]:
    """The stored row of ``result`` (an optimum, or a shared one moved) on scenario ``sc``."""
    from isd.design import check
    from isd.ride import comfort_metrics
    from isd.search.response import check_tolerance, confirm, reevaluate
    from isd.seat.models import netlist_metrics
    from isd.seat.roles import roles_of

    st = task["settings"]
    space, drive, ref, roles = problem.space, problem.space.drive, problem.reference, problem.space.roles
    design, final, net = result.design, common["final"], common["net"]
    cert, mismatch, family = common["cert"], common["mismatch"], common["family"]
    m = result.metrics
    rel = None  # no stationary response at the optimum (e.g. no damper at all): no re-check
    tol = NETLIST_CHECK_RTOL
    response = None
    if not (math.isfinite(result.objective) and all(math.isfinite(v) for v in m.values())):
        # the batched evaluator refuses modes within rounding of the jω axis: decide exactly
        result, response = reevaluate(problem, result, final, drive)
        m = result.metrics
        if response.finite:  # evaluated by the one-design path: re-check its two netlists
            try:
                again = netlist_metrics(space.param.netlist_at(design), drive, roles)
            except ValueError:  # refused (then the values are exact or stand unchecked)
                pass
            else:
                rel = check.batched_vs_netlist(m, again, ("rms.seat", "sws"))[0]
                tol = check_tolerance(final, drive, roles_of(final))
                result, response, rel, tol = _judged(problem, result, final, drive, response,
                                                     rel, tol, f"{response.reason}; its two "
                                                     "netlists differ")
    elif all(math.isfinite(v) for v in m.values()):
        try:
            again = [netlist_metrics(space.param.netlist_at(design), drive, roles),
                     netlist_metrics(final, drive, roles_of(final))]
        except ValueError as exc:  # the verifier refuses a mode within rounding of the jω axis
            result, response, rel = confirm(problem, result, final, drive, str(exc))
        else:
            rel = max(check.batched_vs_netlist(m, a, ("rms.seat", "sws"))[0] for a in again)
            tol = check_tolerance(final, drive, roles_of(final))
            result, response, rel, tol = _judged(problem, result, final, drive, response, rel,
                                                 tol, "the one-design path differs")
    m = result.metrics
    formula9 = comfort_metrics.formula9(m, ref)
    row = {
        "network": common["expr"], "elements": size(net), "scenario": sc["name"],
        "road_class": sc["road_class"], "speed_kmh": float(sc["speed_kmh"]),
        "objective": float(result.objective), "seat_rms": m["rms.seat"], "sws": m["sws"],
        "transmissibility": m["transmissibility"], "feasible": int(result.feasible),
        "status": _status(result, response), "response": None if response is None else response.reason,
        "at_bounds": json.dumps(bounds) if (bounds := problem.at_bounds(design)) else None,
        "conserved": conserved_mode(net), "b0": design[B0], "subckt": common["tnet"],
        "passive_seat_rms": ref["rms.seat"], "passive_sws": ref["sws"],
        "passive_transmissibility": ref["transmissibility"],
        "reduction": 1.0 - m["rms.seat"] / ref["rms.seat"], "formula9": formula9,
        "values": json.dumps({**common["values"], "b0": design[B0]}),
        "metrics": json.dumps({k: _finite(v) for k, v in m.items()}),
        "pr_certified": int(cert.positive_real and mismatch is None),
        "pr_reason": mismatch or (None if cert.positive_real else f"{cert.violated}: {cert.reason}"),
        "netlist_check_rel": rel, "netlist_check_tol": tol,
        "regular": None if cert.regular is None else int(cert.regular),
        "family_regular": int(family.regular),
        "regular_witness": None if family.witness is None else json.dumps(family.witness),
        "mcmillan_degree": common["mcmillan"], "evaluations": int(result.evaluations),
        "particles": int(st["particles"]), "iterations": int(st["iterations"]),
        "polish": int(bool(st.get("polish", True))), "seed": int(task["seed"]),
        "seconds": time.perf_counter() - t0, "optimised_in": optimised_in,
    }
    return {k: _finite(v) if isinstance(v, float) else v for k, v in row.items()}


def _at(problem, result, design: Mapping[str, float]):
    """``result`` moved to another design, with its metrics, objective and feasibility."""
    import dataclasses

    from isd.design.optimize import result_at

    r = result_at(problem, design)
    return dataclasses.replace(result, design=r.design, metrics=r.metrics, objective=r.objective,
                               feasible=r.feasible, constraints=r.constraints,
                               at_bounds=r.at_bounds)


def spring_path(net) -> bool:
    """True when springs alone connect the network's ports."""
    if isinstance(net, str):
        return net == "k"
    kind, parts = net
    return (any if kind == "P" else all)(spring_path(p) for p in parts)


def inerter_cut(net) -> bool:
    """True when cutting inerters alone separates the network's ports."""
    if isinstance(net, str):
        return net == "b"
    kind, parts = net
    return (all if kind == "P" else any)(inerter_cut(p) for p in parts)


def conserved_mode(net) -> str | None:
    """A loop of springs or a cutset of inerters of the seat with this network, or None.

    ``spring-loop``: springs alone join the ports (a loop with the seat's k1), or
    two branches of a parallel connection do; ``inerter-cutset``: inerters alone
    bound some internal nodes (two parts of a series connection can each be cut
    by inerters).  Either conserves a quantity (the loop's flux, i.e. a preload
    the network cannot determine; the cutset's momentum): an undriven mode at
    s = 0.  The evaluators relax it (no preload, no trapped momentum;
    :func:`analog.stochastic.relax`), which leaves the stationary variances
    unchanged; a built seat needs its preload set.
    """
    if spring_path(net):
        return "spring-loop"

    def walk(node) -> str | None:
        if isinstance(node, str):
            return None
        kind, parts = node
        if kind == "P" and sum(map(spring_path, parts)) >= 2:
            return "spring-loop"
        if kind == "S" and sum(map(inerter_cut, parts)) >= 2:
            return "inerter-cutset"
        return next((m for m in map(walk, parts) if m), None)

    return walk(net)


def _status(result, response=None) -> str:
    """``feasible``, ``infeasible`` (SWS above the passive seat's), ``no-response`` (the
    optimum has no finite stationary response: proven exactly, see the row's ``response``)
    or ``undecided`` (refused by the evaluators, and not decidable exactly)."""
    if result.feasible:
        return "feasible"
    if math.isfinite(result.objective):
        return "infeasible"
    return "no-response" if response is None or response.finite is False else "undecided"


def _finite(v: float) -> float | None:
    """``v``, or None (SQL NULL, JSON null) when it is not finite."""
    return float(v) if math.isfinite(v) else None


#: A re-check tolerance above this marks an ill-conditioned optimum (a mode of damping ratio
#: below ~1.4e-8): its variances cannot be verified to the precision the search promises.
ILL_CONDITIONED = 1e-6


def ill_conditioned(row: Mapping[str, Any]) -> bool:
    """True when the row's re-check tolerance (:func:`isd.search.response.check_tolerance`) exceeds
    :data:`ILL_CONDITIONED`: an almost undamped mode makes its variances so sensitive to
    rounding that no evaluation is trustworthy beyond that level."""
    tol = row.get("netlist_check_tol")
    return tol is not None and float(tol) > ILL_CONDITIONED


def recheck_passed(row: Mapping[str, Any]) -> bool:
    """True when the one-design re-check of a row's optimum agrees within its tolerance
    (:func:`isd.search.response.check_tolerance`; :data:`NETLIST_CHECK_RTOL` for rows stored without one), or the
    optimum has no stationary response to check."""
    rel = row["netlist_check_rel"]
    tol = row.get("netlist_check_tol") or NETLIST_CHECK_RTOL
    return rel is None or float(rel) <= float(tol)
