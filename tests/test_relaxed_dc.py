"""Statically indeterminate circuits: the relaxed DC state, against closed forms and ngspice.

Mobility analogy: a mass on two parallel springs is a capacitor beside a loop of two
inductors; at DC the loop current (the split of the static force between the springs) is
not fixed by the circuit.  The relaxed state — no flux around the loop, i.e. no preload —
is the one reached from rest: the force splits by stiffness, L1 i1 = L2 i2.  Dually, a
node reached only through capacitors keeps zero net charge: series capacitors divide a
DC voltage as C1 / (C1 + C2).
"""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from analog.errors import SingularCircuitError
from analog.op import op
from analog.transient import tran
from circuits import parse_string
from circuits.graph import check, relaxed_directions

SPRINGS = """mass on two parallel springs under a constant force
I1 0 m dc {force}
Cm m 0 10
L1 m 0 {l1}
L2 m 0 {l2}
R1 m 0 100
{extra}
.op
.tran 1m 0.5
.print tran v(m) i(L1)
.end
"""

DIVIDER = """series capacitors on a DC + sine source
V1 a 0 dc 1 sin(1 0.5 10)
C1 a b {c1}
C2 b 0 {c2}
R1 a 0 1k
.op
.tran 1m 0.3
.end
"""


def springs(force=1.0, l1=1e-3, l2=2e-3, extra=""):
    return parse_string(SPRINGS.format(force=force, l1=l1, l2=l2, extra=extra))


@pytest.mark.parametrize("force,l1,l2", [(1.0, 1e-3, 2e-3), (-3.5, 4e-4, 1e-5), (2.0, 1.0, 1.0)])
def test_parallel_springs_share_the_force_by_stiffness(force, l1, l2):
    """Zero loop flux: i1 = F·L2/(L1 + L2) (= F·k1/(k1 + k2)), and the springs hold the
    mass at v = 0."""
    res = op(springs(force, l1, l2))
    assert res["i(L1)"] == pytest.approx(force * l2 / (l1 + l2), rel=1e-12)
    assert res["i(L2)"] == pytest.approx(force * l1 / (l1 + l2), rel=1e-12)
    assert abs(res["v(m)"]) <= 1e-12 * abs(force) * 100


def test_coupled_springs_have_equal_flux():
    """With a coupling M = k·√(L1 L2) the fluxes L1 i1 + M i2 and M i1 + L2 i2 are equal:
    i1 = F (L2 − M)/(L1 + L2 − 2M)."""
    l1, l2, k = 1e-3, 3e-3, 0.4
    res = op(springs(2.0, l1, l2, "K1 L1 L2 0.4"))
    m = k * math.sqrt(l1 * l2)
    assert res["i(L1)"] == pytest.approx(2.0 * (l2 - m) / (l1 + l2 - 2 * m), rel=1e-12)
    assert l1 * res["i(L1)"] + m * res["i(L2)"] == pytest.approx(m * res["i(L1)"] + l2 * res["i(L2)"],
                                                                 rel=1e-12)


def test_the_relaxed_state_is_an_equilibrium_of_the_transient():
    """Started from the relaxed DC state under the constant force, nothing moves: the
    transient keeps i1 = 2/3 A and v(m) = 0 (the exact discretisation of an equilibrium)."""
    res = tran(springs())
    i1 = res["i(L1)"]
    assert np.allclose(i1, 2 / 3, rtol=0, atol=1e-12) and np.abs(res["v(m)"]).max() <= 1e-12


@pytest.mark.parametrize("c1,c2", [(1e-6, 2e-6), (5e-9, 1e-6)])
def test_series_capacitors_divide_with_zero_charge(c1, c2):
    """Node b keeps zero net charge: v(b) = v(a)·C1/(C1 + C2) at DC and at every step of
    the transient (the source's sine included)."""
    net = parse_string(DIVIDER.format(c1=c1, c2=c2))
    assert op(net)["v(b)"] == pytest.approx(c1 / (c1 + c2), rel=1e-12)
    res = tran(net)
    np.testing.assert_allclose(res["v(b)"], res["v(a)"] * c1 / (c1 + c2), rtol=1e-10, atol=1e-13)


@pytest.mark.ngspice
def test_series_capacitors_agree_with_ngspice(ngspice, tmp_path):
    """ngspice reaches the same operating point after its gmin/source-stepping fallback
    (read from its printed table: its runner refuses decks that report a singular matrix)."""
    deck = DIVIDER.format(c1=1e-6, c2=2e-6).replace(".tran 1m 0.3\n", ".print op v(b)\n")
    path = tmp_path / "div.cir"
    path.write_text(deck)
    out = subprocess.run([ngspice, "-b", str(path)], capture_output=True, text=True,
                         timeout=60, cwd=tmp_path).stdout
    vb = float(out.split("Index")[1].splitlines()[2].split()[1])
    assert vb == pytest.approx(op(parse_string(deck))["v(b)"], rel=1e-6)  # ngspice prints 7 digits


FREE = """free mass under a force
I1 0 m {source}
Cm m 0 10
{card}
.end
"""


def test_a_force_on_a_free_mass_has_no_operating_point_but_runs_from_rest():
    """A DC force on a free mass (a current into a capacitor-only node): no DC solution,
    refused with the reason by .op and by check alike; from rest (uic) the transient is
    the ramp v = F t / m."""
    net = parse_string(FREE.format(source="dc 1", card=".op"))
    with pytest.raises(SingularCircuitError, match="drives it with a DC current"):
        op(net)
    assert [d.severity for d in check(net)] == ["error"]
    ramp = parse_string(FREE.format(source="dc 1", card=".tran 10m 1 uic"))
    assert not [d for d in check(ramp) if d.severity == "error"]
    res = tran(ramp)
    np.testing.assert_allclose(res["v(m)"], res.time / 10, rtol=1e-12, atol=1e-15)


DECKS = {
    "springs": SPRINGS.format(force=1, l1=1e-3, l2=2e-3, extra=""),
    "divider": DIVIDER.format(c1=1e-6, c2=2e-6),
    "free_dc": FREE.format(source="dc 1", card=".op"),
    "free_step": FREE.format(source="pwl(0 0 1m 1)", card=".tran 1m 0.1"),
    "v_across_spring": "v\nV1 a 0 dc 1\nL1 a 0 1m\nR1 a 0 10\n.op\n.end\n",
    "v_across_spring_ac": "v\nV1 a 0 dc 0 ac 1\nL1 a 0 1m\nR1 a 0 10\n.op\n.end\n",
    "floating": "f\nV1 a 0 dc 1\nR1 a 0 1k\nR2 b c 1k\n.op\n.end\n",
}


@pytest.mark.parametrize("name", sorted(DECKS))
def test_check_and_the_solver_agree(name):
    """check() has an error exactly when the DC solution is refused; a relaxed-state warning
    exactly when the DC matrix is singular but solved."""
    from analog.mna import assemble
    from analog.op import solve_dc

    net = parse_string(DECKS[name])
    analysis = "tran" if net.analyses[0].kind == "tran" else "op"
    diags = check(net, analysis)
    system = assemble(net)
    try:
        solve_dc(system, system.B @ system.dc_vector(), analysis)
        refused = False
    except SingularCircuitError:
        refused = True
    assert refused == any(d.severity == "error" for d in diags), diags
    if not refused:
        singular = np.linalg.matrix_rank(system.G.toarray() if system.is_sparse else system.G) \
            < system.size
        assert singular == bool(relaxed_directions(diags)), diags


@pytest.mark.slow
def test_the_command_line_warns_and_runs(tmp_path):
    path = tmp_path / "springs.net"
    path.write_text(DECKS["springs"])
    r = subprocess.run([sys.executable, "-m", "analog", str(path)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "warning: loop of inductors L1 (line 4), L2 (line 5)" in r.stderr and "uic" in r.stderr
    assert "0.666666667" in r.stdout
    r = subprocess.run([sys.executable, "-m", "circuits", "check", str(path)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "warning: loop of inductors" in r.stdout + r.stderr


@pytest.mark.slow
def test_a_floating_part_is_refused_by_check_and_by_the_solver_alike(tmp_path):
    """R2 touches nothing that reaches ground: G + sC is singular at every frequency, an
    error for check and for every analysis of python -m analog (no 0 V made up)."""
    path = tmp_path / "float.net"
    path.write_text("f\nV1 a 0 dc 1 ac 1\nR1 a 0 1k\nR2 b c 1k\n.ac dec 2 1 100\n.end\n")
    r = subprocess.run([sys.executable, "-m", "circuits", "check", str(path)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "no connection to ground" in r.stdout + r.stderr
    r = subprocess.run([sys.executable, "-m", "analog", str(path)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 3 and "no connection to ground" in r.stderr and not r.stdout


LEAKY = """a 1e12 ohm leak beside a 1e-4 ohm source resistance
V1 a 0 dc 1
R1 a m 1e-4
C1 m x 1u
Rleak x 0 1e12
.op
.tran 1m 10m
.print tran v(x) v(m)
.end
"""


def test_a_badly_scaled_regular_circuit_is_not_called_singular():
    """G holds 1e4 S and 1e-12 S (singular values 2e4 and 1e-12: a ratio of 5e-17 without
    equilibration): the DC solution is v(m) = 1 V, v(x) = 0 (C1 open, x leaks to ground),
    and the transient from it stays there."""
    net = parse_string(LEAKY)
    res = op(net)
    assert res["v(m)"] == pytest.approx(1.0, rel=1e-12) and abs(res["v(x)"]) <= 1e-12
    assert not check(net)  # no loop, no cut-set: nothing relaxed, nothing refused
    t = tran(net)
    assert np.allclose(t["v(m)"], 1.0, rtol=1e-12) and np.abs(t["v(x)"]).max() <= 1e-9


@pytest.mark.ngspice
def test_the_badly_scaled_circuit_agrees_with_ngspice(ngspice, tmp_path):
    path = tmp_path / "leaky.cir"
    path.write_text(LEAKY.replace(".tran 1m 10m\n.print tran v(x) v(m)\n", ".print op v(m) v(x)\n"))
    out = subprocess.run([ngspice, "-b", str(path)], capture_output=True, text=True,
                         timeout=60, cwd=tmp_path).stdout
    assert "singular" not in out.lower()
    vm, vx = (float(v) for v in out.split("Index")[1].splitlines()[2].split()[1:3])
    res = op(parse_string(LEAKY))
    assert vm == pytest.approx(res["v(m)"], rel=1e-6) and abs(vx - res["v(x)"]) <= 1e-6


def test_structural_singularity_is_decided_by_matching_not_thresholds():
    """A node driven only by a VCCS has no equation that can fix it (structural rank
    n − 1, whatever the values); a VCVS of gain exactly 1 controlled by its own output
    is structurally regular but singular by value.  Both are refused with the unknown
    named; a gain of 1 ± 1e-9 is a valid (if touchy) circuit and runs."""
    from analog.ac import ac
    from analog.mna import assemble
    from analog.statespace import state_space, structurally_singular

    structural = parse_string("t\nV1 in 0 ac 1\nR1 in 0 1k\nG1 x 0 in 0 1m\nC1 x y 1n\n"
                              "R2 y 0 1k\nG2 x y in 0 1m\n.end\n")
    system = assemble(structural)
    G, C = system.dense()
    assert not structurally_singular(G, C)  # C1 ties x to y: a matching exists
    cut = parse_string("t\nV1 in 0 ac 1\nR1 in 0 1k\nG1 x 0 in 0 1m\n.end\n")
    system = assemble(cut)
    assert structurally_singular(*system.dense())
    with pytest.raises(SingularCircuitError, match=r"node 'x'"):
        state_space(system)
    for gain, singular in (("1", True), ("1.000000001", False)):
        net = parse_string(f"t\nV1 in 0 ac 1\nR1 in a 1k\nE2 b 0 b 0 {gain}\nR3 b a 1k\n"
                           ".end\n")
        if singular:
            with pytest.raises(SingularCircuitError, match=r"v\(b\)|i\(e2\)"):
                ac(net, [1.0, 10.0])
        else:
            # v(b) = 0, so a and its two equal resistors halve the source
            assert abs(ac(net, [1.0])["v(a)"][0]) == pytest.approx(0.5, rel=1e-6)
