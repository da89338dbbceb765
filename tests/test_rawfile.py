"""``python -m analog --format raw``: ngspice's binary rawfile, read back by our reader and by
ngspice's own ``load`` command; and the fast CSV path, byte for byte the csv module's."""
from __future__ import annotations

import csv
import io
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from analog.ac import ac
from analog.ngspice import read_raw, run
from analog.noise import noise
from analog.op import op
from analog.results import write_csv_atomic
from analog.transient import tran
from circuits import Probe, parse_string

ROOT = Path(__file__).resolve().parent.parent

DECK = """raw check: RLC low-pass, sine and pulse sources
V1 in 0 dc 1 ac 1 sin(0 1 20k 5u 1000 30)
I1 0 x dc 1m pulse(0 1m 10u 1u 1u 20u 50u)
R1 in out 1k
L1 out x 1m
C1 x 0 10n
.op
.ac dec 5 100 1meg
.tran 1u 60u
.noise v(x) V1 dec 5 100 1meg
.print tran v(x)
.end
"""


def run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "analog", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)


@pytest.fixture(scope="module")
def raw(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("raw")
    (tmp / "deck.cir").write_text(DECK)
    proc = run_cli("deck.cir", "--out", "out", "--format", "raw", cwd=tmp)
    assert proc.returncode == 0, proc.stderr
    assert sorted(os.listdir(tmp / "out")) == ["deck.raw"]
    return tmp / "out" / "deck.raw"


def unknowns(system) -> list[Probe]:
    return [Probe("v", (n,)) for n in system.nodes] + [Probe("i", (b,)) for b in system.branches]


@pytest.mark.slow
def test_every_analysis_reads_back_bit_for_bit(raw):
    net = parse_string(DECK)
    plots = read_raw(raw.read_bytes())
    assert [p.kind for p in plots] == ["op", "ac", "tran", "noise"]
    op_plot, ac_plot, tran_plot, noise_plot = plots
    res = op(net)
    for p in unknowns(res.system):
        assert op_plot[p.text.lower()][0] == res[p]
    a = ac(net)
    np.testing.assert_array_equal(ac_plot["frequency"], a.freqs)
    for p in unknowns(a.system):
        np.testing.assert_array_equal(ac_plot[p.text.lower()], a[p])
    t = tran(net, probes=unknowns(a.system))
    np.testing.assert_array_equal(tran_plot["time"], t.time)
    for p in unknowns(a.system):
        np.testing.assert_array_equal(tran_plot[p.text.lower()], t[p])
    n = noise(net)
    np.testing.assert_array_equal(noise_plot["onoise_spectrum"], n.onoise)
    np.testing.assert_array_equal(noise_plot["inoise_spectrum"], n.inoise)


@pytest.mark.ngspice
def test_ngspice_loads_the_file(raw, ngspice, tmp_path):
    """ngspice's ``load`` reads every plot; written back as ASCII (16 digits) it holds our
    numbers to the last printed digit."""
    out = tmp_path / "back.raw"
    script = f"""load raw file back in ngspice
R1 1 0 1
.control
load {raw}
setplot tran1
set filetype=ascii
write {out} v(x) i(l1)
setplot ac1
print v(out)[3]
setplot noise1
print onoise_spectrum[2]
.endc
.end
"""
    proc = subprocess.run([ngspice, "-b"], input=script, capture_output=True, text=True,
                          timeout=60, cwd=tmp_path)
    # (ngspice -b exits 1 here only because the script deck runs no simulation of its own)
    assert "error" not in (proc.stdout + proc.stderr).lower(), proc.stdout + proc.stderr
    assert out.exists(), proc.stdout + proc.stderr
    back = read_raw(out.read_bytes())[0]
    mine = read_raw(raw.read_bytes())[2]
    for name in ("time", "v(x)", "i(l1)"):
        np.testing.assert_allclose(back[name], mine[name], rtol=1e-15, atol=0)
    # the printed values (7 digits) of the complex AC plot and the noise plot
    ac_plot, noise_plot = read_raw(raw.read_bytes())[1], read_raw(raw.read_bytes())[3]
    printed = dict(line.split(" = ") for line in proc.stdout.splitlines() if " = " in line)
    re_im = [float(v) for v in printed["v(out)[3]"].replace(",", " ").split()]
    assert complex(*re_im) == pytest.approx(ac_plot["v(out)"][3], rel=1e-6)
    assert float(printed["onoise_spectrum[2]"]) == pytest.approx(noise_plot["onoise_spectrum"][2],
                                                                 rel=1e-6)


@pytest.mark.ngspice
def test_ngspice_writes_the_same_layout(raw, ngspice, tmp_path):
    """The header ngspice writes for this deck names the same plots and vectors as ours."""
    ref = run(DECK, executable=ngspice)
    ours = read_raw(raw.read_bytes())
    for kind in ("op", "ac", "tran", "noise"):
        mine = next(p for p in ours if p.kind == kind)
        theirs = ref.plot(kind)
        assert mine.name == theirs.name
        assert set(mine.vectors) == set(theirs.vectors), kind


@pytest.mark.slow
def test_fast_csv_path_is_the_csv_module_byte_for_byte(tmp_path):
    rng = np.random.default_rng(3)
    cols = [np.arange(70001) * 1e-3, rng.standard_normal(70001), rng.standard_normal(70001) * 1e-300]
    cols[1][[5, 6, 7]] = [np.inf, -np.inf, np.nan]
    cols[2][8] = -0.0
    cols.append(np.arange(70001))  # an integer column
    path = tmp_path / "x.csv"
    write_csv_atomic(path, ["time", "v(a)", "i(b)", "n"], cols)
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(["time", "v(a)", "i(b)", "n"])
    for row in zip(*cols):
        w.writerow([f"{float(v):.17g}" for v in row])
    assert path.read_bytes() == buf.getvalue().encode()


NEW_ANALYSES = """pz, sens and sp through the command line
V1 in 0 dc 1 ac 1 portnum 1 z0 50
V2 out 0 dc 0 ac 0 portnum 2 z0 75
R1 in m 100
C1 m 0 1n
L1 m out 1u
.pz in 0 m 0 vol pz
.sens v(m)
.sp dec 5 1meg 100meg
.end
"""


@pytest.mark.slow
def test_pz_sens_and_sp_reach_csv_and_rawfile(tmp_path):
    from analog.pz import pz
    from analog.sens import sens
    from analog.sp import sp

    (tmp_path / "deck.cir").write_text(NEW_ANALYSES)
    for fmt in ("csv", "raw"):
        proc = run_cli("deck.cir", "--out", fmt, "--format", fmt, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
    net = parse_string(NEW_ANALYSES)
    p, s, q = pz(net), sens(net), sp(net)
    def table(name: str) -> list[list[str]]:
        with open(tmp_path / "csv" / name, newline="") as fh:
            return list(csv.reader(fh))

    rows = table("deck.pz.csv")[1:]
    got = np.array([complex(float(r[1]), float(r[2])) for r in rows])
    np.testing.assert_array_equal(got, np.concatenate([p.poles, p.zeros]))
    rows = dict(table("deck.sens.csv")[1:])
    assert {k: float(v) for k, v in rows.items()} == dict(zip(s.names, s.values.tolist()))
    plots = {pl.kind: pl for pl in read_raw((tmp_path / "raw" / "deck.raw").read_bytes())}
    assert set(plots) == {"pz", "sens", "sp"}
    np.testing.assert_array_equal(plots["sp"]["v(s_2_1)"], q.vectors()["S_2_1"])
    assert plots["sens"]["v(r1)"][0] == s["r1"]
    header = table("deck.sp.csv")[0]
    assert header[:3] == ["freq", "S_1_1.re", "S_1_1.im"] and "Z_2_2.im" in header


def test_infinite_and_nan_parts_read_back_exactly():
    """ngspice writes inf/NaN where a quantity is undefined (e.g. a noise total): each part
    reads back as written, without a warning (re + 1j*im would make inf·0 = NaN)."""
    import warnings

    from analog.rawfile import Plot, read_raw
    values = np.array([complex(np.inf, 0.0), complex(0.0, -np.inf), complex(np.nan, 1.0)])
    from analog.rawfile import to_raw

    plot = Plot("AC Analysis", "ac", {"frequency": np.array([1.0, 2.0, 3.0]) + 0j,
                                      "v(x)": values})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        back = read_raw(to_raw("t", [plot]))[0].vectors["v(x)"]
    assert np.array_equal(back.real, values.real, equal_nan=True)
    assert np.array_equal(back.imag, values.imag, equal_nan=True)
