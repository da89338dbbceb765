"""S-parameter analysis (``.sp``, ngspice 39): the ports' Y, Z and S matrices over frequency.

Ports are the voltage sources with ``portnum k`` (reference impedance ``z0_k`` [Ω]).

* ``Y`` [S] is the short-circuit admittance matrix of the network at the port terminals:
  port j driven by 1 V, the other ports at 0 V (their ``z0`` left out), every other
  independent source zero; ``Y[k, j]`` is the current into the network at port k.
* ``Z = Y⁻¹`` [Ω] where Y is regular, NaN where it is not (a series element between
  two ports).
* ``S = F (I − Z0·Y)(I + Z0·Y)⁻¹ F⁻¹`` with ``Z0 = diag(z0)`` and ``F = diag(1/(2√z0))``:
  power-wave S-parameters, which for equal real ``z0`` are ``(Z − z0)(Z + z0)⁻¹``.

ngspice 39 writes them as ``S_k_j``, ``Y_k_j``, ``Z_k_j`` (port k, driven port j).
"""
from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field

import numpy as np

from circuits import Netlist, SpSpec, VoltageSource

from .ac import solve_ac
from .errors import SingularCircuitError
from .mna import MnaSystem, assemble, require_linear
from .results import write_csv_atomic
from .sweep import reltol_of, sweep_frequencies


@dataclass(frozen=True, eq=False)
class SpResult:
    """``S``, ``Y`` [S] and ``Z`` [Ω], each (F, P, P) complex, at ``freqs`` [Hz]."""

    freqs: np.ndarray
    ports: tuple[str, ...]
    z0: np.ndarray
    S: np.ndarray
    Y: np.ndarray
    Z: np.ndarray
    system: MnaSystem = field(repr=False)
    CY: np.ndarray | None = None
    noise: dict[str, np.ndarray] = field(default_factory=dict)

    def vectors(self) -> dict[str, np.ndarray]:
        """``{"S_1_1": ..., "Y_1_2": ..., "Z_2_1": ...}`` as ngspice names them; with the
        noise flag also ``CY_k_j`` [A²/Hz] and, for two ports, ``NF``, ``Sopt``, ``NFmin``
        [dB] and ``Rn`` [Ω] (:mod:`analog.spnoise`)."""
        out = {}
        mats = (("S", self.S), ("Y", self.Y), ("Z", self.Z))
        for name, M in mats + ((("CY", self.CY),) if self.CY is not None else ()):
            for k in range(len(self.ports)):
                for j in range(len(self.ports)):
                    out[f"{name}_{k + 1}_{j + 1}"] = M[:, k, j]
        return {**out, **self.noise}

    def to_dict(self) -> dict:
        """``{"freq", "ports", "z0", "S_1_1": [[re, im], ...], ...}`` (Y [S], Z [Ω])."""
        return {"freq": self.freqs.tolist(), "ports": list(self.ports), "z0": self.z0.tolist(),
                **{n: [[float(z.real), float(z.imag)] for z in v] for n, v in self.vectors().items()}}

    def plot(self, ax=None):
        """|S_kj| [dB] against frequency [Hz] (matplotlib, lazily)."""
        from .plotting import plot_sp
        return plot_sp(self, ax=ax)

    def to_csv(self, path: str | os.PathLike) -> None:
        """``freq,S_1_1.re,S_1_1.im,...`` then Y [S] and Z [Ω]."""
        header, cols = ["freq"], [self.freqs]
        for n, v in self.vectors().items():
            header += [f"{n}.re", f"{n}.im"]
            cols += [v.real, v.imag]
        write_csv_atomic(path, header, cols)


def sp(circuit: Netlist, spec: SpSpec | None = None) -> SpResult:
    """S-, Y- and Z-parameters of the netlist's ports (default: its first ``.sp`` card)."""
    require_linear(circuit, "sp", "S-parameters are computed on the linear circuit only; "
                   ".ac runs about the operating point")
    if spec is None:
        specs = [a for a in circuit.analyses if isinstance(a, SpSpec)]
        if not specs:
            raise ValueError("no .sp card in the netlist and no SpSpec given")
        spec = specs[0]
    ports = sorted((e for e in circuit.elements if getattr(e, "portnum", None) is not None),
                   key=lambda e: e.portnum)
    if not ports:
        raise ValueError(".sp needs ports: voltage sources with 'portnum N'")
    # the network at the port terminals: the ports as plain (ideal) voltage sources
    plain = tuple(dataclasses.replace(e, portnum=None) if isinstance(e, VoltageSource)
                  and e.portnum is not None else e for e in circuit.elements)
    system = assemble(dataclasses.replace(circuit, elements=plain))
    freqs = sweep_frequencies(spec.sweep, spec.points, spec.fstart, spec.fstop, "ac",
                              reltol_of(circuit))
    cols = [system.inputs.index(e.name) for e in ports]
    rows = [system.branch_row(e.name) for e in ports]
    x = solve_ac(system, freqs, system.B[:, cols].astype(complex))  # (F, n, P)
    # i(V) flows into the source's + terminal from the circuit: the network takes −i
    Y = -x[:, rows, :]
    z0 = np.array([e.z0 for e in ports], dtype=float)
    eye = np.eye(len(ports))
    ZY = z0[None, :, None] * Y
    try:
        S = np.linalg.solve(np.swapaxes(eye + ZY, 1, 2), np.swapaxes(eye - ZY, 1, 2))
    except np.linalg.LinAlgError:
        raise SingularCircuitError(".sp: I + Z0·Y is singular (a port with a negative "
                                   "resistance of exactly z0)") from None
    S = np.swapaxes(S, 1, 2)  # (I − Z0Y)(I + Z0Y)⁻¹
    # Z = Y⁻¹ exists only where Y is regular (a series element between two ports has
    # none: ngspice 39 crashes on it); elsewhere Z is NaN
    Z = np.full_like(Y, np.nan)
    regular = np.linalg.cond(Y) < 1.0 / (len(ports) * np.finfo(float).eps)
    if np.any(regular):
        Z[regular] = np.linalg.inv(Y[regular])
    f = 1.0 / (2.0 * np.sqrt(z0))
    S = f[None, :, None] * S / f[None, None, :]
    cy, extra = None, {}
    if spec.noise:
        from .spnoise import correlation, two_port
        cy = correlation(system, freqs, rows)
        if len(ports) == 2:
            extra = two_port(cy, Y, 1.0 / z0[0], circuit)
    return SpResult(freqs, tuple(e.name for e in ports), z0, S, Y, Z, system, cy, extra)
