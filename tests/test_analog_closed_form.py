"""The numerical layer against closed forms, lcapy's symbolic algebra and Monte Carlo.

Every comparison is ≤ 1e-9 relative (to the largest magnitude of the compared quantity)
unless it is statistical, where the agreement is judged against the estimated standard
error of the simulation.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from rounding import EPS, modal_rounding_bound, rational_rel_bound

from analog.ac import ac, solve_ac
from analog.mna import assemble
from analog.statespace import state_space
from analog.stochastic import ShapingFilter, stationary
from analog.transient import tran
from circuits import Probe, TranSpec, parse_file, parse_string

TOL = 1e-9
GOLDEN = Path(__file__).resolve().parent / "golden"


def rel_err(got, want) -> float:
    """max |got − want| / max |want|."""
    got, want = np.asarray(got), np.asarray(want)
    return float(np.abs(got - want).max() / np.abs(want).max())


def s_of(freqs):
    return 2j * np.pi * np.asarray(freqs)


FREQS = np.logspace(-1, 6, 141)


# --------------------------------------------------------------------------- AC closed forms
def test_rc_lowpass():
    r, c = 1e3, 100e-9
    net = parse_string(f"rc\nV1 in 0 ac 1\nR1 in out {r:g}\nC1 out 0 {c:g}\n.ac dec 10 1 1meg\n")
    h = ac(net, FREQS)["v(out)"]
    assert rel_err(h, 1 / (1 + s_of(FREQS) * r * c)) <= TOL


def test_series_rlc_current_and_voltages():
    r, l, c = 10.0, 10e-3, 1e-6
    net = parse_string(f"rlc\nV1 in 0 ac 1\nR1 in a {r:g}\nL1 a b {l:g}\nC1 b 0 {c:g}\n"
                       ".ac dec 10 1 1meg\n")
    res = ac(net, FREQS)
    s = s_of(FREQS)
    z = r + s * l + 1 / (s * c)
    assert rel_err(res["i(L1)"], 1 / z) <= TOL
    assert rel_err(res["v(b)"], 1 / (s * c) / z) <= TOL
    assert rel_err(res["v(a,b)"], s * l / z) <= TOL
    assert rel_err(res["i(V1)"], -1 / z) <= TOL  # into the + terminal: minus the delivered current


# Quarter car, mobility analogy (velocity = voltage, force = current).
KT, MU, K, C, MS = 1.3e6, 150.0, 326000.0, 14000.0, 1396.0
QUARTER_CAR = f"""quarter car
Vroad road 0 dc 0 ac 1
Lkt road u {1 / KT!r}
Cmu u 0 {MU!r}
Lk u s {1 / K!r}
Rc u s {1 / C!r}
Cms s 0 {MS!r}
.ac dec 50 0.1 100
"""


def quarter_car_ratio(s):
    """Formula 16: z0/zr = kt (c s + k) / D(s),
    D = ms mu s⁴ + c (ms+mu) s³ + (kt ms + k ms + k mu) s² + c kt s + k kt."""
    num = KT * (C * s + K)
    den = (MS * MU * s ** 4 + C * (MS + MU) * s ** 3 + (KT * MS + K * MS + K * MU) * s ** 2
           + C * KT * s + K * KT)
    return num / den


def test_quarter_car_transmissibility():
    f = np.logspace(-2, 3, 501)
    res = ac(parse_string(QUARTER_CAR), f)
    # velocity ratio = displacement ratio (both sides carry the same factor s)
    assert rel_err(res["v(s)"], quarter_car_ratio(s_of(f))) <= TOL
    # the suspension force is the spring current plus the damper current
    force = res["i(Lk)"] + C * (res["v(u)"] - res["v(s)"])
    assert rel_err(force, MS * s_of(f) * res["v(s)"]) <= TOL  # Newton on the sprung mass


@pytest.mark.parametrize("path", sorted(GOLDEN.glob("*.cir")), ids=lambda p: p.stem)
def test_state_space_transfer_equals_ac(path):
    net = parse_file(path)
    system = assemble(net)
    probes = [Probe(p.quantity, p.args) for pr in net.prints if pr.analysis == "ac"
              for p in pr.outputs]
    L = system.output_matrix(probes)
    f = np.logspace(-2, 7, 91)
    H = state_space(system).transfer(f, L) @ system.ac_vector()  # (F, p)
    x = solve_ac(system, f, system.B @ system.ac_vector())  # (G + jωC) x = B u, directly
    for k, p in enumerate(probes):
        assert rel_err(H[:, k], x @ L[k]) <= TOL, p.text


def test_state_space_derivative_output():
    """``derivative=True`` is s·H: the sprung-mass acceleration of the quarter car."""
    system = assemble(parse_string(QUARTER_CAR))
    L = system.output_matrix([Probe("v", ("s",))])
    H = state_space(system).transfer(FREQS, L, derivative=True)[:, 0, 0]
    assert rel_err(H, s_of(FREQS) * quarter_car_ratio(s_of(FREQS))) <= TOL


def test_lcapy_ladder_impedance():
    """lcapy's exact symbolic input impedance of an R-C-R-L-C-R ladder, evaluated numerically."""
    import lcapy
    import sympy

    body = "R1 1 2 100\nC1 2 0 1e-6\nR2 2 3 220\nL1 3 4 0.01\nC2 4 0 470e-9\nR3 4 0 1000\n"
    z = lcapy.Circuit(body).impedance(1, 0)
    expr = z.sympy if hasattr(z, "sympy") else z.expr
    (s,) = expr.free_symbols
    zf = sympy.lambdify(s, expr, "numpy")
    # a unit AC current into node 1: v(1) is the input impedance
    res = ac(parse_string("ladder\nI1 0 1 ac 1\n" + body + ".ac dec 10 1 1meg\n"), FREQS)
    assert rel_err(res["v(1)"], zf(s_of(FREQS))) <= TOL


# --------------------------------------------------------------------------- transient
def test_rc_ramp_step_exact():
    """PWL ramp of length tr onto 1 V into an RC.

    y = (ρ(t) − ρ(t − tr))/tr with the ramp response ρ(t) = t − τ(1 − e^(−t/τ)) for t ≥ 0.
    """
    r, c, h = 1e3, 1e-6, 10e-6
    tau = r * c
    for tr in (h, 7 * h):  # a one-step ramp (a step as sharp as the grid allows) and a slow one
        net = parse_string(f"rc\nV1 in 0 pwl(0 0 {tr!r} 1)\nR1 in out {r:g}\nC1 out 0 {c:g}\n"
                           f".tran {h!r} 8m 0 {h!r}\n")
        res = tran(net, probes=["v(out)"])
        t = res.time

        def ramp(x):
            x = np.maximum(x, 0.0)
            return x - tau * -np.expm1(-x / tau)
        want = (ramp(t) - ramp(t - tr)) / tr
        assert np.abs(res["v(out)"] - want).max() <= TOL
        late = t >= tr  # after the ramp: 1 − e^(−t/τ)·(e^(tr/τ) − 1)τ/tr
        step = 1 - np.exp(-t[late] / tau) * np.expm1(tr / tau) * tau / tr
        assert np.abs(res["v(out)"][late] - step).max() <= TOL


def test_rc_step_independent_of_grid():
    """The exact solver's samples do not depend on the internal step (knots on both grids)."""
    net = parse_string("rc\nV1 in 0 pwl(0 0 1m 1 3m 1 3.5m 0)\nR1 in out 1k\nC1 out 0 1u\n"
                       ".tran 0.5m 6m\n")
    coarse = tran(net, probes=["v(out)"])
    fine = tran(net, TranSpec(0.5e-3, 6e-3, tmax=0.5e-5), probes=["v(out)"])
    # t = k·h on both grids (h = 0.5 ms, and 5 µs = fl(0.5 ms/100)): at most three
    # roundings of the same time apart
    np.testing.assert_allclose(fine.time, coarse.time, rtol=2 * EPS, atol=0)
    assert np.abs(fine["v(out)"] - coarse["v(out)"]).max() <= TOL


# --------------------------------------------------------------------------- stochastic road
# First-order road: displacement z' = −a z + b w with w white of one-sided PSD 1, so the road
# velocity u = z' = −a z + b w and S_u(f) = b² ω²/(ω² + a²).  Class-C road at 20 m/s.
SPEED, N0, GQ = 20.0, 0.1, 256e-6
A_ROAD = 2 * np.pi * N0 * SPEED
B_ROAD = 2 * np.pi * N0 * np.sqrt(GQ * SPEED)
ROAD = ShapingFilter(np.array([[-A_ROAD]]), np.array([[B_ROAD]]), np.array([[-A_ROAD]]),
                     np.array([[B_ROAD]]), psd=1.0)


def road_psd(f):
    w = 2 * np.pi * np.asarray(f)
    return B_ROAD ** 2 * w ** 2 / (w ** 2 + A_ROAD ** 2)


@pytest.fixture(scope="module")
def quarter_car_rms():
    system = assemble(parse_string(QUARTER_CAR))
    ss = state_space(system)
    L = system.output_matrix([Probe("v", ("s",)), Probe("i", ("Lk",))])
    vel = stationary(ss, "Vroad", ROAD, L)
    acc = stationary(ss, "Vroad", ROAD, L[:1], derivative=True)
    return system, vel.variance, acc.variance[0]


def psd_integral(g, order: int = 24) -> np.ndarray:
    """∫₀^∞ g(f) df [unit²] for a vectorised ``g``: (F,) → (F, p), composite Gauss–Legendre.

    Panels: [0, 1 mHz], 96 log-spaced panels up to 100 kHz, and the tail f = F/x, x ∈ (0, 1].
    """
    x, wq = np.polynomial.legendre.leggauss(order)
    x, wq = 0.5 * (x + 1), 0.5 * wq  # on [0, 1]
    edges = np.concatenate([[0.0], np.logspace(-3, 5, 97)])
    a, b = edges[:-1, None], edges[1:, None]
    f = (a + (b - a) * x).ravel()
    w = ((b - a) * wq).ravel()
    top = edges[-1]
    f = np.concatenate([f, top / x])
    w = np.concatenate([w, wq * top / x ** 2])
    return w @ g(f)


def _transfers(system, f):
    res = ac(system, f)
    acc = s_of(f) * quarter_car_ratio(s_of(f))
    return np.column_stack([res["v(s)"], res["i(lk)"], acc])


def test_stationary_equals_psd_integral(quarter_car_rms):
    system, var, var_acc = quarter_car_rms
    assert np.all(var > 0) and var_acc > 0

    def g(f):  # our AC solve of the netlist (and the closed-form acceleration)
        return np.abs(_transfers(system, f)) ** 2 * road_psd(f)[:, None]

    def g_rounding(f):  # 2|H|·δH·S: the integrands' own rounding (modal path, closed form)
        assert ac(system, f).method == "modal"
        H = np.abs(_transfers(system, f))
        s = s_of(f)
        num = [KT * C, KT * K]
        den = [MS * MU, C * (MS + MU), KT * MS + K * MS + K * MU, C * KT, K * KT]
        dH = np.column_stack([modal_rounding_bound(system, f, Probe.from_text(p))
                              for p in ("v(s)", "i(lk)")]
                             + [rational_rel_bound(num, den, s) * H[:, 2]])
        return 2 * H * dH * road_psd(f)[:, None]
    coarse, fine = psd_integral(g, 24), psd_integral(g, 48)
    # the quadrature has converged: the two orders agree to their rounding floor, a sum of
    # N = 98·order positive terms being exact to N·eps/2 relative in any order, plus the
    # integrands' rounding (≈ 8e-13 in all, truncation far below it)
    floor = 98 * (24 + 48) * EPS / 2 + (psd_integral(g_rounding, 24)
                                         + psd_integral(g_rounding, 48)) / fine
    assert np.all(np.abs(coarse / fine - 1) <= floor)
    assert np.all(np.abs(np.array([var[0], var[1], var_acc]) / fine - 1) <= TOL)


def _quarter_car_road_system():
    """Augmented [road; car] state space built independently, from Formula 16's polynomials."""
    num = np.array([KT * C, KT * K])
    den = np.array([MS * MU, C * (MS + MU), KT * MS + K * MS + K * MU, C * KT, K * KT])
    num, den = num / den[0], den / den[0]
    n = 4
    Ac = np.zeros((n, n))  # controllable canonical form of num/den
    Ac[0, :] = -den[1:]
    Ac[1:, :-1] = np.eye(n - 1)
    Bc = np.zeros((n, 1))
    Bc[0, 0] = 1.0
    Cc = np.zeros((1, n))
    Cc[0, n - len(num):] = num
    A = np.zeros((n + 1, n + 1))
    A[0, 0] = -A_ROAD
    A[1:, 0] = -A_ROAD * Bc[:, 0]  # car input u = −a z + b w
    A[1:, 1:] = Ac
    B = np.vstack([[[B_ROAD]], B_ROAD * Bc])
    Cv = np.hstack([[[0.0]], Cc])
    Ca = np.hstack([[[0.0]], Cc @ Ac])  # acceleration: Cc Bc = 0 (relative degree 3)
    assert abs((Cc @ Bc)[0, 0]) == 0.0
    return A, B, np.vstack([Cv, Ca])


def test_stationary_equals_monte_carlo(quarter_car_rms):
    """Seeded long simulations of the exactly discretised stochastic system.

    ``ξ_{k+1} = Φ ξ_k + η_k`` with ``η_k ~ N(0, Q_d)``,
    ``Q_d = ∫₀^Δ e^{As} (1/2) B Bᵀ e^{Aᵀs} ds``
    (white noise of one-sided PSD 1 has intensity 1/2), is exact in distribution at the
    samples: the sample variances differ from the stationary ones only statistically.
    """
    _, var, var_acc = quarter_car_rms
    A, B, Cy = _quarter_car_road_system()
    n = A.shape[0]
    dt, steps, burn, runs = 4e-3, 50_000, 2_500, 24  # 24 runs of 190 s after a 10 s burn-in
    van_loan = sla.expm(np.block([[-A, 0.5 * B @ B.T], [np.zeros((n, n)), A.T]]) * dt)
    Phi = van_loan[n:, n:].T
    Qd = Phi @ van_loan[:n, n:]
    # Q_d is positive semidefinite only to rounding (fast modes make it near-singular):
    # a symmetric square root from eigh, with eigenvalues below the rounding level of the
    # largest one set to zero, is exact in distribution where Cholesky may fail.
    qd_w, qd_V = np.linalg.eigh(0.5 * (Qd + Qd.T))
    qd_w[qd_w < n * np.finfo(float).eps * qd_w.max()] = 0.0
    chol = qd_V * np.sqrt(qd_w)
    lam, V = np.linalg.eig(Phi)  # modal recursion: one first-order filter per mode
    assert np.abs(lam).max() < 1 and np.linalg.cond(V) < 1e8
    CV = Cy @ V
    from scipy.signal import lfilter
    rng = np.random.default_rng(20240611)
    estimates = np.empty((runs, 2))
    for r in range(runs):
        eta = rng.standard_normal((steps, n)) @ chol.T
        z = np.linalg.solve(V, eta.T.astype(complex))  # (n, steps), the state starts at 0
        z = np.array([lfilter([0.0, 1.0], [1.0, -mu], zi) for mu, zi in zip(lam, z)])
        y = (CV @ z).real[:, burn:]
        estimates[r] = np.mean(y ** 2, axis=1)
    mean = estimates.mean(axis=0)
    stderr = estimates.std(axis=0, ddof=1) / np.sqrt(runs)
    exact = np.array([var[0], var_acc])
    assert np.all(stderr < 0.02 * exact)  # the check is sharp enough to mean something
    assert np.all(np.abs(mean - exact) <= 4 * stderr), (mean / exact - 1, stderr / exact)


def test_ramp_response_of_a_very_fast_stage_is_exact():
    """A pole at 1e13 rad/s (1 Ω, 0.1 pF) is a finite mode of the circuit: on a ramp of slope
    a the output lags by τ, v(out) = a·(t − τ(1 − e^(−t/τ))).  The exact transient is a
    matrix exponential of a 1 × 1 system, accurate to a few eps of the range."""
    net = parse_string("fast RC\nV1 in 0 pwl(0 0 1p 1 2p 1)\nR1 in out 1\nC1 out 0 0.1p\n"
                       ".tran 0.01p 1p\n.print tran v(out)\n.end\n")
    res = tran(net)
    tau, a = 1e-13, 1e12
    t = res.time
    want = a * (t - tau * (1 - np.exp(-t / tau)))
    assert np.abs(res["v(out)"] - want).max() <= 1e-12 * np.ptp(want)
