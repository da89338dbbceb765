"""``python -m analog FILE --out DIR``: CSV files, their precision, and the exit codes."""
from __future__ import annotations

import csv
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rounding import EPS

from analog.ac import ac
from analog.noise import noise
from analog.op import op
from analog.transient import tran
from circuits import parse_file

ROOT = Path(__file__).resolve().parent.parent

GOOD = """cli check: RLC low-pass with a PULSE
V1 in 0 dc 1 ac 1 pulse(0 1 0 1u 1u 20u 50u)
R1 in out 1k
L1 out x 1m
C1 x 0 10n
.op
.ac dec 5 100 1meg
* tstart is not a multiple of tstep, and tmax subdivides the step
.tran 1u 60u 10.5u 0.25u
.noise v(x) V1 dec 5 100 1meg
.print ac v(x) i(L1) v(in,out)
.print tran v(x) v(in,out) i(L1)
.end
"""


def run_cli(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "analog", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)


def read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def significant_digits(text: str) -> int:
    mantissa = re.split(r"[eE]", text.lstrip("+-"))[0].replace(".", "")
    return len(mantissa.lstrip("0").rstrip("0")) or 1


def assert_precise(rows: list[list[str]]) -> np.ndarray:
    """Every field carries ≥ 12 significant digits (fewer only if its shortest repr has fewer)."""
    for row in rows:
        for text in row:
            shortest = significant_digits(repr(float(text)))
            assert significant_digits(text) >= min(12, shortest), text
    return np.array(rows, dtype=float)


# The CLI child runs the same code on the same netlist with the same BLAS, and its CSV
# holds 17 significant digits (a lossless round trip of a double): the comparisons of its
# files with an in-process run are of identical operations, and their tolerances
# (1e-15, 1e-12) are margins, not error estimates.
@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cli")
    path = tmp / "rlc.cir"
    path.write_text(GOOD)
    proc = run_cli(str(path), "--out", str(tmp / "out"))
    assert proc.returncode == 0, proc.stderr
    return parse_file(path), tmp / "out"


def test_files_written(outputs):
    _, out = outputs
    assert sorted(p.name for p in out.iterdir()) == ["rlc.ac.csv", "rlc.noise.csv", "rlc.op.csv",
                                                      "rlc.tran.csv"]


def test_ac_csv(outputs):
    net, out = outputs
    header, rows = read_csv(out / "rlc.ac.csv")
    assert header == ["freq", "v(x).re", "v(x).im", "i(l1).re", "i(l1).im",
                      "v(in,out).re", "v(in,out).im"]
    data = assert_precise(rows)
    ref = ac(net)
    np.testing.assert_allclose(data[:, 0], ref.freqs, rtol=1e-15)
    for k, probe in enumerate(("v(x)", "i(l1)", "v(in,out)")):
        z = data[:, 1 + 2 * k] + 1j * data[:, 2 + 2 * k]
        assert np.abs(z - ref[probe]).max() <= 1e-12 * np.abs(ref[probe]).max(), probe


def test_tran_csv(outputs):
    net, out = outputs
    header, rows = read_csv(out / "rlc.tran.csv")
    assert header == ["time", "v(x)", "v(in,out)", "i(l1)"]
    data = assert_precise(rows)
    tstep, tstop, tstart = 1e-6, 60e-6, 10.5e-6
    k = np.arange(len(data) - 1)
    # rows at tstart + k·tstep, then tstop (not a multiple of tstep past tstart); a row on
    # the internal grid holds j·(tstep/sub) instead: four roundings (≤ 2·eps) apart
    np.testing.assert_allclose(data[:-1, 0], tstart + k * tstep, rtol=0, atol=4 * EPS * tstop)
    assert data[-1, 0] == pytest.approx(tstop, rel=4 * EPS)
    assert data[-2, 0] == pytest.approx(tstart + 49 * tstep, rel=4 * EPS)
    ref = tran(net)
    np.testing.assert_allclose(data[:, 0], ref.time, rtol=1e-15)
    for k, probe in enumerate(("v(x)", "v(in,out)", "i(l1)")):
        y = ref[probe]
        assert np.abs(data[:, 1 + k] - y).max() <= 1e-12 * np.abs(y).max(), probe


def test_tran_rows_are_exact_at_off_grid_times(outputs):
    """Rows off the internal 0.25 µs grid are exact samples, not interpolations: they equal a
    run whose tstart is 0 and whose step is 0.5 µs (which has them on its grid)."""
    net, out = outputs
    _, rows = read_csv(out / "rlc.tran.csv")
    data = np.array(rows, dtype=float)
    spec = next(a for a in net.analyses if a.kind == "tran")
    from dataclasses import replace
    fine = tran(net, replace(spec, tstart=0.0, tstep=0.5e-6, tmax=0.25e-6))
    idx = np.rint(data[:, 0] / 0.5e-6).astype(int)
    # j·h on one grid, tstart + k·tstep (or j'·h') on the other: four roundings apart
    np.testing.assert_allclose(fine.time[idx], data[:, 0], rtol=4 * EPS)
    for k, probe in enumerate(("v(x)", "v(in,out)", "i(l1)")):
        y = fine[probe][idx]
        assert np.abs(data[:, 1 + k] - y).max() <= 1e-9 * np.abs(y).max(), probe


def test_noise_csv(outputs):
    net, out = outputs
    header, rows = read_csv(out / "rlc.noise.csv")
    assert header == ["freq", "onoise", "inoise"]
    data = assert_precise(rows)
    ref = noise(net)
    np.testing.assert_allclose(data[:, 0], ref.freqs, rtol=1e-15)
    np.testing.assert_allclose(data[:, 1], ref.onoise, rtol=1e-12)
    np.testing.assert_allclose(data[:, 2], ref.inoise, rtol=1e-12)


def test_op_csv(outputs):
    net, out = outputs
    header, rows = read_csv(out / "rlc.op.csv")
    assert header == ["name", "value"]
    ref = op(net)
    values = {name: float(v) for name, v in rows}
    assert values.keys() == {"v(in)", "v(out)", "v(x)", "i(v1)", "i(l1)"}
    for name, v in values.items():
        assert v == pytest.approx(ref[name], rel=1e-12, abs=1e-300), name
    assert values["v(x)"] == pytest.approx(1.0, rel=1e-12)  # DC: L shorted, C open


def test_bad_netlist_exit_2(tmp_path):
    path = tmp_path / "bad.cir"
    path.write_text("bad\nR1 a 0 1k\nR2 a b 1q2\nC1 b\n.op\n")
    proc = run_cli(str(path), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert f"{path}:3:8:" in proc.stderr and "1q2" in proc.stderr
    assert f"{path}:4:" in proc.stderr  # every error of the file, not just the first
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_missing_file_exit_2(tmp_path):
    proc = run_cli(str(tmp_path / "nosuch.cir"))
    assert proc.returncode == 2
    assert "nosuch.cir" in proc.stderr and "Traceback" not in proc.stderr


def test_singular_circuit_exit_3(tmp_path):
    # a force pushes nodes a, b that reach the rest only through capacitors: no DC solution
    path = tmp_path / "floating.cir"
    path.write_text("floating\nV1 in 0 1\nC1 in a 1u\nR1 a b 1k\nC2 b 0 1u\nI1 0 a dc 1m\n.op\n")
    proc = run_cli(str(path))
    assert proc.returncode == 3
    assert "Traceback" not in proc.stderr
    msg = proc.stderr.lower()
    assert "singular" in msg and "dc path" in msg and "no dc operating point" in msg
    assert "'a'" in msg and "'b'" in msg and "c1" in msg and "i1" in msg


def test_a_capacitor_island_runs_in_the_relaxed_state(tmp_path):
    """Without the force the island {a, b} keeps zero charge: v(a) = v(b) = V·C1/(C1 + C2)
    = 0.5 V, with a warning that names the capacitors and the rule."""
    path = tmp_path / "island.cir"
    path.write_text("island\nV1 in 0 1\nC1 in a 1u\nR1 a b 1k\nC2 b 0 1u\n.op\n")
    proc = run_cli(str(path))
    assert proc.returncode == 0, proc.stderr
    assert "warning: nodes 'a', 'b' have no DC path to ground" in proc.stderr
    values = dict(line.split() for line in proc.stdout.splitlines()[1:])
    assert float(values["v(a)"]) == pytest.approx(0.5, rel=1e-12)
    assert float(values["v(b)"]) == pytest.approx(0.5, rel=1e-12)


def test_ac_summary_prints_each_probe_in_its_unit(tmp_path):
    """RC low-pass at f = fc/100: |H| = 1/√(1 + 1e-4) ≈ −4.34e-4 dB and a phase of
    −atan(0.01) rad (ngspice's vp unit); a plain probe is shown by its magnitude."""
    import math

    path = tmp_path / "rc.cir"
    path.write_text("rc\nV1 in 0 ac 1\nR1 in out 1k\nC1 out 0 {1/(2*3.141592653589793*1k*1k)}\n"
                    ".ac lin 2 10 20\n.print ac vdb(out) vp(out) v(out)\n.end\n")
    proc = run_cli(str(path))
    assert proc.returncode == 0, proc.stderr
    lines = {ln.split()[0]: ln for ln in proc.stdout.splitlines()[1:]}
    first = {k: float(re.search(r"first ([-+.\de]+)", v).group(1)) for k, v in lines.items()}
    assert "dB" in lines["vdb(out)"] and "rad" in lines["vp(out)"]
    assert first["vdb(out)"] == pytest.approx(-10 * math.log10(1 + 1e-4), rel=1e-5)
    assert first["vp(out)"] == pytest.approx(-math.atan(0.01), rel=1e-5)
    assert first["|v(out)|"] == pytest.approx(1 / math.sqrt(1 + 1e-4), rel=1e-5)


@pytest.mark.slow
def test_outputs_are_replaced_only_with_force_and_appear_all_or_nothing(tmp_path):
    deck = tmp_path / "d.cir"
    deck.write_text(GOOD)
    out = tmp_path / "o"
    first = run_cli(str(deck), "-o", str(out))
    assert first.returncode == 0, first.stderr
    files = sorted(p.name for p in out.iterdir())
    assert files == ["d.ac.csv", "d.noise.csv", "d.op.csv", "d.tran.csv"]
    again = run_cli(str(deck), "--out", str(out))
    assert again.returncode == 2 and again.stderr.startswith("error:") and "--force" in again.stderr
    assert run_cli(str(deck), "-o", str(out), "--force").returncode == 0
    # a deck whose second analysis fails writes nothing, not the first analysis's CSV
    bad = tmp_path / "bad.cir"
    bad.write_text("t\nV1 a 0 dc 1 ac 1\nR1 a 0 1k\nE1 b 0 b 0 1\nR2 b 0 1k\n.op\n"
                   ".ac lin 2 1 10\n.end\n")
    failed = run_cli(str(bad), "-o", str(tmp_path / "b"))
    assert failed.returncode == 3
    assert not (tmp_path / "b").exists()  # not even an empty folder


@pytest.mark.slow
def test_every_command_has_version_and_out(tmp_path):
    for module in ("circuits", "circuits.analogy", "analog", "isd.study", "isd.synth",
                   "isd.transmissibility", "isd.optimize", "isd.search"):
        proc = subprocess.run([sys.executable, "-m", module, "--version"], capture_output=True,
                              text=True, timeout=120, cwd=ROOT)
        assert proc.returncode == 0 and proc.stdout.startswith(f"python -m {module} "), module
    for module in ("circuits.analogy", "analog", "isd.study", "isd.synth",
                   "isd.transmissibility"):
        proc = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True,
                              text=True, timeout=120, cwd=ROOT)
        assert "-o" in proc.stdout and "--out" in proc.stdout, module
