"""SVG text of a :class:`~circuits.drawing.geometry.Drawing` (standard library only)."""
from __future__ import annotations

from xml.sax.saxutils import escape, quoteattr

from .geometry import (
    FONT,
    Circle,
    Drawing,
    Group,
    Hatch,
    Line,
    Polyline,
    Rect,
    Text,
)

__all__ = ["to_svg"]

#: monospace first: labels were sized for it (geometry.CHAR_W)
FONT_FAMILY = "DejaVu Sans Mono, Menlo, Consolas, monospace"


def _n(x: float) -> str:
    return f"{x:.2f}".rstrip("0").rstrip(".")


def _stroke(width: float, dash: bool = False) -> str:
    d = ' stroke-dasharray="4 3"' if dash else ""
    return f'stroke="#000" stroke-width="{_n(width)}"{d}'


def _prim(p) -> str:
    if isinstance(p, Line):
        return (f'<line x1="{_n(p.x0)}" y1="{_n(p.y0)}" x2="{_n(p.x1)}" y2="{_n(p.y1)}" '
                f'{_stroke(p.width, p.dash)}/>')
    if isinstance(p, Polyline):
        tag = "polygon" if p.closed else "polyline"
        pts = " ".join(f"{_n(x)},{_n(y)}" for x, y in p.points)
        return f'<{tag} points="{pts}" fill="{p.fill or "none"}" {_stroke(p.width)}/>'
    if isinstance(p, Rect):
        return (f'<rect x="{_n(p.x)}" y="{_n(p.y)}" width="{_n(p.w)}" height="{_n(p.h)}" '
                f'fill="{p.fill or "none"}" {_stroke(p.width, p.dash)}/>')
    if isinstance(p, Circle):
        return (f'<circle cx="{_n(p.cx)}" cy="{_n(p.cy)}" r="{_n(p.r)}" '
                f'fill="{p.fill or "none"}" {_stroke(p.width)}/>')
    if isinstance(p, Text):
        weight = ' font-weight="bold"' if p.bold else ""
        size = "" if p.size == FONT else f' font-size="{_n(p.size)}"'
        return (f'<text x="{_n(p.x)}" y="{_n(p.y)}" text-anchor="{p.anchor}"{size}{weight}>'
                f'{escape(p.text)}</text>')
    if isinstance(p, Hatch):
        parts = [f'<line x1="{_n(p.x0)}" y1="{_n(p.y)}" x2="{_n(p.x1)}" y2="{_n(p.y)}" '
                 f'{_stroke(1.6)}/>']
        x = p.x0 + p.step
        while x <= p.x1:
            parts.append(f'<line x1="{_n(x)}" y1="{_n(p.y)}" x2="{_n(x - p.depth)}" '
                         f'y2="{_n(p.y + p.depth)}" {_stroke(0.8)}/>')
            x += p.step
        return "".join(parts)
    raise TypeError(f"not a drawing primitive: {p!r}")  # pragma: no cover


def _group(g: Group, out: list[str], depth: int) -> None:
    attrs = (f' class={quoteattr(g.cls)}' if g.cls else "") + "".join(
        f" {k}={quoteattr(v)}" for k, v in g.attrs) + (' display="none"' if g.hidden else "")
    pad = " " * depth
    out.append(f"{pad}<g{attrs}>")
    for c in g.children:
        if isinstance(c, Group):
            _group(c, out, depth + 1)
        else:
            out.append(pad + " " + _prim(c))
    out.append(f"{pad}</g>")


def to_svg(drawing: Drawing) -> str:
    """One ``<svg>`` element (no XML declaration: it is inlined into a page).

    Parameters
    ----------
    drawing : Drawing
        The view; its ``view`` becomes ``data-view``.

    Returns
    -------
    str
        Well-formed SVG 1.1 text, sized in px with a matching ``viewBox``.
    """
    w, h = _n(drawing.width), _n(drawing.height)
    title = f"<title>{escape(drawing.title)}</title>" if drawing.title else ""
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" '
           f'viewBox="0 0 {w} {h}" data-view={quoteattr(drawing.view)} '
           f'font-family={quoteattr(FONT_FAMILY)} font-size="{_n(FONT)}">{title}']
    _group(drawing.root, out, 1)
    out.append("</svg>")
    return "\n".join(out) + "\n"
