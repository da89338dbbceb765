"""Run an optimisation specification: build, search, polish, check (numerics only).

:func:`build` turns a :class:`isd.design.spec.Spec` into a :class:`isd.optimize.Problem`
(netlists parsed once, roles from their declarations, the road drive one-way
through a vehicle netlist or two-way in one netlist); :func:`run` searches,
polishes and checks the optimum through the one-design netlist path.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from circuits import Netlist, parse_file
from circuits import elements as el
from circuits.parametric import Parametric
from isd.design import check
from isd.design import optimize as op
from isd.design.polish import polish
from isd.design.space import DesignSpace, Variable
from isd.design.spec import Spec
from isd.errors import CheckError, SpecError
from isd.ride.road import Road
from isd.seat.models import netlist_metrics, vehicle_filter
from isd.seat.roles import roles_of
from isd.validate import Keys

#: Elements whose values must be >= 0 for the netlist to be passive (a spring, damper,
#: inerter; in the electrical analogue R, L, C).
PASSIVE = (el.Resistor, el.Inductor, el.Capacitor)


@dataclass(frozen=True)
class Built:
    """What a specification builds: the problem and its parts."""

    spec: Spec
    netlist: Netlist
    problem: op.Problem
    road: Road
    drive: object
    reference: dict[str, float]
    roles: object
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True)
class Run:
    """An optimisation run: the result, its checks, and the built problem."""

    built: Built
    result: op.OptimizationResult
    checks: dict[str, float] = field(default_factory=dict)


def build(spec: Spec) -> Built:
    """Parse the netlists, read the roles, make the drive and the problem."""
    params = spec.params or None
    net = parse_file(spec.netlist, params=params)
    roles = roles_of(net).override(spec.roles) if spec.roles else roles_of(net)
    roles.validate(net)
    road = Road.iso(spec.road["road_class"], spec.road["speed_kmh"], form=spec.road["road_form"],
                    white_noise=spec.road["white_noise"])
    if spec.vehicle is not None:
        drive = vehicle_filter(road, parse_file(spec.vehicle, params=params))
    else:
        drive = road.velocity_filter()
    variables = [Variable(*v) for v in spec.variables]
    known = {p.name for p in net.params}
    for v in variables:
        if v.name not in known:
            raise SpecError(f"variables.{v.name}: not a global .param of {net.path} "
                            f"(defined: {', '.join(sorted(known)) or 'none'})")
    space = DesignSpace(net, drive, [v.name for v in variables], roles)
    fed = {v.name: Parametric(net, [v.name]).varying for v in variables}
    warnings = [f"variables.{v.name}: changes no element of {net.path}; it cannot move the optimum"
                for v in variables if not fed[v.name]]
    keys = Keys(SpecError, str(spec.path))
    for v in variables:
        passive = [net.element(k).name for k in fed[v.name] if isinstance(net.element(k), PASSIVE)]
        if passive and v.low < 0:
            # a negative R, L or C is an active element: its optimum beats every passive
            # design and no spring, damper or inerter realises it
            keys.fail(f"variables.{v.name}.low", f">= 0: it sets {', '.join(passive[:4])} of "
                      f"{net.path}, and an R, L or C value must be >= 0 (passive)", v.low)
    objective = op.Objective(spec.terms, tuple(op.Constraint(*c) for c in spec.constraints),
                             spec.normalise, spec.penalty)
    reference: dict[str, float] = {}
    if spec.reference is not None:
        ref_net = parse_file(spec.reference, params=params)
        ref_roles = roles_of(ref_net).override(spec.roles) if spec.roles else roles_of(ref_net)
        weighted = sorted({m.split(".", 1)[1] for m in objective.metrics if m.startswith("wk.")}
                          | (set(ref_roles.transmissibility or ()) if "seat_factor" in
                             objective.metrics else set()))
        reference = netlist_metrics(ref_net, drive, ref_roles, weighted)
    problem = op.Problem(space, variables, objective, reference)
    return Built(spec, net, problem, road, drive, reference, roles, tuple(warnings))


def run(spec: Spec, seed: int | None = None, progress: bool | None = None) -> Run:
    """Search (PSO or DE), polish, and check the optimum.

    Raises
    ------
    CheckError
        When the optimum re-solved through its netlist (the one-design path)
        differs from the batched evaluation by more than
        :data:`isd.defaults.NETLIST_CHECK_RTOL`.
    """
    b = build(spec)
    rng = np.random.default_rng(spec.seed if seed is None else seed)
    settings = op.Settings(spec.particles, spec.iterations)
    own = {n: b.netlist.param(n) for n in b.problem.names}
    init = [own] if spec.init else []
    result = op.OPTIMIZERS[spec.method](b.problem, rng, settings, progress, init)
    if spec.polish:
        result = polish(b.problem, result)
    checks = check_netlist(b, result)
    return Run(b, result, checks)


def check_netlist(b: Built, result: op.OptimizationResult) -> dict[str, float]:
    """The optimum re-parsed with its values and solved by the one-design path
    (:mod:`isd.design.check`); enforced on the metrics the optimum was chosen by,
    reported over every metric."""
    param = Parametric(b.netlist, list(b.problem.names))
    net = param.netlist_at(result.design)
    negative = [f"{e.name} = {e.value:.6g}" for e in net.elements
                if isinstance(e, PASSIVE) and not e.value >= 0]
    if negative:  # an expression of the variables may go negative inside their ranges
        raise CheckError(f"the optimum is not passive: {', '.join(negative[:4])} (an R, L or C "
                         "value must be >= 0); narrow the variables' ranges")
    weighted = [m.split(".", 1)[1] for m in result.metrics if m.startswith("wk.")]
    ref = netlist_metrics(net, b.drive, b.roles, weighted)
    worst, where = check.batched_vs_netlist(result.metrics, ref, b.problem.objective.metrics)
    check.require("batched vs netlist", worst, detail=f"{where} differs")
    return {"batched_vs_netlist_rel": worst,
            "batched_vs_netlist_rel_all_metrics": check.batched_vs_netlist(result.metrics, ref)[0]}
