"""PNG (or any matplotlib format) of a :class:`~circuits.drawing.geometry.Drawing`.

matplotlib is imported inside :func:`save_png` only, and the figure is drawn on
the Agg canvas directly (no pyplot, no LaTeX).  The geometry is the SVG's: one
drawing unit is one px at 100 dpi, ``y`` flipped.
"""
from __future__ import annotations

from .geometry import FONT, Circle, Drawing, Group, Hatch, Line, Polyline, Rect, Text

__all__ = ["save_png", "draw_on"]

_DPI = 100.0
_PT = 72.0 / _DPI   # points per drawing px


def _fill(c: str | None) -> str:
    return "none" if c is None else c


def draw_on(ax, group: Group, show_hidden: bool = True, _z: list | None = None) -> None:
    """Draw a group's primitives on a matplotlib axes in drawing coordinates, each
    above the ones before it (as in SVG; matplotlib would put patches under lines)."""
    from matplotlib.patches import Circle as MCircle
    from matplotlib.patches import Polygon, Rectangle

    if group.hidden and not show_hidden:
        return
    z = [0] if _z is None else _z
    for p in group.children:
        z[0] += 1
        if isinstance(p, Group):
            draw_on(ax, p, show_hidden, z)
        elif isinstance(p, Line):
            ax.plot([p.x0, p.x1], [p.y0, p.y1], color="k", lw=p.width * _PT,
                    ls="--" if p.dash else "-", solid_capstyle="butt", zorder=z[0])
        elif isinstance(p, Polyline):
            if p.fill is not None or p.closed:
                ax.add_patch(Polygon(p.points, closed=True, fc=_fill(p.fill), ec="k",
                                     lw=p.width * _PT, zorder=z[0]))
            else:
                ax.plot([x for x, _ in p.points], [y for _, y in p.points], color="k",
                        lw=p.width * _PT, zorder=z[0])
        elif isinstance(p, Rect):
            ax.add_patch(Rectangle((p.x, p.y), p.w, p.h, fc=_fill(p.fill), ec="k",
                                   lw=p.width * _PT, ls="--" if p.dash else "-", zorder=z[0]))
        elif isinstance(p, Circle):
            ax.add_patch(MCircle((p.cx, p.cy), p.r, fc=_fill(p.fill), ec="k",
                                 lw=p.width * _PT, zorder=z[0]))
        elif isinstance(p, Text):
            ax.text(p.x, p.y, p.text, ha={"start": "left", "middle": "center",
                                           "end": "right"}[p.anchor], va="baseline",
                    fontsize=p.size * _PT, family=["DejaVu Sans Mono", "DejaVu Sans"],
                    fontweight="bold" if p.bold else "normal", zorder=z[0])
        elif isinstance(p, Hatch):
            ax.plot([p.x0, p.x1], [p.y, p.y], color="k", lw=1.2, zorder=z[0])
            x = p.x0 + p.step
            while x <= p.x1:
                ax.plot([x, x - p.depth], [p.y, p.y + p.depth], color="k", lw=0.6, zorder=z[0])
                x += p.step


def save_png(drawing: Drawing, path: str, show_hidden: bool = True, fmt: str = "png") -> None:
    """Write a drawing to ``path`` (one px of the drawing = one pixel at 100 dpi).

    Parameters
    ----------
    drawing : Drawing
        The view to write.
    path : str
        Output file (the caller checks the place; see ``circuits.fileio``).
    show_hidden : bool
        Draw hidden expansions too (a static image cannot expand on click).
    fmt : str
        matplotlib format name.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(drawing.width / _DPI, drawing.height / _DPI), dpi=_DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.set_xlim(0, drawing.width)
    ax.set_ylim(drawing.height, 0)   # y down, as in the SVG
    ax.set_aspect("equal")
    ax.axis("off")
    draw_on(ax, drawing.root, show_hidden)
    fig.savefig(path, format=fmt, dpi=_DPI)


# font size in points of a FONT-px label at 100 dpi (for callers that size text)
FONT_PT = FONT * _PT
