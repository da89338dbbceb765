"""Independent-source values over time: DC, SIN, PULSE, PWL and seeded TRNOISE.

Waveform semantics follow ngspice 39 (defaults resolved against the
transient's ``tstep``/``tstop``).  Noise comes from an explicit
``numpy.random.Generator``.
"""
from __future__ import annotations

import numpy as np

from circuits.elements import Pulse, Pwl, Sin, Source, TrNoise


def source_values(src: Source, t: np.ndarray, tstep: float, tstop: float,
                  rng: np.random.Generator) -> np.ndarray:
    """Value of a source at times ``t`` [s] during a transient.

    Parameters
    ----------
    src : Source
        A V or I element.
    t : ndarray
        Increasing sample times [s].
    tstep, tstop : float
        The ``.tran`` step and stop time [s] (ngspice defaults of PULSE/SIN).
    rng : numpy.random.Generator
        Randomness for TRNOISE sources.
    """
    w = src.waveform
    t = np.asarray(t, dtype=float)
    if w is None:
        return np.full(t.shape, src.dc or 0.0)
    if isinstance(w, Sin):
        freq = w.freq if w.freq is not None else 1.0 / tstop
        tau = t - w.td
        env = np.where(tau > 0, np.exp(-np.maximum(tau, 0.0) * w.theta), 1.0)
        arg = np.where(tau > 0, 2 * np.pi * freq * tau, 0.0) + np.deg2rad(w.phase)
        return w.vo + w.va * env * np.sin(arg)
    if isinstance(w, Pulse):
        return _pulse(w, t, tstep, tstop)
    if isinstance(w, Pwl):
        return np.interp(t, w.times, w.values)
    if isinstance(w, TrNoise):
        return trnoise(w, t, rng)
    raise TypeError(f"unknown waveform {w!r}")  # pragma: no cover


def _pulse(w: Pulse, t: np.ndarray, tstep: float, tstop: float) -> np.ndarray:
    tr = w.tr if w.tr else tstep
    tf = w.tf if w.tf else tstep
    pw = w.pw if w.pw is not None else tstop
    per = w.per if w.per else tstop
    tau = t - w.td
    # ngspice 39 (vsrcload.c) wraps only once time − td exceeds PER, so t = td + PER is
    # still the first period (the last sample of pulse(0 1) keeps v2)
    wrapped = tau - per * np.floor(tau / per) if per > 0 else tau
    phase = np.where(tau > 0, np.where(tau > per, wrapped, tau), -1.0)
    v = np.full(t.shape, w.v1, dtype=float)
    rising = (phase >= 0) & (phase < tr)
    high = (phase >= tr) & (phase < tr + pw)
    falling = (phase >= tr + pw) & (phase < tr + pw + tf)
    v[rising] = w.v1 + (w.v2 - w.v1) * phase[rising] / tr
    v[high] = w.v2
    v[falling] = w.v2 + (w.v1 - w.v2) * (phase[falling] - tr - pw) / tf
    return v


def trnoise(w: TrNoise, t: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Gaussian samples of RMS ``na`` every ``nt`` seconds, joined linearly.

    One-sided PSD ≈ ``2·na²·nt`` well below ``1/nt`` (two-sided
    ``na²·nt·sinc⁴(f·nt)``).
    """
    if w.na == 0 or len(t) == 0:
        return np.zeros(t.shape)
    n = int(np.ceil(t[-1] / w.nt)) + 2
    samples = w.na * rng.standard_normal(n)
    return np.interp(t, w.nt * np.arange(n), samples)


def breakpoints(src: Source, tstep: float, tstop: float) -> np.ndarray:
    """Times [s] in [0, tstop] where the waveform's slope jumps (PULSE corners,
    PWL points, TRNOISE sample times); empty for smooth waveforms."""
    w = src.waveform
    if isinstance(w, Pwl):
        return np.asarray(w.times)
    if isinstance(w, TrNoise):
        return w.nt * np.arange(int(np.floor(tstop / w.nt)) + 1)
    if isinstance(w, Pulse):
        tr = w.tr if w.tr else tstep
        tf = w.tf if w.tf else tstep
        pw = w.pw if w.pw is not None else tstop
        per = w.per if w.per else tstop
        corners = np.array([0.0, tr, tr + pw, tr + pw + tf])
        periods = np.arange(int(np.floor(max(tstop - w.td, 0.0) / per)) + 1) if per > 0 else np.zeros(1)
        return (w.td + (periods[:, None] * per + corners[None, :])).ravel()
    return np.zeros(0)
