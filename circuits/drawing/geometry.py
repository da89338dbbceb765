"""Geometry primitives of a drawing, their bounding boxes, and the overlap check.

Coordinates are SVG user units (px), ``y`` pointing down.  A drawing is a tree
of :class:`Group` objects holding primitives; both backends (``svg``,
``mpl``) walk the same tree, so the SVG on the page and the PNG of the
synthesis report are one geometry.  A group with ``cls="el"`` is one drawn
element (its symbol body and label only, never a connecting wire): the unit
the overlap check and the page's highlighting work on.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterator, Union

__all__ = ["Line", "Polyline", "Rect", "Circle", "Text", "Hatch", "Group", "Drawing", "Frame",
           "Box", "bbox", "element_boxes", "overlaps", "FONT", "CHAR_W", "LINE_H"]

#: font size [px] of labels; monospace, so a label's width is known without a browser
FONT = 11.0
#: advance of one monospace character [px] (DejaVu Sans Mono: 0.602 em; rounded up)
CHAR_W = 0.62 * FONT
#: height of one label line [px] (ascent + descent with a margin)
LINE_H = 1.3 * FONT

Box = tuple[float, float, float, float]   # (x0, y0, x1, y1), x0 <= x1, y0 <= y1


@dataclass(frozen=True)
class Line:
    """A straight segment from (x0, y0) to (x1, y1)."""

    x0: float
    y0: float
    x1: float
    y1: float
    width: float = 1.2
    dash: bool = False


@dataclass(frozen=True)
class Polyline:
    """Connected segments through ``points``; closed and filled when ``fill`` is set."""

    points: tuple[tuple[float, float], ...]
    width: float = 1.2
    fill: str | None = None
    closed: bool = False


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle; ``fill`` ``None`` leaves it transparent."""

    x: float
    y: float
    w: float
    h: float
    fill: str | None = "#fff"
    width: float = 1.2
    dash: bool = False


@dataclass(frozen=True)
class Circle:
    """A circle of centre (cx, cy) and radius r."""

    cx: float
    cy: float
    r: float
    fill: str | None = "#fff"
    width: float = 1.2


@dataclass(frozen=True)
class Text:
    """One line of text; ``anchor`` start/middle/end; ``y`` is the baseline."""

    x: float
    y: float
    text: str
    anchor: str = "start"
    size: float = FONT
    bold: bool = False


@dataclass(frozen=True)
class Hatch:
    """The hatched inertial frame: a ground line from x0 to x1 at y, hatching below."""

    x0: float
    x1: float
    y: float
    depth: float = 8.0
    step: float = 8.0


Primitive = Union[Line, Polyline, Rect, Circle, Text, Hatch]


@dataclass(frozen=True)
class Group:
    """A group of primitives and groups, written as ``<g class=… data-…=…>``.

    Attributes
    ----------
    children : tuple
        Primitives and groups, drawn in order.
    cls : str
        The class attribute (``"el"``, ``"el aux"``, ``"inst"``, ``"expansion"``, …).
    attrs : tuple of (str, str)
        Further attributes, e.g. ``(("data-el", "lk1"),)``.
    hidden : bool
        Written with ``display="none"`` (an expansion until its box is clicked;
        a page's CSS rule on the class overrides the attribute to show it).
    """

    children: tuple[Union[Primitive, "Group"], ...]
    cls: str = ""
    attrs: tuple[tuple[str, str], ...] = ()
    hidden: bool = False

    def attr(self, name: str) -> str | None:
        return dict(self.attrs).get(name)


@dataclass(frozen=True)
class Drawing:
    """One view: its size [px], its ``data-view`` and its tree.

    ``unread`` lists (key, reason) of the elements the view leaves out (the
    mechanical view's elements with no mechanical reading).
    """

    width: float
    height: float
    view: str
    root: Group
    title: str = ""
    unread: tuple[tuple[str, str], ...] = field(default=())


def text_width(text: str, size: float = FONT) -> float:
    """Width [px] of one monospace line."""
    return len(text) * CHAR_W * size / FONT


def _prim_box(p: Primitive) -> Box:
    if isinstance(p, Line):
        h = p.width / 2
        return (min(p.x0, p.x1) - h, min(p.y0, p.y1) - h, max(p.x0, p.x1) + h,
                max(p.y0, p.y1) + h)
    if isinstance(p, Polyline):
        xs, ys = [x for x, _ in p.points], [y for _, y in p.points]
        h = p.width / 2
        return min(xs) - h, min(ys) - h, max(xs) + h, max(ys) + h
    if isinstance(p, Rect):
        h = p.width / 2
        return p.x - h, p.y - h, p.x + p.w + h, p.y + p.h + h
    if isinstance(p, Circle):
        r = p.r + p.width / 2
        return p.cx - r, p.cy - r, p.cx + r, p.cy + r
    if isinstance(p, Text):
        w = text_width(p.text, p.size)
        x0 = {"start": p.x, "middle": p.x - w / 2, "end": p.x - w}[p.anchor]
        return x0, p.y - 0.95 * p.size, x0 + w, p.y + 0.3 * p.size
    return p.x0, p.y, p.x1, p.y + p.depth + 0.6


def bbox(item: Primitive | Group) -> Box | None:
    """Bounding box of a primitive or of everything in a group (None if empty)."""
    if not isinstance(item, Group):
        return _prim_box(item)
    boxes = [b for c in item.children if (b := bbox(c)) is not None]
    if not boxes:
        return None
    return (min(b[0] for b in boxes), min(b[1] for b in boxes), max(b[2] for b in boxes),
            max(b[3] for b in boxes))


def walk(group: Group) -> Iterator[Group]:
    """Every group of the tree, depth first, the root included."""
    yield group
    for c in group.children:
        if isinstance(c, Group):
            yield from walk(c)


def element_boxes(drawing: Drawing | Group) -> list[tuple[str, Box]]:
    """(data-el, bounding box) of every ``g.el`` of a drawing, expansions included."""
    root = drawing.root if isinstance(drawing, Drawing) else drawing
    out = []
    for g in walk(root):
        if "el" in g.cls.split() and (b := bbox(g)) is not None:
            out.append((g.attr("data-el") or "", b))
    return out


def overlaps(drawing: Drawing | Group) -> list[tuple[str, str]]:
    """Pairs of ``g.el`` whose bounding boxes intersect (touching edges do not count).

    Parameters
    ----------
    drawing : Drawing or Group
        A view, with its expansions (hidden ones count as shown).

    Returns
    -------
    list of (str, str)
        The ``data-el`` keys of each intersecting pair (``""`` for an auxiliary
        element), in drawing order; empty when the layout is overlap-free.
    """
    boxes = sorted(element_boxes(drawing), key=lambda kb: kb[1][0])
    found = []
    for i, (k1, a) in enumerate(boxes):   # sweep in x: only boxes starting before a ends
        for k2, b in boxes[i + 1:]:
            if b[0] >= a[2]:
                break
            if b[1] < a[3] and a[1] < b[3]:
                found.append((k1, k2))
    return found


@dataclass(frozen=True)
class Frame:
    """A symbol's own axes: ``u`` along the element from its ``a`` end to its ``b``
    end, ``v`` across it, centred at (x, y).  ``horizontal`` runs ``u`` to the
    right (series–parallel drawings), otherwise up (the rail layout): symbols are
    written once and drawn in either direction.
    """

    x: float
    y: float
    horizontal: bool = False
    reverse: bool = False   # u runs down (or left): the element's a end is on top

    def pt(self, u: float, v: float) -> tuple[float, float]:
        if self.reverse:
            u, v = -u, -v
        if self.horizontal:
            return self.x + u, self.y - v
        return self.x + v, self.y - u

    def line(self, u0: float, v0: float, u1: float, v1: float, width: float = 1.2,
             dash: bool = False) -> Line:
        (x0, y0), (x1, y1) = self.pt(u0, v0), self.pt(u1, v1)
        return Line(x0, y0, x1, y1, width, dash)

    def poly(self, points, width: float = 1.2, fill: str | None = None,
             closed: bool = False) -> Polyline:
        return Polyline(tuple(self.pt(u, v) for u, v in points), width, fill, closed)

    def rect(self, u0: float, v0: float, u1: float, v1: float, fill: str | None = "#fff",
             width: float = 1.2) -> Rect:
        (x0, y0), (x1, y1) = self.pt(u0, v0), self.pt(u1, v1)
        return Rect(min(x0, x1), min(y0, y1), abs(x1 - x0), abs(y1 - y0), fill, width)

    def circle(self, u: float, v: float, r: float, fill: str | None = "#fff") -> Circle:
        x, y = self.pt(u, v)
        return Circle(x, y, r, fill)
