"""Frozen result objects of the analyses; numerics only (plots live in plotting.py)."""
from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass, field
from typing import Protocol, Sequence, runtime_checkable

import numpy as np

from circuits import Probe, TranSpec
from circuits.fileio import write_atomic

from .defaults import CSV_CHUNK
from .errors import AnalysisError
from .mna import MnaSystem


@runtime_checkable
class Result(Protocol):
    """What every analysis result offers (the one result protocol of the project).

    ``to_dict()`` — JSON-ready numbers (complex values as ``[re, im]``, SI units);
    ``to_csv(path)`` — the same numbers as one atomic CSV file (``%.17g``: reading it
    back gives the same floats); ``plot(ax=None)`` — a matplotlib figure, imported
    lazily (:mod:`analog.plotting` keeps it apart from the numerics).
    """

    def to_dict(self) -> dict: ...

    def to_csv(self, path: str | os.PathLike) -> None: ...

    def plot(self, ax=None): ...


def pairs(values: np.ndarray) -> list[list[float]]:
    """Complex samples as JSON-ready ``[re, im]`` pairs."""
    v = np.asarray(values, dtype=complex)
    return np.stack([v.real, v.imag], axis=-1).tolist()


def _all_unknowns(system: MnaSystem) -> list[Probe]:
    """``v(node)`` for every node and ``i(X)`` for every branch current."""
    return ([Probe("v", (n,)) for n in system.nodes]
            + [Probe("i", (b,)) for b in system.branches])


def _probe(p: Probe | str) -> Probe:
    return p if isinstance(p, Probe) else Probe.from_text(p)


def apply_modifier(values: np.ndarray, modifier: str) -> np.ndarray:
    """ngspice output modifiers: m (magnitude), p (phase, rad), r, i, db (20·log10|x|)."""
    if modifier == "":
        return values
    if modifier == "m":
        return np.abs(values)
    if modifier == "p":
        return np.angle(values)
    if modifier == "r":
        return values.real
    if modifier == "i":
        return values.imag
    if modifier == "db":
        return 20.0 * np.log10(np.abs(values))
    raise ValueError(f"unknown output modifier '{modifier}'")




def write_csv_atomic(path: str | os.PathLike, header: Sequence[str], columns: Sequence[np.ndarray]) -> None:
    """Write columns as CSV with 17 significant digits, atomically (temp file + rename).

    Rows end in ``\r\n`` (the csv module's dialect).  All-numeric columns are
    formatted a chunk of rows per ``%`` operation, which is C-speed.
    """
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(header)
    numeric = all(isinstance(c, np.ndarray) and c.dtype.kind in "fiu" for c in columns)
    if numeric and columns:
        table = np.column_stack([np.asarray(c, dtype=float) for c in columns])
        row = ",".join(["%.17g"] * table.shape[1]) + "\r\n"
        for a in range(0, len(table), CSV_CHUNK):
            part = table[a:a + CSV_CHUNK]
            buf.write((row * len(part)) % tuple(part.ravel().tolist()))
    else:
        for row in zip(*columns):
            w.writerow([v if isinstance(v, str) else f"{v:.17g}" for v in row])
    write_atomic(path, buf.getvalue())


@dataclass(frozen=True, eq=False)
class AcResult:
    """Small-signal solution over frequency.

    Attributes
    ----------
    freqs : ndarray, shape (F,)
        Frequencies [Hz].
    x : ndarray, shape (F, n), complex
        MNA unknowns (node voltages [V], branch currents [A]) at each frequency,
        for the sources' ``AC mag phase`` excitation (None when only ``values``
        were computed).
    system : MnaSystem
        The circuit that was solved.
    values : dict
        Probe text → complex samples, when only some outputs were asked for.
    method : str
        ``"modal"`` or ``"direct"``: how the sweep was solved.
    """

    freqs: np.ndarray
    x: np.ndarray | None
    system: MnaSystem = field(repr=False)
    values: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    method: str = "direct"

    @property
    def omega(self) -> np.ndarray:
        """Angular frequencies [rad/s]."""
        return 2.0 * np.pi * self.freqs

    def __getitem__(self, probe: Probe | str) -> np.ndarray:
        p = _probe(probe)
        base = Probe(p.quantity, p.args)
        if base.text in self.values:
            return apply_modifier(self.values[base.text], p.modifier)
        if self.x is None:
            raise KeyError(f"{base.text} was not computed (available: {', '.join(self.values)})")
        row = self.system.output_matrix([base])[0]
        return apply_modifier(self.x @ row, p.modifier)

    def voltage(self, node: str, ref: str = "0") -> np.ndarray:
        """Complex voltage v(node, ref) [V]."""
        return self[Probe("v", (node, ref))]

    def current(self, element: str) -> np.ndarray:
        """Complex branch current of a V, E, H or L element [A]."""
        return self[Probe("i", (element,))]

    def _outputs(self, probes) -> list[Probe]:
        if probes:
            return [_probe(p) for p in probes]
        if self.x is None:
            return [Probe.from_text(t) for t in self.values]
        return _all_unknowns(self.system)

    def to_dict(self, probes: Sequence[Probe | str] | None = None) -> dict:
        """``{"freq": [Hz...], "<probe>": [[re, im], ...]}`` (default: every computed output)."""
        return {"freq": self.freqs.tolist(),
                **{p.text: pairs(self[p]) for p in self._outputs(probes)}}

    def to_csv(self, path: str | os.PathLike, probes: Sequence[Probe | str] | None = None) -> None:
        """``freq,<out>.re,<out>.im,...`` with one row per frequency."""
        header, cols = ["freq"], [self.freqs]
        for p in self._outputs(probes):
            v = self[p]
            header += [f"{p.text}.re", f"{p.text}.im"]
            cols += [np.real(v), np.imag(v)]
        write_csv_atomic(path, header, cols)

    def plot(self, probes: Sequence[Probe | str] | None = None, ax=None):
        """Bode magnitude/phase plot (matplotlib, imported lazily)."""
        from .plotting import plot_ac
        return plot_ac(self, self._outputs(probes), ax=ax)


@dataclass(frozen=True, eq=False)
class OpResult:
    """DC operating point: ``x`` [V, A] for the sources' DC values.

    ``notes`` are the fallbacks a nonlinear circuit's Newton needed (gmin or source
    stepping), as ngspice reports them; ``iterations`` its Newton iterations (0: linear).
    """

    x: np.ndarray
    system: MnaSystem = field(repr=False)
    notes: tuple[str, ...] = ()
    iterations: int = 0

    def __getitem__(self, probe: Probe | str) -> float:
        p = _probe(probe)
        return float(self.system.output_matrix([p])[0] @ self.x)

    def voltage(self, node: str, ref: str = "0") -> float:
        return self[Probe("v", (node, ref))]

    def current(self, element: str) -> float:
        return self[Probe("i", (element,))]

    def to_dict(self) -> dict:
        """``{"v(node)": V, ..., "i(X)": A, ...}``: every node voltage and branch current."""
        return {p.text: self[p] for p in _all_unknowns(self.system)}

    def to_csv(self, path: str | os.PathLike) -> None:
        """``name,value`` [V or A], one row per unknown."""
        d = self.to_dict()
        write_csv_atomic(path, ["name", "value"], [list(d), list(d.values())])

    def plot(self, ax=None):
        """Node voltages [V] as bars (matplotlib, lazily)."""
        from .plotting import plot_op
        return plot_op(self, ax=ax)


@dataclass(frozen=True, eq=False)
class TranResult:
    """Waveforms of a transient run.

    Attributes
    ----------
    time : ndarray (K,)
        Output times [s]: ``tstart + k·tstep`` up to ``tstop``.
    values : dict
        Probe text (``"v(out)"``) → samples [V or A].
    inputs : ndarray (K, m)
        Source values at the output times.
    method : str
        How the run was integrated: ``exact``, ``trap``, ``gear2`` or ``trbdf2``; a
        nonlinear circuit's (:mod:`analog.nonlinear.tran`) ``trap`` or ``gear``.
    stats : dict
        Step counts of a variable-step run (``steps``, ``rejected``, ``newton_failures``).
    """

    time: np.ndarray
    values: dict[str, np.ndarray]
    inputs: np.ndarray
    system: MnaSystem = field(repr=False)
    method: str = "exact"
    stats: dict = field(default_factory=dict, repr=False)

    def __getitem__(self, probe: Probe | str) -> np.ndarray:
        return self.values[_probe(probe).text]

    def to_dict(self, probes: Sequence[Probe | str] | None = None) -> dict:
        """``{"time": [s...], "<probe>": [...]}`` [V or A]."""
        names = [_probe(p).text for p in probes] if probes else list(self.values)
        return {"time": self.time.tolist(), **{n: self.values[n].tolist() for n in names}}

    def to_csv(self, path: str | os.PathLike, probes: Sequence[Probe | str] | None = None) -> None:
        """``time,<out>,...`` with one row per output time."""
        names = [_probe(p).text for p in probes] if probes else list(self.values)
        write_csv_atomic(path, ["time"] + names, [self.time] + [self.values[n] for n in names])

    def plot(self, probes: Sequence[Probe | str] | None = None, ax=None):
        from .plotting import plot_tran
        names = [_probe(p).text for p in probes] if probes else list(self.values)
        return plot_tran(self, names, ax=ax)


def default_probes(system: MnaSystem, analysis: str) -> list[Probe]:
    """The ``.print`` outputs for ``analysis``, else every node voltage."""
    probes = [p for spec in system.netlist.prints if spec.analysis == analysis
              for p in spec.outputs]
    return probes or [Probe("v", (n,)) for n in system.nodes]


def tran_spec(system: MnaSystem, spec: TranSpec | None) -> TranSpec:
    """``spec``, else the netlist's first ``.tran`` card (both transients read it here)."""
    if spec is not None:
        return spec
    specs = [a for a in system.netlist.analyses if isinstance(a, TranSpec)]
    if not specs:
        raise AnalysisError("no .tran card in the netlist and no TranSpec given")
    return specs[0]
