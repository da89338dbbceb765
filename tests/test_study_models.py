"""The study's models: netlist path vs closed forms; batched evaluation vs the one-design path."""
from __future__ import annotations

import numpy as np
import pytest

from analog.ac import ac
from circuits.parametric import Parametric
from isd.design.space import DesignSpace
from isd.ride.road import Road
from isd.seat.models import base_filter, load, netlist_metrics, seat_response
from isd.seat.networks_tf import declared_network_tf
from isd.seat.roles import roles_of


@pytest.fixture(scope="module")
def base():
    return base_filter(Road.iso("C", 36.0))


@pytest.fixture(scope="module")
def params():
    return {p.name: p.value for p in load("seat_isd_network").params}


def test_quarter_car_netlist_equals_formula_16(params):
    P = params
    f = np.logspace(-1, 2, 200)
    s = 2j * np.pi * f
    num = P["kt"] * (P["c"] * s + P["k"])
    den = (P["ms"] * P["mu"] * s ** 4 + P["c"] * (P["ms"] + P["mu"]) * s ** 3
           + (P["kt"] * P["ms"] + P["k"] * P["ms"] + P["k"] * P["mu"]) * s ** 2 + P["c"] * P["kt"] * s
           + P["k"] * P["kt"])
    got = ac(load("quarter_car"), f, probes=["v(body)"])["v(body)"]
    np.testing.assert_allclose(got, num / den, rtol=1e-9)


def test_table3_network_from_the_netlist_reproduces_table2(params):
    """T(s) of the declared network, computed from the netlist, against the printed Table 2.
    Table 2 prints three significant figures: each printed coefficient is within half a unit
    of its third digit, δ_i = 0.5e-2·10^e/|t_i| relative; after normalising by the printed
    b2 the allowed relative difference is δ_i + δ_b2 (+ the immittance's rounding, far below)."""
    num, den = declared_network_tf(load("seat_isd_network"))
    t2n = np.array([params[f"t2_a{i}"] for i in (2, 1, 0)])
    t2d = np.array([params[f"t2_b{i}"] for i in (2, 1, 0)])

    def delta(t):  # half a unit of the third significant digit, relative
        return 0.5 * 10.0 ** (np.floor(np.log10(np.abs(t))) - 2) / np.abs(t)

    for ours, raw in ((num / den[0], t2n), (den / den[0], t2d)):
        printed = raw / t2d[0]
        tol = delta(raw) + delta(t2d[0]) + 1e-12
        assert np.all(np.abs(ours / printed - 1) <= tol), (ours, printed, tol)


# one-way seats driven by the quarter car, and the netlists of vehicle + seat driven by the road
ONE_WAY = ["seat_passive", "seat_isd_network", "seat_mechatronic"]
TWO_WAY = ["vehicle_seat_isd", "vehicle_seat_coupled_passive", "vehicle_seat_coupled_isd"]


@pytest.mark.parametrize("name", ONE_WAY)
def test_batched_evaluation_equals_one_design_path(name, base):
    """Every one-way study model, at its own values and at 5 random designs of k1 and c2 (a
    seat and a human parameter): the batched path equals re-parsing + generalized Schur +
    Lyapunov.  The designs span the study's sensitivity range of k1, 5–25 kN/m (Figs 10–11,
    BRIEF "Sensitivity"), and c2 within a factor 2 of Table 1's 2475 N·s/m.

    Tolerance: each path's values are those of a state space within n·eps of the design's
    (backward-stable eigen/Schur reductions), which moves a modal response by at most
    8n·eps·cond(V) relative (the modal rounding bound of tests/rounding.py); two paths, so
    twice that, with V the eigenvectors of the design's state space and of the drive's."""
    from rounding import EPS

    from analog.mna import assemble
    from analog.statespace import state_space

    net = load(name)
    space = DesignSpace(net, base, ["k1", "c2"])
    rng = np.random.default_rng(7)
    k1 = np.r_[net.param("k1"), rng.uniform(5e3, 25e3, 5)]
    c2 = np.r_[net.param("c2"), rng.uniform(2475 / 2, 2 * 2475, 5)]
    m = space.metrics({"k1": k1, "c2": c2}, ["seat", "base"])
    par = Parametric(net, ["k1", "c2"])
    drive_cond = np.linalg.cond(np.linalg.eig(base.A)[1])
    for k in range(len(k1)):
        design = par.netlist_at({"k1": k1[k], "c2": c2[k]})
        ss = state_space(assemble(design))
        n = ss.A.shape[0] + base.A.shape[0]
        rel = 2 * 8 * n * EPS * max(ss.modal[3], drive_cond)
        ref = netlist_metrics(design, base, None, ["seat", "base"])
        for key, want in ref.items():
            assert m[key][k] == pytest.approx(want, rel=rel, abs=0), (key, k)


@pytest.mark.slow
@pytest.mark.parametrize("name", TWO_WAY)
def test_two_way_models_equal_the_frequency_integral(name):
    """The road-driven vehicle + seat netlists, at their own values and two random designs:
    RMS accelerations and the working space equal ∫|H|²S df of direct MNA solves (the
    oracle; two quadrature rules agree to its `err`).  The one-design reduction is not the
    oracle here: on the vehicle chain it loses ~1e-9 depending on the BLAS kernel."""
    from oracles import psd_variance

    net = load(name)
    drive = Road.iso("C", 36.0).velocity_filter()
    roles = roles_of(net)
    space = DesignSpace(net, drive, ["k1", "c2"])
    rng = np.random.default_rng(3)
    k1 = np.r_[net.param("k1"), rng.uniform(8e3, 3e4, 2)]
    c2 = np.r_[net.param("c2"), rng.uniform(1e3, 5e3, 2)]
    m = space.metrics({"k1": k1, "c2": c2})
    par = Parametric(net, ["k1", "c2"])
    sws = "v({},{})".format(*roles.sws)
    for k in range(len(k1)):
        design = par.netlist_at({"k1": k1[k], "c2": c2[k]})
        for probe, key, kind in ((roles.probes["seat"], "rms.seat", "rate"),
                                 (roles.probes["head"], "rms.head", "rate"), (sws, "sws", "integral")):
            var, err = psd_variance(design, roles.source, drive, probe, kind)
            assert err < 1e-12
            assert m[key][k] == pytest.approx(np.sqrt(var), rel=1e-10), (key, k)


def test_mechatronic_seat_equals_network_seat(base):
    """Table 4 is derived from Table 3 by Formula 14 in paper_params.lib, so the motor seat
    and the network seat are the same mechanical system."""
    net = seat_response(load("seat_isd_network"), base)
    mech = seat_response(load("seat_mechatronic"), base)
    for part, value in net.rms.items():
        assert mech.rms[part] == pytest.approx(value, rel=1e-9)
    assert mech.sws == pytest.approx(net.sws, rel=1e-9)


def test_paper_pattern_isd_lowers_every_part_but_widens_sws(base):
    pas = seat_response(load("seat_passive"), base)
    isd = seat_response(load("seat_isd_network"), base)
    for part in ("seat", "pelvis", "upper_trunk", "viscera", "head"):
        assert isd.rms[part] < pas.rms[part]
    assert isd.transmissibility < pas.transmissibility
    assert isd.sws > pas.sws  # the paper's design violates its own SWS constraint


def test_sws_from_velocities_equals_spring_force_over_stiffness(base):
    """A second method for the working space: in the mobility analogy i(Lk1) is the force of
    the seat spring, k1·(x_base − x_seat), so its RMS over k1 is the RMS relative displacement."""
    from analog.mna import assemble
    from analog.statespace import state_space
    from analog.stochastic import stationary
    from circuits import Probe

    for name in ("seat_passive", "seat_isd_network"):
        net = load(name)
        ss = state_space(assemble(net))
        spring = stationary(ss, "Vbase", base, ss.system.output_matrix([Probe("i", ("Lk1",))]))
        assert netlist_metrics(ss, base)["sws"] == pytest.approx(spring.rms[0] / net.param("k1"), rel=1e-9)


def test_wk_weighted_seat_rms_equals_weighted_psd_integral(base):
    from analog.mna import assemble
    from analog.statespace import state_space
    from analog.stochastic import stationary
    from circuits import Probe
    from isd.ride.weighting import weighting

    net = load("seat_isd_network")
    r = seat_response(net, base)
    ss = state_space(assemble(net))
    st = stationary(ss, "Vbase", base, ss.system.output_matrix([Probe("v", ("seat",))]), derivative=True)
    f = np.concatenate([np.linspace(0, 1, 20001)[:-1], np.linspace(1, 400, 200001)])
    psd = st.output_psd(f)[:, 0] * weighting("wk").magnitude(f) ** 2
    assert np.sqrt(np.trapezoid(psd, f)) == pytest.approx(r.weighted_rms["seat"], rel=1e-5)
    # the implementation's own expression on the same two numbers (same operations)
    assert r.seat_factor == pytest.approx(100 * r.weighted_rms["seat"] / r.weighted_rms["base"], rel=1e-12)


def test_results_do_not_depend_on_what_was_evaluated_before(tmp_path):
    """A tiny inertance (1.3e-10 kg) after b0 = 50 kg, on the seat with the network k + b
    (road B at 108 km/h): the first design's structure plan is near-singular for it, so it
    must get a plan of its own — the one-design path's answer to 1e-9 (joining the plan
    cost 2.7e-6), and the same as a fresh evaluation."""
    from circuits import parse_file
    from isd.search.enumerate import parse_expression, subckt
    from isd.search.task import render, seat_template

    text = render(seat_template(), subckt(parse_expression("k + b"),
                                          values={"k1": 9410.178272792673, "b1": 76.91128585067095}), 0.0)
    path = tmp_path / "seat.net"
    path.write_text(text)
    net = parse_file(path)
    drive = base_filter(Road.iso("B", 108.0))
    warm = DesignSpace(net, drive, ["t_b0"])
    warm.metrics({"t_b0": np.array([50.0])})
    after = warm.metrics({"t_b0": np.array([1.328e-10])})["rms.seat"][0]
    fresh = DesignSpace(net, drive, ["t_b0"]).metrics({"t_b0": np.array([1.328e-10])})["rms.seat"][0]
    want = netlist_metrics(parse_file(path, params={"t_b0": 1.328e-10}), drive)["rms.seat"]
    assert after == pytest.approx(want, rel=1e-9)
    assert after == pytest.approx(fresh, rel=1e-9)
