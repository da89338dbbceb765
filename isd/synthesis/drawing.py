"""PNG output: Bode plot of T(jω) and a schematic with mechanical symbols.

matplotlib is imported here only, and only when a function is called; the
figures use the Agg canvas directly (no pyplot, no LaTeX).  Symbols: spring
(zig-zag), damper (dashpot: cup and piston), inerter (Smith's symbol: a body
with a flywheel bar), drawn with line primitives between the ports p (left)
and n (right); parallel branches between vertical rails.
"""
from __future__ import annotations

import numpy as np

from isd.synthesis.network import Leaf, Network, Parallel, Tree

__all__ = ["bode_png", "schematic_png"]

_W, _H = 1.6, 1.1  # cell of one element [drawing units]
_RAIL = 0.25


def _figure(w: float, h: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def bode_png(path: str, freqs: np.ndarray, curves: dict[str, np.ndarray], title: str) -> None:
    """Magnitude [N·s/m] and phase [deg] over frequency [Hz]; one line per curve."""
    fig = _figure(7.0, 5.2)
    ax1, ax2 = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2, sharex=None)
    styles = ["-", "--", ":", "-."]
    for i, (label, y) in enumerate(curves.items()):
        ax1.loglog(freqs, np.abs(y), styles[i % 4], label=label, lw=1.6 if i == 0 else 1.2)
        ax2.semilogx(freqs, np.degrees(np.angle(y)), styles[i % 4], label=label)
    ax1.set_ylabel("|T(jω)| [N·s/m]")
    ax2.set_ylabel("phase [deg]")
    ax2.set_xlabel("frequency [Hz]")
    ax1.set_title(title)
    ax1.legend(fontsize=8)
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, format="png")


def _size(t: Tree) -> tuple[float, float]:
    if isinstance(t, Leaf):
        return _W, _H
    sizes = [_size(p) for p in t.parts]
    if isinstance(t, Parallel):
        return max(w for w, _ in sizes) + 2 * _RAIL, sum(h for _, h in sizes)
    return sum(w for w, _ in sizes), max(h for _, h in sizes)


def _symbol(ax, kind: str, x0: float, x1: float, y: float) -> None:
    """Element symbol between x0 and x1 at height y (leads included)."""
    L = dict(color="k", lw=1.2)
    a, b = x0 + 0.35, x1 - 0.35
    ax.plot([x0, a], [y, y], **L)
    ax.plot([b, x1], [y, y], **L)
    h = 0.18
    if kind == "spring":
        xs = np.linspace(a, b, 11)
        ys = y + h * np.array([0, 1, -1, 1, -1, 1, -1, 1, -1, 1, 0])
        ax.plot(xs, ys, **L)
    elif kind == "damper":
        m = a + 0.55 * (b - a)
        ax.plot([a, a], [y - h, y + h], **L)                    # cup bottom
        ax.plot([a, m + 0.12], [y + h, y + h], **L)             # cup walls
        ax.plot([a, m + 0.12], [y - h, y - h], **L)
        ax.plot([m, m], [y - 0.7 * h, y + 0.7 * h], lw=2.2, color="k")  # piston
        ax.plot([m, b], [y, y], **L)                            # rod
    else:  # inerter: body, flywheel, rod
        m1, m2 = a + 0.25 * (b - a), a + 0.75 * (b - a)
        ax.plot([a, m1], [y, y], **L)
        ax.plot([m1, m1, m2, m2, m1], [y - h, y + h, y + h, y - h, y - h], **L)
        c = 0.5 * (m1 + m2)
        ax.fill([c - 0.04, c + 0.04, c + 0.04, c - 0.04], [y - 1.6 * h, y - 1.6 * h,
                                                           y + 1.6 * h, y + 1.6 * h], color="k")
        ax.plot([m2, b], [y, y], **L)


def _label(ax, leaf: Leaf, x0: float, x1: float, y: float, unit: str) -> None:
    ax.text(0.5 * (x0 + x1), y - 0.33, f"{leaf.name} = {float(leaf.value):.4g} {unit}",
            ha="center", va="top", fontsize=7)


def _draw(ax, t: Tree, x0: float, x1: float, y: float, units: dict[str, str]) -> None:
    L = dict(color="k", lw=1.2)
    if isinstance(t, Leaf):
        _symbol(ax, t.kind, x0, x1, y)
        _label(ax, t, x0, x1, y, units[t.kind])
        return
    sizes = [_size(p) for p in t.parts]
    if isinstance(t, Parallel):
        total = sum(h for _, h in sizes)
        top = y + total / 2
        ys = []
        for (_, h) in sizes:
            ys.append(top - h / 2)
            top -= h
        l, r = x0 + _RAIL, x1 - _RAIL
        ax.plot([x0, l], [y, y], **L)
        ax.plot([r, x1], [y, y], **L)
        ax.plot([l, l], [min(ys), max(ys)], **L)
        ax.plot([r, r], [min(ys), max(ys)], **L)
        for p, yy in zip(t.parts, ys):
            _draw(ax, p, l, r, yy, units)
        return
    natural = sum(w for w, _ in sizes)
    scale = (x1 - x0) / natural
    x = x0
    for p, (w, _) in zip(t.parts, sizes):
        _draw(ax, p, x, x + w * scale, y, units)
        x += w * scale


def schematic_png(path: str, net: Network, title: str) -> None:
    """Draw a series–parallel network between its ports (left p, right n)."""
    from isd.synthesis.network import UNITS

    if net.tree is None:
        raise ValueError("schematic drawing needs the series-parallel tree")
    w, h = _size(net.tree)
    fig = _figure(max(4.0, 1.1 * (w + 1.2)), max(2.2, 0.9 * (h + 1.0)))
    ax = fig.add_axes([0.02, 0.02, 0.96, 0.86])
    ax.set_xlim(-0.6, w + 0.6)
    ax.set_ylim(-h / 2 - 0.5, h / 2 + 0.3)
    ax.set_aspect("equal")
    ax.axis("off")
    _draw(ax, net.tree, 0.0, w, 0.0, UNITS)
    for x, name in ((-0.1, f"{net.p} (base)"), (w + 0.1, f"{net.n} (seat)")):
        ax.plot([x], [0.0], "o", color="k", ms=4)
        ax.text(x, 0.12, name, ha="center", va="bottom", fontsize=8)
    ax.plot([-0.1, 0.0], [0, 0], color="k", lw=1.2)
    ax.plot([w, w + 0.1], [0, 0], color="k", lw=1.2)
    fig.suptitle(title, fontsize=9)
    fig.savefig(path, format="png")
