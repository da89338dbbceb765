"""The report's section on two-way coupling (:mod:`isd.study.two_way`): its ``summary.json``
block and Markdown, the change of the optimum split into coupling and limit."""
from __future__ import annotations

PARTS = ("head", "upper_trunk", "viscera", "pelvis", "seat")
LABEL = {"head": "head", "upper_trunk": "upper trunk", "viscera": "viscera", "pelvis": "pelvis",
         "seat": "seat"}


def block(d: dict) -> dict:
    """The metrics of one design as ``summary.json`` keeps them."""
    return {"rms": {p: d["rms"][p] for p in ("seat", "pelvis", "upper_trunk", "viscera", "head",
                                             "base")},
            "sws": d["sws"], "transmissibility": d["transmissibility"],
            "wk_rms": d["wk_rms"], "seat_factor_percent": d["seat_factor_percent"]}


def summary(result) -> dict | None:
    """``summary.json["two_way"]``, or None when the study ran without it.

    ``optimized`` (SWS ≤ the coupled passive seat's) and ``optimized_one_way_limit`` (SWS ≤
    the one-way passive seat's) each with ``design`` (elements, b0, feasible, at_bounds,
    sws_limit [m]); ``attribution``: :func:`isd.study.two_way.attribution`.
    """
    tw = result.two_way
    if not tw:
        return None
    out = {k: block(tw[k]) for k in ("passive", "paper_isd", "optimized",
                                     "optimized_one_way_limit")}
    for k in ("optimized", "optimized_one_way_limit"):
        out[k]["design"] = {"elements": tw[k]["design"], "b0": tw[k]["design"]["b0"],
                            "feasible": tw[k]["feasible"], "at_bounds": tw[k]["at_bounds"],
                            "sws_limit": tw[k]["sws_limit"]}
    out["one_way_optimum_on_coupled_vehicle"] = block(tw["one_way_optimum"])
    out["attribution"] = dict(tw["attribution"])
    return out


def markdown(result) -> list[str]:
    """The section's lines (none when the study ran without it)."""
    tw = result.two_way
    if not tw:
        return []
    m = result.metrics
    rows = ["", "## Two-way coupling: the seat loads the vehicle body", "",
            "The study lets the seat ride on the body without loading it. Standing the same seats on "
            "the body (`vehicle_seat_coupled_*.net`, road input), and re-optimising the network "
            "under the coupling:", "",
            "| RMS [m/s²] | passive 1-way | passive 2-way | paper ISD 1-way | paper ISD 2-way | "
            "optimized 1-way | 1-way optimum, 2-way | re-optimized 2-way |", "|---|---|---|---|---|---|---|---|"]
    for p in PARTS + ("base",):
        rows.append(f"| {LABEL.get(p, p)} | {m['passive']['rms'][p]:.4f} | {tw['passive']['rms'][p]:.4f} | "
                    f"{m['paper_isd']['rms'][p]:.4f} | {tw['paper_isd']['rms'][p]:.4f} | "
                    f"{m['optimized']['rms'][p]:.4f} | {tw['one_way_optimum']['rms'][p]:.4f} | "
                    f"{tw['optimized']['rms'][p]:.4f} |")
    rows.append(f"| SWS [mm] | {1e3 * m['passive']['sws']:.3f} | {1e3 * tw['passive']['sws']:.3f} | "
                f"{1e3 * m['paper_isd']['sws']:.3f} | {1e3 * tw['paper_isd']['sws']:.3f} | "
                f"{1e3 * m['optimized']['sws']:.3f} | {1e3 * tw['one_way_optimum']['sws']:.3f} | "
                f"{1e3 * tw['optimized']['sws']:.3f} |")
    one = 100 * (1 - m["paper_isd"]["rms"]["seat"] / m["passive"]["rms"]["seat"])
    two = 100 * (1 - tw["paper_isd"]["rms"]["seat"] / tw["passive"]["rms"]["seat"])
    a = tw["attribution"]
    o1, o2 = a["one_way_reduction_pct"], a["two_way_reduction_pct"]
    rows += ["", f"Seat RMS reduction of the paper's design: {one:.2f} % one-way, {two:.2f} % two-way; "
             f"of the optimum: {o1:.2f} % one-way, {o2:.2f} % two-way (re-optimised, feasible: "
             f"{tw['optimized']['feasible']}). "
             + ("The coupling keeps the ranking (optimum better than the paper's design, both better than "
                "passive) but " if o2 > two > 0 else "The coupling changes the ranking; ")
             + f"it changes the paper's seat improvement by {two - one:+.2f} points and the optimum's by "
             f"{o2 - o1:+.2f} points: the one-way model the study uses "
             + ("overstates" if two < one else "understates") + " the benefit of its ISD seat."]
    return rows + _attribution_lines(result)


def _attribution_lines(result) -> list[str]:
    """The optimum's change split: the coupling at the one-way limit, then the limit."""
    m, tw, a = result.metrics, result.two_way, result.two_way["attribution"]
    lim1, lim2 = 1e3 * a["sws_limit_one_way_m"], 1e3 * a["sws_limit_two_way_m"]
    loose, tight = tw["optimized_one_way_limit"], tw["optimized"]

    def bounds(d: dict) -> str:
        return ", ".join(f"{n} ({'low' if s == 'low' else 'high'})"
                         for n, s in d["at_bounds"].items()) or "none"

    rows = ["", "### Coupling or limit? The optimum's change split", "",
            f"The two optima above are constrained differently: one-way by the one-way passive "
            f"seat's SWS ({lim1:.3f} mm), two-way by the coupled passive seat's ({lim2:.3f} mm: the "
            "coupled seat moves less). Re-optimising on the coupled vehicle under the one-way "
            "limit separates the two causes (each reduction against its own passive seat):", "",
            "| optimum | model | SWS limit [mm] | seat RMS [m/s²] | reduction [%] | SWS [mm] | "
            "at a bound |", "|---|---|---|---|---|---|---|",
            f"| one-way | one-way | {lim1:.3f} | {m['optimized']['rms']['seat']:.4f} | "
            f"{a['one_way_reduction_pct']:.2f} | {1e3 * m['optimized']['sws']:.3f} | "
            f"{bounds({'at_bounds': result.optimized.at_bounds})} |",
            f"| two-way, one-way limit | two-way | {lim1:.3f} | {loose['rms']['seat']:.4f} | "
            f"{a['two_way_one_way_limit_reduction_pct']:.2f} | {1e3 * loose['sws']:.3f} | "
            f"{bounds(loose)} |",
            f"| two-way | two-way | {lim2:.3f} | {tight['rms']['seat']:.4f} | "
            f"{a['two_way_reduction_pct']:.2f} | {1e3 * tight['sws']:.3f} | {bounds(tight)} |",
            "",
            f"Of the {a['total_points']:+.2f} points, the coupling (the same limit, {lim1:.3f} mm) "
            f"accounts for {a['coupling_points']:+.2f} and the tighter limit ({lim2:.3f} mm) for "
            f"{a['limit_points']:+.2f} (`summary.json` → `two_way.attribution`).", ""]
    return rows
