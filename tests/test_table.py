"""E/G ``TABLE`` with ngspice 39's rounded corners (:mod:`circuits.table`).

Live against ngspice 39: a dense ``.dc`` sweep through every corner's blend and beyond
both ends of two tables, the operating point and small-signal slope inside blends, and a
transient that crosses the corners both ways.  Closed forms: the blend's parabola, its
value and slope continuous at the blend's edges, its derivative tree.

The tolerances:

* E2's control is the swept source itself, so its input is exact at every Newton
  iterate after the first and both simulators evaluate the same function of the same
  number; they differ by rounding only: ngspice evaluates the parabola as
  ``a·x² + b·x + c`` in x, whose terms here are below 20 (|a| = 5, |b| = 11, |c| ≈ 4 at
  the corner x = −1), so a few ulp of 20, under 1e-14 V; asserted to 1e-12 V.
* G3's control ``v(a)² − 1`` is nonlinear, so ngspice may stop with its code model's
  input one iteration old: within Newton's test, ``reltol·|x| + vntol``, twice that
  between two solutions (as :mod:`tests.test_nonlinear_ngspice`).
* an operating point: the same Newton tolerance; its slope (the AC gain) then within the
  table's curvature times that input tolerance.
"""
from __future__ import annotations

import numpy as np
import pytest

from analog.ac import ac
from analog.dc import dc
from analog.ngspice import run
from analog.op import op
from circuits import parse_string
from circuits.behavioural import array_functions
from circuits.expr import Name, Num
from circuits.expr_array import evaluate_array
from circuits.expr_diff import derivative
from circuits.table import DOMAIN, table_function

RELTOL, VNTOL, ABSTOL = 1e-6, 1e-9, 1e-12
TIGHT = f".options reltol={RELTOL:g} abstol={ABSTOL:g} vntol={VNTOL:g}\n"
E_TABLE = [(-1.0, -2.0), (0.0, 0.0), (0.5, 1.0), (1.0, 1.5)]
G_TABLE = [(-0.8, 1e-3), (0.2, -1e-3), (3.0, 2e-3)]
M, R = 2.0, 1e3  # G3's multiplier; the loads [Ω]


def _pairs(table) -> str:
    return " ".join(f"({x:g}, {y:g})" for x, y in table)


def _pts(table) -> list[float]:
    return [v for xy in table for v in xy]


DECK = f"""E and G TABLE through every corner and beyond both ends
V1 a 0 {{source}}
E2 e2 0 TABLE {{{{v(a)}}}} = {_pairs(E_TABLE)}
R2 e2 0 {R:g}
G3 0 g TABLE {{{{v(a)*v(a) - 1}}}} = {_pairs(G_TABLE)} m={M:g}
R3 g 0 {R:g}
{TIGHT}{{analyses}}.end
"""


def _blends(table) -> list[tuple[float, float]]:
    """Each corner's blend [x − h, x + h] (h a tenth of the shorter adjacent segment, the
    table extended by a segment at each end)."""
    xs = [x for x, _ in table]
    seg = np.diff([2 * xs[0] - xs[1], *xs, 2 * xs[-1] - xs[-2]])
    return [(x - DOMAIN * min(a, b), x + DOMAIN * min(a, b))
            for x, a, b in zip(xs, seg[:-1], seg[1:])]


@pytest.mark.ngspice
def test_dense_dc_sweep_through_every_corner_and_beyond_both_ends(ngspice):
    deck = DECK.format(source="0", analyses=".dc V1 -2.5 2.5 5m\n")
    ng = run(deck).plot("dc")
    ours = dc(parse_string(deck))
    a = np.real(ng["v(a)"])
    u = a * a - 1
    # the sweep samples every blend (at least ten points each) and both flat ends
    for inputs, table in ((a, E_TABLE), (u, G_TABLE)):
        for lo, hi in _blends(table):
            assert np.count_nonzero((inputs > lo) & (inputs < hi)) >= 10, (lo, hi)
        assert inputs.min() < _blends(table)[0][0] and inputs.max() > _blends(table)[-1][1]
    e = np.real(ng["v(e2)"])
    np.testing.assert_allclose(ours["v(e2)"], e, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ours["i(e2)"], np.real(ng["i(e2)"]), rtol=0, atol=1e-12 / R)
    g = np.real(ng["v(g)"])
    np.testing.assert_allclose(ours["v(g)"], g, rtol=2 * RELTOL, atol=2 * VNTOL)
    # and ngspice's numbers are the rounded table: the measured -1.9875 V at x = -1.05
    # (the parabola -2 + 0.2 - 0.3 + 5·0.15²), flat beyond both ends
    k = np.argmin(np.abs(a + 1.05))
    assert a[k] == pytest.approx(-1.05, abs=1e-12) and e[k] == pytest.approx(-1.9875, abs=1e-12)
    assert np.all(e[a < -1.1] == -2.0) and np.all(e[a > 1.05] == 1.5)


@pytest.mark.ngspice
@pytest.mark.parametrize("a0", [
    -1.04,  # E2 in the blend of x = -1
    -0.5,   # E2 on a segment
    0.42,   # G3 in the blend of u = -0.8
    0.5,    # E2 at a corner's centre
    1.0,    # E2 at the last corner's centre, G3 on a segment
    2.0,    # G3 at the last corner's centre, E2 flat beyond the end
    3.0,    # both flat beyond the end
])
def test_operating_point_and_small_signal_slope_in_the_blends(ngspice, a0):
    deck = DECK.format(source=f"dc {a0} ac 1", analyses=".op\n.ac lin 1 1 1\n")
    res = run(deck)
    net = parse_string(deck)
    point, gain = op(net), ac(net)
    curvature = {  # d(slope)/d(input) of each output, for the slope's tolerance
        "v(e2)": table_function(a0, *_pts(E_TABLE), order=2),
        "v(g)": M * R * 2 * abs(a0) * table_function(a0 * a0 - 1, *_pts(G_TABLE), order=2),
    }
    for name, u in (("v(e2)", a0), ("v(g)", a0 * a0 - 1)):
        ref = res.plot("op")[name][0]
        assert point[name] == pytest.approx(ref, rel=2 * RELTOL, abs=2 * VNTOL), name
        slope = res.plot("ac")[name][0]
        tol = abs(curvature[name]) * 2 * (RELTOL * abs(u) + VNTOL) + 1e-12 * abs(slope)
        assert abs(gain[name][0] - slope) <= tol, (name, gain[name][0], slope)


@pytest.mark.ngspice
def test_transient_crossing_the_corners_both_ways(ngspice):
    from tests.test_nonlinear_ngspice import _tran_agrees

    deck = f"""E and G TABLE in a transient: rounded corners crossed both ways
V1 in 0 sin(0 2.5 1k)
R1 in a 1k
C1 a 0 100n
E2 e2 0 TABLE {{v(a)}} = {_pairs(E_TABLE)}
R2 e2 c 1k
C2 c 0 100n
G3 0 g TABLE {{v(a)*v(a) - 1}} = {_pairs(G_TABLE)} m={M:g}
R3 g 0 1k
C3 g 0 100n
{TIGHT}.tran 5u 1m
.end
"""
    _tran_agrees(deck, ["v(a)", "v(c)", "v(g)"])
    a = run(deck).plot("tran")["v(a)"].real
    assert a.min() < -1.1 and a.max() > 2.07  # beyond E2's ends and G3's last blend


CORNERS = [  # (x(i-1), y(i-1)), (xi, yi), (x(i+1), y(i+1)) around an inner corner
    ((-1.0, -2.0), (0.0, 0.0), (0.5, 1.0)),
    ((0.2, -1e-3), (3.0, 2e-3), (3.5, -4e-3)),
    ((-3.0, 7.0), (-2.5, 7.0), (10.0, -1.0)),
]


@pytest.mark.parametrize("left, mid, right", CORNERS)
def test_the_blend_is_the_tangent_parabola(left, mid, right):
    """At ``xi ± h`` the blend meets both segments with their slopes; at ``xi`` it is
    ``yi + (su − sl)·h/4`` with slope ``(sl + su)/2``; its curvature ``(su − sl)/(2h)``."""
    pts = _pts([left, mid, right])
    (x0, y0), (x1, y1), (x2, y2) = left, mid, right
    sl, su = (y1 - y0) / (x1 - x0), (y2 - y1) / (x2 - x1)
    h = 0.1 * min(x1 - x0, x2 - x1)
    scale = abs(y1) + abs(sl * h) + abs(su * h) + abs(x1) * (abs(sl) + abs(su))
    tol = 16 * np.finfo(float).eps * scale

    def f(x, order=0):
        return float(table_function(x, *pts, order=order))

    for edge, s in ((x1 - h, sl), (x1 + h, su)):
        line = y1 + s * (edge - x1)
        assert f(edge) == pytest.approx(line, abs=tol)
        assert f(edge, 1) == pytest.approx(s, abs=tol / h)
        # just outside and just inside: the same value and slope (continuous, C¹)
        for x in (np.nextafter(edge, -np.inf), np.nextafter(edge, np.inf)):
            assert f(x) == pytest.approx(line, abs=tol)
            assert f(x, 1) == pytest.approx(s, abs=tol / h)
    assert f(x1) == pytest.approx(y1 + (su - sl) * h / 4, abs=tol)
    assert f(x1, 1) == pytest.approx((sl + su) / 2, abs=tol / h)
    assert f(x1 + h / 3, 2) == pytest.approx((su - sl) / (2 * h), rel=1e-14)
    assert f(x1 - 2 * h, 2) == 0.0 and f(x1 + 2 * h, 2) == 0.0


def test_ends_are_flat_and_the_end_corners_rounded():
    """Beyond the table its end values; each end point a corner rounded over a tenth of
    its one segment (the added point a segment away is on the same flat line)."""
    pts = _pts(E_TABLE)
    x = np.array([-50.0, -1.2, 1.1, 50.0])
    assert np.all(table_function(x, *pts) == [-2.0, -2.0, 1.5, 1.5])
    assert np.all(table_function(x, *pts, order=1) == 0.0)
    # at the first point x = -1: sl = 0, su = 2, h = 0.1 → -2 + 2·0.1/4
    assert float(table_function(-1.0, *pts)) == pytest.approx(-1.95, abs=1e-15)


def test_slope_and_derivative_tree_are_the_derivative_of_the_value():
    """Second method: the central difference of the value, on a grid through every
    blend; and the derivative tree of ``#table(3·x, …)`` is 3·slope(3·x)."""
    pts = _pts(E_TABLE)
    x = np.linspace(-1.3, 1.3, 2601)
    step = 1e-6  # central difference error ≤ curvature jump · step at a blend edge
    numeric = (table_function(x + step, *pts) - table_function(x - step, *pts)) / (2 * step)
    # away from the blend edges (where the curvature jumps) the difference is exact to
    # O(step²·0) (a parabola) plus rounding (1e-16/step)
    edges = np.array([e for b in _blends(E_TABLE) for e in b])
    far = np.min(np.abs(x[:, None] - edges[None, :]), axis=1) > 2 * step
    np.testing.assert_allclose(numeric[far], table_function(x[far], *pts, order=1),
                               rtol=0, atol=1e-8)
    from circuits.expr import BinOp, Call
    from circuits.table import TABLE
    tree = Call(TABLE, (BinOp("*", Num(3.0, 0), Name("#0", 0), 0),
                        *(Num(v, 0) for v in pts)), 0)
    d = evaluate_array(derivative(tree, "#0"), {"#0": x / 3}, array_functions())
    np.testing.assert_allclose(d, 3 * table_function(x, *pts, order=1), rtol=1e-15, atol=0)


@pytest.mark.ngspice
def test_a_single_pair_is_a_constant(ngspice):
    """inpcom.c makes a one-pair TABLE a voltage source of y0 (the expression unread):
    E a constant voltage, G a constant current m·y0."""
    deck = f"""one-pair TABLEs
V1 a 0 0.3
E2 e2 0 TABLE {{v(a)}} = (-1, -2)
R2 e2 0 1k
G3 0 g TABLE {{v(a)}} = (5, 1.5m) m=2
R3 g 0 1k
{TIGHT}.op
.end
"""
    ref = run(deck).plot("op")
    ours = op(parse_string(deck))
    for name in ("v(e2)", "i(e2)", "v(g)"):
        assert ours[name] == pytest.approx(ref[name][0], rel=1e-15, abs=0), name
    assert ours["v(e2)"] == -2.0 and ours["v(g)"] == pytest.approx(3.0, rel=1e-15)
