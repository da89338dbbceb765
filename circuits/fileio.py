"""Safe output files for the command-line tools: never over an input, atomically."""
from __future__ import annotations

import os
import tempfile
from typing import Iterable


def same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    """True when two paths name the same file (or would, once created)."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def refusal(output: str, source: str, includes: Iterable[str] = (), force: bool = False) -> str | None:
    """Why ``output`` must not be written, or None.

    The input ``source`` and the files it includes are never written over,
    ``--force`` or not; any other existing file needs ``force``.
    """
    if same_file(source, output):
        return f"refusing to write over the input file '{source}'"
    for f in includes:
        if same_file(f, output):
            return f"refusing to write over '{output}': the netlist reads it"
    if os.path.exists(output) and not force:
        return f"'{output}' already exists (use --force to replace it)"
    return None


def write_atomic(path: str | os.PathLike, data: str | bytes) -> None:
    """Write text (UTF-8) or bytes through a temporary file in the same directory,
    then rename over ``path``: a reader never sees a half-written file."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=os.path.basename(path), dir=folder)
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # as open() would create it, not mkstemp's 0600
        with os.fdopen(fd, "wb") as fh:
            fh.write(data.encode("utf-8") if isinstance(data, str) else data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_output(output: str, text: str, source: str, includes: Iterable[str]) -> None:
    """Write a converted netlist to ``output`` unless that would replace the input or a
    file it includes.

    Raises
    ------
    circuits.cliutil.BadInput
        The target is the input or a file it includes (exit 2).
    circuits.cliutil.CannotWrite
        The target is a directory or cannot be written (exit 4).
    """
    from .cliutil import BadInput, CannotWrite
    problem = refusal(output, source, includes, force=True)
    if problem:
        raise BadInput(problem)
    if os.path.isdir(output):
        raise CannotWrite(f"cannot write '{output}': it is a directory; name a file")
    try:
        write_atomic(output, text)
    except OSError as exc:
        raise CannotWrite(f"cannot write '{output}': {exc.strerror or exc}") from None


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: Largest netlist, include or PWL file read [bytes]; /dev/zero and the like stop here.
MAX_INPUT_BYTES = 128 * 1024 * 1024


def read_input(path: str | os.PathLike, limit: int = MAX_INPUT_BYTES) -> str:
    """A text input file (UTF-8, undecodable bytes replaced), at most ``limit`` bytes.

    Raises
    ------
    OSError
        The file cannot be read, or is larger than ``limit`` (``strerror`` says so).
    """
    with open(path, "rb") as fh:
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise OSError(27, f"larger than the {limit // (1024 * 1024)} MiB an input may have")
    return data.decode("utf-8", errors="replace")


def write_set(folder: str | os.PathLike, files: dict[str, str | bytes], force: bool = False,
              inputs: Iterable[str] = ()) -> str | None:
    """Write a set of output files into ``folder``, all or nothing.

    Names may hold subdirectories (``optimized/T.json``); they are created as needed.

    Every target is checked first (an existing file needs ``force``; an input is
    never replaced); then each file is written to a temporary file beside its
    target, and only when all of them are written are they renamed into place (a
    Ctrl-C during the renames takes effect after them).  On any failure, Ctrl-C
    included, the temporary files and the directories this call created are removed.
    Returns the error message (naming the file), or None on success.
    """
    folder = os.fspath(folder)
    if os.path.exists(folder) and not os.path.isdir(folder):
        return f"'{folder}' is a file, not a directory"
    targets = {name: os.path.join(folder, name) for name in files}
    for name, target in targets.items():
        for src in inputs:
            if same_file(src, target):
                return f"refusing to write over the input file '{target}'"
        if os.path.exists(target) and not force:
            return f"'{target}' already exists (use --force to replace it)"
    temps: dict[str, str] = {}
    created: list[str] = []
    name = ""
    try:
        try:
            _makedirs(folder, created)
        except OSError as exc:
            return f"cannot create the directory '{folder}': {exc.strerror or exc}"
        for name, data in files.items():
            _makedirs(os.path.dirname(targets[name]), created)  # "sub/file" names
            fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=name.replace(os.sep, "_"),
                                       dir=os.path.dirname(targets[name]) or ".")
            temps[name] = tmp
            os.chmod(tmp, 0o666 & ~_umask())
            with os.fdopen(fd, "wb") as fh:
                fh.write(data.encode("utf-8") if isinstance(data, str) else data)
                fh.flush()
                os.fsync(fh.fileno())
        with _interrupt_deferred():
            for name, tmp in temps.items():
                os.replace(tmp, targets[name])
            temps.clear()
            created.clear()
    except OSError as exc:
        where = targets.get(name, folder)
        return f"cannot write '{where}': {exc.strerror or exc}"
    finally:
        for tmp in temps.values():
            if os.path.exists(tmp):
                os.unlink(tmp)
        for d in reversed(created):  # only the (now empty) directories made here
            try:
                os.rmdir(d)
            except OSError:
                pass
    return None


def _makedirs(path: str, created: list[str]) -> None:
    """``os.makedirs(path)``, appending each directory it creates (outermost first)."""
    missing = []
    probe = os.path.abspath(path)
    while not os.path.isdir(probe) and probe != os.path.dirname(probe):
        missing.append(probe)
        probe = os.path.dirname(probe)
    for d in reversed(missing):
        os.mkdir(d)
        created.append(d)


class _interrupt_deferred:
    """Hold a Ctrl-C until the block ends (main thread only: signals are delivered there),
    so that a set of renames is not cut in half."""

    def __enter__(self):
        import signal
        import threading
        self._old = None
        self._hit = False
        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGINT, self._note)
        return self

    def _note(self, *_):
        self._hit = True

    def __exit__(self, *exc):
        import signal
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        if self._hit and exc[0] is None:
            raise KeyboardInterrupt
        return False
