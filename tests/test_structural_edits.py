"""The netlist is the model: structural edits made by hand flow into the metrics, the optimum,
the working space and the reports.

Each edit is made on a copy of netlists/:

* ``cushion``  — a cushion damper ``Rcush base seat {1/ccush}`` with ``.param ccush=300``;
* ``head``     — the head hung on the pelvis (lib/human.lib: ``Lk5 pelvis head``,
  ``Rc5 pelvis head``);
* ``typed``    — ``Lk1 base seat 50u`` (20 kN/m) while ``.param k1`` stays 15000;
* ``renamed``  — instance ``Xh`` renamed ``Xocc``, probes and .print updated;
* ``stale``    — the same rename without updating the ``*@ probe`` lines (an error).

Independent oracle: ngspice 39 AC of the edited deck (its float64 rawfile) integrated against
the drive, ∫|j2πf·H(f)·G(f)|²·S df for accelerations and ∫|H_rel(f)·G(f)/(2πf)|²·S df for
the working space, with G = the drive's ``ShapingFilter.transfer`` and S its PSD, by Simpson's
rule in ln f over 200 points per decade on [0.1 mHz, 10 kHz].  The variance outside that band
is ~3e-10 of the total (the accelerations fall as f⁻² above the tyre mode; measured by moving
the upper limit a decade) and the quadrature error at this density is < 1e-12, so the
comparison is held to 1e-6 relative — the rawfile has no printed-precision limit.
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
from scipy.integrate import simpson

from analog.ngspice import run as ngspice_run
from circuits import Probe, parse_file
from isd.design.space import DesignSpace
from isd.errors import RoleError
from isd.ride.road import Road
from isd.seat.models import netlist_metrics, seat_response, vehicle_filter
from isd.seat.roles import roles_of
from isd.study import report

ROOT = Path(__file__).resolve().parents[1]
NETLISTS = ROOT / "netlists"
SEAT = "seat_isd_network.net"
NETWORK = ("c11", "c22", "c33", "k11", "b1", "b0")
ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(
    [str(ROOT)] + ([os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH") else [])),
    OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
QUAD_RTOL = 1e-6
EDITS = ("cushion", "head", "typed", "renamed")


def sub(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert text.count(old) == 1, (path, old)
    path.write_text(text.replace(old, new))


def make_copy(root: Path, edit: str) -> Path:
    """A copy of netlists/ with one edit; returns the edited seat netlist."""
    d = root / edit / "netlists"
    shutil.copytree(NETLISTS, d)
    seat = d / SEAT
    if edit == "cushion":
        sub(seat, ".include lib/human.lib\n", ".include lib/human.lib\n.param ccush=300\n")
        sub(seat, "Xh seat seat_human\n", "Xh seat seat_human\nRcush base seat {1/ccush}\n")
    elif edit == "head":
        sub(d / "lib" / "human.lib", "Lk5 trunk head", "Lk5 pelvis head")
        sub(d / "lib" / "human.lib", "Rc5 trunk head", "Rc5 pelvis head")
    elif edit == "typed":
        sub(seat, "Lk1 base seat {1/k1}", "Lk1 base seat 50u")
    elif edit in ("renamed", "stale"):
        sub(seat, "Xh seat seat_human", "Xocc seat seat_human")
        head, sep, body = seat.read_text().partition(".include")
        if edit == "renamed":
            head = head.replace("v(xh.", "v(xocc.")
        seat.write_text(head + sep + body.replace("v(xh.", "v(xocc."))
    elif edit != "unedited":
        raise AssertionError(edit)
    return seat


@pytest.fixture(scope="module")
def seats(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("edits")
    return {e: make_copy(root, e) for e in ("unedited",) + EDITS + ("stale",)}


@pytest.fixture(scope="module")
def drive():
    """The study's one-way base input: ISO 8608 class C at 36 km/h through the quarter car."""
    return vehicle_filter(Road.iso("C", 36.0), parse_file(NETLISTS / "quarter_car.net"))


def batched(path: Path, drive, designs: dict) -> dict[str, np.ndarray]:
    net = parse_file(path)
    space = DesignSpace(net, drive, list(designs))
    m = space.metrics({k: np.asarray(v, dtype=float) for k, v in designs.items()})
    assert np.all(m.valid)
    return m.values


def own(path: Path, names=NETWORK) -> dict[str, float]:
    net = parse_file(path)
    return {n: net.param(n) for n in names}


def rel(a, b) -> float:
    return abs(a - b) / abs(b)


def ngspice_ac(path: Path, executable: str, extra: str = ""):
    """ngspice AC of the deck on the fine log grid (a copy beside it, so .include works).
    The rawfile holds every node voltage and branch current, whatever .print names."""
    text = path.read_text()
    text = re.sub(r"(?m)^\.ac .*$", ".ac dec 200 0.1m 10k", text)
    text = re.sub(r"(?m)^\.print .*$", f".print ac v(seat) v(base,seat){extra}", text)
    deck = path.with_name(path.stem + "_fine.cir")
    deck.write_text(text)
    return ngspice_run(deck, executable=executable).ac


def integrate(plot, drive, vector: np.ndarray, power: int) -> float:
    """RMS of (j2πf)^power · vector · G(f) under the drive's white noise (one-sided PSD)."""
    f = plot["frequency"]
    w = 2 * np.pi * f
    psd = np.abs(vector * drive.transfer(f)) ** 2 * w ** (2 * power) * drive.psd
    return float(np.sqrt(simpson(psd * f, x=np.log(f))))


def node(probe_text: str) -> str:
    (n,) = Probe.from_text(probe_text).args
    return f"v({n.lower()})"


# --------------------------------------------------------------------------- batched ≡ ngspice
@pytest.mark.slow
@pytest.mark.ngspice
@pytest.mark.parametrize("edit", ("unedited",) + EDITS)
def test_batched_metrics_equal_ngspice_quadrature(seats, drive, ngspice, edit):
    """DesignSpace at the netlist's own values ≡ ngspice AC ⊗ drive, every probe and the SWS;
    a second design in the same batch ≡ the one-design path with .param overrides."""
    path = seats[edit]
    names = NETWORK + (("ccush",) if edit == "cushion" else ())
    base = own(path, names)
    other = {n: v * (0.5 if n == "b0" else 2.0) for n, v in base.items()}
    m = batched(path, drive, {n: [base[n], other[n]] for n in names})
    plot = ngspice_ac(path, ngspice)
    roles = roles_of(parse_file(path))
    for name, text in roles.probes.items():
        quad = integrate(plot, drive, plot[node(text)], 1)
        assert rel(m[f"rms.{name}"][0], quad) <= QUAD_RTOL, name
    a, b = roles.sws
    h_rel = plot[f"v({a})"] - plot[f"v({b})"]
    assert rel(m["sws"][0], integrate(plot, drive, h_rel, -1)) <= QUAD_RTOL
    one = netlist_metrics(parse_file(path, params=other), drive)
    for k, v in one.items():
        assert rel(m[k][1], v) <= 1e-9, k


@pytest.mark.parametrize("edit, changed", [("cushion", ("rms.seat", "sws")),
                                           ("head", ("rms.head",)),
                                           ("typed", ("sws", "rms.seat"))])
def test_edit_changes_the_metrics(seats, drive, edit, changed):
    """Same design values, different netlist: the batched metrics move by more than 1 %."""
    design = {n: [v] for n, v in own(seats["unedited"]).items()}
    before = batched(seats["unedited"], drive, design)
    after = batched(seats[edit], drive, design)
    for k in changed:
        assert rel(after[k][0], before[k][0]) > 0.01, k
    if edit == "head":  # the seat and pelvis still see the head's mass: they move, but less
        assert rel(after["rms.seat"][0], before["rms.seat"][0]) > 1e-4


def test_renaming_the_instance_changes_nothing(seats, drive):
    """A pure rename (probes updated): every metric identical to round-off."""
    design = {n: [v] for n, v in own(seats["unedited"]).items()}
    before = batched(seats["unedited"], drive, design)
    after = batched(seats["renamed"], drive, design)
    assert set(after) == set(before)
    for k in before:
        assert rel(after[k][0], before[k][0]) <= 1e-12, k


def test_cushion_damper_is_a_design_variable(seats, drive):
    """ccush is a .param like any other: heavier damping stiffens the seat (lower SWS), and
    ccush → 0 tends to the unedited seat."""
    c = np.array([1e-6, 300.0, 3000.0])
    m = batched(seats["cushion"], drive, {"ccush": c})
    ref = netlist_metrics(parse_file(seats["unedited"]), drive)
    assert rel(m["sws"][0], ref["sws"]) <= 1e-6 and rel(m["rms.seat"][0], ref["rms.seat"]) <= 1e-6
    assert m["sws"][2] < m["sws"][1] < m["sws"][0]


# --------------------------------------------------------------------------- the typed spring
@pytest.mark.ngspice
def test_typed_spring_sws_is_the_integrated_relative_velocity(seats, drive, ngspice):
    """SWS = RMS ∫(v(base) − v(seat)) dt = L·RMS(i(Lk1)) with L = 50 µH (the spring's own
    force over its typed stiffness), not i(Lk1)/k1 with the unused .param k1 = 15000."""
    path = seats["typed"]
    net = parse_file(path)
    assert net.param("k1") == 15000.0
    m = batched(path, drive, {"c11": [net.param("c11")]})
    plot = ngspice_ac(path, ngspice, " i(Lk1)")
    force_rms = integrate(plot, drive, plot["i(lk1)"], 0)
    assert rel(m["sws"][0], force_rms * 50e-6) <= QUAD_RTOL
    assert rel(force_rms / net.param("k1"), m["sws"][0]) > 0.3      # 20000/15000 − 1
    # the typed value wins: ≡ the unedited seat with k1 = 20 kN/m; varying k1 does nothing
    ref = netlist_metrics(parse_file(seats["unedited"], params={"k1": 2e4}), drive)
    assert rel(m["sws"][0], ref["sws"]) <= 1e-9
    k = batched(path, drive, {"k1": [5e3, 15e3, 25e3]})
    assert np.ptp(k["sws"]) <= 1e-12 * k["sws"][0]


# --------------------------------------------------------------------------- stale probes
def pelvis_probe_loc(path: Path) -> str:
    """``path:line:col`` of the ``pelvis=`` argument of the ``*@ probe`` line."""
    lines = path.read_text().splitlines()
    row = next(i for i, ln in enumerate(lines) if ln.startswith("*@ probe"))
    return f"{path}:{row + 1}:{lines[row].index('pelvis=') + 1}"


def test_rename_without_updating_probes_is_a_located_role_error(seats):
    path = seats["stale"]
    with pytest.raises(RoleError) as exc:
        roles_of(parse_file(path))
    msg = str(exc.value)
    assert f"{pelvis_probe_loc(path)}: error: probe 'pelvis=v(xh.pelvis)'" in msg
    assert "node 'xh.pelvis' is not in the netlist" in msg
    assert "head=v(xh.head)" in msg                # every stale probe is reported at once


# --------------------------------------------------------------------------- isd.optimize
def spec_text(seat: Path, extra_variables: str = "") -> str:
    d = seat.parent
    return f"""netlist = {json.dumps(str(seat))}
reference = {json.dumps(str(d / "seat_passive.net"))}
[input]
vehicle = {json.dumps(str(d / "quarter_car.net"))}
[variables]
c11 = {{ low = 10, high = 2e4 }}
b0 = {{ low = 0, high = 200, scale = "linear" }}
{extra_variables}
[objective]
terms = {{ "rms.seat" = 1.0 }}
[[constraints]]
metric = "sws"
max = 1.0
[optimizer]
particles = 10
iterations = 10
seed = 1
"""


@pytest.fixture(scope="module")
def cli_runs(seats):
    """python -m isd.optimize on every edited copy (and the stale rename), run together."""
    procs = {}
    for edit in EDITS + ("stale",):
        seat = seats[edit]
        spec = seat.parent.parent / "spec.toml"
        extra = "ccush = { low = 10, high = 2e4 }" if edit == "cushion" else ""
        spec.write_text(spec_text(seat, extra))
        procs[edit] = subprocess.Popen(
            [sys.executable, "-m", "isd.optimize", str(spec), "-o", str(spec.parent / "out")],
            cwd=spec.parent, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    out = {}
    for edit, p in procs.items():
        stdout, stderr = p.communicate(timeout=120)
        out[edit] = (p.returncode, stdout, stderr, seats[edit].parent.parent / "out")
    return out


EXPECT_IN_NET = {"cushion": ["Rcush base seat {1/ccush}", ".param ccush="],
                 "head": ["Lk5 pelvis head", "Rc5 pelvis head"],
                 "typed": ["Lk1 base seat 50u", ".param k1=15000"],
                 "renamed": ["Xocc seat seat_human", "pelvis=v(xocc.pelvis)"]}


@pytest.mark.slow
@pytest.mark.parametrize("edit", EDITS)
def test_optimize_cli_on_the_edited_netlist(cli_runs, seats, drive, edit):
    """Exit 0; optimum.json is the edited model's: its metrics ≡ the one-design path on the
    written optimum.net (≤ 1e-9), and the same design on the unedited netlist gives different
    metrics (except the rename, which gives the same); the printed table shows them."""
    rc, out, err, folder = cli_runs[edit]
    assert rc == 0, err
    assert "Traceback" not in out + err
    data = json.loads((folder / "optimum.json").read_text())
    assert data["netlist"] == str(seats[edit]) and data["feasible"] is True
    if edit == "cushion":
        assert set(data["variables"]) == {"c11", "b0", "ccush"}
    text = (folder / "optimum.net").read_text()
    for s in EXPECT_IN_NET[edit]:
        assert s in text, s
    if edit == "renamed":
        assert "xh." not in text.lower()
    written = netlist_metrics(parse_file(folder / "optimum.net"), drive)
    for k, v in written.items():
        assert rel(data["metrics"][k], v) <= 1e-9, k
    shared = {k: v for k, v in data["variables"].items() if k != "ccush"}
    unedited = netlist_metrics(parse_file(seats["unedited"], params=shared), drive)
    worst = max(rel(data["metrics"][k], v) for k, v in unedited.items())
    if edit == "renamed":
        assert worst <= 1e-9
    else:
        assert worst > 1e-3
    for k in ("rms.seat", "sws"):                  # the printed report carries the same numbers
        row = next(ln for ln in out.splitlines() if ln.split()[:1] == [k])
        assert float(row.split()[1]) == pytest.approx(data["metrics"][k], rel=1e-5)


@pytest.mark.slow
def test_optimize_cli_stale_probes_exit_2_located(cli_runs, seats):
    rc, out, err, folder = cli_runs["stale"]
    assert rc == 2 and err.startswith("error: ")
    assert f"{pelvis_probe_loc(seats['stale'])}: probe 'pelvis=v(xh.pelvis)': node " \
           "'xh.pelvis' is not in the netlist" in err
    assert "Traceback" not in out + err
    assert not folder.exists()


# --------------------------------------------------------------------------- isd.study
@pytest.mark.slow
def test_study_on_an_edited_copy(seats, monkeypatch):
    """isd.study has no setting for its netlists (StudyConfig has no path keys; the seats are
    the bundled names of isd.seat.models.SEATS), so the edited cushion seat is substituted there.
    Its numbers then flow into the study's metrics, the optimum and the summary."""
    from isd.seat import models
    from isd.study.config import StudyConfig
    from isd.study.pipeline import run

    edited = seats["cushion"]
    monkeypatch.setitem(models.SEATS, "paper_isd", str(edited))
    cfg = StudyConfig(particles=4, iterations=2, alphas=(1.0,), sim_duration=40.0, sim_dt=0.01,
                      nonlinear_duration=0)
    r = run(cfg, progress=False)
    base = models.base_filter(r.road)
    expect = seat_response(parse_file(edited), base)
    bundled = seat_response(parse_file(NETLISTS / SEAT), base)
    got = r.metrics["paper_isd"]
    assert rel(got["sws"], expect.sws) <= 1e-12
    assert rel(got["rms"]["seat"], expect.rms["seat"]) <= 1e-12
    assert rel(got["sws"], bundled.sws) > 0.01
    opt = netlist_metrics(parse_file(edited, params=r.optimized.design), base)
    assert rel(r.metrics["optimized"]["sws"], opt["sws"]) <= 1e-9
    assert rel(r.optimized.metrics["rms.seat"], opt["rms.seat"]) <= 1e-9
    s = report.summary(r)
    assert s["paper_isd"]["sws"] == got["sws"]
