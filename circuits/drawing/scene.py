"""A view as regions: the main one, regions beside it (a motor's electrical
network) and expansions below it (a subcircuit instance's inside, hidden until
its box is clicked), stacked so that no two regions share any area."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from .geometry import Drawing, Group, Rect
from .layout import Region, Symbol, layout_region

__all__ = ["Node", "compose"]

_SPACE = 24.0   # between regions [px]


@dataclass(frozen=True)
class Node:
    """A region, the regions drawn beside it, and its instances' expansions."""

    region: Region
    beside: tuple["Node", ...] = ()
    expansions: tuple[tuple[str, "Node"], ...] = field(default=())


def _place(node: Node, symbols: Mapping[str, Symbol], x: float, y: float):
    """Groups of a node at (x, y) and its extent: (children, width, height)."""
    children, w, h = layout_region(node.region, symbols, x, y)
    out = list(children)
    bx, side_h = x + w + _SPACE, 0.0
    for b in node.beside:
        kids, bw, bh = _place(b, symbols, bx, y)
        out.append(Group((Rect(bx - 4, y, bw + 8, bh, fill=None, width=0.6, dash=True),
                          *kids), "beside"))
        bx += bw + _SPACE
        side_h = max(side_h, bh)
    width, height = bx - _SPACE - x, max(h, side_h)
    for inst, sub in node.expansions:
        top = y + height + _SPACE
        kids, sw, sh = _place(sub, symbols, x + 8, top + 4)
        frame = Rect(x, top, sw + 16, sh + 8, fill=None, width=0.8, dash=True)
        out.append(Group((frame, *kids), "expansion", (("data-inst", inst),), hidden=True))
        width, height = max(width, sw + 16), height + _SPACE + sh + 8
    return tuple(out), width, height


def compose(root: Node, symbols: Mapping[str, Symbol], view: str, title: str = "",
            unread: tuple[tuple[str, str], ...] = ()) -> Drawing:
    """Lay a view out: one :class:`~circuits.drawing.geometry.Drawing`."""
    children, w, h = _place(root, symbols, 8.0, 8.0)
    return Drawing(w + 16.0, h + 16.0, view, Group(children, "view"), title, unread)
