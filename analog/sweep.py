"""Frequency grids of ``.ac`` and ``.noise`` sweeps, as ngspice 39 builds them.

The rules were read off ngspice 39 itself (``ngspice -b`` on sweeps whose spans are not
whole decades or octaves, at and just beside the boundaries; tests/test_sweep_ngspice.py
repeats the comparison live):

* ``.ac dec N f1 f2``: ``S = ⌊N·log10(f2/f1)⌋`` steps, *stretched* so that the last point
  is ``f2`` (to rounding): ``f1·(f2/f1)^(k/S)``, ``k = 0 … S`` (``.ac dec 10 1 35`` gives 16
  points with ratio 35^(1/15), ending at 35 Hz).  ``S = 0`` (a span shorter than one step): ngspice
  computes no point, so it is refused here.
* ``.ac oct N`` and ``.noise dec|oct N``: ``f1·r^k`` with ``r = 10^(1/N)`` or ``2^(1/N)``,
  as long as ``f ≤ f2 + r·f2·reltol`` (``reltol`` of ``.options``, 1e-3 by default): the
  step is not stretched, and a point just beyond ``f2`` counts (``.ac oct 4 1 7.9905``
  ends at 8 Hz, ``.ac oct 4 1 7.99`` at 6.73 Hz).
* ``lin N f1 f2``: N points from ``f1`` to ``f2`` inclusive (``.ac lin 2``: one point, see
  below).

The points are generated as ngspice's frequency loop (``acan.c``, ``noisean.c``) generates
them, operation for operation, so that they are bit-identical to its rawfile's: the ratio
``exp(log(f2/f1)/S)`` (``exp(log(10)/N)``, ``exp(log(2)/N)`` unstretched), each point the
previous one times the ratio (``lin``: plus ``(f2 - f1)/(N - 1)``), while
``f ≤ f2 + tol`` with ``tol = ratio·f2·reltol`` (``lin``: ``step·reltol``).  The product
accumulates rounding, so ngspice's "1 kHz" of ``.ac dec 10 1 1k`` is ``1000.0000000000036``
and a ``.meas`` FROM/TO window at 1 kHz includes or excludes it as ngspice does.  (A number
ngspice itself reads off by one ulp, e.g. ``3.3`` as ``33·10⁻¹ = 3.3000000000000003``,
still starts its sweep one ulp away: the reading of numbers is the lexer's.)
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
        if analysis == "ac":
            # ngspice 39 (acan.c): a step only when N - 1 > 1, so `.ac lin 2` computes
            # one point (checked live; `.noise lin 2` computes both)
            step = (fstop - fstart) / (points - 1) if points - 1 > 1 else 0.0
        else:
            step = (fstop - fstart) / (points - 1) if points > 1 else 0.0
        if step <= 0.0:
            # one point (or a descending sweep, which only .dc's extension reaches:
            # ngspice's loop would give none)
            return np.linspace(fstart, fstop, points) if step < 0 else np.array([fstart])
        return _accumulate(fstart, step, fstop + step * reltol, points + 2, np.cumsum)
    if sweep == "dec" and analysis == "ac":
        steps = math.floor(abs(math.log10(fstop / fstart)) * points)
        if steps < 1:
            # ngspice 39 divides by zero steps and never leaves its loop
            raise ValueError(f".ac dec {points} {fstart:g} {fstop:g}: the span is shorter than "
                             f"one step (1/{points} decade); ngspice 39 computes no point for it "
                             "(use more points per decade or a wider span)")
        ratio = math.exp(math.log(fstop / fstart) / steps)
    else:
        ratio = math.exp(math.log(10.0 if sweep == "dec" else 2.0) / points)
    limit = fstop + ratio * fstop * reltol
    if not fstart <= limit:
        return np.array([])
    count = math.floor(math.log(limit / fstart) / math.log(ratio)) + 3
    return _accumulate(fstart, ratio, limit, count, np.cumprod)


def _accumulate(first: float, step: float, limit: float, count: int, op) -> np.ndarray:
    """``first``, then each point the previous one ``op`` ``step`` (``np.cumsum`` or
    ``np.cumprod``: a sequential left-to-right accumulation, the same rounding as C's
    ``f += step`` / ``f *= step``), up to the last one ``≤ limit``; ``count`` is a
    safe overestimate (one more round if it was not)."""
    while True:
        seq = np.full(count, step)
        seq[0] = first
        out = op(seq)
        keep = int(np.searchsorted(out, limit, side="right"))
        if keep < count:
            return out[:keep]
        count *= 2
