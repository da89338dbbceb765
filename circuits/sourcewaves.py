"""Source waveforms beyond the plain ones: PWL (with ``r=``/``td=``), SFFM, AM and TRNOISE.

Semantics are ngspice 39's (``vsrcload.c``/``isrcload.c``, checked live):

* ``PWL(...) td=D r=R``: the table is read at ``t − D``; before its first point it
  holds the first value.  With ``r=R`` (``R`` one of the table's times, below the last)
  the part ``[R, t_last]`` repeats for ever after ``t_last``, with period
  ``t_last − R``; at a repeat boundary the value is the one at ``R`` (the right side
  of a jump, when the two ends differ).
* ``SFFM(VO VA FC MDI FS PHASEC PHASES)``:
  ``VO + VA·sin(2π·FC·t + PHASEC + MDI·sin(2π·FS·t + PHASES))``.
* ``AM(VA VO MF FC TD PHASEM PHASEC)``: 0 until ``TD``, then
  ``VA·(VO + sin(2π·MF·τ + φ))·sin(2π·FC·τ + φ)`` with ``τ = t − TD``.

Frequencies that are omitted or zero (``FC``, ``FS`` of SFFM; ``MF`` of AM) mean
``1/tstop``; AM's omitted ``FC`` is 0.  Phases are in degrees.

``TRNOISE(NA NT NALPHA NAMP RTSAM RTSCAPT RTSEMT)`` is white, 1/f and random-telegraph
noise; its realisation is made in :mod:`analog.trnoise`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar


@dataclass(frozen=True)
class Pwl:
    """Piecewise-linear waveform: ``PWL(t1 v1 t2 v2 ...) [td=D] [r=R]`` or ``PWL file=name``.

    ``times`` strictly increase [s]; the value is held before the first point and,
    without ``r``, after the last.  ``td`` [s] delays the table; ``r`` [s] (one of
    ``times``, below the last) repeats its tail.  ``file`` is the resolved path
    when read from a file.
    """

    times: tuple[float, ...]
    values: tuple[float, ...]
    file: str | None = None
    td: float = 0.0
    r: float | None = None

    keyword: ClassVar[str] = "pwl"

    @property
    def period(self) -> float | None:
        """The repeat period ``t_last − r`` [s], ``None`` without ``r``."""
        return None if self.r is None else self.times[-1] - self.r


def pwl_values(w: Pwl, t):
    """Values of ``w`` at times ``t`` [s] (a float or an ndarray)."""
    import numpy as np

    tau = np.asarray(t, dtype=float) - w.td
    if w.r is not None:
        # ngspice 39 walks the repeats: from t_last on (t_last itself gives the value at r,
    # the right side of a jump), time − k·period falls in [r, t_last)
        phase = np.mod(tau - w.r, w.period)
        # ngspice matches a repeat boundary within 3 ulps (AlmostEqualUlps): there it is r
        phase = np.where(w.period - phase <= 4 * np.spacing(np.abs(tau)), 0.0, phase)
        folded = w.r + phase
        tau = np.where(tau >= w.times[-1], folded, tau)
    return np.interp(tau, w.times, w.values)


@dataclass(frozen=True)
class Sffm:
    """``SFFM(vo va [fc [mdi [fs [phasec [phases]]]]])``: single-frequency FM.

    Offset and amplitude [V or A], carrier ``fc`` [Hz], modulation index ``mdi``,
    signal ``fs`` [Hz], phases [deg]; ``fc``/``fs`` omitted or 0 mean ``1/tstop``.
    """

    vo: float
    va: float
    fc: float | None = None
    mdi: float = 0.0
    fs: float | None = None
    phasec: float = 0.0
    phases: float = 0.0

    keyword: ClassVar[str] = "sffm"
    fields: ClassVar[tuple[str, ...]] = ("vo", "va", "fc", "mdi", "fs", "phasec", "phases")
    required: ClassVar[int] = 2


@dataclass(frozen=True)
class Am:
    """``AM(va vo [mf [fc [td [phasem [phasec]]]]])``: amplitude modulation.

    Amplitude [V or A], offset (of the modulating sine, relative), modulating
    ``mf`` [Hz] (omitted or 0: ``1/tstop``), carrier ``fc`` [Hz] (omitted: 0), delay
    ``td`` [s].  ngspice 39 applies ``phasec`` [deg] to *both* sines and ignores
    ``phasem`` (checked live); it is kept here to write the card back.
    """

    va: float
    vo: float
    mf: float | None = None
    fc: float = 0.0
    td: float = 0.0
    phasem: float = 0.0
    phasec: float = 0.0

    keyword: ClassVar[str] = "am"
    fields: ClassVar[tuple[str, ...]] = ("va", "vo", "mf", "fc", "td", "phasem", "phasec")
    required: ClassVar[int] = 2


def modulated_values(w: Sffm | Am, t, tstop: float):
    """Values of an SFFM or AM waveform at times ``t`` [s] (float or ndarray);
    ``tstop`` [s] supplies the default frequencies (``1/tstop``)."""
    import numpy as np

    t = np.asarray(t, dtype=float)
    if isinstance(w, Sffm):
        fc, fs = w.fc or 1.0 / tstop, w.fs or 1.0 / tstop
        return w.vo + w.va * np.sin(2 * np.pi * fc * t + np.deg2rad(w.phasec)
                                    + w.mdi * np.sin(2 * np.pi * fs * t + np.deg2rad(w.phases)))
    mf, phi = w.mf or 1.0 / tstop, np.deg2rad(w.phasec)
    tau = t - w.td
    v = w.va * (w.vo + np.sin(2 * np.pi * mf * tau + phi)) * np.sin(2 * np.pi * w.fc * tau + phi)
    return np.where(tau > 0, v, 0.0)


@dataclass(frozen=True)
class TrNoise:
    """ngspice ``TRNOISE(na nt [nalpha [namp [rtsam [rtscapt [rtsemt]]]]])``.

    The sum of three terms (ngspice 39, ``src/frontend/trannoise/1-f-code.c``,
    ``vsrcload.c``), realised from a seeded generator in :mod:`analog.trnoise`:

    * white: Gaussian samples of RMS ``na`` [V or A] every ``nt`` [s], joined linearly
      (one-sided PSD about ``2·na²·nt`` below ``1/(2 nt)``);
    * 1/f: on the same samples, Kasdin's fractional filter of exponent ``nalpha``
      (0 < nalpha < 2) applied to Gaussian samples of RMS ``namp`` [V or A]; zero
      ``nalpha`` or ``namp`` means none;
    * random telegraph: 0 for an exponential time of mean ``rtscapt`` [s], then
      ``rtsam`` [V or A] for an exponential time of mean ``rtsemt`` [s], and so on
      from 0 at t = 0; zero ``rtsam`` means none.
    """

    na: float
    nt: float
    nalpha: float = 0.0
    namp: float = 0.0
    rtsam: float = 0.0
    rtscapt: float = 0.0
    rtsemt: float = 0.0

    keyword: ClassVar[str] = "trnoise"
    fields: ClassVar[tuple[str, ...]] = ("na", "nt", "nalpha", "namp", "rtsam", "rtscapt", "rtsemt")
    required: ClassVar[int] = 2

    @property
    def colored(self) -> bool:
        """Whether the 1/f term is present (ngspice: ``nalpha > 0`` and ``namp > 0``)."""
        return self.nalpha > 0 and self.namp != 0

    @property
    def telegraph(self) -> bool:
        """Whether the random-telegraph term is present (``rtsam`` non-zero)."""
        return self.rtsam != 0


def trnoise_refusal(values: list[float]) -> tuple[int, str] | None:
    """The first TRNOISE field (index into ``values``, the fields in card order) that is
    refused, with the message; ``None`` when all are accepted.

    Refused are the values that abort ngspice 39 (a negative ``nt``, ``rtscapt`` or
    ``rtsemt``: "breakpoint in the past") and those it silently turns into no noise or a
    stuck level (``nt = 0`` with white or 1/f noise, a negative ``namp`` or ``rtsam``,
    ``nalpha`` outside (0, 2) with ``namp`` given, zero RTS times), all checked live; at
    ``nalpha = 2`` every Kasdin coefficient is 1, the circular convolution a constant and
    ngspice's 1/f term (less its first value) zero.
    """
    v = list(values) + [0.0] * (7 - len(values))
    na, nt, nalpha, namp, rtsam, capt, emt = v
    if nt < 0 or (nt == 0 and (na != 0 or (nalpha != 0 and namp != 0))):
        return 1, "TRNOISE: the sample interval nt must be > 0 s (>= 0 with RTS noise alone)"
    if namp < 0:
        return 3, "TRNOISE: the 1/f amplitude namp must be >= 0 (ngspice 39 drops a negative one)"
    if namp != 0 and not 0 < nalpha < 2:
        return 2, "TRNOISE: the 1/f exponent nalpha must be in (0, 2) when namp is given"
    if rtsam < 0:
        return 4, "TRNOISE: the RTS amplitude rtsam must be >= 0 (ngspice 39 drops a negative one)"
    for k, tau in ((5, capt), (6, emt)):
        if rtsam != 0 and tau <= 0:
            name = "capture time rtscapt" if k == 5 else "emission time rtsemt"
            return k, f"TRNOISE: the RTS {name} must be > 0 s when rtsam is given"
    return None
