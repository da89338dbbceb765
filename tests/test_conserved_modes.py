"""Undriven modes at s = 0 (loops of springs, cutsets of inerters) are relaxed, exactly.

Mobility analogy: a loop of springs is a loop of inductors (its flux, the loop's preload,
is conserved), a cutset of inerters is a cutset of capacitors (a momentum is conserved).
Both paths remove the mode — the batched reduction by pivoted solves per design
(:mod:`analog.reduction`), the one-design path by an orthogonal projection
(:func:`analog.stochastic.relax`) — and are checked against each other, against the
frequency integral of direct MNA solves (no state space at all), and against the same
seat with the loop's springs merged into one.
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from oracles import psd_variance, richardson_gradient

from analog.mna import assemble
from analog.statespace import state_space
from analog.stochastic import ShapingFilter, relax, stationary
from circuits import Probe, parse_file, parse_string
from isd.design import optimize as op
from isd.design.space import DesignSpace, Variable
from isd.ride.road import Road
from isd.search import networks, parse_expression
from isd.search.enumerate import element_names, expression, subckt
from isd.search.task import B0, PREFIX, RANGES, conserved_mode, render, seat_template
from isd.seat.models import base_filter, netlist_metrics
from isd.seat.roles import roles_of

VALUES = {"c": 1500.0, "k": 2.0e4, "b": 40.0}  # N·s/m, N/m, kg
B0_VALUE = 20.0  # kg


@pytest.fixture(scope="module")
def drive():
    return base_filter(Road.iso("C", 36.0))


@pytest.fixture(scope="module")
def template():
    return seat_template()


def seat(template, tmp_path, expr, b0=B0_VALUE, params=None, values=None):
    """The search's seat with network ``expr`` at fixed element values (its own file)."""
    net = parse_expression(expr)
    vals = values or {n: VALUES[n[0]] * (1 + 0.1 * i) for i, n in enumerate(element_names(net))}
    path = tmp_path / f"seat{len(list(tmp_path.glob('seat*.net')))}.net"
    path.write_text(render(template, subckt(net), b0, vals), encoding="utf-8")
    return parse_file(path, params), vals


# ----------------------------------------------------------------------- relax itself
def test_relax_removes_an_undriven_mode_and_keeps_a_driven_one():
    """Closed forms: x1' = −a x1 + w has var psd/(4a) (one-sided psd); x2' = 0 is
    conserved.  Mixed by a rotation, the relaxed system is first order with that
    variance.  A mode at s = 0 that the noise drives (x2' = w: a free mass under a random
    force) is kept, so the stability test refuses it."""
    a, psd = 3.0, 0.8
    th = 0.7
    S = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    A = S @ np.diag([-a, 0.0]) @ S.T
    B = S @ np.array([[1.0], [0.0]])
    C = np.array([[1.0, 0.0]]) @ S.T
    Ar, Br, Cr, m = relax(A, B, C)
    assert m == 1 and Ar.shape == (1, 1)
    assert Ar[0, 0] == pytest.approx(-a, rel=1e-14)
    P = sla.solve_continuous_lyapunov(Ar, -0.5 * psd * Br @ Br.T)
    assert (Cr @ P @ Cr.T)[0, 0] == pytest.approx(psd / (4 * a), rel=1e-13)
    driven = S @ np.array([[1.0], [1.0]])
    assert relax(A, driven, C)[3] == 0
    # a Jordan block at s = 0 driven at its end: kept as well
    assert relax(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), C)[3] == 0


def test_a_free_mass_under_a_random_force_is_still_refused():
    net = parse_string("free mass\nI1 0 m dc 0\nCm m 0 10\nRm m x 1\nCx x 0 1\n.end\n")
    ss = state_space(assemble(net))
    filt = ShapingFilter(np.array([[-1.0]]), np.array([[1.0]]), np.array([[1.0]]),
                         np.zeros((1, 1)), 1.0)
    with pytest.raises(ValueError, match="not asymptotically stable"):
        stationary(ss, "I1", filt, ss.system.output_matrix([Probe.from_text("v(m)")]))


# ----------------------------------------------------------------------- the seat
NETWORKS = {  # network: modes at s = 0 with the seat (k1 ∥ b0 ∥ network)
    "k": 1,                          # a spring beside k1
    "k ∥ c": 1,
    "k ∥ b ∥ (k + (k ∥ c))": 2,      # two spring paths beside k1
    "b + (b ∥ (c + b))": 1,          # the inner nodes are cut by inerters only
    "k ∥ (b + (b ∥ (c + b)))": 2,    # a loop and a cutset
    "c ∥ (k + (c ∥ (c + b)))": 0,    # the study's Fig. 3 network
}


@pytest.mark.slow
@pytest.mark.parametrize("expr", list(NETWORKS))
def test_batched_one_design_and_frequency_integral_agree(expr, drive, template, tmp_path):
    """Seat RMS acceleration and SWS: the batched evaluation (two designs in one call)
    equals the one-design path to 1e-9, and the frequency integral of direct MNA solves
    within its quadrature error (itself converged: the rules agree to < 1e-9)."""
    net, vals = seat(template, tmp_path, expr)
    roles = roles_of(net)
    ss = state_space(assemble(net))
    probe = ss.system.output_matrix([Probe.from_text(roles.probes["seat"])])
    assert stationary(ss, roles.source, drive, probe, derivative=True).conserved == NETWORKS[expr]
    space = DesignSpace(net, drive, [PREFIX + n for n in vals] + [B0], roles)
    designs = {PREFIX + n: np.array([v, 0.5 * v]) for n, v in vals.items()}
    designs[B0] = np.array([B0_VALUE, 0.5 * B0_VALUE])
    batched = space.metrics(designs).row(0)
    one = netlist_metrics(net, drive, roles)
    sws = f"v({roles.sws[0]},{roles.sws[1]})"
    for key, probe_text, kind in (("rms.seat", roles.probes["seat"], "rate"),
                                  ("sws", sws, "integral")):
        assert batched[key] == pytest.approx(one[key], rel=1e-9)
        var, err = psd_variance(net, roles.source, drive, probe_text, kind=kind, fmin=1e-8,
                                fmax=1e9, segments=1280)
        assert err < 1e-9
        assert batched[key] == pytest.approx(np.sqrt(var), rel=max(4 * err, 1e-11))


def test_parallel_springs_are_one_spring(drive, template, tmp_path):
    """k1 ∥ k in a loop is the spring k1 + k: the seat with network k ∥ c (relaxed) equals
    the seat with network c and k1 raised by k (no loop), every metric to 1e-9."""
    looped, vals = seat(template, tmp_path, "k ∥ c")
    k1 = looped.param("k1")
    assert set(vals) == {"k1", "c1"}  # the network's spring and damper
    merged, _ = seat(template, tmp_path, "c", params={"k1": k1 + vals["k1"]},
                     values={"c1": vals["c1"]})
    assert conserved_mode(parse_expression("c")) is None
    a = netlist_metrics(looped, drive, roles_of(looped))
    b = netlist_metrics(merged, drive, roles_of(merged))
    assert set(a) == set(b)
    for key in a:
        assert a[key] == pytest.approx(b[key], rel=1e-9), key
    space = DesignSpace(looped, drive, [PREFIX + n for n in vals], roles_of(looped))
    batched = space.metrics({PREFIX + n: np.array([v]) for n, v in vals.items()}).row(0)
    for key in ("rms.seat", "rms.head", "sws", "transmissibility"):
        assert batched[key] == pytest.approx(b[key], rel=1e-9), key


@pytest.mark.slow
def test_the_structural_label_matches_the_modes_found(drive, template, tmp_path):
    """conserved_mode (a rule on the expression) names a network exactly when the
    one-design path finds an undriven mode at s = 0 (a rank test on the state matrix),
    for all 119 networks of up to four elements."""
    nets = [net for n in range(1, 5) for net in networks(n)]
    assert len(nets) == 119
    labelled = 0
    for net in nets:
        model, _ = seat(template, tmp_path, expression(net))
        roles = roles_of(model)
        ss = state_space(assemble(model))
        row = ss.system.output_matrix([Probe.from_text(roles.probes["seat"])])
        found = stationary(ss, roles.source, drive, row, derivative=True).conserved
        assert (found > 0) == (conserved_mode(net) is not None), (expression(net), found)
        labelled += (found > 0) and len(element_names(net)) == 4
    assert labelled == 29  # of four elements: 27 spring loops, 2 inerter cutsets


def test_the_gradient_through_a_relaxed_reduction(drive, template, tmp_path):
    """Complex steps pass through the relaxation (solves only): the adjoint gradient of
    the study's objective on a spring-loop network equals Richardson central differences
    (as in tests/test_optimize.py) to 1e-6."""
    net, vals = seat(template, tmp_path, "k ∥ (c + b)")
    assert conserved_mode(parse_expression("k ∥ (c + b)")) == "spring-loop"
    roles = roles_of(net)
    variables = [Variable(PREFIX + n, *RANGES[n[0]]) for n in vals] + [Variable(B0, 0.0, 200.0,
                                                                                 "linear")]
    space = DesignSpace(net, drive, [v.name for v in variables], roles)
    obj = op.Objective((("rms.seat", 0.5), ("rms.head", 0.3), ("sws", 0.2)))
    ref = netlist_metrics(net, drive, roles)
    prob = op.Problem(space, variables, obj, ref)
    x = prob.encode({**{PREFIX + n: v for n, v in vals.items()}, B0: B0_VALUE})
    J, g = prob.value_and_gradient(x)
    assert J == pytest.approx(prob.cost(x[None, :])[0], rel=1e-9)
    fd = richardson_gradient(prob.cost, x, 1e-3)
    scale = np.abs(g).max()
    assert scale > 0
    np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-6 * scale)


def test_own_plans_reduce_a_design_as_if_it_came_first(drive, template, tmp_path):
    """A design that joins a plan built on another design keeps less accuracy; within
    own_plans() it is reduced by a plan built on itself, exactly as a fresh evaluation."""
    net, vals = seat(template, tmp_path, "k ∥ (k + (k ∥ b))")
    names = [PREFIX + n for n in vals] + [B0]
    design = {PREFIX + "k1": 494501.8750358463, PREFIX + "k2": 999999.5897239516,
              PREFIX + "k3": 100.0, PREFIX + "b1": 1.0, B0: 101.6424254134652}
    one = {k: np.array([v]) for k, v in design.items()}
    fresh = DesignSpace(net, drive, names, roles_of(net)).metrics(one).row(0)
    used = DesignSpace(net, drive, names, roles_of(net))
    used.metrics({})  # the netlist's own values first: their plan is tried first later
    with used.own_plans():
        again = used.metrics(one).row(0)
    assert again == fresh
    assert again["rms.seat"] == pytest.approx(netlist_metrics(used.param.netlist_at(design), drive,
                                                              roles_of(net))["rms.seat"], rel=1e-12)


def test_the_design_loop_evaluates_a_spring_loop_seat_as_the_docs_say(tmp_path):
    """README and netlists/README.md: a spring in parallel with k1 (``tnet_ck_parallel``)
    is evaluated by the design loop in the relaxed state, not refused.  The optimiser runs
    on the bundled seat switched to that class, its optimum agrees with the one-design
    netlist path (runspec's check), and equals the same seat with the two springs merged
    into one (``tnet_damper`` with k1 + k2: no loop, nothing to relax)."""
    from pathlib import Path

    import netlists
    from isd.defaults import NETLIST_CHECK_RTOL
    from isd.design.networks import seat_text
    from isd.design.runspec import run
    from isd.design.spec import load_spec

    root = Path(__file__).resolve().parents[1]
    for doc in (root / "README.md", root / "netlists" / "README.md"):
        text = " ".join(doc.read_text(encoding="utf-8").split())
        assert "evaluate such a seat in the relaxed state" in text, doc
        assert "refuses for now" not in text and "not evaluated, for now" not in text, doc
    (tmp_path / "seat.net").write_text(seat_text("ck-parallel", absolute=True), encoding="utf-8")
    lib = netlists.directory()
    (tmp_path / "spec.toml").write_text(f'''netlist = "seat.net"
reference = "{lib / 'seat_passive.net'}"
[input]
road_class = "C"
speed_kmh = 36
vehicle = "{lib / 'quarter_car.net'}"
[variables]
ck_parallel_c1 = {{ low = 0.1, high = 20000 }}
ck_parallel_k1 = {{ low = 100, high = 1e+06 }}
b0 = {{ low = 0, high = 200, scale = "linear" }}
[objective]
terms = {{ "rms.seat" = 1.0 }}
[[constraints]]
metric = "sws"
max = 1.0
[optimizer]
particles = 8
iterations = 5
seed = 1
''', encoding="utf-8")
    done = run(load_spec(tmp_path / "spec.toml"))
    assert done.checks["batched_vs_netlist_rel"] <= NETLIST_CHECK_RTOL
    design = done.result.design
    assert np.isfinite(done.result.metrics["rms.seat"]) and done.result.metrics["sws"] > 0
    net = parse_file(tmp_path / "seat.net")
    roles = roles_of(net)
    drive = done.built.drive
    ss = state_space(assemble(net))
    probe = ss.system.output_matrix([Probe.from_text(roles.probes["seat"])])
    assert stationary(ss, roles.source, drive, probe, derivative=True).conserved == 1
    merged = seat_text("damper", absolute=True).replace(
        "Xt base seat tnet_damper",
        f"Xt base seat tnet_damper\n.param k1={net.param('k1') + design['ck_parallel_k1']!r}"
        f" b0={design['b0']!r} damper_c1={design['ck_parallel_c1']!r}")
    (tmp_path / "merged.net").write_text(merged, encoding="utf-8")
    want = netlist_metrics(parse_file(tmp_path / "merged.net"), drive)
    for name in ("rms.seat", "rms.head", "sws"):
        assert done.result.metrics[name] == pytest.approx(want[name], rel=1e-9), name
