"""Matplotlib figures of the application's result objects (imported only to plot)."""
from __future__ import annotations

import numpy as np


def _axes(ax, size=(7, 4)):
    if ax is not None:
        return ax
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    return plt.subplots(figsize=size)[1]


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
