"""``.dc``: the DC transfer characteristic, an exact linear solve at every sweep point.

The swept variable is an independent source's DC value, a resistor's resistance (its
nominal value: ``tc1``/``tc2``/``m`` still apply, as ngspice 39 does, checked live), the
circuit temperature ``TEMP`` [°C] or a global ``.param`` (the netlist re-evaluated at each
value).  A source sweep changes only the right-hand side: the circuit is solved once for
the other sources and once per swept source, and every point is the exact superposition.
A resistor, ``TEMP`` or ``.param`` value changes a few stamps: one factorisation of the
nominal circuit and a low-rank (Woodbury, for one resistor Sherman–Morrison) update per
value (:mod:`analog.dc_update`); a ``.param`` that reaches more than element values
re-parses the netlist at each value.

The points of ``start stop incr`` are ngspice's (dctrcurv.c): the value is *accumulated*,
``v += incr``, and counts while it is at most :data:`~circuits.dotcards_dc.END_TOLERANCE`
beyond ``stop`` (absolute, in the sweep's unit), so ``.dc V1 0 0.3 0.1`` ends at
0.30000000000000004 and ``.dc I1 0 1p 0.1p`` at 1.2 pA (both checked live).
"""
from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field

import numpy as np

from circuits import Netlist, Probe
from circuits.dotcards_dc import END_TOLERANCE, DcSpec, DcSweep

from .mna import MnaSystem, assemble, is_nonlinear
from .op import solve_dc
from .results import _all_unknowns, _probe, write_csv_atomic
from .sweep import reltol_of, sweep_frequencies


def sweep_values(sweep: DcSweep, reltol: float = 1e-3) -> np.ndarray:
    """The values of one sweep, in ngspice's order [V, A, Ω, °C or the parameter's unit].

    ``lin|dec|oct`` (a form ngspice 39 refuses) take the points of the same ``.noise``
    frequency sweep (:func:`analog.sweep.sweep_frequencies`, unstretched, with
    ``reltol``)."""
    if sweep.form == "list":
        return np.array(sweep.values, dtype=float)
    if sweep.form != "step":
        return sweep_frequencies(sweep.form, int(sweep.incr), sweep.start, sweep.stop,
                                 "noise", reltol)
    sign = 1.0 if sweep.incr >= 0 else -1.0  # C's SIGN(1.0, incr)
    out = []
    v = sweep.start
    while v * sign - sign * sweep.stop <= END_TOLERANCE:
        out.append(v)
        v += sweep.incr
    return np.array(out)


@dataclass(frozen=True, eq=False)
class DcResult:
    """The DC transfer characteristic.

    Attributes
    ----------
    sweep : ndarray (P,)
        The first (inner) sweep's value at each point, repeated for each value of the
        second sweep as ngspice's scale [V, A, Ω, °C or the parameter's unit].
    outer : ndarray (P,) or None
        The second (outer) sweep's value at each point.
    x : ndarray (P, n)
        MNA unknowns at each point [V, A].
    scale : str
        ngspice's name of the scale: ``v-sweep``, ``i-sweep``, ``res-sweep``, ``temp-sweep``
        (``param-sweep`` for a ``.param``).
    system : MnaSystem
        The circuit at its own values (the rows of ``x``).
    fresh : tuple of int
        The values of a resistor, ``TEMP`` or ``.param`` sweep (indices into their distinct
        values, in sweep order) ill-conditioned for the low-rank update of the nominal
        factorisation, and so solved by a fresh one (:mod:`analog.dc_update`).
    notes : tuple of str
        A nonlinear circuit's points that needed gmin or source stepping, and how.
    """

    sweep: np.ndarray
    outer: np.ndarray | None
    x: np.ndarray
    scale: str
    system: MnaSystem = field(repr=False)
    fresh: tuple[int, ...] = ()
    notes: tuple[str, ...] = ()

    def __getitem__(self, probe: Probe | str) -> np.ndarray:
        """``v(a)``, ``v(a,b)`` or ``i(X)`` at every point (real float64 [V or A])."""
        p = _probe(probe)
        if p.quantity == "expr":  # a .print expression output (analog.outputs)
            from .outputs import evaluate
            return evaluate(p, self.__getitem__,
                            {q.name: q.value for q in self.system.netlist.params})
        if p.modifier:
            raise KeyError(f"{p.text}: a DC sweep is real, no magnitude/phase modifiers")
        return self.x @ self.system.output_matrix([p])[0]

    def _outputs(self, probes) -> list[Probe]:
        return [_probe(p) for p in probes] if probes else _all_unknowns(self.system)

    def to_dict(self, probes=None) -> dict:
        """``{scale: [...], "<probe>": [...]}`` (default: every node voltage and branch
        current), and ``"outer"`` for a nested sweep."""
        out = {self.scale: self.sweep.tolist()}
        if self.outer is not None:
            out["outer"] = self.outer.tolist()
        return out | {p.text: self[p].tolist() for p in self._outputs(probes)}

    def to_csv(self, path: str | os.PathLike, probes=None) -> None:
        """``<scale>,<out>,...`` one row per point (the scale named as ngspice names it)."""
        outs = self._outputs(probes)
        write_csv_atomic(path, [self.scale, *(p.text for p in outs)],
                         [self.sweep, *(self[p] for p in outs)])

    def plot(self, probes=None, ax=None):
        """Each output against the inner sweep, one line per outer value (matplotlib)."""
        from .plotting import axes

        ax = axes(ax)
        groups = [np.arange(len(self.sweep))] if self.outer is None else [
            np.flatnonzero(self.outer == v) for v in dict.fromkeys(self.outer.tolist())]
        for p in self._outputs(probes):
            y = self[p]
            for g in groups:
                tail = "" if self.outer is None else f" @ {self.outer[g[0]]:g}"
                ax.plot(self.sweep[g], y[g], label=p.text + tail)
        ax.set_xlabel(self.scale)
        ax.legend(fontsize="small")
        ax.grid(True, alpha=0.3)
        return ax


def dc(circuit: Netlist | MnaSystem, spec: DcSpec | None = None, *,
       text: str | None = None, kinds=None) -> DcResult:
    """Run a ``.dc`` sweep (default: the netlist's first ``.dc`` card).

    Parameters
    ----------
    circuit : Netlist or MnaSystem
    spec : DcSpec, optional
    text : str, optional
        The netlist text, for a ``.param`` sweep of a netlist parsed from a string (the
        sweep re-parses it at each value; a file is re-read from its path).
    kinds : mapping, optional
        Nonlinear element class → device group builder (default
        :data:`analog.nonlinear.device.KINDS`); a nonlinear circuit is solved by Newton at
        every point, continued from the previous one (:mod:`analog.nonlinear.dc`).

    Raises
    ------
    SingularCircuitError
        A point at which the circuit has no DC solution.
    AnalysisError
        A ``.param`` sweep that cannot re-parse the netlist.
    """
    system = circuit if isinstance(circuit, MnaSystem) else assemble(circuit)
    netlist = system.netlist
    if spec is None:
        spec = next((a for a in netlist.analyses if isinstance(a, DcSpec)), None)
        if spec is None:
            raise ValueError("no .dc card in the netlist and no DcSpec given")
    inner = spec.sweeps[0]
    sweep, outer, columns = sweep_grid(spec, netlist)
    if kinds is not None or is_nonlinear(netlist):
        from .nonlinear.dc import sweep_points
        x, notes = sweep_points(system, spec, sweep, outer, columns,
                                lambda values: _system_at(system, values, text), kinds)
        return DcResult(sweep, outer, x, inner.scale, system, (), notes)
    sources = [k for k, s in enumerate(spec.sweeps) if s.kind in ("v", "i")]
    others = [k for k, s in enumerate(spec.sweeps) if s.kind not in ("v", "i")]
    x = np.empty((len(sweep), system.size))
    configs = np.column_stack([columns[k] for k in others]) if others else np.zeros((len(sweep), 0))
    keys = list(dict.fromkeys(map(tuple, configs.tolist())))
    names = [spec.sweeps[k].name for k in sources]
    changes = None
    if others:
        from .dc_update import DcUpdate, point_changes
        changes = point_changes(system, [spec.sweeps[k] for k in others], keys, text)
    if changes is not None:
        # one factorisation, a low-rank update per point (analog.dc_update)
        update = DcUpdate(system, changes[0], _columns(system, names))
    for n, key in enumerate(keys):
        at = np.flatnonzero((configs == np.array(key)).all(axis=1)) if others else \
            np.arange(len(sweep))
        if changes is not None:
            X = update.solve(*changes[1][n])
        else:
            sysk = _system_at(system, {spec.sweeps[k]: v for k, v in zip(others, key)}, text)
            rhs = _columns(sysk, names)
            X = np.column_stack([solve_dc(sysk, rhs[:, j].copy(), "dc")
                                 for j in range(rhs.shape[1])])
        x[at] = X[:, 0] + sum((columns[k][at][:, None] * X[:, 1 + i][None, :]
                               for i, k in enumerate(sources)), np.zeros((len(at), 1)))
    return DcResult(sweep, outer, x, inner.scale, system,
                    tuple(update.fresh) if changes is not None else ())


def sweep_grid(spec: DcSpec, netlist: Netlist) -> tuple[np.ndarray, np.ndarray | None,
                                                       list[np.ndarray]]:
    """The points of a ``.dc`` card in ngspice's order (the inner sweep fastest): the
    inner values, the outer ones (None for one sweep) and both as the columns by sweep."""
    reltol = reltol_of(netlist)
    vin = sweep_values(spec.sweeps[0], reltol)
    two = len(spec.sweeps) > 1
    vout = sweep_values(spec.sweeps[1], reltol) if two else np.zeros(1)
    sweep = np.tile(vin, len(vout))
    outer = np.repeat(vout, len(vin)) if two else None
    return sweep, outer, [sweep] + ([outer] if two else [])


def _columns(system: MnaSystem, names: list[str]) -> np.ndarray:
    """Right-hand sides (n, 1 + len(names)): every source at its DC value but those of
    ``names`` (zero), then a unit one of each of ``names``: a point is their superposition."""
    u = system.dc_vector()
    index = [[s.lower() for s in system.inputs].index(n) for n in names]
    u[index] = 0.0
    return np.column_stack([system.B @ u] + [system.B[:, j] for j in index])


def _system_at(system: MnaSystem, values: dict[DcSweep, float], text: str | None) -> MnaSystem:
    """The circuit with each resistor, ``TEMP`` and ``.param`` of ``values`` set."""
    if not values:
        return system
    netlist = system.netlist
    for s, v in values.items():
        if s.kind == "param":
            netlist = _reparsed(netlist, s.name, v, text)
    replaced = {s.name: v for s, v in values.items() if s.kind == "r"}
    if replaced:
        netlist = dataclasses.replace(netlist, elements=tuple(
            dataclasses.replace(e, value=replaced[e.key], expr=None) if e.key in replaced else e
            for e in netlist.elements))
    temp = next((v for s, v in values.items() if s.kind == "temp"), None)
    out = assemble(netlist, sparse=system.is_sparse, temp=temp)
    if out.nodes != system.nodes or out.branches != system.branches:
        from .errors import AnalysisError
        raise AnalysisError(".dc: the swept .param changes the circuit's nodes or branches, "
                            "not only values")
    return out


def _reparsed(netlist: Netlist, name: str, value: float, text: str | None) -> Netlist:
    from circuits import parse_file, parse_string

    from .errors import AnalysisError

    # an earlier override (params=) shows as repr(value): the re-parse repeats it
    params = {p.name: p.value for p in netlist.params if p.expr == repr(p.value)}
    params[name] = float(value)
    if text is not None:
        return parse_string(text, path=netlist.path, params=params)
    if netlist.path == "<string>" or not os.path.isfile(netlist.path):
        raise AnalysisError(f".dc {name}: a .param sweep re-parses the netlist; for one "
                            "parsed from a string pass its text: dc(netlist, text=...)")
    return parse_file(netlist.path, params=params)


def dc_plot(result: DcResult):
    """The rawfile plot "DC transfer characteristic" as ngspice 39 writes it: the scale
    ``v(v-sweep)`` [voltage], ``i(i-sweep)`` [current], or ``res-sweep``/``temp-sweep``
    typed by their own names (checked live), then every unknown."""
    from .rawfile import Plot, unknown_vectors

    scale = {"v-sweep": ("v(v-sweep)", "voltage"), "i-sweep": ("i(i-sweep)", "current")}.get(
        result.scale, (result.scale, result.scale))
    return Plot.of("DC transfer characteristic", ((*scale, result.sweep),
                                                  *unknown_vectors(result.system, result.x)))
