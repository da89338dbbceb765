"""Frequency grids of ``.ac`` and ``.noise`` sweeps, as ngspice 39 builds them.

The rules were read off ngspice 39 itself (``ngspice -b`` on sweeps whose spans are not
whole decades or octaves, at and just beside the boundaries; tests/test_sweep_ngspice.py
repeats the comparison live):

* ``.ac dec N f1 f2``: ``S = ⌊N·log10(f2/f1)⌋`` steps, *stretched* so that the last point
  is ``f2``: ``f1·(f2/f1)^(k/S)``, ``k = 0 … S`` (``.ac dec 10 1 35`` gives 16 points with
  ratio 35^(1/15), ending at 35 Hz).  ``S = 0`` (a span shorter than one step): ngspice
  computes no point, so it is refused here.
* ``.ac oct N`` and ``.noise dec|oct N``: ``f1·r^k`` with ``r = 10^(1/N)`` or ``2^(1/N)``,
  as long as ``f ≤ f2 + r·f2·reltol`` (``reltol`` of ``.options``, 1e-3 by default): the
  step is not stretched, and a point just beyond ``f2`` counts (``.ac oct 4 1 7.9905``
  ends at 8 Hz, ``.ac oct 4 1 7.99`` at 6.73 Hz).
* ``lin N f1 f2``: N points from ``f1`` to ``f2`` inclusive.
"""
from __future__ import annotations

import math

import numpy as np

from .defaults import RELTOL


def reltol_of(netlist) -> float:
    """The netlist's ``.options reltol`` (ngspice's default when absent or not a number)."""
    value = netlist.option("reltol", RELTOL) if netlist is not None else RELTOL
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) \
        and value > 0 else RELTOL


def sweep_frequencies(sweep: str, points: int, fstart: float, fstop: float,
                      analysis: str = "ac", reltol: float = RELTOL) -> np.ndarray:
    """Frequencies [Hz] of a ``dec``/``oct``/``lin`` sweep (see the module).

    Parameters
    ----------
    sweep : {"dec", "oct", "lin"}
    points : int
        Points per decade or octave, or in total for ``lin``.
    fstart, fstop : float
        [Hz].
    analysis : {"ac", "noise"}
        ``.ac`` stretches a ``dec`` step to end at ``fstop``; ``.noise`` does not.
    reltol : float
        ngspice's ``reltol``: how far past ``fstop`` an unstretched sweep still goes.

    Raises
    ------
    ValueError
        A ``.ac dec`` span shorter than one step (ngspice 39 computes no point).
    """
    if sweep == "lin":
        return np.linspace(fstart, fstop, points) if points > 1 else np.array([fstart])
    if sweep == "dec" and analysis == "ac":
        steps = math.floor(points * math.log10(fstop / fstart))
        if steps < 1:
            raise ValueError(f".ac dec {points} {fstart:g} {fstop:g}: the span is shorter than "
                             f"one step (1/{points} decade); ngspice 39 computes no point for it "
                             "(use more points per decade or a wider span)")
        out = fstart * (fstop / fstart) ** (np.arange(steps + 1) / steps)
        out[-1] = fstop
        return out
    base = 10.0 if sweep == "dec" else 2.0
    ratio = base ** (1.0 / points)
    limit = fstop + ratio * fstop * reltol
    count = math.floor(math.log(limit / fstart) / math.log(ratio)) + 1
    out = fstart * ratio ** np.arange(count + 1)
    return out[out <= limit]  # the floor may be one off either way in floating point
