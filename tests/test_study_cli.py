"""`python -m isd.study`: files, summary.json schema, bad configuration, no overwriting."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from isd.study.cli import main

#: a small study; its runs with end-stops (minutes by default) are tested on their own below
SMALL = {"particles": 8, "iterations": 6, "alphas": [1.0], "sim_duration": 200.0, "sim_dt": 0.01,
         "nonlinear_duration": 0}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("study")
    cfg = d / "cfg.json"
    cfg.write_text(json.dumps(SMALL))
    out = d / "out"
    assert main(["--out", str(out), "--config", str(cfg), "--seed", "3"]) == 0
    return out


@pytest.mark.slow
def test_the_optimized_circuits_are_what_isd_synth_makes_of_the_kept_T_json(run_dir, tmp_path):
    """The study synthesises through the library; the same T.json through the command line
    (a second route) gives byte-identical circuits."""
    opt = run_dir / "optimized"
    t_json = json.loads((opt / "T.json").read_text())
    summary = json.loads((run_dir / "summary.json").read_text())
    assert t_json["numerator"] == summary["optimized"]["design"]["numerator"]
    assert t_json["b0"] == summary["optimized"]["design"]["b0"]
    r = subprocess.run([sys.executable, "-m", "isd.synth", str(opt / "T.json"), "-o",
                        str(tmp_path / "again")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for name in ("mechanical.net", "electrical.net", "network.lib", "mechatronic.lib"):
        assert (tmp_path / "again" / name).read_text() == (opt / name).read_text(), name


@pytest.mark.slow
def test_files_and_summary_schema(run_dir):
    for name in ("report.md", "summary.json", "psd.png", "sweep.png", "sensitivity.png", "tradeoff.png"):
        assert (run_dir / name).stat().st_size > 0
    s = json.loads((run_dir / "summary.json").read_text())
    for key in ("passive", "paper_isd", "optimized"):
        m = s[key]
        assert set(m["rms"]) == {"seat", "pelvis", "upper_trunk", "viscera", "head", "base"}
        assert m["sws"] > 0 and 0 < m["transmissibility"] < 1
    d = s["optimized"]["design"]
    assert len(d["numerator"]) == 3 and len(d["denominator"]) == 3 and d["b0"] >= 0
    assert "white_noise" in s["conventions"] and "road" in s["conventions"]
    # one-way coupling: every seat sees the same base motion (two separate reductions of it)
    assert s["passive"]["rms"]["base"] == pytest.approx(s["optimized"]["rms"]["base"], rel=1e-9)
    for key in ("passive", "paper_isd", "optimized"):  # the two-way comparison is reported
        assert set(s["two_way"][key]["rms"]) == set(s[key]["rms"]) and s["two_way"][key]["sws"] > 0
    assert s["tradeoff"] and all("feasible" in t for t in s["tradeoff"])
    report = (run_dir / "report.md").read_text()
    assert "Table 5 reproduced" in report and "Trade-off" in report


def _oracle(name, drive, params=None, augmented=False):
    """RMS of every declared body part and the working space of a bundled netlist by
    ∫|H|²S df of direct MNA solves (tests/oracles.py), with a tolerance: the quadrature's
    own error estimate plus the modal rounding bound 8n·eps·cond(V) of the netlist's state
    space (the study's exact values come from that state space, whose eigen-decomposition
    is backward stable: they are the values of a matrix within n·eps of it).

    ``augmented``: the bound of the state space augmented with the drive filter instead
    (n and V of that system), whose variances the study solves: on the road-driven
    vehicle chain its modes are far worse conditioned (cond(V) ≈ 6e4 against ≈ 800)."""
    from oracles import psd_variance
    from rounding import EPS

    from analog.mna import assemble
    from analog.statespace import state_space
    from circuits.parametric import Parametric
    from isd.seat.models import load
    from isd.seat.roles import roles_of

    net = load(name)
    if params:
        net = Parametric(net, list(params)).netlist_at(params)
    roles = roles_of(net)
    var, err = psd_variance(net, roles.source, drive, list(roles.probes.values()), "rate")
    sws, sws_err = psd_variance(net, roles.source, drive, "v({},{})".format(*roles.sws), "integral")
    ss = state_space(assemble(net))
    n, cond = ss.A.shape[0], ss.modal[3]
    if augmented:
        from analog.stochastic import augment
        from circuits import Probe
        seat = ss.system.output_matrix([Probe.from_text(roles.probes["seat"])])
        A = augment(ss, roles.source, drive, seat, derivative=True)[0]
        n, cond = A.shape[0], float(np.linalg.cond(np.linalg.eig(A)[1]))
    rel = 8 * n * EPS * cond + max(err.max(), sws_err)
    rms = {k: float(np.sqrt(v)) for k, v in zip(roles.probes, var)}
    return rms, float(np.sqrt(sws)), rel


@pytest.mark.slow
def test_summary_values_equal_an_independent_frequency_integral(run_dir):
    """summary.json's one-way metrics against ∫|H|²S df of direct MNA solves: the paper's ISD
    seat and the optimised design on vehicle_seat_isd.net (the quarter car driving the seat
    through a unity-gain follower: the study's one-way coupling in one netlist, driven by
    the road itself, so the study's quarter-car reduction is not used), the seat base on
    quarter_car.net, and the passive seat driven by the base filter."""
    from isd.ride.road import Road
    from isd.seat.models import base_filter, load

    s = json.loads((run_dir / "summary.json").read_text())
    assert "class C" in s["conventions"]["road"] and "at 10 m/s" in s["conventions"]["road"]
    assert "one-sided-unit" in s["conventions"]["white_noise"]
    road = Road.iso("C", 36.0)
    drive = road.velocity_filter()
    checked = {}
    for key, params in (("paper_isd", None), ("optimized", s["optimized"]["design"]["elements"])):
        rms, sws, rel = _oracle("vehicle_seat_isd", drive, params)
        got = s[key]
        assert set(got["rms"]) == set(rms)
        for part, want in rms.items():
            assert got["rms"][part] == pytest.approx(want, rel=rel, abs=0), (key, part)
        assert got["sws"] == pytest.approx(sws, rel=rel, abs=0), key
        assert got["transmissibility"] == pytest.approx(rms["seat"] / rms["base"], rel=2 * rel + 1e-15)
        checked[key] = rms["seat"], sws
    # the base: the road through the quarter car, output v(body) (one netlist, no seat)
    from oracles import psd_variance
    base_var, base_err = psd_variance(load("quarter_car"), "Vroad", drive, "v(body)", "rate")
    _, _, rel_q = _oracle("vehicle_seat_isd", drive)
    assert s["passive"]["rms"]["base"] == pytest.approx(np.sqrt(base_var), rel=rel_q + base_err, abs=0)
    rms, sws, rel = _oracle("seat_passive", base_filter(road))
    for part, want in rms.items():
        assert s["passive"]["rms"][part] == pytest.approx(want, rel=rel + rel_q, abs=0), part
    assert s["passive"]["sws"] == pytest.approx(sws, rel=rel + rel_q, abs=0)
    # what the study claims of its optimum, on the oracle's numbers: within the passive
    # seat's working space (the constraint, to the two tolerances)
    seat_opt, sws_opt = checked["optimized"]
    assert sws_opt <= sws * (1 + rel + rel_q + 1e-12)   # 1e-12: the optimiser's constraint slack
    # and better than the passive seat it is constrained by (as the paper's ISD is).  Beating the paper's ISD is the
    # default study's result, not a property of this 8 × 6 swarm: which local optimum so few
    # evaluations reach depends on rounding (numpy/BLAS builds), so it is not asserted here
    assert seat_opt < rms["seat"] and checked["paper_isd"][0] < rms["seat"]


@pytest.mark.slow
def test_two_way_optima_under_both_limits_and_their_split_equal_the_frequency_integral(run_dir):
    """summary.json's two-way optima, under the coupled passive seat's SWS and under the
    one-way passive seat's, against ∫|H|²S df of direct MNA solves on the coupled netlists at
    their stored values; the split of the optimum's change (coupling, then limit) recomputed
    from the oracle's RMS values, to the tolerance they carry (a reduction 100·(1 − a/b) [%]
    moves by 100·(a/b)·(rel_a + rel_b) points)."""
    from isd.ride.road import Road
    from isd.seat.models import base_filter

    s = json.loads((run_dir / "summary.json").read_text())
    tw, a = s["two_way"], s["two_way"]["attribution"]
    road = Road.iso("C", 36.0)
    drive = road.velocity_filter()
    passive2, sws_p2, rel_p2 = _oracle("vehicle_seat_coupled_passive", drive, augmented=True)
    _, _, rel_q = _oracle("vehicle_seat_isd", drive)
    passive1, sws_p1, rel_p1 = _oracle("seat_passive", base_filter(road))
    rel_p1 += rel_q
    opt1, _, rel_1 = _oracle("vehicle_seat_isd", drive, s["optimized"]["design"]["elements"])
    reductions = {"one_way_reduction_pct": (opt1["seat"], rel_1, passive1["seat"], rel_p1)}
    for key, limit, rel_limit, name in (
            ("optimized", sws_p2, rel_p2, "two_way_reduction_pct"),
            ("optimized_one_way_limit", sws_p1, rel_p1, "two_way_one_way_limit_reduction_pct")):
        got = tw[key]
        rms, sws, rel = _oracle("vehicle_seat_coupled_isd", drive, got["design"]["elements"],
                                augmented=True)
        for part, want in rms.items():
            assert got["rms"][part] == pytest.approx(want, rel=rel, abs=0), (key, part)
        assert got["sws"] == pytest.approx(sws, rel=rel, abs=0), key
        # each optimum meets its own limit, the limit being that passive seat's SWS
        assert got["design"]["sws_limit"] == pytest.approx(limit, rel=rel_limit, abs=0), key
        assert got["design"]["feasible"] and sws <= limit * (1 + rel + rel_limit + 1e-12), key
        reductions[name] = (rms["seat"], rel, passive2["seat"], rel_p2)
    assert tw["optimized"]["design"]["sws_limit"] < tw["optimized_one_way_limit"]["design"][
        "sws_limit"]                                       # the coupled seat moves less
    pct, tol = {}, {}
    for name, (x, rel_x, p, rel_p) in reductions.items():
        pct[name], tol[name] = 100 * (1 - x / p), 100 * (x / p) * (rel_x + rel_p)
        assert a[name] == pytest.approx(pct[name], rel=0, abs=tol[name]), name
    r1, same, r2 = (pct[k] for k in ("one_way_reduction_pct", "two_way_one_way_limit_reduction_pct",
                                      "two_way_reduction_pct"))
    t1, t_same, t2 = (tol[k] for k in ("one_way_reduction_pct",
                                       "two_way_one_way_limit_reduction_pct",
                                       "two_way_reduction_pct"))
    assert a["coupling_points"] == pytest.approx(same - r1, rel=0, abs=t_same + t1)
    assert a["limit_points"] == pytest.approx(r2 - same, rel=0, abs=t2 + t_same)
    assert a["total_points"] == pytest.approx(a["coupling_points"] + a["limit_points"], abs=1e-12)
    # the looser limit's run starts from the tighter one's optimum: never worse than it
    assert a["limit_points"] <= t2 + t_same
    report = (run_dir / "report.md").read_text()
    assert "Coupling or limit?" in report and f"{a['coupling_points']:+.2f}" in report


@pytest.mark.slow
def test_refuses_to_write_into_a_used_directory(run_dir, capsys):
    before = (run_dir / "summary.json").read_text()
    assert main(["--out", str(run_dir)]) == 2
    assert "exists and is not empty" in capsys.readouterr().err
    assert (run_dir / "summary.json").read_text() == before


@pytest.mark.parametrize("cfg, key", [({"speed_kmh": -5}, "speed_kmh"), ({"road_class": "Q"}, "road_class"),
                                      ({"particles": 1}, "particles"), ({"colour": 1}, "colour"),
                                      ({"params": {"k1": "soft"}}, "params.k1"),
                                      ({"weights": [1, 2]}, "weights"),
                                      ({"speed_kmh": 10 ** 400}, "speed_kmh"),
                                      ({"speed_kmh": 1e300}, "speed_kmh"),
                                      ({"sim_duration": 1e9}, "sim_duration")])
def test_bad_configuration_names_the_key(tmp_path, capsys, cfg, key):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(cfg))
    assert main(["--out", str(tmp_path / "o"), "--config", str(path)]) == 2
    err = capsys.readouterr().err
    assert key in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_malformed_json_gives_line_and_column(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text('{"seed": 1,\n "particles": }\n')
    proc = subprocess.run([sys.executable, "-m", "isd.study", "--config", str(path), "--out",
                           str(tmp_path / "o")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "bad.json:2:" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.slow
def test_optimum_is_synthesised_into_circuits(run_dir):
    opt = run_dir / "optimized"
    for name in ("mechanical.net", "electrical.net", "mechanical.cir", "network.lib", "mechatronic.lib",
                 "synthesis.json", "report.md", "T.json"):
        assert (opt / name).stat().st_size > 0, name
    design = json.loads((run_dir / "summary.json").read_text())["optimized"]["design"]
    syn = json.loads((opt / "synthesis.json").read_text())
    values = {e["name"]: e["value"] for e in syn["elements"]}
    for name in ("c11", "c22", "c33", "k11", "b1"):
        assert values[name] == pytest.approx(design["elements"][name], rel=1e-9)


def test_unknown_parameter_override_is_reported(tmp_path, capsys):
    # named by its key in the configuration (it was located at the installed quarter_car.net:1:1)
    path = tmp_path / "cfg.json"
    path.write_text(json.dumps({**SMALL, "params": {"kk1": 12000}}))
    assert main(["--out", str(tmp_path / "o"), "--config", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: key 'params.kk1': not a .param of the study's netlists")
    assert "k1, k11" in err and ".net:1:1" not in err and "Traceback" not in err


@pytest.mark.parametrize("value, shown", [(1e308, "1e+308"), (-15000, "-15000"), (0, "0"),
                                          (1.6e10, "16000000000.0"), (1e-3, "0.001")])
def test_a_parameter_no_seat_has_is_refused_before_any_work(tmp_path, capsys, monkeypatch,
                                                            value, shown):
    """k1 = 1e308 ran 52 s to exit 3 ("output(s) [np.int64(0)]"), k1 = -15000 to exit 3 "not
    asymptotically stable": a stiffness is > 0 and within a factor 1e6 of the bundled one."""
    import isd.study.pipeline as study

    def no_run(*args, **kwargs):
        raise AssertionError("the study ran on a refused configuration")

    monkeypatch.setattr(study, "run", no_run)
    path = tmp_path / "cfg.json"
    path.write_text(json.dumps({**SMALL, "params": {"k1": value}}))
    assert main(["--out", str(tmp_path / "o"), "--config", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: key 'params.k1': must be a number in [0.015, "
                          "1.5e+10]") and err.rstrip().endswith(f"got {shown}"), err
    assert not (tmp_path / "o").exists()


def test_parameter_names_and_bounds_come_from_the_netlists():
    from isd.seat.models import load
    from isd.study.config import ConfigError, StudyConfig, study_parameters

    bundled = study_parameters()
    assert bundled["k1"] == load("seat_passive").param("k1") == 15000
    assert {"k1", "km", "ms", "b0"} <= set(bundled)
    StudyConfig(params={"K1": 15000 * 1e6, "ms": 1396e-6})  # the bounds are inclusive
    with pytest.raises(ConfigError, match=r"key 'params.ms'"):
        StudyConfig(params={"ms": 1396e-7})


@pytest.mark.slow
def test_parameter_override_changes_the_study(tmp_path):
    from dataclasses import replace

    from isd.study.config import StudyConfig
    from isd.study.pipeline import run

    cfg = StudyConfig(**{**SMALL, "alphas": (1.0,)})
    stiff = run(replace(cfg, params={"k1": 300000.0}), progress=False)  # a nearly rigid seat
    base = run(cfg, progress=False)
    assert stiff.metrics["passive"]["sws"] < 0.5 * base.metrics["passive"]["sws"]
    assert stiff.metrics["passive"]["transmissibility"] > base.metrics["passive"]["transmissibility"]
    assert stiff.metrics["passive"]["rms"]["base"] == pytest.approx(base.metrics["passive"]["rms"]["base"],
                                                                     rel=1e-9)


@pytest.mark.slow
def test_a_failed_self_check_exits_3_naming_it(tmp_path, capsys, monkeypatch):
    """The checks are real: with the frequency-integral tolerance below what the 0–200 Hz
    integral can reach (~2e-5, the tail above 200 Hz), the study refuses its result."""
    import isd.study.pipeline as study

    monkeypatch.setattr(study, "CHECKS", {**study.CHECKS, "integral_vs_exact_rel": 1e-9})
    cfg = tmp_path / "cfg.json"
    cfg.write_text(json.dumps(SMALL))
    assert main(["--out", str(tmp_path / "o"), "--config", str(cfg)]) == 3
    err = capsys.readouterr().err
    assert "self-check 'integral_vs_exact_rel' failed" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_infeasible_tradeoff_points_are_marked_not_reported(tmp_path):
    from isd.study.config import StudyConfig
    from isd.study.pipeline import run

    r = run(StudyConfig(**{**SMALL, "alphas": (1e-6, 1.0)}), progress=False)
    tiny, one = r.tradeoff
    assert not tiny["feasible"] and tiny["sws"] > tiny["sws_limit"]
    assert one["feasible"] and one["sws"] <= one["sws_limit"] * (1 + 1e-12)


def test_an_unstable_seat_is_a_numerical_failure_not_a_traceback(tmp_path, capsys, monkeypatch):
    """k1 < 0 (a negative seat spring) has no stationary response: past the reader's check
    (bypassed here; it refuses k1 < 0 with exit 2), exit 3, said in words."""
    import isd.study.config as config

    monkeypatch.setattr(config, "check_params", lambda keys, params: None)
    path = tmp_path / "unstable.json"
    path.write_text(json.dumps({"params": {"k1": -15000}, "particles": 4, "iterations": 2}))
    assert main(["--out", str(tmp_path / "o"), "--config", str(path)]) == 3
    err = capsys.readouterr().err
    assert "not asymptotically stable" in err and "Traceback" not in err


def test_out_naming_a_file_says_so(tmp_path, capsys):
    target = tmp_path / "report.md"
    target.write_text("mine")
    assert main(["--out", str(target)]) == 4  # the output cannot be written there
    err = capsys.readouterr().err
    assert "is a file, not a directory" in err and "--force" not in err
    assert target.read_text() == "mine"


@pytest.mark.slow
def test_an_optimum_on_its_bounds_is_reported_with_the_bounds_relaxed(run_dir):
    """summary.json names the variables the optimum sits on (each equal to that bound of
    netlists/optimize_seat.toml); the report says so and gives the relaxed run, whose
    seat RMS (checked by ∫|H|²S df of direct MNA solves) is no worse than the boxed one's:
    it started from the boxed optimum in a larger box."""
    from isd.ride.road import Road
    from isd.study.pipeline import VARIABLES

    s = json.loads((run_dir / "summary.json").read_text())
    d = s["optimized"]["design"]
    box = {v.name: v for v in VARIABLES}
    report = (run_dir / "report.md").read_text()
    for name, side in d["at_bounds"].items():
        bound = box[name].low if side == "low" else box[name].high
        assert d["elements"][name] == pytest.approx(bound, rel=1e-5, abs=1e-9), name
    if not d["at_bounds"]:
        assert "inside its range" in report and "bounds_relaxed" not in d
        return
    assert "The optimum sits on its box" in report
    relaxed = d["bounds_relaxed"]
    assert set(relaxed["bounds"]) == set(d["at_bounds"])
    for name, (low, high) in relaxed["bounds"].items():
        assert low <= box[name].low and high >= box[name].high
        assert (low, high) != (box[name].low, box[name].high) or name in relaxed["kept"]
    if "elements" in relaxed:
        assert "Relaxed (" in report
        rms, sws, rel = _oracle("vehicle_seat_isd", Road.iso("C", 36.0).velocity_filter(),
                                relaxed["elements"])
        assert relaxed["rms.seat"] == pytest.approx(rms["seat"], rel=rel, abs=0)
        assert relaxed["sws"] == pytest.approx(sws, rel=rel, abs=0)
        if relaxed["feasible"]:
            assert relaxed["rms.seat"] <= s["optimized"]["rms"]["seat"] * (1 + 1e-12)


def test_workers_without_dask_is_exit_2_naming_the_extra_before_any_work(tmp_path, capsys,
                                                                        monkeypatch):
    """--workers K needs Dask (the search extra): without it the command says so at once,
    exit 2, nothing written; without --workers the runs go in this process."""
    from isd.study.cli import _workers

    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    assert _workers(None) == 0 and _workers(0) == 0
    out = tmp_path / "o"
    assert main(["--out", str(out), "--workers", "2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "search" in err and "--workers" in err, err
    assert "Traceback" not in err and not out.exists()


def test_workers_below_zero_is_refused_by_the_option(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--out", str(tmp_path / "o"), "--workers", "-1"])
    assert exc.value.code == 2
    assert "--workers: must be >= 0, got -1" in capsys.readouterr().err
