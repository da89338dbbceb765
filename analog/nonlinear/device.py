"""The contract between the nonlinear solvers and the device groups.

A *device group* evaluates all elements of one kind at once (numpy arrays over
the instances), so a circuit with a thousand diodes costs one vectorised call
per Newton iteration, not a thousand.  The solvers (:mod:`analog.nonlinear`)
only ever see this protocol; each device kind (diode, switch, behavioural
source) implements it in its own module, named in :data:`KINDS`.

The equations (SI units; KCL rows sum currents *leaving* a node, as in
:mod:`analog.mna`)::

    G x + f(x) + d/dt (C x + q(x)) = s · B u(t)

``f`` [A] (or [V] in a branch equation row) and ``q`` [C] (or [Wb]) are the
groups' contributions, ``s`` the source-stepping factor.  The Jacobians
``∂f/∂x`` and ``∂q/∂x`` are exact (analytic derivatives; no finite differences)
and returned as COO triplets, duplicates summed by the solver.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Literal, Mapping, Protocol, Sequence

import numpy as np

__all__ = ["EMPTY_INDEX", "EvalContext", "Index", "Loaded", "DeviceGroup", "KINDS",
           "empty_loaded", "groups_for"]

EMPTY_INDEX = np.zeros(0, dtype=np.intp)
EMPTY_VALUES = np.zeros(0)


def _no_index() -> np.ndarray:  # shared by every Loaded without those entries
    return EMPTY_INDEX


def _no_values() -> np.ndarray:
    return EMPTY_VALUES


@dataclass(frozen=True)
class Index:
    """Where a group's terminals are in the unknown vector ``x``.

    Attributes
    ----------
    node : callable
        Node name → row/column index, or ``None`` for ground.
    branch : callable
        Element name (one owning a branch current) → its index.
    size : int
        Number of unknowns ``n``.
    """

    node: Callable[[str], int | None]
    branch: Callable[[str], int]
    size: int


@dataclass(frozen=True)
class EvalContext:
    """What a device needs to know besides ``x``.

    Attributes
    ----------
    mode : {"dc", "tran"}
        DC (operating point, ``.dc`` sweep points) or a transient time point.
    time : float
        Time [s] (0 in DC).
    source_factor : float
        Source-stepping factor in [0, 1] applied to independent sources (and to
        behavioural sources' time-dependent parts, as ngspice's ``srcFact``).
    gmin : float
        Conductance [S] a junction adds in parallel (ngspice's ``gmin``, raised
        during gmin stepping).
    temp, tnom : float
        Circuit and nominal temperature [°C].
    init_junctions : bool
        True on the first iteration of an operating point: junctions start at
        their ``off``/critical voltage (ngspice's MODEINITJCT).
    init_pred : bool
        True on the first iteration of a transient time point (ngspice's MODEINITPRED):
        ``x`` is the prediction from the last two points; a switch keeps the state
        accepted at the last point (ngspice's swload.c reads the last solution there).
    reltol, abstol : float
        ngspice's ``reltol`` and ``abstol`` [A]: the device convergence test's
        tolerances (and the diode's breakdown-knee match, diotemp.c).
    """

    mode: Literal["dc", "tran"] = "dc"
    time: float = 0.0
    source_factor: float = 1.0
    gmin: float = 1e-12
    temp: float = 27.0
    tnom: float = 27.0
    init_junctions: bool = False
    init_pred: bool = False
    reltol: float = 1e-3
    abstol: float = 1e-12


@dataclass(frozen=True)
class Loaded:
    """A group's contribution at one ``x``.

    Attributes
    ----------
    f_rows, f_vals : ndarray
        ``f(x)``: values added to the rows ``f_rows`` (duplicates summed) [A or V].
    j_rows, j_cols, j_vals : ndarray
        ``∂f/∂x`` as COO triplets.
    q_rows, q_vals : ndarray
        ``q(x)`` [C or Wb], whose time derivative enters the rows.
    c_rows, c_cols, c_vals : ndarray
        ``∂q/∂x`` as COO triplets (the small-signal capacitances [F]).
    """

    f_rows: np.ndarray = field(default_factory=_no_index)
    f_vals: np.ndarray = field(default_factory=_no_values)
    j_rows: np.ndarray = field(default_factory=_no_index)
    j_cols: np.ndarray = field(default_factory=_no_index)
    j_vals: np.ndarray = field(default_factory=_no_values)
    q_rows: np.ndarray = field(default_factory=_no_index)
    q_vals: np.ndarray = field(default_factory=_no_values)
    c_rows: np.ndarray = field(default_factory=_no_index)
    c_cols: np.ndarray = field(default_factory=_no_index)
    c_vals: np.ndarray = field(default_factory=_no_values)


def two_terminal(a: np.ndarray, b: np.ndarray, size: int, i: np.ndarray, g: np.ndarray):
    """Currents ``i`` leaving ``a`` for ``b`` with their conductances ``g = ∂i/∂v(a,b)``, as
    rows and triplets ``(rows, vals, j_rows, j_cols, j_vals)``; ground (``size``) dropped."""
    rows = np.concatenate((a, b))
    vals = np.concatenate((i, -i))
    keep = rows != size
    jr = np.concatenate((a, a, b, b))
    jc = np.concatenate((a, b, a, b))
    jv = np.concatenate((g, -g, -g, g))
    jkeep = (jr != size) & (jc != size)
    return rows[keep], vals[keep], jr[jkeep], jc[jkeep], jv[jkeep]


def empty_loaded() -> Loaded:
    """A contribution of nothing."""
    return Loaded()


class DeviceGroup(Protocol):
    """All elements of one nonlinear kind, evaluated together.

    ``state`` is whatever the group keeps between accepted points (a switch's
    on/off memory for its hysteresis); the solvers store it and hand it back,
    the group never mutates it in place (return a new one from :meth:`accept`).
    A group with a true class attribute ``iterates`` has its state carried from one
    Newton iteration to the next as well (ngspice's ``CKTstate0``: the state ``accept``
    returns at each iterate is what the next load starts from, and ``converged`` is
    handed the state the load at ``x_old`` started from).
    """

    #: element keys of the group, in netlist order (for messages)
    keys: tuple[str, ...]
    #: optional (default true): false when the group never has charges, so the solvers
    #: skip its load where only charges are asked for (each accepted transient point)
    has_charges: bool
    #: optional (default true): false when :meth:`limit` always returns ``None``
    limits: bool

    def initial_state(self) -> Any:
        """The state before the first point (``on``/``off`` flags, ...)."""

    def load(self, x: np.ndarray, ctx: EvalContext, state: Any) -> Loaded:
        """Currents, charges and their exact Jacobians at ``x``."""

    def limit(self, x_new: np.ndarray, x_old: np.ndarray, ctx: EvalContext,
              state: Any) -> np.ndarray | None:
        """Junction voltage limiting (ngspice's ``pnjlim``): a corrected copy of
        ``x_new``, or ``None`` where nothing was limited."""

    def converged(self, x: np.ndarray, x_old: np.ndarray, ctx: EvalContext,
                  state: Any) -> str | None:
        """The device convergence test (ngspice's per-device current check):
        ``None`` if converged, else the key of a device that is not."""

    def accept(self, x: np.ndarray, ctx: EvalContext, state: Any) -> Any:
        """The state after ``x`` was accepted as a solution point."""

    def breakpoints(self, tstop: float) -> Sequence[float]:
        """Times [s] in (0, tstop] where the group's equations are not smooth."""


#: element class name (of ``circuits``) → ``"module:builder"`` of its group, where
#: ``builder(elements, index) -> DeviceGroup``.  A static table (no registration at
#: import time): each device module adds its one line here.
KINDS: Mapping[str, str] = {
    "Diode": "analog.nonlinear.diode:build",
    "VSwitch": "analog.nonlinear.switch:build",
    "CSwitch": "analog.nonlinear.switch:build",
    "Behavioural": "analog.nonlinear.behavioural:build",
}


def groups_for(elements: Sequence[Any], index: Index,
               kinds: Mapping[str, str] | None = None) -> list[DeviceGroup]:
    """One group per nonlinear element kind present, in first-appearance order.

    The group modules are imported here, on first use (a linear deck never pays).
    """
    import importlib

    table = KINDS if kinds is None else kinds
    by_kind: dict[str, list[Any]] = {}
    for e in elements:
        name = type(e).__name__
        if name in table:
            by_kind.setdefault(name, []).append(e)
    groups = []
    for name, members in by_kind.items():
        module, _, builder = table[name].partition(":")
        groups.append(getattr(importlib.import_module(module), builder)(members, index))
    return groups
