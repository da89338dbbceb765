"""Ride-comfort metrics: RMS, VDV, ISO 2631-1 weighting, SEAT, transmissibility, SWS.

Every metric exists in two forms:

* **time domain**, on sampled signals (a seeded realisation, a measurement):
  :func:`rms`, :func:`vdv`, :func:`weighted`, :func:`seat_factor`,
  :func:`transmissibility`, :func:`relative_displacement`, :func:`sws`,
  :func:`time_metrics`;
* **exact stationary**, on the augmented system ``ξ' = Aξ + Bw``, ``y = Cξ``
  of :func:`analog.stochastic.augment` (w white, one-sided PSD ``psd``):
  :func:`append_filter` puts a weighting filter in series with output rows,
  :func:`append_integral` adds the integral of a velocity row (relative
  displacement), :func:`stationary_variance` solves the Lyapunov equation for
  one design or a whole batch, and :func:`stationary_metrics` returns the same
  :class:`ComfortMetrics` as :func:`time_metrics`.

Two ratios are kept apart (the study's Formula 7 vs the standard):

* transmissibility ``T = RMS(a_seat)/RMS(a_base)`` [-], **unweighted** (the study);
* ``SEAT = RMS_Wk(a_seat)/RMS_Wk(a_base) × 100`` [%], ISO 10326-1, with the
  ISO 2631-1 weighting (Wk for vertical vibration).

Accelerations are in m/s², displacements in m, times in s.
"""
from __future__ import annotations

import math
from typing import Literal, Mapping, Sequence

import numpy as np

from analog.statespace import StateSpace
from analog.stochastic import variance_batch
from analog.transient import recurrence
from isd.ride.comfort_metrics import ComfortMetrics, seat_percent, transmissibility_ratio
from isd.ride.weighting import Part, Weighting
from isd.ride.weighting import weighting as iso_weighting

Filter = str | Weighting | tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
OnUnstable = Literal["raise", "inf"]


# --- time domain ---------------------------------------------------------
def rms(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """Root mean square ``√(mean x²)`` along ``axis`` (unit of ``x``)."""
    x = np.asarray(x, dtype=float)
    return np.sqrt(np.mean(x * x, axis=axis))


def batch_mean_squares(x: np.ndarray, batches: int = 20) -> np.ndarray:
    """Mean squares of ``batches`` equal consecutive batches of ``x`` (K,) (the tail that
    does not fill a batch is dropped) [unit of ``x`` squared]."""
    x = np.asarray(x, dtype=float)
    n = len(x) // batches
    if n < 1:
        raise ValueError(f"{len(x)} samples cannot fill {batches} batches")
    return (x[: n * batches].reshape(batches, n) ** 2).mean(axis=1)


def rms_with_error(x: np.ndarray, batches: int = 20) -> tuple[float, float]:
    """RMS of a stationary signal and its standard error by batch means [unit of ``x``].

    The batches' mean squares are nearly independent when a batch is much longer
    than the signal's correlation time; the standard error of their mean, by the
    delta method ``d√m = dm/(2√m)``, gives the RMS's: ``SE = ½·s/√B / m̄ · RMS``.
    """
    ms = batch_mean_squares(x, batches)
    value = float(np.sqrt(ms.mean()))
    return value, float(0.5 * ms.std(ddof=1) / np.sqrt(len(ms)) / ms.mean() * value)


def vdv(a: np.ndarray, dt: float, axis: int = -1) -> np.ndarray:
    """Vibration dose value ``(∫ a⁴ dt)^¼`` [m/s^1.75] (ISO 2631-1, 6.3.2).

    The integral is the standard's discrete sum ``Σ a_k⁴·dt``.  For
    ``a = A sin(2πt/P)`` over a whole number of periods, duration ``T``,
    ``sin⁴ = 3/8 − cos(2x)/2 + cos(4x)/8`` gives ``VDV = A·(3T/8)^¼`` (the
    discrete sum is exact with more than four samples per period).  ``a``
    should already be frequency-weighted (:func:`weighted`).
    """
    a = np.asarray(a, dtype=float)
    return (np.sum(a ** 4, axis=axis) * dt) ** 0.25


def vdv_gaussian(sigma: np.ndarray, duration: float) -> np.ndarray:
    """Expected-dose VDV ``(E[∫a⁴dt])^¼ = (3T)^¼·σ`` of a stationary Gaussian signal.

    For zero-mean Gaussian ``a`` of standard deviation ``σ`` [m/s²],
    ``E[a⁴] = 3σ⁴``, so ``E[VDV⁴] = 3σ⁴T`` exactly.  (ISO 2631-1's estimated
    VDV, ``1.4·a_w·T^¼``, uses an empirical 1.4 instead of 3^¼ ≈ 1.316.)
    """
    return (3.0 * duration) ** 0.25 * np.asarray(sigma, dtype=float)


def _filter_ss(filt: Filter, part: Part) -> tuple[np.ndarray, ...]:
    if isinstance(filt, str):
        filt = iso_weighting(filt, part)
    if isinstance(filt, Weighting):
        return filt.state_space()
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in filt)
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise ValueError("an output filter must be single-input single-output")
    return A, B, C, D


def weighted(a: np.ndarray, dt: float, weighting: Filter = "wk", part: Part = "total") -> np.ndarray:
    """Frequency-weighted signal: ``a`` (..., K) sampled every ``dt`` [s] through a filter.

    The analogue filter (default ISO 2631-1 Wk, :mod:`isd.ride.weighting`) is
    discretised *exactly* for a first-order hold (the input joined linearly
    between samples): per-mode first-order recursions built from the matrix
    exponential of its state space (:func:`analog.transient.recurrence`).
    The filter starts from rest (zero state) at the first sample, so the
    response to a stationary signal needs a few seconds to settle (Wk's
    0.4 Hz high-pass).

    Parameters
    ----------
    a : ndarray (..., K)
        Acceleration samples [m/s²], time on the last axis.
    dt : float
        Sample interval [s].
    weighting : str, Weighting or (A, B, C, D)
        Weighting name (``"wk"``, ``"wd"``, ...), a :class:`Weighting`, or any
        SISO state space.
    part : {"total", "band", "weighting"}
        Part of a named ISO weighting (see :func:`isd.ride.weighting.weighting`).

    Returns
    -------
    ndarray (..., K)
        Weighted acceleration [m/s²].
    """
    A, B, C, D = _filter_ss(weighting, part)
    a = np.asarray(a, dtype=float)
    flat = a.reshape(-1, a.shape[-1])
    n, K = A.shape[0], flat.shape[1]
    # recurrence() reads only A and B of a StateSpace: wrap the filter as one
    ss = StateSpace(A, B, np.eye(n), (np.zeros((n, 1)),), np.eye(n), system=None)
    t = dt * np.arange(K)
    out = np.empty_like(flat)
    for i, u in enumerate(flat):
        out[i] = recurrence(ss, np.zeros(n), u[:, None], t, "foh", C=C)[:, 0] + D[0, 0] * u
    return out.reshape(a.shape)


def _settled(x: np.ndarray, dt: float, settle: float) -> np.ndarray:
    k = int(round(settle / dt))
    if k >= x.shape[-1]:
        raise ValueError(f"settle = {settle} s leaves no samples of a {x.shape[-1] * dt} s signal")
    return x[..., k:]


def transmissibility(a_seat: np.ndarray, a_base: np.ndarray) -> np.ndarray:
    """The study's transmissibility ``T = RMS(a_seat)/RMS(a_base)`` [-], **unweighted**.

    Formula 7 of the study (printed "× 100 %", but its Table 5 lists the plain
    ratio, as here); not ISO 10326-1 SEAT, see :func:`seat_factor`.
    """
    return transmissibility_ratio(rms(a_seat), rms(a_base))


def seat_factor(a_seat: np.ndarray, a_base: np.ndarray, dt: float, weighting: Filter = "wk",
                settle: float = 0.0) -> np.ndarray:
    """ISO 10326-1 SEAT ``= RMS_W(a_seat)/RMS_W(a_base) × 100`` [%], frequency-weighted.

    Both signals are weighted by :func:`weighted` (Wk for vertical vibration)
    and the first ``settle`` seconds [s] of the weighted signals are dropped.
    """
    ws = _settled(weighted(a_seat, dt, weighting), dt, settle)
    wb = _settled(weighted(a_base, dt, weighting), dt, settle)
    return seat_percent(rms(ws), rms(wb))


def relative_displacement(v_seat: np.ndarray, v_base: np.ndarray, dt: float) -> np.ndarray:
    """``x_rel(t) = ∫₀ᵗ (v_seat − v_base) dt`` [m] by the trapezoidal rule, ``x_rel(0) = 0``.

    Exact for velocities linear between samples.  For a random velocity the
    local errors accumulate like a random walk (≈1 % of the RMS after 20 min
    at 1 ms in the tests' example), so prefer a displacement the simulation
    provides: in the force–current analogy the current of the suspension
    spring's inductor is the spring force ``k·x_rel``.
    """
    v = np.asarray(v_seat, dtype=float) - np.asarray(v_base, dtype=float)
    x = np.zeros_like(v)
    x[..., 1:] = np.cumsum(0.5 * dt * (v[..., 1:] + v[..., :-1]), axis=-1)
    return x


def sws(x_rel: np.ndarray) -> np.ndarray:
    """Suspension working space: RMS of the seat-to-base relative displacement [m].

    Measured from the static equilibrium (``x_rel = 0``); no mean is removed.
    """
    return rms(x_rel)


# --- exact stationary (Lyapunov) -----------------------------------------
def _rows(rows: int | Sequence[int]) -> list[int]:
    return [int(rows)] if np.isscalar(rows) else [int(r) for r in rows]


def append_filter(A: np.ndarray, B: np.ndarray, C: np.ndarray, rows: int | Sequence[int],
                  weighting: Filter = "wk", part: Part = "total"
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Put a SISO filter in series with output rows of ``ξ' = Aξ + Bw, y = Cξ``.

    Each selected row ``y_r = C[r] ξ`` drives its own copy of the filter
    ``x_f' = A_f x_f + B_f y_r``, ``y_w = C_f x_f + D_f y_r``; the weighted
    outputs are appended after the existing ones, in the order of ``rows``,
    so :func:`stationary_variance` gives their exact variances.

    Parameters
    ----------
    A : ndarray (..., n, n)
    B : ndarray (..., n, 1)
    C : ndarray (..., p, n)
        One system, or a batch along the leading axes.
    rows : int or sequence of int
        Output rows to weight (e.g. seat and base accelerations [m/s²]).
    weighting, part
        As in :func:`weighted`.

    Returns
    -------
    (A, B, C) with ``n + len(rows)·q`` states and ``p + len(rows)`` outputs.
    """
    dtype = np.result_type(float, np.asarray(A), np.asarray(B), np.asarray(C))  # complex steps pass
    A, B, C = (np.asarray(m, dtype=dtype) for m in (A, B, C))
    Af, Bf, Cf, Df = _filter_ss(weighting, part)
    rows = _rows(rows)
    batch, n, p, q = A.shape[:-2], A.shape[-1], C.shape[-2], Af.shape[0]
    N = n + q * len(rows)
    A2 = np.zeros(batch + (N, N), dtype=dtype)
    B2 = np.zeros(batch + (N, 1), dtype=dtype)
    C2 = np.zeros(batch + (p + len(rows), N), dtype=dtype)
    A2[..., :n, :n] = A
    B2[..., :n, :] = B
    C2[..., :p, :n] = C
    for i, r in enumerate(rows):
        sl = slice(n + i * q, n + (i + 1) * q)
        A2[..., sl, sl] = Af
        A2[..., sl, :n] = Bf @ C[..., r:r + 1, :]
        C2[..., p + i, :n] = Df[0, 0] * C[..., r, :]
        C2[..., p + i, sl] = Cf[0]
    return A2, B2, C2


def append_integral(A: np.ndarray, B: np.ndarray, C: np.ndarray, rows: int | Sequence[int],
                    rtol: float = 1e-8) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Append outputs ``x_r = ∫ C[r] ξ dt`` (e.g. relative displacement from relative velocity).

    Augmenting literally with ``x_r' = C[r] ξ`` adds an eigenvalue 0, so that
    augmented matrix is never Hurwitz.  But ``d/dt (x_r − C[r] A⁻¹ ξ) =
    −C[r] A⁻¹ B w``, which vanishes exactly when the row has zero DC gain
    ``−C[r] A⁻¹ B`` from the noise: the integrator mode is then uncontrollable,
    ``x_r = C[r] A⁻¹ ξ`` plus a constant (the static offset, taken as 0), and
    removing the mode leaves the original, Hurwitz ``A``.  This is the case
    for a base-excited suspension: the relative velocity has no DC response,
    so the relative displacement is stationary with finite variance.  A
    non-zero DC gain (e.g. an absolute velocity under a road whose velocity
    has a DC component) makes ``x_r`` a random walk: an error.

    Parameters
    ----------
    A, B, C : ndarray (..., n, n), (..., n, 1), (..., p, n)
    rows : int or sequence of int
        Velocity output rows [m/s] to integrate.
    rtol : float
        DC gain tolerance relative to ``|C[r] A⁻¹|·|B|``.

    Returns
    -------
    (A, B, C) with the integrals appended as outputs [m]; A and B unchanged.

    Raises
    ------
    ValueError
        If ``A`` is not Hurwitz, or a row has non-zero DC gain (the augmented
        system, with its integrator mode, would not be stable).
    """
    A, B, C = (np.asarray(m, dtype=float) for m in (A, B, C))
    rows = _rows(rows)
    bad = np.argwhere(np.atleast_1d(np.linalg.eigvals(A).real.max(axis=-1) >= 0))
    if bad.size:
        raise ValueError(f"A is not Hurwitz: design(s) {bad[:, 0].tolist()[:10]} not "
                         "asymptotically stable, no stationary response to integrate")
    sel = C[..., rows, :]
    CAinv = np.swapaxes(np.linalg.solve(np.swapaxes(A, -1, -2), np.swapaxes(sel, -1, -2)), -1, -2)
    dc = (CAinv @ B)[..., 0]
    scale = np.linalg.norm(CAinv, axis=-1) * np.linalg.norm(B[..., 0], axis=-1)[..., None]
    bad = np.argwhere(np.atleast_2d(np.abs(dc) > rtol * scale))
    if bad.size:
        raise ValueError(f"output row(s) {sorted({rows[k] for k in bad[:, -1]})} have a non-zero DC "
                         "gain from the noise: their integral is a random walk (the augmented "
                         "system with x' = y is not Hurwitz) and has no stationary variance")
    return A, B, np.concatenate([C, CAinv], axis=-2)


def stationary_variance(A: np.ndarray, B: np.ndarray, C: np.ndarray, psd: float = 1.0,
                        on_unstable: OnUnstable = "raise") -> np.ndarray:
    """Exact stationary output variances of ``ξ' = Aξ + Bw, y = Cξ``.

    Solves ``A P + P Aᵀ + (psd/2) B Bᵀ = 0`` (one batched modal solve,
    :func:`analog.stochastic.variance_batch`); ``var = diag(C P Cᵀ)``.

    Parameters
    ----------
    A, B, C : ndarray (..., n, n), (..., n, 1), (..., p, n)
        One system or a batch (e.g. a whole swarm of designs).
    psd : float
        One-sided PSD of ``w`` [unit²/Hz].
    on_unstable : {"raise", "inf"}
        A design whose ``A`` is not Hurwitz raises ValueError, or gets
        variance ``inf`` (for optimisers).

    Returns
    -------
    ndarray (..., p)
        Variances [unit² of each output].
    """
    A, B, C = (np.asarray(m, dtype=float) for m in (A, B, C))
    batch = A.shape[:-2]
    n, p = A.shape[-1], C.shape[-2]
    Af, Bf, Cf = A.reshape(-1, n, n), B.reshape(-1, n, 1), C.reshape(-1, p, n)
    stable = np.linalg.eigvals(Af).real.max(axis=-1) < 0
    if not np.all(stable) and on_unstable == "raise":
        raise ValueError(f"design(s) {np.flatnonzero(~stable).tolist()[:10]} not asymptotically "
                         "stable: no stationary response")
    var = np.full((Af.shape[0], p), np.inf)
    if np.any(stable):
        var[stable] = variance_batch(Af[stable], Bf[stable], Cf[stable], psd)
    return var.reshape(batch + (p,))


def stationary_metrics(A: np.ndarray, B: np.ndarray, C: np.ndarray, psd: float = 1.0, *,
                       parts: Mapping[str, int], base: int, seat: str = "seat",
                       relative_velocity: int | None = None, weighting: Filter = "wk",
                       on_unstable: OnUnstable = "raise") -> ComfortMetrics:
    """Exact stationary comfort metrics of one design or a batch.

    Parameters
    ----------
    A, B, C : ndarray (..., n, n), (..., n, 1), (..., p, n)
        Augmented system of :func:`analog.stochastic.augment` (outputs with
        ``derivative=True`` are accelerations [m/s²]).
    psd : float
        One-sided PSD of the white noise [unit²/Hz].
    parts : Mapping[str, int]
        Body part → acceleration output row (must include ``seat``).
    base : int
        Row of the seat-base acceleration [m/s²].
    seat : str
        Key of ``parts`` used for T and SEAT.
    relative_velocity : int, optional
        Row of the seat-to-base relative velocity [m/s]; its integral gives SWS.
    weighting : str, Weighting or (A, B, C, D)
    on_unstable : {"raise", "inf"}
    """
    if seat not in parts:
        raise ValueError(f"seat part {seat!r} is not among the parts {list(parts)}")
    names = list(parts) + ["base"]
    rows = [parts[k] for k in parts] + [base]
    A, B, C = (np.asarray(m, dtype=float) for m in (A, B, C))
    m = len(rows)
    # outputs: the m plain rows, then their m weighted copies, then SWS
    A2, B2, C2 = append_filter(A, B, C[..., rows, :], list(range(m)), weighting)
    if relative_velocity is not None:
        v_rel = C[..., [relative_velocity], :]
        x_rel = np.zeros(v_rel.shape)
        # with on_unstable="inf" unstable designs get inf below; integrate only the stable ones
        ok = (np.linalg.eigvals(A).real.max(axis=-1) < 0 if on_unstable == "inf"
              else np.ones(A.shape[:-2], dtype=bool))
        x_rel[ok] = append_integral(A[ok], B[ok], v_rel[ok], 0)[2][..., 1:, :]
        pad = np.zeros(x_rel.shape[:-1] + (A2.shape[-1] - A.shape[-1],))
        C2 = np.concatenate([C2, np.concatenate([x_rel, pad], axis=-1)], axis=-2)
    var = stationary_variance(A2, B2, C2, psd, on_unstable)
    sd = np.sqrt(var)
    plain = {k: sd[..., i] for i, k in enumerate(names)}
    wtd = {k: sd[..., m + i] for i, k in enumerate(names)}
    sws_ = sd[..., -1] if relative_velocity is not None else np.full(A.shape[:-2], np.nan)
    unstable = ~np.all(np.isfinite(var), axis=-1)
    with np.errstate(invalid="ignore"):  # inf/inf of unstable designs: reported as inf
        T = np.where(unstable, np.inf, transmissibility_ratio(plain[seat], plain["base"]))
        seat_pct = np.where(unstable, np.inf, seat_percent(wtd[seat], wtd["base"]))
    wname = weighting if isinstance(weighting, str) else getattr(weighting, "name", "custom")
    return ComfortMetrics({k: _scalar(v) for k, v in plain.items()},
                          {k: _scalar(v) for k, v in wtd.items()}, _scalar(sws_), _scalar(T),
                          _scalar(seat_pct), wname.lower(), "stationary", seat)


def _scalar(v: np.ndarray) -> object:
    v = np.asarray(v, dtype=float)
    return float(v) if v.ndim == 0 else v


def time_metrics(parts: Mapping[str, np.ndarray], base: np.ndarray, dt: float, *,
                 seat: str = "seat", relative_displacement: np.ndarray | None = None,
                 weighting: Filter = "wk", settle: float = 0.0) -> ComfortMetrics:
    """Comfort metrics of sampled signals (a time simulation or a measurement).

    Parameters
    ----------
    parts : Mapping[str, ndarray (K,)]
        Body part → acceleration samples [m/s²] (must include ``seat``).
    base : ndarray (K,)
        Seat-base acceleration [m/s²].
    dt : float
        Sample interval [s].
    relative_displacement : ndarray (K,), optional
        Seat-to-base displacement [m] (see :func:`relative_displacement`).
    weighting : str, Weighting or (A, B, C, D)
    settle : float
        Seconds [s] dropped from the start of every signal (after weighting),
        to exclude the start-up transient of the simulation and of the filter.
    """
    if seat not in parts:
        raise ValueError(f"seat part {seat!r} is not among the parts {list(parts)}")
    sig = {k: np.asarray(v, dtype=float) for k, v in parts.items()}
    sig["base"] = np.asarray(base, dtype=float)
    plain = {k: float(rms(_settled(v, dt, settle))) for k, v in sig.items()}
    wtd = {k: float(rms(_settled(weighted(v, dt, weighting), dt, settle))) for k, v in sig.items()}
    s = (float(sws(_settled(np.asarray(relative_displacement, dtype=float), dt, settle)))
         if relative_displacement is not None else math.nan)
    wname = weighting if isinstance(weighting, str) else getattr(weighting, "name", "custom")
    return ComfortMetrics(plain, wtd, s, transmissibility_ratio(plain[seat], plain["base"]),
                          seat_percent(wtd[seat], wtd["base"]), wname.lower(), "time", seat)
