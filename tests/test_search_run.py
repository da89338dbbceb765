"""The network search (isd.search.run): serial and Dask runs give identical rows,
a partial search resumes without recomputing stored tasks (a killed one, and a real
cluster's faults: tests/test_search_cluster.py), stored
optima re-evaluate from their subcircuit text through the one-design path and
are certified positive-real, and the command line reports bad input by key."""
from __future__ import annotations

import io
import json
import re
import sqlite3
import subprocess
import sys

import numpy as np
import pytest
from search_rows import rows as _rows
from search_rows import same as _same

from analog.immittance import admittance
from analog.mna import assemble
from analog.ngspice import run as ngspice_run
from circuits import parse_file, parse_string
from isd.ride.road import Road
from isd.search.cli import main
from isd.search.run import plan, run_search
from isd.search.scenarios import Scenario, load_scenarios
from isd.search.task import task_seed
from isd.seat.models import NETLISTS, base_filter, netlist_metrics
from isd.synthesis.positive_real import certify

SCENARIO = Scenario("C36", "C", 36.0)
TINY = {"particles": 8, "iterations": 5, "polish": True}   # 2 elements: 9 networks
@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    summary = run_search(2, out, [SCENARIO], workers=0, seed=7, progress=False, **TINY)
    assert summary.total == 9 and summary.computed == 9 and not summary.failures
    return out, _rows(out)


@pytest.mark.slow
def test_serial_run_stores_one_row_per_network(serial):
    _, rows = serial
    assert set(rows) == {(n, "C36") for n, _ in plan(2, [SCENARIO])}
    fig = rows[("c + b", "C36")]
    assert fig["elements"] == 2 and fig["feasible"] == 1 and fig["status"] == "feasible"
    assert fig["subckt"].splitlines()[1].startswith(".subckt TNET p n params: c1=")
    assert set(json.loads(fig["values"])) == {"c1", "b1", "b0"}
    assert 0 < fig["seat_rms"] < fig["passive_seat_rms"]
    assert fig["sws"] <= fig["passive_sws"] * (1 + 1e-12)
    assert fig["reduction"] == pytest.approx(1 - fig["seat_rms"] / fig["passive_seat_rms"])
    assert fig["formula9"] == pytest.approx((fig["seat_rms"] / fig["passive_seat_rms"]
                                             + fig["sws"] / fig["passive_sws"]
                                             + fig["transmissibility"]
                                             / fig["passive_transmissibility"]) / 3)
    assert fig["seed"] == task_seed(7, "c + b", "C36")
    # a lone spring beside k1 closes a loop of springs: evaluated relaxed, marked, re-checked
    loop = rows[("k", "C36")]
    assert loop["conserved"] == "spring-loop" and fig["conserved"] is None
    assert loop["seat_rms"] > 0 and loop["netlist_check_rel"] <= loop["netlist_check_tol"]
    # up to two elements every T(s) is bilinear (monotonic Re T(jω)) or lossless: regular
    assert all(r["family_regular"] == 1 and r["regular"] == 1 and r["regular_witness"] is None
               for r in rows.values())


def test_a_task_touches_no_file(serial, monkeypatch):
    """Candidates are parsed from their text (their roles are on the parsed netlist): a task
    creates no temporary file or folder and opens nothing for writing, and its row is the
    stored one."""
    import builtins
    import os
    import tempfile

    from isd.search.task import _context, evaluate, inline, make_task, seat_template

    texts = (seat_template(), inline(NETLISTS / "quarter_car.net"),
             inline(NETLISTS / "seat_passive.net"))
    task = make_task("c + b", SCENARIO.to_dict(), *texts, TINY, 7)
    _context.cache_clear()

    def refuse(*args, **kwargs):
        raise AssertionError(f"a search task touched the file system: {args}")

    for name in ("TemporaryDirectory", "NamedTemporaryFile", "mkstemp", "mkdtemp"):
        monkeypatch.setattr(tempfile, name, refuse)
    real_open, real_os_open = builtins.open, os.open

    def read_only_open(file, mode="r", *args, **kwargs):
        if any(c in mode for c in "wax+"):
            refuse(file, mode)
        return real_open(file, mode, *args, **kwargs)

    def read_only_os_open(path, flags, *args, **kwargs):
        if flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT):
            refuse(path, flags)
        return real_os_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(builtins, "open", read_only_open)
    monkeypatch.setattr(os, "open", read_only_os_open)
    out = evaluate(task)
    monkeypatch.undo()
    assert out["ok"], out
    stored = serial[1][("c + b", "C36")]
    assert _same({k: out["row"][k] for k in stored}, stored)


@pytest.mark.slow
def test_distributed_run_gives_identical_rows(serial, tmp_path):
    _, want = serial
    summary = run_search(2, tmp_path, [SCENARIO], workers=2, seed=7, progress=False, **TINY)
    assert summary.computed == 9 and not summary.failures
    got = _rows(tmp_path)
    assert set(got) == set(want)
    for key in want:
        assert _same(got[key], want[key]), key


@pytest.mark.slow
def test_partial_run_resumes_only_the_missing_tasks(serial, tmp_path):
    _, want = serial
    first = run_search(2, tmp_path, [SCENARIO], workers=0, seed=7, limit=4, progress=False, **TINY)
    assert first.computed == 4 and first.interrupted
    db = sqlite3.connect(tmp_path / "results.sqlite")
    db.execute("DELETE FROM results WHERE network = (SELECT network FROM results LIMIT 1)")
    db.commit()
    db.close()
    kept = _rows(tmp_path)
    assert len(kept) == 3
    again = run_search(2, tmp_path, [SCENARIO], workers=0, seed=7, progress=False, **TINY)
    assert (again.resumed, again.computed, again.interrupted) == (3, 6, False)
    rows = _rows(tmp_path)
    for key, row in kept.items():
        assert rows[key]["seconds"] == row["seconds"], key       # not recomputed
    assert all(_same(rows[k], want[k]) for k in want)
    # nothing left: a third run computes nothing; --force starts afresh
    assert run_search(2, tmp_path, [SCENARIO], workers=0, seed=7, progress=False,
                      **TINY).computed == 0
    # other settings do not mix into a stored search
    rc, _, err = _cli("--max-elements", "2", "-o", str(tmp_path), "--workers", "0",
                      "--scenarios", str(_scenario_file(tmp_path)), "--seed", "8",
                      "--particles", "8", "--iterations", "5")
    assert rc == 2 and "seed" in err and "--force" in err


@pytest.mark.slow
def test_stored_subcircuit_reproduces_the_optimum(serial, tmp_path):
    """The seat of netlists/seat_tnet.net with the row's subckt text and b0, built
    here by text substitution and evaluated by the one-design path."""
    _, rows = serial
    drive = base_filter(Road.iso("C", 36.0))
    seat = (NETLISTS / "seat_tnet.net").read_text(encoding="utf-8")
    for lib in ("paper_params.lib", "human.lib"):
        seat = seat.replace(f".include lib/{lib}", f".include {NETLISTS}/lib/{lib}")
    checked = 0
    for row in rows.values():
        if row["seat_rms"] is None:
            continue
        text = re.sub(r"^\.include lib/networks\.lib$", row["subckt"].rstrip(), seat, flags=re.M)
        text = re.sub(r"^Xt base seat tnet_\w+$", "Xt base seat TNET", text, flags=re.M)
        text = text.replace("Cb0 base seat {b0}", f"Cb0 base seat {row['b0']!r}")
        path = tmp_path / f"seat_{checked}.net"
        path.write_text(text, encoding="utf-8")
        m = netlist_metrics(parse_file(path), drive)
        assert abs(m["rms.seat"] - row["seat_rms"]) <= 1e-9 * row["seat_rms"], row["network"]
        assert abs(m["sws"] - row["sws"]) <= 1e-9 * row["sws"], row["network"]
        assert row["netlist_check_rel"] <= 1e-9
        checked += 1
    assert checked >= 5


@pytest.mark.slow
def test_every_stored_optimum_is_certified_positive_real(serial):
    _, rows = serial
    for row in rows.values():
        assert row["pr_certified"] == 1 and row["pr_reason"] is None, row["network"]
        num, den = admittance(parse_string("T\n" + row["subckt"] + "Xt p 0 TNET\n.end\n"), "p")
        assert certify(num, den).positive_real, row["network"]


def test_conserved_modes_are_named():
    from isd.search import networks, parse_expression
    from isd.search.task import conserved_mode

    assert conserved_mode(parse_expression("k")) == "spring-loop"            # beside k1
    assert conserved_mode(parse_expression("c ∥ (k + (c ∥ k))")) == "spring-loop"
    assert conserved_mode(parse_expression("b + (b ∥ (c + b))")) == "inerter-cutset"
    assert conserved_mode(parse_expression("c ∥ (k + (c ∥ (c + b)))")) is None
    assert conserved_mode(parse_expression("b + (c ∥ b)")) is None
    modes = [conserved_mode(n) for n in networks(4)]
    assert (modes.count("spring-loop"), modes.count("inerter-cutset")) == (27, 2)


# --------------------------------------------------------------------------- command line
def _scenario_file(tmp_path, entries=None, suffix=".json"):
    path = tmp_path / f"scenarios{suffix}"
    if suffix == ".json":
        path.write_text(json.dumps(entries or [SCENARIO.to_dict()]), encoding="utf-8")
    else:
        path.write_text(entries, encoding="utf-8")
    return path


def _cli(*argv):
    out, err = io.StringIO(), io.StringIO()
    try:
        rc = main(list(argv), out, err)
    except SystemExit as exc:
        rc = exc.code
    return rc, out.getvalue(), err.getvalue()


@pytest.mark.parametrize("entries, key", [
    ([{"name": "x", "road_class": "C", "speed_kmh": "fast"}], "scenarios[0].speed_kmh"),
    ([{"name": "x", "road_class": "C", "speed_kmh": 36}, {"name": "y", "speed_kmh": 72}],
     "scenarios[1].road_class"),
    ([{"name": "x", "road_class": "Z", "speed_kmh": 36}], "scenarios[0].road_class"),
    ([{"name": "x", "road_class": "C", "speed_kmh": 36, "speed": 1}], "scenarios[0].speed"),
    ([{"name": "x", "road_class": "C", "speed_kmh": 36}, {"name": "x", "road_class": "D",
                                                          "speed_kmh": 36}], "scenarios[1].name"),
])
def test_bad_scenarios_file_exits_2_naming_the_key(tmp_path, entries, key):
    path = _scenario_file(tmp_path, entries)
    rc, out, err = _cli("--max-elements", "1", "-o", str(tmp_path / "out"),
                        "--scenarios", str(path))
    assert rc == 2 and err.startswith("error: ") and key in err and not out
    assert "Traceback" not in err and not (tmp_path / "out").exists()


def test_scenarios_in_toml_and_bad_files(tmp_path):
    toml = _scenario_file(tmp_path, '[[scenarios]]\nroad_class = "d"\nspeed_kmh = 72\n', ".toml")
    assert load_scenarios(toml) == [Scenario("D72", "D", 72.0)]
    bad = _scenario_file(tmp_path, '[[scenarios]]\nroad_class = "C"\nspeed_kmh = -1\n', ".toml")
    rc, _, err = _cli("--max-elements", "1", "-o", str(tmp_path / "o"), "--scenarios", str(bad))
    assert rc == 2 and "scenarios[0].speed_kmh" in err
    rc, _, err = _cli("--max-elements", "1", "-o", str(tmp_path / "o"), "--scenarios",
                      str(tmp_path / "missing.json"))
    assert rc == 2 and "missing.json" in err


def test_cli_conventions(tmp_path):
    rc, out, err = _cli("--max-elements", "3", "--count")
    assert rc == 0 and not err and out.splitlines()[-1] == "elements=3 networks=20"
    rc, out, err = _cli("--max-elements", "2")
    assert rc == 2 and err.startswith("error: ") and "-o DIR" in err
    assert _cli("--max-elements", "2", "-o", "d", "--workers", "1", "--scheduler", "x")[0] == 2
    afile = tmp_path / "file"
    afile.write_text("x")
    rc, _, err = _cli("--max-elements", "1", "-o", str(afile), "--workers", "0",
                      "--scenarios", str(_scenario_file(tmp_path)))
    assert rc == 4 and err.startswith("error: ") and "Traceback" not in err
    proc = subprocess.run([sys.executable, "-m", "isd.search", "--help"], capture_output=True,
                          text=True)
    assert proc.returncode == 0 and "--force" in proc.stdout and "resumed" in proc.stdout


@pytest.mark.slow
def test_cli_run_writes_the_report(tmp_path):
    """A tiny search through the command line: results, then report.md naming the best
    network per element count (read back from the database) and the front figure."""
    import sqlite3

    out = tmp_path / "s"
    rc, stdout, err = _cli("--max-elements", "1", "-o", str(out), "--workers", "0",
                           "--scenarios", str(_scenario_file(tmp_path)), "--particles", "6",
                           "--iterations", "3", "--no-polish")
    assert rc == 0, err
    assert "report: " in stdout
    report = (out / "report.md").read_text()
    best = sqlite3.connect(out / "results.sqlite").execute(
        "SELECT network FROM results WHERE feasible = 1 ORDER BY objective LIMIT 1").fetchone()[0]
    assert f"`{best}`" in report and "| 1 | 3 |" in report
    assert (out / "pareto.png").stat().st_size > 0 and (out / "pareto.svg").stat().st_size > 0
    assert (out / "pareto_sws.png").stat().st_size > 0 and "## Seat RMS against working space" in report
    assert (out / "best_network.png").stat().st_size > 0
    lib = (out / "best_mechatronic.lib").read_text()
    assert ".subckt TMECH p n" in lib and "motor km={km}" in lib and "admittance equals" in report
    # the best network through isd.synth's synthesis: its outputs, and T(s) realised again
    syn = json.loads((out / "best_synth" / "synthesis.json").read_text())
    assert syn["certificate"]["positive_real"] and "## The best network through isd.synth" in report
    assert syn["residual"]["mna_mechanical"] <= 1e-9 and syn["residual"]["mna_mechatronic"] <= 1e-9
    stored = sqlite3.connect(out / "results.sqlite").execute(
        "SELECT subckt FROM results WHERE network = ? AND feasible = 1", (best,)).fetchone()[0]
    want = admittance(parse_string("T\n" + stored + "Xt p 0 TNET\n.end\n"), "p")
    lib = (out / "best_synth" / "network.lib").read_text()
    got = admittance(parse_string("T\n" + lib + "\nXt p 0 TNET\n.end\n"), "p")
    s = 2j * np.pi * np.logspace(-2, 3, 30)
    np.testing.assert_allclose(np.polyval(got[0], s) / np.polyval(got[1], s),
                               np.polyval(want[0], s) / np.polyval(want[1], s), rtol=1e-9)


# --------------------------------------------------------------------------- classification
#: Designs the batched evaluator refuses (a mode of damping ratio ~1e-9, within its rounding
#: of the jω axis) although their response is finite: (network, scenario, values).
LIGHTLY_DAMPED = [
    ("k ∥ (k + b)", "C72", {"k1": 82791.5939467035, "k2": 131.7549546034203,
                            "b1": 203.8363063480381, "b0": 190.6404970782366}),
    ("(k ∥ b) + (k ∥ b)", "C72", {"k1": 148.68513594702554, "b1": 800.3508413195473,
                                  "k2": 932.1157604677056, "b2": 970.261163495534,
                                  "b0": 99.90876441407444}),
]


def _task(network, scenario="C72", settings=TINY, seed=7):
    from isd.search.scenarios import default_scenarios
    from isd.search.task import inline, make_task, seat_template

    sc = next(s for s in default_scenarios() if s.name == scenario)
    return make_task(network, sc.to_dict(), seat_template(), inline(NETLISTS / "quarter_car.net"),
                     inline(NETLISTS / "seat_passive.net"), settings, seed)


def _seat_at(task, values):
    from isd.search.enumerate import parse_expression, subckt
    from isd.search.task import render

    net = parse_expression(task["network"])
    return render(task["template"], subckt(net, values={k: v for k, v in values.items()
                                                        if k != "b0"}), values["b0"])


def _ngspice_rms(text: str, drive) -> tuple[float, float]:
    """Seat RMS acceleration [m/s²] and RMS working space [m] by a frequency integral of
    ngspice 39's AC transfer base → seat: ∫ |H|²·|F|²·psd df over f ≥ 0, F the road's drive.

    Each pole of damping ratio < 0.01 (from the system's eigenvalues: only where the samples go)
    gets Simpson grids nested geometrically around it (its half-width g: ±50g in 4000 steps,
    then decades of 4000 steps out to ≥ 5e4·g), the rest 4000 points per decade; one ``.ac
    lin`` per piece, each integrated alone.  Halving every step moves the integrals by
    < 1e-8 on the designs below."""
    from scipy.integrate import simpson

    from analog.statespace import state_space

    lam = np.linalg.eigvals(state_space(assemble(parse_string(text))).A)
    # a mode whose damping rounds to ≤ 0 has no width to resolve (the verifier refuses it):
    # it gets the general grid, so what it adds beyond that grid is what a test bounds
    light = [(float(abs(z.imag)) / (2 * np.pi), float(-z.real) / (2 * np.pi)) for z in lam
             if z.imag > 0 and 0 < -z.real < 1e-2 * abs(z)]
    cards = []

    def lin(a, b, n=4001):  # one plot each: integrated on its own, its ends shared
        cards.append(f".ac lin {n} {a:.17g} {b:.17g}")

    f_lo, f_hi, edges = 1e-4, 1e4, []
    for fr, g in light:
        lin(fr - 50 * g, fr + 50 * g)
        d, reach = 50 * g, min(0.5 * fr, max(0.01 * fr, 5e4 * g))  # ≥ 3 decades of tail
        while d < reach:
            e = min(10 * d, reach)
            lin(fr + d, fr + e)
            lin(fr - e, fr - d)
            d = e
        edges.append((fr - d, fr + d))
    cuts = [f_lo] + [x for e in sorted(edges) for x in e] + [f_hi]
    for a, b in zip(cuts[0::2], cuts[1::2]):  # geometric pieces: 4000 points per decade
        pieces = max(1, int(np.ceil(20 * np.log10(b / a))))
        ends = a * (b / a) ** (np.arange(pieces + 1) / pieces)
        ends[-1] = b
        for lo, hi in zip(ends[:-1], ends[1:]):
            lin(lo, hi, 201)
    # no operating point: a loop of springs (inductors) has none, and the circuit is linear
    body = re.sub(r"^\.ac .*$", "\n".join([".options noopac"] + cards), text, count=1,
                  flags=re.M)
    body = re.sub(r"^\.print .*$", "", body, flags=re.M)
    res = ngspice_run(body)
    assert len(res.plots) == len(cards)
    total = np.zeros(2)
    for p in res.plots:
        f, h = p["frequency"].real, p["v(seat)"]
        w = 2 * np.pi * f
        road = np.abs(drive.transfer(f)) ** 2 * drive.psd
        acc, sws = np.abs(1j * w * h) ** 2 * road, np.abs((1 - h) / (1j * w)) ** 2 * road
        total += [simpson(acc, x=f), simpson(sws, x=f)]
    return float(np.sqrt(total[0])), float(np.sqrt(total[1]))


def test_exact_decision_on_closed_forms():
    from isd.search.response import decide

    lc = "t\nVbase base 0 ac 1\nL1 base a 1\nC1 a 0 1\n"
    out = [("a", "a", "0", False)]
    # an undamped L–C the input drives: a pole at ω = 1/√(LC) = 1 rad/s, infinite
    verdict = decide(parse_string(lc + ".end\n"), "Vbase", out)
    assert verdict.finite is False and "ω = 1 rad/s" in verdict.reason
    assert decide(parse_string(lc + "R1 a 0 1e6\n.end\n"), "Vbase", out).finite is True
    # a tank between two nodes the input always moves alike: undamped but never reached
    bridge = ("t\nVbase base 0 ac 1\nR1 base a 1\nR2 base b 1\nC1 a 0 1\nC2 b 0 1\n"
              "L3 a m 1\nC3 m b 1\n.end\n")
    assert decide(parse_string(bridge), "Vbase", out + [("m", "m", "0", False)]).finite is True
    # the integral of a velocity with a DC gain drifts: a pole at s = 0
    rc = parse_string("t\nVbase base 0 ac 1\nR1 base a 1\nC1 a 0 1\n.end\n")
    assert decide(rc, "Vbase", [("x", "a", "0", True)]).finite is False
    assert decide(rc, "Vbase", [("x", "base", "a", True)]).finite is True
    # any linear element is decided (the MNA pencil): the L–C tank behind a unity
    # follower (E) is still undamped
    follower = ("t\nVbase base 0 ac 1\nE1 d 0 base 0 1\nL1 d a 1\nC1 a 0 1\n")
    verdict = decide(parse_string(follower + ".end\n"), "Vbase", out)
    assert verdict.finite is False and "ω = 1 rad/s" in verdict.reason
    assert decide(parse_string(follower + "R1 a 0 1e6\n.end\n"), "Vbase", out).finite is True


@pytest.mark.ngspice
@pytest.mark.parametrize("network, scenario, values", LIGHTLY_DAMPED)
def test_lightly_damped_designs_are_evaluated_not_refused(ngspice, network, scenario, values):
    from isd.search.response import check_tolerance, reevaluate
    from isd.search.task import B0, PREFIX, problem_of

    task = _task(network, scenario)
    problem = problem_of(task)
    design = {**{PREFIX + k: v for k, v in values.items() if k != "b0"}, B0: values["b0"]}
    result = op_result_at(problem, design)
    assert not np.isfinite(result.objective)        # the batched evaluator refuses it
    text = _seat_at(task, values)
    final = parse_string(text)
    result, decision = reevaluate(problem, result, final, problem.space.drive)
    assert decision.finite is True and "one-design" in decision.reason
    seat, sws = _ngspice_rms(text, problem.space.drive)
    tol = check_tolerance(final, problem.space.drive, problem.space.roles)
    assert result.metrics["rms.seat"] == pytest.approx(seat, rel=tol)
    assert result.metrics["sws"] == pytest.approx(sws, rel=tol)
    assert np.isfinite(result.objective)


def op_result_at(problem, design):
    from isd.design.optimize import result_at
    return result_at(problem, design)


@pytest.mark.slow
def test_a_lightly_damped_optimum_is_stored_with_its_numbers():
    from isd.defaults import NETLIST_CHECK_RTOL
    from isd.search.task import evaluate

    # the default search's row (seed 1, PSO 40 x 100 + polish): its optimum has b1 at its
    # bound and a mode within rounding of the jω axis, which both batched paths refuse
    row = evaluate(_task("k ∥ (k + b)", "C72", settings={}, seed=1))["row"]
    assert row["status"] in ("feasible", "infeasible") and row["seat_rms"] > 0
    assert row["response"] and "one-design" in row["response"]   # the refused path ran
    # its re-check tolerance widened by the mode's conditioning, and met
    assert row["netlist_check_tol"] > NETLIST_CHECK_RTOL
    assert row["netlist_check_rel"] <= row["netlist_check_tol"]


#: The default search's optimum (seed 1) of two spring–inerter tanks in series on B36: tuned
#: alike (k/b within 5e-6), their opposed oscillation at 672 rad/s barely couples to the seat,
#: so the state space has an eigenvalue whose real part rounds to +9e-12.
MATCHED_TANKS = ("(k ∥ b) + (k ∥ b)", "B36",
                 {"k1": 999240.4599034945, "b1": 2.2121401966476304, "k2": 999240.708003101,
                  "b2": 2.21215198033892, "b0": 102.41161011690765})


@pytest.mark.ngspice
def test_a_design_the_verifier_refuses_is_judged_exactly(ngspice):
    from isd.defaults import NETLIST_CHECK_RTOL
    from isd.search.response import confirm
    from isd.search.task import B0, PREFIX, problem_of
    from isd.seat.models import netlist_metrics
    from isd.seat.roles import roles_of

    network, scenario, values = MATCHED_TANKS
    task = _task(network, scenario)
    problem = problem_of(task)
    design = {**{PREFIX + k: v for k, v in values.items() if k != "b0"}, B0: values["b0"]}
    result = op_result_at(problem, design)
    assert np.isfinite(result.objective)            # the polynomial path evaluates it
    text = _seat_at(task, values)
    final = parse_string(text)
    with pytest.raises(ValueError, match="not asymptotically stable"):
        netlist_metrics(final, problem.space.drive, roles_of(final))   # the verifier does not
    kept, decision, rel = confirm(problem, result, final, problem.space.drive, "refused")
    assert decision.finite is True and "exact H2 integral" in decision.reason
    assert "± 672.091j 1/s" in decision.reason
    assert kept.metrics == result.metrics and rel <= NETLIST_CHECK_RTOL
    # independently: ngspice's AC transfer integrated over frequency
    seat, sws = _ngspice_rms(text, problem.space.drive)
    assert result.metrics["rms.seat"] == pytest.approx(seat, rel=NETLIST_CHECK_RTOL)
    assert result.metrics["sws"] == pytest.approx(sws, rel=NETLIST_CHECK_RTOL)


def test_a_provably_unstable_design_the_polynomials_evaluated_has_no_response():
    import dataclasses

    from isd.search.response import confirm
    from isd.search.task import B0, PREFIX, problem_of

    network, scenario, values = MATCHED_TANKS
    task = _task(network, scenario)
    problem = problem_of(task)
    design = {**{PREFIX + k: v for k, v in values.items() if k != "b0"}, B0: values["b0"]}
    result = op_result_at(problem, design)
    # the same seat with every damper taken out (R = 1/c cards deleted): undamped
    # resonances the road drives, which the exact decision must call infinite
    undamped = re.sub(r"^r\S*\s.*$", "", _seat_at(task, values), flags=re.M | re.I)
    gone, decision, _ = confirm(problem, dataclasses.replace(result), parse_string(undamped),
                                problem.space.drive, "refused")
    assert decision.finite is False and "no stationary response" in decision.reason
    assert not np.isfinite(gone.objective) and not gone.feasible


@pytest.mark.slow
def test_the_matched_tanks_optimum_is_stored_not_failed():
    from isd.search.task import evaluate

    network, scenario, _ = MATCHED_TANKS
    out = evaluate(_task(network, scenario, settings={}, seed=1))
    assert out["ok"], out.get("error")
    row = out["row"]
    assert row["status"] in ("feasible", "infeasible") and row["seat_rms"] > 0
    assert "exact H2 integral" in row["response"] and row["netlist_check_rel"] <= 1e-9


@pytest.mark.slow
def test_rows_name_the_variables_at_their_bounds(serial):
    """The at_bounds column lists exactly the stored values that equal an end of their range
    (a log range for the elements, linear for b0), to √ftol of the range."""
    from isd.search.task import B0_RANGE, RANGES

    _, rows = serial
    seen = 0
    for row in rows.values():
        want = {}
        for name, value in json.loads(row["values"]).items():
            if name == "b0":
                low, high = B0_RANGE
                x = (value - low) / (high - low)
            else:
                low, high = RANGES[name[0]]
                x = np.log(value / low) / np.log(high / low)
            if x <= 1e-6 or x >= 1 - 1e-6:
                want["t_" + name] = "low" if x <= 1e-6 else "high"
        got = json.loads(row["at_bounds"]) if row["at_bounds"] else {}
        assert got == want, (row["network"], row["values"])
        seen += bool(got)
    assert seen  # the tiny swarm leaves some optimum on its box


def test_a_task_interrupted_inside_an_import_stops_the_run(monkeypatch):
    """A Ctrl-C that an extension module's import turned into ImportError is not a failed
    task (it once failed all 81 tasks of a search with 'type already registered')."""
    from isd.search import task as task_module

    def interrupted_import(task, t0):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise ImportError("initialization failed") from exc

    monkeypatch.setattr(task_module, "_optimise", interrupted_import)
    with pytest.raises(KeyboardInterrupt):
        task_module.evaluate({"network": "c", "scenario": {"name": "C36"}})


def test_sws_front_is_the_set_no_optimum_dominates():
    """The front of seat RMS against SWS against its definition, pair by pair: a feasible
    row is on it exactly when no other feasible row is at least as good in both and better
    in one (random rows with ties and infeasible ones)."""
    from isd.search.report import sws_front

    rng = np.random.default_rng(7)
    rows = [{"feasible": int(rng.random() < 0.8), "sws": float(rng.integers(1, 30)),
             "seat_rms": float(rng.integers(1, 30)), "elements": int(rng.integers(1, 7)),
             "network": str(i)} for i in range(300)]
    feas = [r for r in rows if r["feasible"]]

    def dominated(r):
        return any(o["sws"] <= r["sws"] and o["seat_rms"] <= r["seat_rms"]
                   and (o["sws"] < r["sws"] or o["seat_rms"] < r["seat_rms"]) for o in feas)

    front = sws_front(rows)
    points = {(r["sws"], r["seat_rms"]) for r in feas if not dominated(r)}
    assert {(r["sws"], r["seat_rms"]) for r in front} == points and len(front) == len(points)
    assert [r["sws"] for r in front] == sorted(r["sws"] for r in front)
    for r in front:  # of equal points, the fewest elements
        assert r["elements"] == min(o["elements"] for o in feas
                                    if (o["sws"], o["seat_rms"]) == (r["sws"], r["seat_rms"]))


def test_scenarios_of_one_speed_share_one_optimisation(tmp_path):
    """Classes B and D at 36 km/h: the drives' spectra are proportional (the class only scales
    the roughness), so one optimisation serves both. The shared row holds the design of B36's
    optimum with D36's own metrics, equal to a one-design netlist evaluation on D36's road;
    its objective equals B36's (a relative objective of proportional inputs), and D36's own
    optimisation finds no better design. A 72 km/h road is another shape: optimised alone."""
    from isd.search.scenarios import equivalent_groups
    from isd.search.task import _context, evaluate, inline, make_task, render, seat_template
    from isd.seat.models import NETLISTS, netlist_metrics
    from isd.seat.roles import roles_of

    b36, d36, c72 = Scenario("B36", "B", 36.0), Scenario("D36", "D", 36.0), Scenario("C72", "C", 72.0)
    vehicle, passive = inline(NETLISTS / "quarter_car.net"), inline(NETLISTS / "seat_passive.net")
    assert [[s.name for s in g] for g in equivalent_groups([b36, c72, d36], vehicle, passive)] \
        == [["B36", "D36"], ["C72"]]
    settings = {"particles": 10, "iterations": 20, "polish": True}
    summary = run_search(1, tmp_path, [b36, d36, c72], workers=0, seed=3, progress=False,
                         **settings)
    assert summary.computed == 9 and not summary.failures
    rows = _rows(tmp_path)
    template = seat_template()
    drive, ref = _context(vehicle, passive, "D", 36.0)
    for net in ("c", "k", "b"):
        b, d = rows[(net, "B36")], rows[(net, "D36")]
        assert b["optimised_in"] is None and rows[(net, "C72")]["optimised_in"] is None
        assert d["optimised_in"] == "B36" and d["values"] == b["values"]
        if not d["feasible"]:
            continue
        seat = parse_string(render(template, d["subckt"], d["b0"]))
        m = netlist_metrics(seat, drive, roles_of(seat))
        assert d["seat_rms"] == pytest.approx(m["rms.seat"], rel=1e-9)
        assert d["sws"] == pytest.approx(m["sws"], rel=1e-9)
        assert d["passive_seat_rms"] == pytest.approx(ref["rms.seat"], rel=1e-12)
        assert d["objective"] == pytest.approx(b["objective"], rel=1e-9)
        own = evaluate(make_task(net, d36.to_dict(), template, vehicle, passive, settings, 3))
        assert own["row"]["objective"] >= d["objective"] * (1 - 1e-6)
