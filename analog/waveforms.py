"""Independent-source values over time: DC, SIN, EXP, PULSE, PWL, SFFM, AM and seeded TRNOISE
(:mod:`analog.trnoise`).

Waveform semantics follow ngspice 39 (defaults resolved against the
transient's ``tstep``/``tstop``).  Noise comes from an explicit
``numpy.random.Generator``.

For the exact transient every waveform is split into a part that is linear
between breakpoints (PULSE, PWL, TRNOISE, constants) and, for SIN, EXP, SFFM and AM,
a sum of complex exponentials ``Σ c·e^{σ(t − t₀)}`` per piece between
breakpoints (:func:`exponential_pieces`), which the integrator takes in closed
form.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from circuits.elements import Exp, Pulse, Pwl, Sin, Source, TrNoise
from circuits.sourcewaves import Am, Sffm, modulated_values, pwl_values

from .defaults import JUMP_GAP, JUMP_SIZE
from .trnoise import trnoise_path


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
        freq = sin_freq(w, tstop)
        tau = t - w.td
        env = np.where(tau > 0, np.exp(-np.maximum(tau, 0.0) * w.theta), 1.0)
        arg = np.where(tau > 0, 2 * np.pi * freq * tau, 0.0) + np.deg2rad(w.phase)
        return w.vo + w.va * env * np.sin(arg)
    if isinstance(w, Exp):
        td1, tau1, td2, tau2 = exp_times(w, tstep)
        v = np.full(t.shape, w.v1, dtype=float)
        on1, on2 = t > td1, t > td2
        v[on1] += (w.v2 - w.v1) * -np.expm1(-(t[on1] - td1) / tau1)
        both = on1 & on2  # ngspice: the second edge only after the first has started
        v[both] += (w.v1 - w.v2) * -np.expm1(-(t[both] - td2) / tau2)
        return v
    if isinstance(w, Pulse):
        return _pulse(w, t, tstep, tstop)
    if isinstance(w, Pwl):
        return pwl_values(w, t)
    if isinstance(w, (Sffm, Am)):
        return modulated_values(w, t, tstop)
    if isinstance(w, TrNoise):
        return trnoise(w, t, rng, tstep, tstop) + (src.dc or 0.0)  # ngspice adds DC to TRNOISE
    raise TypeError(f"unknown waveform {w!r}")  # pragma: no cover


def pulse_times(w: Pulse, tstep: float, tstop: float) -> tuple[float, float, float, float, float]:
    """``(tr, tf, pw, per, tend)`` [s] of a PULSE relative to its delay: ngspice 39's
    defaults for omitted or zero fields (``tr = tf = tstep``, ``pw = per = tstop``) and
    the end of the train, ``np·per`` for ``np > 0``, else ``inf``."""
    per = w.per or tstop
    return (w.tr or tstep, w.tf or tstep, w.pw or tstop, per,
            w.np * per if w.np is not None and w.np > 0 else math.inf)


def _pulse(w: Pulse, t: np.ndarray, tstep: float, tstop: float) -> np.ndarray:
    tr, tf, pw, per, tend = pulse_times(w, tstep, tstop)
    tau = t - w.td
    # the order of ngspice 39's tests (vsrcload.c) decides the value where negative
    # fields make the intervals overlap; it wraps only once time − td exceeds PER, so
    # t = td + PER is still the end of the first period (the value from the left)
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(tau > per, tau - per * np.floor(tau / per), tau)
        rise = w.v1 + (w.v2 - w.v1) * tau / tr
        fall = w.v2 + (w.v1 - w.v2) * (tau - (tr + pw)) / tf
    v = np.where((tau <= 0) | (tau >= tr + pw + tf), w.v1,
                 np.where((tau >= tr) & (tau <= tr + pw), w.v2,
                          np.where((tau > 0) & (tau < tr), rise, fall)))
    return np.where(t - w.td > tend, w.v1, v)


def _pulse_breakpoints(w: Pulse, tstep: float, tstop: float) -> np.ndarray:
    """Corners of a PULSE in [0, tstop], and just after each jump a second point.

    Fields that overlap (``tr + pw + tf > per``, negative ``tr``/``tf``/``pw``) or a
    fractional ``np`` make the waveform jump.  The sample at a jump is ngspice's value
    there (from the left in the first period, where ngspice has not wrapped yet, from
    the right after), and a point ``JUMP_GAP·tstep`` to the other side carries the other
    limit, so the linear hold between the two stands for the jump.
    """
    tr, tf, pw, per, tend = pulse_times(w, tstep, tstop)
    if per <= 0:  # ngspice's wrap then leaves time − td <= 0: v1 throughout
        return np.zeros(0)
    first = max(math.floor(-w.td / per) - 1, 0)
    last = math.floor((min(tstop - w.td, tend)) / per) + 1 if tstop > w.td else 0
    starts = w.td + per * np.arange(first, max(last, first) + 1)
    corners = (starts[:, None] + np.array([0.0, tr, tr + pw, tr + pw + tf])[None, :]).ravel()
    b = np.concatenate([corners, [w.td + tend] if math.isfinite(tend) else []])
    gap = JUMP_GAP * tstep
    # a corner that rounding puts a hair past tstop still needs its other side
    b = np.unique(b[(b >= -gap) & (b <= tstop + gap)])
    before, at, after = (_pulse(w, b + d, tstep, tstop) for d in (-gap, 0.0, gap))
    # a ramp moves by |v2 − v1|·gap/min(tr, tf) over the gap, less than a jump unless it
    # is shorter than gap/JUMP_SIZE; then the extra sample is merely an exact extra point
    size = JUMP_SIZE * abs(w.v2 - w.v1)
    extra = [(b - gap)[(np.abs(at - before) > size) & (b - gap > 0) & (b - gap < tstop)],
             (b + gap)[(np.abs(after - at) > size) & (b + gap > 0) & (b + gap < tstop)]]
    return np.sort(np.concatenate([b[(b >= 0) & (b <= tstop)]] + extra))


def trnoise(w: TrNoise, t: np.ndarray, rng: np.random.Generator, tstep: float = 0.0,
            tstop: float | None = None) -> np.ndarray:
    """A TRNOISE realisation (:func:`analog.trnoise.trnoise_path` over ``[0, tstop]``,
    default the last of ``t``) at times ``t`` [s].

    The white term alone has one-sided PSD ≈ ``2·na²·nt`` well below ``1/nt``
    (two-sided ``na²·nt·sinc⁴(f·nt)``).
    """
    if len(t) == 0:
        return np.zeros(t.shape)
    span = max(t[-1], tstop or 0.0)
    return trnoise_path(w, tstep, span, rng)(t)


def sin_freq(w: Sin, tstop: float) -> float:
    """SIN frequency [Hz]: omitted or 0 means ``1/tstop`` (ngspice 39)."""
    return w.freq if w.freq else 1.0 / tstop


def exp_times(w: Exp, tstep: float) -> tuple[float, float, float, float]:
    """``(td1, tau1, td2, tau2)`` [s] of an EXP waveform; omitted or zero fields take
    ngspice 39's defaults (``tstep``, ``tstep``, ``td1 + tstep``, ``tstep``)."""
    td1 = w.td1 or tstep
    return td1, w.tau1 or tstep, w.td2 or td1 + tstep, w.tau2 or tstep


@dataclass(frozen=True)
class Piece:
    """One piece of a waveform's exponential part: ``Σ_q c_q e^{σ_q (t − start)}`` for
    ``start ≤ t < stop`` [s]; ``sigma`` [1/s] and ``c`` [V or A] are complex and
    closed under conjugation, so the sum is real."""

    start: float
    stop: float
    c: tuple[complex, ...]
    sigma: tuple[complex, ...]


def exponential_pieces(src: Source, tstep: float, tstop: float) -> tuple[float, tuple[Piece, ...]] | None:
    """Split a SIN or EXP waveform into ``offset + Σ pieces`` (``None`` for the others).

    Returns
    -------
    offset : float
        The constant part [V or A].
    pieces : tuple of Piece
        Consecutive pieces from ``-inf`` on, each a sum of exponentials.
    """
    w = src.waveform
    if isinstance(w, Sin):
        before = w.va * math.sin(math.radians(w.phase))
        # va·e^{−θτ}·sin(ωτ + φ) = Re(c e^{στ}) with c = −j·va·e^{jφ}, σ = −θ + jω
        c = -1j * w.va * complex(math.cos(math.radians(w.phase)), math.sin(math.radians(w.phase)))
        sigma = complex(-w.theta, 2 * math.pi * sin_freq(w, tstop))
        return w.vo, (Piece(-math.inf, w.td, (complex(before),), (0j,)),
                      Piece(w.td, math.inf, (c / 2, c.conjugate() / 2), (sigma, sigma.conjugate())))
    if isinstance(w, (Sffm, Am)):
        return modulated_pieces(w, tstep, tstop)
    if isinstance(w, Exp):
        td1, tau1, td2, tau2 = exp_times(w, tstep)
        dv = w.v2 - w.v1
        mid = max(td1, td2)
        pieces = [Piece(-math.inf, td1, (0j,), (0j,))]
        if mid > td1:  # the rising edge alone
            pieces.append(Piece(td1, mid, (complex(dv), complex(-dv)), (0j, complex(-1 / tau1))))
        # both edges: dv·(e^{−(t−td2)/τ2} − e^{−(t−td1)/τ1}), written from t0 = mid
        pieces.append(Piece(mid, math.inf,
                            (complex(dv * math.exp(-(mid - td2) / tau2)),
                             complex(-dv * math.exp(-(mid - td1) / tau1))),
                            (complex(-1 / tau2), complex(-1 / tau1))))
        return w.v1, tuple(pieces)
    return None


def breakpoints(src: Source, tstep: float, tstop: float) -> np.ndarray:
    """Times [s] in [0, tstop] where the waveform's slope jumps (PULSE corners,
    PWL points, TRNOISE sample times) or its exponential form changes (SIN's and
    AM's delay, EXP's two edges)."""
    w = src.waveform
    if isinstance(w, Sin):
        return np.array([w.td]) if 0 < w.td < tstop else np.zeros(0)
    if isinstance(w, Exp):
        td1, _, td2, _ = exp_times(w, tstep)
        return np.array([b for b in (td1, max(td1, td2)) if 0 < b < tstop])
    if isinstance(w, Am):
        return np.array([b for b in {w.td, am_start(w, tstep, tstop)} if 0 < b < tstop])
    if isinstance(w, Pwl):
        return pwl_breakpoints(w, tstep, tstop)
    if isinstance(w, TrNoise):  # the samples; RTS switches depend on the realisation
        return w.nt * np.arange(int(np.floor(tstop / w.nt)) + 1) if w.nt > 0 else np.zeros(0)
    if isinstance(w, Pulse):
        return _pulse_breakpoints(w, tstep, tstop)
    return np.zeros(0)


@dataclass(frozen=True, eq=False)
class ExpTerms:
    """The exponential parts of a set of inputs on a time grid ``t`` (K,).

    Term ``q`` belongs to input ``inputs[q]`` and, on the grid interval that
    starts at ``t[k]``, contributes ``amp[q, k]·e^{sigma[q]·(t − t[k])}``
    (``amp`` is zero where the term's piece does not hold).
    """

    inputs: np.ndarray   # (Q,) int
    sigma: np.ndarray    # (Q,) complex [1/s]
    amp: np.ndarray      # (Q, K) complex

    def subset(self, inputs: np.ndarray) -> "ExpTerms":
        """The terms of ``inputs`` (indices into the full input list), renumbered."""
        where = {int(j): n for n, j in enumerate(inputs)}
        keep = np.array([int(j) in where for j in self.inputs], dtype=bool)
        return ExpTerms(np.array([where[int(j)] for j in self.inputs[keep]], dtype=int),
                        self.sigma[keep], self.amp[keep])

    def at_fraction(self, h: np.ndarray, frac: float, m: int) -> np.ndarray:
        """The exponential parts at ``t[k] + frac·h[k]`` inside each interval, (K − 1, m)."""
        out = np.zeros((len(h), m))
        for q, j in enumerate(self.inputs):
            out[:, j] += (self.amp[q, :-1] * np.exp(self.sigma[q] * frac * h)).real
        return out

    def left_derivative(self, order: int, m: int, h: np.ndarray) -> np.ndarray:
        """The ``order``-th derivative at each sample as the limit from the left (the end of
        the interval before it, steps ``h``); zero at the first sample (at rest before it)."""
        out = np.zeros((self.amp.shape[1], m))
        for q, j in enumerate(self.inputs):
            out[1:, j] += (self.amp[q, :-1] * np.exp(self.sigma[q] * h)
                           * self.sigma[q] ** order).real
        return out

    def values(self, m: int) -> np.ndarray:
        """The exponential parts at the samples ``t``, shape (K, m)."""
        out = np.zeros((self.amp.shape[1], m))
        for q, j in enumerate(self.inputs):
            out[:, j] += self.amp[q].real
        return out


def exponential_terms(sources: list[Source], t: np.ndarray, tstep: float,
                      tstop: float) -> ExpTerms | None:
    """:class:`ExpTerms` of the SIN/EXP sources among ``sources`` on the grid ``t`` [s],
    ``None`` when there are none.  Pieces must start on grid points (see
    :func:`breakpoints`)."""
    inputs, sigmas, amps = [], [], []
    tol = 1e-9 * (t[-1] - t[0] if len(t) > 1 else 1.0)
    for j, src in enumerate(sources):
        split = exponential_pieces(src, tstep, tstop)
        if split is None:
            continue
        for piece in split[1]:
            # the piece holds on the intervals that start in [start, stop)
            # (the waveforms are continuous, so a sample on a boundary may take either side)
            on = (t >= piece.start - tol) & (t < piece.stop - tol)
            if not on.any():
                continue
            start = piece.start if math.isfinite(piece.start) else 0.0
            for c, sigma in zip(piece.c, piece.sigma):
                if c == 0:
                    continue
                a = np.zeros(len(t), dtype=complex)
                a[on] = c * np.exp(sigma * (t[on] - start))
                inputs.append(j)
                sigmas.append(sigma)
                amps.append(a)
    if not inputs:
        return None
    return ExpTerms(np.array(inputs, dtype=int), np.array(sigmas, dtype=complex), np.array(amps))


def linear_part(src: Source, t: np.ndarray, tstep: float, tstop: float,
                rng: np.random.Generator) -> np.ndarray:
    """The part of a source that is linear between breakpoints: the whole waveform,
    or the constant offset of SIN and EXP."""
    split = exponential_pieces(src, tstep, tstop)
    if split is None:
        return source_values(src, t, tstep, tstop, rng)
    return np.full(np.shape(t), split[0], dtype=float)


def _sines(terms, offset: float, start: float, before: Piece | None) -> tuple[float, tuple[Piece, ...]]:
    """``offset + Σ A·sin(ω·(t − start) + θ)`` over ``(A, ω, θ)`` from ``start`` on, as
    pieces: ``A·sin(x) = Re(c·e^{jx})`` with ``c = −j·A``, split into conjugate halves."""
    cs, sigmas = [], []
    for a, omega, theta in terms:
        c = -1j * a * complex(math.cos(theta), math.sin(theta))
        cs += [c / 2, c.conjugate() / 2]
        sigmas += [complex(0.0, omega), complex(0.0, -omega)]
    after = Piece(start, math.inf, tuple(cs), tuple(sigmas))
    return offset, (after,) if before is None else (before, after)


#: Bessel terms of SFFM are kept while ``(|mdi|/2)^n / n!`` (a bound of ``|J_n(mdi)|``
#: for ``n > |mdi|``) is above this: below it they are under a double's rounding.
_BESSEL_TAIL = 1e-18


def am_start(w: Am, tstep: float, tstop: float) -> float:
    """Where AM's sines start [s]: ``td``, or ``JUMP_GAP·tstep`` after it when the value
    jumps there (``phasec`` ≠ 0): ngspice 39 gives 0 at ``td`` itself (``τ ≤ 0``), and
    the hold from ``td`` to the start stands for the jump, as for PULSE."""
    phi = math.radians(w.phasec)
    jump = w.va * (w.vo + math.sin(phi)) * math.sin(phi)
    return w.td + JUMP_GAP * tstep if abs(jump) > JUMP_SIZE * abs(w.va) else w.td


def modulated_pieces(w: Sffm | Am, tstep: float, tstop: float) -> tuple[float, tuple[Piece, ...]]:
    """SFFM and AM as sums of exponentials (see :func:`exponential_pieces`).

    AM is a product of two sines: three sines, at ``fc`` and ``fc ± mf``.  SFFM is
    expanded by Jacobi–Anger, ``sin(a + m·sin b) = Σ_n J_n(m)·sin(a + n·b)``, cut where
    the Bessel factors fall below a double's rounding, so the sum is the waveform to
    machine precision.
    """
    if isinstance(w, Am):
        mf, phi = 2 * math.pi * (w.mf or 1.0 / tstop), math.radians(w.phasec)
        fc = 2 * math.pi * w.fc
        # va·(vo + sin(mτ + φ))·sin(cτ + φ)
        #   = va·vo·sin(cτ + φ) + va/2·cos((c − m)τ) − va/2·cos((c + m)τ + 2φ)
        terms = [(w.va * w.vo, fc, phi), (w.va / 2, fc - mf, math.pi / 2),
                 (-w.va / 2, fc + mf, 2 * phi + math.pi / 2)]
        start = am_start(w, tstep, tstop)
        # the sines are written from td; a start after it shifts their phases
        terms = [(a, om, th + om * (start - w.td)) for a, om, th in terms]
        return _sines(terms, 0.0, start, Piece(-math.inf, start, (0j,), (0j,)))
    from scipy.special import jv

    fc, fs = 2 * math.pi * (w.fc or 1.0 / tstop), 2 * math.pi * (w.fs or 1.0 / tstop)
    m, phc, phs = w.mdi, math.radians(w.phasec), math.radians(w.phases)
    n, bound = math.floor(abs(m)) + 1, 1.0
    while True:  # the first n > |m| whose tail bound is negligible
        bound = (abs(m) / 2) ** n / math.factorial(n)
        if bound < _BESSEL_TAIL or m == 0:
            break
        n += 1
    orders = range(-n, n + 1) if m else range(1)
    # the Bessel factors themselves decide which orders count (fewer than the bound keeps)
    terms = [(w.va * float(j), fc + k * fs, phc + k * phs) for k in orders
             if abs(j := jv(k, m)) > _BESSEL_TAIL]
    return _sines(terms, w.vo, 0.0, None)


def pwl_breakpoints(w: Pwl, tstep: float, tstop: float) -> np.ndarray:
    """Corners of a PWL in [0, tstop]: its points shifted by ``td`` and, with ``r``, the
    repeated ones; where a repeat jumps (the table's ends differ) a point ``JUMP_GAP·tstep``
    before the jump carries the left limit (as for PULSE)."""
    times = np.asarray(w.times) + w.td
    if w.r is None:
        return times
    period = w.period
    tail = np.asarray(w.times)[list(w.times).index(w.r):] + w.td   # [r, t_last] delayed
    k = np.arange(1, max(int(math.ceil((tstop - tail[0]) / period)), 0) + 1)
    rep = (tail[None, :-1] + period * k[:, None]).ravel()
    b = np.concatenate([times, rep])
    b = np.unique(b[(b >= 0) & (b <= tstop)])
    if w.values[-1] != w.values[list(w.times).index(w.r)]:
        jumps = tail[-1] + period * np.arange(0, len(k) + 1)
        gap = JUMP_GAP * tstep
        b = np.union1d(b, (jumps - gap)[(jumps - gap > 0) & (jumps - gap < tstop)])
    return b
