"""Two-way coupling: the seats standing on the vehicle body (``vehicle_seat_coupled_*.net``,
driven by the road), the network re-optimised there, and the change from the one-way
optimum split into its two causes.

The one-way optimum is constrained by the one-way passive seat's working space
(SWS ≤ SWSp,1 ≈ 6.015 mm on the default road); on the coupled vehicle the passive seat
moves less (SWSp,2 ≈ 5.624 mm), so the two-way optimum of the study's own rule
(SWS ≤ the passive seat's) faces both another system and a tighter limit.  The network is
therefore optimised on the coupled vehicle twice, under each limit, and the change of the
seat RMS reduction (each against its own passive seat, in percentage points) splits exactly:

    r2(SWSp,2) − r1 = [r2(SWSp,1) − r1]  +  [r2(SWSp,2) − r2(SWSp,1)]
                        coupling (same limit)     limit (the tighter SWS)

The optimum under the tighter limit seeds the run under the looser one (it is feasible
there), so the limit's share is never positive by the optimiser's chance.
"""
from __future__ import annotations

from isd.design import check
from isd.design import optimize as op
from isd.design.polish import polish
from isd.design.space import DesignSpace
from isd.seat.models import COUPLED, load, netlist_metrics, seat_response


def run(road, config, variables, paper_design: dict, one_way_best: dict, one_way_sws: float,
        settings, rng, progress=None) -> dict[str, dict]:
    """Passive, paper ISD and re-optimised ISD seats loading the vehicle body.

    Parameters
    ----------
    road : isd.ride.road.Road
    config : isd.study.config.StudyConfig
    variables : sequence of isd.design.space.Variable
        The network's design variables (the study's spec).
    paper_design, one_way_best : dict
        The paper's values and the one-way optimum (name → SI value): the swarms' seeds.
    one_way_sws : float
        The one-way passive seat's working space [m]: the second run's limit.
    settings : isd.design.optimize.Settings
    rng : numpy.random.Generator

    Returns
    -------
    dict
        ``passive``, ``paper_isd``, ``optimized`` (SWS ≤ the coupled passive seat's),
        ``optimized_one_way_limit`` (SWS ≤ ``one_way_sws``), ``one_way_optimum`` (the
        one-way optimum on the coupled vehicle): metrics blocks of
        :meth:`isd.seat.models.SeatResponse.to_dict`, the optimised ones with ``design``,
        ``feasible``, ``at_bounds`` and ``sws_limit`` [m]; ``check``: the batched-vs-
        netlist re-check of both optima (the larger).
    """
    from circuits.parametric import Parametric

    params = config.params or None
    drive = road.velocity_filter()
    pas = load(COUPLED["passive"], params)
    isd = load(COUPLED["paper_isd"], params)
    ref = netlist_metrics(pas, drive, None, ["seat", "base"])
    names = [v.name for v in variables]
    space = DesignSpace(isd, drive, names)
    at = Parametric(isd, names).netlist_at

    def optimum(limit: float, seeds: list[dict]) -> tuple[op.OptimizationResult, dict]:
        obj = op.Objective((("rms.seat", 1.0),), (op.Constraint("sws", limit, relative=False),))
        problem = op.Problem(space, variables, obj, ref)
        best = polish(problem, op.pso(problem, rng, settings, progress, seeds))
        block = seat_response(at(best.design), drive).to_dict()
        block.update(design=dict(best.design), feasible=best.feasible,
                     at_bounds=dict(best.at_bounds), sws_limit=limit)
        return best, block

    out = {"passive": seat_response(pas, drive).to_dict(),
           "paper_isd": seat_response(isd, drive).to_dict()}
    best, out["optimized"] = optimum(ref["sws"], [paper_design, one_way_best])
    loose, out["optimized_one_way_limit"] = optimum(one_way_sws, [best.design, one_way_best])
    out["one_way_optimum"] = seat_response(at(one_way_best), drive).to_dict()
    out["check"] = {"two_way_batched_vs_netlist_rel": max(
        check.batched_vs_netlist(r.metrics, {"rms.seat": out[k]["rms"]["seat"],
                                             "sws": out[k]["sws"]})[0]
        for r, k in ((best, "optimized"), (loose, "optimized_one_way_limit")))}
    return out


def attribution(one_way: dict, one_way_passive: dict, two_way: dict) -> dict[str, float]:
    """The change of the optimum's seat RMS reduction from one-way to two-way, split into the
    coupling (same SWS limit) and the limit (the coupled passive seat's SWS).

    Parameters
    ----------
    one_way, one_way_passive : dict
        Metrics blocks of the one-way optimum and passive seat.
    two_way : dict
        :func:`run`'s result.

    Returns
    -------
    dict
        ``one_way_reduction_pct`` r1, ``two_way_one_way_limit_reduction_pct`` r2(SWSp,1),
        ``two_way_reduction_pct`` r2(SWSp,2) [%]; ``coupling_points`` r2(SWSp,1) − r1,
        ``limit_points`` r2(SWSp,2) − r2(SWSp,1), ``total_points`` (their sum)
        [percentage points]; ``sws_limit_one_way_m``, ``sws_limit_two_way_m`` [m].
    """
    def reduction(block: dict, passive: dict) -> float:
        return 100 * (1 - block["rms"]["seat"] / passive["rms"]["seat"])

    r1 = reduction(one_way, one_way_passive)
    same = reduction(two_way["optimized_one_way_limit"], two_way["passive"])
    r2 = reduction(two_way["optimized"], two_way["passive"])
    return {"one_way_reduction_pct": r1, "two_way_one_way_limit_reduction_pct": same,
            "two_way_reduction_pct": r2, "coupling_points": same - r1,
            "limit_points": r2 - same, "total_points": r2 - r1,
            "sws_limit_one_way_m": two_way["optimized_one_way_limit"]["sws_limit"],
            "sws_limit_two_way_m": two_way["optimized"]["sws_limit"]}
