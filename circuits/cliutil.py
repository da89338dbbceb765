"""What every command line of the project shares: ``--version``, the output option, the
output place check and the runner that turns exceptions into exit codes.

One convention (see the README's "Command line"): results go to ``-o/--out``; the older
spellings of each command (``--output``, ``--outdir``) stay as aliases.  Exit codes:
0 ok, 2 bad input, 3 a numerical failure or failed self-check, 4 an output cannot be
written, 130 interrupted (Ctrl-C).  A command raises; :func:`run_command` prints one
``error: ...`` and returns the code; the packages above pass their exception → code
tables (this module imports neither ``analog`` nor ``isd``).
"""
from __future__ import annotations

import argparse
import math
import sys
from typing import Callable, Mapping, TextIO

from .errors import CircuitError

OK, BAD_INPUT, FAILED, CANNOT_WRITE, INTERRUPTED = 0, 2, 3, 4, 130


class CommandError(CircuitError, RuntimeError):
    """A command's own refusal: exit ``code`` with the message (``error:`` added once)."""

    code = FAILED


class BadInput(CommandError, ValueError):
    """Bad input or a refused output (an existing file without ``--force``): exit 2."""

    code = BAD_INPUT


class Failed(CommandError, RuntimeError):
    """A numerical failure or a failed self-check: exit 3."""

    code = FAILED


class CannotWrite(CommandError, OSError):
    """An output cannot be written: exit 4."""

    code = CANNOT_WRITE


#: The codes of the exceptions every command shares; a package adds its own roots.
#: The most specific class of an exception's MRO that has an entry decides.
BASE_CODES: Mapping[type, int] = {OSError: CANNOT_WRITE, CircuitError: BAD_INPUT}


def error_text(exc: BaseException) -> str:
    """The message a command prints for ``exc``: one ``error:`` prefix, and located lines
    (``path:line:col: error: msg``) without their repeated severity."""
    import re
    text = str(exc) or type(exc).__name__
    if isinstance(exc, OSError) and not isinstance(exc, CommandError) and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}" if exc.filename else exc.strerror
    text = re.sub(r"^(\S.*?:\d+:\d+): error: ", r"\1: ", text, flags=re.M)
    if text.startswith("error: "):
        return text
    head, sep, rest = text.partition(": error: ")  # "path: error: why" → "error: path: why"
    if sep and "\n" not in head:
        text = f"{head}: {rest}"
    return f"error: {text}"


def interrupted(exc: BaseException) -> bool:
    """Whether a Ctrl-C caused ``exc``: an extension module's initialisation (pybind11,
    e.g. scipy's HiGHS) turns a KeyboardInterrupt raised inside it into an ImportError
    whose cause or context is that interrupt."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def exit_code(exc: BaseException, codes: Mapping[type, int]) -> int | None:
    """The exit code of ``exc`` by the most specific class of its MRO in ``codes`` (or
    in :data:`BASE_CODES`), or None for an exception no table names (a bug)."""
    if isinstance(exc, CommandError):
        return exc.code
    table = {**BASE_CODES, **codes}
    for cls in type(exc).__mro__:
        if cls in table:
            return table[cls]
    return None


def _stop_listening() -> None:
    """Ignore further Ctrl-C once the command has decided on exit 130: another SIGINT
    (pressed again, or still pending) while the interpreter shuts down would otherwise
    end the process by the signal (status −2), not by 130.  Only in a program
    (``python -m …``, a script): an interactive caller keeps its Ctrl-C."""
    import signal

    if sys.flags.interactive or not getattr(sys.modules.get("__main__"), "__file__", None):
        return
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: the caller owns the signals
        pass


def run_command(body: Callable[[], int | None], codes: Mapping[type, int] | None = None, *,
                err: TextIO | None = None) -> int:
    """Run a command's ``body`` under the convention; returns its exit code.

    Parameters
    ----------
    body : callable
        The command's work after its arguments are parsed; returns its exit code
        (None is 0) or raises.
    codes : mapping of exception class to exit code
        The package's exception roots (e.g. ``{InputError: 2, CheckError: 3}``).
    err : text stream, optional
        Where the one ``error:`` line goes (default ``sys.stderr``).

    Ctrl-C is exit 130 with ``error: interrupted`` and no traceback; a closed stdout
    (``| head``) ends quietly; an exception no table names is a bug: exit 3 with one
    ``error: internal error`` line naming it (no traceback on the command line; set
    ``ISD_TRACEBACK=1`` to let it propagate for debugging).
    """
    err = err or sys.stderr
    try:
        code = body()
        sys.stdout.flush()
        return OK if code is None else int(code)
    except KeyboardInterrupt:
        _stop_listening()
        print("error: interrupted", file=err)
        return INTERRUPTED
    except BrokenPipeError:  # the reader of stdout went away: nothing to say, nowhere to say it
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return OK
    except Exception as exc:
        if interrupted(exc):
            _stop_listening()
            print("error: interrupted", file=err)
            return INTERRUPTED
        code = exit_code(exc, codes or {})
        if code is None:
            import os
            if os.environ.get("ISD_TRACEBACK"):
                raise
            print(f"error: internal error ({type(exc).__name__}): {exc or 'no message'}; "
                  "please report it with the command line", file=err)
            return FAILED
        print(error_text(exc), file=err)
        return code

DISTRIBUTION = "isd-circuits"


def version() -> str:
    """The installed distribution's version (one source: ``pyproject.toml``)."""
    from importlib import metadata
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return "unknown (not installed)"


class _Version(argparse.Action):
    """``--version``, its text read when asked: importlib.metadata and the email parser
    it reads the metadata with are 25 ms of every run otherwise."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show program's version number and exit"):
        super().__init__(option_strings, dest, nargs=0, default=default, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        parser._print_message(f"{parser.prog} {version()}\n", sys.stdout)
        parser.exit()


def add_version(parser: argparse.ArgumentParser) -> None:
    """``--version``: print ``prog version`` and exit 0."""
    parser.add_argument("--version", action=_Version)


def add_out(parser: argparse.ArgumentParser, *aliases: str, dest: str = "out", **kwargs) -> None:
    """``-o/--out`` (plus the command's older spellings) into ``dest``."""
    parser.add_argument("-o", "--out", *aliases, dest=dest, **kwargs)


def check_out_dir(out) -> None:
    """Refuse a directory output that cannot be created or written, before any work.

    Raises
    ------
    CannotWrite
        ``out`` is an existing file ("not a directory"), or its nearest existing
        ancestor is a file or not writable.
    """
    from pathlib import Path
    if Path(out).exists() and not Path(out).is_dir():
        raise CannotWrite(f"--out {out} is a file, not a directory")
    problem = unwritable(out)
    if problem:
        raise CannotWrite(problem)


def check_out_file(out, force: bool = False) -> None:
    """Refuse a file output before any work: a directory or an unwritable place is
    :class:`CannotWrite`, an existing file without ``force`` :class:`BadInput`."""
    import os
    if os.path.isdir(out):
        raise CannotWrite(f"--out '{out}' is a directory; name a file")
    if os.path.exists(out) and not force:
        raise BadInput(f"'{out}' already exists (use --force to replace it)")
    problem = unwritable(os.path.dirname(os.path.abspath(out)))
    if problem:
        raise CannotWrite(f"--out '{out}': {problem}")


def unwritable(out) -> str | None:
    """Why the directory ``out`` cannot be created or written into — its nearest existing
    ancestor is a file or not writable — or None.  Checked before a long run, so that a bad
    ``--out`` is exit 4 at once, not after the computation."""
    import os
    from pathlib import Path
    probe = Path(out).resolve()
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        return f"cannot create the directory '{out}': '{probe}' is a file"
    if not os.access(probe, os.W_OK | os.X_OK):
        return f"cannot write into '{probe}'"
    import tempfile
    try:  # access() says yes to root everywhere; /proc, a read-only mount still refuse
        fd, tmp = tempfile.mkstemp(prefix=".probe-", dir=probe)
    except OSError as exc:
        return f"cannot create '{out}': '{probe}' takes no new files ({exc.strerror or exc})"
    os.close(fd)
    os.unlink(tmp)
    return None


def at_least(low: int) -> Callable[[str], int]:
    """An argparse ``type`` for an integer option of at least ``low`` (``--workers K``), whose
    refusal names the value."""
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if n < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}, got {n}")
        return n
    return parse


def finite_number(v: object) -> bool:
    """A JSON/TOML value that is a finite real number (not a bool, not an integer beyond
    the float range)."""
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return False
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


def shown(text: str, limit: int = 40) -> str:
    """``text`` for a message, shortened when it is long (a 5 000-digit number)."""
    return text if len(text) <= limit else f"{text[:limit - 16]}… ({len(text)} characters)"
