"""Small-signal noise analysis (``.noise``): resistor thermal noise, as ngspice.

Each resistor contributes a current noise of one-sided PSD ``4kT/R`` [A²/Hz]
at the circuit temperature T (``.temp``/``.options temp=``, plus the resistor's ``dtemp``;
ngspice's default 27 °C = 300.15 K), R its DC resistance at that temperature.  The output noise PSD is
``Σ_k |Z_k(jω)|²·4kT/R_k`` where ``Z_k`` is the transfer impedance from the
k-th noise current to the output voltage, obtained for all k at once from one
adjoint solve per frequency.  Results are spectral densities as ngspice prints
them: ``onoise`` [V/√Hz] and ``inoise`` referred to the input source [V/√Hz
for a V source, A/√Hz for an I source].
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from circuits import Netlist, NoiseSpec, Probe

from .ac import solve_ac
from .mna import MnaSystem, assemble, require_linear, small_signal_system
from .results import write_csv_atomic
from .sweep import reltol_of, sweep_frequencies


@dataclass(frozen=True, eq=False)
class NoiseResult:
    """Noise spectral densities over frequency.

    Attributes
    ----------
    freqs : ndarray (F,)
        Frequencies [Hz].
    onoise : ndarray (F,)
        Output noise spectral density [V/√Hz].
    inoise : ndarray (F,)
        Input-referred noise spectral density [V/√Hz or A/√Hz].
    gain : ndarray (F,), complex
        Transfer from the input source (unit value) to the output.
    contributions : dict
        Element name → its output noise PSD [V²/Hz].
    """

    freqs: np.ndarray
    onoise: np.ndarray
    inoise: np.ndarray
    gain: np.ndarray
    contributions: dict[str, np.ndarray]
    system: MnaSystem = field(repr=False)

    def to_dict(self) -> dict:
        """``{"freq": [Hz], "onoise": [V/√Hz], "inoise": [V/√Hz or A/√Hz]}``."""
        return {"freq": self.freqs.tolist(), "onoise": self.onoise.tolist(),
                "inoise": self.inoise.tolist()}

    def to_csv(self, path: str | os.PathLike) -> None:
        """``freq,onoise,inoise`` [Hz, V/√Hz, V/√Hz or A/√Hz]."""
        write_csv_atomic(path, ["freq", "onoise", "inoise"], [self.freqs, self.onoise, self.inoise])

    def plot(self, ax=None):
        """Output and input-referred noise densities against frequency (matplotlib, lazily)."""
        from .plotting import plot_noise
        return plot_noise(self, ax=ax)

    def total_output_rms(self) -> float:
        """RMS output noise over the sweep [V]: √∫ onoise² df (trapezoid)."""
        return float(np.sqrt(np.trapezoid(self.onoise ** 2, self.freqs)))


def noise(circuit: Netlist | MnaSystem, spec: NoiseSpec | None = None) -> NoiseResult:
    """Noise analysis for a ``.noise`` spec (default: the netlist's first ``.noise`` card)."""
    system = circuit if isinstance(circuit, MnaSystem) else assemble(circuit)
    require_linear(system.netlist, "noise", "the devices' own noise (a diode's shot and "
                   "flicker noise) is not modelled; .ac runs about the operating point")
    system = small_signal_system(system)
    if spec is None:
        specs = [a for a in system.netlist.analyses if isinstance(a, NoiseSpec)]
        if not specs:
            raise ValueError("no .noise card in the netlist and no NoiseSpec given")
        spec = specs[0]
    freqs = sweep_frequencies(spec.sweep, spec.points, spec.fstart, spec.fstop, "noise",
                              reltol_of(system.netlist))
    l = system.output_matrix([Probe("v", (spec.output, spec.ref))])[0]
    j = [s.lower() for s in system.inputs].index(spec.source.lower())
    x = solve_ac(system, freqs, system.B[:, j].astype(complex))  # (F, n)
    gain = x @ l
    adj = _adjoint(system, freqs, l)  # (F, n): z[k] = d v_out / d (current injected at k)
    total = np.zeros(len(freqs))
    contributions: dict[str, np.ndarray] = {}
    for p, n, psd, name in system.noise_sources:
        zp = adj[:, p] if p is not None else 0.0
        zn = adj[:, n] if n is not None else 0.0
        s = psd * np.abs(zp - zn) ** 2
        contributions[name] = contributions.get(name, 0.0) + s
        total += s
    onoise = np.sqrt(total)
    with np.errstate(divide="ignore"):
        inoise = onoise / np.abs(gain)
    return NoiseResult(freqs, onoise, inoise, gain, contributions, system)


def _adjoint(system: MnaSystem, freqs: np.ndarray, l: np.ndarray) -> np.ndarray:
    """Rows of ``(G + jωC)⁻¹`` selected by ``l``: solve the transposed system."""
    from .tline import lines, solve_adjoint
    if lines(system):
        return solve_adjoint(system, freqs, l)
    from dataclasses import replace
    transposed = replace(system, G=system.G.T.copy() if not system.is_sparse else system.G.T.tocsr(),
                         C=system.C.T.copy() if not system.is_sparse else system.C.T.tocsr())
    return solve_ac(transposed, freqs, l.astype(complex))
