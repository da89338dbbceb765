"""Newton–Raphson on ``F(x) = G x + f(x) − s·B u = 0`` with ngspice's convergence tests.

The same solve serves the transient's time points, whose ``F`` carries the integration
formula's charge currents (``a0``, ``hist``: :meth:`~analog.nonlinear.system.NonlinearSystem.residual`).

One solve is ngspice's NIiter (niiter.c, niconv.c):

* each iteration loads the groups at ``x``, solves ``J Δ = −F`` and takes ``x + Δ``,
  then lets every group *limit* the new point (junction voltage limiting, ``pnjlim``);
* the new point is converged when it was not limited, the iteration is not the first,
  every unknown moved by at most ``reltol·max(|x_new|, |x_old|) + vntol`` (node voltages)
  or ``+ abstol`` (branch currents), and every group's own test passes;
* the first iteration of an operating point loads junctions at their initial voltages
  (``EvalContext.init_junctions``, ngspice's MODEINITJCT);
* ngspice raises any iteration limit below :data:`~analog.defaults.ITL_FLOOR` to it;
* a group whose ``iterates`` is true (the switches) carries its state from one iteration
  to the next, as ngspice's ``CKTstate0``: the load at ``x_k`` starts from the state the
  load at ``x_(k−1)`` left (``accept``; the junction-initialising first load leaves the
  given one), its device test asks whether that load changed it, and
  :attr:`Outcome.states` is the state of the last load (what ngspice accepts).

The options come from the netlist's ``.options`` (:class:`NewtonOptions`).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..defaults import CHGTOL, GMIN, ITL1, ITL2, ITL4, ITL_FLOOR, RELTOL, TRAN_ABSTOL, TRAN_VNTOL
from .device import EvalContext
from .system import Hold, JacobianSolver, NonlinearSystem

__all__ = ["NewtonOptions", "Outcome", "newton"]


def _number(netlist, name: str, default: float) -> float:
    value = netlist.option(name, default) if netlist is not None else default
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) \
        else default


@dataclass(frozen=True)
class NewtonOptions:
    """ngspice's Newton options (``.options``; ngspice's defaults).

    Attributes
    ----------
    reltol : float
        Relative tolerance of every unknown.
    abstol, vntol : float
        Absolute tolerances of branch currents [A] and node voltages [V].
    chgtol : float
        Charge floor [C] of the transient's error test (read here, used there).
    itl1, itl2, itl4 : int
        Iteration limits: operating point; ``.dc`` point and each stepping step;
        transient point.
    gmin : float
        Junction parallel conductance [S], the target of gmin stepping.
    gminsteps, srcsteps : int
        ngspice's ``gminsteps``/``srcsteps``: 0 disables the fallback, 1 (default) is the
        dynamic (Gillespie) algorithm, more is SPICE3's fixed number of steps.
    noopiter : bool
        Go straight to gmin stepping (ngspice's ``noopiter``).
    """

    reltol: float = RELTOL
    abstol: float = TRAN_ABSTOL
    vntol: float = TRAN_VNTOL
    chgtol: float = CHGTOL
    itl1: int = ITL1
    itl2: int = ITL2
    itl4: int = ITL4
    gmin: float = GMIN
    gminsteps: int = 1
    srcsteps: int = 1
    noopiter: bool = False

    @classmethod
    def of(cls, netlist) -> "NewtonOptions":
        """The options of a netlist's ``.options`` cards (defaults where absent)."""
        d = cls()
        ints = {k: int(_number(netlist, k, getattr(d, k)))
                for k in ("itl1", "itl2", "itl4", "gminsteps", "srcsteps")}
        return cls(**{k: _number(netlist, k, getattr(d, k))
                      for k in ("reltol", "abstol", "vntol", "chgtol", "gmin")}, **ints,
                   noopiter=bool(netlist is not None and netlist.option("noopiter", False)))

    def limit(self, which: str) -> int:
        """The iteration limit ngspice applies for ``itl1``/``itl2``/``itl4``."""
        return max(int(getattr(self, which)), ITL_FLOOR)


@dataclass(frozen=True, eq=False)
class Outcome:
    """One Newton solve.

    Attributes
    ----------
    x : ndarray
        The last point [V, A] (the solution when ``converged``).
    converged : bool
    iterations : int
    worst : int
        Index of the unknown whose last step was furthest beyond its tolerance (−1 if
        none: the group test or a singular matrix stopped it).
    device : str
        Key of a device that failed its own test (``""`` if none).
    singular : bool
        The Jacobian was singular (or the step not finite).
    states : list
        The groups' states after the last load (the given ones for groups that do not
        iterate theirs): what the caller accepts with ``x``.
    """

    x: np.ndarray
    converged: bool
    iterations: int
    worst: int = -1
    device: str = ""
    singular: bool = False
    states: list = dataclasses.field(default_factory=list)


def newton(nsys: NonlinearSystem, x0: np.ndarray, rhs: np.ndarray, ctx: EvalContext,
           states: Sequence[Any], opts: NewtonOptions, max_iter: int, *,
           init_junctions: bool = False, diag_gmin: float = 0.0, hold: Hold | None = None,
           solver: JacobianSolver | None = None, min_iter: int = 2, a0: float = 0.0,
           hist: np.ndarray | None = None, predicted: bool = False) -> Outcome:
    """Newton–Raphson from ``x0`` (see the module).

    Parameters
    ----------
    nsys : NonlinearSystem
    x0 : ndarray
        Starting point [V, A].
    rhs : ndarray
        ``s·B u`` [A or V].
    ctx : EvalContext
        The devices' context (``init_junctions`` is set here on the first iteration
        when ``init_junctions``).
    states : sequence
        The groups' accepted states.
    opts : NewtonOptions
    max_iter : int
        Iteration limit (already raised to ngspice's floor by the caller).
    init_junctions : bool
        Load the first iteration with junctions at their initial voltages.
    diag_gmin : float
        Conductance [S] from every node to ground (gmin stepping).
    hold : Hold, optional
        Nodes held (``.nodeset`` during its first phase, ``.ic``).
    solver : JacobianSolver, optional
        Reused between solves of one analysis (keeps the pattern's plan).
    min_iter : int
        The first iteration that may converge (ngspice: the second).
    a0, hist
        A transient point's integration formula (:meth:`NonlinearSystem.residual`):
        ``a0`` [1/s] the weight of the new charges, ``hist`` [A or V] the fixed part.
    predicted : bool
        ``x0`` is a transient point's prediction: the first load is ngspice's MODEINITPRED
        (``EvalContext.init_pred``).
    """
    n, n_nodes = nsys.size, nsys.n_nodes
    solver = solver or JacobianSolver(n, nsys.mna.is_sparse)
    floor = solver.floor(n_nodes, opts.vntol, opts.abstol)
    x = np.array(x0, dtype=float)
    first = EvalContext(**{**vars(ctx), "init_junctions": True}) if init_junctions else \
        EvalContext(**{**vars(ctx), "init_pred": True}) if predicted else ctx
    limited = False
    excess, device = None, ""
    groups = nsys.groups
    tracks = [bool(getattr(g, "iterates", False)) for g in groups]
    tracking = any(tracks)
    limiters = [(g, st) for g, st in zip(groups, states) if getattr(g, "limits", True)]
    work = list(states)
    # a dense system without held nodes: G + a0·C once per solve, LAPACK in place
    base = nsys.dense_base(a0, diag_gmin) if hold is None and not nsys.mna.is_sparse \
        else None
    for it in range(1, max_iter + 1):
        c_it = first if it == 1 else ctx
        if base is not None:
            loads = nsys.loads(x, c_it, work)
            F, J = nsys.dense_residual(x, loads, base, rhs, a0, hist, solver)
            # the new point, as ngspice solves for it (NonlinearSystem.newton_rhs); a
            # residual not finite: a point not finite
            point = solver.solve_dense(J, nsys.newton_rhs(x, loads, rhs, a0, hist)) \
                if np.isfinite(F).all() else None
            step = None if point is None else point - x
        else:
            F, r, c, v = nsys.residual(x, c_it, work, rhs, diag_gmin, hold, a0, hist)
            step = solver.solve(r, c, v, -F) if np.all(np.isfinite(F)) else None
        # the junction-initialising first load (ngspice's INITJCT/INITFIX, where a switch
        # reads its on/off flag, not its band) leaves the given state as the memory
        loaded = [g.accept(x, c_it, w) if t else w for g, w, t in zip(groups, work, tracks)] \
            if tracking and not (it == 1 and init_junctions) else work
        if step is None:
            return Outcome(x, False, it, _worst(excess), device, singular=True, states=loaded)
        x_new = x + step
        excess = np.abs(step) / (opts.reltol * np.maximum(np.abs(x_new), np.abs(x)) + floor)
        if not limited and it >= min_iter and (n == 0 or excess.max() <= 1.0):
            device = next((d for g, s in zip(groups, work)
                           if (d := g.converged(x_new, x, ctx, s)) is not None), "")
            if not device:
                return Outcome(x_new, True, it, -1, "", states=loaded)
        work = loaded
        limited = False
        if not limiters:
            x = x_new
            continue
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            for g, s in limiters:
                y = g.limit(x_new, x, ctx, s)
                if y is not None:
                    x_new, limited = y, True
        x = x_new
    return Outcome(x, False, max_iter, _worst(excess), device, states=work)


def _worst(excess: np.ndarray | None) -> int:
    """The unknown furthest beyond its tolerance in the last step (−1: none yet)."""
    return int(np.argmax(excess)) if excess is not None and len(excess) else -1
