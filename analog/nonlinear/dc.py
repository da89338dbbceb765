"""``.dc`` on a nonlinear circuit: Newton at every sweep point, continued from the last.

The spec, the points, the result (CSV, rawfile plot, printing) are those of the linear
sweep (:mod:`analog.dc`); only the solve differs.  As ngspice's dctrcurv.c, each point's
Newton starts from the previous point's solution (limit ``itl2``), the first point of
every inner sweep with its junctions initialised; a point where that fails gets the
whole operating-point sequence (Newton from zero, gmin stepping, source stepping,
:func:`analog.nonlinear.op.solve_op`), noted in :attr:`~analog.dc.DcResult.notes`.
A resistor, ``TEMP`` or ``.param`` sweep re-assembles the circuit at each distinct value
(:func:`analog.dc._system_at`) and rebuilds its device groups.
"""
from __future__ import annotations

import numpy as np

from circuits.dotcards_dc import DcSpec

from ..mna import MnaSystem
from .newton import NewtonOptions, newton
from .op import context, nodeset_hold, solve_op
from .system import JacobianSolver, build

__all__ = ["sweep_points"]


def sweep_points(system: MnaSystem, spec: DcSpec, sweep: np.ndarray, outer: np.ndarray | None,
                 columns, system_at, kinds=None) -> tuple[np.ndarray, tuple[str, ...]]:
    """The unknowns at every point of a ``.dc`` sweep of a nonlinear circuit
    (:func:`analog.dc.dc` dispatches here with its grid).

    Parameters
    ----------
    system : MnaSystem
        The circuit at its own values.
    spec : DcSpec
    sweep, outer, columns
        The grid of :func:`analog.dc.sweep_grid`.
    system_at : callable
        ``{DcSweep: value} → MnaSystem``: the circuit at a resistor, ``TEMP`` or
        ``.param`` value (:func:`analog.dc._system_at`).
    kinds : mapping, optional
        Element class → group builder (default :data:`~analog.nonlinear.device.KINDS`).

    Returns
    -------
    x : ndarray (P, n)
        The solutions [V, A].
    notes : tuple of str
        The points that needed gmin or source stepping.

    Raises
    ------
    ConvergenceError
        A point where every fallback failed (the message names the point).
    """
    netlist = system.netlist
    opts = NewtonOptions.of(netlist)
    itl2 = opts.limit("itl2")
    n_inner = len(sweep) if outer is None else int(np.count_nonzero(outer == outer[0]))
    inputs = [s.lower() for s in system.inputs]
    sources = [(k, inputs.index(s.name)) for k, s in enumerate(spec.sweeps)
               if s.kind in ("v", "i")]
    others = [k for k, s in enumerate(spec.sweeps) if s.kind not in ("v", "i")]
    x = np.empty((len(sweep), system.size))
    notes: list[str] = []
    key = cache = None
    prev = None
    for p in range(len(sweep)):
        new_key = tuple(float(columns[k][p]) for k in others)
        if cache is None or new_key != key:
            key = new_key
            mna = system_at({spec.sweeps[k]: v for k, v in zip(others, key)})
            nsys = build(mna, kinds)
            ctx = context(mna, opts)
            solver = JacobianSolver(nsys.size, mna.is_sparse)
            states = nsys.initial_states()
            u0 = mna.dc_vector()
            nodeset = nodeset_hold(nsys)
            cache = True
        u = u0.copy()
        for k, j in sources:
            u[j] = columns[k][p]
        rhs = nsys.mna.B @ u
        first = p % n_inner == 0
        out = None
        if prev is not None:
            out = newton(nsys, prev, rhs, ctx, states, opts, itl2, init_junctions=first,
                         solver=solver)
        if out is not None and out.converged:
            xp = out.x
            states = out.states
        else:
            what = f".dc point {p + 1} ({_where(spec, columns, p)})"
            solved = solve_op(nsys, rhs, ctx, opts, states=states, solver=solver,
                              nodeset=nodeset if prev is None else None, what=what)
            xp, states = solved.x, solved.states
            notes += [f"{what}: {n}" for n in solved.notes]
        x[p] = prev = xp
    return x, tuple(notes)


def _where(spec: DcSpec, columns, p: int) -> str:
    return ", ".join(f"{s.name} = {columns[k][p]:g}" for k, s in enumerate(spec.sweeps))
