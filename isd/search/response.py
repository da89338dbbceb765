"""Whether a design has a finite stationary response, decided exactly.

The batched evaluator refuses a design whose eigenvalues come within rounding of
the jω axis (:data:`analog.defaults.ZERO_MODE_TOL`): a mode of damping ratio
ζ ≈ 1e-10 (a spring–inerter tank beside a stiff spring, barely coupled to the
damped human) is refused although its response is finite.  "No stationary response"
must be a proof, so such a design is decided here on exact rationals:

* the netlist's own MNA pencil M(s) = G + s·C (:func:`analog.mna.assemble`, each
  element stamping itself; the stamped doubles taken as exact rationals), so any
  linear element is decided, not only R, L and C;
* det M and, by Cramer's rule, every probe's numerator (and the working space's,
  divided by s for its integral), each polynomial got exactly by evaluating the
  determinant in rational arithmetic at integer points and interpolating;
* per output the reduced denominator d/gcd(n, d) (exact gcd over Q): the response is
  finite iff every reduced denominator is strictly Hurwitz (exact Routh array,
  :func:`isd.synthesis.positive_real.strictly_hurwitz`): a pole on or right of the
  jω axis that an output sees, and only that, makes the variance infinite.

The road's shaping filter is stable and drives the source at every frequency, so
it changes none of these decisions; a white-noise feedthrough is the batched
evaluator's structural check (:func:`analog.lyapunov.output_systems`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from isd.defaults import NETLIST_CHECK_RTOL
from isd.search.exact_mna import output_transfers, seat_outputs

__all__ = ["Decision", "check_tolerance", "confirm", "decide", "reevaluate", "settle"]


@dataclass(frozen=True)
class Decision:
    """The exact verdict on a design's stationary response.

    Attributes
    ----------
    finite : bool or None
        True: every output's reduced transfer is strictly stable; False: an output
        sees a pole on or right of the jω axis; None: not decidable here (no such
        input source or node, or a pencil singular at every s).
    reason : str
        What was decided, in words (the output and the pole for an infinite one).
    """

    finite: bool | None
    reason: str


def decide(netlist, source: str, outputs: Sequence[tuple[str, str, str, bool]],
           got=None) -> Decision:
    """Decide exactly whether the outputs have finite stationary variances.

    Parameters
    ----------
    netlist : Netlist
        A flattened linear circuit.
    source : str
        The input source's name (e.g. ``Vbase base 0``).
    outputs : sequence of (name, node_a, node_b, integral)
        v(a) − v(b) (``"0"`` is ground), or its time integral when ``integral`` (the
        working space [m] from velocities [m/s]).  A rate (acceleration) adds a zero,
        no pole: it is decided with its velocity.
    got : optional
        :func:`isd.search.exact_mna.output_transfers` of these outputs, if already made.
    """
    import sympy as sp

    from isd.synthesis.positive_real import strictly_hurwitz

    if got is None:
        got = output_transfers(netlist, source, outputs)
    if isinstance(got, str):
        return Decision(None, got)
    den, numerators = got
    s = den.gen
    for name, a, b, integral in outputs:
        num, d = numerators[a] - numerators[b], den
        if integral:
            d = den * sp.Poly(s, s, domain="QQ")
        if num.is_zero:
            continue
        reduced = sp.quo(d, sp.gcd(num, d))
        if not strictly_hurwitz(reduced):
            axis = sp.gcd(reduced, sp.Poly(reduced.as_expr().subs(s, -s), s, domain="QQ"))
            roots = [complex(r) for r in sp.Poly(axis, s).nroots()] if axis.degree() > 0 else []
            where = ("poles on the jω axis at ω = "
                     + ", ".join(f"{w:.6g}" for w in sorted({abs(r.imag) for r in roots}))
                     + " rad/s" if roots else "a pole right of the jω axis")
            return Decision(False, f"{name} sees {where}: no stationary response")
    return Decision(True, "every output's transfer is strictly stable (exact Routh test)")


def reevaluate(problem, result, final, drive):
    """An optimum the batched evaluator refused, re-decided exactly (:func:`decide`).

    A provably finite response is evaluated by the one-design path (Bartels–Stewart,
    refined) whatever the batched evaluator's rounding-level refusal said, and the
    result gets its metrics, objective and feasibility.

    Parameters
    ----------
    problem : isd.design.optimize.Problem
    result : isd.design.optimize.OptimizationResult
        At the design to decide.
    final : Netlist
        The seat at that design (the stored subcircuit).
    drive : ShapingFilter
        The road through the vehicle.

    Returns
    -------
    result, decision : OptimizationResult, Decision
    """
    import dataclasses

    from isd.seat.models import netlist_metrics
    from isd.seat.roles import roles_of

    roles = roles_of(final)
    outputs = seat_outputs(roles)
    got = output_transfers(final, roles.source, outputs)
    decision = decide(final, roles.source, outputs, got)
    if not decision.finite:
        return result, decision
    try:
        m = netlist_metrics(final, drive, roles)
    except ValueError as exc:  # both float paths refuse a mode within rounding of the jω axis
        return settle(problem, result, final, drive, decision.reason + "; the one-design path "
                      f"refused it too ({exc}; {_rightmost(final)})", got)[:2]
    if not all(math.isfinite(v) for v in m.values()):
        return result, dataclasses.replace(decision, finite=None, reason=decision.reason
                                           + "; yet the one-design path found no finite variance")
    return _with_metrics(problem, result, m), dataclasses.replace(
        decision, reason=decision.reason + "; evaluated by the one-design path (the batched "
        "evaluator refused a mode within rounding of the jω axis)")


def confirm(problem, result, final, drive, refused: str):
    """An optimum the polynomial path evaluated but the one-design verifier refused.

    The verifier (Bartels–Stewart on the netlist's state space) refuses an eigenvalue
    whose real part rounds to ≥ 0; the polynomial path (Routh recursion on the port
    functions) may still evaluate it, e.g. two matched spring–inerter tanks in series
    whose opposed oscillation at ω = √(k/b) barely couples to the rest.  Decided exactly
    (:func:`decide`): a finite response is checked against (or replaced by) the exact H2
    integral (:func:`settle`); a provably infinite one turns the result into no response.

    Parameters
    ----------
    problem : isd.design.optimize.Problem
    result : isd.design.optimize.OptimizationResult
        The optimum, with the polynomial path's finite metrics.
    final : Netlist
        The seat at that design.
    drive : ShapingFilter
        The road through the vehicle.
    refused : str
        The verifier's message.

    Returns
    -------
    result, decision : OptimizationResult, Decision
    rel : float or None
        The stored values' relative difference from the exact integral (None: no check).
    """
    import dataclasses

    from isd.seat.roles import roles_of

    roles = roles_of(final)
    outputs = seat_outputs(roles)
    got = output_transfers(final, roles.source, outputs)
    decision = decide(final, roles.source, outputs, got)
    if decision.finite is False:
        gone = {k: math.inf for k in result.metrics}
        return dataclasses.replace(result, metrics=gone, objective=math.inf,
                                   feasible=False), decision, None
    verdict = decision.reason if decision.finite else f"undecided ({decision.reason})"
    return settle(problem, result, final, drive, f"{verdict}; the one-design path refused it "
                  f"({refused}; {_rightmost(final)})", got)


def settle(problem, result, final, drive, why: str, got=None):
    """The exact H2 integral (:func:`isd.search.exact_h2.exact_metrics`) as the judge of a
    design the float paths refuse or disagree on.

    The stored values stand when they are within :data:`NETLIST_CHECK_RTOL` of the exact
    ones (the seat's RMS and the working space); otherwise the exact values are stored.
    ``got``: the seat's :func:`isd.search.exact_mna.output_transfers`, if already made.

    Returns
    -------
    result, decision : OptimizationResult, Decision
        ``decision.reason`` is ``why`` and what the exact integral found.
    rel : float or None
        The stored values' relative difference from the exact ones (None when no exact
        value exists).
    """
    from isd.design import check
    from isd.search.exact_h2 import exact_metrics
    from isd.seat.roles import roles_of

    try:
        exact = exact_metrics(final, drive, roles_of(final), got)
    except ValueError as exc:
        return result, Decision(None, f"{why}; no exact integral: {exc}"), None
    keys = ("rms.seat", "sws")
    if all(math.isfinite(result.metrics.get(k, math.nan)) for k in keys):
        rel = check.batched_vs_netlist(result.metrics, exact, keys)[0]
        if rel <= NETLIST_CHECK_RTOL:
            return result, Decision(True, f"{why}; the exact H2 integral (rational "
                                    f"arithmetic) agrees with these values to {rel:.2g}"), rel
        why += f"; these values are {rel:.2g} from the exact H2 integral"
    return _with_metrics(problem, result, exact), Decision(
        True, f"{why}; stored: the exact H2 integral (rational arithmetic)"), 0.0


def _with_metrics(problem, result, metrics):
    """``result`` at the same design with ``metrics``: objective, feasibility, margins."""
    import dataclasses

    arrays = {k: np.array([v]) for k, v in metrics.items()}
    J = float(problem.objective.value(arrays, problem.reference)[0])
    feasible = bool(problem.objective.feasible(arrays, problem.reference)[0])
    return dataclasses.replace(result, metrics=dict(metrics), objective=J, feasible=feasible,
                               constraints=problem.objective.margins(metrics, problem.reference))


def _rightmost(net) -> str:
    """The rightmost eigenvalue of ``net``'s state space, in words [1/s]."""
    from analog.mna import assemble
    from analog.statespace import state_space

    try:
        lam = np.linalg.eigvals(state_space(assemble(net)).A)
    except ValueError:  # the reduction to a state space is itself ill-conditioned
        return "no state space to inspect"
    if not lam.size:
        return "no state"
    z = lam[np.argmax(lam.real)]
    if z.imag:
        return f"rightmost eigenvalue {z.real:.3g} ± {abs(z.imag):.6g}j 1/s"
    return f"rightmost eigenvalue {z.real:.3g} 1/s"


def check_tolerance(net, drive=None, roles=None) -> float:
    """The re-check tolerance of an optimum: :data:`NETLIST_CHECK_RTOL`, or the conditioning of its
    stationary variances when that is worse.

    Two estimates, each a property of the design, not of a solver's luck:

    * a mode of damping ratio ζ makes the variance ≈ 1/ζ-sensitive to rounding (its
      resonance gain), so no solver promises better than ~64·eps/ζ (ζ = 3e-10 was seen
      on a spring–inerter loop left almost undamped);
    * the one-design path solves Lyapunov equations by Bartels–Stewart refined once in
      extended precision (:func:`analog.stochastic.solve_lyapunov`); what a second
      refinement step still moves (``c X cᵀ``) estimates the error left (4× that is
      allowed).

    ``drive`` (the road filter) and ``roles`` give the seat probe's and the working
    space's augmented systems; without them only the first estimate is made.  Modes at
    s = 0 (a spring loop's relaxed, undriven preload) carry no variance and are left out.
    """
    import numpy as np

    from analog.mna import assemble
    from analog.statespace import state_space
    from analog.stochastic import augment, relax, solve_lyapunov
    from circuits import Probe
    from isd.seat.models import sws_system

    ss = state_space(assemble(net))
    systems = []
    if drive is not None and roles is not None and ss.order:
        rows = ss.system.output_matrix([Probe.from_text(roles.probes["seat"])])
        systems.append(relax(*augment(ss, roles.source, drive, rows, derivative=True))[:3])
        if roles.sws:
            systems.append(sws_system(ss, drive, roles))
    A = systems[0][0] if systems else ss.A
    lam = np.linalg.eigvals(A) if A.size else np.zeros(0)
    mag = np.abs(lam)
    moving = mag > 1e-9 * mag.max(initial=0.0)
    zeta = (-lam.real[moving] / mag[moving]).min(initial=1.0)
    if not zeta > 0:
        return NETLIST_CHECK_RTOL
    tol = max(NETLIST_CHECK_RTOL, 64 * np.finfo(float).eps / zeta)
    for A, B, C in systems:
        P, X = solve_lyapunov(A, 0.5 * drive.psd * (B @ B.T), refine=2)
        var = (C @ P @ C.T)[0, 0]
        if var > 0:  # what a second refinement step still moves; δ in var is δ/2 in the RMS
            tol = max(tol, 4 * 0.5 * abs((C @ X @ C.T)[0, 0]) / var)
    return float(tol)
