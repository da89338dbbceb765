"""The rail layout: a node per rail, an element per column, overlap-free by construction.

Nodes are ordered ground first, then breadth-first from the driving point(s),
each on its own horizontal rail (ground at the bottom).  A two-terminal element
runs vertically in a column between its two rails, its body in the middle gap
of its span and its label beside it; a mass (mechanical view) or a box whose
terminals share a node sits on its rail; a many-terminal box spans its rails.
Elements share a column only when their level spans overlap in no gap between
two rails (they may meet at a rail; a block on a rail meets nothing), assigned
greedily by lowest level — the interval colouring that needs the fewest
columns.  So two bodies never meet: in one column they sit in different gaps
(a body stays inside its span, a block on its rail), across columns their
x-ranges are disjoint.  Wires (rails, leads) are drawn outside any ``g.el``.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Callable, Mapping

from .geometry import LINE_H, Frame, Group, Line, Rect, Text, text_width
from .symbols_elec import ground_sign
from .symbols_mech import HALF_WIDTH, Body, dot, frame_ground, mass_block, wire

__all__ = ["Item", "Region", "layout_region", "GAP"]

GAP = 76.0          # distance between two rails [px]
_PAD = 10.0         # space between columns and around a region [px]
_TITLE = 20.0       # height of a region's title line [px]
_BOX_MARGIN = 8.0   # a spanning box stops this short of its outer rails [px]
_GROUND_ROOM = 24.0  # a grounded box stops this far above the rail below [px]

Symbol = Callable[[Frame], Body]


@dataclass(frozen=True)
class Item:
    """One element to place.

    Attributes
    ----------
    key : str
        ``data-el`` of its group (``""`` for an auxiliary element).
    nodes : tuple of str
        Its terminals.  A two-terminal symbol is drawn from ``nodes[0]`` (its
        ``a`` end) to ``nodes[1]``.
    symbol : str
        A key of the view's symbol table, ``"mass"`` (a block on its rail) or
        ``"box"`` (a labelled box spanning its terminals' rails).
    label : tuple of str
        Label lines (beside a body, inside a block or box).
    cls : str
        ``"el"``, ``"el aux"`` or ``"inst"`` (a subcircuit instance's box).
    inst : str
        ``data-inst`` of an instance box.
    """

    key: str
    nodes: tuple[str, ...]
    symbol: str
    label: tuple[str, ...]
    cls: str = "el"
    inst: str = ""


@dataclass(frozen=True)
class Region:
    """A set of items drawn on their own rails under a title.

    ``ground`` is ``"frame"`` (hatched inertial frame), ``"electrical"`` (ground
    sign) for node ``"0"``; ``start`` the points the breadth-first order starts
    from; ``names`` maps a node to the name written at its rail.
    """

    title: str
    items: tuple[Item, ...]
    ground: str = "electrical"
    start: tuple[str, ...] = ()
    names: Mapping[str, str] | None = None


def _order(region: Region) -> list[str]:
    nodes = list(dict.fromkeys(n for it in region.items for n in it.nodes))
    adj: dict[str, list[str]] = {n: [] for n in nodes}
    for it in region.items:
        for a in it.nodes:
            adj[a] += [b for b in it.nodes if b != a]
    order = ["0"] if "0" in adj else []
    seen = set(order)
    # the ground is not walked through: everything touches it (masses, sources)
    for s in [n for n in region.start if n in adj] + nodes:
        if s in seen:
            continue
        seen.add(s)
        queue = deque([s])
        while queue:
            n = queue.popleft()
            order.append(n)
            for m in adj[n]:
                if m not in seen:
                    seen.add(m)
                    queue.append(m)
    return order


def _label_width(lines: tuple[str, ...]) -> float:
    return max((text_width(t) for t in lines), default=0.0)


def _width(it: Item, point: bool) -> float:
    if it.symbol in ("mass", "box") or point or len(set(it.nodes)) > 2:
        return _label_width(it.label) + 12 + 2 * _PAD
    return 2 * HALF_WIDTH + 8 + _label_width(it.label) + 2 * _PAD


def _apart(s: tuple[int, int], t: tuple[int, int]) -> bool:
    """Whether two spans may share a column: two elements may meet at a rail (a chain
    in series there, joined by the rail's dot), a block on a rail meets nothing."""
    if s[0] == s[1] or t[0] == t[1]:
        return s[1] < t[0] or t[1] < s[0]
    return s[1] <= t[0] or t[1] <= s[0]


def _columns(spans: list[tuple[int, int]]) -> list[int]:
    """Column of each span: greedy by lowest level (optimal for intervals)."""
    cols: list[list[tuple[int, int]]] = []
    out = [0] * len(spans)
    for i in sorted(range(len(spans)), key=lambda i: (spans[i][0], spans[i][1], i)):
        lo, hi = spans[i]
        for c, taken in enumerate(cols):
            if all(_apart((lo, hi), t) for t in taken):
                taken.append((lo, hi))
                out[i] = c
                break
        else:
            cols.append([(lo, hi)])
            out[i] = len(cols) - 1
    return out


def _text_lines(x: float, yc: float, lines: tuple[str, ...], anchor: str) -> list[Text]:
    top = yc - len(lines) * LINE_H / 2
    return [Text(x, top + (i + 0.78) * LINE_H, t, anchor, bold=i == 0 and len(lines) > 1)
            for i, t in enumerate(lines)]


def layout_region(region: Region, symbols: Mapping[str, Symbol], x0: float = 0.0,
                  y0: float = 0.0) -> tuple[tuple, float, float]:
    """Place a region's items with its top-left corner at (x0, y0).

    Returns
    -------
    children : tuple
        The region's title, its wires (one ``g.wires``) and one group per item.
    width, height : float
        Its extent [px].
    """
    order = _order(region)
    level = {n: i for i, n in enumerate(order)}
    top_level = max(len(order) - 1, 0)
    names = region.names or {}
    label_w = max((text_width(names.get(n, n)) for n in order), default=0.0) + 2 * _PAD
    ybase = y0 + _TITLE + _PAD + GAP * 0.3

    def y(n: str | int) -> float:   # a node's rail, or a level's
        return ybase + (top_level - (n if isinstance(n, int) else level[n])) * GAP

    local = region.ground == "electrical"
    spans = [_span(it, level, local) for it in region.items]
    cols = _columns(spans)
    ncol = max(cols, default=-1) + 1
    widths = [0.0] * ncol
    for it, c, (lo, hi) in zip(region.items, cols, spans):
        widths[c] = max(widths[c], _width(it, lo == hi))
    xs = [x0 + label_w]
    for w in widths:
        xs.append(xs[-1] + w)
    reach: dict[str, float] = {}        # rightmost x each rail must reach
    wires: list = []
    groups: list = []
    for it, c, (lo, hi) in zip(region.items, cols, spans):
        cx = xs[c] + _PAD
        prims, attach = _place(it, symbols, cx, lo, hi, y, level, wires, local)
        for n, x in attach:
            reach[n] = max(reach.get(n, x), x)
        attrs = ((("data-inst", it.inst),) if it.cls == "inst" else (("data-el", it.key),))
        groups.append(Group(tuple(prims), it.cls, attrs))
    for n in order:
        if n not in reach or (n == "0" and local):
            continue
        yy, x_end = y(n), reach[n]
        if n == "0" and region.ground == "frame":
            wires.append(frame_ground(x0 + label_w - _PAD, x_end + _PAD, yy))
        else:
            wires.append(Line(x0 + label_w - _PAD, yy, x_end, yy))
        name = names.get(n, "frame" if n == "0" and region.ground == "frame" else n)
        wires.append(Text(x0 + label_w - _PAD - 4, yy - 3, name, "end"))
    title = Text(x0 + _PAD, y0 + _TITLE - 4, region.title, bold=True)
    width = xs[-1] - x0 + _PAD
    height = ybase - y0 + top_level * GAP + 24
    return (title, Group(tuple(wires), "wires"), *groups), max(width, text_width(
        region.title) + 2 * _PAD), height


def _span(it: Item, level: Mapping[str, int], local: bool) -> tuple[int, int]:
    """The levels an item covers.  With a local ground (circuit views) a grounded
    item ends in a ground sign in the gap below its lowest other terminal."""
    own = [level[n] for n in it.nodes if n != "0"]
    if local and own and len(own) < len(it.nodes):
        return min(own) - 1, max(own)
    every = [level[n] for n in it.nodes]
    return min(every), max(every)


def _place(it: Item, symbols, cx: float, lo: int, hi: int, y, level, wires, local=False):
    """Primitives of one item (its body and label) and its rail attachments; its
    leads go into ``wires``."""
    point = lo == hi
    grounded = local and "0" in it.nodes and any(n != "0" for n in it.nodes)
    if point:   # a block or box on its one rail
        n = it.nodes[0]
        if it.symbol == "mass":
            w = _label_width(it.label) + 12    # the block's width (symbols_mech.mass_block)
            prims, _, _ = mass_block(cx + w / 2, y(n), it.label)
        else:
            w = _label_width(it.label) + 12
            h = len(it.label) * LINE_H + 8
            prims = (Rect(cx, y(n) - h / 2, w, h, fill="#fff", width=1.4),
                     *_text_lines(cx + w / 2, y(n), it.label, "middle"))
        wires.append(dot(cx, y(n)))
        return prims, [(m, cx) for m in set(it.nodes)]
    if it.symbol == "box" or len(set(it.nodes)) > 2 or it.symbol not in symbols:
        w = _label_width(it.label) + 12
        # the box spans its rails (stopping short of the outer ones); grounded, it
        # stops above the gap's ground sign instead
        top = y(hi) + _BOX_MARGIN
        bottom = y(lo) - (_GROUND_ROOM if grounded else _BOX_MARGIN)
        box = Rect(cx, top, w, bottom - top, fill="#fff", width=1.4)
        mid = cx + w / 2
        attach = []
        for n in dict.fromkeys(it.nodes):
            if n == "0" and grounded:
                wires += ground_sign(mid, bottom)
            elif level[n] in (lo, hi):
                wires.append(Line(mid, y(n), mid, top if level[n] == hi else bottom))
                wires.append(dot(mid, y(n)))
                attach.append((n, mid))
            else:   # a middle terminal: its rail runs to the box's side
                wires.append(dot(cx, y(n)))
                attach.append((n, cx))
        return (box, *_text_lines(mid, (top + bottom) / 2, it.label, "middle")), attach
    a, b = it.nodes[0], it.nodes[1]
    x = cx + HALF_WIDTH + 2
    if grounded:   # hangs from its rail, a ground sign below
        n = b if a == "0" else a
        yc = y(n) + GAP * 0.42
        body = symbols[it.symbol](Frame(x, yc, reverse=a != "0"))
        end, top_end = (body.a, body.b) if a == "0" else (body.b, body.a)
        wires += [wire((x, y(n)), top_end), dot(x, y(n)), wire(end, (x, end[1] + 3)),
                  *ground_sign(x, end[1] + 3)]
        label = _text_lines(x + HALF_WIDTH + 6, yc, it.label, "start")
        return (*body.prims, *label), [(n, x)]
    gap = (lo + hi - 1) // 2      # the body sits between rails `gap` and `gap + 1`
    yc = (y(gap) + y(gap + 1)) / 2
    body = symbols[it.symbol](Frame(x, yc, reverse=level[a] > level[b]))
    wires.append(wire((x, y(a)), body.a))
    wires.append(wire(body.b, (x, y(b))))
    wires += [dot(x, y(a)), dot(x, y(b))]
    label = _text_lines(x + HALF_WIDTH + 6, yc, it.label, "start")
    return (*body.prims, *label), [(a, x), (b, x)]
