"""One command-line convention for every command of the project.

Each command: ``--version`` (``prog version``), ``--help`` naming ``-o/--out`` and the exit
codes, ``error:``-prefixed messages, exit 2 on bad input, an existing output refused
without ``--force`` (exit 2, untouched), an output that cannot be written exit 4, and
never a traceback.
"""
from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import time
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
     ["t.json"], 2, "must be a finite number within the float range"),
    ("isd.synth", {"t.json": '{"numerator": [' + "9" * 5000 + '], "denominator": [1]}'},
     ["t.json"], 2, "digits"),
    ("isd.synth", {"t.json": "[" * 100_000 + "]" * 100_000}, ["t.json"], 2, "nested too deeply"),
    ("isd.study", {"c.json": '{"speed_kmh": ' + "9" * 400 + "}"}, ["--config", "c.json"], 2,
     "speed_kmh"),
    ("isd.study", {"c.json": '{"speed_kmh": 1e300}'}, ["--config", "c.json"], 2, "speed_kmh"),
    ("isd.study", {"c.json": '{"sim_duration": 1e9}'}, ["--config", "c.json"], 2, "sim_duration"),
    ("isd.study", {"c.json": '{"params": {"k1": -15000}}'}, ["--config", "c.json"], 2,
     "key 'params.k1'"),
    ("isd.study", {"c.json": '{"params": {"k1": 1e308}}'}, ["--config", "c.json"], 2,
     "key 'params.k1'"),
    ("isd.synth", {"t.json": '{"numerator": [1e400], "denominator": [1]}'}, ["t.json"], 2,
     "key 'numerator[0]'"),
    ("isd.synth", {"t.json": '{"numerator": [1e-99999, 1], "denominator": [1]}'}, ["t.json"], 2,
     "key 'numerator[0]'"),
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


# ------------------------------------------------------------------------------ Ctrl-C
def _chain(path: Path, letter_c: str, analysis: str, n: int = 20_000) -> None:
    """A long RC ladder (a netlist that takes seconds to check or read as mechanics)."""
    lines = ["ladder", "I1 0 n0 dc 0 ac 1"]
    for i in range(n):
        lines += [f"R{i} n{i} n{i + 1} 1k", f"C{i} n{i + 1} 0 {letter_c}"]
    path.write_text("\n".join(lines + [analysis, ".end", ""]))


def _long_inputs(tmp: Path) -> dict[str, list[str]]:
    """Each command with an input it works on for several seconds."""
    _chain(tmp / "big.net", "1u", ".op", n=60_000)   # ≈ 7 s of checking: a wide window
    _chain(tmp / "mech.net", "1", ".ac dec 10 1 10")
    (tmp / "tran.net").write_text("rc\nV1 in 0 sin(0 1 50)\nR1 in out 1k\nC1 out 0 1u\n"
                                  ".tran 10u 10\n.end\n")  # a million steps
    # the study's spec with a swarm 100 × larger: the port polynomials finish the bundled
    # one in about 2 s of CPU, too close to the 1.5 s the test waits for
    long_spec = tmp / "long.toml"
    long_spec.write_text((NETS / "optimize_seat.toml").read_text()
                         .replace("particles = 40", "particles = 400")
                         .replace("iterations = 200", "iterations = 2000"))
    return {
        "circuits": ["check", "big.net"], "circuits.analogy": ["mech.net"],
        "analog": ["tran.net"], "isd.synth": [str(NETS / "study_T.json")],
        "isd.transmissibility": ["--points", "100000"],
        "isd.optimize": [str(long_spec)],
        "isd.search": ["--max-elements", "2", "--workers", "0"], "isd.study": [],
    }


def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


#: isd.networks answers at once: there is no working phase to interrupt.
@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc to see CPU time")
@pytest.mark.parametrize("cmd", sorted(set(COMMANDS) - {"isd.networks"}))
def test_ctrl_c_is_exit_130_one_line_and_nothing_written(cmd, tmp_path):
    """Ctrl-C while the command works: exit 130, one 'error: interrupted' line, no
    traceback, and no output (no partial file, no empty folder).  The search keeps the
    results it stored (that is how it resumes) and says so."""
    argv = _long_inputs(tmp_path)[cmd]
    kind = COMMANDS[cmd][1]
    out = tmp_path / ("out" if kind == "dir" else "out.txt")
    if cmd == "circuits":  # check has no output option; the ladder is its only file
        out = None
    before = sorted(p.name for p in tmp_path.iterdir())
    # SIGINT as a terminal delivers it: a shell's background job (CI, '&') inherits it
    # ignored, and Python keeps an inherited SIG_IGN, so restore the default in the child
    proc = subprocess.Popen([sys.executable, "-m", cmd, *argv, *(["-o", str(out)] if out else [])],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    # working: past the interpreter's start and the first imports (1.5 s of CPU time);
    # the per-test timeout bounds the wait
    while proc.poll() is None and _cpu_seconds(proc.pid) < 1.5:
        time.sleep(0.05)
    assert proc.poll() is None, f"{cmd} ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 130, (proc.returncode, stderr[-1500:])
    assert "Traceback" not in stderr + stdout, stderr[-2000:]
    lines = [ln for ln in stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and lines[0].startswith("error: interrupted"), stderr[-1500:]
    if cmd == "isd.search":
        assert "rerun the same command to resume" in lines[0]
        return
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written anywhere


# ------------------------------------------------------------- the output place, first
#: Commands whose output is a directory, with how long each worked on it before (issue 21)
DIR_COMMANDS = sorted(c for c, (_, kind) in COMMANDS.items() if kind == "dir")


@pytest.mark.parametrize("cmd", DIR_COMMANDS)
def test_an_unwritable_place_is_refused_before_any_work(cmd, tmp_path):
    """-o where no directory can be made (/proc, read-only even to root): exit 4 at once
    (seconds, not the minutes of the run), naming the place, nothing written."""
    argv = COMMANDS[cmd][0]
    if cmd == "isd.search":
        argv = ["--max-elements", "2", "--workers", "0"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    r = _run(cmd, *argv, "-o", "/proc/nope", cwd=tmp_path)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    # CPU time of the command, not wall time (the machine may be loaded): the refusal is the
    # interpreter's start and the imports (about 1 s); any of these runs is far above 15 s
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    assert r.returncode == 4, (r.returncode, r.stderr[-1500:])
    assert r.stderr.startswith("error:") and "/proc" in r.stderr
    assert r.stderr.count("error:") == 1, r.stderr
    _no_traceback(r)
    assert list(tmp_path.iterdir()) == []
    assert cpu < 15, f"{cmd} used {cpu:.1f} s of CPU to refuse the place"  # not after the run


@pytest.mark.parametrize("cmd", DIR_COMMANDS)
def test_a_file_given_as_the_output_directory_is_not_a_directory(cmd, tmp_path):
    argv = COMMANDS[cmd][0]
    out = tmp_path / "plain"
    out.write_text("x\n")
    r = _run(cmd, *argv, "-o", str(out), cwd=tmp_path)
    assert r.returncode == 4, (r.returncode, r.stderr[-1500:])
    assert "not a directory" in r.stderr and "File exists" not in r.stderr, r.stderr
    assert r.stderr.startswith("error:") and str(out) in r.stderr
    assert out.read_text() == "x\n"


def test_analog_without_analyses_is_an_error_line(tmp_path):
    (tmp_path / "empty.net").write_text("")
    r = _run("analog", "empty.net", cwd=tmp_path)
    assert r.returncode == 2 and "error: empty.net: no analysis card" in r.stderr, r.stderr
    _no_traceback(r)


# ------------------------------------------------------------------- isd.networks options
@pytest.mark.parametrize("argv, words", [
    (["five-B1", "--write", "-o", "x.lib"], "a CLASS (five-B1) is not used"),
    (["--write"], "--write needs -o FILE"),
    (["five-B1", "--toml", "--seat"], "choose one of --seat and --toml"),
    (["--toml"], "--toml needs a CLASS"),
    (["five-B1", "--absolute"], "--absolute applies to --seat only"),
    (["--write", "--check", "-o", "x.lib"], "choose one of --write and --check"),
    (["--check", "-o", "x.lib"], "-o is not used"),
    (["five-B1", "--check"], "is not used"),
])
def test_networks_refuses_conflicting_or_ignored_options(argv, words, tmp_path):
    import netlists
    lib = netlists.lib("networks.lib")
    stamp = (lib.stat().st_mtime_ns, lib.read_bytes())
    r = _run("isd.networks", *argv, cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.startswith("error:") and words in r.stderr, r.stderr
    _no_traceback(r)
    assert (lib.stat().st_mtime_ns, lib.read_bytes()) == stamp  # the installed data untouched
    assert list(tmp_path.iterdir()) == []


def test_networks_write_goes_to_the_named_file_only(tmp_path):
    from isd.design.networks import library_text
    r = _run("isd.networks", "--write", "-o", "mine.lib", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "mine.lib").read_text() == library_text()
    again = _run("isd.networks", "--write", "-o", "mine.lib", cwd=tmp_path)
    assert again.returncode == 2 and "--force" in again.stderr
