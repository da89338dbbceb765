"""Bundled netlists: each parses, runs unmodified in ngspice, and matches its closed form."""
from pathlib import Path

import numpy as np
import pytest

import circuits
from analog.ngspice import run
from rounding import EPS

NETLISTS = Path(__file__).resolve().parent.parent / "netlists"
FILES = sorted(NETLISTS.glob("*.net"))
KINDS = {"ac": "ac", "tran": "tran", "noise": "noise", "op": "op"}


def _ids(p: Path) -> str:
    return p.name


def test_files_found():
    assert len(FILES) >= 5


@pytest.mark.parametrize("path", FILES, ids=_ids)
def test_parses(path):
    net = circuits.parse_file(path)  # raises NetlistError on any error
    assert net.elements and net.analyses
    assert any(isinstance(a, circuits.AcSpec) for a in net.analyses)


@pytest.mark.ngspice
@pytest.mark.parametrize("path", FILES, ids=_ids)
def test_runs_in_ngspice(ngspice, path):
    net = circuits.parse_file(path)
    res = run(path, executable=ngspice)
    # every analysis card we parsed produced a plot of that kind, in the same order
    kinds = [p.kind for p in res.plots if p.kind != "noise_total"]
    assert kinds == [KINDS[a.kind] for a in net.analyses]
    for spec, plot in zip(net.analyses, (p for p in res.plots if p.kind != "noise_total")):
        if isinstance(spec, (circuits.AcSpec, circuits.NoiseSpec)):
            _check_sweep(plot["frequency"], spec)
        elif isinstance(spec, circuits.TranSpec):
            assert plot["time"][-1] == pytest.approx(spec.tstop, rel=1e-9)
    # every single-node or branch-current .print output is a vector ngspice names alike
    for pr in net.prints:
        plot = res.plot(pr.analysis)
        for probe in pr.outputs:
            if probe.quantity in ("v", "i") and len(probe.args) == 1:
                assert f"{probe.quantity}({probe.args[0]})" in plot, probe.text


def _check_sweep(f, spec):
    # both programs parse the same text for fstart: a few roundings apart
    assert f[0] == pytest.approx(spec.fstart, rel=8 * EPS)
    if spec.sweep == "lin":
        step = np.diff(f)
        assert len(f) == spec.points and np.allclose(step, step[0], rtol=1e-9)
    else:
        base = 10.0 if spec.sweep == "dec" else 2.0
        assert np.allclose(f[1:] / f[:-1], base ** (1 / spec.points), rtol=1e-9)
    assert abs(f[-1] - spec.fstop) <= max(np.diff(f)[-1], 1e-12 * spec.fstop)


# --------------------------------------------------------------------------- closed forms
def _rc(s):
    r, c = 1e3, 159.15e-9
    return {"v(out)": 1 / (1 + s * r * c)}


def _rlc(s):
    w0, q, l1 = 2 * np.pi * 1e3, 10.0, 0.1
    h = (w0 / q) * s / (s ** 2 + (w0 / q) * s + w0 ** 2)
    return {"v(out)": h, "i(l1)": h / (w0 * l1 / q)}  # i = v(out)/R, R = w0*L/Q


def _gyrator(s):
    w0, q, rg, cg = 2 * np.pi * 1e3, 10.0, 1e3, 100e-9
    lsim = rg ** 2 * cg
    c1 = 1 / (w0 ** 2 * lsim)
    rs = q * np.sqrt(lsim / c1)
    z = 1 / (1 / (s * lsim) + s * c1)
    h = z / (rs + z)
    # port 1 current i1 = v(top)/(s*lsim) flows into the gyrator; v(p2) = rg*i1
    return {"v(top)": h, "v(g)": rg * h / (s * lsim)}


def _transformer(s):
    n, rsrc, rload = 4.0, 50.0, 800.0
    assert rload / n ** 2 == rsrc  # the matched condition the file is about
    one = np.ones_like(s)
    return {"v(pri)": 0.5 * one, "v(load)": n * 0.5 * one, "i(v1)": -one / (2 * rsrc)}


def _msd(s):
    m, k, c = 80.0, 40e3, 700.0
    t = (c * s + k) / (m * s ** 2 + c * s + k)
    return {"v(mass)": t, "i(lk)": k * (1 - t) / s}  # spring force = k * relative displacement


CLOSED_FORMS = {
    "rc_lowpass.net": (_rc, {"r1": 1e3, "c1": 159.15e-9}),
    "rlc_bandpass.net": (_rlc, {"f0": 1e3, "q": 10, "l1": 0.1, "r1": 2 * np.pi * 10}),
    "gyrator_inductor.net": (_gyrator, {"rg": 1e3, "cg": 100e-9, "lsim": 0.1, "q": 10}),
    "transformer_match.net": (_transformer, {"rsrc": 50, "rload": 800, "n": 4}),
    "mass_spring_damper.net": (_msd, {"m": 80, "k": 40e3, "c": 700}),
}


@pytest.mark.parametrize("name", sorted(CLOSED_FORMS))
def test_design_values(name):
    net = circuits.parse_file(NETLISTS / name)
    assert not net.warnings, [str(w) for w in net.warnings]
    # the netlists' expressions are a few operations (lsim = rg²·cg, r1 = 2π·10), in
    # another order than the literals here
    for pname, value in CLOSED_FORMS[name][1].items():
        assert net.param(pname) == pytest.approx(value, rel=4 * EPS), pname


@pytest.mark.ngspice
@pytest.mark.parametrize("name", sorted(CLOSED_FORMS))
def test_ac_matches_closed_form(ngspice, name):
    ac = run(NETLISTS / name, executable=ngspice).ac
    f = ac["frequency"]
    expected = CLOSED_FORMS[name][0](2j * np.pi * f)
    for vec, h in expected.items():
        rel = np.abs(ac[vec] - h) / np.abs(h)
        assert rel.max() <= 1e-6, f"{vec}: max relative error {rel.max():.3g} " \
                                  f"at {f[rel.argmax()]:.4g} Hz"


def test_closed_forms_state_the_documented_physics():
    s = 2j * np.pi * np.array([1e3])
    # |H(f0)| = 1: at f0 the denominator's s² + ω0² cancels to rounding, ≤ eps·ω0², against
    # its ω0²/Q remainder: Q·eps relative (Q = 10), times the few operations of each form
    assert abs(_rlc(s)["v(out)"][0]) == pytest.approx(1, rel=8 * 10 * EPS)
    assert abs(_gyrator(s)["v(top)"][0]) == pytest.approx(1, rel=8 * 10 * EPS)
    assert 1 / (2 * np.pi * 1e3 * 159.15e-9) == pytest.approx(1e3, rel=1e-4)  # fc of the RC
    p_load = abs(_transformer(s)["v(load)"][0]) ** 2 / (2 * 800)
    assert p_load == pytest.approx(1 / (8 * 50), rel=8 * EPS)  # the available power, 2.5 mW
    fn = np.sqrt(40e3 / 80) / (2 * np.pi)
    peak = np.abs(_msd(2j * np.pi * np.array([fn]))["v(mass)"][0])
    assert peak > 1  # transmissibility amplifies at resonance


@pytest.mark.ngspice
def test_gyrator_dc_point_needs_no_shunt(ngspice):
    """With port 2 grounded the gyrator fixes v(top) = 0 and v(g) = rg*V1/rs at DC."""
    text = (NETLISTS / "gyrator_inductor.net").read_text()
    text = text.replace("V1 in 0 dc 0 ac 1", "V1 in 0 dc 1 ac 1").replace(".ac ", ".op\n.ac ")
    op = run(text, cwd=NETLISTS, executable=ngspice).op  # fails on any singular-matrix warning
    rs = 10 * 2 * np.pi * 1e3 * 0.1  # Q * w0 * lsim
    # v(top) is fixed by one equation, the port-2 KCL −gm·v(top) = 0 (cg open): a singleton
    # row, which any elimination (Markowitz's first) solves exactly, so no rounding at all
    # (its Skeel bound |G⁻¹||G||x| is 0)
    assert abs(op["v(top)"][0]) == 0.0
    assert op["v(g)"][0] == pytest.approx(1e3 / rs, rel=1e-9)
