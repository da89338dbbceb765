"""Matplotlib figures for analysis results, and the one helper that gets pyplot (headless)
and an axes for every plotting module of ``analog`` and ``isd``."""
from __future__ import annotations

import numpy as np


def pyplot():
    """``matplotlib.pyplot``, imported on first use, with the headless Agg backend unless
    one was chosen already."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    return plt


def axes(ax=None, size: tuple[float, float] = (7, 4)):
    """``ax``, or the axes of a new figure of ``size`` [inch]."""
    return ax if ax is not None else pyplot().subplots(figsize=size)[1]


def plot_ac(result, probes, ax=None):
    """Magnitude [dB] and phase [deg] of ``probes`` against frequency [Hz]."""
    plt = pyplot()
    if ax is None:
        fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    mag_ax, ph_ax = ax
    for p in probes:
        v = result[p.__class__(p.quantity, p.args)]
        mag_ax.semilogx(result.freqs, 20 * np.log10(np.abs(v)), label=p.text)
        ph_ax.semilogx(result.freqs, np.degrees(np.angle(v)), label=p.text)
    mag_ax.set_ylabel("magnitude [dB]")
    ph_ax.set_ylabel("phase [deg]")
    ph_ax.set_xlabel("frequency [Hz]")
    mag_ax.legend()
    mag_ax.grid(True, which="both", alpha=0.3)
    ph_ax.grid(True, which="both", alpha=0.3)
    return ax


def plot_tran(result, names, ax=None):
    """Waveforms against time [s]."""
    ax = axes(ax)
    for name in names:
        ax.plot(result.time, result.values[name], label=name)
    ax.set_xlabel("time [s]")
    ax.legend()
    ax.grid(True, alpha=0.3)
    return ax


def plot_noise(result, ax=None):
    """onoise and inoise spectral densities [per √Hz] against frequency [Hz]."""
    ax = axes(ax)
    ax.loglog(result.freqs, result.onoise, label="onoise [V/√Hz]")
    ax.loglog(result.freqs, result.inoise, label="inoise (input-referred)")
    ax.set_xlabel("frequency [Hz]")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    return ax


def plot_op(result, ax=None):
    """Node voltages [V] of an operating point as bars."""
    ax = axes(ax)
    nodes = list(result.system.nodes)
    ax.bar(nodes, [result.voltage(n) for n in nodes])
    ax.set_ylabel("node voltage [V]")
    ax.grid(True, axis="y", alpha=0.3)
    return ax


def plot_pz(result, ax=None):
    """Poles (x) and zeros (o) in the s-plane [rad/s]."""
    plt = pyplot()
    if ax is None:
        fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot(result.poles.real, result.poles.imag, "x", label="poles")
    ax.plot(result.zeros.real, result.zeros.imag, "o", mfc="none", label="zeros")
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel("Re s [rad/s]")
    ax.set_ylabel("Im s [rad/s]")
    ax.legend()
    ax.grid(True, alpha=0.3)
    return ax


def plot_sens(result, ax=None):
    """DC sensitivities as bars, or AC sensitivity magnitudes against frequency [Hz]."""
    ax = axes(ax)
    if result.freqs is None:
        ax.bar(list(result.names), np.asarray(result.values, dtype=float))
        ax.set_ylabel(f"d {result.spec.output} / d parameter")
    else:
        for k, name in enumerate(result.names):
            ax.loglog(result.freqs, np.abs(result.values[:, k]), label=name)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"|d {result.spec.output} / d parameter|")
        ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    return ax


def plot_sp(result, ax=None):
    """|S_kj| [dB] against frequency [Hz]."""
    ax = axes(ax)
    P = len(result.ports)
    for k in range(P):
        for j in range(P):
            mag = np.maximum(np.abs(result.S[:, k, j]), 1e-300)
            ax.semilogx(result.freqs, 20 * np.log10(mag), label=f"S{k + 1}{j + 1}")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("|S| [dB]")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    return ax


def plot_stationary(result, freqs=None, ax=None):
    """One-sided output PSDs [unit²/Hz] of a stationary response, log axes."""
    ax = axes(ax)
    if freqs is None:
        lam = np.abs(np.linalg.eigvals(result.A))
        lam = lam[lam > 0]
        lo, hi = (lam.min(), lam.max()) if len(lam) else (1.0, 1.0)
        freqs = np.logspace(np.log10(lo / (2 * np.pi)) - 1, np.log10(hi / (2 * np.pi)) + 1, 400)
    psd = result.output_psd(freqs)
    for k in range(psd.shape[1]):
        ax.loglog(freqs, psd[:, k], label=f"output {k} (rms {result.rms[k]:.4g})")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("one-sided PSD [unit²/Hz]")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    return ax
