"""ngspice's binary rawfile: the results of every analysis of a run in one file.

The layout is ngspice 39's (what ``ngspice -b -r out.raw`` writes and its
``load`` command reads): per analysis a text header (``Title``, ``Date``,
``Plotname``, ``Flags``, ``No. Variables``, ``No. Points``, ``Variables``)
followed by ``Binary:`` and the points, each the scale and then every vector
as little-endian float64 (two per value, real and imaginary, in a complex
plot, the scale included).  Vector names are lower case, ``v(node)`` and
``i(vname)``, with ngspice's types ``voltage``, ``current``, ``time``,
``frequency`` and ``voltage-density``.

One plot class, :class:`Plot`, for both directions: :func:`read_raw` reads
ngspice's files (binary, ASCII, or a mix) and ours into it, :func:`to_raw`
writes it (the ``*_plot`` builders make one per analysis).
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .errors import RawfileError
from .mna import MnaSystem

__all__ = ["Plot", "PLOT_KINDS", "read_raw", "to_raw", "ac_plot", "noise_plot", "op_plot", "pz_plot", "sens_plot", "tran_plot"]


# ngspice "Plotname:" → short analysis kind
PLOT_KINDS = {"ac analysis": "ac", "transient analysis": "tran", "operating point": "op",
              "noise spectral density curves": "noise", "integrated noise": "noise_total",
              "dc transfer characteristic": "dc", "pole-zero analysis": "pz",
              "sensitivity analysis": "sens", "sp analysis": "sp", "transfer function": "tf"}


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
    types : dict of str to str
        ngspice's type of each vector (``voltage``, ``current``, ``time``,
        ``frequency``, ``voltage-density``); a vector left out gets
        :func:`vector_type`'s guess from its name.
    """

    name: str
    kind: str
    vectors: dict[str, np.ndarray] = field(default_factory=dict)
    types: dict[str, str] = field(default_factory=dict)

    @classmethod
    def of(cls, name: str, vectors) -> "Plot":
        """A plot from ngspice's plot ``name`` and ``(vector, type, values)`` triples, scale
        first; its kind from :data:`PLOT_KINDS`."""
        vectors = tuple(vectors)
        return cls(name, PLOT_KINDS.get(name.lower(), name.lower()),
                   {n: v for n, _, v in vectors}, {n: t for n, t, _ in vectors})

    @property
    def complex(self) -> bool:
        """True when a vector is complex (the file then stores every value as re, im)."""
        return any(np.iscomplexobj(v) for v in self.vectors.values())

    def type_of(self, name: str) -> str:
        """ngspice's type of vector ``name``."""
        return self.types.get(name) or vector_type(name)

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


def vector_type(name: str) -> str:
    """ngspice's type of a vector by its name: ``frequency``, ``time``, ``current`` for
    ``i(…)``, else ``voltage``."""
    if name in ("frequency", "time"):
        return name
    return "current" if name.startswith("i(") else "voltage"


def unknown_vectors(system: MnaSystem, x: np.ndarray) -> list[tuple[str, str, np.ndarray]]:
    """``v(node)`` and ``i(branch)`` vectors of MNA solutions ``x`` (points, unknowns), the
    branches in ngspice 39's order (:mod:`analog.raw_order`)."""
    from .raw_order import ngspice_branch_order

    out = [(f"v({n.lower()})", "voltage", x[:, system.node_row(n)]) for n in system.nodes]
    out += [(f"i({b.lower()})", "current", x[:, system.branch_row(b)])
            for b in ngspice_branch_order(system.netlist, system.branches)]
    return out


def op_plot(system: MnaSystem, x: np.ndarray) -> Plot:
    """The operating point ``x`` [V, A] (one point, no scale, as ngspice)."""
    return Plot.of("Operating Point", (unknown_vectors(system, np.asarray(x)[None, :])))


def ac_plot(system: MnaSystem, freqs: np.ndarray, x: np.ndarray) -> Plot:
    """AC solutions ``x`` (F, unknowns) at ``freqs`` [Hz]."""
    return Plot.of("AC Analysis", (("frequency", "frequency", np.asarray(freqs, dtype=complex)),
                                   *unknown_vectors(system, x)))


def tran_plot(system: MnaSystem, time_s: np.ndarray, x: np.ndarray) -> Plot:
    """Transient solutions ``x`` (K, unknowns) at ``time_s`` [s]."""
    return Plot.of("Transient Analysis", (("time", "time", np.asarray(time_s, dtype=float)),
                                          *unknown_vectors(system, x)))


def noise_plot(freqs: np.ndarray, onoise: np.ndarray, inoise: np.ndarray) -> Plot:
    """Noise spectral densities [V/√Hz, V/√Hz or A/√Hz] (ngspice's names and types)."""
    return Plot.of("Noise Spectral Density Curves",
                   (("frequency", "frequency", np.asarray(freqs, dtype=float)),
                    ("onoise_spectrum", "voltage-density", np.asarray(onoise, dtype=float)),
                    ("inoise_spectrum", "voltage-density", np.asarray(inoise, dtype=float))))


def pz_plot(poles: np.ndarray, zeros: np.ndarray) -> Plot:
    """Poles and zeros [rad/s], one complex point each, named as ngspice 39 names them."""
    vectors = [(f"v(pole({k}))", "voltage", np.array([z], dtype=complex)) for k, z in enumerate(poles, 1)]
    vectors += [(f"v(zero({k}))", "voltage", np.array([z], dtype=complex)) for k, z in enumerate(zeros, 1)]
    return Plot.of("Pole-Zero Analysis", tuple(vectors))


def sens_plot(names, values: np.ndarray, freqs: np.ndarray | None) -> Plot:
    """Sensitivities as ngspice 39 stores them: ``v(<parameter>)``, one point at DC, or
    complex over ``frequency`` in an AC sweep."""
    if freqs is None:
        return Plot.of("Sensitivity Analysis",
                       tuple((f"v({n})", "voltage", np.array([v])) for n, v in zip(names, values)))
    return Plot.of("Sensitivity Analysis", (("frequency", "frequency", np.asarray(freqs, dtype=complex)),
                   *((f"v({n})", "voltage", values[:, k]) for k, n in enumerate(names))))


def to_raw(title: str, plots: Sequence[Plot], date: str | None = None) -> bytes:
    """The bytes of a binary rawfile holding ``plots`` in order (read back by :func:`read_raw`
    and by ngspice's ``load``)."""
    date = date or time.strftime("%a %b %d %H:%M:%S  %Y")
    title = " ".join(title.split()) or "untitled"
    parts: list[bytes] = []
    for plot in plots:
        vectors = list(plot.vectors.items())
        npts = len(vectors[0][1]) if vectors else 0
        cplx = plot.complex
        lines = [f"Title: {title}", f"Date: {date}", f"Plotname: {plot.name}",
                 f"Flags: {'complex' if cplx else 'real'}",
                 f"No. Variables: {len(vectors)}", f"No. Points: {npts:<8d}", "Variables:"]
        for k, (name, _) in enumerate(vectors):
            kind = plot.type_of(name)
            grid = "\tgrid=3" if kind == "frequency" else ""
            lines.append(f"\t{k}\t{name}\t{kind}{grid}")
        lines.append("Binary:")
        parts.append(("\n".join(lines) + "\n").encode("latin-1", errors="replace"))
        cols = [np.asarray(v, dtype=complex if cplx else float).reshape(npts) for _, v in vectors]
        table = np.column_stack(cols) if cols else np.zeros((npts, 0))
        if cplx:
            table = np.stack([table.real, table.imag], axis=-1)
        parts.append(np.ascontiguousarray(table, dtype="<f8").tobytes())
    return b"".join(parts)


def read_raw(source: bytes | str | os.PathLike) -> list[Plot]:
    """Read an ngspice rawfile (binary, ASCII or a mix of plots): its bytes, or its path.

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
    RawfileError
        If a header is malformed or the data is shorter than it announces (naming the
        path when one was given).
    OSError
        If the path cannot be read (``FileNotFoundError`` if it does not exist).
    TypeError
        ``source`` is neither bytes nor a path.
    """
    if isinstance(source, (bytes, bytearray, memoryview)):
        return _parse(bytes(source))
    if not isinstance(source, (str, os.PathLike)):
        raise TypeError(f"read_raw takes the rawfile's bytes or its path, "
                        f"not {type(source).__name__}")
    with open(source, "rb") as fh:
        data = fh.read()
    try:
        return _parse(data)
    except RawfileError as exc:
        raise RawfileError(f"{os.fspath(source)}: {exc}") from None


def _parse(data: bytes) -> list[Plot]:
    """The plots of the rawfile content ``data``."""
    plots: list[Plot] = []
    pos = 0
    while data[pos:].strip():
        header: dict[str, str] = {}
        names: list[str] = []
        types: dict[str, str] = {}
        key = ""
        while key not in ("binary", "values"):
            line, pos = _line(data, pos)
            key, _, value = line.partition(":")
            key = key.strip().lower()
            if key == "variables":
                for _ in range(int(header.get("no. variables", 0))):
                    line, pos = _line(data, pos)
                    words = line.split()
                    if len(words) < 2:
                        raise RawfileError(f"rawfile variable line without a name: {line!r}")
                    names.append(words[1].lower())
                    if len(words) > 2:
                        types[names[-1]] = words[2].lower()
            elif key:
                header[key] = value.strip()
        try:
            npts = int(header["no. points"])
        except (KeyError, ValueError):
            raise RawfileError(f"rawfile plot without 'No. Points': {header}") from None
        if len(names) != int(header.get("no. variables", -1)):
            raise RawfileError(f"rawfile plot without its variables: {header}")
        is_complex = "complex" in header.get("flags", "").lower()
        if key == "binary":
            width = 2 if is_complex else 1
            count = npts * len(names) * width
            if pos + 8 * count > len(data):
                raise RawfileError(f"rawfile plot '{header.get('plotname')}' is truncated")
            # (re, im) pairs read as complex directly: re + 1j*im would turn an infinite
            # part into NaN (0·inf) and warn
            kind = "<c16" if is_complex else "<f8"
            table = np.frombuffer(data, kind, npts * len(names), pos).reshape(npts, len(names))
            pos += 8 * count
        else:
            table, pos = _ascii_values(data, pos, npts, len(names), is_complex)
        vectors = {n: np.array(table[:, i]) for i, n in enumerate(names)}
        if is_complex and names and names[0] in ("frequency", "time"):
            # the scale is stored complex with a junk imaginary part (a pole-zero plot
            # has no scale: its first vector is a pole)
            vectors[names[0]] = vectors[names[0]].real.copy()
        name = header.get("plotname", "")
        plots.append(Plot(name, PLOT_KINDS.get(name.lower(), name.lower()), vectors, types))
    return plots


def _line(data: bytes, pos: int) -> tuple[str, int]:
    """The header line starting at ``pos`` and the position after it."""
    end = data.find(b"\n", pos)
    if end < 0:
        raise RawfileError("truncated rawfile header")
    return data[pos:end].decode("latin-1"), end + 1


def _ascii_values(data: bytes, pos: int, npts: int, nvars: int,
                  is_complex: bool) -> tuple[np.ndarray, int]:
    """Read ``npts`` points of ``index v0 v1 ...`` (``re,im`` when complex)."""
    nxt = data.find(b"\nTitle:", pos)
    stop = len(data) if nxt < 0 else nxt + 1
    words = data[pos:stop].split()
    if len(words) < npts * (nvars + 1):
        raise RawfileError("ASCII rawfile plot is truncated")
    rows = np.array(words[:npts * (nvars + 1)], dtype=object).reshape(npts, nvars + 1)[:, 1:]
    if is_complex:
        parts = [w.split(b",") for w in rows.ravel()]
        table = np.array([complex(float(a), float(b)) for a, b in parts]).reshape(npts, nvars)
    else:
        table = rows.astype(float)
    return table, stop


