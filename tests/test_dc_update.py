"""The rest of ``.dc``/``.tf``/``.temp``: sweeps of a resistor, TEMP or a .param by a low-rank
update of one factorisation (and its fallback), K at the circuit temperature, ``.print tf``,
the rawfile's branch order, and the design paths (batch, parametric, reduction) at TEMP —
against ngspice 39 live or exact closed forms."""
from __future__ import annotations

import numpy as np
import pytest

import analog.dc_update as dc_update
from analog import ngspice as ng
from analog.dc import dc
from analog.rawfile import read_raw
from circuits import parse_string

EPS = np.finfo(float).eps


def test_resistor_sweep_falls_back_to_a_fresh_factorisation_where_the_update_cancels(
        monkeypatch):
    """A resistor that is its node's only path, swept to 1e12 times its nominal value:
    1 + Δg·uᵀG⁻¹u = R0/R cancels against its terms (ρ ≈ R0/2R), so R ≥ 1e10 Ω are fresh
    factorisations, each exact to rounding (v = I·R); the update alone errs 9e-5 there."""
    deck = "only path\nI1 0 a 1m\nR1 a 0 1k\n.dc R1 list 1k 1e6 1e10 1e12 1e15\n.end\n"
    res = dc(parse_string(deck))
    assert res.fresh == (2, 3, 4)
    # ρ ≥ 5e-4 at 1e6: the update's rounding is below eps/ρ ≈ 4.4e-13
    np.testing.assert_allclose(res["v(a)"], 1e-3 * res.sweep, rtol=1e-12, atol=0)
    monkeypatch.setattr(dc_update, "DC_UPDATE_MIN_RHO", 0.0)
    bare = dc(parse_string(deck))
    assert bare.fresh == () and abs(bare["v(a)"][-1] / 1e12 - 1) > 1e-6


PARAM = """param sweep by the update
.param rv=1k
V1 a 0 2
R1 a b {rv}
R2 b 0 {2*rv}
R3 b 0 1k
.dc rv 1k 5k 1k
.end
"""


def test_param_sweep_is_an_update_without_reparsing(monkeypatch):
    """Two resistors follow rv (a rank-two update); v(b) = 2·(2rv‖1k)/(rv + 2rv‖1k).  The
    netlist is parsed once more (Parametric's check), not once per value."""
    import circuits
    import circuits.parametric as parametric

    net = parse_string(PARAM)
    calls = []
    for module in (circuits, parametric):  # the re-parse path, and Parametric's check
        monkeypatch.setattr(module, "parse_string",
                            lambda *a, **k: calls.append(1) or parse_string(*a, **k))
    res = dc(net, text=PARAM)
    assert len(calls) == 1 and len(res.sweep) == 5 and res.fresh == ()
    rv = res.sweep
    par = 2 * rv * 1e3 / (2 * rv + 1e3)
    np.testing.assert_allclose(res["v(b)"], 2 * par / (rv + par), rtol=1e-13)


def _ladder(nodes: int, card: str) -> str:
    lines = ["ladder", "V1 n0 0 1"]
    for k in range(1, nodes):
        tc = f" tc1={1e-3 * (k % 7)} tc2={1e-6 * (k % 3)}" if k % 50 == 1 else ""
        lines += [f"R{k} n{k - 1} n{k} 100{tc}", f"RG{k} n{k} 0 10k"]
    # an L and a C with tc1: at DC a short and an open at every temperature
    lines += ["L1 n7 n7x 1m tc1=0.05", "RL n7x 0 1k", "C1 n3 0 1u tc1=0.01"]
    return "\n".join(lines + ["I1 0 n7 1m", ".options tnom=20", card, ".end", ""])


@pytest.mark.ngspice
@pytest.mark.parametrize("card,rank", [
    (".dc R1 50 250 50 TEMP 0 100 50", 64),  # sparse (503 unknowns), R1 has tc1: 20 rows
    (".dc TEMP -20 100 30 I1 0 2m 1m", 0),    # every value a fresh factorisation
])
def test_sparse_resistor_and_temp_sweeps_match_ngspice(ngspice, monkeypatch, card, rank):
    deck = _ladder(500, card)
    monkeypatch.setattr(dc_update, "DC_UPDATE_MAX_RANK", rank)
    ref = ng.run(deck).plot("dc")
    res = dc(parse_string(deck))
    assert res.system.is_sparse and res.fresh == ()  # a ladder is well conditioned
    for p in ("v(n1)", "v(n7)", "v(n7x)", "v(n52)", "v(n499)", "i(v1)", "i(l1)"):
        # a ladder of 500 stages: κ(G) ≈ 1e4, the values agree to rounding of that
        np.testing.assert_allclose(res[p], ref[p], rtol=1e-11, atol=1e-300)


@pytest.mark.ngspice
def test_mutual_inductance_follows_the_inductors_temperature(ngspice):
    """M = k·√(L1(T)·L2(T)) with each inductor's tc1, tc2 and dtemp (ngspice 39)."""
    deck = ("k at temp\nI1 0 1 dc 0 ac 1\nL1 1 0 1m tc1=0.01\nL2 2 0 2m tc1=0.02 tc2=1e-4 "
            "dtemp=50\nR1 1 0 10\nR2 2 0 5\nK1 L1 L2 0.5\n.temp 127\n.options tnom=17\n"
            ".ac lin 3 100 10k\n.end\n")
    ref = ng.run(deck).ac
    from analog.ac import ac
    res = ac(parse_string(deck))
    for p in ("v(1)", "v(2)", "i(l2)"):
        np.testing.assert_allclose(res[p], ref[p], rtol=1e-10)
    cold = ac(parse_string(deck.replace(".temp 127", ".temp 17")))
    assert not np.allclose(cold["v(2)"], res["v(2)"], rtol=1e-3)


@pytest.mark.ngspice
def test_print_tf_ignores_what_is_not_a_tf_result_as_ngspice(ngspice, tmp_path):
    """ngspice -b prints the three results whatever .print tf says and warns "can't parse"
    about v(b); so do we (a located warning), the results' own names and all pass."""
    import subprocess

    deck = ("print tf\nV1 a 0 dc 1\nR1 a b 1k\nR2 b 0 2k\n.tf v(b) V1\n"
            ".print tf v(b) transfer_function v1#input_impedance output_impedance_at_v(b) all\n"
            ".end\n")
    (tmp_path / "p.cir").write_text(deck)
    out = subprocess.run([ngspice, "-b", str(tmp_path / "p.cir")], capture_output=True,
                         text=True, timeout=60)
    assert "can't parse 'b': ignored" in out.stdout + out.stderr
    assert "transfer_function = 6.666667e-01" in out.stdout
    run = ng.run(deck)
    n = parse_string(deck)
    warned = [w for w in n.warnings if ".print tf" in w.message]
    assert [(w.loc.line, w.loc.col) for w in warned] == [(6, 11)]
    assert warned[0].message.startswith(".print tf v(b): not a result of .tf")
    from analog.tf import tf
    ours, theirs = tf(n).values(), run.plot("tf")
    np.testing.assert_allclose(ours, [theirs[k][0] for k in theirs.vectors], rtol=1e-12)


ORDER = """rawfile branch order
V1 a 0 dc 1 ac 1
R1 a b 1k
Vb b c 0
L1 c d 1m
R2 d 0 2k
F1 d 0 Va 2
E1 e 0 d 0 2
R3 e f 1k
X1 f g sub
H1 h 0 Vb 10
R4 h 0 1k
L2 g 0 1m
Va a z 0
R9 z 0 5k
E2 k 0 a 0 1
R5 k 0 1
H2 m 0 V1 1
R6 m 0 1
.subckt sub in out
Vs in mid 0.5
Ls mid out 1u
.ends
.op
.dc V1 0 1 0.5
.ac lin 2 1 10
.tran 1u 2u
.end
"""


@pytest.mark.ngspice
def test_rawfile_lists_branches_in_ngspice_order(ngspice, tmp_path):
    """F's control, then each H and its control, the L, the E, the V sources, each kind in
    reverse netlist order (ngspice's setup order): the same in all four plots."""
    from analog.cli import main

    path = tmp_path / "order.cir"
    path.write_text(ORDER)
    assert main([str(path), "--out", str(tmp_path / "o"), "--format", "raw"]) == 0
    ours = {p.name: p for p in read_raw(tmp_path / "o" / "order.raw")}
    theirs = ng.run(ORDER).plots
    assert len(theirs) == 4
    for ref in theirs:
        assert list(ours[ref.name].vectors) == list(ref.vectors), ref.name
    assert [v for v in ref.vectors if v.startswith("i(")][:5] == [
        "i(va)", "i(h2)", "i(v1)", "i(h1)", "i(vb)"]
    dcp = ours["DC transfer characteristic"]
    ref = next(p for p in theirs if p.name == dcp.name)
    for name in ref.vectors:
        np.testing.assert_allclose(dcp[name], ref[name], rtol=1e-12, atol=1e-15)


HOT = """temperature in every path
.param rv=1k cv=1u
Vb base 0 dc 0 ac 1
R1 base m {rv} tc1=3e-3 tc2=1e-5
Cm m 0 {cv} tc1=-2e-3 dtemp=5
L1 m 0 10m tc1=4e-3
L2 n 0 20m tc1=1e-3
R2 n 0 {2*rv} tc1=2e-3
K1 L1 L2 0.3
.temp 85
.end
"""


def test_batch_parametric_and_reduction_honour_the_circuit_temperature():
    """With .temp 85 and tc1/tc2 on R, L, C (and K on the tc'd inductors), the batch of
    Parametric designs equals the one-design assembly of each re-parsed design, and the
    reduction's stationary variance equals the one-design state space's."""
    from analog.batch import BatchAssembler
    from analog.lyapunov import variances
    from analog.mna import assemble
    from analog.reduction import reduce_driven
    from analog.statespace import state_space
    from analog.stochastic import ShapingFilter, stationary
    from circuits.parametric import Parametric

    net = parse_string(HOT)
    par = Parametric(net, ["rv", "cv"], text=HOT)
    designs = {"rv": np.array([1e3, 2.5e3]), "cv": np.array([1e-6, 4e-6])}
    batch = BatchAssembler(net, par.varying)(par.elements(designs))
    hot = assemble(net)
    assert hot.temp == 85.0
    for k in range(2):
        ref = assemble(par.netlist_at({v: designs[v][k] for v in designs}), sparse=False)
        np.testing.assert_allclose(batch.G[k], ref.G, rtol=4 * EPS, atol=0)
        np.testing.assert_allclose(batch.C[k], ref.C, rtol=4 * EPS, atol=0)
    # the cold circuit is another one: the test would see a path at 27 °C
    cold = assemble(parse_string(HOT.replace(".temp 85", "")), sparse=False)
    assert not np.allclose(cold.G, batch.G[0]) and not np.allclose(cold.C, batch.C[0])
    w = 2 * np.pi * 30.0
    filt = ShapingFilter(np.array([[0.0, 1.0], [-w * w, -0.8 * w]]), np.array([[0.0], [w * w]]),
                         np.array([[1.0, 0.0]]), np.zeros((1, 1)), 0.7)
    L = batch.output_matrix(["v(m)"])
    var = variances(reduce_driven(batch, "Vb", filt), L, ["value"])[0, 0]
    one = stationary(state_space(hot), "Vb", filt, L).variance[0]
    # both exact (Lyapunov on well-conditioned 6-state systems): rounding only
    assert var == pytest.approx(one, rel=1e-9)


def test_sweep_and_tf_of_a_capacitor_island_take_the_relaxed_state():
    """c–d is reached only through capacitors: G is singular, every TEMP value is a fresh
    relaxed solve (zero island charge: C1·v(b,c) = C2·v(d), v(c) = v(d)), and .tf too —
    both used to stop with "unknown analysis 'dc'" from the topology check."""
    from analog.tf import tf

    deck = ("island\nV1 a 0 1\nR1 a b 1k tc1=0.01\nR3 b 0 1k\nC1 b c 1u\nR2 c d 1k tc1=0.02\n"
            "C2 d 0 1u\n.dc TEMP 0 100 50\n.end\n")
    res = dc(parse_string(deck))
    r1 = 1e3 * (1 + 0.01 * (res.sweep - 27))
    vb = 1e3 / (r1 + 1e3)
    np.testing.assert_allclose(res["v(b)"], vb, rtol=1e-13)
    np.testing.assert_allclose(res["v(c)"], vb / 2, rtol=1e-12)  # equal capacitors
    out = tf(parse_string(deck.replace(".dc TEMP 0 100 50", ".tf v(b) V1")))
    assert out.transfer == pytest.approx(0.5, rel=1e-13)
