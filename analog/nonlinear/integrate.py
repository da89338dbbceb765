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

__all__ = ["Coefficients", "coefficients", "next_step", "next_steps"]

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
    charge states; ``inf`` without any): :func:`next_steps` of one order."""
    return next_steps(method, (order,), q, i_now, i_prev, steps, trtol, reltol, abstol,
                      chgtol)[0]


def next_steps(method: str, orders: tuple[int, ...], q: list[np.ndarray], i_now: np.ndarray,
               i_prev: np.ndarray, steps: list[float], trtol: float, reltol: float,
               abstol: float, chgtol: float) -> tuple[float, ...]:
    """The largest step [s] the truncation error allows for each order of ``orders``
    (ngspice's ``CKTterr`` over all charge states; ``inf`` without any).

    The divided differences of the highest order pass through those of the lower ones
    (the same operations on the same points), so one pass gives every order's estimate,
    as ngspice's order-1 point asks for both its own and order 2's.

    Parameters
    ----------
    method : {"trap", "gear"}
    orders : tuple of int
        Orders of the formula (1 or 2) whose step is asked for.
    q : list of ndarray
        Charges [C or Wb] at the new point and the ``max(orders) + 1`` points before it.
    i_now, i_prev : ndarray
        Their currents ``dq/dt`` [A or V] at the new and previous point.
    steps : list of float
        The steps [s] that led to those points, newest first (``max(orders) + 1`` of them).
    """
    if not len(q[0]):
        return tuple(np.inf for _ in orders)
    h = steps[0]
    volttol = abstol + reltol * np.maximum(np.abs(i_now), np.abs(i_prev))
    chargetol = reltol * np.maximum(np.maximum(np.abs(q[0]), np.abs(q[1])), chgtol) / h
    tol = trtol * np.maximum(volttol, chargetol)
    # divided differences over order + 2 points, as cktterr.c forms them
    top = max(orders)
    diff = [np.asarray(v, dtype=float) for v in q[:top + 2]]
    span = list(steps[:top + 1])
    j = top
    at: dict[int, np.ndarray] = {}
    level = 0
    while True:
        diff = [(diff[k] - diff[k + 1]) / span[k] for k in range(j + 1)] + diff[j + 1:]
        level += 1
        at[level - 1] = diff[0]  # the difference of order `level - 1`'s estimate
        j -= 1
        if j < 0:
            break
        span = [span[k + 1] + steps[k] for k in range(j + 1)]
    table = _TRAP_FACTOR if method == "trap" else _GEAR_FACTOR
    out = []
    for order in orders:
        delta = tol / np.maximum(abstol, table[order - 1] * np.abs(at[order]))
        out.append(float(np.sqrt(np.min(delta)) if order == 2 else np.min(delta)))
    return tuple(out)
