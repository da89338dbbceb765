"""``.four freq out ...``: Fourier series of transient outputs over their last period,
as ngspice 39 computes it (``src/frontend/fourier.c``).

The last period ``[tstop - 1/freq, tstop)`` is sampled on ``fourgridsize`` (200) equally
spaced times by linear interpolation (polydegree 1), and the first ``nfreqs`` (10)
harmonics, the DC term included, are the discrete sums over those samples. Phases are in
degrees relative to a sine (a sine source has phase 0); normalised values are relative to
the fundamental; THD [%] is the root sum of squares of the normalised harmonics
2..nfreqs-1.

``.options nfreqs=n fourgridsize=m`` change both, as ngspice's front-end variables of the
same names: the value truncated to an integer, one below 1 meaning the default (checked
live: ``nfreqs=3.7`` gives 3 harmonics, ``nfreqs=0`` 10, ``fourgridsize=64.6`` 64).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: ngspice 39's defaults (front-end variables nfreqs, fourgridsize, polydegree).
NFREQS = 10
GRID = 200
#: Most harmonics × grid points one table may take (its time is their product).
MAX_WORK = 10 ** 9


@dataclass(frozen=True)
class Fourier:
    """The table ngspice prints for one output.

    Attributes
    ----------
    name : str
        The output (``v(out)``).
    freq : ndarray (nfreqs,)
        Harmonic frequencies [Hz] (0 for the DC term).
    magnitude : ndarray
        Amplitudes [V or A] (the DC term: the mean).
    phase : ndarray
        Phases [degrees] relative to sine.
    norm_magnitude, norm_phase : ndarray
        Relative to the fundamental (1 and 0 at harmonic 1; 0 for DC).
    thd : float
        Total harmonic distortion [%].
    grid : int
        The number of equally spaced samples of the last period (``fourgridsize``).
    """

    name: str
    freq: np.ndarray
    magnitude: np.ndarray
    phase: np.ndarray
    norm_magnitude: np.ndarray
    norm_phase: np.ndarray
    thd: float
    grid: int = GRID

    def table(self) -> str:
        """The lines ngspice 39 prints (its ``%g`` numbers, 11-character columns)."""
        def pnum(v: float) -> str:
            return f"{v:.5g}" if v < 0 else f"{v:.6g}"
        lines = [f"Fourier analysis for {self.name}:",
                 f"  No. Harmonics: {len(self.freq)}, THD: {self.thd:g} %, Gridsize: {self.grid}, "
                 "Interpolation Degree: 1", "",
                 "Harmonic " + " ".join(f"{h:<11s}" for h in (
                     "Frequency", "Magnitude", "Phase", "Norm. Mag", "Norm. Phase")),
                 "-------- " + " ".join(f"{h:<11s}" for h in (
                     "---------", "---------", "-----", "---------", "-----------"))]
        for k in range(len(self.freq)):
            cols = (self.freq[k], self.magnitude[k], self.phase[k], self.norm_magnitude[k],
                    self.norm_phase[k])
            lines.append(f" {k:<4d}    " + " ".join(f"{pnum(v):<11s}" for v in cols))
        return "\n".join(lines) + "\n"


def fourier(name: str, time: np.ndarray, values: np.ndarray, freq: float,
            nfreqs: int = NFREQS, grid: int = GRID) -> Fourier:
    """Fourier series of ``values`` over the last period ``1/freq`` [s] of ``time``.

    Raises
    ------
    ValueError
        When the run is shorter than one period (ngspice: "wavelength longer than
        time span").
    """
    t0, t1 = float(time[0]), float(time[-1])
    period = 1.0 / freq
    if t1 - t0 < period:
        raise ValueError(f".four {freq:g}: the period {period:g} s is longer than the "
                         f"transient's output span {t1 - t0:g} s (raise tstop)")
    start = t1 - period if t1 - t0 > period else t0
    ts = start + np.arange(grid) * ((t1 - start) / grid)
    data = np.interp(ts, time, values)
    i = np.arange(grid)
    s = np.empty(nfreqs)
    c = np.empty(nfreqs)
    for k in range(nfreqs):  # one harmonic at a time: memory O(grid) for any nfreqs
        arg = 2.0 * np.pi * k * i / grid
        s[k] = (data * np.sin(arg)).sum() * 2.0 / grid
        c[k] = (data * np.cos(arg)).sum() * 2.0 / grid
    mag = np.hypot(s, c)
    phase = np.degrees(np.arctan2(c, s))
    mag[0], phase[0] = c[0] / 2.0, 0.0
    freqs = np.arange(nfreqs) * freq
    nmag = np.zeros(nfreqs)
    nphase = np.zeros(nfreqs)
    if nfreqs > 1:
        nmag[1:] = mag[1:] / mag[1]
        nphase[1:] = phase[1:] - phase[1]
    thd = 100.0 * float(np.sqrt(np.sum(nmag[2:] ** 2)))
    return Fourier(name, freqs.astype(float), mag, phase, nmag, nphase, thd, grid)


def four_options(netlist) -> tuple[int, int]:
    """``(nfreqs, fourgridsize)`` of the netlist's ``.options``, read as ngspice reads
    its variables: truncated to an integer, a value below 1 (or none) the default."""
    def read(name: str, default: int) -> int:
        value = netlist.option(name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return default
        return int(value) if value >= 1 else default
    return read("nfreqs", NFREQS), read("fourgridsize", GRID)


def run_fours(netlist, time: np.ndarray, vector, rows: list, out=None) -> list[Fourier]:
    """Every ``.four`` card after a transient: printed as ngspice, rows for the CSV."""
    import sys

    from .measure import resolver
    out = out or sys.stdout
    params = {p.name: p.value for p in netlist.params}
    resolve = resolver("tran", vector, params)
    nfreqs, grid = four_options(netlist)
    degree = netlist.option("polydegree")
    if isinstance(degree, float) and degree != 1:  # ngspice: another interpolation (0: none)
        print(f"warning: .four: .options polydegree={degree:g} is not supported; the last "
              "period is interpolated linearly (polydegree 1)", file=sys.stderr)
    if nfreqs * grid > MAX_WORK:
        print(f"Error: .four: .options nfreqs={nfreqs} × fourgridsize={grid} is above "
              f"{MAX_WORK:.0e} (lower them)", file=sys.stderr)
        return []
    done = []
    for spec in netlist.fours:
        for text in spec.outputs:
            try:
                f = fourier(text.lower(), time, resolve(text), spec.freq, nfreqs, grid)
            except ValueError as exc:
                print(f"Error: {exc}", file=sys.stderr)
                continue
            print(f.table(), file=out)
            for k in range(len(f.freq)):
                rows.append((f.name, k, f.freq[k], f.magnitude[k], f.phase[k],
                             f.norm_magnitude[k], f.norm_phase[k], f.thd))
            done.append(f)
    return done


def four_csv(rows: list) -> bytes:
    """``output,harmonic,freq,magnitude,phase_deg,norm_magnitude,norm_phase_deg,thd_percent``."""
    import csv
    import io
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(["output", "harmonic", "freq", "magnitude", "phase_deg", "norm_magnitude",
                "norm_phase_deg", "thd_percent"])
    for name, k, *vals in rows:
        w.writerow([name, k, *(f"{v:.17g}" for v in vals)])
    return buf.getvalue().encode()
