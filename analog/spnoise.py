"""The noise option of ``.sp`` (``.sp dec 10 1 1e9 1``, ngspice 39): noise parameters of ports.

``CY`` [A²/Hz] is the correlation matrix of the ports' short-circuit noise currents,
``CY[d, s] = Σ_n psd_n · i_d,n · conj(i_s,n)`` over the thermal-noise sources ``n``
(one-sided ``4kT/R``, k the exact SI value: ngspice 39's CONSTboltz 1.38064852e-23 is
3.5e-7 lower, so its CY is), ``i_k,n`` the current into short-circuited port ``k`` per unit
current of source ``n``; ngspice computes the same through the ports' terminations
(``i = (Y0 + Y)·v``).  The currents come from one adjoint (transposed) solve per port.

With two ports, port 1 the input, ngspice 39 also writes (after Maas, *Noise*), from
``C = CY/(4kT)`` and the short-circuit admittances ``Y``:
``Rn = C22/|Y21|²`` [Ω], ``Ycor = Y11 − (C12/C22)·C21``, ``Gu = C11 − Rn·|Y11 − Ycor|²``,
``Yopt = √(Re(Ycor)² + Gu/Rn) − j·Im(Ycor)``, ``Sopt = (Y0 − Yopt)/(Y0 + Yopt)`` with
``Y0 = 1/z0`` of port 1, ``NFmin = 10·log10(Fmin)``, ``Fmin = 1 + 2·Rn·(Re Ycor + Re Yopt)``,
and ``NF = 10·log10(Fmin + Rn/Re(Yopt)·|Y0 − Yopt|²)`` [dB].  Two of these are ngspice 39's
own: Maas has ``Y21`` where ngspice 39 multiplies by ``C21`` in ``Ycor``, and ``Rn/Y0`` where
it divides by ``Re(Yopt)`` in ``NF``; ngspice corrected both after 39 (commit 1c9f8b63,
February 2024).  ngspice 39 is the reference here, so its formulas are followed (checked
live, tests/test_cards_ngspice.py); ``CY`` and ``Rn`` are the same in every version.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from circuits.elements import BOLTZMANN
from circuits.temperature import KELVIN, circuit_temperature

from .ac import solve_ac
from .mna import MnaSystem


def correlation(system: MnaSystem, freqs: np.ndarray, rows: list[int]) -> np.ndarray:
    """``CY`` (F, P, P) [A²/Hz] of the ports whose branch currents are ``rows``."""
    P = len(rows)
    F = len(freqs)
    if not system.noise_sources:
        return np.zeros((F, P, P), dtype=complex)
    G, C = (system.G.T, system.C.T)
    adjoint = replace(system, G=G.tocsr() if hasattr(G, "tocsr") else G,
                      C=C.tocsr() if hasattr(C, "tocsr") else C)
    E = np.zeros((system.size, P), dtype=complex)
    E[rows, range(P)] = 1.0
    z = solve_ac(adjoint, freqs, E)  # (F, n, P): i_k = z[:, :, k] · injection
    cy = np.zeros((F, P, P), dtype=complex)
    for p, n, psd, _ in system.noise_sources:
        t = (z[:, p, :] if p is not None else 0.0) - (z[:, n, :] if n is not None else 0.0)
        t = np.broadcast_to(t, (F, P))
        cy += psd * t[:, :, None] * np.conj(t[:, None, :])
    return cy


def two_port(cy: np.ndarray, Y: np.ndarray, y0: float, netlist) -> dict[str, np.ndarray]:
    """``NF``, ``Sopt``, ``NFmin`` [dB] and ``Rn`` [Ω] of a two-port, as ngspice 39 computes
    them (see the module text: two of its formulas differ from Maas's)."""
    # normalised by 4kT at the circuit's TEMP, as ngspice (CKTtemp), not the resistors' dtemp
    c = cy / (4.0 * BOLTZMANN * (circuit_temperature(netlist)[0] + KELVIN))
    with np.errstate(divide="ignore", invalid="ignore"):  # a noiseless port: NaN, as ngspice
        rn = c[:, 1, 1].real / np.abs(Y[:, 1, 0]) ** 2
        ycor = Y[:, 0, 0] - c[:, 0, 1] / c[:, 1, 1] * c[:, 1, 0]
        gu = c[:, 0, 0].real - rn * np.abs(Y[:, 0, 0] - ycor) ** 2
        yopt = np.sqrt(ycor.real ** 2 + gu / rn) - 1j * ycor.imag
        fmin = 1.0 + 2.0 * rn * (ycor.real + yopt.real)
        nf = fmin + rn / yopt.real * np.abs(y0 - yopt) ** 2
        return {"NF": 10.0 * np.log10(nf), "Sopt": (y0 - yopt) / (y0 + yopt),
                "NFmin": 10.0 * np.log10(fmin), "Rn": rn}
