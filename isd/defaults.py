"""Every default and tolerance of the ``isd`` layer, in one place (as :mod:`analog.defaults`).

Values are immutable (numbers, strings, tuples); the modules import their names from
here, so a value is written once.  Tolerances are relative and dimensionless; speeds in
km/h.  Tests that change a default patch the module that reads it.
"""
from __future__ import annotations

# --------------------------------------------------------------- self-checks
#: Largest relative difference allowed between the batched evaluation of a design
#: (:mod:`isd.design.space`) and the same design re-solved through its netlist
#: (:func:`isd.seat.models.netlist_metrics`): both are exact, so only rounding remains.
NETLIST_CHECK_RTOL = 1e-9
#: Largest relative difference between a network's stored T(s) coefficients and the
#: exact (symbolic) ones of its values.
TF_CHECK_RTOL = 1e-9
#: The study's frequency-integral check: ∫ PSD df up to 200 Hz misses the tail (~2e-5).
INTEGRAL_CHECK_RTOL = 1e-3
#: The study's time-simulation check, in standard errors of its batch means.
SIMULATION_CHECK_SIGMA = 4.0

# --------------------------------------------------------------- optimiser
#: Particle-swarm size and iterations (the optimiser's, the study's and a spec's default).
PARTICLES = 40
ITERATIONS = 200
#: Iteration budget of the gradient polish (SLSQP / L-BFGS-B).
POLISH_ITERATIONS = 200
#: Cost per unit of relative constraint excess.
PENALTY = 100.0
#: A variable at exactly 0 (an element removed: another structure) is differentiated this
#: fraction of its range inside the range instead.
ZERO_NUDGE = 1e-9
#: A constraint ``m ≤ bound`` holds up to this relative rounding of ``bound``.
FEASIBLE_RTOL = 1e-12
#: The polish's stopping tolerance on J (SLSQP ``ftol``).
POLISH_FTOL = 1e-12
#: A variable this close to a bound, as a fraction of its (log or linear) range, is reported
#: at that bound: √POLISH_FTOL, how far from an interior optimum a stop within POLISH_FTOL of
#: its J may lie (J is quadratic there), so nearer than this the optimiser cannot tell.
AT_BOUND_TOL = POLISH_FTOL ** 0.5
#: A constrained polish from an infeasible start gives up after this many iterations without
#: meeting a feasible point: where a swarm found none, SLSQP's remaining iterations only
#: trade one violation for another (measured: of the search's infeasible starts, none that
#: had met no feasible point by then became feasible within 100 iterations).
POLISH_FEASIBLE_WITHIN = 20
#: How far a study relaxes a bound its optimum sits on, to show where the optimum goes
#: (× or ÷ on a log scale; a linear range is widened by this many ranges, never below 0).
RELAX_FACTOR = 1e3

# --------------------------------------------------------------- network search
#: The search's per-task swarm: fewer iterations (a polish follows each).
SEARCH_ITERATIONS = 100
#: The search's polish budget.
SEARCH_POLISH_ITERATIONS = 100
#: The search's polish stops when its best feasible objective improved by less than this
#: (relative) over this many iterations: the search ranks networks, and a relative 1e-9
#: is far below the differences it reports (and the re-checks' 1e-9 tolerance).
SEARCH_POLISH_STALL = (10, 1e-9)
#: Largest relative spread of the ratio of two scenarios' seat-base spectra for them to share
#: one optimisation (isd.search.scenarios.equivalent_groups): their filters' rounding is ~1e-15.
SCENARIO_GROUP_RTOL = 1e-9
#: How long the search waits for a running Dask scheduler (``--scheduler``) to answer [s]:
#: Dask retries a refused connection until then, so a scheduler still starting is found.
SCHEDULER_TIMEOUT = 20.0

# --------------------------------------------------------------- road
#: ISO 8608 road class and vehicle speed [km/h] when none is given.
ROAD_CLASS = "C"
SPEED_KMH = 36.0
#: Speeds a road input accepts [km/h] (from walking pace to beyond any road vehicle).
SPEED_RANGE_KMH = (0.1, 500.0)
