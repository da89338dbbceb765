"""Run ngspice (Debian's ngspice 39) as an independent reference and read its rawfile.

:func:`run` executes ``ngspice -b -r out.raw file.cir`` in a temporary
directory and returns every plot of the rawfile.  ngspice 39 writes a binary
rawfile (every value a little-endian float64, two for complex plots, the scale
included) unless ``SPICE_ASCIIRAWFILE`` is set or ``.options filetype=ascii``
is given; ASCII values carry 16 significant digits.  Both are read.

Vector names are ngspice's own, lower case: ``frequency``, ``time``,
``v(out)``, ``i(v1)`` (a branch current, ``v1#branch`` inside ngspice),
``onoise_spectrum``/``inoise_spectrum`` [V/√Hz or A/√Hz: ngspice stores the
square root of the PSD] and ``v(onoise_total)`` [V] in the integrated-noise
plot.  ngspice analyses at TEMP = 27 °C (300.15 K) unless told otherwise.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass

from .errors import NgspiceError, NgspiceNotFound
from .rawfile import Plot, read_raw

__all__ = ["NgspiceError", "NgspiceNotFound", "NgspiceResult", "Plot", "find_ngspice",
           "read_raw", "run"]

# Lines that mean the run failed even when ngspice exits with status 0 (a
# singular matrix is "rescued" by gmin stepping, which changes the circuit).
_FAILURE = re.compile(r"^\s*error\b|singular matrix|circuit not parsed|simulation\(s\) aborted"
                      r"|timestep too small", re.IGNORECASE | re.MULTILINE)
_ANALYSIS_TIME = re.compile(r"Total analysis time \(seconds\)\s*=\s*([0-9.eE+-]+)")
_TAIL_LINES = 20
# resource statistics ngspice prints after every run: not worth quoting
_NOISE_LINE = re.compile(r"DRAM|pages =|program size|^Stack =|elapsed time")


@dataclass(frozen=True, eq=False)
class NgspiceResult:
    """Everything one ngspice run produced.

    Attributes
    ----------
    plots : tuple of Plot
        In the order ngspice wrote them (empty if no analysis ran).
    stdout, stderr : str
        ngspice's console output.
    analysis_time : float or None
        ngspice's own "Total analysis time" [s], if printed.
    """

    plots: tuple[Plot, ...]
    stdout: str = ""
    stderr: str = ""
    analysis_time: float | None = None

    def plot(self, kind: str) -> Plot:
        """The first plot of ``kind``; ``KeyError`` naming the available plots."""
        for p in self.plots:
            if p.kind == kind:
                return p
        have = ", ".join(f"{p.kind} ({p.name})" for p in self.plots) or "none"
        raise KeyError(f"ngspice produced no '{kind}' plot (available: {have})")

    ac = property(lambda self: self.plot("ac"), doc="First AC plot.")
    tran = property(lambda self: self.plot("tran"), doc="First transient plot.")
    noise = property(lambda self: self.plot("noise"), doc="First noise-spectrum plot.")
    noise_total = property(lambda self: self.plot("noise_total"), doc="Integrated noise.")
    op = property(lambda self: self.plot("op"), doc="First operating-point plot.")


def find_ngspice() -> str | None:
    """Absolute path of the ``ngspice`` executable on ``PATH``, or ``None``."""
    return shutil.which("ngspice")


def run(netlist_path_or_text: str | os.PathLike, *, cwd: str | os.PathLike | None = None,
        timeout: float = 120, ascii: bool = False, executable: str | None = None
        ) -> NgspiceResult:
    """Simulate a netlist with ngspice in batch mode and read all its plots.

    Parameters
    ----------
    netlist_path_or_text : str or path-like
        A path (``os.PathLike``, or a ``str`` without a newline) is run
        unmodified, by default with ``cwd`` = its directory so that relative
        ``.include`` cards work.  A ``str`` containing a newline is netlist
        text, written to a temporary ``.cir`` file (first line = title).
    cwd : path-like, optional
        Working directory of ngspice; for text it is where relative includes
        are looked up (default: the temporary directory).
    timeout : float
        Wall-clock limit [s].
    ascii : bool
        Ask for an ASCII rawfile (``SPICE_ASCIIRAWFILE=1``) instead of binary.
    executable : str, optional
        The ngspice program (default: :func:`find_ngspice`).

    Returns
    -------
    NgspiceResult

    Raises
    ------
    NgspiceNotFound
        No ngspice executable.
    NgspiceError
        Non-zero exit, a timeout, or an error line in ngspice's output
        (``Error``, ``singular matrix``, ``Circuit not parsed``, ...); the
        message ends with the tail of ngspice's output.
    FileNotFoundError
        The netlist path does not exist.
    """
    exe = executable or find_ngspice()
    if exe is None:
        raise NgspiceNotFound("ngspice not found on PATH (Debian: apt-get install ngspice)")
    is_text = isinstance(netlist_path_or_text, str) and "\n" in netlist_path_or_text
    env = {k: v for k, v in os.environ.items() if k != "SPICE_ASCIIRAWFILE"}
    if ascii:
        env["SPICE_ASCIIRAWFILE"] = "1"
    with tempfile.TemporaryDirectory(prefix="ngspice-") as tmp:
        if is_text:
            path = os.path.join(tmp, "netlist.cir")
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(netlist_path_or_text if netlist_path_or_text.endswith("\n")
                         else netlist_path_or_text + "\n")
            workdir = os.fspath(cwd) if cwd is not None else tmp
        else:
            path = os.path.abspath(os.fspath(netlist_path_or_text))
            if not os.path.isfile(path):
                raise FileNotFoundError(f"netlist not found: {path}")
            workdir = os.fspath(cwd) if cwd is not None else os.path.dirname(path)
        raw = os.path.join(tmp, "out.raw")
        try:
            proc = subprocess.run([exe, "-b", "-r", raw, path], cwd=workdir, env=env,
                                  capture_output=True, text=True, errors="replace",
                                  timeout=timeout, stdin=subprocess.DEVNULL)
        except subprocess.TimeoutExpired:
            raise NgspiceError(f"ngspice did not finish within {timeout:g} s on {path}") from None
        except OSError as exc:
            raise NgspiceNotFound(f"cannot run ngspice '{exe}': {exc}") from None
        out, err = proc.stdout, proc.stderr
        bad = next((ln.strip() for ln in (err + "\n" + out).splitlines()
                    if _FAILURE.search(ln)), None)
        if proc.returncode != 0 or bad:
            why = f"exit status {proc.returncode}" if proc.returncode != 0 else "status 0"
            why += f"; first error: {bad}" if bad else ""
            raise NgspiceError(f"ngspice failed on {os.path.basename(path)} ({why}):\n"
                               + _tail(err, out))
        plots = ()  # no rawfile: the netlist had no analysis card
        if os.path.exists(raw):
            with open(raw, "rb") as fh:
                plots = tuple(read_raw(fh.read()))
    m = _ANALYSIS_TIME.search(out)
    return NgspiceResult(plots, out, err, float(m.group(1)) if m else None)


def _tail(err: str, out: str) -> str:
    """The last meaningful lines of ngspice's stderr, then of its stdout."""
    parts = []
    for label, text in (("stderr", err), ("stdout", out)):
        lines = [ln for ln in text.splitlines() if ln.strip() and not _NOISE_LINE.search(ln)]
        if lines:
            parts.append(f"--- ngspice {label} ---\n" + "\n".join(lines[-_TAIL_LINES:]))
    return "\n".join(parts) or "(no output)"
