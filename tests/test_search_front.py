"""The trade-off of seat RMS against the working-space limit (isd.search.front): each point
re-evaluated by the one-design netlist path meets its limit and has its stored seat RMS, and a
looser limit never gives a worse seat."""
from __future__ import annotations

import pytest

pytest.importorskip("threadpoolctl")

from circuits import parse_string  # noqa: E402
from isd.defaults import FEASIBLE_RTOL, NETLIST_CHECK_RTOL  # noqa: E402
from isd.search.front import front_scenarios, tradeoff, tradeoff_lines  # noqa: E402
from isd.search.task import _context, evaluate, inline, make_task, render, seat_template  # noqa: E402
from isd.seat.models import NETLISTS, netlist_metrics  # noqa: E402
from isd.seat.roles import roles_of  # noqa: E402

SETTINGS = {"particles": 12, "iterations": 25, "polish": True}


@pytest.fixture(scope="module")
def search_row():
    texts = (seat_template(), inline(NETLISTS / "quarter_car.net"),
             inline(NETLISTS / "seat_passive.net"))
    sc = {"name": "C36", "road_class": "C", "speed_kmh": 36.0}
    got = evaluate(make_task("c + b", sc, *texts, SETTINGS, 1))
    assert got["ok"]
    return got["row"], texts


def test_front_points_meet_their_limits_on_the_netlist(search_row):
    row, (template, vehicle, passive) = search_row
    points = tradeoff([row], {**SETTINGS, "seed": 1}, limits=(0.6, 1.5))
    assert sorted(p["limit"] for p in points) == [0.6, 1.0, 1.5]
    drive, ref = _context(vehicle, passive, "C", 36.0)
    for p in points:
        assert p["feasible"]
        seat = parse_string(render(template, p["subckt"], p["b0"]))
        m = netlist_metrics(seat, drive, roles_of(seat))
        # feasible to the optimiser's tolerance, re-evaluated within the search's re-check's
        assert m["sws"] <= p["limit"] * ref["sws"] * (1 + FEASIBLE_RTOL + NETLIST_CHECK_RTOL)
        assert m["rms.seat"] == pytest.approx(p["seat_rms"], rel=NETLIST_CHECK_RTOL)
    red = {p["limit"]: p["reduction"] for p in points}
    assert red[0.6] < red[1.0] <= red[1.5] + 1e-9
    text = "\n".join(tradeoff_lines(points))
    assert "| 2 | `c + b` |" in text and "SWS ≤ 0.6×" in text


def test_one_scenario_per_speed_prefers_class_c():
    rows = [{"scenario": f"{c}{v}", "road_class": c, "speed_kmh": float(v)}
            for c in "BCD" for v in (108, 36)] + [{"scenario": "B72", "road_class": "B",
                                                     "speed_kmh": 72.0}]
    assert [s["name"] for s in front_scenarios(rows)] == ["C36", "B72", "C108"]
