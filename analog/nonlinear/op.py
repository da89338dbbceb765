"""The DC operating point of a nonlinear circuit: Newton, then gmin and source stepping.

As ngspice's CKTop (cktop.c):

1. direct Newton from ``x = 0`` with junctions at their initial voltages (``itl1``);
2. on failure, *dynamic gmin stepping* (Gillespie's): a conductance ``diagGmin`` from
   every node to ground, first ``GMIN_START / GMIN_FACTOR``; each success divides it by a
   factor that grows (×√factor, at most ``gminfactor``) after quick solves and shrinks
   (√factor) after slow ones, down to ``gmin``; a failure backs off to the last success
   with factor ``factor^(1/4)`` and gives up below 1.00005; then a last Newton without it;
3. on failure, *source stepping* (Gillespie's): every source scaled by ``s``, ``s = 0``
   first (with SPICE3 gmin stepping if even that fails), then raised by 0.1 % growing
   ×1.5 after quick solves and halving after slow ones, a failure retreating to the last
   success with a tenth of the raise, until ``s = 1``.

``gminsteps``/``srcsteps`` above 1 take SPICE3's fixed steps (gmin·10^k, k = n … 0).
Each fallback is reported as ngspice reports it (``Note: Starting dynamic gmin
stepping`` …) in :attr:`Solved.notes`.  ``.nodeset`` nodes are held while Newton first
converges, then released (ngspice's MODEINITFIX, then one more pass).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..defaults import (
    GMIN_FACTOR,
    GMIN_START,
    SRC_RAISE,
    SRC_RAISE_AFTER_FAIL,
    SRC_RAISE_MIN,
)
from .device import EvalContext
from .newton import NewtonOptions, Outcome, newton
from .system import Hold, JacobianSolver, NonlinearSystem

__all__ = ["Solved", "solve_op", "nodeset_hold", "failure"]


@dataclass(frozen=True, eq=False)
class Solved:
    """A converged DC point.

    Attributes
    ----------
    x : ndarray
        The solution [V, A].
    states : list
        The groups' states accepted at ``x``.
    iterations : int
        Newton iterations spent (every attempt).
    notes : tuple of str
        The fallbacks used, as ngspice reports them.
    """

    x: np.ndarray
    states: list
    iterations: int
    notes: tuple[str, ...] = ()


def nodeset_hold(nsys: NonlinearSystem) -> Hold | None:
    """The ``.nodeset`` nodes of the netlist as a :class:`Hold` (None without any)."""
    pairs = nsys.mna.netlist.nodeset
    if not pairs:
        return None
    rows = [nsys.mna.node_row(n) for n, _ in pairs]
    keep = [(r, v) for r, (_, v) in zip(rows, pairs) if r is not None]
    if not keep:
        return None
    return Hold(np.array([r for r, _ in keep], dtype=np.intp), np.array([v for _, v in keep]))


class _Attempts:
    """Iterations spent and what was tried, for the notes and the failure message."""

    def __init__(self):
        self.iterations = 0
        self.notes: list[str] = []
        self.tried: list[str] = []
        self.last: Outcome | None = None

    def run(self, *args, **kw) -> Outcome:
        out = newton(*args, **kw)
        self.iterations += out.iterations
        self.last = out
        return out


def solve_op(nsys: NonlinearSystem, rhs: np.ndarray, ctx: EvalContext,
             opts: NewtonOptions, *, x0: np.ndarray | None = None,
             states: Sequence[Any] | None = None, hold: Hold | None = None,
             nodeset: Hold | None = None, max_iter: int | None = None,
             solver: JacobianSolver | None = None, what: str = "DC operating point") -> Solved:
    """The DC solution of ``F(x) = 0`` with ngspice's fallbacks (see the module).

    Parameters
    ----------
    nsys : NonlinearSystem
    rhs : ndarray
        ``B u`` at full source values [A or V].
    ctx : EvalContext
        ``source_factor`` is set here during source stepping.
    opts : NewtonOptions
    x0 : ndarray, optional
        Starting point of the direct attempt (default 0); the fallbacks start from 0.
    states : sequence, optional
        The groups' states (default their initial ones).
    hold : Hold, optional
        Nodes held throughout (a transient's ``.ic``).
    nodeset : Hold, optional
        Nodes held until the first convergence, then released.
    max_iter : int, optional
        The direct attempt's limit (default ``itl1``, raised to ngspice's floor).
    solver : JacobianSolver, optional
    what : str
        What is solved, for the error message ("DC operating point", ".dc point …").

    Raises
    ------
    ConvergenceError
        Every fallback failed.
    """
    import dataclasses

    states = list(nsys.initial_states() if states is None else states)
    solver = solver or JacobianSolver(nsys.size, nsys.mna.is_sparse)
    itl = opts.limit("itl1") if max_iter is None else max_iter
    itl2 = opts.limit("itl2")
    zero = np.zeros(nsys.size)
    att = _Attempts()

    def attempt(x_start, limit, s=1.0, dg=0.0, init=True) -> Outcome:
        c = ctx if s == ctx.source_factor else dataclasses.replace(ctx, source_factor=s)
        if nodeset is not None:
            out = att.run(nsys, x_start, s * rhs, c, states, opts, limit, init_junctions=init,
                          diag_gmin=dg, hold=_merged(nodeset, hold), solver=solver)
            if not out.converged:
                return out
            x_start, init = out.x, False
        out = att.run(nsys, x_start, s * rhs, c, states, opts, limit, init_junctions=init,
                      diag_gmin=dg, hold=hold, solver=solver)
        return out

    def done(out: Outcome) -> Solved:
        accepted = out.states or [g.accept(out.x, ctx, s) for g, s in zip(nsys.groups, states)]
        return Solved(out.x, accepted, att.iterations, tuple(att.notes))

    if not opts.noopiter:
        out = attempt(zero if x0 is None else x0, itl)
        if out.converged:
            return done(out)
        att.tried.append(f"Newton ({out.iterations} iterations)")
    if opts.gminsteps >= 1:
        out = (_dynamic_gmin if opts.gminsteps == 1 else _spice3_gmin)(
            attempt, att, opts, zero, itl, itl2)
        if out is not None and out.converged:
            return done(out)
    if opts.srcsteps >= 1:
        out = _gillespie_src(attempt, att, opts, zero, itl2) if opts.srcsteps == 1 else \
            _spice3_src(attempt, att, opts, zero, itl2)
        if out is not None and out.converged:
            return done(out)
    raise failure(nsys, att.last, att.tried, what, att.iterations)


def _merged(a: Hold, b: Hold | None) -> Hold:
    if b is None:
        return a
    return Hold(np.concatenate([a.rows, b.rows]), np.concatenate([a.values, b.values]))


def _dynamic_gmin(attempt, att: _Attempts, opts: NewtonOptions, zero, itl, itl2):
    att.notes.append("Note: Starting dynamic gmin stepping")
    factor = GMIN_FACTOR
    old_gmin, gmin = GMIN_START, GMIN_START / GMIN_FACTOR
    target = opts.gmin
    x = zero
    good = zero
    init = True
    while True:
        out = attempt(x, itl2, dg=gmin, init=init)
        if out.converged:
            init = False
            x = good = out.x
            if gmin <= target:
                break
            if out.iterations <= itl2 // 4:
                factor = min(factor * math.sqrt(factor), GMIN_FACTOR)
            if out.iterations > 3 * itl2 // 4:
                factor = math.sqrt(factor)
            old_gmin = gmin
            if gmin < factor * target:
                factor, gmin = gmin / target, target
            else:
                gmin /= factor
        else:
            if factor < 1.00005:
                att.notes.append("Warning: Last gmin step failed")
                att.tried.append(f"dynamic gmin stepping (failed at gmin = {gmin:.4g} S)")
                att.notes.append("Warning: Dynamic gmin stepping failed")
                return None
            factor = math.sqrt(math.sqrt(factor))
            gmin = old_gmin / factor
            x = good
    out = attempt(x, itl, init=False)
    if out.converged:
        att.notes.append("Note: Dynamic gmin stepping completed")
    else:
        att.tried.append("dynamic gmin stepping (the last step, without it, failed)")
        att.notes.append("Warning: Dynamic gmin stepping failed")
    return out


def _spice3_gmin(attempt, att: _Attempts, opts: NewtonOptions, zero, itl, itl2, s=1.0):
    att.notes.append("Note: Starting gmin stepping")
    gmin = opts.gmin * GMIN_FACTOR ** opts.gminsteps
    x, init = zero, True
    for _ in range(opts.gminsteps + 1):
        out = attempt(x, itl2, s=s, dg=gmin, init=init)
        if not out.converged:
            att.notes.append("Warning: gmin step failed")
            break
        x, init = out.x, False
        gmin /= GMIN_FACTOR
    out = attempt(x, itl, s=s, init=init)
    if out.converged:
        att.notes.append("Note: gmin stepping completed")
    else:
        att.tried.append(f"gmin stepping ({opts.gminsteps} steps)")
        att.notes.append("Warning: gmin stepping failed")
    return out


def _gillespie_src(attempt, att: _Attempts, opts: NewtonOptions, zero, itl2):
    att.notes.append("Note: Starting source stepping")
    raise_, conv = SRC_RAISE, 0.0
    out = attempt(zero, itl2, s=0.0)
    if not out.converged:
        # gmin stepping (SPICE3's, 10 decades) for the solution with every source at zero
        x, init, gmin = zero, True, opts.gmin * 1e10
        for _ in range(11):
            out = attempt(x, itl2, s=0.0, dg=gmin, init=init)
            if not out.converged:
                break
            x, init = out.x, False
            gmin /= 10.0
    if not out.converged:
        att.tried.append("source stepping (no solution with the sources at zero)")
        att.notes.append("Warning: source stepping failed")
        return None
    good = out.x
    s = conv + raise_
    while True:
        out = attempt(good, itl2, s=s, init=False)
        if out.converged:
            conv, good = s, out.x
            s = conv + raise_
            if out.iterations <= itl2 // 4:
                raise_ *= 1.5
            if out.iterations > 3 * itl2 // 4:
                raise_ *= 0.5
        else:
            if s - conv < 1e-8:
                break
            raise_ = min(raise_ / 10.0, SRC_RAISE_AFTER_FAIL)
            s = conv
        s = min(s, 1.0)
        if not (raise_ >= SRC_RAISE_MIN and conv < 1.0):
            break
    if conv != 1.0:
        att.tried.append(f"source stepping (reached {100 * conv:.4g} % of the sources)")
        att.notes.append("Warning: source stepping failed")
        return None
    att.notes.append("Note: Source stepping completed")
    return Outcome(good, True, 0)


def _spice3_src(attempt, att: _Attempts, opts: NewtonOptions, zero, itl2):
    att.notes.append("Note: Starting source stepping")
    x, init = zero, True
    for k in range(opts.srcsteps + 1):
        s = k / opts.srcsteps
        out = attempt(x, itl2, s=s, init=init)
        if not out.converged:
            att.tried.append(f"source stepping (failed at {100 * s:.4g} % of the sources)")
            att.notes.append("Warning: source stepping failed")
            return None
        x, init = out.x, False
    att.notes.append("Note: Source stepping completed")
    return out


def failure(nsys: NonlinearSystem, last: Outcome | None, tried: Sequence[str], what: str,
            iterations: int):
    """The :class:`~analog.errors.ConvergenceError` of a failed solve: located at the
    device most off (the one failing its own test, else a nonlinear element on the
    unknown most off), naming that unknown, the iterations and what was tried."""
    from ..errors import ConvergenceError

    labels = nsys.labels()
    unknown = labels[last.worst] if last is not None and 0 <= last.worst < len(labels) else ""
    device = last.device if last is not None else ""
    netlist = nsys.mna.netlist
    element = netlist.element(device) if device and device in netlist else None
    if element is None and unknown.startswith("v("):
        node = unknown[2:-1]
        keys = {k for g in nsys.groups for k in g.keys}
        on = [e for e in netlist.elements if node in e.nodes]
        element = next((e for e in on if e.key in keys), on[0] if on else None)
    if element is None and unknown.startswith("i("):
        name = unknown[2:-1]
        element = netlist.element(name) if name in netlist else None
    where = f"{element.loc.path}:{element.loc.line}:{element.loc.col}: " \
        if element is not None and element.loc.line > 0 else f"{netlist.path}: "
    why = "a singular Jacobian" if last is not None and last.singular else \
        f"{unknown or 'no unknown'} still moving" if unknown else \
        f"device {device} failing its convergence test"
    dev = f"; device {element.name}" if element is not None else ""
    msg = (f"{where}{what}: no convergence ({why}{dev}) after {iterations} Newton "
           f"iterations; tried: {', '.join(tried) or 'Newton'}")
    return ConvergenceError(msg, unknown, element.name if element is not None else "")


def context(mna, opts: NewtonOptions, temp: float | None = None) -> EvalContext:
    """The DC context of a circuit: its temperature, ``gmin`` and the device tests'
    ``reltol``/``abstol``."""
    return EvalContext(mode="dc", gmin=opts.gmin, temp=mna.temp if temp is None else temp,
                       tnom=mna.tnom, reltol=opts.reltol, abstol=opts.abstol)


def op(circuit, u: np.ndarray | None = None, *, kinds=None):
    """The DC operating point of a nonlinear netlist (:func:`analog.op` dispatches here).

    Parameters
    ----------
    circuit : Netlist, MnaSystem or NonlinearSystem
    u : array_like, optional
        Source values [V or A] in ``inputs`` order (default: their DC values).
    kinds : mapping, optional
        Element class → group builder (default :data:`~analog.nonlinear.device.KINDS`).

    Returns
    -------
    OpResult
        With ``notes`` saying which fallbacks were used.
    """
    from ..results import OpResult
    from .system import build

    nsys = circuit if isinstance(circuit, NonlinearSystem) else build(circuit, kinds)
    opts = NewtonOptions.of(nsys.mna.netlist)
    uu = nsys.mna.dc_vector() if u is None else np.asarray(u, dtype=float)
    solved = solve_op(nsys, nsys.mna.B @ uu, context(nsys.mna, opts), opts,
                      nodeset=nodeset_hold(nsys))
    return OpResult(solved.x, nsys.mna, solved.notes, solved.iterations)


def small_signal(mna, kinds=None):
    """The small-signal system of a nonlinear circuit about its operating point
    (``G + ∂f/∂x``, ``C + ∂q/∂x``): what ``.ac`` and ``.tf`` solve; and its notes."""
    from .system import build, linearised

    nsys = build(mna, kinds)
    opts = NewtonOptions.of(nsys.mna.netlist)
    ctx = context(nsys.mna, opts)
    solved = solve_op(nsys, nsys.mna.B @ nsys.mna.dc_vector(), ctx, opts,
                      nodeset=nodeset_hold(nsys))
    return linearised(nsys, solved.x, ctx, solved.states), solved.notes
