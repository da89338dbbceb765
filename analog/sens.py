"""Sensitivity analysis (``.sens``): exact derivatives of one output with respect to every
element value, at DC or over an AC sweep, by the adjoint method.

With ``M = G`` (DC) or ``M = G + jωC`` (AC), ``M x = B u`` and the output ``y = cᵀx``, the
adjoint ``Mᵀ λ = c`` gives for an element value p

    ∂y/∂p = −λᵀ (∂G/∂p + jω ∂C/∂p) x,        ∂y/∂u_j = λᵀ B e_j  (a source's value).

The matrix derivatives come from the element's own stamp, evaluated at a complex-step
value ``p + i·h`` (exact to rounding for any analytic stamp, ``1/R`` included), so no
element kind is special-cased.  As in ngspice, an inductance is varied with the mutual
inductance ``M = k·√(L1·L2)`` of its couplings held at its value.  Parameters are named as ngspice 39 names
them: ``r1`` [V/Ω or A/Ω], ``c1``, ``l1`` (AC only), ``e1_gain`` (E, F, G, H) and
``v1``/``i1`` (a source's DC value: zero for an AC output) and, in an AC sweep,
``v1_acmag`` (its AC magnitude).  ngspice also lists
derivatives with respect to device multipliers and geometry (``r1_m``, ``r1_scale``, …),
which are not reported here.  ngspice computes its values by perturbation (DC: ~1e-6
relative); these are exact.  ngspice 39's AC sensitivities agree at the sweep's first
frequency only: beyond it they drift (a resistor's derivative becomes 0), while these
match central differences of the AC solution at every frequency.
"""
from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field

import numpy as np

from circuits import Netlist, SensSpec
from circuits import elements as el
from circuits.tline import TransmissionLine

from .defaults import COMPLEX_STEP
from .errors import SingularCircuitError
from .mna import MnaStamper, MnaSystem, assemble, require_linear, small_signal_system
from .results import write_csv_atomic
from .sweep import reltol_of, sweep_frequencies


@dataclass(frozen=True, eq=False)
class SensResult:
    """Derivatives of ``spec.output`` by parameter.

    Attributes
    ----------
    names : tuple of str
        ngspice's parameter names, in netlist order.
    values : ndarray
        (P,) real at DC, or (F, P) complex over ``freqs`` [output unit per parameter unit].
    freqs : ndarray or None
        The AC sweep [Hz], ``None`` at DC.
    """

    spec: SensSpec
    names: tuple[str, ...]
    values: np.ndarray
    freqs: np.ndarray | None = None
    system: MnaSystem = field(default=None, repr=False)

    def __getitem__(self, name: str) -> np.ndarray | float:
        k = self.names.index(name.lower())
        return self.values[k] if self.freqs is None else self.values[:, k]

    def to_dict(self) -> dict:
        """DC: ``{name: derivative}``; AC: ``{"freq": [Hz], name: [[re, im], ...]}``."""
        if self.freqs is None:
            return {n: float(v) for n, v in zip(self.names, self.values)}
        return {"freq": self.freqs.tolist(),
                **{n: [[float(z.real), float(z.imag)] for z in self.values[:, k]]
                   for k, n in enumerate(self.names)}}

    def plot(self, ax=None):
        """DC: a bar per parameter; AC: |derivative| against frequency (matplotlib, lazily)."""
        from .plotting import plot_sens
        return plot_sens(self, ax=ax)

    def to_csv(self, path: str | os.PathLike) -> None:
        """DC: ``name,value``; AC: ``freq,<name>.re,<name>.im,...``."""
        if self.freqs is None:
            write_csv_atomic(path, ["name", "value"], [list(self.names), list(self.values)])
            return
        header, cols = ["freq"], [self.freqs]
        for k, n in enumerate(self.names):
            header += [f"{n}.re", f"{n}.im"]
            cols += [self.values[:, k].real, self.values[:, k].imag]
        write_csv_atomic(path, header, cols)


def _parameters(netlist: Netlist, ac: bool) -> list[tuple[str, el.Element]]:
    """The parameters ngspice 39 reports: L and C values only in an AC sweep (at DC their
    derivatives are zero and ngspice omits them)."""
    out = []
    for e in netlist.elements:
        if isinstance(e, el.Resistor) or (ac and isinstance(e, (el.Capacitor, el.Inductor))):
            out.append((e.name.lower(), e))
        elif isinstance(e, (el.VCVS, el.VCCS, el.CCCS, el.CCVS)):
            out.append((f"{e.name.lower()}_gain", e))
        elif isinstance(e, TransmissionLine):  # ngspice 39 lists <T>_z0 (no TD), DC and AC
            out.append((f"{e.name.lower()}_z0", e))
        elif isinstance(e, el.Source) and not hasattr(e, "terms"):  # not VALUE/POLY sources
            out.append((e.name.lower(), e))
            if ac:  # and its AC magnitude, as ngspice's <name>_acmag
                out.append((f"{e.name.lower()}_acmag", e))
    return out


def _stamp_derivative(system: MnaSystem, e: el.Element, small_signal: bool
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(rows, cols, ∂G/∂p, ∂C/∂p)`` entries of element ``e``'s value p, by a complex
    step: only the few entries of the element's own stamp (not an n×n matrix per
    parameter)."""
    h = COMPLEX_STEP * max(abs(e.value), 1e-300)
    # only the element's own stamp moves: a coupling keeps its mutual inductance (as ngspice)
    st = MnaStamper(system.nodes, system.branches, system.inputs, small_signal, system.temp,
                    system.tnom)
    dataclasses.replace(e, value=e.value + 1j * h).stamp(st)
    entries = [(r, c, np.imag(v) / h, 0.0) for r, c, v in st.g]
    entries += [(r, c, 0.0, np.imag(v) / h) for r, c, v in st.c]
    if not entries:
        return np.zeros(0, int), np.zeros(0, int), np.zeros(0), np.zeros(0)
    r, c, dg, dc = (np.array(col) for col in zip(*entries))
    return r.astype(int), c.astype(int), dg.astype(float), dc.astype(float)


def _bilinear(lam: np.ndarray, d: tuple, x: np.ndarray, w: float = 0.0) -> complex:
    """``λᵀ (∂G/∂p + jω ∂C/∂p) x`` from the stamp's entries."""
    r, c, dg, dc = d
    return np.sum(lam[r] * (dg + 1j * w * dc) * x[c]) if w else np.sum(lam[r] * dg * x[c])


def sens(circuit: Netlist, spec: SensSpec | None = None) -> SensResult:
    """Exact sensitivities of a ``.sens`` card (default: the netlist's first)."""
    require_linear(circuit, "sens", "the derivatives of device models by their parameters "
                   "are not implemented")
    if spec is None:
        specs = [a for a in circuit.analyses if isinstance(a, SensSpec)]
        if not specs:
            raise ValueError("no .sens card in the netlist and no SensSpec given")
        spec = specs[0]
    ac = spec.sweep is not None
    system = assemble(circuit, sparse=False)
    if ac:
        system = small_signal_system(system)
    G, C = system.dense()
    c = system.output_matrix([spec.output])[0]
    params = _parameters(circuit, ac)
    derivs = {name: _stamp_derivative(system, e, ac) for name, e in params
              if not isinstance(e, (el.Source, TransmissionLine))}
    if not ac:
        from .op import solve_dc
        x = solve_dc(system, system.B @ system.dc_vector(), "op")
        try:
            lam = np.linalg.solve(G.T, c)
        except np.linalg.LinAlgError:
            raise SingularCircuitError(".sens: the DC matrix is singular (a node without a DC "
                                       "path, or a loop of inductors): no DC sensitivity") from None
        # a T line's DC form is a lossless wire, whatever its Z0: 0 exactly.  (ngspice 39
        # prints a t1_z0 of −10⁶ times the derivative of its own DC solution, which moves
        # with Z0 only through its gmin terms: 4e-15 V/Ω in tests/test_tline_tran.py)
        values = np.array([lam @ system.B[:, system.inputs.index(e.name)] if isinstance(e, el.Source)
                           else 0.0 if isinstance(e, TransmissionLine)
                           else -_bilinear(lam, derivs[name], x) for name, e in params])
        return SensResult(spec, tuple(n for n, _ in params), values, None, system)
    freqs = sweep_frequencies(spec.sweep, spec.points, spec.fstart, spec.fstop, "ac",
                              reltol_of(circuit))
    u = system.ac_vector()
    from .tline import add_ac, lines, z0_sensitivity
    lines_ = lines(system)
    values = np.empty((len(freqs), len(params)), dtype=complex)
    for f_i, f in enumerate(freqs):
        w = 2 * np.pi * f
        M = G + 1j * w * C
        if lines_:  # T lines: their chain matrix at this frequency (analog.tline)
            add_ac(system, np.array([w]), M[None])
        try:
            x = np.linalg.solve(M, system.B @ u)
            lam = np.linalg.solve(M.T, c.astype(complex))
        except np.linalg.LinAlgError:
            raise SingularCircuitError(f".sens: G + jωC is singular at {f:g} Hz") from None
        for k, (name, e) in enumerate(params):
            if isinstance(e, el.Source):
                if name.endswith("_acmag"):  # ∂/∂mag of the phasor mag·e^{jφ}
                    j = system.inputs.index(e.name)
                    values[f_i, k] = lam @ system.B[:, j] * np.exp(1j * np.deg2rad(e.ac_phase))
                else:
                    values[f_i, k] = 0.0  # its DC value does not move a small-signal output
            elif isinstance(e, TransmissionLine):
                values[f_i, k] = z0_sensitivity(system, e, w, lam, x)
            else:
                values[f_i, k] = -_bilinear(lam, derivs[name], x, w)
    return SensResult(spec, tuple(n for n, _ in params), values, freqs, system)
