"""The gradient polish of an optimum: a local method from a swarm's (or any) result, with
exact gradients (:meth:`isd.design.optimize.Problem.smooth_parts`)."""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from isd.defaults import POLISH_FEASIBLE_WITHIN, POLISH_FTOL, POLISH_ITERATIONS
from isd.design.optimize import OptimizationResult, Problem, _replace_time, _result
from isd.errors import IsdError


def polish(problem: Problem, start: OptimizationResult, maxiter: int = POLISH_ITERATIONS,
           stall: tuple[int, float] | None = None) -> OptimizationResult:
    """A local gradient method from a result, with exact gradients; kept only if it improves J.

    Without constraints: L-BFGS-B on J over the unit cube (log space for log
    variables).  With constraints the exact penalty has a kink where the optimum
    usually sits (an active SWS limit), so the constraints are given to SLSQP as
    smooth inequalities ``m/bound − 1 ≤ 0`` with their own exact gradients.

    ``stall = (n, rtol)`` also stops a constrained polish once its best feasible objective
    has improved by less than ``rtol`` (relative) over its last ``n`` iterations (a flat
    valley where SLSQP would spend its remaining iterations on digits beyond the search's).
    """
    from scipy.optimize import minimize

    t0 = time.perf_counter()
    x0 = problem.encode(start.design)
    n0 = problem.evaluations
    bounds = [(0.0, 1.0)] * len(x0)
    if problem.objective.constraints:
        memo: dict[bytes, tuple] = {}    # x → (f, ∇f, g, ∇g): where a gradient was asked
        values: dict[bytes, tuple] = {}  # x → (f, g): the line search's trial points

        best = [np.inf, x0]  # the best feasible point met: kept if a later point fails

        def seen(x, f, g):
            if f < best[0] and np.all(g <= 0.0):
                best[:] = [f, np.clip(x, 0, 1).copy()]

        def parts(x):
            key = np.clip(x, 0, 1).tobytes()
            if key not in memo:
                memo[key] = problem.smooth_parts(np.clip(x, 0, 1))
                seen(x, memo[key][0], memo[key][2])
            return memo[key]

        def value(x):
            key = np.clip(x, 0, 1).tobytes()
            if key in memo:
                f, _, g, _ = memo[key]
                return f, g
            if key not in values:
                try:
                    values[key] = problem.smooth_values(np.clip(x, 0, 1))
                except ArithmeticError:  # the gradient's path may still accept it: as before
                    f, _, g, _ = parts(x)
                    return f, g
                seen(x, *values[key])
            return values[key]

        cons = [{"type": "ineq", "fun": lambda x: -value(x)[1], "jac": lambda x: -parts(x)[3]}]
        iterations = [0]

        trail: list[float] = []  # the best feasible objective after each iteration

        def check(xk):  # after each iteration: an infeasible start that stays infeasible stops
            iterations[0] += 1
            if (not start.feasible and not np.isfinite(best[0])
                    and iterations[0] >= POLISH_FEASIBLE_WITHIN):
                raise _Infeasible(np.clip(xk, 0, 1).copy())
            trail.append(best[0])
            if stall is not None and len(trail) > stall[0] and np.isfinite(trail[-1]) \
                    and trail[-1 - stall[0]] - trail[-1] <= stall[1] * abs(trail[-1]):
                raise _Stalled()

        try:
            res = minimize(lambda x: value(x)[0], x0, jac=lambda x: parts(x)[1], method="SLSQP",
                           bounds=bounds, constraints=cons, callback=check,
                           options={"maxiter": maxiter, "ftol": POLISH_FTOL})
        except ArithmeticError as exc:  # a point without a gradient: the best one before it
            res = _NoMove(best[1], f"stopped: {exc}")
        except _Infeasible as stop:
            res = _NoMove(stop.x, f"stopped: no feasible point in {iterations[0]} iterations",
                          iterations[0])
        except _Stalled:
            res = _NoMove(best[1], f"stopped: the objective improved by at most {stall[1]:g} "
                          f"(relative) in {stall[0]} iterations", iterations[0])
    else:
        def fun(x):
            try:
                return problem.value_and_gradient(np.clip(x, 0, 1))
            except ArithmeticError:
                return np.inf, np.zeros_like(x)

        res = minimize(fun, x0, jac=True, method="L-BFGS-B", bounds=bounds,
                       options={"maxiter": maxiter})
    seconds = time.perf_counter() - t0
    info = {"method": "SLSQP" if problem.objective.constraints else "L-BFGS-B",
            "start_objective": start.objective, "seconds": seconds, "iterations": int(res.nit),
            "evaluations": problem.evaluations - n0, "message": str(res.message)}
    cand = _result(problem, np.clip(res.x, 0, 1), list(start.history), start.method + "+polish",
                   t0, info)
    if cand.objective < start.objective and (cand.feasible or not start.feasible):
        info["improvement"] = start.objective - cand.objective
        return _replace_time(cand, start.seconds + seconds, info)
    info["improvement"] = 0.0
    from dataclasses import replace
    return replace(start, polish=info)


class _Stalled(IsdError):
    """The polish stops at its best feasible point (``stall`` of :func:`polish`)."""


class _Infeasible(IsdError):
    """The polish gives up at ``x`` (see :data:`isd.defaults.POLISH_FEASIBLE_WITHIN`)."""

    def __init__(self, x: np.ndarray):
        super().__init__("no feasible point")
        self.x = x


@dataclass
class _NoMove:
    x: np.ndarray
    message: str
    nit: int = 0
