"""ngspice's binary rawfile: the results of every analysis of a run in one file.

The layout is ngspice 39's (what ``ngspice -b -r out.raw`` writes and its
``load`` command reads): per analysis a text header (``Title``, ``Date``,
``Plotname``, ``Flags``, ``No. Variables``, ``No. Points``, ``Variables``)
followed by ``Binary:`` and the points, each the scale and then every vector
as little-endian float64 (two per value, real and imaginary, in a complex
plot, the scale included).  Vector names are lower case, ``v(node)`` and
``i(vname)``, with ngspice's types ``voltage``, ``current``, ``time``,
``frequency`` and ``voltage-density``.  :func:`analog.ngspice.read_raw` reads
it back.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .mna import MnaSystem

__all__ = ["RawPlot", "to_raw", "ac_plot", "noise_plot", "op_plot", "pz_plot", "sens_plot", "tran_plot"]


@dataclass(frozen=True, eq=False)
class RawPlot:
    """One analysis: ngspice's plot name, and (name, type, values) per vector, scale first."""

    name: str
    vectors: tuple[tuple[str, str, np.ndarray], ...]

    @property
    def complex(self) -> bool:
        return any(np.iscomplexobj(v) for _, _, v in self.vectors)


def unknown_vectors(system: MnaSystem, x: np.ndarray) -> list[tuple[str, str, np.ndarray]]:
    """``v(node)`` and ``i(branch)`` vectors of MNA solutions ``x`` (points, unknowns)."""
    out = [(f"v({n.lower()})", "voltage", x[:, system.node_row(n)]) for n in system.nodes]
    out += [(f"i({b.lower()})", "current", x[:, system.branch_row(b)]) for b in system.branches]
    return out


def op_plot(system: MnaSystem, x: np.ndarray) -> RawPlot:
    """The operating point ``x`` [V, A] (one point, no scale, as ngspice)."""
    return RawPlot("Operating Point", tuple(unknown_vectors(system, np.asarray(x)[None, :])))


def ac_plot(system: MnaSystem, freqs: np.ndarray, x: np.ndarray) -> RawPlot:
    """AC solutions ``x`` (F, unknowns) at ``freqs`` [Hz]."""
    return RawPlot("AC Analysis", (("frequency", "frequency", np.asarray(freqs, dtype=complex)),
                                   *unknown_vectors(system, x)))


def tran_plot(system: MnaSystem, time_s: np.ndarray, x: np.ndarray) -> RawPlot:
    """Transient solutions ``x`` (K, unknowns) at ``time_s`` [s]."""
    return RawPlot("Transient Analysis", (("time", "time", np.asarray(time_s, dtype=float)),
                                          *unknown_vectors(system, x)))


def noise_plot(freqs: np.ndarray, onoise: np.ndarray, inoise: np.ndarray) -> RawPlot:
    """Noise spectral densities [V/√Hz, V/√Hz or A/√Hz] (ngspice's names and types)."""
    return RawPlot("Noise Spectral Density Curves",
                   (("frequency", "frequency", np.asarray(freqs, dtype=float)),
                    ("onoise_spectrum", "voltage-density", np.asarray(onoise, dtype=float)),
                    ("inoise_spectrum", "voltage-density", np.asarray(inoise, dtype=float))))


def pz_plot(poles: np.ndarray, zeros: np.ndarray) -> RawPlot:
    """Poles and zeros [rad/s], one complex point each, named as ngspice 39 names them."""
    vectors = [(f"v(pole({k}))", "voltage", np.array([z], dtype=complex)) for k, z in enumerate(poles, 1)]
    vectors += [(f"v(zero({k}))", "voltage", np.array([z], dtype=complex)) for k, z in enumerate(zeros, 1)]
    return RawPlot("Pole-Zero Analysis", tuple(vectors))


def sens_plot(names, values: np.ndarray, freqs: np.ndarray | None) -> RawPlot:
    """Sensitivities as ngspice 39 stores them: ``v(<parameter>)``, one point at DC, or
    complex over ``frequency`` in an AC sweep."""
    if freqs is None:
        return RawPlot("Sensitivity Analysis",
                       tuple((f"v({n})", "voltage", np.array([v])) for n, v in zip(names, values)))
    return RawPlot("Sensitivity Analysis", (("frequency", "frequency", np.asarray(freqs, dtype=complex)),
                   *((f"v({n})", "voltage", values[:, k]) for k, n in enumerate(names))))


def to_raw(title: str, plots: Sequence[RawPlot], date: str | None = None) -> bytes:
    """The bytes of a binary rawfile holding ``plots`` in order."""
    date = date or time.strftime("%a %b %d %H:%M:%S  %Y")
    title = " ".join(title.split()) or "untitled"
    parts: list[bytes] = []
    for plot in plots:
        npts = len(plot.vectors[0][2]) if plot.vectors else 0
        cplx = plot.complex
        lines = [f"Title: {title}", f"Date: {date}", f"Plotname: {plot.name}",
                 f"Flags: {'complex' if cplx else 'real'}",
                 f"No. Variables: {len(plot.vectors)}", f"No. Points: {npts:<8d}", "Variables:"]
        for k, (name, kind, _) in enumerate(plot.vectors):
            grid = "\tgrid=3" if kind == "frequency" else ""
            lines.append(f"\t{k}\t{name}\t{kind}{grid}")
        lines.append("Binary:")
        parts.append(("\n".join(lines) + "\n").encode("latin-1", errors="replace"))
        cols = [np.asarray(v, dtype=complex if cplx else float).reshape(npts) for _, _, v in plot.vectors]
        table = np.column_stack(cols) if cols else np.zeros((npts, 0))
        if cplx:
            table = np.stack([table.real, table.imag], axis=-1)
        parts.append(np.ascontiguousarray(table, dtype="<f8").tobytes())
    return b"".join(parts)
