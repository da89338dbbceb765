"""One implementation per concept (issue 21, item 2): derived comfort metrics, batched
variances, the batched-vs-netlist self-check and its tolerance, the isd defaults, the
optimiser's result, the rawfile plot, the plotting helper.  Each test fails if a second
copy comes back or a caller stops calling the one."""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import isd.defaults as defaults
from isd.errors import CheckError

ROOT = Path(__file__).resolve().parent.parent
TINY = {"particles": 4, "iterations": 2, "alphas": [1.0], "sim_duration": 40.0, "sim_dt": 0.01,
        "nonlinear_duration": 0}


def _sources(*packages: str):
    for pkg in packages:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            yield path, path.read_text(encoding="utf-8")


# --------------------------------------------------------------- derived metrics
def test_transmissibility_and_seat_are_computed_in_one_place(monkeypatch):
    """The one-design path and the batched path both take T and SEAT from
    isd.ride.comfort_metrics: replace its functions and both report the replacement."""
    import isd.ride.comfort_metrics as cm
    from isd.design.space import DesignSpace
    from isd.ride.road import Road
    from isd.seat.models import base_filter, load, netlist_metrics

    monkeypatch.setattr(cm, "transmissibility_ratio", lambda s, b: -1.0 + 0 * s)
    monkeypatch.setattr(cm, "seat_percent", lambda s, b: -2.0 + 0 * s)
    base = base_filter(Road.iso("C", 36.0))
    net = load("seat_isd_network")
    one = netlist_metrics(net, base, None, ["seat", "base"])
    batched = DesignSpace(net, base).metrics({}, ["seat", "base"]).row(0)
    for m in (one, batched):
        assert m["transmissibility"] == -1.0 and m["seat_factor"] == -2.0


def test_no_other_module_divides_named_rms_metrics():
    """A ratio of two different named RMS metrics (T, SEAT) or Formula 9's ratio to the
    reference's T is written only in isd/ride/comfort_metrics.py (a reduction against a
    reference, ``m["rms.seat"] / ref["rms.seat"]``, is not a derived metric)."""
    ratio = re.compile(r"\[f?[\"']((?:rms|wk)\.[^\"']*)[\"']\]\s*/\s*\w+\[f?[\"']((?:rms|wk)\.[^\"']*)")
    f9 = re.compile(r"\[[\"']transmissibility[\"']\]\s*/\s*\w*ref\w*\[[\"']transmissibility[\"']\]")
    pct = re.compile(r"100(\.0)?\s*\*\s*\w+\[f?[\"']wk\.")
    bad = [f"{p.relative_to(ROOT)}:{k}" for p, text in _sources("isd")
           if p.name != "comfort_metrics.py"
           for k, line in enumerate(text.splitlines(), 1)
           if any(a != b for a, b in ratio.findall(line)) or f9.search(line) or pct.search(line)]
    assert not bad, bad
    # the guard sees the copies it is there to stop
    assert ratio.findall('out["transmissibility"] = out[f"rms.{seat}"] / out[f"rms.{base}"]')
    assert f9.search('m["transmissibility"] / ref["transmissibility"]')
    assert pct.search('out["seat_factor"] = 100 * out[f"wk.{seat}"] / out[f"wk.{base}"]')


def test_formula9_is_the_optimisers_objective():
    """The search's Formula 9 and the study's paper objective (an Objective of
    formula9_terms) are the same number for the same metrics."""
    from isd.design.optimize import Objective
    from isd.ride.comfort_metrics import formula9, formula9_terms
    m = {"rms.seat": np.array([0.41]), "sws": np.array([0.012]), "transmissibility": np.array([0.64])}
    ref = {"rms.seat": 0.485, "sws": 0.011, "transmissibility": 0.76}
    w = (0.5, 0.2, 0.3)
    assert Objective(formula9_terms(w)).value(m, ref)[0] == formula9(m, ref, w)[0]


# --------------------------------------------------------------- batched variances
def test_the_design_space_uses_analogs_variance_loop(monkeypatch):
    """DesignSpace.variances and analog.lyapunov.variances share group_variances (the
    Lyapunov path: the only one with polynomial=False, the verifier of the polynomial one)."""
    import analog.lyapunov as lyap
    import isd.design.space as space
    assert space.group_variances is lyap.group_variances
    calls = []
    real = lyap.group_variances

    def spy(*args):
        calls.append(1)
        return real(*args)

    monkeypatch.setattr(space, "group_variances", spy)
    from isd.ride.road import Road
    from isd.seat.models import base_filter, load
    ds = space.DesignSpace(load("seat_isd_network"), base_filter(Road.iso()), ["b0"],
                           polynomial=False)
    var = ds.variances({"b0": np.array([10.0, 80.0])})
    assert calls and var.shape[0] == 2 and np.all(np.isfinite(var))


# --------------------------------------------------------------- the self-check
def test_one_tolerance_for_batched_vs_netlist():
    import isd.design.check as check
    import isd.study.pipeline as study
    assert check.NETLIST_CHECK_RTOL is defaults.NETLIST_CHECK_RTOL
    assert all(study.CHECKS[n] == defaults.NETLIST_CHECK_RTOL for n in study.NETLIST_CHECKS)
    assert "tradeoff_batched_vs_netlist_rel" in study.NETLIST_CHECKS
    with pytest.raises(TypeError):  # read-only
        study.CHECKS["batched_vs_netlist_rel"] = 1.0
    # no module but isd/defaults.py writes a literal tolerance constant
    assign = re.compile(r"^\s*[A-Z_]*(RTOL|_TOL)\s*=\s*[0-9.]+e-?\d+", re.M)
    bad = [str(p.relative_to(ROOT)) for p, text in _sources("isd")
           if p.name != "defaults.py" and assign.search(text)]
    assert not bad, bad


def test_the_optimiser_and_the_study_run_the_one_self_check(monkeypatch):
    """A check function that always finds a difference fails the optimiser's spec run and
    the study alike: both call isd.design.check.batched_vs_netlist."""
    import isd.design.check as check
    from isd.design.runspec import run as run_spec
    from isd.design.spec import load_spec
    from isd.seat.models import NETLISTS
    from isd.study.config import StudyConfig
    from isd.study.pipeline import run as run_study

    monkeypatch.setattr(check, "batched_vs_netlist", lambda *a, **k: (1.0, "rms.seat"))
    spec = load_spec(NETLISTS / "optimize_seat.toml")
    from dataclasses import replace
    spec = replace(spec, particles=4, iterations=2, polish=False)
    with pytest.raises(CheckError, match="batched vs netlist"):
        run_spec(spec, progress=False)
    with pytest.raises(CheckError, match="batched_vs_netlist_rel' failed"):
        run_study(StudyConfig(**{**TINY, "alphas": (1.0,)}), progress=False)


def test_the_study_enforces_the_tradeoff_check(tmp_path, capsys, monkeypatch):
    """The trade-off points' batched-vs-netlist check is enforced: beyond its tolerance
    the study exits 3 naming it and writes nothing."""
    import isd.study.pipeline as study
    from isd.study.cli import main

    monkeypatch.setattr(study, "CHECKS", {**study.CHECKS, "tradeoff_batched_vs_netlist_rel": -1.0})
    cfg = tmp_path / "cfg.json"
    cfg.write_text(json.dumps(TINY))
    assert main(["--out", str(tmp_path / "o"), "--config", str(cfg)]) == 3
    err = capsys.readouterr().err
    assert "self-check 'tradeoff_batched_vs_netlist_rel' failed" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


# --------------------------------------------------------------- defaults
def test_optimiser_defaults_come_from_isd_defaults():
    import inspect

    from isd.design import optimize
    from isd.design.polish import polish
    from isd.ride.road import Road
    from isd.search.task import SETTINGS
    s = optimize.Settings()
    assert (s.particles, s.iterations) == (defaults.PARTICLES, defaults.ITERATIONS)
    assert optimize.Objective((("sws", 1.0),)).penalty == defaults.PENALTY
    assert inspect.signature(polish).parameters["maxiter"].default == defaults.POLISH_ITERATIONS
    assert SETTINGS["particles"] == defaults.PARTICLES
    assert SETTINGS["iterations"] == defaults.SEARCH_ITERATIONS
    assert Road.iso().speed == pytest.approx(defaults.SPEED_KMH / 3.6)


# --------------------------------------------------------------- names
def test_the_optimisers_result_does_not_shadow_the_protocol():
    import isd
    from analog.results import Result
    from isd.design import optimize
    assert not hasattr(optimize, "Result")
    assert isd.OptimizationResult is optimize.OptimizationResult
    assert optimize.OptimizationResult is not Result
    assert all(callable(getattr(optimize.OptimizationResult, m)) for m in ("to_dict", "to_csv", "plot"))


# --------------------------------------------------------------- rawfile
def test_one_rawfile_plot_class_reads_and_writes(tmp_path):
    """The reader's Plot is the writer's: a plot read back from our own file writes the same
    bytes again, vector types included; read_raw takes a path too."""
    import analog.ngspice as ngspice
    import analog.rawfile as rawfile
    assert ngspice.Plot is rawfile.Plot and ngspice.read_raw is rawfile.read_raw
    assert not hasattr(rawfile, "RawPlot")
    f = np.array([1.0, 10.0, 100.0])
    plots = [rawfile.Plot.of("AC Analysis", (("frequency", "frequency", f.astype(complex)),
                                            ("v(out)", "voltage", 1 / (1 + 1j * f)),
                                            ("i(v1)", "current", -1j * f))),
             rawfile.noise_plot(f, 1e-9 * f, 2e-9 * f)]
    data = rawfile.to_raw("t", plots, date="d")
    path = tmp_path / "x.raw"
    path.write_bytes(data)
    back = rawfile.read_raw(path)
    assert [p.kind for p in back] == ["ac", "noise"]
    assert back[0].types == {"frequency": "frequency", "v(out)": "voltage", "i(v1)": "current"}
    assert back[1].types["onoise_spectrum"] == "voltage-density"
    assert rawfile.to_raw("t", back, date="d") == data


def test_no_second_rawfile_reader_or_writer():
    bad = [str(p.relative_to(ROOT)) for p, text in _sources("analog", "isd", "circuits")
           if p.name != "rawfile.py" and re.search(r"^def (read_raw|to_raw)\b|\"Binary:\"", text, re.M)]
    assert not bad, bad


# --------------------------------------------------------------- plotting helper
def test_one_pyplot_helper():
    import analog.plotting as ap
    import isd.plotting as ip
    assert ip._axes is ap.axes
    bad = [str(p.relative_to(ROOT)) for p, text in _sources("analog", "isd", "circuits")
           if p.name != "plotting.py" or p.parent.name != "analog"
           if "matplotlib.use(" in text]
    assert not bad, bad
