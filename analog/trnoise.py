"""TRNOISE realisations: white, 1/f and random-telegraph terms, as ngspice 39 makes them.

ngspice 39 (``src/frontend/trannoise/1-f-code.c``, ``vsrcload.c``, ``vsrcacct.c``):

* Samples ``s_k`` at ``t = k·nt`` are joined linearly.  ``s_k = na·g_k + x_k − x_0``
  with ``g_k`` standard Gaussian and ``x`` the 1/f sequence; subtracting ``x_0`` makes
  the 1/f term start at zero.
* The 1/f sequence is Kasdin's (Proc. IEEE 83(5), 1995): white Gaussian ``w_k`` of RMS
  ``namp`` filtered by ``h_0 = 1``, ``h_k = h_{k−1}·(nalpha/2 + k − 1)/k``, as one
  *circular* convolution of length ``N`` (the FFT product, no zero padding), ``N`` the
  smallest power of two ``≥ floor(tstop/nt) + 10`` (ngspice built without FFTW, as the
  ngspice 39 here is: it reports "N 1/f noise values in time domain created").  Its
  one-sided PSD is ``2·namp²·nt·(2 sin(π f nt))^(−nalpha)``.
* The random telegraph signal is 0 from t = 0 until the first capture, an exponential
  time of mean ``rtscapt`` later; then ``rtsam`` until the emission, an exponential time
  of mean ``rtsemt`` after the capture, and so on.  At a capture time the value is
  ``rtsam`` already, at an emission time still ``rtsam``.  ngspice breaks at every
  switch.

ngspice draws from its own generators, seeded from the process id: no run repeats
another, except its RTS times under ``.options seed=N`` (checked live).  Here every term
comes from one explicit ``numpy.random.Generator``: the white samples first (so a white
source's realisation does not depend on the other terms), then the 1/f sequence's
``N`` Gaussians, then the RTS times in (capture, emission) pairs.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from circuits.elements import Source, TrNoise

from .defaults import JUMP_GAP
from .errors import AnalysisError

#: More RTS switches than this in one run are refused (each one is a breakpoint).
MAX_RTS_SWITCHES = 10_000_000


@dataclass(frozen=True, eq=False)
class NoisePath:
    """One realisation of a TRNOISE source over ``[0, tstop]``: linear between ``times``
    [s] through ``values`` [V or A]; ``switches`` [s] are the RTS switch times
    (captures and emissions alternately), where ngspice breaks."""

    times: np.ndarray
    values: np.ndarray
    switches: np.ndarray

    def __call__(self, t):
        """The source's value at ``t`` [s] (a float or an ndarray)."""
        return np.interp(t, self.times, self.values)


def fft_length(w: TrNoise, tstop: float) -> int:
    """ngspice 39's length of the 1/f sequence: the smallest power of two at least
    ``floor(tstop/nt) + 10``."""
    need = int(tstop / w.nt) + 10
    return 1 << max(need - 1, 0).bit_length()


def kasdin(alpha: float, n: int) -> np.ndarray:
    """Kasdin's 1/f^alpha filter coefficients ``h_0 … h_{n−1}``: ``h_0 = 1``,
    ``h_k = h_{k−1}·(alpha/2 + k − 1)/k``."""
    k = np.arange(1, n, dtype=float)
    return np.concatenate([[1.0], np.cumprod((alpha / 2 + k - 1) / k)])


def one_over_f(w: TrNoise, tstop: float, rng: np.random.Generator) -> np.ndarray:
    """The 1/f term at the samples ``k·nt``, ``k = 0 … N − 1`` [V or A], zero at k = 0."""
    n = fft_length(w, tstop)
    white = w.namp * rng.standard_normal(n)
    x = np.fft.irfft(np.fft.rfft(kasdin(w.nalpha, n)) * np.fft.rfft(white), n)
    return x - x[0]


def telegraph_switches(w: TrNoise, tstop: float, rng: np.random.Generator) -> np.ndarray:
    """RTS switch times [s], capture first, through the first one after ``tstop``."""
    if w.rtscapt <= 0 or w.rtsemt <= 0:
        raise AnalysisError("TRNOISE: the RTS capture and emission times must be > 0 s")
    mean = w.rtscapt + w.rtsemt
    if 2 * tstop / mean > MAX_RTS_SWITCHES:
        raise AnalysisError(f"TRNOISE: about {2 * tstop / mean:.3g} RTS switches in {tstop:g} s "
                            f"(more than {MAX_RTS_SWITCHES}); raise rtscapt or rtsemt")
    batch = int(1.2 * tstop / mean) + 16
    out, end = [], 0.0
    while end <= tstop:  # whole (capture, emission) pairs, in the generator's order
        dwell = rng.standard_exponential((batch, 2)) * [w.rtscapt, w.rtsemt]
        out.append(end + np.cumsum(dwell.ravel()))
        end = out[-1][-1]
    s = np.concatenate(out)
    return s[:np.searchsorted(s, tstop, side="right") + 1]


def _telegraph_knots(w: TrNoise, s: np.ndarray, gap: float) -> tuple[np.ndarray, np.ndarray]:
    """Knots of the RTS step function for a linear join: each capture ``c`` as
    ``(c − gap, 0), (c, rtsam)``, each emission ``e`` as ``(e, rtsam), (e + gap, 0)``."""
    c, e = s[0::2], s[1::2]
    kt = np.concatenate([c - gap, c, e, e + gap])
    kv = np.concatenate([np.zeros(len(c)), np.full(len(c) + len(e), w.rtsam), np.zeros(len(e))])
    order = np.argsort(kt, kind="stable")
    kt, kv = kt[order], kv[order]
    # a dwell shorter than the gap (probability ~gap/mean) would fold the knots back
    keep = np.concatenate([[True], np.diff(kt) > 0])
    return kt[keep], kv[keep]


def trnoise_path(w: TrNoise, tstep: float, tstop: float, rng: np.random.Generator) -> NoisePath:
    """One realisation of ``w`` over ``[0, tstop]`` from ``rng``.

    Parameters
    ----------
    w : TrNoise
        The waveform.
    tstep, tstop : float
        The transient's step and stop time [s]; an RTS jump is joined over
        ``JUMP_GAP·tstep`` (as a PULSE's jump).
    rng : numpy.random.Generator
        Consumed in the order white, 1/f, RTS.
    """
    if w.nt > 0:
        n = int(np.ceil(tstop / w.nt)) + 2
        times = w.nt * np.arange(n)
        values = w.na * rng.standard_normal(n) if w.na != 0 else np.zeros(n)
        if w.colored:
            values = values + one_over_f(w, tstop, rng)[:n]
    else:  # RTS alone (ngspice: nt = 0 means no white or 1/f samples)
        times, values = np.zeros(1), np.zeros(1)
    if not w.telegraph:
        return NoisePath(times, values, np.zeros(0))
    s = telegraph_switches(w, tstop, rng)
    kt, kv = _telegraph_knots(w, s, JUMP_GAP * (tstep if tstep > 0 else w.rtscapt))
    t = np.union1d(times, kt)
    level = np.interp(t, kt, kv, left=0.0, right=kv[-1]) if len(kt) else np.zeros(len(t))
    return NoisePath(t, np.interp(t, times, values) + level, s)


def noise_paths(sources: list[Source], tstep: float, tstop: float,
                rng: np.random.Generator) -> dict[int, NoisePath]:
    """The realisation of every TRNOISE source (by index into ``sources``), each from its
    own child of ``rng`` (spawned in order), so one source's terms do not shift another's;
    the source's DC value is added (as ngspice 39 does for TRNOISE, checked live)."""
    out = {}
    for j, s in enumerate(sources):
        if isinstance(s.waveform, TrNoise):
            p = trnoise_path(s.waveform, tstep, tstop, rng.spawn(1)[0])
            out[j] = NoisePath(p.times, p.values + (s.dc or 0.0), p.switches)
    return out
