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
from dataclasses import dataclass, field

import numpy as np

from .errors import AnalogError

__all__ = ["NgspiceError", "NgspiceNotFound", "NgspiceResult", "Plot", "find_ngspice",
           "read_raw", "run"]

# ngspice "Plotname:" → short analysis kind
PLOT_KINDS = {"ac analysis": "ac", "transient analysis": "tran", "operating point": "op",
              "noise spectral density curves": "noise", "integrated noise": "noise_total",
              "dc transfer characteristic": "dc", "pole-zero analysis": "pz",
              "sensitivity analysis": "sens", "sp analysis": "sp"}
# Lines that mean the run failed even when ngspice exits with status 0 (a
# singular matrix is "rescued" by gmin stepping, which changes the circuit).
_FAILURE = re.compile(r"^\s*error\b|singular matrix|circuit not parsed|simulation\(s\) aborted"
                      r"|timestep too small", re.IGNORECASE | re.MULTILINE)
_ANALYSIS_TIME = re.compile(r"Total analysis time \(seconds\)\s*=\s*([0-9.eE+-]+)")
_TAIL_LINES = 20
# resource statistics ngspice prints after every run: not worth quoting
_NOISE_LINE = re.compile(r"DRAM|pages =|program size|^Stack =|elapsed time")


class NgspiceError(AnalogError, RuntimeError):
    """ngspice failed, reported an error, or wrote an unreadable rawfile."""


class NgspiceNotFound(NgspiceError):
    """No ngspice executable on ``PATH``."""


@dataclass(frozen=True, eq=False)
class Plot:
    """One plot (one analysis) of a rawfile.

    Attributes
    ----------
    name : str
        ngspice's plot name, e.g. ``"AC Analysis"``.
    kind : str
        ``ac``, ``tran``, ``op``, ``noise`` (spectral densities),
        ``noise_total`` (integrated noise), ``dc`` or the lower-case name.
    vectors : dict of str to ndarray
        Vector name (lower case, as ngspice writes it) → values.  AC vectors
        are complex; the scale (``frequency`` [Hz], ``time`` [s]) is real.
    """

    name: str
    kind: str
    vectors: dict[str, np.ndarray] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        """Vector by name; ``v1#branch`` and ``i(v1)`` are the same vector."""
        try:
            return self.vectors[_vector_key(name)]
        except KeyError:
            raise KeyError(f"no vector '{name}' in plot '{self.name}' "
                           f"(available: {', '.join(self.vectors)})") from None

    def __contains__(self, name: str) -> bool:
        return _vector_key(name) in self.vectors


def _vector_key(name: str) -> str:
    key = name.lower()
    return f"i({key[:-7]})" if key.endswith("#branch") else key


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


def read_raw(source: bytes | str | os.PathLike) -> list[Plot]:
    """Parse an ngspice rawfile (binary, ASCII or a mix of plots).

    Parameters
    ----------
    source : bytes or str or os.PathLike
        The rawfile's content (bytes, bytearray, memoryview), or the path of the file.

    Returns
    -------
    list of Plot
        Every plot of the file, in its order.

    Raises
    ------
    NgspiceError
        If a header is malformed or the data is shorter than it announces (naming the
        path when one was given).
    OSError
        If the path cannot be read (``FileNotFoundError`` if it does not exist).
    """
    if isinstance(source, (bytes, bytearray, memoryview)):
        return _parse_raw(bytes(source))
    if not isinstance(source, (str, os.PathLike)):
        raise TypeError(f"read_raw takes the rawfile's bytes or its path, "
                        f"not {type(source).__name__}")
    with open(source, "rb") as fh:
        data = fh.read()
    try:
        return _parse_raw(data)
    except NgspiceError as exc:
        raise NgspiceError(f"{os.fspath(source)}: {exc}") from None


def _parse_raw(data: bytes) -> list[Plot]:
    """The plots of the rawfile content ``data``."""
    plots: list[Plot] = []
    pos = 0
    while data[pos:].strip():
        header: dict[str, str] = {}
        names: list[str] = []
        key = ""
        while key not in ("binary", "values"):
            line, pos = _line(data, pos)
            key, _, value = line.partition(":")
            key = key.strip().lower()
            if key == "variables":
                for _ in range(int(header.get("no. variables", 0))):
                    line, pos = _line(data, pos)
                    names.append(line.split()[1].lower())
            elif key:
                header[key] = value.strip()
        try:
            npts = int(header["no. points"])
        except (KeyError, ValueError):
            raise NgspiceError(f"rawfile plot without 'No. Points': {header}") from None
        if len(names) != int(header.get("no. variables", -1)):
            raise NgspiceError(f"rawfile plot without its variables: {header}")
        is_complex = "complex" in header.get("flags", "").lower()
        if key == "binary":
            width = 2 if is_complex else 1
            count = npts * len(names) * width
            if pos + 8 * count > len(data):
                raise NgspiceError(f"rawfile plot '{header.get('plotname')}' is truncated")
            table = np.frombuffer(data, "<f8", count, pos).reshape(npts, len(names), width)
            pos += 8 * count
            table = table[..., 0] + 1j * table[..., 1] if is_complex else table[..., 0]
        else:
            table, pos = _ascii_values(data, pos, npts, len(names), is_complex)
        vectors = {n: np.array(table[:, i]) for i, n in enumerate(names)}
        if is_complex and names and names[0] in ("frequency", "time"):
            # the scale is stored complex with a junk imaginary part (a pole-zero plot
            # has no scale: its first vector is a pole)
            vectors[names[0]] = vectors[names[0]].real.copy()
        name = header.get("plotname", "")
        plots.append(Plot(name, PLOT_KINDS.get(name.lower(), name.lower()), vectors))
    return plots


def _line(data: bytes, pos: int) -> tuple[str, int]:
    """The header line starting at ``pos`` and the position after it."""
    end = data.find(b"\n", pos)
    if end < 0:
        raise NgspiceError("truncated rawfile header")
    return data[pos:end].decode("latin-1"), end + 1


def _ascii_values(data: bytes, pos: int, npts: int, nvars: int,
                  is_complex: bool) -> tuple[np.ndarray, int]:
    """Read ``npts`` points of ``index v0 v1 ...`` (``re,im`` when complex)."""
    nxt = data.find(b"\nTitle:", pos)
    stop = len(data) if nxt < 0 else nxt + 1
    words = data[pos:stop].split()
    if len(words) < npts * (nvars + 1):
        raise NgspiceError("ASCII rawfile plot is truncated")
    rows = np.array(words[:npts * (nvars + 1)], dtype=object).reshape(npts, nvars + 1)[:, 1:]
    if is_complex:
        parts = [w.split(b",") for w in rows.ravel()]
        table = np.array([complex(float(a), float(b)) for a, b in parts]).reshape(npts, nvars)
    else:
        table = rows.astype(float)
    return table, stop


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
            plots = tuple(read_raw(raw))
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
