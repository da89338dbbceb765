"""Optimisation on the netlist: PR by construction, beating the study's Table 5 seat improvement, seeding, objectives,
differential evolution, the polish and its exact gradient."""
from __future__ import annotations

import numpy as np
import pytest
from oracles import richardson_gradient

from circuits.parametric import Parametric
from isd.design import optimize as op
from isd.design.polish import polish
from isd.design.space import DesignSpace
from isd.ride.road import Road
from isd.seat.models import base_filter, load, netlist_metrics
from isd.seat.networks_tf import declared_network_tf
from isd.study.pipeline import VARIABLES
from isd.synthesis.positive_real import certify


@pytest.fixture(scope="module")
def setup():
    base = base_filter(Road.iso("C", 36.0))
    net = load("seat_isd_network")
    space = DesignSpace(net, base, [v.name for v in VARIABLES])
    ref = netlist_metrics(load("seat_passive"), base, None, ["seat", "base"])
    paper = {v.name: net.param(v.name) for v in VARIABLES}
    return base, net, space, ref, paper


SEAT = op.Objective((("rms.seat", 1.0),), (op.Constraint("sws", 1.0),))


def test_every_candidate_is_a_positive_real_network(setup):
    """Non-negative element values of a spring-damper-inerter network: T(s), computed from
    the netlist at each decoded design, passes the exact positive-real certificate."""
    _, net, space, ref, _ = setup
    prob = op.Problem(space, VARIABLES, SEAT, ref)
    X = np.random.default_rng(0).uniform(size=(300, len(VARIABLES)))
    e = prob.decode(X)
    for v in VARIABLES:
        assert np.all(e[v.name] >= v.low) and np.all(e[v.name] <= v.high)
    par = Parametric(net, prob.names)
    for k in range(12):
        num, den = declared_network_tf(par.netlist_at({n: float(a[k]) for n, a in e.items()}))
        assert certify(num, den).positive_real


@pytest.mark.slow
def test_seat_objective_beats_the_study_under_sws_limit(setup):
    base, net, space, ref, paper = setup
    prob = op.Problem(space, VARIABLES, SEAT, ref)
    r = op.pso(prob, np.random.default_rng(1), op.Settings(40, 200), progress=False, init=[paper])
    assert r.feasible and r.metrics["sws"] <= ref["sws"] * (1 + 1e-12)
    # the targets, both sourced: (1) the seat improvement the study reports for its own design,
    # Table 5 "seat" 16.33 % as printed (good to ±0.005 %; its RMS values 0.4851 → 0.4099 give
    # only 15.50 %), which the optimum must beat under the SWS constraint the paper's design
    # violates (test_study_models); (2) the paper's design evaluated on the same netlist here
    paper_metrics = netlist_metrics(Parametric(net, prob.names).netlist_at(paper), base)
    assert 1 - r.metrics["rms.seat"] / ref["rms.seat"] > 0.1633 + 0.00005
    assert r.metrics["rms.seat"] < paper_metrics["rms.seat"]
    # the optimum, re-parsed with its values and solved by the one-design path
    check = netlist_metrics(Parametric(net, prob.names).netlist_at(r.design), base)
    for key in ("rms.seat", "sws", "rms.head", "transmissibility"):
        assert check[key] == pytest.approx(r.metrics[key], rel=1e-9)
    assert np.all(np.diff(r.history) <= 0)  # the global best never gets worse
    assert r.constraints[0]["satisfied"] and r.constraints[0]["margin"] >= -1e-12


def test_seeded_runs_repeat_and_differ(setup):
    _, _, space, ref, _ = setup
    prob = op.Problem(space, VARIABLES, SEAT, ref)
    s = op.Settings(12, 15)
    a = op.pso(prob, np.random.default_rng(5), s, progress=False)
    b = op.pso(prob, np.random.default_rng(5), s, progress=False)
    c = op.pso(prob, np.random.default_rng(6), s, progress=False)
    assert a.design == b.design
    assert a.design != c.design


def test_paper_objective_penalises_constraint_violation():
    ref = {"rms.seat": 2.0, "sws": 0.01, "transmissibility": 0.7}
    obj = op.Objective((("rms.seat", 1 / 3), ("sws", 1 / 3), ("transmissibility", 1 / 3)),
                       tuple(op.Constraint(m, 1.0) for m in ref))
    inside = {k: np.array([0.9 * v]) for k, v in ref.items()}
    outside = dict(inside, sws=np.array([1.1 * ref["sws"]]))
    assert obj.value(inside, ref)[0] == pytest.approx(0.9)
    assert obj.value(outside, ref)[0] == pytest.approx((0.9 + 0.9 + 1.1) / 3 + 100 * 0.1)
    assert obj.feasible(inside, ref)[0] and not obj.feasible(outside, ref)[0]
    margins = obj.margins({k: float(v[0]) for k, v in outside.items()}, ref)
    assert [m["satisfied"] for m in margins] == [True, False, True]
    assert margins[1]["margin"] == pytest.approx(-0.1)
    with pytest.raises(ValueError, match="weight"):
        op.Objective((("rms.seat", -1.0),))
    with pytest.raises(ValueError, match="term"):
        op.Objective(())


def test_unknown_metric_is_refused(setup):
    _, _, space, ref, _ = setup
    with pytest.raises(ValueError, match="unknown metric 'rms.knee'"):
        op.Problem(space, VARIABLES, op.Objective((("rms.knee", 1.0),)), ref)


def test_wk_weighted_problem_matches_netlist_and_improves_comfort(setup):
    base, net, space, ref, paper = setup
    prob = op.Problem(space, VARIABLES, op.Objective((("wk.seat", 1.0),), (op.Constraint("sws", 1.0),)), ref)
    r = op.pso(prob, np.random.default_rng(2), op.Settings(16, 30), progress=False, init=[paper])
    check = netlist_metrics(Parametric(net, prob.names).netlist_at(r.design), base, None, ["seat", "base"])
    assert r.metrics["wk.seat"] == pytest.approx(check["wk.seat"], rel=1e-9)
    assert r.feasible and check["wk.seat"] < ref["wk.seat"] and check["sws"] <= ref["sws"] * (1 + 1e-9)


def test_differential_evolution_and_polish(setup):
    _, _, space, ref, paper = setup
    prob = op.Problem(space, VARIABLES, SEAT, ref)
    de = op.evolve(prob, np.random.default_rng(3), op.Settings(16, 30), progress=False, init=[paper])
    assert de.method == "differential_evolution" and de.feasible
    assert np.all(np.diff(de.history) <= 1e-15)
    polished = polish(prob, de)
    assert polished.objective <= de.objective and polished.feasible
    assert polished.polish["start_objective"] == de.objective


def test_exact_gradient_equals_finite_differences(setup):
    """Adjoint-Lyapunov gradient vs Richardson-extrapolated central differences.

    Central differences with steps h and h/2 combined as (4 D(h/2) − D(h))/3 have a
    truncation error O(h⁴) and a rounding error ~ eps·|J|/h; with h = 1e-3 on the unit
    cube both are below 1e-9 relative here, so 1e-6 is a sharp test of the gradient.
    The design sits inside the constraint (no penalty kink nearby)."""
    _, _, space, ref, paper = setup
    obj = op.Objective((("rms.seat", 0.5), ("rms.head", 0.3), ("sws", 0.2)))
    prob = op.Problem(space, VARIABLES, obj, ref)
    x = prob.encode(paper)
    J, g = prob.value_and_gradient(x)
    # J from Bartels–Stewart (gradient path) vs the modal solver (cost path) on the same
    # reduced system: they differ by rounding amplified by the modal basis' condition
    systems, *_ = space.systems({k: np.array([v]) for k, v in paper.items()})
    A = systems[0][1][0]
    kappa = np.linalg.cond(np.linalg.eig(A)[1])
    assert J == pytest.approx(prob.cost(x[None, :])[0], rel=8 * A.shape[0] * np.finfo(float).eps * kappa)
    fd = richardson_gradient(prob.cost, x, 1e-3)
    scale = np.abs(g).max()
    assert scale > 0
    np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-6 * scale)


def test_line_search_values_equal_the_gradient_path(setup):
    """The polish evaluates its line-search points without gradients: where the port
    polynomials accept a design, those values are the gradient path's to 1e-12 (the same
    polynomials, one design as an array or as scalars)."""
    _, _, space, ref, _ = setup
    prob = op.Problem(space, VARIABLES, SEAT, ref)
    X = np.random.default_rng(5).uniform(size=(40, len(VARIABLES)))
    compared = 0
    for x in X:
        try:
            f, _, g, _ = prob.smooth_parts(x)
            f2, g2 = prob.smooth_values(x)
        except ArithmeticError:
            continue
        compared += 1
        assert f2 == pytest.approx(f, rel=1e-12)
        np.testing.assert_allclose(g2, g, rtol=1e-12, atol=1e-12)
    assert compared >= 30


def test_polish_gives_up_on_an_infeasible_start(setup):
    """A working-space limit of 0.1 % of the passive seat's is out of reach: the swarm ends
    infeasible and the polish stops after POLISH_FEASIBLE_WITHIN iterations with no
    feasible point, keeping the start's objective or a lower one."""
    from isd.defaults import POLISH_FEASIBLE_WITHIN

    _, _, space, ref, paper = setup
    prob = op.Problem(space, VARIABLES, op.Objective((("rms.seat", 1.0),),
                                                     (op.Constraint("sws", 1e-3),)), ref)
    start = op.pso(prob, np.random.default_rng(4), op.Settings(8, 5), progress=False, init=[paper])
    assert not start.feasible
    polished = polish(prob, start)
    assert not polished.feasible and polished.objective <= start.objective
    assert polished.polish["iterations"] == POLISH_FEASIBLE_WITHIN
    assert "no feasible point" in polished.polish["message"]


def test_polish_stops_where_it_stalls(setup):
    """With ``stall=(n, rtol)`` the polish stops once n iterations improved the best feasible
    objective by less than rtol: here a loose 1e-3 over 2 iterations stops a polish that runs
    longer without it, keeping a feasible objective no worse than the start's."""
    _, _, space, ref, paper = setup
    prob = op.Problem(space, VARIABLES, SEAT, ref)
    start = op.pso(prob, np.random.default_rng(6), op.Settings(8, 5), progress=False, init=[paper])
    assert start.feasible
    full = polish(prob, start)
    short = polish(prob, start, stall=(2, 1e-3))
    assert "improved by at most" in short.polish["message"]
    assert short.polish["iterations"] < full.polish["iterations"]
    assert short.feasible and short.objective <= start.objective
