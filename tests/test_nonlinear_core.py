"""The Newton–Raphson core (analog.nonlinear.system/newton/op/dc) on private device groups,
against exact closed forms: a junction and a resistor (Lambert W), a cubic conductance."""
import subprocess
import sys

import numpy as np
import pytest
from nonlinear_private import KINDS, VT, Cubic, Junction, with_elements
from scipy.special import lambertw

import analog
from analog.errors import ConvergenceError
from analog.nonlinear.device import KINDS as DEVICE_KINDS
from analog.nonlinear.op import op
from analog.nonlinear.system import build

DECK = """junction and resistor
V1 in 0 {vin}
R1 in a {r}
.options reltol=1e-9 vntol=1e-12 abstol=1e-18
.op
"""


def _lambert(v, r, is_=1e-14, n=1.0):
    """Exact current of V — R — junction: I = (nVt/R)·W(Is·R/(nVt)·e^((V+Is·R)/(nVt))) − Is."""
    nvt = n * VT
    arg = np.log(is_ * r / nvt) + (v + is_ * r) / nvt
    # W(e^arg) for large arg without overflow: iterate w + ln w = arg
    w = np.real(lambertw(np.exp(arg))) if arg < 700 else arg - np.log(arg)
    for _ in range(50):
        w = w - (w + np.log(w) - arg) / (1 + 1 / w)
    return nvt / r * w - is_


@pytest.mark.parametrize("vin,r", [(1.0, 1e3), (5.0, 1.0), (-3.0, 1e3), (100.0, 10.0)])
def test_junction_operating_point_is_the_lambert_w_closed_form(vin, r):
    net = with_elements(DECK.format(vin=vin, r=r), Junction("D1", ("a", "0")))
    res = op(net, kinds=KINDS)
    i = (res["v(in)"] - res["v(a)"]) / r
    exact = _lambert(vin, r)
    assert i == pytest.approx(exact, rel=1e-8, abs=1e-20)
    assert res.notes == ()
    assert 2 <= res.iterations <= 60


def test_cubic_conductance_against_its_real_root():
    # R i + v = V with i = k v^3: k R v^3 + v - V = 0 has one real root
    net = with_elements(DECK.format(vin=2.0, r=10.0), Cubic("Q1", ("a", "0"), k=0.5))
    res = op(net, kinds=KINDS)
    roots = np.roots([0.5 * 10.0, 0.0, 1.0, -2.0])
    exact = roots[np.abs(roots.imag) < 1e-12].real[0]
    assert res["v(a)"] == pytest.approx(exact, rel=1e-10)


def test_source_stepping_rescues_a_junction_without_limiting():
    # 10 V on 1 ohm and an unlimited junction: the first Newton step overflows exp(), gmin
    # stepping cannot help (the same overflow at every diagonal gmin), source stepping can
    net = with_elements(DECK.format(vin=10.0, r=1.0), Junction("D1", ("a", "0"), limiting=False))
    res = op(net, kinds=KINDS)
    assert res.notes[0] == "Note: Starting dynamic gmin stepping"
    assert "Note: Starting source stepping" in res.notes
    assert res.notes[-1] == "Note: Source stepping completed"
    i = (res["v(in)"] - res["v(a)"]) / 1.0
    assert i == pytest.approx(_lambert(10.0, 1.0), rel=1e-8)


def test_gmin_stepping_first_and_its_notes():
    # itl1 = 100 is ngspice's floor; a junction chain that direct Newton cannot finish in
    # 100 iterations without limiting but diagonal gmin can: 40 V through 1 kohm
    net = with_elements(DECK.format(vin=40.0, r=1e3) + ".options noopiter\n",
                        Junction("D1", ("a", "0"), limiting=False))
    res = op(net, kinds=KINDS)
    assert res.notes[0] == "Note: Starting dynamic gmin stepping"
    i = (res["v(in)"] - res["v(a)"]) / 1e3
    assert i == pytest.approx(_lambert(40.0, 1e3), rel=1e-8)


def test_dc_sweep_continues_from_the_previous_point():
    text = DECK.format(vin=0, r=100.0).replace("\n.op\n", "\n.dc V1 -1 2 0.05\n")
    net = with_elements(text, Junction("D1", ("a", "0")))
    from analog.dc import dc
    res = dc(net, kinds=KINDS)
    # the junction voltage V − I·R (a current from a difference of two volts would lose
    # its digits below a nanoampere)
    exact = np.array([v - 100.0 * _lambert(v, 100.0) for v in res.sweep])
    np.testing.assert_allclose(res["v(a)"], exact, rtol=1e-9, atol=1e-15)
    assert res.sweep[-1] == pytest.approx(2.0)


def test_nonconvergence_is_a_located_error_naming_node_device_and_what_was_tried():
    import nonlinear_private as npv
    net = with_elements(DECK.format(vin=1.0, r=1e3), Junction("D1", ("a", "0")))
    orig = npv.Group.converged
    npv.Group.converged = lambda self, *a: self.keys[0]
    try:
        with pytest.raises(ConvergenceError) as err:
            op(net, kinds=KINDS)
    finally:
        npv.Group.converged = orig
    msg = str(err.value)
    assert "DC operating point: no convergence" in msg
    assert "device d1" in msg.lower()
    assert "tried: Newton (100 iterations), dynamic gmin stepping" in msg
    assert "source stepping" in msg


def test_jacobian_is_g_plus_df_dx_and_the_solver_paths_agree():
    # dense (small) and banded/sparse (above the threshold): the same ladder of junctions
    def ladder(n):
        lines = ["ladder", "V1 n0 0 5"] + [f"R{k} n{k} n{k + 1} 10" for k in range(n)]
        return with_elements("\n".join(lines) + "\n.options reltol=1e-9\n.op\n",
                             *[Junction(f"D{k}", (f"n{k + 1}", "0")) for k in range(n)])
    small = op(ladder(50), kinds=KINDS)
    big = op(ladder(600), kinds=KINDS)
    assert build(ladder(600), KINDS).mna.is_sparse and not build(ladder(50), KINDS).mna.is_sparse
    # the first 50 nodes of the long ladder see the rest as a load: compare KCL residuals
    for res, n in ((small, 50), (big, 600)):
        x = res.x
        nsys = build(ladder(n), KINDS)
        from analog.nonlinear.device import EvalContext
        F, *_ = nsys.residual(x, EvalContext(gmin=0.0), nsys.initial_states(),
                              nsys.mna.B @ nsys.mna.dc_vector())
        assert np.abs(F).max() < 1e-12


def test_kinds_of_the_linear_path_are_the_device_table():
    from analog.mna import NONLINEAR_CLASSES
    assert NONLINEAR_CLASSES == set(DEVICE_KINDS)


def test_a_linear_deck_does_not_import_the_nonlinear_package(tmp_path):
    deck = tmp_path / "rc.net"
    deck.write_text("rc\nV1 in 0 1 ac 1\nR1 in out 1k\nC1 out 0 1u\n.op\n.dc V1 0 1 0.5\n"
                    ".ac dec 2 1 100\n.tran 1m 2m\n.end\n")
    code = ("import sys, analog.cli; analog.cli.main([sys.argv[1]]);"
            "print('analog.nonlinear' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code, str(deck)], capture_output=True,
                         text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "False"
    assert analog.op  # the package itself is importable without it


def test_nodeset_seeds_newton_and_is_then_released():
    # a .nodeset on a node fed by a source (its row has a branch current: held by 1e10 S)
    # and on the junction's node: the answer is the closed form, as without the card
    text = DECK.format(vin=5.0, r=1e3) + ".nodeset v(a)=0.3 v(in)=2\n"
    res = op(with_elements(text, Junction("D1", ("a", "0"))), kinds=KINDS)
    assert res["v(a)"] == pytest.approx(5.0 - 1e3 * _lambert(5.0, 1e3), rel=1e-10)
    assert res["v(in)"] == pytest.approx(5.0, rel=1e-12)


def test_ac_and_tf_about_the_operating_point_are_the_small_signal_closed_form():
    from analog.ac import ac
    from analog.nonlinear.op import small_signal
    from analog.tf import tf
    text = DECK.format(vin=2.0, r=1e3).replace("{vin}", "2") + ".ac lin 3 1 1k\n.tf v(a) V1\n"
    text = text.replace("V1 in 0 2.0", "V1 in 0 2.0 ac 1")
    net = with_elements(text, Junction("D1", ("a", "0")))
    lin, notes = small_signal(analog.assemble(net), KINDS)
    g = (_lambert(2.0, 1e3) + 1e-14) / VT  # the junction's conductance at its bias [S]
    gain = 1.0 / (1.0 + 1e3 * g)
    np.testing.assert_allclose(np.abs(ac(lin)["v(a)"]), gain, rtol=1e-9)
    res = tf(lin)
    assert res.transfer == pytest.approx(gain, rel=1e-9)
    assert res.values()[1] == pytest.approx(1e3 + 1.0 / g, rel=1e-9)
    assert notes == ()
