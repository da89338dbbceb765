"""The port-polynomial path of the design loop (analog.polyh2, analog.oneport,
analog.portpoly, DesignSpace's use of them) against independent evaluations: closed
forms, scipy's Bartels–Stewart Lyapunov solver, and the one-design netlist path
(``netlist_metrics`` of the design re-parsed from its netlist) on every study model, both
TOML specifications, the two-way model and the search's networks of up to four elements."""
from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest
import scipy.linalg as sla

from analog.oneport import NotOnePort, find_one_port
from analog.polyh2 import h2_integral, transfer_polynomials
from isd.design.runspec import build
from isd.design.space import DesignSpace
from isd.design.spec import load_spec
from isd.ride.road import Road
from isd.search.enumerate import expression, networks
from isd.search.task import inline, make_task, problem_of, seat_template
from isd.seat.models import NETLISTS, base_filter, load, netlist_metrics

#: The agreement the design loop promises with the one-design path [-].
RTOL = 1e-9
STUDY = [("c11", 10, 2e4), ("c22", 1, 2e4), ("c33", 0.1, 2e4), ("k11", 100, 1e6),
         ("b1", 1, 2000), ("b0", 0, 200)]


@pytest.fixture(scope="module")
def base():
    return base_filter(Road.iso("C", 36.0))


def _designs(bounds, n, seed, corners=True):
    """Random designs (log-uniform, b0 uniform) and the corners of the box."""
    rng = np.random.default_rng(seed)
    out = {}
    for name, lo, hi in bounds:
        x = rng.uniform(size=n)
        out[name] = lo + (hi - lo) * x if lo == 0 else lo * (hi / lo) ** x
    if corners:
        box = np.array(list(itertools.product(*[(lo, hi) for _, lo, hi in bounds])))
        for j, (name, _, _) in enumerate(bounds):
            out[name] = np.concatenate([out[name], box[:, j]])
    return out


def _against_netlist(space, designs, weighted=(), metrics=None):
    """Largest relative difference of the batched metrics from the one-design path, and the
    number of designs compared: those the port polynomials accept (where they apply; the
    others are the Lyapunov path's, tested in test_batch.py), with a reference that
    solves without a warning (an undamped mode makes Bartels–Stewart perturb its input)."""
    m = space.metrics(designs, weighted)
    n = len(m.valid)
    port = space.port_polynomials(weighted)
    accepted = (np.ones(n, dtype=bool) if port is None
                else port.variances(space._port_values(port, designs), n)[1])
    worst, compared = 0.0, 0
    for k in np.flatnonzero(accepted):
        d = {name: float(np.broadcast_to(v, (n,))[k]) for name, v in designs.items()}
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", RuntimeWarning)
                ref = netlist_metrics(space.param.netlist_at(d), space.drive, space.roles,
                                      weighted)
        except RuntimeWarning:
            continue
        except ValueError:
            assert not m.valid[k], d      # no stationary response: the batch says so too
            continue
        compared += 1
        for name, v in ref.items():
            if metrics is None or name in metrics:
                worst = max(worst, abs(m[name][k] - v) / abs(v))
    return worst, compared


# --------------------------------------------------------------------------- the arithmetic
def test_h2_of_first_and_second_order_equals_the_closed_forms():
    a0, a1, a2, b1, b2 = 2.0, 3.0, 5.0, 0.7, 1.3
    I, stable, kappa = h2_integral(np.array([b2, b1]), np.array([a2, a1, a0]), condition=True)
    assert stable and abs(I - (b1**2 * a2 + b2**2 * a0) / (2 * a0 * a1 * a2)) <= 4e-16 * I
    assert 0 < kappa < 10
    I1, _, _ = h2_integral(np.array([b1]), np.array([a1, a0]))
    assert abs(I1 - b1**2 / (2 * a0 * a1)) <= 2e-16 * I1


def test_routh_recursion_detects_unstable_denominators():
    # s³ + s² + s + 2: a1 a2 < a0 a3, two roots in the right half-plane; s³ + 2s² + s + 1 stable
    I, stable, _ = h2_integral(np.array([[1.0, 0, 0], [1.0, 0, 0]]),
                               np.array([[2.0, 1, 1, 1], [1.0, 1, 2, 1]]))
    assert stable.tolist() == [False, True]
    assert np.isnan(I[0]) and np.isfinite(I[1])
    assert not h2_integral(np.array([1.0]), np.array([-1.0, 1.0]))[1]   # s − 1
    assert not h2_integral(np.array([1.0, 0.0]), np.array([1.0, 0.0, 1.0]))[1]  # s² + 1


@pytest.mark.parametrize("n", [1, 3, 8, 16])
def test_transfer_polynomials_and_h2_equal_solves_and_bartels_stewart(n):
    rng = np.random.default_rng(n)
    A = rng.normal(size=(n, n))
    A -= (np.abs(np.linalg.eigvals(A)).max() + 0.5) * np.eye(n)
    b, c = rng.normal(size=n), rng.normal(size=(2, n))
    num, den, _, _ = transfer_polynomials(A, b, c)
    for s in (0.3j, 2.0 + 1.0j, 7.0j):
        H = c @ np.linalg.solve(s * np.eye(n) - A, b)
        pw = s ** np.arange(n + 1)
        assert np.allclose((num @ pw[:n]) / (den @ pw), H, rtol=1e-11, atol=0)
    I, stable, _ = h2_integral(num, den)
    P = sla.solve_continuous_lyapunov(A, -np.outer(b, b))
    assert stable.all()
    assert np.allclose(I, np.einsum("pi,ij,pj->p", c, P, c), rtol=1e-11, atol=0)


def test_one_port_admittance_equals_the_series_parallel_formula():
    net = load("seat_isd_network")
    port = find_one_port(net, ["cb0", "rc11", "lk11", "rc33", "rc22", "cb1"],
                         ["base", "seat", "xh.head"])
    assert port.terminals == ("base", "seat") and port.inner == ("n1", "n2")
    e = {x.key: x for x in net.elements}
    vals = {k: np.array([e[k].value]) for k in port.keys}
    Ny, Dy = port.admittance(vals, 1)
    for s in (0.4j, 3.0j, 50.0 + 20.0j):
        y = {k: (1 / e[k].value if k[0] == "r" else 1 / (s * e[k].value) if k[0] == "l"
                 else s * e[k].value) for k in port.keys}
        inner = 1 / (1 / y["lk11"] + 1 / (y["rc33"] + 1 / (1 / y["rc22"] + 1 / y["cb1"])))
        want = y["cb0"] + y["rc11"] + inner
        pw = s ** np.arange(Ny.shape[1])
        assert abs((Ny[0] @ pw) / (Dy[0] @ pw) - want) <= 1e-13 * abs(want)


def test_a_three_terminal_change_is_not_a_one_port():
    net = load("vehicle_seat_coupled_isd")
    with pytest.raises(NotOnePort, match="nodes"):
        find_one_port(net, ["rc", "rc11"], ["body", "seat", "wheel"])


# --------------------------------------------------------------------------- the study's models
def test_study_network_random_designs_and_box_corners_equal_the_netlist_path(base):
    space = DesignSpace(load("seat_isd_network"), base, [n for n, _, _ in STUDY])
    assert space.port_reason(("seat", "base")) is None
    designs = _designs(STUDY, 24, 3)
    worst, compared = _against_netlist(space, designs, ("seat", "base"))
    assert compared >= 80 and worst <= RTOL


def test_every_accepted_design_equals_the_lyapunov_path(base):
    """Many designs (cheap: both batched), the polynomial path's accepted ones compared."""
    net = load("seat_isd_network")
    names = [n for n, _, _ in STUDY]
    poly = DesignSpace(net, base, names)
    lyap = DesignSpace(net, base, names, polynomial=False)
    designs = _designs(STUDY, 2000, 5, corners=True)
    designs["b0"][:50] = 0.0
    port = poly.port_polynomials(("seat",))
    var, ok = port.variances(poly._port_values(port, designs), len(designs["b0"]))
    ref = lyap.variances(designs, ("seat",))
    assert ok.mean() > 0.99
    assert np.nanmax(np.abs(var[ok] - ref[ok]) / ref[ok]) <= RTOL
    assert np.array_equal(np.isfinite(poly.variances(designs, ("seat",))), np.isfinite(ref))


@pytest.mark.parametrize("name, variables", [
    ("seat_passive", [("k1", 1e3, 1e5), ("c1", 10, 1e4)]),
    ("seat_isd_network", [("k1", 5e3, 25e3), ("b0", 0, 120)]),
    ("seat_tnet", [("k1", 5e3, 25e3), ("b0", 0, 120)]),
    # km = 4055: the motor's network at Table 4's values over the study's box (Formula 14:
    # re1 = km/c11, le = km/k11), and km itself (a transformer: not a one-port change)
    ("seat_mechatronic", [("km", 1e3, 1e4), ("b0", 0, 120)]),
    ("seat_mechatronic", [("re1", 0.2, 400.0), ("le", 4e-3, 40.0)]),
])
def test_other_study_models_equal_the_netlist_path(base, name, variables):
    net = load(name)
    known = {p.name for p in net.params}
    variables = [v for v in variables if v[0] in known]
    if not variables:
        pytest.skip(f"{name} has none of these parameters")
    space = DesignSpace(net, base, [v[0] for v in variables])
    worst, compared = _against_netlist(space, _designs(variables, 12, 7), ("seat", "base"))
    assert compared >= 10 and worst <= RTOL


def test_two_way_model_equals_the_netlist_path():
    road = Road.iso("C", 36.0)
    net = load("vehicle_seat_coupled_isd")
    space = DesignSpace(net, road.velocity_filter(), [n for n, _, _ in STUDY])
    assert space.port_reason() is None
    worst, compared = _against_netlist(space, _designs(STUDY, 10, 11, corners=False))
    assert compared >= 8 and worst <= RTOL


@pytest.mark.parametrize("spec", ["optimize_seat.toml", "optimize_seat_two_way.toml"])
def test_toml_specifications_equal_the_netlist_and_lyapunov_paths(spec):
    """Random designs against the netlist path; those and the box's corners against the
    Lyapunov path.  (At some corners of the two-way box — k11 = 1e6 N/m, c33 = 2e4 N·s/m,
    b0 = 0 — the one-design path itself differs from both batched paths by up to 2.5e-9,
    while they agree with each other to 1e-12: the corners' reference is the second method.)"""
    built = build(load_spec(NETLISTS / spec))
    space = built.problem.space
    weighted = built.problem.weighted
    assert space.port_polynomials(weighted) is not None
    bounds = [(v.name, v.low, v.high) for v in built.problem.variables]
    worst, compared = _against_netlist(space, _designs(bounds, 16, 13, corners=False), weighted)
    assert compared >= 14 and worst <= RTOL
    lyap = DesignSpace(space.netlist, space.drive, space.variables, space.roles, polynomial=False)
    designs = _designs(bounds, 16, 13)
    a, b = space.variances(designs, weighted), lyap.variances(designs, weighted)
    assert np.array_equal(np.isfinite(a), np.isfinite(b))
    assert np.nanmax(np.abs(a - b) / b) <= RTOL


def test_unstable_designs_are_detected_and_left_to_the_general_path(base):
    """A negative damper (a non-passive value) makes the closed loop unstable: the Routh
    test refuses it, and the Lyapunov path's answer (no stationary response) stands."""
    net = load("seat_isd_network")
    space = DesignSpace(net, base, ["c11"])
    port = space.port_polynomials()
    designs = {"c11": np.array([500.0, -3e4])}
    var, ok = port.variances(space._port_values(port, designs), 2)
    assert ok.tolist() == [True, False]
    m = space.metrics(designs)
    assert m.valid.tolist() == [True, False]
    with pytest.raises(ValueError):
        netlist_metrics(space.param.netlist_at({"c11": -3e4}), base, space.roles)


def test_gradients_through_the_recursion_equal_the_adjoint_lyapunov_gradients(base):
    """Complex steps through the polynomials against the adjoint gradient of the Lyapunov
    path (a second exact method), and central differences of the seat variance."""
    names = [n for n, _, _ in STUDY]
    net = load("seat_isd_network")
    space = DesignSpace(net, base, names)
    lyap = DesignSpace(net, base, names, polynomial=False)
    design = {"c11": 505.3, "c22": 3.15, "c33": 201.9, "k11": 1.2786e5, "b1": 105.6, "b0": 12.0}
    w = np.zeros(len(space.probe_names) + 1)
    w[0], w[-1] = 1.0, 1e5                  # seat acceleration² + 1e5 · sws²
    var, grad = space.gradient(design, lambda v: w)
    var_l, grad_l = lyap.gradient(design, lambda v: w)
    assert np.allclose(var, var_l, rtol=RTOL, atol=0)
    for n in names:
        assert abs(grad[n] - grad_l[n]) <= 1e-8 * abs(grad_l[n]), n
        h = 1e-4 * design[n]
        up, dn = dict(design), dict(design)
        up[n] += h
        dn[n] -= h
        fd = ((space.variances(up) - space.variances(dn)) @ w)[0] / (2 * h)
        assert abs(grad[n] - fd) <= 1e-5 * abs(grad[n]), n


# --------------------------------------------------------------------------- the search
@pytest.fixture(scope="module")
def texts():
    return seat_template(), inline(NETLISTS / "quarter_car.net"), inline(NETLISTS / "seat_passive.net")


@pytest.mark.parametrize("elements", [1, 2, 3, 4])
def test_search_networks_equal_the_netlist_path(texts, elements):
    scenario = {"name": "C36", "road_class": "C", "speed_kmh": 36.0}
    rng = np.random.default_rng(elements)
    nets = networks(elements)
    pick = nets if len(nets) <= 12 else [nets[i] for i in rng.choice(len(nets), 12, replace=False)]
    for net in pick:
        problem = problem_of(make_task(expression(net), scenario, *texts, {}, 1))
        space = problem.space
        assert space.port_reason() is None, expression(net)
        bounds = [(v.name, v.low, v.high) for v in problem.variables]
        worst, _ = _against_netlist(space, _designs(bounds, 4, 17, corners=False),
                                    metrics={"rms.seat", "sws", "transmissibility"})
        assert worst <= RTOL, expression(net)


@pytest.mark.parametrize("expr", ["k", "k ∥ b", "k ∥ (k + b)", "b + (b ∥ (k + b))",
                                  "(k ∥ b) + (k ∥ b)", "k + (c ∥ (k + (c ∥ k)))",
                                  "b + (b ∥ (c + k + b))"])
def test_conserved_modes_are_cancelled_and_equal_the_netlist_path(texts, expr):
    """A loop of springs (with the seat's k1) or a cutset of inerters: every design's
    denominator and numerators share an exact root s = 0, which the polynomials cancel (the
    relaxed state); the designs are evaluated here, not left to the Lyapunov path."""
    from isd.search.enumerate import parse_expression
    from isd.search.task import conserved_mode

    assert conserved_mode(parse_expression(expr)) is not None
    scenario = {"name": "C36", "road_class": "C", "speed_kmh": 36.0}
    problem = problem_of(make_task(expr, scenario, *texts, {}, 1))
    space = problem.space
    bounds = [(v.name, v.low, v.high) for v in problem.variables]
    designs = _designs(bounds, 40, 19, corners=False)
    port = space.port_polynomials()
    ok = port.variances(space._port_values(port, designs), 40)[1]
    assert ok.mean() >= 0.5, expr
    worst, compared = _against_netlist(space, designs,
                                       metrics={"rms.seat", "sws", "transmissibility"})
    assert compared >= 20 and worst <= RTOL, expr


def test_a_driven_mode_at_zero_is_refused():
    """Two masses joined by the designed damper, pushed by a random force, tied to nothing:
    their velocities diffuse (a driven mode at s = 0).  The accelerations' numerators carry
    the root only through their own factor s, so nothing is cancelled and the designs are
    refused, as the Lyapunov path refuses them."""
    from analog.batch import BatchAssembler
    from analog.portpoly import PortPolynomials
    from analog.stochastic import ShapingFilter
    from circuits import Probe, parse_string

    net = parse_string("free masses\nI1 0 n 1\nC1 n 0 1\nR1 n m {r}\nC2 m 0 2\n.param r=1\n.end\n")
    filt = ShapingFilter(np.array([[-1.0]]), np.array([[1.0]]), np.array([[1.0]]),
                         np.array([[0.0]]))
    L = BatchAssembler(net, ["r1"]).template.output_matrix(
        [Probe.from_text("v(n)"), Probe.from_text("v(m)")])
    for kinds in (["rate", "rate"], ["value", "rate"], ["integral", "rate"]):
        port = PortPolynomials(net, ["r1"], "i1", filt, L, kinds, keep=["n", "m"])
        var, ok = port.variances({"r1": np.array([1.0, 2.0])}, 2)
        assert not ok.any() and np.isnan(var).all(), kinds
