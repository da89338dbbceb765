"""The exact H2 integral (rational arithmetic) against closed forms and the float paths."""
from __future__ import annotations

import json

import pytest
import sympy as sp

from circuits import parse_string


def _poly(expr):
    return sp.Poly(expr, sp.Symbol("s"), domain="QQ")


def test_h2_integral_matches_closed_forms():
    """(1/2π)∫|H(jω)|²dω: c0/(d0 s + d1) → c0²/(2 d0 d1); (c0 s + c1)/(d0 s² + d1 s + d2)
    → (c0² d2 + c1² d0)/(2 d0 d1 d2) (James, Nichols & Phillips' table)."""
    from fractions import Fraction

    from isd.search.exact_h2 import h2_integral

    s = sp.Symbol("s")
    assert h2_integral(_poly(3), _poly(2 * s + 5)) == Fraction(9, 20)
    c0, c1, d0, d1, d2 = 2, 7, 3, 4, 5
    assert h2_integral(_poly(c0 * s + c1), _poly(d0 * s**2 + d1 * s + d2)) == \
        Fraction(c0**2 * d2 + c1**2 * d0, 2 * d0 * d1 * d2)
    with pytest.raises(ValueError, match="not strictly proper"):
        h2_integral(_poly(s + 1), _poly(s + 2))


# (network, scenario, values): a well-damped optimum, and two lightly damped ones (no damper
# in the network) whose one-design Lyapunov value differs from the polynomial path's by
# 7e-8 and 3e-5 of the working space and the seat RMS
DESIGNS = [
    ("c + k", "C72", {"c1": 1500.0, "k1": 20000.0, "b0": 50.0}),
    ("k + (k ∥ (k + (k ∥ (k + b))))", "C108",
     {"k1": 1000000.0, "k2": 900538.2278349351, "k3": 128157.29533761325,
      "k4": 100.00220599384451, "k5": 55236.319950220444, "b1": 2000.0,
      "b0": 100.79371188787478}),
    ("b + ((k + b) ∥ (k + (k ∥ b)))", "B72",
     {"b1": 72.69655370165626, "k1": 1000000.0, "b2": 1.0, "k2": 9416.709278882487,
      "k3": 1000000.0, "b3": 1.0, "b0": 0.0}),
]


@pytest.mark.parametrize("network, scenario, values", DESIGNS)
def test_exact_metrics_equal_the_float_paths_where_they_are_accurate(network, scenario, values):
    """A second method for every variance: the batched (polynomial) path within 1e-9 of the
    exact integral on all three; the one-design path too on the well-damped one."""
    from test_search_run import _seat_at, _task

    from isd.design import check
    from isd.design.optimize import result_at
    from isd.search.exact_h2 import exact_metrics
    from isd.search.task import B0, PREFIX, problem_of
    from isd.seat.models import netlist_metrics
    from isd.seat.roles import roles_of

    task = _task(network, scenario)
    problem = problem_of(task)
    final = parse_string(_seat_at(task, values))
    roles = roles_of(final)
    exact = exact_metrics(final, problem.space.drive, roles)
    design = {**{PREFIX + k: v for k, v in values.items() if k != "b0"}, B0: values["b0"]}
    batched = result_at(problem, design).metrics
    keys = [k for k in exact if k.startswith("rms.")] + ["sws"]
    assert check.batched_vs_netlist(batched, exact, keys)[0] <= 1e-9
    if network == "c + k":
        one = netlist_metrics(final, problem.space.drive, roles)
        assert check.batched_vs_netlist(one, exact, keys)[0] <= 1e-12
    assert json.dumps(exact)  # plain floats
