"""The fast paths of the solver against its direct paths (second-method oracles)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from rounding import EPS, modal_rounding_bound

from analog.ac import ac
from analog.blocks import split
from analog.mna import assemble
from analog.statespace import state_space
from analog.stochastic import variance_batch
from analog.transient import tran
from circuits import TranSpec, parse_file, parse_string

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = sorted((ROOT / "tests" / "golden").glob("*.cir"))
STUDY = sorted((ROOT / "netlists").glob("*.net"))


@pytest.mark.parametrize("path", GOLDEN + STUDY, ids=lambda p: p.name)
def test_modal_ac_equals_direct_solve(path):
    system = assemble(parse_file(path))
    freqs = np.logspace(-1, 5, 97)
    direct = ac(system, freqs, method="direct").x
    fast = ac(system, freqs).x
    scale = np.max(np.abs(direct), axis=0)
    scale[scale == 0] = 1.0
    # 1e-9 of each vector's peak, or the modal sum's own rounding where feed-through and
    # mode terms cancel (a very fast pole: i(V) of an RC stage at ω ≪ 1/τ is D + r/(s − λ)
    # with |D| ≈ |r/λ| ≫ the result)
    err = np.abs(fast - direct)
    assert np.all(err <= np.maximum(1e-9 * scale, _all_unknowns_bound(system, freqs)))


def _all_unknowns_bound(system, freqs):
    """Modal rounding bound (with the eigenbasis conditioning) of every unknown:
    n·eps·cond(V)·(Σ_i |p_i v_i||b̃_i u|/|s − λ_i| + Σ_k |M_k u||s|^k), per frequency."""
    try:
        ss = state_space(system)
    except ArithmeticError:
        return np.zeros((len(freqs), system.size))
    lam, V, Bv, cond = ss.modal
    u = system.ac_vector()
    s = 2j * np.pi * np.asarray(freqs)
    terms = np.abs(Bv @ u)[None, :] / np.abs(s[:, None] - lam[None, :]) if ss.order else \
        np.zeros((len(s), 0))
    total = terms @ np.abs(ss.P @ V).T if ss.order else np.zeros((len(s), system.size))
    for k, Mk in enumerate(ss.M):
        total = total + np.abs(Mk @ u)[None, :] * np.abs(s)[:, None] ** k
    return 8 * system.size * np.finfo(float).eps * max(cond, 1.0) * total


def test_probe_only_ac_equals_full():
    from circuits import Probe
    system = assemble(parse_file(ROOT / "netlists" / "vehicle_seat_isd.net"))
    assert len(split(system)) == 1 and system.B.shape[1] == 1
    freqs = np.linspace(0.1, 100, 301)
    full = ac(system, freqs)
    part = ac(system, freqs, probes=["v(seat)", "vdb(xh.head)", "v(seat,body)"])
    assert part.x is None and part.method == full.method == "modal"
    tol_seat = modal_rounding_bound(system, freqs, Probe("v", ("seat",)))
    assert np.all(np.abs(part["v(seat)"] - full["v(seat)"]) <= tol_seat)
    # dB: d(20 log10|v|) = (20/ln 10) d|v|/|v|
    tol_head = modal_rounding_bound(system, freqs, Probe("v", ("xh.head",)))
    head = np.abs(full["v(xh.head)"])
    assert np.all(np.abs(part["vdb(xh.head)"] - full["vdb(xh.head)"])
                  <= 20 / np.log(10) * tol_head / head)
    tol_diff = tol_seat + modal_rounding_bound(system, freqs, Probe("v", ("body",)))
    assert np.all(np.abs(part["v(seat,body)"] - (full["v(seat)"] - full["v(body)"])) <= tol_diff)
    # the bound is tight enough to mean something: far below the outputs
    assert np.all(tol_seat < 1e-10 * np.abs(full["v(seat)"]))
    with pytest.raises(KeyError, match="not computed"):
        part["v(body)"]


def _seats(n: int, k1s) -> str:
    lib = ROOT / "netlists" / "lib"
    lines = [f"{n} seats", f".include {lib / 'paper_params.lib'}", f".include {lib / 'human.lib'}"]
    for i, k1 in zip(range(n), k1s):
        lines += [f"V{i} b{i} 0 ac 1 sin(0 0.1 2)", f"Lk{i} b{i} s{i} {1 / k1}",
                  f"Rc{i} b{i} s{i} {{1/c1}}", f"Xh{i} s{i} seat_human"]
    return "\n".join(lines + [".tran 2m 2", ".end"])


def test_independent_blocks_solve_like_separate_circuits():
    k1s = [15e3, 15e3, 9e3]  # two identical blocks share one reduction, one differs
    many = assemble(parse_string(_seats(3, k1s)))
    blocks = split(many)
    assert len(blocks) == 3
    assert blocks[0].key == blocks[1].key != blocks[2].key
    freqs = np.linspace(0.5, 20, 40)
    res = ac(many, freqs, probes=[f"v(xh{i}.head)" for i in range(3)])
    wave = tran(many, TranSpec(2e-3, 2.0), probes=[f"v(xh{i}.head)" for i in range(3)])
    for i, k1 in enumerate(k1s):
        one = assemble(parse_string(_seats(1, [k1])))
        np.testing.assert_allclose(res[f"v(xh{i}.head)"], ac(one, freqs, method="direct")["v(xh0.head)"],
                                   rtol=1e-10)
        ref = tran(one, TranSpec(2e-3, 2.0), probes=["v(xh0.head)"], method="trap")
        exact_one = tran(one, TranSpec(2e-3, 2.0), probes=["v(xh0.head)"])
        # the block's matrices are bitwise the one-seat circuit's and both runs start from
        # x = 0 (sin(0 ...) source): the two transients are the same operations, so they
        # agree to the last bit; the 1e-12 (≈ 1e-11 of the 0.16 m/s head response) is
        # only a margin for a BLAS that orders a reduction by memory alignment
        G1, C1 = blocks[i].system.dense()
        G0, C0 = one.dense()
        assert np.array_equal(G1, G0) and np.array_equal(C1, C0)
        np.testing.assert_allclose(wave[f"v(xh{i}.head)"], exact_one["v(xh0.head)"], atol=1e-12)
        # and the exact solver agrees with a fine trapezoidal run of the same circuit
        span = np.ptp(exact_one["v(xh0.head)"])
        assert np.max(np.abs(ref["v(xh0.head)"] - exact_one["v(xh0.head)"])) < 2e-3 * span


def test_variance_batch_equals_bartels_stewart():
    rng = np.random.default_rng(3)
    A, B, C = [], [], []
    for _ in range(12):
        M = rng.standard_normal((6, 6))
        A.append(M - (np.max(np.linalg.eigvals(M).real) + 0.5) * np.eye(6))
        B.append(rng.standard_normal((6, 1)))
        C.append(rng.standard_normal((2, 6)))
    A, B, C = map(np.stack, (A, B, C))
    v = variance_batch(A, B, C, psd=3.0)
    for k in range(len(A)):
        P = sla.solve_continuous_lyapunov(A[k], -1.5 * B[k] @ B[k].T)
        np.testing.assert_allclose(v[k], np.diag(C[k] @ P @ C[k].T), rtol=1e-9)


def test_state_space_reduction_keeps_inerter_feedthrough():
    """A base-velocity source across an inerter: the source current follows du/dt."""
    net = parse_string("inerter\nV1 base 0 ac 1\nCb base seat 80\nCm seat 0 20\nLk base seat 1m\n")
    system = assemble(net)
    ss = state_space(system)
    assert len(ss.M) >= 2 and np.any(ss.M[1])
    f = np.logspace(-1, 3, 50)
    L = np.eye(system.size)
    H = ss.transfer(f, L)[:, :, 0]
    direct = ac(system, f, method="direct").x
    # i(Lk) cannot follow du/dt, yet the reduction leaves its entry of M1 at rounding
    # level, ≤ n·eps·max|M1| (≈ 1e-15 A·s/V), which s multiplies: that is the absolute
    # floor (7e-10 A at 1 kHz against |i(Lk)| = 0.03 A there), not a fixed atol
    floor = 8 * system.size * EPS * np.abs(ss.M[1]).max() * 2 * np.pi * f[:, None]
    assert np.all(np.abs(H - direct) <= 1e-9 * np.abs(direct) + floor)


def test_variance_batch_marks_unstable_systems_and_handles_defective_ones():
    A = np.stack([np.array([[-1.0, 1.0], [0.0, -1.0]]),   # defective (Jordan block)
                  np.array([[0.5, 0.0], [0.0, -1.0]]),    # unstable
                  np.array([[-2.0, 0.0], [0.0, -3.0]])])
    B = np.ones((3, 2, 1))
    C = np.array([[[1.0, 0.0]]] * 3)
    v = variance_batch(A, B, C)
    P0 = sla.solve_continuous_lyapunov(A[0], -0.5 * B[0] @ B[0].T)
    # the defective system falls back to this very Bartels–Stewart call (same inputs,
    # same operations) and C = [1, 0] picks P[0, 0] exactly: equal to the last bit
    assert v[0, 0] == pytest.approx(P0[0, 0], rel=1e-12)
    assert np.isnan(v[1, 0])
    # diagonal A: its eigen-decomposition is exact (V = I), so the modal formula is
    # −0.5·1·1/(−2 − 2) = 0.125 with no rounding at all
    assert v[2, 0] == pytest.approx(0.5 / 4, rel=1e-12)


def test_auto_ac_falls_back_to_direct_when_the_reduced_model_loses_accuracy():
    """The force–voltage dual of the vehicle chain has outputs 1e-8 below their peak at
    100 Hz, where the reduced model is off by ~1e-4 pointwise: auto must notice."""
    from circuits.analogy import read_mechanical

    net = parse_file(ROOT / "netlists" / "vehicle_seat_isd.net")
    dual = read_mechanical(net).network.to_force_voltage().netlist()
    freqs = np.logspace(-1, 2, 301)
    direct = ac(dual, freqs, method="direct").x
    modal = ac(dual, freqs, method="modal").x
    auto = ac(dual, freqs)
    scale = np.max(np.abs(direct), axis=0)
    live = np.abs(direct) > 1e-12 * scale
    pointwise = lambda x: np.max(np.abs(x - direct)[live] / np.abs(direct)[live])  # noqa: E731
    assert pointwise(modal) > 1e-6  # the weakness the check guards against
    assert auto.method == "direct" and pointwise(auto.x) < 1e-9
    # where the modal path is good enough it is kept
    assert ac(net, freqs).method == "modal"
