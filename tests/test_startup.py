"""A small linear deck runs as a fast process: no scipy (nor networkx, sympy, matplotlib,
dask) on its path, and the same numbers as the scipy paths it replaces.

Dense systems up to :data:`analog.defaults.NUMPY_ONLY_LIMIT` unknowns are solved with
numpy alone (:func:`analog.mna.numpy_only` decides).  The tests run the bundled decks
in a fresh process and inspect ``sys.modules``; they compare every analysis with the
same deck forced onto the scipy dense path (the limit patched to 0) and onto the sparse
path (``SPARSE_THRESHOLD`` patched to 0), at bounds derived from the conditioning; and
they check the numpy replacements (the SVD reduction of an index-1 pencil, the dense
connected blocks, the structural rank) against scipy's routines on random and stiff
matrices.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import analog.mna as mna
from analog.ac import ac
from analog.blocks import _components
from analog.dc import dc
from analog.noise import noise
from analog.op import op
from analog.statespace import _equilibrate, _index1, _matching_size, state_space
from analog.transient import tran
from circuits import parse_file, parse_string

ROOT = Path(__file__).resolve().parents[1]
NETLISTS = ROOT / "netlists"
EPS = np.finfo(float).eps
HEAVY = ("scipy", "networkx", "sympy", "matplotlib", "dask")

#: .op, .dc and .noise on a small RC (the bundled decks hold .ac and .tran).
DC_NOISE = """rc: op, dc and noise
V1 in 0 dc 1 ac 1
R1 in out 1k
R2 out 0 2k
C1 out 0 159.15n
.op
.dc V1 0 5 0.1
.noise v(out) V1 dec 20 10 100k
.print dc v(out)
.end
"""
METHODS = ("exact", "adaptive", "trap", "gear2", "trbdf2", "ngspice")

PROBE = """
import sys
from analog.cli import main
heavy = {heavy!r}
for args in {runs!r}:
    code = main(args)
    loaded = sorted({{m.split(".")[0] for m in sys.modules}} & set(heavy))
    print(code, " ".join(args[:1] + args[3:]), loaded)
"""


def test_small_decks_import_no_heavy_package(tmp_path):
    """Every analysis of the small decks, CSV and rawfile, every transient method, in one
    fresh process: after each run none of scipy, networkx, sympy, matplotlib, dask."""
    deck = tmp_path / "rc_dc_noise.net"
    deck.write_text(DC_NOISE)
    out = str(tmp_path / "out")
    runs = []
    for path in (NETLISTS / "rc_lowpass.net", NETLISTS / "rlc_bandpass.net",
                 NETLISTS / "two_mass.net", deck):
        for fmt in ("csv", "raw"):
            runs.append([str(path), "--out", out, "--force", "--format", fmt])
    runs += [[str(NETLISTS / "rc_lowpass.net"), "--out", out, "--force", "--method", m]
             for m in METHODS]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-c", PROBE.format(heavy=HEAVY, runs=runs)],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == len(runs)
    for line in lines:
        assert line.startswith("0 ") and line.endswith(" []"), line
    assert {p.name for p in (tmp_path / "out").iterdir()} >= {
        "rc_lowpass.ac.csv", "rc_lowpass.tran.csv", "rc_lowpass.raw", "two_mass.ac.csv",
        "rc_dc_noise.op.csv", "rc_dc_noise.dc.csv", "rc_dc_noise.noise.csv"}


# --------------------------------------------------------------------------- the same numbers
def _eq_cond(M: np.ndarray) -> float:
    """2-norm condition number of ``M`` after the row and column equilibration the
    reduction applies (units removed: what rounding in a solve is amplified by)."""
    r, c = _equilibrate(M, np.zeros_like(M))
    return float(np.linalg.cond(r[:, None] * M * c[None, :]))


def _analyses(net) -> dict[str, tuple[np.ndarray, float]]:
    """Every analysis of ``net`` as ``name -> (values, κ·steps)``: the condition number
    that amplifies the rounding in which two paths differ, times the steps it
    accumulates over (time-stepping methods)."""
    out: dict[str, tuple[np.ndarray, float]] = {}
    kinds = {type(a).__name__ for a in net.analyses}
    system = mna.assemble(net)
    G, C = system.dense()
    if "OpSpec" in kinds or "DcSpec" in kinds:
        k = _eq_cond(G)
        if "OpSpec" in kinds:
            out["op"] = (op(net).x, k)
        if "DcSpec" in kinds:
            out["dc"] = (dc(net).x, k)
    if "AcSpec" in kinds:
        res = ac(net)
        out["ac"] = (res.x, state_space(system).modal[3])
    if "NoiseSpec" in kinds:
        res = noise(net)
        w = 2 * np.pi * res.freqs
        out["noise"] = (np.stack([res.onoise, res.inoise]),
                        max(_eq_cond(G + 1j * wk * C) for wk in w))
    if "TranSpec" in kinds:
        for m in METHODS:
            res = tran(net, method=m)
            h = float(np.median(np.diff(res.time)))  # ngspice's own steps vary
            steps = len(res.time)
            k = state_space(system).modal[3] if m == "exact" else \
                max(_eq_cond(C / h + G), _eq_cond(C / h + G / 2)) * steps
            out[f"tran {m}"] = (np.stack(list(res.values.values())), k)
    return out


@pytest.mark.parametrize("deck", ["rc_lowpass", "rlc_bandpass", "two_mass", "rc_dc_noise"])
@pytest.mark.parametrize("forced", ["scipy dense", "sparse"])
def test_small_deck_numbers_equal_the_scipy_paths(deck, forced, monkeypatch):
    """Each analysis on the numpy path equals the same deck on the scipy dense path
    (NUMPY_ONLY_LIMIT = 0: QZ, getrf, csgraph) or the sparse one (SPARSE_THRESHOLD = 0),
    to 64·n·eps·κ of each output's peak, κ as :func:`_analyses` says."""
    net = parse_string(DC_NOISE) if deck == "rc_dc_noise" else parse_file(NETLISTS / f"{deck}.net")
    fast = _analyses(net)
    assert mna.assemble(net).numpy_only
    monkeypatch.setattr(mna, "NUMPY_ONLY_LIMIT" if forced == "scipy dense" else
                        "SPARSE_THRESHOLD", 0)
    assert not mna.assemble(net).numpy_only
    slow = _analyses(net)
    assert fast.keys() == slow.keys() and fast
    n = mna.assemble(net).size
    for name, (a, k) in fast.items():
        b, k_slow = slow[name]
        assert a.shape == b.shape, name
        peak = np.abs(b).max(axis=-1, keepdims=True)
        tol = 64 * n * EPS * max(k, k_slow)
        assert np.all(np.abs(a - b) <= tol * peak), (name, np.max(np.abs(a - b) / peak), tol)


# --------------------------------------------------------------------------- numpy replacements
def _pencil(rng, n: int, k: int, spread: float) -> tuple[np.ndarray, np.ndarray]:
    """A random index-1 pencil ``(A, E)``: E of rank k with singular values log-spaced
    over ``spread`` decades, A with its algebraic block regular."""
    Q1, _ = np.linalg.qr(rng.normal(size=(n, n)))
    Q2, _ = np.linalg.qr(rng.normal(size=(n, n)))
    sig = np.zeros(n)
    sig[:k] = np.logspace(0, -spread, k)
    E = Q1 @ np.diag(sig) @ Q2.T
    A = rng.normal(size=(n, n)) - 2.0 * np.eye(n)
    return A, E


def _system(A: np.ndarray, E: np.ndarray, B: np.ndarray) -> mna.MnaSystem:
    """The descriptor system ``E x' = A x + B u`` as an MnaSystem (G = −A, C = E)."""
    n, m = B.shape
    return mna.MnaSystem(-A, E, B, tuple(f"n{i}" for i in range(n)), (),
                         tuple(f"v{j}" for j in range(m)), (),
                         parse_string("pencil\nR1 a 0 1\n.end\n"))


def _grading(A: np.ndarray, E: np.ndarray, k: int) -> tuple[float, float]:
    """σ_max/σ_k of E and cond(A22) on E's null directions: the error factors of the SVD
    reduction (:func:`analog.statespace._index1`)."""
    U, sig, Vt = np.linalg.svd(E)
    kappa22 = np.linalg.cond((U.T @ A @ Vt.T)[k:, k:]) if k < len(sig) else 1.0
    return (sig[0] / sig[k - 1] if k else 1.0), kappa22


@pytest.mark.parametrize("n,k,spread", [(3, 1, 0), (6, 4, 2), (12, 7, 3.5), (24, 20, 3.5),
                                        (40, 40, 3), (8, 0, 0), (50, 30, 2)])
def test_index1_reduction_equals_qz_and_direct_solves(n, k, spread, monkeypatch):
    """state_space by the SVD of C (the numpy path) and by QZ (NUMPY_ONLY_LIMIT = 0, the
    scipy path) give the transfer of the direct solve ``(sE − A)⁻¹ B`` on random and
    graded (C's singular values over 3.5 decades) index-1 pencils in mixed units, at
    frequencies across the modes, to 64·n·eps·κ of the largest entry: κ =
    cond(sE − A)·cond(V)·cond(A22)·σ_max/σ_k (the solve, the modal sum, the Schur
    complement and the grading of C, on the equilibrated pencil the reduction sees)."""
    rng = np.random.default_rng(100 * n + k)
    A, E = _pencil(rng, n, k, spread)
    c = 2.0 ** rng.integers(-3, 4, size=n)  # unknowns in mixed units
    A, E = A * c[None, :], E * c[None, :]
    B = rng.normal(size=(n, 2))
    system = _system(A, E, B)
    seen = []

    def spy(*args):
        got = _index1(*args)
        seen.append((*_grading(args[0], args[1], k), got is not None))
        return got
    monkeypatch.setattr("analog.statespace._index1", spy)
    fast = state_space(system)
    grading, kappa22, used = seen[0]
    assert used and fast.order == k and fast.M[0].shape == (n, 2)
    monkeypatch.setattr(mna, "NUMPY_ONLY_LIMIT", 0)
    slow = state_space(system)
    assert len(seen) == 1 and slow.order == k
    freqs = np.array([0.01, 0.1, 1.0, 5.0])
    for ss in (fast, slow):
        H = ss.transfer(freqs, np.eye(n))
        for f, Hf in zip(freqs, H):
            s = 2j * np.pi * f
            x = np.linalg.solve(s * E - A, B)
            kappa = np.linalg.cond(s * E - A) * ss.modal[3] * kappa22 * grading
            assert np.abs(Hf - x).max() <= 64 * n * EPS * kappa * np.abs(x).max()
    # w = W x recovers the states of a consistent vector x = P w + M0 u
    w, u = rng.normal(size=k), rng.normal(size=2)
    assert np.allclose(fast.W @ (fast.P @ w + fast.M[0] @ u), w, rtol=0,
                       atol=64 * n * EPS * kappa22 * grading * max(1.0, np.abs(w).max(initial=0.0)))


def test_the_svd_reduction_leaves_other_pencils_to_qz():
    """Index 2 (A22 singular), a C graded beyond INDEX1_GAP and a voltage source across
    a capacitor (index 2: i(V1) follows dv/dt) go to QZ, which still reduces them."""
    rng = np.random.default_rng(7)
    A, E = _pencil(rng, 6, 4, 0)
    U, _, Vt = np.linalg.svd(E)
    At = U.T @ A @ Vt.T
    At[4:, 4:] = 0.0                       # the algebraic block singular: index ≥ 2
    assert _index1(U @ At @ Vt, E, np.ones((6, 1)), np.ones(6), 1.0) is None
    A2, E2 = _pencil(rng, 6, 4, 5)         # smallest kept singular value 1e-5
    assert _index1(A2, E2, np.ones((6, 1)), np.ones(6), 1.0) is None
    net = parse_string("v across c\nV1 a 0 dc 0 ac 1\nC1 a 0 1u\nR1 a b 1k\nC2 b 0 1n\n"
                       ".ac dec 5 1 1k\n.end\n")
    ss = state_space(mna.assemble(net))
    assert len(ss.M) == 2 and np.any(ss.M[1])   # the QZ path's feed-through of du/dt


@pytest.mark.parametrize("seed", range(6))
def test_dense_blocks_and_structural_rank_equal_scipys(seed):
    """The Python components and matching equal scipy's connected_components (labels
    too) and structural_rank on random patterns with several blocks and empty rows."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components, structural_rank

    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 60))
    pattern = rng.uniform(size=(n, n)) < 3.0 / n
    pattern[rng.integers(0, n, size=3)] = False          # a few empty rows
    perm = rng.permutation(n)
    pattern = pattern[np.ix_(perm, perm)]
    count, labels = connected_components(sp.csr_matrix(pattern), directed=False)
    got_count, got_labels = _components(pattern)
    assert got_count == count and np.array_equal(got_labels, labels)
    assert _matching_size(pattern) == structural_rank(sp.csr_matrix(pattern, dtype=float))
