"""The trade-off of seat RMS against working space, from a finished search.

The search optimises every network under one working-space limit (SWS ≤ the passive
seat's), so its optima sit at that limit or, for networks that cannot use it, far inside it:
their spread says nothing about what a tighter or looser limit would give.  Here the best
network of each element count is optimised again (the search's own task, settings and seed
scheme) under a range of limits, giving the front of seat RMS against SWS per element count.

The seat is linear and the limit is relative to the passive seat, so a road class only scales
every variance by one factor: classes B, C and D at one speed have the same optima.  One
scenario per speed is run (class C where the search has it).
"""
from __future__ import annotations

from typing import Any, Mapping, Sequence

#: SWS limits relative to the passive seat's; 1.0 is the search's own row.
LIMITS = (0.4, 0.6, 0.8, 1.2, 1.5)


def front_scenarios(rows: Sequence[Mapping[str, Any]]) -> list[dict]:
    """One scenario per speed of the rows (class C where present, else the first class)."""
    by_speed: dict[float, dict] = {}
    for r in rows:
        sc = {"name": r["scenario"], "road_class": r["road_class"], "speed_kmh": r["speed_kmh"]}
        have = by_speed.get(sc["speed_kmh"])
        if have is None or (sc["road_class"] == "C" and have["road_class"] != "C"):
            by_speed[sc["speed_kmh"]] = sc
    return [by_speed[v] for v in sorted(by_speed)]


def tradeoff(rows: Sequence[Mapping[str, Any]], meta: Mapping[str, Any],
             limits: Sequence[float] = LIMITS) -> list[dict]:
    """Rows ``{scenario, elements, network, limit, feasible, seat_rms, sws, reduction,
    passive_seat_rms, passive_sws, subckt, b0}`` (SI units: m/s², m, kg) for the best feasible network of each element count and
    scenario of :func:`front_scenarios`, optimised under each SWS ``limit`` (× the passive
    seat's), plus the search's own row at 1.0.

    Parameters
    ----------
    rows : sequence of mapping
        The search's stored rows (:meth:`isd.search.store.Store.rows`).
    meta : mapping
        The search's settings (``seed``, ``particles``, ``iterations``, ``polish``).
    limits : sequence of float
        SWS limits relative to the passive seat's.
    """
    from isd.search.task import evaluate, inline, make_task, seat_template, task_seed
    from isd.seat.models import NETLISTS

    texts = (seat_template(), inline(NETLISTS / "quarter_car.net"),
             inline(NETLISTS / "seat_passive.net"))
    settings = {k: meta[k] for k in ("particles", "iterations", "polish") if k in meta}
    seed = int(meta.get("seed", 1))
    out = []
    for sc in front_scenarios(rows):
        mine = [r for r in rows if r["scenario"] == sc["name"] and r["feasible"]]
        for n in sorted({r["elements"] for r in mine}):
            best = min((r for r in mine if r["elements"] == n), key=lambda r: r["objective"])
            out.append(_point(best, sc["name"], 1.0))
            for limit in limits:
                task = make_task(best["network"], sc, *texts,
                                 {**settings, "sws_limit": float(limit)}, seed)
                task["seed"] = task_seed(seed, best["network"], f"{sc['name']}@sws={limit!r}")
                got = evaluate(task)
                if got["ok"]:
                    out.append(_point(got["row"], sc["name"], float(limit)))
    return out


def _point(row: Mapping[str, Any], scenario: str, limit: float) -> dict:
    return {"scenario": scenario, "elements": row["elements"], "network": row["network"],
            "limit": limit, "feasible": bool(row["feasible"]), "seat_rms": row["seat_rms"],
            "sws": row["sws"], "reduction": row["reduction"],
            "passive_seat_rms": row["passive_seat_rms"], "passive_sws": row["passive_sws"],
            "subckt": row.get("subckt"), "b0": row.get("b0")}


def tradeoff_lines(points: Sequence[Mapping[str, Any]]) -> list[str]:
    """The report's section: per scenario, the seat RMS reduction [%] of the best network of
    each element count under each SWS limit."""
    if not points:
        return []
    limits = sorted({p["limit"] for p in points})
    lines = ["## Seat RMS against the working-space limit", "",
             "The best network of each element count (at the search's limit, SWS ≤ the passive "
             "seat's) optimised again under other limits (the search's settings; its own row "
             "at 1.0). Seat RMS reduction against the passive seat [%]; '–' where no design of "
             "that network meets the limit. One scenario per speed: the road class only scales "
             "a linear seat's response, so classes B, C and D at one speed share their optima.",
             ""]
    for name in dict.fromkeys(p["scenario"] for p in points):
        mine = [p for p in points if p["scenario"] == name]
        lines += [f"{name}:", "",
                  "| elements | network | " + " | ".join(f"SWS ≤ {x:g}×" for x in limits) + " |",
                  "|---|---|" + "---|" * len(limits)]
        for n in sorted({p["elements"] for p in mine}):
            at = {p["limit"]: p for p in mine if p["elements"] == n}
            net = at[1.0]["network"] if 1.0 in at else next(iter(at.values()))["network"]
            cells = [f"{100 * at[x]['reduction']:.2f}" if x in at and at[x]["feasible"] else "–"
                     for x in limits]
            lines.append(f"| {n} | `{net}` | " + " | ".join(cells) + " |")
        lines.append("")
    return lines + ["![seat RMS against the working-space limit](tradeoff.png)", ""]


def tradeoff_figure(points: Sequence[Mapping[str, Any]]):
    """Seat RMS / passive against SWS / passive of each element count's best network, one
    panel per scenario (the attained SWS of each limit's optimum)."""
    from analog.plotting import pyplot
    plt = pyplot()

    names = list(dict.fromkeys(p["scenario"] for p in points))
    fig, axes = plt.subplots(1, len(names), figsize=(4.0 * len(names), 3.8), sharey=True,
                             squeeze=False)
    for ax, name in zip(axes[0], names):
        mine = [p for p in points if p["scenario"] == name and p["feasible"]]
        for n in sorted({p["elements"] for p in mine}):
            pts = sorted((p for p in mine if p["elements"] == n), key=lambda p: p["limit"])
            ax.plot([p["sws"] / p["passive_sws"] for p in pts],
                    [p["seat_rms"] / p["passive_seat_rms"] for p in pts], "-o", ms=3,
                    label=f"{n} element{'s' if n > 1 else ''}")
        ax.plot([1.0], [1.0], "k*", ms=8, label="passive seat")
        ax.set(title=name, xlabel="SWS (RMS) / passive seat's")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("seat RMS / passive seat's")
    axes[0][-1].legend(fontsize=7)
    fig.tight_layout()
    return fig
