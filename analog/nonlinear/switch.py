"""Voltage- and current-controlled switches (``S``, ``W``) as one vectorised group.

ngspice 39's semantics (``src/spicelib/devices/sw/swload.c``, ``csw/cswload.c``,
checked live): the switch is a conductance ``1/RON`` or ``1/ROFF`` between its
nodes (defaults ``RON = 1 Ω``, ``ROFF = 1/gmin``), chosen by the control ``c``
(``v(nc+, nc−)`` for S, ``i(vname)`` for W) against the threshold ``t`` (VT, IT)
and the hysteresis ``h`` (VH, IH)::

    c > t + |h|   on            c < t − |h|   off

and inside the band, for ``h > 0``, the state of the last accepted point (the
hysteresis loop).  For ``h ≤ 0`` ngspice 39 inverts the band: entering it from
*on* turns the switch off and from *off* turns it on, and it then keeps that state
while the control stays in the band.  The state is one of ngspice's four codes
(:data:`REALLY_OFF`, :data:`REALLY_ON`, :data:`HYST_OFF`, :data:`HYST_ON`), held by
the solver between accepted points (:meth:`SwitchGroup.accept`).

The operating point (ngspice's MODEINITJCT/INITFIX then INITFLOAT, live): an S
switch with ``h > 0`` inside its band is what its ``on``/``off`` flag says (off
without one); with ``h ≤ 0`` inside the band it is on; a W switch inside its band
is off for ``IH > 0`` and on for ``IH ≤ 0``, whatever its flag (cswload.c reads the
previous *accepted* state there, which is "really off" before the first point).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from .device import EvalContext, Index, Loaded, two_terminal

__all__ = ["SwitchGroup", "build", "REALLY_OFF", "REALLY_ON", "HYST_OFF", "HYST_ON"]

REALLY_OFF, REALLY_ON, HYST_OFF, HYST_ON = 0, 1, 2, 3


@dataclass(frozen=True, eq=False)
class SwitchGroup:
    """All S (or all W) switches of a circuit.  ``pos``/``neg`` index ``x`` with
    ground mapped to ``size``; the control is ``x[cp] − x[cn]`` (W: ``cn`` is
    ground and ``cp`` the controlling source's branch current)."""

    keys: tuple[str, ...]
    size: int
    pos: np.ndarray
    neg: np.ndarray
    cp: np.ndarray
    cn: np.ndarray
    threshold: np.ndarray
    hyst: np.ndarray  # signed VH/IH
    g_on: np.ndarray
    r_off: np.ndarray  # nan: 1/gmin
    first: np.ndarray = field(repr=False)  # the state before the first point
    #: the state follows Newton's iterations (ngspice's CKTstate0: the hysteresis band
    #: keeps the state of the previous iteration's load, :func:`analog.nonlinear.newton.newton`)
    iterates = True
    #: no charges: the solvers skip this group where only charges are asked for
    has_charges = False
    #: no limiting (``limit`` is always None): Newton skips the call
    limits = False

    # ------------------------------------------------------------------ contract
    def initial_state(self) -> np.ndarray:
        return self.first.copy()

    def load(self, x: np.ndarray, ctx: EvalContext, state: Any) -> Loaded:
        g = self.conductances(x, ctx, state)
        a, b, n = self.pos, self.neg, self.size
        xe = np.append(x, 0.0)
        i = g * (xe[a] - xe[b])
        # the conductance is piecewise constant in the control: no control column
        return Loaded(*two_terminal(a, b, n, i, g))

    def limit(self, x_new: np.ndarray, x_old: np.ndarray, ctx: EvalContext,
              state: Any) -> np.ndarray | None:
        return None

    def converged(self, x: np.ndarray, x_old: np.ndarray, ctx: EvalContext,
                  state: Any) -> str | None:
        # ngspice counts a state change in the load at x_old as non-convergence ("one more
        # iteration"); ``state`` is what that load started from
        changed = np.flatnonzero(self.states(x_old, state) != np.asarray(state))
        return self.keys[changed[0]] if changed.size else None

    def accept(self, x: np.ndarray, ctx: EvalContext, state: Any) -> np.ndarray:
        return np.asarray(state) if ctx.init_pred else self.states(x, state)

    def breakpoints(self, tstop: float) -> Sequence[float]:
        return ()  # where a switch changes depends on the solution: see max_step

    # ------------------------------------------------------------------ optional
    def max_step(self, x: np.ndarray, x_prev: np.ndarray, h_prev: float,
                 state: Any) -> float:
        """The largest next time step [s] (ngspice's SWtrunc/CSWtrunc): while the
        control moves towards the edge of the band of its state, a step that would
        cover more than about 3/4 of the remaining distance is cut.

        ``x`` is the point just accepted, ``x_prev`` the one before, ``h_prev`` the
        step between them and ``state`` the state accepted at ``x``.
        """
        c, c_prev = self.control(x), self.control(x_prev)
        change = c - c_prev
        off = np.asarray(state) == REALLY_OFF
        ref = np.where(off, self.threshold + self.hyst, self.threshold - self.hyst)
        toward = np.where(off, (c < ref) & (change > 0), (c > ref) & (change < 0))
        margin = np.where(off, 0.05, -0.05)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = ((ref - c) * 0.75 + margin) / change * h_prev
        step = step[toward]
        return float(step.min()) if step.size else np.inf

    # ------------------------------------------------------------------ equations
    def control(self, x: np.ndarray) -> np.ndarray:
        """The controlling voltage [V] or current [A] of every switch at ``x``."""
        xe = np.append(x, 0.0)
        return xe[self.cp] - xe[self.cn]

    def states(self, x: np.ndarray, state: Any) -> np.ndarray:
        """The state codes at ``x`` given the accepted ``state``."""
        c = self.control(x)
        prev = np.asarray(state)
        band = np.abs(self.hyst)
        above = c > self.threshold + band
        below = c < self.threshold - band
        inverted = np.where(prev == REALLY_ON, HYST_OFF,
                            np.where(prev == REALLY_OFF, HYST_ON, prev))
        inside = np.where(self.hyst > 0, prev, inverted)
        return np.where(above, REALLY_ON, np.where(below, REALLY_OFF, inside))

    @staticmethod
    def on(codes: np.ndarray) -> np.ndarray:
        return (codes == REALLY_ON) | (codes == HYST_ON)

    def conductances(self, x: np.ndarray, ctx: EvalContext, state: Any) -> np.ndarray:
        """Conductance [S] of every switch at ``x``."""
        g_off = 1.0 / np.where(np.isnan(self.r_off), 1.0 / ctx.gmin, self.r_off)
        codes = np.asarray(state) if ctx.init_pred else self.states(x, state)
        return np.where(self.on(codes), self.g_on, g_off)


def build(elements: Sequence[Any], index: Index) -> SwitchGroup:
    """The group of ``elements`` (all :class:`~circuits.devices.VSwitch` or all
    :class:`~circuits.devices.CSwitch`, as :func:`~analog.nonlinear.device.groups_for`
    hands them) at ``index``."""
    size = index.size

    def at(node: str) -> int:
        i = index.node(node)
        return size if i is None else i

    current = type(elements[0]).__name__ == "CSwitch"
    t_key, h_key = ("it", "ih") if current else ("vt", "vh")
    pos = np.array([at(e.nodes[0]) for e in elements], dtype=np.intp)
    neg = np.array([at(e.nodes[1]) for e in elements], dtype=np.intp)
    if current:
        cp = np.array([index.branch(e.control) for e in elements], dtype=np.intp)
        cn = np.full(len(elements), size, dtype=np.intp)
    else:
        cp = np.array([at(e.nodes[2]) for e in elements], dtype=np.intp)
        cn = np.array([at(e.nodes[3]) for e in elements], dtype=np.intp)
    hyst = np.array([e.model.get(h_key, 0.0) for e in elements])
    flag_on = np.array([bool(e.on) for e in elements])
    if current:  # cswload.c: the band reads the accepted state, "really off" at first
        first = np.full(len(elements), REALLY_OFF)
    else:
        first = np.where(hyst > 0, np.where(flag_on, HYST_ON, HYST_OFF), REALLY_OFF)
    return SwitchGroup(
        tuple(e.key for e in elements), size, pos, neg, cp, cn,
        np.array([e.model.get(t_key, 0.0) for e in elements]), hyst,
        np.array([1.0 / e.model.get("ron", 1.0) for e in elements]),
        np.array([e.model.get("roff", np.nan) for e in elements]), first)
