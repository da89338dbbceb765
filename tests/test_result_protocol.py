"""One result protocol: every analysis result has ``to_dict``, ``to_csv`` and ``plot``, and
its CSV holds exactly the numbers of its dictionary."""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import analog
from analog.results import Result
from circuits import parse_string

DECK = """two-pole RC ladder with a port for .sp
V1 in 0 dc 1 ac 1 portnum 1 z0 50 pulse(0 1 0 1u 1u 1 2)
R1 in mid 1k
C1 mid 0 1u
R2 mid out 2k
C2 out 0 0.5u
R3 out 0 10k
.op
.ac dec 5 1 10k
.tran 50u 2m
.noise v(out) V1 dec 5 1 10k
.pz in 0 out 0 vol pz
.sens v(out)
.sp dec 5 1 10k
.print ac v(out) v(mid)
.print tran v(out)
"""


def _results():
    net = parse_string(DECK)
    return {"op": analog.op(net), "ac": analog.ac(net), "tran": analog.tran(net),
            "noise": analog.noise(net), "pz": analog.pz(net), "sens": analog.sens(net),
            "sp": analog.sp(net)}


RESULTS = _results()


def _flat(value) -> list[float]:
    """Every number of a JSON value, in order ([re, im] pairs flattened)."""
    if isinstance(value, dict):
        return [x for v in value.values() for x in _flat(v)]
    if isinstance(value, (list, tuple)):
        return [x for v in value for x in _flat(v)]
    return [float(value)] if isinstance(value, (int, float)) else []


@pytest.mark.parametrize("kind", sorted(RESULTS))
def test_every_result_follows_the_protocol(kind):
    assert isinstance(RESULTS[kind], Result)


@pytest.mark.parametrize("kind", sorted(RESULTS))
def test_csv_holds_the_numbers_of_the_dictionary(kind, tmp_path):
    res = RESULTS[kind]
    d = res.to_dict()
    json.dumps(d, allow_nan=False)  # JSON-ready and finite
    path = tmp_path / f"{kind}.csv"
    res.to_csv(path)
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    from_csv = sorted(float(x) for row in rows[1:] for x in row if _is_number(x))
    from_dict = sorted(_flat({k: v for k, v in d.items() if k not in ("ports", "z0")}))
    # same multiset of numbers (pz rows also carry their kind; sp's ports and z0 are metadata)
    assert len(from_csv) == len(from_dict) and len(from_csv) > 0
    np.testing.assert_array_equal(from_csv, from_dict)


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(RESULTS))
def test_plots_draw(kind):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ax = RESULTS[kind].plot()
    axes = list(np.ravel(ax))
    assert all(a.lines or a.patches for a in axes)
    plt.close("all")


def test_values_agree_with_the_closed_form():
    """The numbers the protocol carries are the analysis's: the DC divider and H(j2πf).
    The port source has its z0 = 50 Ω in series (ngspice's port model)."""
    r1 = 1e3 + 50.0
    d = RESULTS["op"].to_dict()
    assert d["v(out)"] == pytest.approx(10e3 / (r1 + 12e3), rel=1e-12)
    ac = RESULTS["ac"].to_dict()
    f = np.array(ac["freq"])
    s = 2j * np.pi * f
    # ladder: Z2 = R2 + (R3 ∥ 1/(s C2)), H = Zmid/(R1 + Zmid) · (R3∥C2)/Z2
    zc2 = 10e3 / (1 + s * 10e3 * 0.5e-6)
    z2 = 2e3 + zc2
    zmid = 1 / (s * 1e-6 + 1 / z2)
    h = zmid / (r1 + zmid) * zc2 / z2
    got = np.array(ac["v(out)"]) @ np.array([1, 1j])
    np.testing.assert_allclose(got, h, rtol=1e-10)


def _isd_results():
    from isd.design.optimize import Constraint, Objective, Problem, Settings, pso
    from isd.design.space import DesignSpace, Variable
    from isd.ride.road import Road
    from isd.seat.models import base_filter, load, seat_response
    base = base_filter(Road.iso("C", 36.0))
    net = load("seat_isd_network")
    space = DesignSpace(net, base, ["k1", "b0"])
    metrics = space.metrics({"k1": np.array([8e3, 12e3, 16e3]), "b0": np.array([0.0, 40.0, 90.0])})
    passive = DesignSpace(load("seat_passive"), base).metrics({}).row(0)
    prob = Problem(space, [Variable("k1", 5e3, 25e3), Variable("b0", 0.0, 120.0, "linear")],
                   Objective((("rms.seat", 1.0),), (Constraint("sws", 1.0),)), passive)
    best = pso(prob, np.random.default_rng(1), Settings(6, 3), progress=False)
    from isd.synthesis.positive_real import certify
    cert = certify([8.0, 30.0, 2.5], [1.0, 4.0, 3.0])  # Formula 11: 30·4 ≥ (√24 − √7.5)²
    return {"comfort": seat_response(net, base), "metrics": metrics, "optimum": best,
            "certificate": cert}


ISD_RESULTS = _isd_results()


@pytest.mark.parametrize("kind", sorted(ISD_RESULTS))
def test_application_results_follow_the_protocol(kind, tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    res = ISD_RESULTS[kind]
    assert isinstance(res, Result)
    d = res.to_dict()
    json.dumps(d)
    res.to_csv(tmp_path / "r.csv")
    with open(tmp_path / "r.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    from_csv = sorted(float(x) for row in rows[1:] for x in row if _is_number(x))
    if kind == "optimum":  # the CSV holds the variables, metrics and objective
        want = sorted(_flat([d["variables"], d["metrics"], d["objective"]]))
    elif kind == "certificate":  # the CSV holds each condition's margin
        want = sorted(float(c["margin"]) for c in d["conditions"] if c["margin"] is not None)
        assert [r[1] for r in rows[1:]] == [str(c["holds"]).lower() for c in d["conditions"]]
        assert d["positive_real"] is True
    elif kind == "metrics":  # valid as 0/1 in the CSV, as booleans in JSON
        want = sorted(_flat({k: v for k, v in d.items() if k != "valid"}) + [float(b) for b in d["valid"]])
    else:
        want = sorted(_flat(d))
    np.testing.assert_array_equal(from_csv, want)
    ax = res.plot()
    assert ax.lines or ax.patches
    plt.close("all")


def test_comfort_metrics_keep_the_study_summary_keys():
    d = ISD_RESULTS["comfort"].to_dict()
    assert set(d) == {"rms", "sws", "transmissibility", "wk_rms", "seat_factor_percent"}
    assert set(d["wk_rms"]) == {"seat", "base"}
    assert d["transmissibility"] == pytest.approx(d["rms"]["seat"] / d["rms"]["base"], rel=1e-14)


def test_batched_metrics_are_the_one_comfort_object():
    """DesignSpace's batch and the one-design netlist path give the same ComfortMetrics."""
    from isd.design.space import DesignSpace
    from isd.ride.road import Road
    from isd.seat.models import base_filter, load, seat_response
    base = base_filter(Road.iso("C", 36.0))
    net = load("seat_isd_network")
    one = seat_response(net, base)
    batch = DesignSpace(net, base).metrics({}, ["seat", "base"]).comfort()
    assert batch.batch_shape == (1,) and batch.seat == one.seat
    got = batch.design(0).named()
    for name, value in one.named().items():
        # the batched and one-design paths' contract (isd.study.CHECKS): ≤ 1e-9 relative
        assert got[name] == pytest.approx(value, rel=1e-9), name
