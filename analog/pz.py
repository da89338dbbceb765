"""Pole-zero analysis (``.pz``) of linear circuits, from the exact descriptor system.

For the transfer ``H(s) = (v(n3) − v(n4)) / input`` with the input a voltage across the
port (n1, n2) (``vol``) or a current into it (``cur``), with every independent source set
to zero (V shorted, I opened):

* the **poles** are the natural frequencies of that circuit: the finite generalised
  eigenvalues of ``(−G, C)``, from the state-space reduction
  (:func:`analog.statespace.state_space`, which separates finite from infinite modes
  relative to the circuit's own time scale);
* the **zeros** are the finite roots of ``det [[G + sC, −b], [cᵀ, 0]] = 0`` (the
  Rosenbrock pencil of the descriptor system), with the same equilibration and
  finite/infinite rule.

Both are in rad/s (s-plane), as ngspice reports them.  For ``vol`` the port is driven
by a voltage source: the deck's own source across it, else a 0 V source added for the
analysis.  A mode that the input cannot reach or the output cannot see is a pole and a
zero at once (its factors cancel in H); both lists keep it, as ngspice's determinant
method does.
"""
from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from circuits import CurrentSource, Netlist, PzSpec, VoltageSource

from .errors import SingularCircuitError
from .mna import MnaSystem, assemble
from .results import write_csv_atomic
from .statespace import FINITE_TOL, _equilibrate, _time_scale, state_space


@dataclass(frozen=True, eq=False)
class PzResult:
    """Poles and zeros [rad/s] of one ``.pz`` card (complex, sorted by modulus)."""

    spec: PzSpec
    poles: np.ndarray
    zeros: np.ndarray
    system: MnaSystem = field(repr=False)

    def to_dict(self) -> dict:
        """``{"poles": [[re, im], ...], "zeros": [...]}`` [rad/s]."""
        return {k: [[float(z.real), float(z.imag)] for z in v]
                for k, v in (("poles", self.poles), ("zeros", self.zeros))}

    def to_csv(self, path: str | os.PathLike) -> None:
        """``kind,re,im`` [rad/s], one row per pole or zero."""
        kinds = ["pole"] * len(self.poles) + ["zero"] * len(self.zeros)
        values = np.concatenate([self.poles, self.zeros]).astype(complex)
        write_csv_atomic(path, ["kind", "re", "im"], [kinds, list(values.real), list(values.imag)])

    def plot(self, ax=None):
        """Pole-zero map in the s-plane [rad/s] (matplotlib, lazily)."""
        from .plotting import plot_pz
        return plot_pz(self, ax=ax)


def _port_system(netlist: Netlist, spec: PzSpec) -> tuple[MnaSystem, str]:
    """The netlist with the analysis's input source (the deck's own, or one added)."""
    port = {spec.in_p, spec.in_n}
    want = VoltageSource if spec.input == "vol" else CurrentSource
    for e in netlist.elements:
        if isinstance(e, want) and set(e.nodes) == port:
            return assemble(netlist), e.name
    name = "vpz_input" if spec.input == "vol" else "ipz_input"
    nodes = (spec.in_p, spec.in_n) if spec.input == "vol" else (spec.in_n, spec.in_p)
    extra = want(name=name, nodes=nodes, dc=0.0, ac_mag=1.0)
    return assemble(dataclasses.replace(netlist, elements=netlist.elements + (extra,))), name


def _finite_eigvals(A: np.ndarray, E: np.ndarray) -> np.ndarray:
    """Finite generalised eigenvalues of ``A − λE`` on the equilibrated, time-scaled pencil."""
    if A.shape[0] == 0:
        return np.zeros(0, dtype=complex)
    r, c = _equilibrate(A, E)
    As, Es = r[:, None] * A * c[None, :], r[:, None] * E * c[None, :]
    gamma = _time_scale(As, Es)
    w = sla.eigvals(As, gamma * Es, homogeneous_eigvals=True)
    alpha, beta = w[0], w[1]
    if np.any((np.abs(alpha) <= 1e-13 * np.abs(As).max(initial=0.0))
              & (np.abs(beta) <= 1e-13 * gamma * np.abs(Es).max(initial=0.0))):
        raise SingularCircuitError("pole-zero analysis: the transfer is identically zero or "
                                   "undetermined (the output does not depend on the input)")
    finite = np.abs(beta) > FINITE_TOL * np.abs(alpha)
    return gamma * alpha[finite] / beta[finite]


def _sorted(z: np.ndarray) -> np.ndarray:
    z = np.asarray(z, dtype=complex)
    # a real circuit's roots come in conjugate pairs: clean the rounding of real and of
    # imaginary ones (parts below 1e-12 of the modulus)
    tiny = 1e-12 * np.abs(z)
    z = np.where(np.abs(z.imag) <= tiny, 0.0, z.imag) * 1j + np.where(np.abs(z.real) <= tiny, 0.0,
                                                                          z.real)
    return z[np.lexsort((z.imag, np.abs(z)))]


def pz(circuit: Netlist, spec: PzSpec | None = None) -> PzResult:
    """Poles and zeros [rad/s] of a ``.pz`` card (default: the netlist's first).

    Raises
    ------
    SingularCircuitError
        When the circuit is singular, or the output does not depend on the input.
    """
    if spec is None:
        specs = [a for a in circuit.analyses if isinstance(a, PzSpec)]
        if not specs:
            raise ValueError("no .pz card in the netlist and no PzSpec given")
        spec = specs[0]
    system, source = _port_system(circuit, spec)
    G, C = system.dense()
    poles = np.zeros(0, dtype=complex)
    zeros = np.zeros(0, dtype=complex)
    if spec.which in ("pol", "pz"):
        poles = np.linalg.eigvals(state_space(system).A).astype(complex)
    if spec.which in ("zer", "pz"):
        b = system.B[:, system.inputs.index(source)]
        c = np.zeros(system.size)
        for node, sign in ((spec.out_p, 1.0), (spec.out_n, -1.0)):
            row = system.node_row(node)
            if row is not None:
                c[row] += sign
        n = system.size
        A = np.zeros((n + 1, n + 1))
        E = np.zeros((n + 1, n + 1))
        A[:n, :n], A[:n, n], A[n, :n] = -G, b, -c
        E[:n, :n] = C
        zeros = _finite_eigvals(A, E)
    return PzResult(spec, _sorted(poles), _sorted(zeros), system)
