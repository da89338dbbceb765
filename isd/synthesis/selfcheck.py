"""The numeric round-trip self-check of ``python -m isd.synth``, with a derived tolerance.

The emitted test bench is solved by our MNA (direct LU at each frequency) and its
``i(Vseat)`` compared with the target T(jω) (+ b0·jω for the mechatronic bench),
evaluated at 40 digits from the exact coefficients.  The tolerance at each ω is
the sum of first-order bounds of what may legitimately differ:

* the LU solve: ``|L|·γ·|M⁻¹|·|P L_lu|·|U_lu|·|x̂|`` with γ = 8·n·eps (Higham,
  *Accuracy and Stability*, Thm 9.3, doubled for complex arithmetic);
* element values as the netlist carries them: each is rounded ``rounds`` times
  (the double of the value, the ``1/c``-type expression, the motor mapping), so
  every coefficient of the network's admittance Nn/Dn (sums of non-negative
  products of ≤ N values) moves by ≤ N·rounds·eps/2 relative, and Y(jω) by
  ``N·rounds·eps/2·(Σ|Nn_i|ω^i + |Y|·Σ|Dn_i|ω^i)/|Dn(jω)|``; the b0 capacitor
  likewise by ``rounds·eps/2·b0·ω``;
* the exact network against T: the coefficient residual r of
  :func:`round_trip_residual` bounds ``|Y_net − T| ≤ r·Σ max(|A_i|,|B_i|)ω^i /
  |D_net(jω)·D_T(jω)|`` (A = N_net·D_T, B = N_T·D_net; 0 for exact values).

A response outside this tolerance means the bench does not realise T: the CLI exits 3.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import mpmath
import numpy as np
import scipy.linalg as sla
import sympy as sp

from isd.errors import IsdError
from isd.synthesis.pr_text import fmt_num

__all__ = ["Check", "SelfCheckFailed", "bench_check"]

_EPS = np.finfo(float).eps


class SelfCheckFailed(IsdError, ArithmeticError):
    """A bench's response is outside its derived tolerance; ``check`` attached."""

    def __init__(self, check: "Check") -> None:
        super().__init__(
            f"round-trip self-check failed: MNA of the {check.name} bench differs from the "
            f"target by {fmt_num(check.error, '.3g')} N*s/m at f = {check.worst_hz:.4g} Hz, "
            f"{fmt_num(check.max_ratio, '.3g')} times its rounding tolerance "
            f"{fmt_num(check.tolerance, '.3g')} N*s/m (max relative error "
            f"{fmt_num(check.max_rel_error, '.3g')} over the band)")
        self.check = check


@dataclass(frozen=True)
class Check:
    """Outcome of :func:`bench_check`.

    Attributes
    ----------
    name : str
        Which bench ("mechanical" or "mechatronic").
    max_rel_error : float
        max over ω of |MNA − target| / |target|.
    max_ratio : float
        max over ω of |MNA − target| / tolerance (≤ 1 passes).
    worst_hz : float
        Frequency [Hz] of that maximum.
    error, tolerance : float
        |MNA − target| and the tolerance there [N·s/m].
    """

    name: str
    max_rel_error: float
    max_ratio: float
    worst_hz: float
    error: float
    tolerance: float

    @property
    def ok(self) -> bool:
        """The response is within its tolerance at every frequency."""
        return self.max_ratio <= 1.0


def _abs_sum(coeffs, w: np.ndarray) -> np.ndarray:
    return np.polyval(np.abs(np.asarray(coeffs, dtype=float)), w)


def _exact_target(num, den, b0: float, s: np.ndarray) -> np.ndarray:
    def mp(c):
        c = Fraction(c)
        return mpmath.mpf(c.numerator) / c.denominator

    with mpmath.workdps(40):
        n, d = [mp(c) for c in num], [mp(c) for c in den]
        out = [complex(mpmath.polyval(n, mpmath.mpc(0, x.imag))
                       / mpmath.polyval(d, mpmath.mpc(0, x.imag))) for x in s]
    return np.array(out) + b0 * s


def bench_check(name: str, netlist_text: str, freqs: np.ndarray, network, num, den,
                residual: float, b0: float = 0.0, rounds: int = 2) -> tuple[Check, np.ndarray]:
    """Solve a bench and compare its ``i(vseat)`` with T(jω) + b0·jω (module text).

    Parameters
    ----------
    name : str
        Bench name for messages.
    netlist_text : str
        The ``.net`` text (unit velocity source, ``Vseat``).
    freqs : ndarray
        Frequencies [Hz].
    network : Network
        The synthesised network (its exact admittance polynomials are used).
    num, den : sequence of Fraction or float
        The target T(s) exactly [N·s/m].
    residual : float
        Exact coefficient residual of the network against T.
    b0 : float
        Physical inerter in parallel [kg] (mechatronic bench).
    rounds : int
        Roundings each element value undergoes on its way into the bench.

    Returns
    -------
    (Check, response)
        The verdict and the MNA response [N·s/m].
    """
    from analog.mna import assemble
    from circuits import Probe, parse_string

    system = assemble(parse_string(netlist_text))
    G, C = system.dense()
    b = system.B @ system.ac_vector()  # (G + jωC) x = B u
    L = system.output_matrix([Probe.from_text("i(vseat)")])[0]
    w = 2 * np.pi * np.asarray(freqs, dtype=float)
    s = 1j * w
    size = G.shape[0]

    y = np.empty(len(w), dtype=complex)
    lu = np.empty(len(w))
    for k, wk in enumerate(w):
        M = G + 1j * wk * C
        P, Llu, U = sla.lu(M)
        x = np.linalg.solve(M, b)
        y[k] = L @ x
        bx = np.abs(np.linalg.inv(M)) @ (np.abs(P @ Llu) @ (np.abs(U) @ np.abs(x)))
        lu[k] = 8 * size * _EPS * (np.abs(L) @ bx) + 2 * _EPS * abs(y[k])
    target = _exact_target(num, den, b0, s)
    nexact, dexact = network.admittance_poly()
    nn = [float(c) for c in nexact.all_coeffs()]
    dn = [float(c) for c in dexact.all_coeffs()]
    Y = np.polyval(nn, s) / np.polyval(dn, s)
    N = len(network)
    values = (N * rounds * _EPS / 2 * (_abs_sum(nn, w) + np.abs(Y) * _abs_sum(dn, w))
              / np.abs(np.polyval(dn, s)) + rounds * _EPS / 2 * b0 * w)
    st = sp.Symbol("s")
    A = (nexact * sp.Poly([sp.Rational(c) for c in den], st, domain="QQ")).all_coeffs()
    B = (sp.Poly([sp.Rational(c) for c in num], st, domain="QQ") * dexact).all_coeffs()
    m = max(len(A), len(B))
    A = [0.0] * (m - len(A)) + [float(abs(c)) for c in A]
    B = [0.0] * (m - len(B)) + [float(abs(c)) for c in B]
    dT = np.polyval([float(c) for c in den], s)
    sym = residual * np.polyval(np.maximum(A, B), w) / np.abs(np.polyval(dn, s) * dT)
    tol = lu + values + sym + 1e-30 * np.abs(target)
    err = np.abs(y - target)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        ratio = np.where(np.isfinite(tol) & np.isfinite(err), err / tol, np.inf)
    k = int(np.argmax(ratio))
    return Check(name, float(np.max(err / np.abs(target))), float(ratio[k]), float(freqs[k]),
                 float(err[k]), float(tol[k])), y
