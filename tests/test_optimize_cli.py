"""``python -m isd.optimize SPEC.toml``: outputs, their consistency with the netlist path and
ngspice 39, bad inputs (exit 2, key named, no traceback), refusals to write (exit 4), an
infeasible specification (exit 3), --version and --help.

The ordinary run and the bad inputs run ``python -m isd.optimize`` in subprocesses (as a user
runs it; independent ones started together); the refusals, the infeasible case and the umask
077 run call ``isd.design.cli.main`` in-process to keep the file fast.  Oracles: the
one-design path ``isd.seat.models.netlist_metrics`` on the written optimum.net, and ngspice 39 on
the same file.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from analog.ac import ac
from analog.ngspice import run as ngspice_run
from circuits import parse_file
from isd import __version__
from isd.design.cli import main
from isd.design.spec import load_spec
from isd.ride.road import Road
from isd.seat.models import netlist_metrics, vehicle_filter

ROOT = Path(__file__).resolve().parents[1]
NETLISTS = ROOT / "netlists"
ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(
    [str(ROOT)] + ([os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH") else [])),
    OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")  # runs share the cores
OUTPUTS = ("optimum.json", "optimum.net")
JSON_KEYS = {"spec", "netlist", "reference", "input", "method", "variables", "objective",
             "metrics", "constraints", "feasible", "evaluations", "seconds", "polish", "at_bounds",
             "reference_metrics", "checks", "units", "conventions"}


def spec_text(nl: Path | None, netlist: str = "seat_isd_network.net", top: str = "",
              sws_max: str = "1.0") -> str:
    """A small specification (10 particles × 10 iterations) on the copy ``nl`` of netlists/
    (absolute paths), or with bare names when ``nl`` is None."""
    q = lambda name: json.dumps(str(nl / name) if nl else name)  # noqa: E731  (TOML-quoted)
    return f"""{top}netlist = {q(netlist)}
reference = {q("seat_passive.net")}

[input]
road_class = "C"
speed_kmh = 36
vehicle = {q("quarter_car.net")}

[variables]
c11 = {{ low = 10, high = 2e4 }}
b0 = {{ low = 0, high = 200, scale = "linear" }}

[objective]
terms = {{ "rms.seat" = 1.0 }}

[[constraints]]
metric = "sws"
max = {sws_max}

[optimizer]
particles = 10
iterations = 10
seed = 1
"""


def mutate(text: str, old: str, new: str) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


def start(args, cwd, umask: int = 0o022) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "isd.optimize", *map(str, args)], cwd=cwd,
                            env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            umask=umask)


def finish(proc: subprocess.Popen) -> tuple[int, str, str]:
    out, err = proc.communicate(timeout=120)
    return proc.returncode, out, err


def cli(args, cwd, umask: int = 0o022) -> tuple[int, str, str]:
    return finish(start(args, cwd, umask))


def snapshot(folder: Path) -> dict:
    return {n: ((folder / n).read_bytes(), (folder / n).stat().st_ino) for n in OUTPUTS}


@pytest.fixture(scope="module")
def nl(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("bundle") / "netlists"
    shutil.copytree(NETLISTS, d)
    return d


def in_process(args, capsys, umask: int | None = None) -> tuple[int, str, str]:
    old = os.umask(umask) if umask is not None else None
    try:
        rc = main([str(a) for a in args])
    finally:
        if old is not None:
            os.umask(old)
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture(scope="module")
def good(nl):
    """One ordinary run in a subprocess under umask 022."""
    work = nl.parent / "good"
    work.mkdir()
    spec = work / "spec.toml"
    spec.write_text(spec_text(nl))
    rc, out, err = cli([spec, "-o", work / "out"], work, 0o022)
    assert rc == 0, err
    return work, out, err


# --------------------------------------------------------------------------- a run
@pytest.mark.slow
def test_outputs_and_documented_keys(good):
    work, out, err = good
    assert sorted(os.listdir(work / "out")) == sorted(OUTPUTS)
    data = json.loads((work / "out" / "optimum.json").read_text())
    assert JSON_KEYS <= set(data)
    assert data["feasible"] is True and data["method"] in ("pso", "pso+polish")
    assert data["polish"]["method"] == "SLSQP" and data["polish"]["improvement"] >= 0
    assert set(data["variables"]) == {"c11", "b0"}
    assert 10 <= data["variables"]["c11"] <= 2e4 and 0 <= data["variables"]["b0"] <= 200
    assert {"rms.seat", "rms.head", "sws", "transmissibility"} <= set(data["metrics"])
    (c,) = data["constraints"]
    assert c["metric"] == "sws" and c["satisfied"] is True
    assert c["bound"] == pytest.approx(data["reference_metrics"]["sws"], rel=1e-15)
    assert c["margin"] == pytest.approx((c["bound"] - c["value"]) / c["bound"], rel=1e-12)
    assert c["value"] == data["metrics"]["sws"]
    assert data["checks"]["batched_vs_netlist_rel"] <= 1e-9
    assert "Traceback" not in out + err and "written:" in out


@pytest.mark.slow
def test_metrics_equal_the_netlist_path_on_optimum_net(good, nl):
    """optimum.json's metrics (batched) ≡ netlist_metrics of optimum.net as parsed from disk,
    on the road rebuilt from optimum.json's own input block; both are exact stationary
    values of a ~20-state system, so 1e-9 is generous against round-off."""
    work, _, _ = good
    data = json.loads((work / "out" / "optimum.json").read_text())
    inp = data["input"]
    assert inp["vehicle"] == str(nl / "quarter_car.net") and inp["coupling"] == "one-way"
    road = Road.iso(inp["road_class"], inp["speed_kmh"], form=inp["road_form"],
                    white_noise=inp["white_noise"])
    drive = vehicle_filter(road, parse_file(inp["vehicle"]))
    opt = parse_file(work / "out" / "optimum.net")
    for name, value in data["variables"].items():
        assert opt.param(name) == value            # substituted at full precision
    ref = netlist_metrics(opt, drive)
    assert set(ref) == set(data["metrics"])
    for k, v in ref.items():
        assert data["metrics"][k] == pytest.approx(v, rel=1e-9), k
    base = netlist_metrics(parse_file(nl / "seat_passive.net"), drive)
    for k, v in base.items():
        assert data["reference_metrics"][k] == pytest.approx(v, rel=1e-9), k


@pytest.mark.slow
@pytest.mark.ngspice
def test_optimum_net_runs_in_ngspice_and_matches_our_ac(good, ngspice):
    """ngspice -b on optimum.net (errors in its output raise) ≡ analog.ac.ac of the same file,
    for every printed output over the deck's own sweep, ≤ 1e-6 (test_study_netlists' bound)."""
    work, _, _ = good
    path = work / "out" / "optimum.net"
    result = ngspice_run(path, executable=ngspice)     # raises on an error line or exit status
    assert not re.search(r"warning|error", result.stdout + result.stderr, re.IGNORECASE)
    ref = result.ac
    f = ref["frequency"]
    assert len(f) == 301 and f[0] == pytest.approx(0.1) and f[-1] == pytest.approx(100.0)
    net = parse_file(path)
    ours = ac(net, f)
    printed = [f"{p.quantity}({','.join(p.args)})" for pr in net.prints for p in pr.outputs]
    assert {"v(seat)", "v(xh.pelvis)", "v(xh.head)"} <= set(printed)
    for text in printed:
        assert np.max(np.abs(ours[text] - ref[text]) / np.abs(ref[text])) <= 1e-6, text


@pytest.mark.slow
def test_file_permissions_follow_the_umask(good, tmp_path, capsys):
    work, _, _ = good
    assert in_process([work / "spec.toml", "-o", tmp_path / "out077"], capsys, 0o077)[0] == 0
    for name in OUTPUTS:
        assert (work / "out" / name).stat().st_mode & 0o777 == 0o644, name
        assert (tmp_path / "out077" / name).stat().st_mode & 0o777 == 0o600, name
    assert not [n for n in os.listdir(work / "out") if n.startswith(".tmp-")]


def test_bare_names_are_next_to_the_spec_else_bundled(tmp_path):
    """Documented resolution: relative to the spec's folder first, then netlists/."""
    spec = tmp_path / "spec.toml"
    spec.write_text(spec_text(None))
    s = load_spec(spec)
    assert (s.netlist, s.reference, s.vehicle) == tuple(
        NETLISTS / n for n in ("seat_isd_network.net", "seat_passive.net", "quarter_car.net"))
    shutil.copy(NETLISTS / "seat_passive.net", tmp_path / "seat_passive.net")
    assert load_spec(spec).reference == tmp_path / "seat_passive.net"


# --------------------------------------------------------------------------- bad input
def _bad_netlists(nl: Path) -> dict[str, tuple[str, int, int]]:
    """Broken copies of the ISD seat: (file name, line, column of the error)."""
    src = (nl / "seat_isd_network.net").read_text()
    syntax = mutate(src, "Rc11 base seat {1/c11}\n", "Rc11 base seat {1/c11\n")
    (nl / "broken_syntax.net").write_text(syntax)
    lines = syntax.splitlines()
    row = next(i for i, ln in enumerate(lines) if ln.startswith("Rc11 "))
    (nl / "no_input.net").write_text(mutate(src, "*@ input Vbase\n", ""))
    return {"syntax": ("broken_syntax.net", row + 1, lines[row].index("{") + 1)}


def _bad_cases(nl: Path) -> dict[str, tuple[str, list[str]]]:
    """Case → (spec text, substrings the error must contain)."""
    base = spec_text(nl)
    loc = _bad_netlists(nl)
    big = "9" * 400
    bad_toml = mutate(base, "particles = 10\n", "particles = 10 10\n")
    toml_line = bad_toml.splitlines().index("particles = 10 10") + 1
    name, line, col = loc["syntax"]
    return {
        "unknown_top_key": (spec_text(nl, top="bogus = 1\n"), ["key 'bogus': unknown key", "known:"]),
        "negative_speed": (mutate(base, "speed_kmh = 36", "speed_kmh = -5"),
                           ["key 'input.speed_kmh'", "got -5"]),
        "huge_speed": (mutate(base, "speed_kmh = 36", "speed_kmh = 1e300"),
                       ["input.speed_kmh", "1e+300"]),
        "400_digit_speed": (mutate(base, "speed_kmh = 36", f"speed_kmh = {big}"),
                            ["key 'input.speed_kmh': must be a finite number in [0.1, 500] km/h", "an integer of 400 digits"]),
        "low_above_high": (mutate(base, "low = 10, high = 2e4", "low = 3e4, high = 2e4"),
                           ["variables.c11", "low < high"]),
        "log_scale_low_zero": (mutate(base, "low = 10, high = 2e4 }",
                                      "low = 0, high = 2e4, scale = \"log\" }"),
                               ["variables.c11.low", "log scale"]),
        "not_a_param": (mutate(base, "c11 = {", "zz9 = {"), ["zz9", "not a global .param"]),
        # a negative damper is an active element: it would beat every passive design
        "negative_element_low": (mutate(base, "low = 10, high = 2e4 }", "low = -100, high = 2e4 }"),
                                 ["key 'variables.c11.low': must be >= 0", "Rc11", "got -100"]),
        "unknown_metric": (mutate(base, '"rms.seat" = 1.0', '"rms.knee" = 1.0'),
                           ["objective", "unknown metric 'rms.knee'"]),
        "constraints_not_array": (
            mutate(spec_text(nl, top="constraints = 5\n"),
                   "[[constraints]]\nmetric = \"sws\"\nmax = 1.0\n", ""),
            ["key 'constraints': must be an array"]),
        "missing_netlist": (spec_text(nl, netlist="missing.net"),
                            ["key 'netlist': no file", "missing.net"]),
        "invalid_toml": (bad_toml, ["invalid TOML", f"line {toml_line}"]),
        "netlist_syntax": (spec_text(nl, netlist=name), [f"{nl / name}:{line}:{col}:", "'{'"]),
        "netlist_without_input": (spec_text(nl, netlist="no_input.net"),
                                  ["no_input.net", "no 'input' role", "*@ input"]),
    }


@pytest.fixture(scope="module")
def bad_runs(nl):
    cases = _bad_cases(nl)
    procs = {}
    for case, (text, _) in cases.items():
        d = nl.parent / f"bad_{case}"
        d.mkdir()
        (d / "spec.toml").write_text(text)
        procs[case] = (start([d / "spec.toml", "-o", d / "out"], d), d)
    return {case: (finish(p), d, cases[case][1]) for case, (p, d) in procs.items()}


BAD = ["unknown_top_key", "negative_speed", "huge_speed", "400_digit_speed", "low_above_high",
       "log_scale_low_zero", "not_a_param", "negative_element_low", "unknown_metric", "constraints_not_array",
       "missing_netlist", "invalid_toml", "netlist_syntax", "netlist_without_input"]


@pytest.mark.slow
@pytest.mark.parametrize("case", BAD)
def test_bad_input_exits_2_naming_the_key(bad_runs, case):
    (rc, out, err), d, expected = bad_runs[case]
    assert rc == 2, (case, out, err)
    assert err.startswith("error: ")
    for text in expected:
        assert text in err, (text, err)
    assert "Traceback" not in out + err
    assert not (d / "out").exists()                # nothing written


@pytest.mark.slow
def test_every_bad_case_is_parametrized(bad_runs):
    assert sorted(BAD) == sorted(bad_runs)


# --------------------------------------------------------------------------- refusals
@pytest.mark.slow
def test_existing_outputs_need_force(good, capsys):
    """Exit 4 and byte-identical files (same inodes) without --force; replaced with it (a
    different seed gives different content; os.replace gives new inodes)."""
    work, _, _ = good
    folder = work / "again"
    shutil.copytree(work / "out", folder)
    before = snapshot(folder)
    rc, out, err = in_process([work / "spec.toml", "-o", folder, "--seed", "2"], capsys)
    assert rc == 2 and "already exists" in err and "--force" in err
    assert "Traceback" not in out + err
    assert snapshot(folder) == before
    rc, out, err = in_process([work / "spec.toml", "-o", folder, "--seed", "2", "--force"], capsys)
    assert rc == 0, err
    after = snapshot(folder)
    for name in OUTPUTS:
        assert after[name][0] != before[name][0] and after[name][1] != before[name][1], name
    assert json.loads(after["optimum.json"][0])["variables"] != json.loads(
        before["optimum.json"][0])["variables"]


@pytest.mark.slow
def test_out_is_a_regular_file_or_below_one(good, capsys):
    work, _, _ = good
    target = work / "a_file"
    target.write_text("keep me\n")
    rc1, out1, err1 = in_process([work / "spec.toml", "-o", target], capsys)
    rc2, out2, err2 = in_process([work / "spec.toml", "-o", target / "sub"], capsys)
    assert rc1 == 4 and f"--out {target} is a file, not a directory" in err1
    assert rc2 == 4 and f"cannot create the directory '{target / 'sub'}'" in err2
    assert "Traceback" not in out1 + err1 + out2 + err2
    assert target.read_text() == "keep me\n"


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
def test_unwritable_directory(good, capsys):
    """A directory nobody may write into, root included (chmod 0500 does not stop root):
    procfs refuses new entries in /proc/self, and says so to access(2)."""
    work, _, _ = good
    ro = Path("/proc/self")
    assert not os.access(ro, os.W_OK)
    rc, out, err = in_process([work / "spec.toml", "-o", ro / "out"], capsys)
    assert rc == 4 and "cannot write" in err and "Traceback" not in out + err
    assert not (ro / "out").exists()


# --------------------------------------------------------------------------- infeasible
def test_infeasible_spec_exits_3_and_writes_nothing(nl, tmp_path, capsys):
    """All or nothing: an infeasible best design is no optimum, so neither optimum.json nor
    optimum.net (nor the folder) is written; the best one found is shown, and exit 3."""
    spec = tmp_path / "spec.toml"
    spec.write_text(spec_text(nl, sws_max="1e-6"))
    rc, out, err = in_process([spec, "-o", tmp_path / "out"], capsys)
    assert rc == 3 and "no design meets the constraints" in err and "nothing is written" in err
    assert "Traceback" not in out + err
    assert "constraint sws <=" in out and "VIOLATED" in out  # the best one found, on stdout
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------- --version, --help
def test_version_and_help(capsys):
    for flag in ("--version", "--help"):
        with pytest.raises(SystemExit) as exc:
            main([flag])
        assert exc.value.code == 0, flag
    out = capsys.readouterr().out
    out_v, _, out_h = out.partition("\n")
    assert out_v.split() == ["python", "-m", "isd.optimize", __version__]
    for key in ("road_class", "speed_kmh", "[[constraints]]", "[variables]", "[objective]",
                "[optimizer]", "vehicle", "optimum.json", "optimum.net", "--force"):
        assert key in out_h, key


def test_failed_netlist_check_exits_3(tmp_path, monkeypatch, capsys):
    """A one-design path that disagrees by 1e-6 (as a wrong model would) fails the
    batched-vs-netlist check: the command exits 3, names the check, and writes nothing."""
    import isd.design.runspec as runspec
    from isd.design.cli import main

    real = runspec.netlist_metrics

    def off(*args, **kw):
        return {k: v * (1 + 1e-6) for k, v in real(*args, **kw).items()}

    monkeypatch.setattr(runspec, "netlist_metrics", off)
    spec = tmp_path / "s.toml"
    spec.write_text('netlist = "seat_isd_network.net"\nreference = "seat_passive.net"\n'
                    '[input]\nvehicle = "quarter_car.net"\n[variables]\nb0 = { low = 0, high = 200 }\n'
                    '[objective]\nterms = { "rms.seat" = 1.0 }\n'
                    '[optimizer]\nparticles = 4\niterations = 2\npolish = false\n')
    assert main([str(spec), "-o", str(tmp_path / "out")]) == 3
    err = capsys.readouterr().err
    assert "check 'batched vs netlist' failed" in err and "Traceback" not in err
    assert not (tmp_path / "out" / "optimum.json").exists()


# --------------------------------------------------------------------------- honest optima
def test_an_optimum_on_its_bound_says_so(nl, tmp_path, capsys):
    """c11 limited to [5000, 2e4] N·s/m: the seat wants less damping, so the optimum sits on
    the lower bound, and optimum.json and the table say so (the optimiser's claim checked
    by the one-design path: J grows into the range, 1 % above the bound)."""
    spec = tmp_path / "spec.toml"
    spec.write_text(mutate(spec_text(nl), "low = 10, high = 2e4 }", "low = 5000, high = 2e4 }"))
    rc, out, err = in_process([spec, "-o", tmp_path / "out"], capsys)
    assert rc == 0, err
    data = json.loads((tmp_path / "out" / "optimum.json").read_text())
    assert data["at_bounds"] == {"c11": "low"} and data["variables"]["c11"] == pytest.approx(5000)
    assert "at bounds: c11 = 5000 (variables.c11.low)" in out
    built = load_spec(spec)
    road = Road.iso("C", 36)
    drive = vehicle_filter(road, parse_file(built.vehicle))
    ref = netlist_metrics(parse_file(built.reference), drive)["rms.seat"]

    def seat(c11):
        net = parse_file(built.netlist, params={**data["variables"], "c11": c11})
        return netlist_metrics(net, drive)["rms.seat"] / ref

    assert seat(5000.0) < seat(5050.0)
    assert data["objective"] == pytest.approx(seat(data["variables"]["c11"]), rel=1e-9)


def test_a_non_passive_optimum_exits_3(tmp_path, capsys):
    """A variable of positive range that an expression turns into a negative damper
    (Rc11 = −1/c11) passes the range check, but the optimum is not passive: exit 3."""
    net = (NETLISTS / "seat_isd_network.net").read_text()
    (tmp_path / "neg.net").write_text(mutate(net, "Rc11 base seat {1/c11}", "Rc11 base seat {-1/c11}"))
    for lib in ("lib",):
        shutil.copytree(NETLISTS / lib, tmp_path / lib)
    spec = tmp_path / "s.toml"
    spec.write_text(f'netlist = "{tmp_path / "neg.net"}"\nreference = "seat_passive.net"\n'
                    '[input]\nvehicle = "quarter_car.net"\n[variables]\nc11 = { low = 10, high = 2e4 }\n'
                    '[objective]\nterms = { "rms.seat" = 1.0 }\n'
                    '[optimizer]\nparticles = 4\niterations = 2\npolish = false\n')
    rc = main([str(spec), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 3 and "not passive" in err and "Rc11 = -" in err, err
    assert not (tmp_path / "out").exists()
