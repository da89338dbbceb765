"""Matplotlib figures of the application's result objects (imported only to plot)."""
from __future__ import annotations

import numpy as np

from analog.plotting import axes as _axes


def plot_comfort(metrics, ax=None):
    """RMS accelerations per body part [m/s²], plain and weighted, of one design."""
    if metrics.batch_shape:
        raise ValueError("plot() needs single-design metrics: use .design(k)")
    ax = _axes(ax)
    parts = list(metrics.rms)
    x = np.arange(len(parts))
    ax.bar(x - 0.2, [metrics.rms[p] for p in parts], 0.4, label="unweighted")
    w = [metrics.weighted_rms.get(p, np.nan) for p in parts]
    ax.bar(x + 0.2, w, 0.4, label=f"{metrics.weighting.capitalize()}-weighted")
    ax.set_xticks(x, parts)
    ax.set_ylabel("RMS acceleration [m/s²]")
    ax.legend()
    ax.grid(True, axis="y", alpha=0.3)
    return ax


def plot_metrics(metrics, ax=None):
    """Each metric of a batch against the design index."""
    ax = _axes(ax)
    for name, v in metrics.values.items():
        ax.plot(np.real(v), ".", label=name)
    ax.set_xlabel("design")
    ax.set_yscale("log")
    ax.legend()
    ax.grid(True, alpha=0.3)
    return ax


def plot_history(result, ax=None):
    """Best objective after each iteration of an optimiser run."""
    ax = _axes(ax)
    ax.plot(np.arange(1, len(result.history) + 1), result.history)
    ax.set_xlabel("iteration")
    ax.set_ylabel("best objective J")
    ax.set_title(result.method)
    ax.grid(True, alpha=0.3)
    return ax


def plot_certificate(cert, ax=None):
    """Re T(jω) [N·s/m] of a certified admittance against ω [rad/s] (log axis), with the
    minimum the certificate reports marked."""
    ax = _axes(ax)
    num = np.asarray([float(c) for c in cert.reduced_numerator])
    den = np.asarray([float(c) for c in cert.reduced_denominator])
    roots = np.abs(np.concatenate([np.roots(num) if len(num) > 1 else [],
                                   np.roots(den) if len(den) > 1 else []]))
    roots = roots[roots > 0]
    lo, hi = (roots.min() / 100, roots.max() * 100) if len(roots) else (1e-2, 1e2)
    w = np.geomspace(lo, hi, 800)
    re = (np.polyval(num, 1j * w) / np.polyval(den, 1j * w)).real
    ax.semilogx(w, re, label="Re T(jω)")
    ax.axhline(0.0, color="k", lw=0.6)
    if np.isfinite(cert.min_real_part) and np.isfinite(cert.omega_at_min) and cert.omega_at_min > 0:
        ax.plot([cert.omega_at_min], [cert.min_real_part], "o", label="minimum")
    ax.set_xlabel("ω [rad/s]")
    ax.set_ylabel("Re T(jω) [N·s/m]")
    ax.set_title("positive real" if cert.positive_real else f"not positive real: {cert.violated}")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    return ax
