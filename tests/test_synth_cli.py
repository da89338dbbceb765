"""``python -m isd.synth``: outputs, ngspice 39 on every emitted deck/library, bad input."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rounding import EPS, modal_rounding_bound, rational_rel_bound

from isd.synthesis.cli import main

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "netlists" / "study_T.json"


@pytest.fixture(scope="module")
def outdir(tmp_path_factory):
    out = tmp_path_factory.mktemp("synth") / "study"
    assert main([str(STUDY), "-o", str(out)]) == 0
    return out


def T_of(f, b0=0.0):
    spec = json.loads(STUDY.read_text())
    s = 2j * np.pi * np.asarray(f)
    return np.polyval(spec["numerator"], s) / np.polyval(spec["denominator"], s) + b0 * s


def T_bound(system, f, b0=0.0):
    """Rounding bound of our modal i(vseat) of ``system`` against ``T_of(f, b0)``: the
    modal sum's (with cond(V) for its eigen-decomposition) plus Horner's, ~2e-14 relative."""
    from analog.ac import ac
    from circuits import Probe

    assert ac(system, f, probes=["i(vseat)"]).method == "modal"
    spec = json.loads(STUDY.read_text())
    s = 2j * np.pi * np.asarray(f)
    T = np.polyval(spec["numerator"], s) / np.polyval(spec["denominator"], s)
    horner = rational_rel_bound(spec["numerator"], spec["denominator"], s) * np.abs(T)
    return (modal_rounding_bound(system, f, Probe("i", ("vseat",)), conditioning=True)
            + horner + 2 * EPS * (np.abs(T) + b0 * np.abs(s)))


@pytest.mark.slow
def test_outputs_and_json(outdir):
    from isd.synthesis.cli import OUTPUTS

    assert sorted(os.listdir(outdir)) == sorted(OUTPUTS)
    data = json.loads((outdir / "synthesis.json").read_text())
    assert data["form"] == "five-A1" and data["certificate"]["positive_real"]
    assert [e["name"] for e in data["elements"]] == ["c11", "k11", "c33", "c22", "b1"]
    assert {e["unit"] for e in data["elements"]} == {"N*s/m", "N/m", "kg"}
    # exact rationals of rounded values: sums of positive products of ≤ 5 values per side
    assert data["residual"]["symbolic"] <= len(data["elements"]) * EPS
    from analog.mna import assemble
    from circuits import parse_file
    from isd.synthesis.outputs import BODE_FREQS
    T = np.abs(T_of(BODE_FREQS))
    bound = T_bound(assemble(parse_file(outdir / "mechanical.net")), BODE_FREQS) / T
    assert data["residual"]["mna_mechanical"] <= bound.max()
    assert (outdir / "bode.png").read_bytes()[:4] == b"\x89PNG"
    assert "c11 ∥" in (outdir / "report.md").read_text()


@pytest.mark.slow
def test_refuses_to_overwrite(outdir, capsys):
    assert main([str(STUDY), "-o", str(outdir)]) == 2  # bad input, as every command
    assert "--force" in capsys.readouterr().err
    assert main([str(STUDY), "-o", str(outdir), "--force"]) == 0


@pytest.mark.ngspice
@pytest.mark.parametrize("stem, b0", [("mechanical", 0.0), ("electrical", 87.93)])
def test_cir_runs_in_ngspice_and_matches_mna(outdir, ngspice, stem, b0):
    from analog.ngspice import run
    from isd.synthesis.outputs import mna_response

    plot = run(outdir / f"{stem}.cir", executable=ngspice).ac
    f = plot["frequency"]
    ours = mna_response((outdir / f"{stem}.net").read_text(), f)
    theirs = plot["i(vseat)"]
    assert np.max(np.abs(theirs - ours)) <= 1e-6 * np.max(np.abs(ours))
    from analog.mna import assemble
    from circuits import parse_file
    bound = T_bound(assemble(parse_file(outdir / f"{stem}.net")), f, b0)
    assert np.all(np.abs(ours - T_of(f, b0)) <= bound)


@pytest.mark.ngspice
@pytest.mark.parametrize("lib, sub, b0", [("network.lib", "TNET", 0.0), ("mechatronic.lib", "TMECH", 87.93)])
def test_libraries_run_in_ngspice(outdir, ngspice, lib, sub, b0):
    from analog.ac import ac
    from analog.ngspice import run
    from circuits import parse_file
    from circuits.writer import to_ngspice

    deck = outdir / f"use_{sub}.net"
    deck.write_text(f"uses {lib}\n.include {lib}\nVbase base 0 dc 0 ac 1\nVseat seat 0 dc 0\n"
                    f"X1 base seat {sub}\n.ac dec 10 0.1 100\n.print ac i(vseat)\n.end\n")
    plot = run(deck, executable=ngspice).ac              # the file as written, with .include
    f = plot["frequency"]
    ours = ac(parse_file(deck), f, probes=["i(vseat)"])["i(vseat)"]
    assert np.max(np.abs(plot["i(vseat)"] - ours)) <= 1e-6 * np.max(np.abs(ours))
    from analog.mna import assemble
    assert np.all(np.abs(ours - T_of(f, b0)) <= T_bound(assemble(parse_file(deck)), f, b0))
    # the ngspice deck is flattened: every R/L/C card of the library's subcircuit appears
    # once as <letter>.x1.<name>, and nothing else of those kinds
    body = (outdir / lib).read_text().split(f".subckt {sub}")[1].split(".ends")[0]
    lib_cards = sorted(f"{ln[0].lower()}.x1.{ln.split()[0].lower()}" for ln in body.splitlines()
                       if ln[:1].upper() in ("R", "L", "C"))
    flat = sorted(ln.split()[0] for ln in to_ngspice(parse_file(deck)).splitlines()
                  if ln[:1] in ("r", "l", "c") and ".x1." in ln.split()[0])
    assert flat == lib_cards and len(lib_cards) == (5 if sub == "TNET" else 6)


def write(tmp_path, text, name="T.json"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


GOOD = {"name": "t", "numerator": [1, 3, 1], "denominator": [1, 1, 1]}


@pytest.mark.parametrize("patch, key", [
    ({"numerator": "1 2 3"}, "numerator"),
    ({"numerator": [1, "a"]}, "numerator[1]"),
    ({"numerator": []}, "numerator"),
    ({"numerator": [0, 0]}, "numerator"),
    ({"denominator": [1] * 10}, "denominator"),
    ({"b0": -1}, "b0"),
    ({"km": 0}, "km"),
    ({"name": "a/b"}, "name"),
    ({"units": "N/m"}, "units"),
    ({"extra": 1}, "extra"),
    ({"denominator": None}, "denominator"),
])
def test_bad_keys_are_named(tmp_path, capsys, patch, key):
    spec = {**GOOD, **patch}
    p = write(tmp_path, json.dumps(spec))
    assert main([p, "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert f"key '{key}'" in err and "Traceback" not in err


@pytest.mark.parametrize("coeff, why", [
    ("1e400", "must be a finite number within the float range (|c| <= 1.8e308), got 1e400"),
    ("-1e400", "must be a finite number within the float range (|c| <= 1.8e308), got -1e400"),
    ("1" + "0" * 400, "must be a finite number within the float range"),
    ("1e-99999", "1e-99999 underflows in double precision"),
    ("1e-320", "1e-320 underflows in double precision"),
    ("1e-60", "1e-60 is below 1e-40 × the largest coefficient (3)"),
])
def test_a_coefficient_doubles_cannot_carry_is_refused_before_any_work(tmp_path, capsys,
                                                                        monkeypatch, coeff, why):
    """1e400 was exit 1 ("Object of type Fraction is not JSON serializable", the message's
    own json.dumps), 1e-99999 ran 41 s of exact arithmetic before exit 3: both exit 2 at
    once, naming the coefficient (synthesis is never reached, no folder is made)."""
    import isd.synthesis

    def no_synthesis(*args, **kwargs):
        raise AssertionError("synthesis started on a refused T.json")

    monkeypatch.setattr(isd.synthesis, "synthesise", no_synthesis)
    p = write(tmp_path, f'{{"name": "x", "numerator": [{coeff}, 3, 1], "denominator": [1, 1, 1]}}')
    assert main([p, "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {p}: key 'numerator[0]': ") and why in err, err
    assert "Traceback" not in err and not (tmp_path / "o").exists()


def test_the_coefficient_rule_admits_40_decades(tmp_path):
    from isd.synthesis.tjson import load_tjson

    # 1e-40 × the largest is the least nonzero coefficient; the smallest normal double is
    # a coefficient when the others are as small
    ok = load_tjson(write(tmp_path, '{"numerator": [3e-40, 3, 1], "denominator": [1, 1, 1]}'))
    assert float(ok.numerator[0]) == 3e-40
    tiny = load_tjson(write(tmp_path, '{"numerator": [2.3e-308, 1e-307], "denominator": [1, 1]}'))
    assert tiny.numerator[0] > 0


def test_km_defaults_to_the_library(tmp_path, capsys, monkeypatch):
    import netlists
    from circuits import parse_file
    from isd.synthesis.tjson import load_tjson

    lib = {p.name: p.value for p in parse_file(ROOT / "netlists" / "lib" / "paper_params.lib").params}
    p = write(tmp_path, json.dumps(GOOD))
    assert load_tjson(p).km == lib["km"]
    assert load_tjson(p, 123.0).km == 123.0
    assert load_tjson(write(tmp_path, json.dumps({**GOOD, "km": 77}), "k.json")).km == 77.0
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "netlists/lib/paper_params.lib" in " ".join(capsys.readouterr().out.split())
    monkeypatch.setattr(netlists, "lib", lambda name: tmp_path / "nowhere" / name)
    assert main([p, "-o", str(tmp_path / "o")]) == 2   # no library, no km: a clear message
    err = capsys.readouterr().err
    assert "key 'km': not given" in err and "paper_params.lib not found" in err
    assert "Traceback" not in err
    assert load_tjson(p, 123.0).km == 123.0              # --km needs no library


def test_missing_key_and_bad_json(tmp_path, capsys):
    p = write(tmp_path, json.dumps({"name": "x", "numerator": [1]}))
    assert main([p]) == 2
    assert "key 'denominator': missing" in capsys.readouterr().err
    p = write(tmp_path, '{"name": "x",\n  "numerator": [1, 2,]\n}')
    assert main([p]) == 2
    assert f"{p}:2:" in capsys.readouterr().err
    p = write(tmp_path, "[1, 2]")
    assert main([p]) == 2 and "JSON object" in capsys.readouterr().err
    assert main([str(tmp_path / "nope.json")]) == 2 and "cannot read" in capsys.readouterr().err


def test_not_pr_and_form_errors(tmp_path, capsys):
    p = write(tmp_path, json.dumps({"name": "bad", "numerator": [1, 0.1, 1], "denominator": [1, 1, 4]}))
    assert main([p, "-o", str(tmp_path / "o")]) == 3
    err = capsys.readouterr().err
    assert "Re T(jω) ≥ 0" in err and "witness: ω =" in err
    p = write(tmp_path, json.dumps(GOOD))
    assert main([p, "-o", str(tmp_path / "o"), "--form", "foster1"]) == 3
    assert main([p, "-o", str(tmp_path / "o"), "--form", "nope"]) == 2
    assert "known forms" in capsys.readouterr().err
    assert not (tmp_path / "o").exists() or not os.listdir(tmp_path / "o")


@pytest.mark.slow
def test_subprocess_no_traceback(tmp_path):
    p = write(tmp_path, '{"numerator": [1, 2, 3], "denominator": [1, }')
    proc = subprocess.run([sys.executable, "-m", "isd.synth", p], capture_output=True, text=True,
                          cwd=tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and ":1:" in proc.stderr
    proc = subprocess.run([sys.executable, "-m", "isd.synth", "--help"], capture_output=True, text=True)
    assert proc.returncode == 0 and "Exit codes" in proc.stdout


@pytest.mark.slow
def test_deeply_nested_json_is_a_clean_error(tmp_path):
    path = tmp_path / "deep.json"
    path.write_text("[" * 100_000)
    proc = subprocess.run([sys.executable, "-m", "isd.synth", str(path), "-o", str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "nested too deeply" in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("constant", ["Infinity", "-Infinity", "NaN"])
def test_json_constants_are_named_as_written(tmp_path, constant):
    """Python's json reads Infinity and NaN; the message labels each as written (an
    infinite coefficient was once labelled "(NaN)")."""
    path = tmp_path / "t.json"
    path.write_text('{"numerator": [1, %s, 1], "denominator": [1, 2, 1], "b0": 1}' % constant)
    proc = subprocess.run([sys.executable, "-m", "isd.synth", str(path), "-o", str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert f"key 'numerator[1]': must be a finite number within the float range (|c| <= " \
        f"1.8e308), got {constant}" in proc.stderr


@pytest.mark.slow
@pytest.mark.parametrize("digits, words", [(400, "must be a finite number within the float range"),
                                           (5000, "a number has more than")])
def test_huge_integers_are_clean_errors(tmp_path, digits, words):
    path = tmp_path / "huge.json"
    path.write_text('{"numerator": [%s, 1, 1], "denominator": [1, 2, 1], "b0": 1}' % ("9" * digits))
    proc = subprocess.run([sys.executable, "-m", "isd.synth", str(path), "-o", str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and words in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr) < 400  # the number is shortened, not echoed


@pytest.mark.slow
def test_a_failed_write_leaves_no_partial_set(tmp_path, monkeypatch, capsys):
    """The twelve outputs appear together or not at all (not even the folder, which this
    run would have created); the message names the file."""
    import circuits.fileio as fileio
    real = fileio.os.fsync
    calls = []

    def failing(fd):
        calls.append(fd)
        if len(calls) == 5:
            raise OSError(28, "No space left on device")
        real(fd)

    monkeypatch.setattr(fileio.os, "fsync", failing)
    out = tmp_path / "o"
    assert main([str(STUDY), "-o", str(out)]) == 4
    err = capsys.readouterr().err
    assert "No space left on device" in err and str(out) in err
    assert len(calls) == 5 and not out.exists()  # nothing half-written, no empty folder
