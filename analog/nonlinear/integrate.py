"""Integration formulas and truncation-error step control of the nonlinear transient.

ngspice integrates *charges* (``niinteg.c``): for each charge ``q`` the current
``i = dq/dt`` at the new point is

* trapezoidal, order 1 (backward Euler): ``i = (q − q₁)/h``;
* trapezoidal, order 2: ``i = 2/h·(q − q₁) − i₁`` (``xmu`` = 0.5);
* Gear, order 2 (BDF2 on a variable step): ``i = a₀ q + a₁ q₁ + a₂ q₂``,
  the derivative at ``t`` of the parabola through the last three points.

All of these are ``i = a₀·q + hist`` with ``hist`` fixed during the step's Newton
iterations, so the Jacobian of a row is ``∂f/∂x + a₀·∂q/∂x``.

The step control is ngspice's ``CKTterr`` (``cktterr.c``) applied to every charge
state at once: divided differences of the charge over the last ``order + 2``
points estimate the local truncation error; the step that keeps it within
``trtol·max(abstol + reltol·|i|, reltol·max(|q|, chgtol)/h)`` is the next step.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Coefficients", "coefficients", "next_step"]

#: ngspice's error constants of the formulas, by order 1, 2, to its digits (``cktterr.c``)
_TRAP_FACTOR = (0.5, 0.08333333333)
_GEAR_FACTOR = (0.5, 0.2222222222)


@dataclass(frozen=True)
class Coefficients:
    """``i = a0·q + Σ a_k·q_k − b1·i₁`` for one step.

    Attributes
    ----------
    a0 : float
        Weight of the new charge [1/s] (also the Jacobian's factor on ∂q/∂x).
    a_old : tuple of float
        Weights of the previous charges q₁, q₂ [1/s].
    b1 : float
        Weight of the previous current i₁ (trapezoidal order 2 only).
    """

    a0: float
    a_old: tuple[float, ...]
    b1: float = 0.0

    def history(self, q_old: list[np.ndarray], i_old: np.ndarray) -> np.ndarray:
        """The part of ``i`` fixed during the step [A]: ``Σ a_k q_k − b1·i₁``."""
        out = self.a_old[0] * q_old[0]
        for a, q in zip(self.a_old[1:], q_old[1:]):
            out = out + a * q
        if self.b1:
            out = out - self.b1 * i_old
        return out


def coefficients(method: str, order: int, h: float, h_prev: float) -> Coefficients:
    """The formula of ``method`` (``"trap"`` or ``"gear"``) and ``order`` (1, 2) for a
    step ``h`` [s] after one of ``h_prev`` [s]."""
    if order == 1:
        return Coefficients(1.0 / h, (-1.0 / h,))
    if method == "trap":
        return Coefficients(2.0 / h, (-2.0 / h,), 1.0)
    # BDF2 through t, t − h, t − h − h_prev (ngspice's NIcomCof solves the same system)
    s = h + h_prev
    return Coefficients((2 * h + h_prev) / (h * s), (-s / (h * h_prev), h / (h_prev * s)))


def next_step(method: str, order: int, q: list[np.ndarray], i_now: np.ndarray,
              i_prev: np.ndarray, steps: list[float], trtol: float, reltol: float,
              abstol: float, chgtol: float) -> float:
    """The largest step [s] the truncation error allows (ngspice's ``CKTterr`` over all
    charge states; ``inf`` without any).

    Parameters
    ----------
    method : {"trap", "gear"}
    order : int
        Order of the formula the step was taken with (1 or 2).
    q : list of ndarray
        Charges [C or Wb] at the new point and the ``order + 1`` points before it.
    i_now, i_prev : ndarray
        Their currents ``dq/dt`` [A or V] at the new and previous point.
    steps : list of float
        The steps [s] that led to those points, newest first (``order + 1`` of them).
    """
    if not len(q[0]):
        return np.inf
    h = steps[0]
    volttol = abstol + reltol * np.maximum(np.abs(i_now), np.abs(i_prev))
    chargetol = reltol * np.maximum(np.maximum(np.abs(q[0]), np.abs(q[1])), chgtol) / h
    tol = np.maximum(volttol, chargetol)
    # divided differences over order + 2 points, as cktterr.c forms them
    diff = [np.asarray(v, dtype=float) for v in q[:order + 2]]
    span = list(steps[:order + 1])
    j = order
    while True:
        diff = [(diff[k] - diff[k + 1]) / span[k] for k in range(j + 1)] + diff[j + 1:]
        j -= 1
        if j < 0:
            break
        span = [span[k + 1] + steps[k] for k in range(j + 1)]
    factor = (_TRAP_FACTOR if method == "trap" else _GEAR_FACTOR)[order - 1]
    delta = trtol * tol / np.maximum(abstol, factor * np.abs(diff[0]))
    if order == 2:
        delta = np.sqrt(delta)
    return float(np.min(delta))
