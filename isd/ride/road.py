"""ISO 8608 road roughness and its filtered-white-noise model.

ISO 8608 gives the one-sided *spatial* displacement PSD of a road class as
``Gd(n) = Gd(n0)·(n/n0)^(-w)`` with ``n0 = 0.1 m⁻¹`` and waviness ``w = 2``;
at speed ``u`` [m/s] the *temporal* one-sided PSD is
``G(f) = Gd(n0)·n0²·u / f²`` [m²/Hz] for ``f = n·u``.

The first-order model (the study's Formula 15, "standard form")::

    ż_r = −2π·n00·u·z_r + 2π·n0·√(Gd(n0)·u)·w(t),     n00 = 0.011 m⁻¹,

with ``w`` white noise of **one-sided PSD 1** (E[w(t)w(t+τ)] = ½·δ(τ)) has the
displacement PSD ``Gd(n0)·n0²·u / (f² + (n00·u)²)``, i.e. the ISO PSD above the
cut-off ``f_c = n00·u``.  The study prints the model as
``ż_r = −0.111·u·z_r + 4.44·√(Gd·u)·w`` and never states the intensity of
``w``; both forms are offered here, and the intensity of ``w`` is a parameter
(:data:`WHITE_NOISE` conventions), never fitted to a published number.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from isd.defaults import ROAD_CLASS, SPEED_KMH, SPEED_RANGE_KMH
from isd.validate import Keys

if TYPE_CHECKING:  # pragma: no cover  (scipy loads only when a filter is built)
    from analog.stochastic import ShapingFilter

#: Geometric class means Gd(n0) [m³] at n0 = 0.1 m⁻¹ (ISO 8608); bounds are ½× and 2×.
ISO_CLASSES: dict[str, float] = {c: 16e-6 * 4 ** k for k, c in enumerate("ABCDEFGH")}
N0 = 0.1  # reference spatial frequency [1/m]
N00 = 0.011  # cut-off spatial frequency of the first-order model [1/m]

#: One-sided PSD [1/Hz] of the unit white noise w for each convention.
WHITE_NOISE = {
    "one-sided-unit": 1.0,   # S_w(f) = 1 for f ≥ 0  (E[w w] = ½ δ)
    "two-sided-unit": 2.0,   # S_w(f) = 1 for all f  (E[w w] = δ), one-sided 2
}
Form = Literal["standard", "paper"]


def checked_class(keys: Keys, key: str, value: object) -> str:
    """An ISO 8608 class letter from a configuration value (case and spaces ignored).

    Raises
    ------
    InputError
        ``keys.error`` naming ``key``, when the value is not a class A–H.
    """
    if isinstance(value, str) and value.strip().upper() in ISO_CLASSES:
        return value.strip().upper()
    keys.fail(key, f"an ISO 8608 road class, one of {', '.join(ISO_CLASSES)}", value)


def checked_speed(keys: Keys, key: str, value: object) -> float:
    """A vehicle speed [km/h] in :data:`isd.defaults.SPEED_RANGE_KMH` from a configuration
    value (the one range of every reader)."""
    return keys.number(key, value, *SPEED_RANGE_KMH, "km/h")


def class_bounds(road_class: str) -> tuple[float, float, float]:
    """(lower, geometric mean, upper) Gd(n0) [m³] of an ISO 8608 class A–H."""
    key = road_class.strip().upper()
    if key not in ISO_CLASSES:
        raise ValueError(f"road class must be one of {', '.join(ISO_CLASSES)}, got {road_class!r}")
    g = ISO_CLASSES[key]
    return g / 2, g, 2 * g


@dataclass(frozen=True)
class Road:
    """A road of ISO 8608 roughness ``gd`` travelled at speed ``speed``.

    Attributes
    ----------
    gd : float
        Gd(n0) [m³] (e.g. ``ISO_CLASSES["C"]`` = 256e-6).
    speed : float
        Vehicle speed u [m/s].
    form : {"standard", "paper"}
        First-order model: ``"standard"`` (a = 2π·n00·u, b = 2π·n0·√(Gd·u)) or the
        study's printed constants (a = 0.111·u, b = 4.44·√(Gd·u)).
    white_noise : str
        Convention of w (:data:`WHITE_NOISE`); sets its one-sided PSD.
    band : (float, float)
        Spatial band [1/m] over which ISO targets are checked (default ISO
        8608's 0.011 … 2.83 m⁻¹).
    """

    gd: float = ISO_CLASSES["C"]
    speed: float = 10.0
    form: Form = "standard"
    white_noise: str = "one-sided-unit"
    band: tuple[float, float] = (0.011, 2.83)

    def __post_init__(self):
        if not (self.gd > 0 and math.isfinite(self.gd)):
            raise ValueError(f"road roughness gd must be > 0 m³, got {self.gd!r}")
        if not (self.speed > 0 and math.isfinite(self.speed)):
            raise ValueError(f"speed must be > 0 m/s, got {self.speed!r}")
        if self.form not in ("standard", "paper"):
            raise ValueError(f"form must be 'standard' or 'paper', got {self.form!r}")
        if self.white_noise not in WHITE_NOISE:
            raise ValueError(f"white_noise must be one of {', '.join(WHITE_NOISE)}, "
                             f"got {self.white_noise!r}")
        if not 0 < self.band[0] < self.band[1]:
            raise ValueError(f"band must be 0 < n1 < n2 [1/m], got {self.band!r}")

    @classmethod
    def iso(cls, road_class: str = ROAD_CLASS, speed_kmh: float = SPEED_KMH, **kw) -> "Road":
        """Class-mean road of ISO class ``road_class`` at ``speed_kmh`` [km/h]."""
        return cls(gd=class_bounds(road_class)[1], speed=speed_kmh / 3.6, **kw)

    @property
    def coefficients(self) -> tuple[float, float]:
        """(a [1/s], b [m/√s·…]) of ż = −a z + b w."""
        u = self.speed
        if self.form == "standard":
            return 2 * math.pi * N00 * u, 2 * math.pi * N0 * math.sqrt(self.gd * u)
        return 0.111 * u, 4.44 * math.sqrt(self.gd * u)

    @property
    def psd_w(self) -> float:
        """One-sided PSD of the driving white noise w [1/Hz]."""
        return WHITE_NOISE[self.white_noise]

    def iso_psd(self, f: np.ndarray) -> np.ndarray:
        """ISO 8608 temporal displacement PSD Gd(n0)·n0²·u/f² [m²/Hz], one-sided."""
        f = np.asarray(f, dtype=float)
        return self.gd * N0 ** 2 * self.speed / f ** 2

    def model_psd(self, f: np.ndarray) -> np.ndarray:
        """Displacement PSD of the first-order model [m²/Hz], one-sided."""
        a, b = self.coefficients
        w = 2 * np.pi * np.asarray(f, dtype=float)
        return b * b * self.psd_w / (w * w + a * a)

    def displacement_variance(self) -> float:
        """Stationary variance of z_r [m²]: b²·S_w/(4a) (Lyapunov of the model)."""
        a, b = self.coefficients
        return b * b * self.psd_w / (4 * a)

    def band_check(self) -> dict[str, float]:
        """ISO target vs model over the spatial band: PSD ratio at the band's top
        frequency and the ratio of the variances over the band."""
        f1, f2 = self.band[0] * self.speed, self.band[1] * self.speed
        a, b = self.coefficients
        fc = a / (2 * np.pi)
        iso_var = self.gd * N0 ** 2 * self.speed * (1 / f1 - 1 / f2)
        k = b * b * self.psd_w / (4 * np.pi ** 2)
        model_var = k / fc * (math.atan(f2 / fc) - math.atan(f1 / fc))
        return {"psd_ratio_at_f2": float(self.model_psd(f2) / self.iso_psd(f2)),
                "variance_ratio_in_band": model_var / iso_var,
                "cutoff_hz": fc}

    def velocity_filter(self) -> ShapingFilter:
        """White noise → road *velocity* ż_r [m/s] (drives a mobility netlist's road source).

        State z_r; output ż_r = −a·z_r + b·w (it contains the white noise itself).
        """
        from analog.stochastic import ShapingFilter

        a, b = self.coefficients
        return ShapingFilter(np.array([[-a]]), np.array([[b]]), np.array([[-a]]), np.array([[b]]),
                             self.psd_w)

    def displacement_filter(self) -> ShapingFilter:
        """White noise → road displacement z_r [m]."""
        from analog.stochastic import ShapingFilter

        a, b = self.coefficients
        return ShapingFilter(np.array([[-a]]), np.array([[b]]), np.array([[1.0]]),
                             np.array([[0.0]]), self.psd_w)

    def realisation(self, duration: float, dt: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """A seeded road profile z_r(t) [m] at t = 0, dt, ..., from the stationary state.

        The model is an Ornstein–Uhlenbeck process, so its samples follow
        exactly: z⁺ = e^{−a·dt} z + √(var·(1 − e^{−2a·dt}))·ξ.
        """
        if not (duration > 0 and dt > 0):
            raise ValueError("duration and dt must be > 0 s")
        a, _ = self.coefficients
        n = int(round(duration / dt)) + 1
        var = self.displacement_variance()
        phi = math.exp(-a * dt)
        sigma = math.sqrt(var * (1 - phi * phi))
        xi = rng.standard_normal(n)
        z = np.empty(n)
        z[0] = math.sqrt(var) * xi[0]
        from scipy.signal import lfilter
        z[1:] = lfilter([sigma], [1.0, -phi], xi[1:], zi=[phi * z[0]])[0]
        return dt * np.arange(n), z

    def velocity_realisation(self, duration: float, dt: float, rng: np.random.Generator
                             ) -> tuple[np.ndarray, np.ndarray]:
        """A seeded road velocity [m/s] at t = 0, dt, ... < duration + dt, for a PWL source.

        The model's velocity ``ż_r = −a z_r + b w`` holds white noise and has no samples;
        the PWL that joins ``v_k = (z_{k+1} − z_k)/dt`` of :meth:`realisation`'s exact
        profile linearly has the road's displacement increments over every step, so its
        velocity PSD is the model's times ``sinc²(f·dt)`` twice (the difference and the
        linear join): > 0.98 up to 0.05/dt (10 Hz at dt = 5 ms), where a seat responds.
        """
        t, z = self.realisation(duration + dt, dt, rng)
        return t[:-1], np.diff(z) / dt
