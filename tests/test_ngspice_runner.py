"""The ngspice runner: rawfile parsing (synthetic files) and small netlists vs closed forms."""
import math
import struct

import numpy as np
import pytest
from rounding import EPS, NGSPICE_PRINT, lu_solve_bound

from analog.ngspice import (
    NgspiceError,
    NgspiceNotFound,
    NgspiceResult,
    Plot,
    find_ngspice,
    read_raw,
    run,
)

K_BOLTZMANN = 1.380649e-23  # J/K (exact, SI 2019)
T_NGSPICE = 300.15          # K: ngspice's default TEMP = 27 degC (it prints "TEMP = 27.000000")


# --------------------------------------------------------------------------- rawfile reader
def _header(plotname, flags, names, npts, data_word):
    lines = ["Title: synthetic", "Date: today", f"Plotname: {plotname}", f"Flags: {flags}",
             f"No. Variables: {len(names)}", f"No. Points: {npts}", "Variables:"]
    lines += [f"\t{i}\t{n}\t{'frequency' if i == 0 else 'voltage'}" for i, n in enumerate(names)]
    return ("\n".join(lines) + f"\n{data_word}:\n").encode()


FREQ = [1.0, 10.0, 100.0]
VOUT = [1 - 0.5j, 0.25 + 2j, -3e-7 + 1e-9j]
TIME = [0.0, 1e-3]
VT = [0.5, -1.25]


def _binary_raw():
    ac = _header("AC Analysis", "complex", ["frequency", "v(out)"], 3, "Binary")
    for f, v in zip(FREQ, VOUT):
        ac += struct.pack("<4d", f, 7e-300, v.real, v.imag)  # junk imaginary part on the scale
    tr = _header("Transient Analysis", "real", ["time", "V(Out)"], 2, "Binary")
    for t, v in zip(TIME, VT):
        tr += struct.pack("<2d", t, v)
    return ac + tr


def _ascii_raw():
    ac = _header("AC Analysis", "complex", ["frequency", "v(out)"], 3, "Values")
    for i, (f, v) in enumerate(zip(FREQ, VOUT)):
        ac += f"{i}\t\t{f!r},0.0\n\t{v.real!r},{v.imag!r}\n".encode()
    tr = _header("Transient Analysis", "real", ["time", "V(Out)"], 2, "Values")
    for i, (t, v) in enumerate(zip(TIME, VT)):
        tr += f" {i}\t\t{t!r}\n\t{v!r}\n".encode()
    return ac + b"\n" + tr


@pytest.mark.parametrize("raw", [_binary_raw(), _ascii_raw()], ids=["binary", "ascii"])
def test_read_raw_synthetic(raw):
    plots = read_raw(raw)
    assert [(p.kind, p.name) for p in plots] == [("ac", "AC Analysis"),
                                                   ("tran", "Transient Analysis")]
    ac, tr = plots
    assert ac["frequency"].dtype == float and np.array_equal(ac["frequency"], FREQ)
    assert np.array_equal(ac["v(out)"], VOUT)
    assert list(tr.vectors) == ["time", "v(out)"]  # names lower-cased
    assert np.array_equal(tr["time"], TIME) and np.array_equal(tr["V(OUT)"], VT)


def test_read_raw_truncated():
    raw = _binary_raw()
    with pytest.raises(NgspiceError, match="truncated"):
        read_raw(raw[:-8])


def test_plot_lookup_and_missing_kind():
    p = Plot("AC Analysis", "ac", {"frequency": FREQ, "i(v1)": VOUT})
    assert p["V1#branch"] is p["i(v1)"] and "v1#branch" in p and "v(x)" not in p
    with pytest.raises(KeyError, match=r"available: frequency, i\(v1\)"):
        p["v(x)"]
    res = NgspiceResult([p])
    assert res.ac is p
    with pytest.raises(KeyError, match=r"no 'tran' plot \(available: ac \(AC Analysis\)\)"):
        res.tran


def test_not_found(monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))
    assert find_ngspice() is None
    with pytest.raises(NgspiceNotFound, match="not found"):
        run("t\nR1 a 0 1\n.op\n")
    assert issubclass(NgspiceNotFound, NgspiceError) and issubclass(NgspiceError, RuntimeError)


# --------------------------------------------------------------------------- ngspice runs
RC_AC = """rc divider
V1 in 0 dc 0 ac 1
R1 in out 1k
C1 out 0 1u
.ac dec 10 1 100k
.end
"""


@pytest.mark.ngspice
@pytest.mark.parametrize("ascii", [False, True], ids=["binary", "ascii"])
def test_ac_rc_closed_form(ngspice, ascii):
    res = run(RC_AC, ascii=ascii, executable=ngspice)
    assert ("ASCII raw file" if ascii else "binary raw file") in res.stdout
    ac = res.ac
    f = ac["frequency"]
    # ngspice steps a decade sweep by repeated multiplication: k roundings at the k-th point
    np.testing.assert_allclose(f, np.logspace(0, 5, 51), rtol=2 * len(f) * EPS, atol=0)
    s = 2j * np.pi * f
    h = 1 / (1 + s * 1e3 * 1e-6)
    assert np.max(np.abs(ac["v(out)"] - h) / np.abs(h)) <= 1e-6
    # branch current of V1 flows + -> - through the source: minus the delivered current
    i_delivered = 1 / (1e3 + 1 / (s * 1e-6))
    assert np.max(np.abs(ac["v1#branch"] + i_delivered) / np.abs(i_delivered)) <= 1e-6
    assert res.analysis_time is not None and res.analysis_time >= 0


@pytest.mark.ngspice
def test_binary_and_ascii_agree(ngspice, monkeypatch):
    monkeypatch.setenv("SPICE_ASCIIRAWFILE", "1")  # a user setting must not change the default
    b = run(RC_AC, executable=ngspice)
    assert "binary raw file" in b.stdout
    a = run(RC_AC, ascii=True, executable=ngspice)
    for name, vec in b.ac.vectors.items():  # ASCII keeps 16 significant digits
        assert np.allclose(a.ac[name], vec, rtol=NGSPICE_PRINT + EPS, atol=0), name


@pytest.mark.ngspice
def test_tran_rc_step(ngspice):
    tau, h = 1e-3, 10e-6
    res = run("rc step\nV1 in 0 dc 1\nR1 in out 1k\nC1 out 0 1u ic=0\n"
              ".tran 10u 5m 0 10u uic\n.end\n", executable=ngspice)
    t, v = res.tran["time"], res.tran["v(out)"]
    # uic: no t = 0 row; ngspice stops within 100 ulps of tstop (AlmostEqualUlps, dctran.c)
    assert 0 < t[0] <= h and t[-1] == pytest.approx(5e-3, rel=100 * EPS)
    assert np.diff(t).max() <= h * (1 + 1e-9)
    # ngspice integrates with the trapezoidal rule; its global error on this step
    # response is t*h^2/(12*tau^3)*exp(-t/tau) <= h^2/(12*e*tau^2) for steps <= h.
    bound = h ** 2 / (12 * math.e * tau ** 2)
    assert np.max(np.abs(v - (1 - np.exp(-t / tau)))) <= bound


def _dc_rounding(text: str) -> dict[str, float]:
    """Skeel's bound of an LU solve of the DC equations of ``text`` (our MNA: the same
    equations ngspice solves, in another order), per ``v(node)`` / ``i(branch)``."""
    from analog.mna import assemble
    from analog.op import op
    from circuits import parse_string

    system = assemble(parse_string(text))
    bound = lu_solve_bound(system.dense()[0], op(system).x)
    names = [f"v({n})" for n in system.nodes] + [f"i({b.lower()})" for b in system.branches]
    return dict(zip(names, bound))


@pytest.mark.ngspice
def test_op_divider(ngspice):
    text = "divider\nV1 in 0 10\nR1 in mid 1k\nR2 mid 0 3k\n.op\n.end\n"
    res = run(text, executable=ngspice)
    op, tol = res.op, _dc_rounding(text)
    assert op["v(mid)"][0] == pytest.approx(7.5, rel=0, abs=tol["v(mid)"])
    assert op["v(in)"][0] == pytest.approx(10.0, rel=0, abs=tol["v(in)"])
    assert op["i(v1)"][0] == pytest.approx(-2.5e-3, rel=0, abs=tol["i(v1)"])


@pytest.mark.ngspice
@pytest.mark.parametrize("temp_c", [None, 127.0])
def test_noise_of_one_resistor(ngspice, temp_c):
    r, f1, f2 = 1e3, 10.0, 1e4
    opts = f".options temp={temp_c:g}\n" if temp_c is not None else ""
    res = run(f"noise\nV1 in 0 dc 0 ac 1\nR1 in out {r:g}\n{opts}"
              f".noise v(out) V1 dec 5 {f1:g} {f2:g}\n.end\n", executable=ngspice)
    kelvin = T_NGSPICE if temp_c is None else temp_c + 273.15
    assert f"TEMP = {kelvin - 273.15:f}" in res.stdout
    psd = 4 * K_BOLTZMANN * kelvin * r  # V^2/Hz
    # ngspice stores noise spectra as densities: sqrt(PSD) [V/sqrt(Hz)]
    onoise = res.noise["onoise_spectrum"]
    assert len(onoise) == 16
    assert np.max(np.abs(onoise ** 2 / psd - 1)) <= 1e-5
    # unit gain: inoise = onoise/|gain|, |gain| = 1 to the rounding of a two-node solve
    np.testing.assert_allclose(res.noise["inoise_spectrum"], onoise, rtol=4 * EPS, atol=0)
    total = res.noise_total["v(onoise_total)"][0]  # [V] over f1..f2
    assert total ** 2 == pytest.approx(psd * (f2 - f1), rel=1e-5)


@pytest.mark.ngspice
def test_error_message_quotes_ngspice(ngspice):
    with pytest.raises(NgspiceError, match=r"exit status 1.*unknown subckt: x1 a b nosuch"):
        run("broken\nR1 a b 1k\nX1 a b nosuch\n.op\n.end\n", executable=ngspice)


@pytest.mark.ngspice
def test_singular_matrix_is_an_error_despite_exit_status_0(ngspice):
    # node a has no DC path (only C1): ngspice rescues the op point by gmin stepping
    with pytest.raises(NgspiceError, match="status 0; first error: .*singular matrix"):
        run("floating\nI1 0 a 1m\nC1 a b 1u\nR1 b 0 1k\n.op\n.end\n", executable=ngspice)


@pytest.mark.ngspice
def test_path_runs_in_its_directory(ngspice, tmp_path, monkeypatch):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "half.lib").write_text(
        ".subckt half a b\nR1 a m 1k\nR2 m b 1k\n.ends half\n")
    main = tmp_path / "main.cir"
    main.write_text("include test\n.include lib/half.lib\nV1 in 0 2\nX1 in 0 half\n.op\n.end\n")
    monkeypatch.chdir("/")
    tol = _dc_rounding("flat\nV1 in 0 2\nR1 in m 1k\nR2 m 0 1k\n")  # X1 flattened
    for arg in (main, str(main)):
        op = run(arg, executable=ngspice).op
        assert op["v(x1.m)"][0] == pytest.approx(1.0, rel=0, abs=tol["v(m)"])
        assert op["i(v1)"][0] == pytest.approx(-1e-3, rel=0, abs=tol["i(v1)"])
    with pytest.raises(FileNotFoundError):
        run(str(tmp_path / "missing.cir"), executable=ngspice)


@pytest.mark.parametrize("as_path", [str, lambda p: p], ids=["str", "PathLike"])
def test_read_raw_takes_a_path(tmp_path, as_path):
    path = tmp_path / "synthetic.raw"
    path.write_bytes(_binary_raw())
    from_path, from_bytes = read_raw(as_path(path)), read_raw(_binary_raw())
    assert [p.kind for p in from_path] == [p.kind for p in from_bytes] == ["ac", "tran"]
    for a, b in zip(from_path, from_bytes):
        assert a.vectors.keys() == b.vectors.keys()
        assert all(np.array_equal(a[k], b[k]) for k in a.vectors)
    assert np.array_equal(read_raw(bytearray(_binary_raw()))[0]["v(out)"], VOUT)


def test_read_raw_path_errors_name_the_file(tmp_path):
    path = tmp_path / "cut.raw"
    path.write_bytes(_binary_raw()[:-8])
    with pytest.raises(NgspiceError, match=r"cut\.raw: .*truncated"):
        read_raw(path)
    with pytest.raises(FileNotFoundError):
        read_raw(tmp_path / "missing.raw")
    with pytest.raises(TypeError, match="bytes or its path"):
        read_raw(3)
