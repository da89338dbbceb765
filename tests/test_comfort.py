"""Comfort metrics: closed forms, quadrature of |W H|²S, and a long seeded time simulation."""
import dataclasses

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.signal as sig
from rounding import EPS, lu_solve_bound

from analog.mna import assemble
from analog.statespace import state_space
from analog.stochastic import ShapingFilter, augment
from circuits import Probe, parse_string
from isd.ride import comfort as cf
from isd.ride.weighting import weighting

# A seated mass on a spring–damper, base-excited by a velocity that is white noise through a
# two-pole Butterworth low-pass.  States ξ = [v_b, a_b, x_r, v_s] (x_r = z_seat − z_base).
M, K, C_D = 80.0, 15000.0, 800.0        # kg, N/m, N·s/m  (f_n ≈ 2.2 Hz, ζ ≈ 0.37)
WF = 2 * np.pi * 5.0                   # shaping corner [rad/s]
S0 = 0.02                              # one-sided PSD of w
SEAT_ACC, BASE_ACC, V_REL, X_REL, V_SEAT = 0, 1, 2, 3, 4


def sdof(m=M, k=K, c=C_D):
    A = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-WF ** 2, -np.sqrt(2) * WF, 0.0, 0.0],
                  [-1.0, 0.0, 0.0, 1.0],
                  [c / m, 0.0, -k / m, -c / m]])
    B = np.array([[0.0], [WF ** 2], [0.0], [0.0]])
    C = np.array([[c / m, 0.0, -k / m, -c / m],   # seat acceleration
                  [0.0, 1.0, 0.0, 0.0],           # base acceleration
                  [-1.0, 0.0, 0.0, 1.0],          # relative velocity
                  [0.0, 0.0, 1.0, 0.0],           # relative displacement (a state)
                  [0.0, 0.0, 0.0, 1.0]])          # absolute seat velocity
    return A, B, C


def closed_forms(f, m=M, k=K, c=C_D):
    """Transfer functions from w, written from the equations of motion."""
    s = 2j * np.pi * f
    F = WF ** 2 / (s ** 2 + np.sqrt(2) * WF * s + WF ** 2)   # w → v_b
    den = m * s ** 2 + c * s + k
    return {SEAT_ACC: s * F * (c * s + k) / den, BASE_ACC: s * F,
            V_REL: -m * s ** 2 * F / den, X_REL: -m * s * F / den}


F_GRID = np.logspace(-5, 9, 280001)  # the base acceleration PSD falls only as 1/f²


def quad_variance(H):
    """∫₀^∞ |H(j2πf)|² S0 df, trapezoid in ln f."""
    return np.trapezoid(np.abs(H) ** 2 * S0 * F_GRID, np.log(F_GRID))


# --------------------------------------------------------------------- time-domain basics
def test_rms_vdv_of_sinusoid_closed_form():
    amp, per, n_per, n = 1.7, 0.25, 12, 40            # m/s², s, periods, samples per period
    dt = per / n
    t = dt * np.arange(n_per * n)
    a = amp * np.sin(2 * np.pi * t / per)
    T = n_per * per
    # mean of sin⁴ over whole periods is 3/8 (exact for > 4 samples per period); the
    # samples' arguments (≤ 24π) carry ~2e-14 absolute rounding, so the sums of 480 terms
    # are exact to ~1e-13 relative: 1e-12 bounds that (no BLAS, no cancellation)
    assert cf.vdv(a, dt) == pytest.approx(amp * (3 * T / 8) ** 0.25, rel=1e-12)
    assert cf.rms(a) == pytest.approx(amp / np.sqrt(2), rel=1e-12)
    # doubling the duration multiplies VDV by 2^¼, not √2
    assert cf.vdv(np.tile(a, 2), dt) / cf.vdv(a, dt) == pytest.approx(2 ** 0.25, rel=1e-12)


def test_vdv_gaussian_expectation():
    rng = np.random.default_rng(7)
    sigma, dt, n = 0.7, 1e-3, 1_000_000
    a = sigma * rng.standard_normal(n)
    dose = cf.vdv(a, dt) ** 4
    expected = cf.vdv_gaussian(sigma, n * dt) ** 4
    # independent oracle for E[a⁴]·T: Gauss–Hermite quadrature (weight e^{-x²/2}) with 3 nodes
    # integrates the degree-4 moment exactly; the sums of 3 positive terms and the fourth
    # root and power of vdv_gaussian are ≤ 16 roundings apart
    x, w = np.polynomial.hermite_e.hermegauss(3)
    moment4 = np.sum(w * (sigma * x) ** 4) / np.sum(w)
    assert expected == pytest.approx(moment4 * n * dt, rel=16 * EPS)
    # Var(a⁴) = (105 − 9)σ⁸ for iid Gaussian samples: relative s.d. of the mean √(96/9/n)
    assert abs(dose / expected - 1) < 4 * np.sqrt(96 / 9 / n)


@pytest.mark.parametrize("name", ["wk", "wd"])
def test_weighted_is_exact_first_order_hold(name):
    # a piecewise-linear input is exactly what a first-order hold assumes: compare with
    # scipy's lsim on the polynomial transfer function (its own realisation and FOH)
    rng = np.random.default_rng(3)
    dt, n = 2e-3, 4000
    a = rng.standard_normal(n)
    w = weighting(name)
    t = dt * np.arange(n)
    _, ref, _ = sig.lsim((w.numerator, w.denominator), a, t, interp=True)
    got = cf.weighted(a, dt, name)
    assert np.max(np.abs(got - ref)) < 1e-8 * np.max(np.abs(ref))
    # leading axes are independent signals
    both = cf.weighted(np.stack([a, 2 * a]), dt, name)
    # each row runs the same operations and scaling by 2 is exact in binary floating
    # point: 2·got to the last bit (the tolerance is only a margin)
    np.testing.assert_allclose(both[1], 2 * got, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("name,freq", [("wk", 1.0), ("wk", 6.3), ("wd", 2.0), ("wd", 31.5)])
def test_weighted_sinusoid_steady_state(name, freq):
    dt, dur, settle = 1e-4, 25.0, 20.0
    t = dt * np.arange(int(dur / dt))
    H = weighting(name).response(np.array([freq]))[0]
    y = cf.weighted(np.sin(2 * np.pi * freq * t), dt, name)
    keep = t >= settle
    # the linearly interpolated samples of a sinusoid carry it with gain sinc²(f·dt)
    # (plus images near k/dt, which the weighting suppresses)
    expected = abs(H) * np.sinc(freq * dt) ** 2 * np.sin(2 * np.pi * freq * t[keep] + np.angle(H))
    assert np.max(np.abs(y[keep] - expected)) < 1e-7 * abs(H)


def test_seat_factor_is_weighted_and_transmissibility_is_not():
    dt, dur, settle = 1e-3, 30.0, 20.0
    t = dt * np.arange(int(dur / dt))
    f_seat, f_base, a1, a2 = 4.0, 1.0, 0.5, 0.8
    seat, base = a1 * np.sin(2 * np.pi * f_seat * t), a2 * np.sin(2 * np.pi * f_base * t)
    W = weighting("wk").magnitude(np.array([f_seat, f_base]))
    assert cf.seat_factor(seat, base, dt, settle=settle) == pytest.approx(
        100 * a1 * W[0] / (a2 * W[1]), rel=1e-4)
    # mean sin² over whole periods is 1/2 exactly; the arguments (≤ 2π·4·30 ≈ 754) carry
    # ≤ 2e-13 absolute rounding, which bounds the RMS ratio's relative error by ~3e-13
    assert cf.transmissibility(seat, base) == pytest.approx(a1 / a2, rel=1e-12)
    with pytest.raises(ValueError, match="no samples"):
        cf.seat_factor(seat, base, dt, settle=dur)


def test_relative_displacement_exact_for_piecewise_linear_velocity():
    dt = 0.01
    t = dt * np.arange(501)
    v_base = 0.3 * np.ones_like(t)
    v_seat = v_base + 0.2 * t                  # v_rel = 0.2 t → x_rel = 0.1 t²
    x = cf.relative_displacement(v_seat, v_base, dt)
    # a cumulative sum of k ≤ 500 positive trapezoids: exact to k·eps/2 ≤ 6e-14 relative
    np.testing.assert_allclose(x, 0.1 * t ** 2, rtol=1e-12, atol=1e-15)
    assert cf.sws(x) == pytest.approx(np.sqrt(np.mean((0.1 * t ** 2) ** 2)), rel=1e-12)


# --------------------------------------------------------------------- exact stationary
CUSTOM = (np.array([[-5.0]]), np.array([[1.0]]), np.array([[-3.0]]), np.array([[1.0]]))


@pytest.mark.parametrize("filt", ["wk", "wd", "custom"])
def test_weighted_variance_lyapunov_vs_quadrature(filt):
    A, B, C = sdof()
    f = CUSTOM if filt == "custom" else filt
    A2, B2, C2 = cf.append_filter(A, B, C, [SEAT_ACC, BASE_ACC], f)
    assert A2.shape == (4 + 2 * (1 if filt == "custom" else weighting(filt).order),) * 2
    var = cf.stationary_variance(A2, B2, C2, S0)
    if filt == "custom":  # (s + 2)/(s + 5)
        s = 2j * np.pi * F_GRID
        W = (s + 2) / (s + 5)
    else:
        W = weighting(filt).response(F_GRID)
    H = closed_forms(F_GRID)
    for out, row in ((SEAT_ACC, 5), (BASE_ACC, 6)):
        assert var[row] == pytest.approx(quad_variance(W * H[out]), rel=1e-6)
        assert var[out] == pytest.approx(quad_variance(H[out]), rel=1e-6)


def test_sws_integrator_vs_state_and_quadrature():
    A, B, C = sdof()
    A2, B2, C2 = cf.append_integral(A, B, C, V_REL)
    assert A2.shape == A.shape and C2.shape == (6, 4)
    # ∫ v_rel dt is the relative-displacement state itself: C[V_REL]·A⁻¹ by an LU solve,
    # exact to its componentwise (Skeel) bound (≤ 1e-14 here; 0 where structurally zero)
    assert np.all(np.abs(C2[-1] - C[X_REL]) <= lu_solve_bound(A.T, C2[-1]))
    var = cf.stationary_variance(A2, B2, C2, S0)
    assert var[-1] == pytest.approx(var[X_REL], rel=1e-10)
    s = 2j * np.pi * F_GRID
    assert var[-1] == pytest.approx(quad_variance(closed_forms(F_GRID)[V_REL] / s), rel=1e-6)
    # the integral of the absolute seat acceleration is the seat velocity
    _, _, C3 = cf.append_integral(A, B, C, [SEAT_ACC, V_REL])
    assert np.all(np.abs(C3[-2:] - C[[V_SEAT, X_REL]]) <= lu_solve_bound(A.T, C3[-2:].T).T)


def test_append_integral_errors():
    A, B, C = sdof()
    # the seat velocity follows the base velocity at DC: its integral is a random walk
    with pytest.raises(ValueError, match=r"row\(s\) \[4\].*random walk"):
        cf.append_integral(A, B, C, V_SEAT)
    A_bad = A.copy()
    A_bad[3, 3] = +1.0
    with pytest.raises(ValueError, match="not Hurwitz"):
        cf.append_integral(A_bad, B, C, V_REL)


def _metrics_single(c, k):
    A, B, C = sdof(k=k, c=c)
    return cf.stationary_metrics(A, B, C, S0, parts={"seat": SEAT_ACC}, base=BASE_ACC,
                                 relative_velocity=V_REL)


def test_stationary_metrics_against_independent_lyapunov():
    met = _metrics_single(C_D, K)
    A, B, C = sdof()
    P = sla.solve_continuous_lyapunov(A, -0.5 * S0 * B @ B.T)
    sd = np.sqrt(np.diag(C @ P @ C.T))
    assert met.rms["seat"] == pytest.approx(sd[SEAT_ACC], rel=1e-9)
    assert met.rms["base"] == pytest.approx(sd[BASE_ACC], rel=1e-9)
    assert met.sws == pytest.approx(sd[X_REL], rel=1e-9)
    assert met.transmissibility == pytest.approx(sd[SEAT_ACC] / sd[BASE_ACC], rel=1e-9)
    W = weighting("wk").response(F_GRID)
    H = closed_forms(F_GRID)
    ws, wb = np.sqrt(quad_variance(W * H[SEAT_ACC])), np.sqrt(quad_variance(W * H[BASE_ACC]))
    assert met.weighted_rms["seat"] == pytest.approx(ws, rel=1e-6)
    assert met.seat_factor == pytest.approx(100 * ws / wb, rel=1e-6)
    assert met.method == "stationary" and met.weighting == "wk"


def test_batched_metrics_match_single_designs():
    cs, ks = np.array([300.0, 800.0, 2500.0]), np.array([9000.0, 15000.0, 30000.0])
    A, B, C = (np.stack(m) for m in zip(*(sdof(k=k, c=c) for c, k in zip(cs, ks))))
    batch = cf.stationary_metrics(A, B, C, S0, parts={"seat": SEAT_ACC}, base=BASE_ACC,
                                  relative_velocity=V_REL)
    assert batch.batch_shape == (3,)
    for i, (c, k) in enumerate(zip(cs, ks)):
        one, got = _metrics_single(c, k), batch.design(i)
        for name in ("sws", "transmissibility", "seat_factor"):
            assert getattr(got, name) == pytest.approx(getattr(one, name), rel=1e-9)
        assert got.weighted_rms["seat"] == pytest.approx(one.weighted_rms["seat"], rel=1e-9)
    # softer damping transmits more at resonance but less at high frequency: values differ
    assert len(set(np.round(batch.seat_factor, 6))) == 3


def test_unstable_design_raises_or_is_inf():
    designs = [sdof(c=800.0), sdof(c=-50.0)]  # negative damping: unstable
    A, B, C = (np.stack(m) for m in zip(*designs))
    kw = dict(parts={"seat": SEAT_ACC}, base=BASE_ACC, relative_velocity=V_REL)
    with pytest.raises(ValueError, match=r"design\(s\) \[1\] not asymptotically stable"):
        cf.stationary_metrics(A, B, C, S0, **kw)
    met = cf.stationary_metrics(A, B, C, S0, on_unstable="inf", **kw)
    assert np.isfinite(met.sws[0]) and np.isinf(met.sws[1])
    assert np.isinf(met.transmissibility[1]) and np.isinf(met.seat_factor[1])
    # numpy's batched eig, inv, solve and matmul run the same LAPACK/BLAS call on each
    # matrix of the stack: design 0 is the single design's operations (equal to the last
    # bit with OpenBLAS), so its unstable neighbour must leave it untouched
    assert met.design(0).sws == pytest.approx(_metrics_single(800.0, K).sws, rel=1e-12)


# --------------------------------------------------------------------- time simulation
def _simulate(A, B, dt, n, rng):
    """Exact samples of ξ' = Aξ + Bw (w white, one-sided PSD S0), started stationary."""
    r = A.shape[0]
    Q = 0.5 * S0 * B @ B.T
    P = sla.solve_continuous_lyapunov(A, -Q)
    Mvl = np.block([[-A, Q], [np.zeros((r, r)), A.T]]) * dt   # Van Loan
    E = sla.expm(Mvl)
    Phi = E[r:, r:].T
    Qd = Phi @ E[:r, r:]
    d, U = np.linalg.eigh(0.5 * (Qd + Qd.T))
    L = U * np.sqrt(np.clip(d, 0.0, None))
    # P (unlike Q_d) is positive definite far above rounding: Cholesky completes when
    # λ_min/λ_max > 20·n^1.5·eps (Higham, Thm 10.7); here it is 2e-6
    p_eig = np.linalg.eigvalsh(P)
    assert p_eig.min() > 20 * r ** 1.5 * EPS * p_eig.max()
    x0 = np.linalg.cholesky(P) @ rng.standard_normal(r)
    lam, V = np.linalg.eig(A)
    mu = np.exp(lam * dt)
    # V diag(μ) V⁻¹ and Van Loan's expm are two paths to e^{A·dt}: they agree to
    # n·eps·cond(V)·‖Φ‖ (eig is backward stable; cond(V) ≈ 45 here)
    tol = 8 * r * EPS * np.linalg.cond(V) * np.abs(Phi).max()
    assert np.abs(V @ np.diag(mu) @ np.linalg.inv(V) - Phi).max() <= tol
    e = np.linalg.solve(V, (L @ rng.standard_normal((r, n - 1))).astype(complex))
    z0 = np.linalg.solve(V, x0.astype(complex))
    Z = np.empty((r, n), dtype=complex)
    Z[:, 0] = z0
    for i in range(r):  # z_{k+1} = μ z_k + e_k, one first-order recursion per mode
        Z[i, 1:] = sig.lfilter([1.0], [1.0, -mu[i]], e[i], zi=[mu[i] * z0[i]])[0]
    return (V @ Z).real


def _stats_sd(A, B, c, duration):
    """Relative s.d. of the sample mean of y² (y = cξ stationary Gaussian, zero mean).

    Var = (2/T)∫r(τ)²dτ over all τ = (4/T)∫₀^∞ (c e^{Aτ} P cᵀ)² dτ, divided by r(0) = cPcᵀ.
    """
    P = sla.solve_continuous_lyapunov(A, -0.5 * S0 * B @ B.T)
    g = P @ c
    X = sla.solve_continuous_lyapunov(A, -np.outer(g, g))   # ∫₀^∞ e^{Aτ} g gᵀ e^{Aᵀτ} dτ
    return np.sqrt(4.0 / duration * (c @ X @ c)) / (c @ P @ c)


def test_long_time_simulation_agrees_with_exact_metrics():
    dt, dur, settle = 1e-3, 1200.0, 20.0
    A, B, C = sdof()
    X = _simulate(A, B, dt, int(dur / dt), np.random.default_rng(2024))
    Y = C @ X
    tm = cf.time_metrics({"seat": Y[SEAT_ACC]}, Y[BASE_ACC], dt,
                         relative_displacement=Y[X_REL], settle=settle)
    ex = cf.stationary_metrics(A, B, C, S0, parts={"seat": SEAT_ACC}, base=BASE_ACC,
                               relative_velocity=V_REL)
    T = dur - settle
    Aw, Bw, Cw = cf.append_filter(A, B, C, [SEAT_ACC, BASE_ACC])
    # relative s.d. of an RMS estimate is half that of the variance estimate
    sd = {"seat": _stats_sd(A, B, C[SEAT_ACC], T) / 2, "base": _stats_sd(A, B, C[BASE_ACC], T) / 2,
          "wseat": _stats_sd(Aw, Bw, Cw[5], T) / 2, "wbase": _stats_sd(Aw, Bw, Cw[6], T) / 2,
          "sws": _stats_sd(A, B, C[X_REL], T) / 2}
    assert all(0.001 < v < 0.02 for v in sd.values())  # a meaningful, not vacuous, test

    def close(got, want, rel_sd):
        assert abs(got / want - 1) < 4 * rel_sd, (got, want, rel_sd)

    close(tm.rms["seat"], ex.rms["seat"], sd["seat"])
    close(tm.rms["base"], ex.rms["base"], sd["base"])
    close(tm.weighted_rms["seat"], ex.weighted_rms["seat"], sd["wseat"])
    close(tm.weighted_rms["base"], ex.weighted_rms["base"], sd["wbase"])
    close(tm.sws, ex.sws, sd["sws"])
    close(tm.transmissibility, ex.transmissibility, sd["seat"] + sd["base"])
    close(tm.seat_factor, ex.seat_factor, sd["wseat"] + sd["wbase"])
    assert tm.method == "time"


# --------------------------------------------------------------------- result object
def test_metrics_table_and_immutability():
    met = _metrics_single(C_D, K)
    other = _metrics_single(2 * C_D, K)
    text = met.to_markdown(other, labels=["c", "2c"])
    lines = text.splitlines()
    assert lines[0] == "| quantity | unit | c | 2c |" and lines[1] == "|---|---|---|---|"
    assert f"| SWS (RMS seat-to-base displacement) | m | {met.sws:.4g} | {other.sws:.4g} |" in lines
    assert any(l.startswith("| SEAT (ISO 10326-1, Wk-weighted) | % |") for l in lines)
    assert any(l.startswith("| T = RMS(seat)/RMS(base), unweighted | - |") for l in lines)
    assert len(lines) == 2 + 2 + 2 + 3
    with pytest.raises(dataclasses.FrozenInstanceError):
        met.sws = 0.0
    with pytest.raises(TypeError):
        met.rms["seat"] = 0.0
    A, B, C = (np.stack([m, m]) for m in sdof())
    batch = cf.stationary_metrics(A, B, C, S0, parts={"seat": SEAT_ACC}, base=BASE_ACC)
    assert np.all(np.isnan(batch.sws))
    with pytest.raises(ValueError, match="design"):
        batch.to_markdown()
    with pytest.raises(ValueError, match="labels"):
        met.to_markdown(other, labels=["one"])
    with pytest.raises(ValueError, match="seat part"):
        cf.stationary_metrics(*sdof(), S0, parts={"head": 0}, base=BASE_ACC)


def test_netlist_path_matches_hand_built_model():
    # the same seat as a mobility-analogy circuit (mass = C to ground, spring = L = 1/k,
    # damper = R = 1/c), reduced and augmented by analog.stochastic, gives the same metrics
    system = assemble(parse_string(f"""base-excited seat
Vb base 0 DC 0
Cm seat 0 {M}
Lk base seat {{1/{K}}}
Rc base seat {{1/{C_D}}}
.end
"""))
    ss = state_space(system)
    road = ShapingFilter(np.array([[0.0, 1.0], [-WF ** 2, -np.sqrt(2) * WF]]),
                         np.array([[0.0], [WF ** 2]]), np.array([[1.0, 0.0]]), np.array([[0.0]]), S0)
    acc = system.output_matrix([Probe("v", ("seat",)), Probe("v", ("base",))])
    A, B, Ca = augment(ss, "vb", road, acc, derivative=True)
    _, _, Cv = augment(ss, "vb", road, system.output_matrix([Probe("v", ("seat", "base"))]))
    got = cf.stationary_metrics(A, B, np.vstack([Ca, Cv]), S0, parts={"seat": 0}, base=1,
                                relative_velocity=2)
    want = _metrics_single(C_D, K)
    for name in ("sws", "transmissibility", "seat_factor"):
        assert getattr(got, name) == pytest.approx(getattr(want, name), rel=1e-9)
    assert got.weighted_rms["base"] == pytest.approx(want.weighted_rms["base"], rel=1e-9)
