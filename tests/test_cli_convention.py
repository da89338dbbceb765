"""One command-line convention for every command of the project.

Each command: ``--version`` (``prog version``), ``--help`` naming ``-o/--out`` and the exit
codes, ``error:``-prefixed messages, exit 2 on bad input, an existing output refused
without ``--force`` (exit 2, untouched), an output that cannot be written exit 4, and
never a traceback.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from circuits.cliutil import version

ROOT = Path(__file__).resolve().parent.parent
NETS = ROOT / "netlists"


def _run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=600)


# command → (argv before the output, "file" or "dir" output); inputs are bundled files
# (isd.search resumes an existing search directory by design: --force starts afresh)
COMMANDS = {
    "circuits": (["convert", str(NETS / "rc_lowpass.net"), "--to", "net"], "file"),
    "circuits.analogy": ([str(NETS / "mass_spring_damper.net")], "file"),
    "analog": ([str(NETS / "rc_lowpass.net")], "dir"),
    "isd.synth": ([str(NETS / "study_T.json")], "dir"),
    "isd.transmissibility": ([], "dir"),
    "isd.optimize": ([str(NETS / "optimize_seat.toml")], "dir"),
    "isd.search": (["--max-elements", "1"], "dir"),
    "isd.study": ([], "dir"),
    "isd.networks": (["five-A1"], "file"),
}


def _no_traceback(r: subprocess.CompletedProcess) -> None:
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout, r.stderr[-2000:]


@pytest.mark.slow
@pytest.mark.parametrize("cmd", sorted(COMMANDS))
def test_version_and_help(cmd):
    r = _run(cmd, "--version")
    assert r.returncode == 0 and r.stdout.split() == ["python", "-m", cmd, version()]
    helpcmd = [cmd, "convert", "--help"] if cmd == "circuits" else [cmd, "--help"]
    r = _run(*helpcmd)
    assert r.returncode == 0
    assert "-o OUT" in r.stdout or "-o DIR" in r.stdout or "-o FILE" in r.stdout or "-o OUTDIR" in r.stdout
    assert "--out" in r.stdout and "--force" in r.stdout
    top = _run(cmd, "--help").stdout.lower()
    assert "exit code" in top, f"{cmd} --help does not list its exit codes"
    assert "see above" not in top and "isd.study.config." not in top  # the schema itself, not a pointer


@pytest.mark.slow
@pytest.mark.parametrize("cmd", sorted(COMMANDS))
def test_a_bad_option_is_exit_2_with_an_error_prefix(cmd):
    r = _run(cmd, "--no-such-option")
    assert r.returncode == 2 and "error:" in r.stderr
    _no_traceback(r)


#: a file each directory command writes (isd.study refuses any non-empty directory)
WRITES = {"analog": "rc_lowpass.ac.csv", "isd.synth": "mechanical.net",
          "isd.transmissibility": "transmissibility.png", "isd.optimize": "optimum.json",
          "isd.study": "summary.json"}


@pytest.mark.slow
@pytest.mark.parametrize("cmd", sorted(set(COMMANDS) - {"isd.search"}))
def test_an_existing_output_is_refused_without_force(cmd, tmp_path):
    """Nothing is written over an existing output file without --force (exit 2 before any
    file is written), in every command."""
    argv, kind = COMMANDS[cmd]
    if kind == "dir":
        out = tmp_path / "out"
        out.mkdir()
        keep = out / WRITES[cmd]
    else:
        out = keep = tmp_path / "out.txt"
    keep.write_text("user data\n")
    r = _run(cmd, *argv, "-o", str(out), cwd=tmp_path)
    assert r.returncode == 2, (r.returncode, r.stderr[-1500:])
    assert r.stderr.startswith("error:") and "--force" in r.stderr
    assert keep.read_text() == "user data\n"
    _no_traceback(r)


@pytest.mark.slow
@pytest.mark.parametrize("cmd", sorted(COMMANDS))
def test_an_output_that_cannot_be_written_is_exit_4(cmd, tmp_path):
    """A directory output given a regular file, or a file output given a directory."""
    argv, kind = COMMANDS[cmd]
    if kind == "dir":
        out = tmp_path / "plain"
        out.write_text("x\n")
    else:
        out = tmp_path / "folder"
        out.mkdir()
    r = _run(cmd, *argv, "-o", str(out), "--force", cwd=tmp_path)
    assert r.returncode == 4, (r.returncode, r.stderr[-1500:])
    assert r.stderr.startswith("error:") and str(out) in r.stderr
    assert "not empty" not in r.stderr
    _no_traceback(r)
    if kind == "dir":
        assert out.read_text() == "x\n"


def test_the_study_help_lists_every_configuration_key():
    from dataclasses import fields

    from isd.study.config import StudyConfig
    text = _run("isd.study", "--help").stdout
    for f in fields(StudyConfig):
        assert f"\n  {f.name} " in text, f.name


# The bad inputs a new user found (each once a traceback, a hang or a wrong exit code), with
# the exit code and the words the message must contain.
BAD_INPUTS = [
    ("isd.synth", {"t.json": '{"numerator": [' + "9" * 400 + '], "denominator": [1]}'},
     ["t.json"], 2, "not a finite number within the float range"),
    ("isd.synth", {"t.json": '{"numerator": [' + "9" * 5000 + '], "denominator": [1]}'},
     ["t.json"], 2, "digits"),
    ("isd.synth", {"t.json": "[" * 100_000 + "]" * 100_000}, ["t.json"], 2, "nested too deeply"),
    ("isd.study", {"c.json": '{"speed_kmh": ' + "9" * 400 + "}"}, ["--config", "c.json"], 2,
     "speed_kmh"),
    ("isd.study", {"c.json": '{"speed_kmh": 1e300}'}, ["--config", "c.json"], 2, "speed_kmh"),
    ("isd.study", {"c.json": '{"sim_duration": 1e9}'}, ["--config", "c.json"], 2, "sim_duration"),
    ("isd.study", {"c.json": '{"params": {"k1": -15000}}'}, ["--config", "c.json"], 3,
     "not asymptotically stable"),
    ("isd.transmissibility", {}, ["--fmax", "inf"], 2, "--fmax"),
    ("isd.transmissibility", {}, ["--points", "10000000"], 2, "--points"),
]


@pytest.mark.slow
@pytest.mark.parametrize("cmd, files, argv, code, words", BAD_INPUTS,
                         ids=[f"{c}-{i}" for i, (c, *_) in enumerate(BAD_INPUTS)])
def test_bad_inputs_are_clean_errors(cmd, files, argv, code, words, tmp_path):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    out = tmp_path / "out"
    r = _run(cmd, *argv, "-o", str(out), cwd=tmp_path)
    assert r.returncode == code, (r.returncode, r.stderr[-1500:])
    assert r.stderr.startswith("error:") and words in r.stderr, r.stderr[-1500:]
    _no_traceback(r)
    assert not out.exists() or not any(out.iterdir())  # nothing written


def test_study_output_in_an_unwritable_place_is_exit_4(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x\n")
    r = _run("isd.study", "-o", str(blocker / "sub"), cwd=tmp_path)
    assert r.returncode == 4 and r.stderr.startswith("error:") and str(blocker) in r.stderr
    _no_traceback(r)
    assert blocker.read_text() == "x\n"
