"""``.tf OUT SRC``: the DC transfer function, as ngspice 39's transfer function analysis.

On the DC circuit (capacitors open, inductors shorted), with every independent source set
to zero but a unit one at SRC:

* ``transfer_function`` = OUT (``v(a,b)`` [V] or ``i(Vx)`` [A]) per unit SRC [V or A];
* ``<src>#input_impedance`` [Ω]: for a current source ``v(n−) − v(n+)`` under its unit
  current; for a voltage source ``−1/i(SRC)`` (``1e20`` when ``|i| < 1e-20``);
* the output impedance [Ω], ``output_impedance_at_v(a,b)``: the voltage across (a, b)
  for a unit current into a; for ``i(Vx)``, ``vx#output_impedance``: ``1/max(1e-20, i)``
  with ``i`` the current into Vx's + terminal under a unit Vx, which ngspice 39 writes as
  1e20 whenever that current is negative (a passive load always) — followed here, as
  checked live; the input impedance when Vx is SRC.

The names are ngspice's (tfanal.c): lower case in its printout, mixed case in its rawfile
(``v(Transfer_function)``, ``v(v1#Input_impedance)``, ``v(output_impedance_at_V(d))``).
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from circuits import Netlist
from circuits.dotcards_dc import TfSpec

from .mna import MnaSystem, assemble, is_nonlinear
from .op import solve_dc
from .results import write_csv_atomic

#: ngspice's stand-in for an infinite impedance, and the smallest current it divides by.
INFINITE_OHMS = 1e20
TINY_CURRENT = 1e-20


@dataclass(frozen=True, eq=False)
class TfResult:
    """The three numbers of ``.tf``: the DC gain [V/V, A/A, V/A or A/V] and the input and
    output impedances [Ω]; ``names`` are ngspice's, in the same order."""

    transfer: float
    input_impedance: float
    output_impedance: float
    names: tuple[str, str, str]
    raw_names: tuple[str, str, str] = field(repr=False)

    def values(self) -> tuple[float, float, float]:
        return self.transfer, self.input_impedance, self.output_impedance

    def to_dict(self) -> dict:
        """``{"transfer_function": ..., "<src>#input_impedance": Ω, "output_impedance_…": Ω}``."""
        return dict(zip(self.names, self.values()))

    def to_csv(self, path: str | os.PathLike) -> None:
        """``name,value``, one row each (ngspice's lower-case names)."""
        write_csv_atomic(path, ["name", "value"], [list(self.names), list(self.values())])

    def plot(self, ax=None):
        """The three values as bars (matplotlib, lazily)."""
        from .plotting import axes

        ax = axes(ax)
        ax.bar(list(self.names), list(self.values()))
        ax.set_yscale("symlog")
        ax.grid(True, axis="y", alpha=0.3)
        return ax

    def lines(self) -> list[str]:
        """ngspice 39's printout: transfer function first, then the impedances by name."""
        rows = [(self.names[0], self.transfer)] + sorted(zip(self.names[1:], self.values()[1:]))
        return ["Transfer function information:"] + [f"{n} = {v:e}" for n, v in rows]


def tf(circuit: Netlist | MnaSystem, spec: TfSpec | None = None) -> TfResult:
    """The ``.tf`` analysis (default: the netlist's first ``.tf`` card).

    Raises
    ------
    SingularCircuitError
        The DC circuit has no solution for a unit input or output current.
    """
    system = circuit if isinstance(circuit, MnaSystem) else assemble(circuit)
    if system.operating_point is None and is_nonlinear(system.netlist):
        # the small-signal transfer about the operating point (ngspice's .tf)
        from .nonlinear.op import small_signal
        system = small_signal(system)[0]
    if spec is None:
        spec = next((a for a in system.netlist.analyses if isinstance(a, TfSpec)), None)
        if spec is None:
            raise ValueError("no .tf card in the netlist and no TfSpec given")
    src = system.source(spec.source)
    j = [s.lower() for s in system.inputs].index(src.key)
    x = solve_dc(system, system.B[:, j].copy(), "tf")
    out = spec.output
    row = system.output_matrix([out])[0]
    transfer = float(row @ x)
    if src.letter == "i":
        a, b = (system.node_row(n) for n in src.nodes)
        zin = (x[b] if b is not None else 0.0) - (x[a] if a is not None else 0.0)
    else:
        i = x[system.branch_row(src.name)]
        zin = INFINITE_OHMS if abs(i) < TINY_CURRENT else -1.0 / i
    if out.quantity == "i" and out.args[0] == src.key:
        zout = zin
    elif out.quantity == "i":
        k = system.branch_row(out.args[0])
        rhs = np.zeros(system.size)
        rhs[k] = 1.0
        zout = 1.0 / max(TINY_CURRENT, solve_dc(system, rhs, "tf")[k])
    else:
        # a unit current into a and out of b: -row is its right-hand side (ngspice draws it
        # out of a and reads v(b) − v(a): the same number)
        zout = float(row @ solve_dc(system, row.copy(), "tf"))
    name = src.name.lower()
    if out.quantity == "i":
        names = ("transfer_function", f"{name}#input_impedance",
                 f"{out.args[0]}#output_impedance")
        raw = ("Transfer_function", f"{name}#Input_impedance", f"{out.args[0]}#Output_impedance")
    else:
        at = ",".join(out.args)
        names = ("transfer_function", f"{name}#input_impedance", f"output_impedance_at_v({at})")
        raw = ("Transfer_function", f"{name}#Input_impedance", f"output_impedance_at_V({at})")
    return TfResult(transfer, float(zin), float(zout), names, raw)


def tf_plot(result: TfResult):
    """The rawfile plot "Transfer Function" as ngspice 39 writes it: one point, no scale,
    each value a ``voltage`` vector ``v(<name>)`` in ngspice's mixed case."""
    from .rawfile import Plot

    return Plot.of("Transfer Function", tuple((f"v({n})", "voltage", np.array([v]))
                                              for n, v in zip(result.raw_names, result.values())))
