"""The one command runner (``circuits.cliutil.run_command``) and the one set writer."""
from __future__ import annotations

import io

import pytest

from analog.errors import EXIT_CODES as ANALOG_CODES
from analog.errors import AnalysisError, SingularCircuitError
from circuits.cliutil import CannotWrite, exit_code, run_command
from circuits.errors import MissingExtra, NetlistError
from isd.errors import EXIT_CODES, CheckError, RoleError


@pytest.mark.parametrize("exc, code", [
    (SingularCircuitError("node n3 floats"), 3), (AnalysisError("no such probe"), 2),
    (RoleError("no input"), 2), (CheckError("batched vs netlist 1e-3"), 3),
    (MissingExtra("pip install isd-circuits[symbolic]"), 2), (NetlistError("a.net:1:1: x"), 2),
    (OSError(28, "No space left on device"), 4), (CannotWrite("x"), 4),
])
def test_the_most_specific_table_entry_decides(exc, code):
    assert exit_code(exc, EXIT_CODES) == code


def test_circuits_needs_no_table_of_the_packages_above():
    assert exit_code(SingularCircuitError("s"), {}) is None  # a table decides, not an import
    assert exit_code(SingularCircuitError("s"), ANALOG_CODES) == 3


@pytest.mark.parametrize("raised, code, line", [
    (KeyboardInterrupt(), 130, "error: interrupted\n"),
    (CheckError("x.net:3:4: error: off by 1e-3"), 3, "error: x.net:3:4: off by 1e-3\n"),
    (OSError(13, "Permission denied", "out/a.csv"), 4, "error: out/a.csv: Permission denied\n"),
])
def test_one_error_line_and_the_code(raised, code, line):
    def body():
        raise raised
    err = io.StringIO()
    assert run_command(body, EXIT_CODES, err=err) == code
    assert err.getvalue() == line


def test_an_exception_no_table_names_is_exit_3_without_traceback(monkeypatch):
    """A bug is one line naming it (exit 3); ISD_TRACEBACK=1 lets it propagate."""
    def body():
        raise TypeError("a bug")
    monkeypatch.delenv("ISD_TRACEBACK", raising=False)
    err = io.StringIO()
    assert run_command(body, EXIT_CODES, err=err) == 3
    assert err.getvalue().startswith("error: internal error (TypeError): a bug")
    assert "Traceback" not in err.getvalue()
    monkeypatch.setenv("ISD_TRACEBACK", "1")
    with pytest.raises(TypeError):
        run_command(body, EXIT_CODES, err=io.StringIO())


def test_a_set_interrupted_while_written_leaves_nothing(tmp_path, monkeypatch):
    """Ctrl-C while the second file is written: no file, no temporary, and not the folders
    the call created."""
    import circuits.fileio as fileio
    real, calls = fileio.os.fsync, []

    def interrupted(fd):
        calls.append(fd)
        if len(calls) == 2:
            raise KeyboardInterrupt
        real(fd)

    monkeypatch.setattr(fileio.os, "fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        fileio.write_set(tmp_path / "new" / "out", {"a.txt": "a", "sub/b.txt": "b"})
    assert list(tmp_path.iterdir()) == []


def test_an_import_broken_by_ctrl_c_is_an_interrupt():
    """pybind11 turns a Ctrl-C during a module's initialisation into ImportError from it:
    still exit 130, one line."""
    def body():
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise ImportError("initialization failed") from exc
    err = io.StringIO()
    assert run_command(body, EXIT_CODES, err=err) == 130
    assert err.getvalue() == "error: interrupted\n"


SECOND_CTRL_C = """\
import os, signal, sys, time
from circuits.cliutil import run_command
def body():
    raise KeyboardInterrupt
code = run_command(body)
os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C again while the program ends
time.sleep(0.5)
sys.exit(code)
"""


def _run_default_sigint(argv):
    import signal
    import subprocess

    # a child of a background job inherits SIGINT ignored, and Python keeps an inherited
    # SIG_IGN: restore the default, as a terminal's foreground program has it
    return subprocess.run(argv, capture_output=True, text=True, timeout=60,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def test_a_second_ctrl_c_while_a_program_ends_keeps_exit_130(tmp_path):
    import sys

    path = tmp_path / "command.py"
    path.write_text(SECOND_CTRL_C)
    proc = _run_default_sigint([sys.executable, str(path)])
    assert proc.returncode == 130, (proc.returncode, proc.stderr)
    assert proc.stderr.strip() == "error: interrupted"


def test_an_interactive_caller_keeps_its_ctrl_c():
    import sys

    # `python -c` has no __main__ file, like a REPL or a notebook: the second Ctrl-C is
    # its own again, a KeyboardInterrupt
    proc = _run_default_sigint([sys.executable, "-c", SECOND_CTRL_C])
    assert proc.returncode != 130 and "KeyboardInterrupt" in proc.stderr
