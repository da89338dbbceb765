"""Variable-step transient of a nonlinear circuit, as ngspice 39's ``DCtran``.

``G x + f(x) + d/dt (C x + q(x)) = B u(t)`` is integrated on the charges
(:mod:`analog.nonlinear.integrate`: trapezoidal by default, Gear 2 with
``.options method=gear``), one Newton solve per time point (at most ``itl4``
iterations raised to ngspice's floor of 100: the core's Newton,
:func:`analog.nonlinear.newton.newton`, on :class:`~analog.nonlinear.system.NonlinearSystem`
with the formula's ``a0·(C x + q)`` and history terms), from the core's operating point
(:func:`analog.nonlinear.op.solve_op`: gmin and source stepping, ``.nodeset``; ``.ic``
nodes held).  The step follows ngspice's
rules (``dctran.c``, ``cktterr.c``, ``ckttrunc.c``):

* the first step is ``min(tstop/100, tstep)/10``, cut to a tenth of the
  distance to the next breakpoint and by 10 again (the operating point is a
  breakpoint); the first point is accepted without an error check;
* the step never exceeds ``tmax`` (default ``min(tstep, (tstop − tstart)/50)``);
* after each point the truncation error of every charge state (and a group's
  own ``max_step``, a switch nearing its threshold) gives the next step, at most
  twice the last; below 0.9 of the step taken the point is rejected and redone
  with the smaller step; order 2 is tried after each accepted order-1 point;
* a Newton failure cuts the step by 8 and returns to order 1; a step below
  ``delmin = 1e-11·tmax`` twice in a row is a :class:`ConvergenceError`
  ("timestep too small") that names the time, the unknown and the device;
* breakpoints (every source waveform's, :func:`analog.waveforms.breakpoints`, the
  groups' ``breakpoints``) are landed on exactly; after each the order drops to
  1 and the step to a tenth of the smaller of the step before and the gap to the
  next breakpoint.

The output times (``tstart + k·tstep`` and ``tstop``, or the ``times`` asked
for) are landed on as well, without the breakpoints' order and step cut, so the
result holds the solution there (not an interpolation) in the linear transient's
own :class:`analog.transient.TranResult`.
"""
from __future__ import annotations

import dataclasses
import math
from collections import deque
from typing import Any, Sequence

import numpy as np

from circuits import Netlist, Probe, TranSpec
from circuits.elements import Pulse, Pwl, Source, TrNoise
from circuits.sourcewaves import pwl_values

from ..defaults import TRTOL
from ..errors import AnalysisError
from ..mna import MnaStamper, MnaSystem, assemble
from ..results import TranResult, _probe, default_probes, tran_spec
from ..trnoise import noise_paths
from .device import EvalContext
from .integrate import coefficients, next_steps
from .newton import NewtonOptions, Outcome, newton
from .op import context, failure, nodeset_hold, solve_op
from .system import Hold, JacobianSolver, NonlinearSystem, build

__all__ = ["tran", "Options"]

#: the ``maxUlps`` of ngspice's AlmostEqualUlps test "at a breakpoint"
_ULPS = 100


def _almost_equal(a: float, b: float) -> bool:
    if a == b:
        return True
    return abs(a - b) <= _ULPS * math.ulp(max(abs(a), abs(b)))


class Options:
    """The ``.options`` the transient reads, with ngspice's defaults: the Newton ones
    (:class:`~analog.nonlinear.newton.NewtonOptions`: ``reltol abstol vntol chgtol itl1
    itl4 gmin`` …) and ``trtol method maxord``."""

    def __init__(self, netlist: Netlist, method: str | None = None):
        opt = netlist.option
        self.newton = NewtonOptions.of(netlist)
        for name in ("reltol", "abstol", "vntol", "chgtol", "gmin"):
            setattr(self, name, getattr(self.newton, name))
        self.itl4 = self.newton.limit("itl4")
        trtol = opt("trtol", None)
        self.trtol = TRTOL if trtol is None else float(trtol)
        if method is not None:
            if method not in ("trap", "gear2"):
                raise AnalysisError(f"--method {method}: a circuit with diodes, switches or "
                                    "behavioural sources integrates by trap or gear2 "
                                    "(ngspice's DCtran)")
            method = "gear" if method == "gear2" else method
        else:
            method = str(opt("method", "trap") or "trap").lower()
        if method in ("trap", "trapezoidal"):
            self.method = "trap"
        elif method == "gear":
            self.method = "gear"
        else:
            raise AnalysisError(f".options method={method}: ngspice 39 knows trap and gear")
        maxord = opt("maxord", None)
        self.maxord = max(1, min(2, int(2 if maxord is None else float(maxord))))


def _sources(system: MnaSystem, spec: TranSpec, rng: np.random.Generator, noise):
    """``u(t)`` [V or A] of every independent source, one call per time point; ``noise``
    holds the TRNOISE realisations (:func:`analog.trnoise.noise_paths`)."""
    from ..waveforms import source_values

    srcs: list[Source] = [system.source(n) for n in system.inputs]
    one = np.zeros(1)
    # a PWL's points as arrays once (np.interp would convert its tuples at every call: a
    # road of 20 000 points costs 0.1 ms a point); a DC source is its value
    fast: dict[int, Any] = {}
    for j, s in enumerate(srcs):
        if s.waveform is None:
            fast[j] = float(s.dc or 0.0)
        elif isinstance(s.waveform, Pwl):
            fast[j] = dataclasses.replace(s.waveform, times=np.asarray(s.waveform.times, float),
                                          values=np.asarray(s.waveform.values, float))

    def u(t: float) -> np.ndarray:
        out = np.empty(len(srcs))
        one[0] = t
        for j, s in enumerate(srcs):
            f = fast.get(j)
            if f is not None:
                out[j] = f if isinstance(f, float) else pwl_values(f, t)
            elif j in noise:
                out[j] = noise[j](t)
            else:
                out[j] = source_values(s, one, spec.tstep, spec.tstop, rng)[0]
        return out

    return u


def _charge_states(system: MnaSystem) -> np.ndarray:
    """Rows ``S`` with ``S x`` = the linear charge states ngspice checks: each capacitor's
    charge (its row at its first non-ground node) and each branch row's flux (an
    inductor's, mutual terms included)."""
    st = MnaStamper(system.nodes, system.branches, system.inputs, False, system.temp,
                    system.tnom)
    n, n_nodes = system.size, len(system.nodes)
    rows: list[np.ndarray] = []
    for e in system.netlist.elements:
        before = len(st.c)
        e.stamp(st)
        trip = [t for t in st.c[before:] if t[0] < n_nodes]
        if trip:
            first = trip[0][0]
            row = np.zeros(n)
            for r, c, v in trip:
                if r == first:
                    row[c] += v
            rows.append(row)
    C = system.C.toarray() if system.is_sparse else np.asarray(system.C)
    for b in range(n_nodes, n):
        if np.any(C[b] != 0):
            rows.append(C[b].copy())
    return np.array(rows).reshape(len(rows), n)


def _breakpoints(system: MnaSystem, nsys: NonlinearSystem, spec: TranSpec,
                 min_break: float, noise) -> list[float]:
    """Sorted breakpoints in [0, tstop], merged within ``min_break`` keeping the earlier
    (ngspice's CKTsetBreak).

    Of the sources, ngspice 39 breaks only at PULSE corners, PWL points and TRNOISE
    samples and RTS switches (``noise``, by input index; ``vsrcacct.c``: SIN, EXP, SFFM and AM set none, a delayed SIN's start
    included); so does this transient, whose steps then follow ngspice's.
    """
    from ..waveforms import breakpoints

    times = [0.0, spec.tstop]
    for j, name in enumerate(system.inputs):
        src = system.source(name)
        if isinstance(src.waveform, (Pulse, Pwl, TrNoise)):
            times += [float(b) for b in breakpoints(src, spec.tstep, spec.tstop)]
        if j in noise:
            times += noise[j].switches.tolist()
    for g in nsys.groups:
        times += [float(b) for b in g.breakpoints(spec.tstop)]
    out: list[float] = []
    for t in sorted(b for b in times if 0.0 <= b <= spec.tstop):
        if not out or t - out[-1] > min_break:
            out.append(t)
    if out[-1] < spec.tstop:
        out[-1] = spec.tstop if spec.tstop - out[-1] <= min_break else out[-1]
        if out[-1] != spec.tstop:
            out.append(spec.tstop)
    return out


def _initial(nsys: NonlinearSystem, spec: TranSpec, u0: np.ndarray, opts: Options
             ) -> tuple[np.ndarray, list[Any], tuple[str, ...]]:
    """The state at t = 0, the groups' states there and the operating point's notes: the
    operating point (:func:`~analog.nonlinear.op.solve_op`, ``.ic`` nodes held
    throughout, ``.nodeset`` ones until the first convergence), or with ``uic`` the
    ``.ic`` and element ``ic=`` values as the linear path sets them."""
    system = nsys.mna
    ctx = context(system, opts.newton)
    if spec.uic:
        from ..initial import uic_state
        x = uic_state(system)
        states = [g.accept(x, ctx, s) for g, s in zip(nsys.groups, nsys.initial_states())]
        return x, states, ()
    held = None
    if system.netlist.ic:
        pairs = [(system.node_row(n), v) for n, v in system.netlist.ic]
        pairs = [(r, v) for r, v in pairs if r is not None]
        held = Hold(np.array([r for r, _ in pairs], dtype=np.intp),
                    np.array([v for _, v in pairs], dtype=float))
    solved = solve_op(nsys, system.B @ u0, ctx, opts.newton, hold=held,
                      nodeset=nodeset_hold(nsys), what="the transient's operating point")
    return solved.x, solved.states, solved.notes


def tran(circuit: Netlist | MnaSystem, spec: TranSpec | None = None, *,
         probes: Sequence[Probe | str] | None = None, times: np.ndarray | None = None,
         at_steps: bool = False, kinds=None, rng: np.random.Generator | None = None,
         method: str | None = None) -> TranResult:
    """Transient analysis of a circuit with nonlinear elements.

    Parameters
    ----------
    circuit : Netlist or MnaSystem
    spec : TranSpec, optional
        ``.tran tstep tstop [tstart [tmax]] [uic]`` [s] (default: the netlist's card).
    probes : sequence of Probe or str, optional
        Outputs (default: ``.print tran`` outputs, else every node voltage).
    times : array of float, optional
        Output times [s] in ``[0, tstop]`` instead of ``tstart + k·tstep`` (e.g.
        another simulator's own points); each is landed on.
    at_steps : bool
        Output every accepted time point instead (ngspice's rawfile without ``interp``).
    kinds : mapping, optional
        Element class → group builder (default :data:`analog.nonlinear.device.KINDS`).
    rng : numpy.random.Generator, optional
        TRNOISE samples (default: seeded from ``.options seed=``, else 0).
    method : {"trap", "gear2"}, optional
        The integration formula instead of ``.options method=`` (``gear2`` is ngspice's
        ``gear`` at order 2).

    Returns
    -------
    TranResult
        ``method`` is ``"trap"`` or ``"gear"``; ``steps`` accepted and ``rejected``
        points are in ``result.stats``.
    """
    system = circuit if isinstance(circuit, MnaSystem) else assemble(circuit)
    from ..tline import has_lines
    if has_lines(system.netlist):  # the DC stamp alone would make each line a wire
        raise AnalysisError("T lines are not supported in ngspice's variable-step transient "
                            "(a circuit with diodes, switches or B sources, or --method "
                            "ngspice); drop --method ngspice, or model the line by L-C sections")
    spec = tran_spec(system, spec)
    plist = [_probe(p) for p in probes] if probes else default_probes(system, "tran")
    L = system.output_matrix(plist)
    opts = Options(system.netlist, method)
    nsys = build(system, kinds)
    if rng is None:
        rng = np.random.default_rng(int(system.netlist.option("seed", 0) or 0))
    noise = noise_paths([system.source(n) for n in system.inputs], spec.tstep, spec.tstop, rng)
    u = _sources(system, spec, rng, noise)
    run = _Run(nsys, spec, opts, u, times, at_steps, noise)
    ts, xs = run.go()
    keep = ts >= spec.tstart - 1e-12 * spec.tstop if times is None else np.ones(len(ts), bool)
    ts, xs = ts[keep], xs[keep]
    y = xs @ L.T
    inputs = np.array([u(t) for t in ts]).reshape(len(ts), len(system.inputs))
    return TranResult(ts, {p.text: y[:, k] for k, p in enumerate(plist)}, inputs, system,
                      opts.method, {"steps": run.accepted, "rejected": run.rejected,
                                    "newton_failures": run.failures, "notes": run.notes})


class _Run:
    """One run of the step loop (the state ngspice keeps in its CKTcircuit)."""

    def __init__(self, nsys: NonlinearSystem, spec: TranSpec, opts: Options, u, times,
                 at_steps: bool = False, noise=None):
        self.nsys, self.spec, self.opts, self.u = nsys, spec, opts, u
        self.at_steps = at_steps
        self.max_step = spec.tmax if spec.tmax else min(spec.tstep, (spec.tstop - spec.tstart) / 50)
        self.delmin = 1e-11 * self.max_step
        self.min_break = 10.0 * self.delmin
        self.breaks = _breakpoints(nsys.mna, nsys, spec, self.min_break, noise or {})
        if at_steps:
            out = np.zeros(0)
        elif times is None:
            n_out = math.floor((spec.tstop - spec.tstart) / spec.tstep + 1e-9)
            out = spec.tstart + spec.tstep * np.arange(n_out + 1)
            if spec.tstop - out[-1] > 1e-9 * spec.tstep:
                out = np.append(out, spec.tstop)
        else:
            out = np.unique(np.clip(np.asarray(times, dtype=float), 0.0, spec.tstop))
        self.out = out
        self.S = _charge_states(nsys.mna)
        self.accepted = self.rejected = self.failures = 0
        self.notes: tuple[str, ...] = ()

    # the charge states ngspice checks: linear ones and the devices' (by row)
    def _states(self, x: np.ndarray, qdev: np.ndarray) -> np.ndarray:
        if not len(self.dev_rows):
            return self.S @ x
        return np.concatenate([self.S @ x, qdev[self.dev_rows]])

    def go(self) -> tuple[np.ndarray, np.ndarray]:
        nsys, spec, opts = self.nsys, self.spec, self.opts
        system = nsys.mna
        x, gstates, self.notes = _initial(nsys, spec, self.u(0.0), opts)
        ctx0 = EvalContext(mode="tran", time=0.0, gmin=opts.gmin, temp=system.temp,
                           tnom=system.tnom)
        solver = JacobianSolver(nsys.size, system.is_sparse)
        self.dev_rows = nsys.charge_rows(x, ctx0, gstates)
        qdev = nsys.device_charges(x, ctx0, gstates)
        # histories, newest first: row charges and currents; charge states and currents
        hq = [system.C @ x + qdev]
        hi = np.zeros(nsys.size)
        s0 = self._states(x, qdev)
        hs = [s0, s0, s0, s0]
        si = np.zeros(len(s0))
        xs_hist = [x, x]
        x_last = x  # the last Newton solution, accepted or not (ngspice's CKTrhsOld)
        iterates = [bool(getattr(g, "iterates", False)) for g in nsys.groups]
        steps = [self.max_step] * 4

        t = 0.0
        delta = min(spec.tstop / 100, spec.tstep) / 10
        save_delta = spec.tstop / 50
        order = 1
        first = True
        breaks = deque(self.breaks)  # popped from the left: a road's PWL has 20 000
        out_times = self.out.tolist()
        out_t: list[float] = []
        out_x: list[np.ndarray] = []
        oi = 0
        planned = None
        while True:
            # record the output times this point lands on
            if self.at_steps and (t > 0 or not spec.uic):  # ngspice writes no t = 0 with uic
                out_t.append(t)
                out_x.append(x)
            while oi < len(out_times) and out_times[oi] <= t + self.min_break:
                if abs(out_times[oi] - t) <= self.min_break:
                    out_t.append(out_times[oi])
                    out_x.append(x)
                oi += 1
            if t > breaks[0]:
                breaks.popleft()
            if abs(t - spec.tstop) < self.min_break or _almost_equal(t, spec.tstop):
                break
            delta = min(delta, self.max_step)
            if _almost_equal(t, breaks[0]) or breaks[0] - t <= self.delmin:
                order = 1
                delta = min(delta, 0.1 * min(save_delta, breaks[1] - breaks[0]))
                if first:
                    if spec.uic:
                        self._set_break(breaks, t, spec.tstep)
                    delta /= 10
            while len(breaks) > 1 and (_almost_equal(breaks[0], t) or breaks[0] <= t + self.min_break):
                breaks.popleft()
            target = None
            if t + delta > breaks[0]:
                save_delta = delta
                delta = breaks[0] - t
                target = breaks[0]
            # land on the next output time, without a breakpoint's cuts
            planned = None
            if oi < len(out_times) and t + delta > out_times[oi] + self.min_break \
                    and out_times[oi] - t > self.min_break:
                planned = delta
                delta = out_times[oi] - t
                target = out_times[oi]
            steps = [delta] + steps[:5]
            olddelta_target = delta
            while True:
                olddelta = delta
                # a step cut to land on a time lands on it exactly
                t_new = target if target is not None and delta == olddelta_target else t + delta
                steps[0] = delta
                co = coefficients(opts.method, order, delta, steps[1])
                hist = co.history(hq[:len(co.a_old)], hi)
                ctx = EvalContext(mode="tran", time=t_new, gmin=opts.gmin, temp=system.temp,
                                  tnom=system.tnom)
                # ngspice's devices predict from the last two points (DEVpred)
                xp = xs_hist[0] + (xs_hist[0] - xs_hist[1]) * (delta / steps[1]) if not first \
                    else xs_hist[0]
                # the first load of a point (MODEINITPRED) decides a switch's state from the
                # last solution Newton reached, a rejected attempt's included (swload.c reads
                # CKTrhsOld), and the state accepted at the last point
                pre = [g.accept(x_last, ctx, st) if it else st
                       for g, st, it in zip(nsys.groups, gstates, iterates)]
                res = newton(nsys, xp, system.B @ self.u(t_new), ctx, pre, opts.newton,
                             opts.itl4, solver=solver, a0=co.a0, hist=hist, predicted=True)
                x_last = res.x
                if not res.converged:
                    self.failures += 1
                    delta /= 8
                    order = 1
                    fail = res
                else:
                    x_new = res.x
                    qdev = nsys.device_charges(x_new, ctx, gstates)
                    q_new = system.C @ x_new + qdev
                    i_new = co.a0 * q_new + hist
                    s_new = self._states(x_new, qdev)
                    s_hist = co.history(hs[:len(co.a_old)], si)
                    si_new = co.a0 * s_new + s_hist
                    if first:
                        hs = [hs[0]] * 4
                        first = False
                        accepted = True
                        newdelta = delta
                    else:
                        # order 1 asks for order 2's estimate too: one pass gives both
                        both = order == 1 and opts.maxord > 1
                        ltes = self._lte((1, 2) if both else (order,), [s_new] + hs, si_new,
                                         si, steps)
                        lte = ltes[0]
                        dev = self._device_limit(x_new, xs_hist[0], delta, res.states)
                        newdelta = min(2 * delta, lte, dev)
                        accepted = newdelta > 0.9 * delta
                        if accepted and both:
                            # ngspice keeps the order-2 estimate, also when it stays at 1
                            newdelta = min(2 * delta, ltes[1], dev)
                            order = 2 if newdelta > 1.05 * delta else 1
                        if accepted and planned is not None:
                            newdelta = min(max(newdelta, planned), lte, dev)
                    if accepted:
                        self.accepted += 1
                        t = t_new
                        x = x_new
                        hq = [q_new] + hq[:2]
                        hi = i_new
                        hs = [s_new] + hs[:3]
                        si = si_new
                        xs_hist = [x_new, xs_hist[0]]
                        gstates = res.states
                        delta = newdelta
                        break
                    self.rejected += 1
                    delta = newdelta
                    fail = None
                if delta <= self.delmin:
                    if olddelta > self.delmin:
                        delta = self.delmin
                    else:
                        raise self._too_small(fail, t, olddelta)
        if not out_t:
            return np.zeros(0), np.zeros((0, nsys.size))
        return np.array(out_t), np.array(out_x)

    def _lte(self, orders: tuple[int, ...], s: list[np.ndarray], i_now, i_prev, steps
             ) -> tuple[float, ...]:
        o, top = self.opts, max(orders)
        return next_steps(o.method, orders, s[:top + 2], i_now, i_prev, steps[:top + 1],
                          o.trtol, o.reltol, o.abstol, o.chgtol)

    def _device_limit(self, x, x_prev, h, states) -> float:
        """The groups' own step limits (optional ``max_step``: a switch near its threshold),
        from the states Newton left at the new point ``x`` (ngspice's SWtrunc reads
        ``CKTstate0``)."""
        out = np.inf
        for g, st in zip(self.nsys.groups, states):
            f = getattr(g, "max_step", None)
            if f is not None:
                out = min(out, float(f(x, x_prev, h, st)))
        return out

    def _too_small(self, fail: Outcome | None, t: float, h: float):
        """The :class:`~analog.errors.ConvergenceError` of a step below ``delmin`` twice
        (ngspice's "timestep too small"): where Newton last failed (the unknown, the
        device, located at its card), the time and what was tried."""
        what = (f"transient at t = {t + h:.6g} s: timestep too small ({h:.3g} s ≤ delmin "
                f"{self.delmin:.3g} s)")
        tried = [f"steps cut by 8 after each failed Newton ({self.opts.itl4} iterations "
                 f"each, itl4), {self.failures} failures, order 1"]
        if fail is not None:
            return failure(self.nsys, fail, tried, what, fail.iterations)
        from ..errors import ConvergenceError

        return ConvergenceError(f"{self.nsys.mna.netlist.path}: {what}: the truncation error "
                                f"of the charges needs a smaller step (trtol = "
                                f"{self.opts.trtol:g}, reltol = {self.opts.reltol:g})")

    def _set_break(self, breaks: deque, t: float, when: float) -> None:
        for k, b in enumerate(breaks):
            if b > when:
                if b - when <= self.min_break:
                    breaks[k] = when
                elif k == 0 or when - breaks[k - 1] > self.min_break:
                    breaks.insert(k, when)
                return
