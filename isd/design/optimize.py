"""Global optimisation of any seat netlist's ``.param`` design variables.

A :class:`Problem` couples a :class:`isd.design.space.DesignSpace` (batched exact
metrics of any netlist), the :class:`isd.design.space.Variable` ranges (searched on
the unit cube: log or linear per variable), an :class:`Objective` (a weighted
sum of metrics, normalised by a reference design, plus constraints such as
``sws ≤ α · reference``) and the reference metrics.

Optimisers, each seeded through an explicit ``numpy.random.Generator``:

* :func:`pso` — the study's particle swarm (Formula 8): V ← ωV + d1·r1·(P − X)
  + d2·r2·(G − X), X ← X + V, ω decreasing linearly;
* :func:`evolve` — ``scipy.optimize.differential_evolution``, vectorised (the
  whole population in one batched evaluation);
* :func:`polish` — a local gradient method from the best point, on the unit
  cube (log space for log-scaled variables) with exact gradients (adjoint
  Lyapunov): SLSQP with the constraints as smooth inequalities, L-BFGS-B
  when there are none.

Networks of non-negative springs, dampers and inerters are positive-real, so a
search over non-negative element values of such a network never leaves the
realisable set.  Constraint violations cost ``penalty × relative excess``;
infeasible designs are reported as such, never as optima.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from isd.defaults import (
    AT_BOUND_TOL,
    FEASIBLE_RTOL,
    ITERATIONS,
    PARTICLES,
    PENALTY,
    ZERO_NUDGE,
)
from isd.design.space import DesignSpace, Variable
from isd.errors import SpecError
from isd.progress import Bar
from isd.ride.comfort_metrics import weighted_sum


@dataclass(frozen=True)
class Constraint:
    """``metric ≤ limit`` (× the reference's value when ``relative``)."""

    metric: str
    limit: float
    relative: bool = True

    def bound(self, reference: Mapping[str, float]) -> float:
        return self.limit * reference[self.metric] if self.relative else self.limit


@dataclass(frozen=True)
class Objective:
    """``J = Σ w·m/m_ref`` (or ``Σ w·m`` without normalisation) + penalties.

    Attributes
    ----------
    terms : tuple of (metric, weight)
        E.g. the study's Formula 9: ``(("rms.seat", 1/3), ("sws", 1/3),
        ("transmissibility", 1/3))``.
    constraints : tuple of Constraint
    normalise : bool
        Divide each term by the reference design's value.
    penalty : float
        Cost per unit of relative constraint excess.
    """

    terms: tuple[tuple[str, float], ...]
    constraints: tuple[Constraint, ...] = ()
    normalise: bool = True
    penalty: float = PENALTY

    def __post_init__(self):
        if not self.terms:
            raise SpecError("objective: at least one term is needed")
        for name, w in self.terms:
            if not (np.isfinite(w) and w >= 0):
                raise SpecError(f"objective.terms.{name}: a weight is a number >= 0, got {w!r}")
        if sum(w for _, w in self.terms) <= 0:
            raise SpecError("objective.terms: the weights must not all be zero")

    @property
    def metrics(self) -> set[str]:
        """Every metric the objective and constraints read."""
        return {m for m, _ in self.terms} | {c.metric for c in self.constraints}

    def value(self, metrics: Mapping[str, np.ndarray], reference: Mapping[str, float]) -> np.ndarray:
        """J (N,) of metric arrays; NaN metrics give +inf (complex input is kept analytic)."""
        J = weighted_sum(self.terms, metrics, reference if self.normalise else None)
        for c in self.constraints:
            b = c.bound(reference)
            excess = metrics[c.metric] / b - 1.0
            J = J + self.penalty * np.where(np.real(excess) > 0, excess, 0.0)
        if np.iscomplexobj(J):
            return J
        J = np.asarray(J, dtype=float)
        return np.where(np.isfinite(J), J, np.inf)

    def feasible(self, metrics: Mapping[str, np.ndarray], reference: Mapping[str, float]) -> np.ndarray:
        ok = np.ones(np.shape(next(iter(metrics.values()))), dtype=bool)
        for c in self.constraints:
            ok &= metrics[c.metric] <= c.bound(reference) * (1 + FEASIBLE_RTOL)
        return ok

    def margins(self, metrics: Mapping[str, float], reference: Mapping[str, float]) -> list[dict]:
        """Each constraint with its value, bound and relative margin (> 0: satisfied)."""
        out = []
        for c in self.constraints:
            b = c.bound(reference)
            v = float(metrics[c.metric])
            out.append({"metric": c.metric, "value": v, "bound": b,
                        "limit": c.limit, "relative_to_reference": c.relative,
                        "margin": (b - v) / b, "satisfied": bool(v <= b * (1 + FEASIBLE_RTOL))})
        return out


class Problem:
    """Designs of a :class:`DesignSpace` over variable ranges, scored by an objective."""

    def __init__(self, space: DesignSpace, variables: Sequence[Variable], objective: Objective,
                 reference: Mapping[str, float]):
        names = [v.name for v in variables]
        if tuple(names) != tuple(space.variables):
            raise SpecError(f"variables {names} do not match the design space's {list(space.variables)}")
        self.space, self.variables, self.objective = space, tuple(variables), objective
        self.reference = dict(reference)
        self.weighted = tuple(sorted({m.split(".", 1)[1] for m in objective.metrics
                                      if m.startswith("wk.")} |
                                     (set(space.roles.transmissibility or ())
                                      if "seat_factor" in objective.metrics else set())))
        known = set(space.metrics({}, self.weighted).values)
        for m in objective.metrics:
            if m not in known:
                raise SpecError(f"objective: unknown metric '{m}' (known: {', '.join(sorted(known))})")
            if objective.normalise and m in dict(objective.terms) and m not in self.reference:
                raise SpecError(f"objective: the reference has no value for '{m}'")
        for c in objective.constraints:
            if c.relative and c.metric not in self.reference:
                raise SpecError(f"constraint on '{c.metric}': the reference has no value for it")
        self.evaluations = 0

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    def decode(self, X: np.ndarray) -> dict[str, np.ndarray]:
        """Unit-cube positions (N, d) → variable values."""
        X = np.atleast_2d(X)
        return {v.name: v.decode(X[:, i]) for i, v in enumerate(self.variables)}

    def encode(self, design: Mapping[str, float]) -> np.ndarray:
        return np.array([float(v.encode(design[v.name])) for v in self.variables])

    def at_bounds(self, design: Mapping[str, float]) -> dict[str, str]:
        """Variables of ``design`` at a bound of their range: name → ``"low"`` or ``"high"``.

        Within :data:`isd.defaults.AT_BOUND_TOL` of the range (in the optimiser's unit-cube
        coordinate: log or linear) the optimiser cannot tell a bound from an interior optimum,
        so the optimum is reported as limited by the bound, not as found inside the range.
        """
        out = {}
        for v in self.variables:
            x = float(v.encode(design[v.name]))
            if x <= AT_BOUND_TOL:
                out[v.name] = "low"
            elif x >= 1.0 - AT_BOUND_TOL:
                out[v.name] = "high"
        return out

    def evaluate(self, X: np.ndarray):
        """``(J (N,), metrics)`` of unit-cube positions."""
        m = self.space.metrics(self.decode(X), self.weighted)
        self.evaluations += len(np.atleast_2d(X))
        return self.objective.value(m.values, self.reference), m

    def cost(self, X: np.ndarray) -> np.ndarray:
        return self.evaluate(X)[0]

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """J and dJ/dx at one unit-cube point (exact: adjoint Lyapunov)."""
        design = {k: float(v[0]) for k, v in self.decode(x[None, :]).items()}
        for v in self.variables:  # a value of exactly 0 removes an element (another structure):
            if design[v.name] == 0.0:  # differentiate just inside the range instead
                design[v.name] = ZERO_NUDGE * (v.high - v.low)
        space, obj, ref = self.space, self.objective, self.reference

        weights_of = self._weights(lambda m: obj.value(m, ref))
        var, grad = space.gradient(design, weights_of, self.weighted)
        J = float(np.real(obj.value(space.metrics_from_variances(var[None, :], self.weighted), ref))[0])
        dx = np.array([grad[v.name] * _dvalue_dx(v, design[v.name]) for v in self.variables])
        self.evaluations += 1
        return J, dx


    def smooth_parts(self, x: np.ndarray):
        """The objective without penalties and the constraints ``g_j = m_j/bound_j − 1 ≤ 0``,
        with exact gradients in unit-cube coordinates, at one point."""
        design = self._interior(x)
        space, obj, ref = self.space, self.objective, self.reference
        terms = op_terms = Objective(obj.terms, (), obj.normalise, 0.0)

        fns = [self._weights(lambda m: op_terms.value(m, ref))]
        for c in obj.constraints:
            fns.append(self._weights(lambda m, c=c: m[c.metric] / c.bound(ref) - 1.0))
        var, grads = space.gradients(design, fns, self.weighted)
        m = space.metrics_from_variances(var[None, :], self.weighted)
        f0 = float(np.real(terms.value(m, ref))[0])
        g = np.array([float(np.real(m[c.metric][0])) / c.bound(ref) - 1.0 for c in obj.constraints])
        chain = np.array([_dvalue_dx(v, design[v.name]) for v in self.variables])
        G = np.array([[gr[v.name] for v in self.variables] for gr in grads]) * chain[None, :]
        self.evaluations += 1
        return f0, G[0], g, G[1:]

    def smooth_values(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """``(f, g)`` of :meth:`smooth_parts` without the gradients: what a line search needs.

        Raises ``ArithmeticError`` where the design has no finite stationary response (as
        :meth:`smooth_parts` does)."""
        design = self._interior(x)
        space, obj, ref = self.space, self.objective, self.reference
        var = space.variances({k: np.array([v]) for k, v in design.items()}, self.weighted)
        if not np.all(np.isfinite(var)):
            raise ArithmeticError("the design has no finite stationary response")
        m = space.metrics_from_variances(var, self.weighted)
        f0 = float(np.real(Objective(obj.terms, (), obj.normalise, 0.0).value(m, ref))[0])
        g = np.array([float(np.real(m[c.metric][0])) / c.bound(ref) - 1.0 for c in obj.constraints])
        self.evaluations += 1
        return f0, g

    def _weights(self, f):
        """``var ↦ ∂f/∂var`` of a scalar function ``f(metrics)`` of one design's variance
        row, by complex steps through the (analytic) metric formulas: one step per positive
        finite variance, all of them as one batch of designs."""
        space, weighted = self.space, self.weighted

        def weights_of(var):
            w = np.zeros(len(var))
            rows = np.flatnonzero(np.isfinite(var) & (var > 0))
            if len(rows):
                h = 1e-30 * var[rows]
                pert = np.tile(var.astype(complex), (len(rows), 1))
                pert[np.arange(len(rows)), rows] += 1j * h
                w[rows] = np.imag(np.asarray(f(space.metrics_from_variances(pert, weighted)))) / h
            return w
        return weights_of

    def _interior(self, x: np.ndarray) -> dict[str, float]:
        design = {k: float(v[0]) for k, v in self.decode(np.clip(x, 0, 1)[None, :]).items()}
        for v in self.variables:  # a value of exactly 0 removes an element (another structure):
            if design[v.name] == 0.0:  # differentiate just inside the range instead
                design[v.name] = ZERO_NUDGE * (v.high - v.low)
        return design


def _dvalue_dx(v: Variable, value: float) -> float:
    return value * np.log(v.high / v.low) if v.scale == "log" else v.high - v.low


@dataclass(frozen=True)
class Settings:
    """Population size, iterations and PSO constants (Formula 8)."""

    particles: int = PARTICLES
    iterations: int = ITERATIONS
    inertia: tuple[float, float] = (0.9, 0.4)
    d1: float = 1.5
    d2: float = 1.5
    vmax: float = 0.2  # fraction of the unit search box per iteration

    def __post_init__(self):
        if self.particles < 2 or self.iterations < 1:
            raise SpecError("optimizer: need at least 2 particles and 1 iteration")


@dataclass(frozen=True)
class OptimizationResult:
    """Best design found and its exact metrics (follows the result protocol of
    :class:`analog.results.Result`: ``to_dict``, ``to_csv``, ``plot``).

    Attributes
    ----------
    design : dict
        Variable → value [SI unit of the parameter].
    metrics : dict
        Every metric of the design (``rms.*`` [m/s²], ``sws`` [m], ...).
    objective : float
    feasible : bool
    constraints : list of dict
        Each constraint with value, bound and margin.
    history : ndarray
        Best objective after each iteration.
    evaluations : int
    method : str
    seconds : float
    polish : dict or None
        What the gradient polish did.
    at_bounds : dict
        Variables at a bound of their range (:meth:`Problem.at_bounds`): name → ``"low"``
        or ``"high"``; empty for an optimum inside the range.
    """

    design: dict[str, float]
    metrics: dict[str, float]
    objective: float
    feasible: bool
    constraints: list[dict]
    history: np.ndarray = field(repr=False)
    evaluations: int = 0
    method: str = "pso"
    seconds: float = 0.0
    polish: dict | None = None
    at_bounds: dict[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"method": self.method, "variables": dict(self.design),
                "at_bounds": dict(self.at_bounds), "objective": self.objective,
                "metrics": dict(self.metrics), "constraints": list(self.constraints),
                "feasible": self.feasible, "evaluations": self.evaluations,
                "seconds": self.seconds, "polish": self.polish}

    def to_csv(self, path) -> None:
        """``kind,name,value``: the variables, the metrics and the objective."""
        from analog.results import write_csv_atomic
        rows = ([("variable", k, v) for k, v in self.design.items()]
                + [("metric", k, v) for k, v in self.metrics.items()]
                + [("objective", "J", self.objective)])
        write_csv_atomic(path, ["kind", "name", "value"], [list(c) for c in zip(*rows)])

    def plot(self, ax=None):
        """The best objective against the iteration (matplotlib, lazily)."""
        from isd.plotting import plot_history
        return plot_history(self, ax=ax)


def _result(problem: Problem, x: np.ndarray, history, method: str, t0: float,
            polish_info: dict | None = None) -> OptimizationResult:
    J, m = problem.evaluate(x[None, :])
    design = {k: float(v[0]) for k, v in problem.decode(x[None, :]).items()}
    row = m.row(0)
    feas = bool(problem.objective.feasible({k: np.array([v]) for k, v in row.items()},
                                           problem.reference)[0]) and bool(m.valid[0])
    return OptimizationResult(design, row, float(J[0]), feas, problem.objective.margins(row, problem.reference),
                  np.asarray(history, dtype=float), problem.evaluations, method,
                  time.perf_counter() - t0, polish_info, problem.at_bounds(design))


def result_at(problem: Problem, design: Mapping[str, float], method: str = "given") -> OptimizationResult:
    """One design evaluated as a result (its metrics, objective, feasibility, bounds)."""
    return _result(problem, problem.encode(design), [], method, time.perf_counter())


def pso(problem: Problem, rng: np.random.Generator, settings: Settings = Settings(),
        progress: bool | None = None, init: Sequence[Mapping[str, float]] = ()) -> OptimizationResult:
    """The particle swarm of Formula 8; ``init`` seeds particles with known designs."""
    t0 = time.perf_counter()
    d, P = len(problem.variables), settings.particles
    X = rng.uniform(0.0, 1.0, (P, d))
    for k, design in enumerate(list(init)[:P]):
        X[k] = problem.encode(design)
    V = rng.uniform(-settings.vmax, settings.vmax, (P, d))
    J = problem.cost(X)
    pbest, pJ = X.copy(), J.copy()
    g = int(np.argmin(J))
    gbest, gJ = X[g].copy(), J[g]
    history = np.empty(settings.iterations)
    bar = Bar("PSO", settings.iterations, progress)
    for it in range(settings.iterations):
        w = settings.inertia[0] + (settings.inertia[1] - settings.inertia[0]) * it / max(1, settings.iterations - 1)
        r1, r2 = rng.uniform(size=(P, d)), rng.uniform(size=(P, d))
        V = np.clip(w * V + settings.d1 * r1 * (pbest - X) + settings.d2 * r2 * (gbest - X),
                    -settings.vmax, settings.vmax)
        X = np.clip(X + V, 0.0, 1.0)
        J = problem.cost(X)
        better = J < pJ
        pbest[better], pJ[better] = X[better], J[better]
        g = int(np.argmin(pJ))
        if pJ[g] < gJ:
            gbest, gJ = pbest[g].copy(), pJ[g]
        history[it] = gJ
        bar.draw(it + 1, f"best J = {gJ:.5f}")
    bar.close()
    return _result(problem, gbest, history, "pso", t0)


def evolve(problem: Problem, rng: np.random.Generator, settings: Settings = Settings(),
           progress: bool | None = None, init: Sequence[Mapping[str, float]] = ()) -> OptimizationResult:
    """``scipy.optimize.differential_evolution`` over the unit cube, vectorised."""
    from scipy.optimize import differential_evolution

    t0 = time.perf_counter()
    d = len(problem.variables)
    history: list[float] = []
    bar = Bar("DE", settings.iterations, progress)
    pop = rng.uniform(size=(max(settings.particles, 5), d))
    for k, design in enumerate(list(init)[:len(pop)]):
        pop[k] = problem.encode(design)

    def func(X):  # scipy passes (d, S) when vectorized
        return problem.cost(np.asarray(X).T)

    def callback(intermediate_result):
        history.append(float(intermediate_result.fun))
        bar.draw(len(history), f"best J = {history[-1]:.5f}")

    res = differential_evolution(func, [(0.0, 1.0)] * d, maxiter=settings.iterations,
                                 init=pop, rng=rng, vectorized=True, updating="deferred",
                                 polish=False, tol=0, atol=0, callback=callback)
    bar.close()
    return _result(problem, np.clip(res.x, 0, 1), history, "differential_evolution", t0)


def _replace_time(r: OptimizationResult, seconds: float, info: dict) -> OptimizationResult:
    from dataclasses import replace
    return replace(r, seconds=seconds, polish=info)


OPTIMIZERS: dict[str, Callable[..., OptimizationResult]] = {"pso": pso, "de": evolve}

