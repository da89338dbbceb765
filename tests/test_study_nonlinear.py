"""The study's seats with end-stops and friction (isd.study.nonlinear): the written deck run by
ngspice 39 agrees with this project's run; with the stops out of reach the nonlinear run is the
linear one, and the linear transient of the same deck meets the study's exact (Lyapunov) RMS
within its statistical error."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from analog.ngspice import run as ngspice_run
from analog.transient import tran as linear_tran
from circuits import parse_string
from isd.ride.road import Road
from isd.seat.models import NETLISTS, base_filter, load, seat_response
from isd.study import nonlinear as nl
from isd.study.config import ConfigError, StudyConfig

HERE = Path(__file__).parent


def _lib() -> str:
    """netlists/lib/nonlinear.lib, or the test fixture with its interface until it is bundled."""
    bundled = NETLISTS / "lib" / "nonlinear.lib"
    path = bundled if bundled.is_file() else HERE / "data" / "nonlinear_stops.lib"
    return path.read_text(encoding="utf-8")


def _deck(design: str, cls: str, speed: float, duration: float, stops: nl.Stops,
          seed: int = 1, dt: float = 5e-3) -> str:
    seat = load({"passive": "seat_passive", "paper_isd": "seat_isd_network"}[design])
    road = Road.iso(cls, speed)
    t, v = road.velocity_realisation(duration, dt, np.random.default_rng(seed))
    return nl.deck(seat, load("quarter_car"), _lib(), t, v, stops, f"{design} test deck")


def _ngspice(path: Path) -> nl.Run:
    """ngspice's run of a deck on the deck's own output grid (every grid time is a PWL
    point, so ngspice lands on it: the interpolation reads its own points)."""
    p = ngspice_run(path).tran
    t = p.vectors["time"]
    spec_dt, stop = (float(x) for x in next(
        ln for ln in path.read_text().splitlines() if ln.startswith(".tran")).split()[1:3])
    grid = spec_dt * np.arange(int(round(stop / spec_dt)) + 1)
    return nl.Run(grid, *(np.interp(grid, t, p.vectors[k]) for k in
                          ("i(vam)", "v(xstop.x)", "i(vstop)")))


@pytest.mark.ngspice
def test_ngspice_runs_the_written_deck_and_agrees(ngspice, tmp_path):
    # a shortened class D run at 108 km/h with 5 mm of free travel: impacts in 2 s
    stops = nl.Stops(gap=0.005)
    path = tmp_path / "passive_D_108.net"
    path.write_text(_deck("passive", "D", 108.0, 2.0, stops))
    ours = nl.metrics(nl.simulate(path.read_text(), str(path)), stops.gap, settle=0.5)
    theirs = nl.metrics(_ngspice(path), stops.gap, settle=0.5)
    assert ours["impacts"] >= 3  # the test means something
    assert ours["impacts"] == theirs["impacts"]
    for key in ("seat_rms", "seat_vdv"):
        assert ours[key] == pytest.approx(theirs[key], rel=1e-3), key


def test_far_stops_run_as_the_linear_circuit():
    # stops 10 m away and no friction: the circuit never leaves its linear part, so the
    # nonlinear transient meets the linear transient of the deck without the stop, exact
    # for the PWL road (a first-order hold), within the error its step control admits: the
    # truncation error of a step is held to trtol·reltol = 7 × 1e-3 of the charges (ngspice's
    # defaults; ngspice's own run of this deck is as far from the exact one, checked above)
    stops = nl.Stops(gap=10.0, f0=0.0)
    text = _deck("paper_isd", "C", 72.0, 2.0, stops)
    ours = nl.metrics(nl.simulate(text), stops.gap, settle=0.5)
    linear = [ln for ln in text.splitlines() if not ln.startswith(("Xstop", "Vstop", ".print"))]
    lin = linear_tran(parse_string("\n".join(linear)), probes=["i(vam)"], method="exact")
    run = nl.Run(lin.time, lin["i(vam)"], np.zeros_like(lin.time), np.zeros_like(lin.time))
    theirs = nl.metrics(run, stops.gap, settle=0.5)
    assert ours["impacts"] == 0
    for key in ("seat_rms", "seat_vdv", "peak_seat"):
        assert ours[key] == pytest.approx(theirs[key], rel=7e-3), key


def test_the_linear_deck_meets_the_exact_rms_within_its_statistical_error():
    # 300 s of the paper's ISD seat on class C at 72 km/h without stops, by the exact
    # linear transient of the deck: its seat RMS is the study's Lyapunov value within 4
    # batch-means standard errors (the PWL road's sinc⁴ loss above 10 Hz is < 0.2 % of it)
    stops = nl.Stops(gap=10.0, f0=0.0)
    text = _deck("paper_isd", "C", 72.0, 305.0, stops, seed=7)
    linear = [ln for ln in text.splitlines() if not ln.startswith(("Xstop", "Vstop", ".print"))]
    lin = linear_tran(parse_string("\n".join(linear)), probes=["i(vam)"], method="exact")
    run = nl.Run(lin.time, lin["i(vam)"], np.zeros_like(lin.time), np.zeros_like(lin.time))
    m = nl.metrics(run, stops.gap)
    exact = seat_response(load("seat_isd_network"), base_filter(Road.iso("C", 72.0)))
    assert abs(m["seat_rms"] - exact.rms["seat"]) < 4 * m["seat_rms_se"]
    assert m["seat_rms_se"] < 0.02 * m["seat_rms"]  # the check has teeth


def test_impacts_count_entries_into_a_stop():
    x = np.array([0.0, 0.02, 0.06, 0.07, 0.04, -0.06, -0.055, 0.0, 0.051])
    assert list(nl.impacts(x, 0.05)) == [2, 5, 8]


@pytest.mark.parametrize("key, value, says", [
    ("nonlinear_duration", -1, "nonlinear_duration"),
    ("endstop_gap", 0, "endstop_gap"),
    ("friction_v0", "fast", "friction_v0"),
])
def test_bad_nonlinear_settings_name_their_key(key, value, says):
    with pytest.raises(ConfigError, match=f"key '{says}'"):
        StudyConfig(**{key: value})


def test_every_scenario_starts_from_rest():
    """The first 20 ms of each scenario's passive deck, with the study's default stops.
    At the first short steps the charges' currents of the quarter car's body
    (a0·C·x + hist ≈ 1e8 A) dwarf the residual; a Newton stepping by −J⁻¹F carried their
    rounding into the seat acceleration read through a 1 F capacitor, past abstol, and the
    class C run at 108 km/h stopped at t = 5e-5 s ("timestep too small")."""
    from analog.nonlinear.tran import tran as nl_tran
    from circuits import TranSpec

    cfg = StudyConfig()
    for i, (key, (cls, speed)) in enumerate(nl.SCENARIOS.items()):
        road = Road.iso(cls, speed, form=cfg.road_form, white_noise=cfg.white_noise)
        t, v = road.velocity_realisation(1.0, cfg.nonlinear_dt,
                                         np.random.default_rng((cfg.seed, 19, i)))
        text = nl.deck(load("seat_passive"), load("quarter_car"), _lib(), t, v,
                       nl.Stops.of(cfg), key)
        res = nl_tran(parse_string(text), TranSpec(1e-3, 0.02), probes=["i(vam)"])
        assert res.time[-1] == pytest.approx(0.02) and np.isfinite(res["i(vam)"]).all(), key


@pytest.mark.slow
@pytest.mark.ngspice
def test_the_study_writes_its_section_from_runs_on_dask(ngspice, tmp_path):
    """``python -m isd.study --workers 2`` with short runs (2 s after settling) and stops
    1 cm away: ``summary.json["nonlinear"]`` holds every design and scenario with the deck it
    ran, written under ``--out``; the decks run again in this process (no Dask) and by
    ngspice 39 give its metrics within the runs' accuracy (1e-3; impacts exactly)."""
    import json
    import subprocess
    import sys

    pytest.importorskip("distributed")
    cfg = tmp_path / "cfg.json"
    cfg.write_text(json.dumps({"particles": 4, "iterations": 2, "alphas": [1.0],
                               "sim_duration": 40.0, "sim_dt": 0.01, "nonlinear_duration": 2.0,
                               "endstop_gap": 0.01}))
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "isd.study", "--config", str(cfg), "-o", str(out),
                        "--workers", "2"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    section = json.loads((out / "summary.json").read_text())["nonlinear"]
    assert section["run"] is True and section["settings"]["duration_s"] == 2.0
    hits = 0
    for design in nl.DESIGNS:
        assert list(section[design]) == list(nl.SCENARIOS)
        for key in nl.SCENARIOS:
            m = section[design][key]
            deck = out / m["netlist"]
            assert deck.is_file() and \
                f".options reltol={nl.RELTOL:g} abstol={nl.ABSTOL:g}" in deck.read_text()
            again = nl.metrics(nl.simulate(deck.read_text(), str(deck)), 0.01)
            assert again["impacts"] == m["impacts"], (design, key)
            for k in ("seat_rms", "seat_vdv", "peak_seat"):
                assert again[k] == pytest.approx(m[k], rel=1e-3), (design, key, k)
            hits += m["impacts"]
    assert hits > 0  # the stops were met
    busiest = max(((d, k) for d in nl.DESIGNS for k in nl.SCENARIOS),
                  key=lambda dk: section[dk[0]][dk[1]]["impacts"])
    m = section[busiest[0]][busiest[1]]
    theirs = nl.metrics(_ngspice(out / m["netlist"]), 0.01)
    assert theirs["impacts"] == m["impacts"]
    for k in ("seat_rms", "seat_vdv", "peak_seat"):
        assert theirs[k] == pytest.approx(m[k], rel=1e-3), k


@pytest.mark.slow
def test_a_run_that_fails_on_a_dask_worker_is_one_error_line_and_nothing_written(tmp_path):
    """Friction of 10 kN with a 1 nm/s stick band: the runs' operating point does not
    converge.  On two Dask workers the command exits 3 with the run's located message as
    its one error line (a worker's own log of the failed task, traceback included, is not
    printed) and writes nothing."""
    import json
    import subprocess
    import sys

    pytest.importorskip("distributed")
    cfg = tmp_path / "cfg.json"
    cfg.write_text(json.dumps({"particles": 4, "iterations": 2, "alphas": [1.0],
                               "sim_duration": 40.0, "sim_dt": 0.01, "nonlinear_duration": 1.0,
                               "friction_f0": 1e4, "friction_v0": 1e-9}))
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "isd.study", "--config", str(cfg), "-o", str(out),
                        "--workers", "2"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 3, r.stderr[-2000:]
    assert r.stderr.startswith("error: ") and r.stderr.count("\n") == 1, r.stderr[-2000:]
    assert ".net:" in r.stderr and "no convergence" in r.stderr
    assert "Traceback" not in r.stderr and not out.exists()
