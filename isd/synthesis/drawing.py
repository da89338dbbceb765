"""PNG output: Bode plot of T(jω) and a schematic with mechanical symbols.

matplotlib is imported only when a function is called; the figures use the Agg
canvas directly (no pyplot, no LaTeX).  The schematic is laid out here (series
parts side by side, parallel ones between two rails, ports p left and n right)
but drawn by the one drawing engine, :mod:`circuits.drawing`: its mechanical
symbols (zig-zag spring, dashpot whose wires reach cylinder and piston, Smith's
inerter) and its backends (matplotlib for the PNG, SVG text beside it).
"""
from __future__ import annotations

import numpy as np

from isd.synthesis.network import Leaf, Network, Parallel, Tree

__all__ = ["bode_png", "schematic_drawing", "schematic_png", "schematic_svg"]

_W, _H = 150.0, 80.0   # cell of one element [px]
_RAIL = 25.0           # a parallel block's rail stands this far inside its cell [px]
_MARGIN = 60.0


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


def _leaf(leaf: Leaf, x0: float, x1: float, y: float, wires: list, out: list) -> None:
    """One element: the engine's symbol centred in its cell, wires to the cell's ends."""
    from circuits.drawing.geometry import Frame, Group, Text
    from circuits.drawing.symbols_mech import MECHANICAL, wire
    from isd.synthesis.network import UNITS

    body = MECHANICAL[leaf.kind](Frame(0.5 * (x0 + x1), y, horizontal=True))
    wires += [wire((x0, y), body.a), wire(body.b, (x1, y))]
    unit = UNITS[leaf.kind].replace("*", "·")
    label = Text(0.5 * (x0 + x1), y + 26, f"{leaf.name} = {float(leaf.value):.4g} {unit}",
                 "middle")
    out.append(Group((*body.prims, label), "el", (("data-el", leaf.name.lower()),)))


def _place(t: Tree, x0: float, x1: float, y: float, wires: list, out: list) -> None:
    """Series parts side by side, parallel ones stacked between two rails."""
    from circuits.drawing.geometry import Line

    if isinstance(t, Leaf):
        _leaf(t, x0, x1, y, wires, out)
        return
    sizes = [_size(p) for p in t.parts]
    if isinstance(t, Parallel):
        top = y - sum(h for _, h in sizes) / 2
        ys = []
        for (_, h) in sizes:
            ys.append(top + h / 2)
            top += h
        left, right = x0 + _RAIL, x1 - _RAIL
        wires += [Line(x0, y, left, y), Line(right, y, x1, y),
                  Line(left, min(ys), left, max(ys)), Line(right, min(ys), right, max(ys))]
        for p, yy in zip(t.parts, ys):
            _place(p, left, right, yy, wires, out)
        return
    scale = (x1 - x0) / sum(w for w, _ in sizes)
    x = x0
    for p, (w, _) in zip(t.parts, sizes):
        _place(p, x, x + w * scale, y, wires, out)
        x += w * scale


def schematic_drawing(net: Network, title: str):
    """A series–parallel network between its ports (left p, right n) as a drawing of
    the one engine (:mod:`circuits.drawing`): its symbols, its backends."""
    from circuits.drawing.geometry import Circle, Drawing, Group, Line, Text, text_width

    if net.tree is None:
        raise ValueError("schematic drawing needs the series-parallel tree")
    w, h = _size(net.tree)
    x0, y = _MARGIN, _MARGIN + 24 + h / 2
    wires: list = []
    out: list = []
    _place(net.tree, x0, x0 + w, y, wires, out)
    for x, name in ((x0 - 10, f"{net.p} (base)"), (x0 + w + 10, f"{net.n} (seat)")):
        wires += [Circle(x, y, 3.5, fill="#000"), Text(x, y - 12, name, "middle")]
    wires += [Line(x0 - 10, y, x0, y), Line(x0 + w, y, x0 + w + 10, y)]
    root = Group((Text(_MARGIN, 18, title, bold=True), Group(tuple(wires), "wires"), *out),
                 "view")
    width = max(w + 2 * _MARGIN, text_width(title) + 2 * _MARGIN)
    return Drawing(width, h + 2 * _MARGIN + 24, "mechanical", root, title)


def schematic_png(path, net: Network, title: str) -> None:
    """Draw a series–parallel network between its ports (left p, right n) as PNG."""
    from circuits.drawing.mpl import save_png

    save_png(schematic_drawing(net, title), path)


def schematic_svg(net: Network, title: str) -> str:
    """The same drawing as SVG text."""
    from circuits.drawing.svg import to_svg

    return to_svg(schematic_drawing(net, title))
