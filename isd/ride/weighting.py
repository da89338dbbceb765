"""ISO 2631-1:1997 frequency weightings as analogue filters.

Annex A of ISO 2631-1:1997 defines every weighting as a product of second-order
factors of the Laplace variable ``s`` (input: acceleration [m/s²], output:
weighted acceleration [m/s²]; ω = 2πf):

* band limiting (Annex A, "band-limiting" filters), a two-pole Butterworth
  high-pass at f1 and low-pass at f2 (Q1 = Q2 = 1/√2)::

      Hh(s) = s² / (s² + ω1 s/Q1 + ω1²)
      Hl(s) = ω2² / (s² + ω2 s/Q2 + ω2²)

* acceleration–velocity transition (proportional to acceleration below f3,
  to velocity above f4)::

      Ht(s) = (1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²)

* upward step (steepness about 6 dB/octave, proportional to jerk)::

      Hs(s) = (1 + s/(Q5 ω5) + s²/ω5²) / (1 + s/(Q6 ω6) + s²/ω6²) · (ω5/ω6)²

  i.e. gain (f5/f6)² (≈ 1/2 for Wk) below f5 and 1 above f6.

* gain ``K``.  A frequency of ``inf`` removes its factor (Ht or Hs → 1).

The **total** weighting ``H = K·Hh·Hl·Ht·Hs`` is the one whose values ISO
2631-1 tabulates (Table 3 for Wk, Wd, Wf; Table 4 for Wc, We, Wj) and the one
an instrument applies.  ``part="band"`` is the band-limiting filter alone
(Hh·Hl, used for unweighted but band-limited values), ``part="weighting"`` the
frequency weighting without band limitation (K·Ht·Hs).

Parameters: ISO 2631-1:1997 Annex A, table of the parameters of the transfer
functions (the same values are tabulated in ISO 8041:2005).  The standard's
tables of weighting factors are evaluated at the *nominal* one-third-octave
frequencies (1.25, 16, ... Hz, not 10^(x/10)).  The tests check Wk and Wd over
0.1–400 Hz (Table 3) and Wc over 0.5–80 Hz (Table 4) to the printed rounding;
three printed entries disagree: Wk at 1.25 Hz and 16 Hz by one unit of the last
digit, and Wd at 10 Hz, printed 0.212 where the formula (and the 1/f slope
between the neighbouring entries) gives 0.202.  We, Wj and Wf share the code
and the parameter table but have no tabulated check here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal, Mapping

import numpy as np

Part = Literal["total", "band", "weighting"]
PARTS = ("total", "band", "weighting")
_INF = math.inf
_BUTTERWORTH_Q = 1.0 / math.sqrt(2.0)


@dataclass(frozen=True)
class WeightingParameters:
    """Parameters of one ISO 2631-1 weighting (frequencies [Hz], quality factors [-]).

    ``f3 = inf`` drops the zero of the a-v transition, ``f3 = f4 = inf`` drops
    the transition, ``f5 = f6 = inf`` drops the upward step.
    """

    name: str
    use: str
    f1: float
    f2: float
    f3: float
    f4: float
    q4: float
    f5: float = _INF
    q5: float = 1.0
    f6: float = _INF
    q6: float = 1.0
    k: float = 1.0
    q1: float = _BUTTERWORTH_Q
    q2: float = _BUTTERWORTH_Q


#: ISO 2631-1:1997 Annex A parameters (also ISO 8041:2005 Table 3).
PARAMETERS: Mapping[str, WeightingParameters] = MappingProxyType({
    p.name: p for p in (
        WeightingParameters("wk", "vertical (z-axis) seat surface, standing, recumbent",
                            0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91),
        WeightingParameters("wd", "horizontal (x-, y-axis) seat surface, standing",
                            0.4, 100.0, 2.0, 2.0, 0.63),
        WeightingParameters("wc", "seat-back (x-axis)", 0.4, 100.0, 8.0, 8.0, 0.63),
        WeightingParameters("we", "rotational vibration, all axes", 0.4, 100.0, 1.0, 1.0, 0.63),
        WeightingParameters("wj", "vertical, under the head of a recumbent person",
                            0.4, 100.0, _INF, _INF, 1.0, 3.75, 0.91, 5.32, 0.91),
        WeightingParameters("wf", "motion sickness (z-axis)",
                            0.08, 0.63, _INF, 0.25, 0.86, 0.0625, 0.80, 0.10, 0.80),
    )
})


@dataclass(frozen=True)
class Section:
    """``(b2 s² + b1 s + b0) / (s² + (ω/q) s + ω²)``, ``ω`` [rad/s]."""

    b2: float
    b1: float
    b0: float
    omega: float
    q: float

    def response(self, s: np.ndarray) -> np.ndarray:
        return (self.b2 * s * s + self.b1 * s + self.b0) / (s * s + self.omega / self.q * s
                                                             + self.omega ** 2)

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Realisation with states scaled by ω (entries O(ω), not O(ω²)).

        ``z1' = ω z2``, ``z2' = −ω z1 − (ω/q) z2 + ω u`` gives
        ``z1 = ω²/den · u`` and ``z2 = ω s/den · u``; the numerator is then
        ``b2·den + c1 ω² + c2 ω s``.
        """
        w, q = self.omega, self.q
        A = np.array([[0.0, w], [-w, -w / q]])
        B = np.array([[0.0], [w]])
        C = np.array([[(self.b0 - self.b2 * w * w) / (w * w), (self.b1 - self.b2 * w / q) / w]])
        return A, B, C, np.array([[self.b2]])


def _sections(p: WeightingParameters, part: Part) -> tuple[tuple[Section, ...], float]:
    """Second-order factors and gain of ``part`` of the weighting ``p``."""
    tau = 2.0 * math.pi
    band = (Section(1.0, 0.0, 0.0, tau * p.f1, p.q1),                 # Hh: high-pass
            Section(0.0, 0.0, (tau * p.f2) ** 2, tau * p.f2, p.q2))   # Hl: low-pass
    rest = []
    if math.isfinite(p.f4):  # Ht = ω4²(1 + s/ω3) / (s² + ω4 s/Q4 + ω4²)
        w3, w4 = tau * p.f3, tau * p.f4
        rest.append(Section(0.0, w4 * w4 / w3 if math.isfinite(w3) else 0.0, w4 * w4, w4, p.q4))
    if math.isfinite(p.f5):  # Hs = (s² + ω5 s/Q5 + ω5²) / (s² + ω6 s/Q6 + ω6²)
        w5, w6 = tau * p.f5, tau * p.f6
        rest.append(Section(1.0, w5 / p.q5, w5 * w5, w6, p.q6))
    if part == "band":
        return band, 1.0
    if part == "weighting":
        return tuple(rest), p.k
    return band + tuple(rest), p.k


@dataclass(frozen=True, eq=False)
class Weighting:
    """One ISO 2631-1 weighting filter, ``H(s) = gain · Π sections``.

    Attributes
    ----------
    name : str
        ``"wk"``, ``"wd"``, ...
    part : {"total", "band", "weighting"}
        Band-limited weighting (what the standard tabulates), band limiting
        only, or frequency weighting without band limitation.
    sections : tuple of Section
    gain : float
    """

    name: str
    part: Part
    sections: tuple[Section, ...]
    gain: float

    @property
    def order(self) -> int:
        """Number of states of the realisation (= degree of the denominator)."""
        return 2 * len(self.sections)

    @property
    def numerator(self) -> np.ndarray:
        """Numerator coefficients, descending powers of s (SI: s in 1/s)."""
        num = np.array([self.gain])
        for sec in self.sections:
            num = np.polymul(num, [sec.b2, sec.b1, sec.b0])
        return np.trim_zeros(num, "f") if np.any(num) else num

    @property
    def denominator(self) -> np.ndarray:
        """Monic denominator coefficients, descending powers of s."""
        den = np.array([1.0])
        for sec in self.sections:
            den = np.polymul(den, [1.0, sec.omega / sec.q, sec.omega ** 2])
        return den

    def response(self, freqs_hz: np.ndarray) -> np.ndarray:
        """Complex frequency response ``H(j2πf)`` [-] at ``freqs_hz`` [Hz]."""
        s = 2j * np.pi * np.asarray(freqs_hz, dtype=float)
        out = np.full(s.shape, self.gain, dtype=complex)
        for sec in self.sections:
            out *= sec.response(s)
        return out

    def magnitude(self, freqs_hz: np.ndarray) -> np.ndarray:
        """Weighting factor ``|H(j2πf)|`` [-] (the quantity ISO 2631-1 tabulates)."""
        return np.abs(self.response(freqs_hz))

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Minimal real realisation ``x' = A x + B a``, ``a_w = C x + D a``.

        The sections are cascaded in series (each a two-state realisation), so
        the order equals the degree of the denominator; the numerator and
        denominator have no common root, hence the realisation is minimal.

        Returns
        -------
        A (n, n) [1/s], B (n, 1), C (1, n), D (1, 1)
        """
        A = np.zeros((0, 0))
        B = np.zeros((0, 1))
        C = np.zeros((1, 0))
        D = np.array([[self.gain]])
        for sec in self.sections:
            As, Bs, Cs, Ds = sec.state_space()
            n = A.shape[0]
            # series: the section is driven by the previous output y = C x + D u
            A = np.block([[A, np.zeros((n, 2))], [Bs @ C, As]])
            B = np.vstack([B, Bs @ D])
            C = np.hstack([Ds @ C, Cs])
            D = Ds @ D
        return A, B, C, D


def weighting(name: str = "wk", part: Part = "total") -> Weighting:
    """The ISO 2631-1 weighting ``name`` (case-insensitive: wk, wd, wc, we, wj, wf).

    Parameters
    ----------
    name : str
        Weighting name; ``"wk"`` is vertical seat-surface comfort/health,
        ``"wd"`` horizontal.
    part : {"total", "band", "weighting"}
        ``"total"``: band limiting × a-v transition × upward step × K (the
        standard's tabulated weighting); ``"band"``: band-limiting high-/low-pass
        only; ``"weighting"``: K·Ht·Hs without band limitation.

    Raises
    ------
    ValueError
        For an unknown name or part (the message lists the known ones).
    """
    key = name.lower()
    if key not in PARAMETERS:
        raise ValueError(f"unknown weighting {name!r} (known: {', '.join(PARAMETERS)})")
    if part not in PARTS:
        raise ValueError(f"unknown weighting part {part!r} (known: {', '.join(PARTS)})")
    sections, gain = _sections(PARAMETERS[key], part)
    return Weighting(key, part, sections, gain)
