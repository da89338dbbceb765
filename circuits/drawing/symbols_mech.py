"""Mechanical symbols: spring, dashpot, inerter, mass block, source arrows, frame.

Each symbol is drawn in its :class:`~circuits.drawing.geometry.Frame` (``u``
along the element from its ``a`` end to its ``b`` end, ``v`` across) and
returns a :class:`Body`: its primitives and the two points where the
connecting wires attach.  The wires themselves are the caller's (they are not
part of the element's ``g.el``).  The dashpot's ``a`` wire ends on the
cylinder's closed end and its ``b`` wire on the piston rod, which runs into the
cylinder to the piston: the wires reach cylinder and piston.
"""
from __future__ import annotations

from dataclasses import dataclass

from .geometry import Frame, Hatch, Line, Polyline, Rect, Text

__all__ = ["Body", "HALF_LENGTH", "HALF_WIDTH", "MECHANICAL", "spring", "damper", "inerter",
           "arrow", "mass_block", "frame_ground"]

HALF_LENGTH = 18.0   # half the length of a two-terminal body along its axis [px]
HALF_WIDTH = 10.0    # half its width across the axis [px]


@dataclass(frozen=True)
class Body:
    """A symbol's primitives and where its wires attach (global coordinates).

    ``parts`` names sub-shapes a test may check geometrically (the dashpot's
    ``cylinder_end`` and ``piston`` segments, ``rod``).
    """

    prims: tuple
    a: tuple[float, float]
    b: tuple[float, float]
    parts: tuple[tuple[str, object], ...] = ()

    def part(self, name: str):
        return dict(self.parts)[name]


def spring(f: Frame) -> Body:
    """Zig-zag of six teeth between straight ends."""
    h, w = HALF_LENGTH, HALF_WIDTH * 0.8
    pts = [(-h, 0.0), (-h + 4, 0.0)]
    n = 8
    for i in range(n):
        pts.append((-h + 4 + (2 * h - 8) * (i + 0.5) / n, w if i % 2 == 0 else -w))
    pts += [(h - 4, 0.0), (h, 0.0)]
    return Body((f.poly(pts),), f.pt(-h, 0), f.pt(h, 0))


def damper(f: Frame) -> Body:
    """Dashpot: a cylinder closed at the ``a`` end, a piston on a rod from the ``b`` end."""
    h, w = HALF_LENGTH, HALF_WIDTH
    end = f.line(-h, -w, -h, w)                         # closed end of the cylinder
    walls = (f.line(-h, -w, h * 0.45, -w), f.line(-h, w, h * 0.45, w))
    piston = f.line(-h * 0.15, -w * 0.7, -h * 0.15, w * 0.7, width=2.4)
    rod = f.line(-h * 0.15, 0, h, 0)
    return Body((end, *walls, piston, rod), f.pt(-h, 0), f.pt(h, 0),
                (("cylinder_end", end), ("piston", piston), ("rod", rod)))


def inerter(f: Frame) -> Body:
    """Smith's inerter: a plunger on a rod entering a housing that holds a flywheel."""
    h, w = HALF_LENGTH, HALF_WIDTH
    housing = f.rect(-h, -w, h * 0.3, w, fill="#fff")
    flywheel = f.rect(-h * 0.75, -w * 0.8, -h * 0.5, w * 0.8, fill="#000")
    plunger = f.line(-h * 0.2, -w * 0.6, -h * 0.2, w * 0.6, width=2.0)
    rod = f.line(-h * 0.2, 0, h, 0)
    spindle = f.line(-h * 0.5, 0, -h * 0.2, 0, width=0.8)   # screw to the flywheel
    return Body((housing, flywheel, spindle, plunger, rod), f.pt(-h, 0), f.pt(h, 0))


def arrow(f: Frame, bold: bool = False, dash: bool = False, double: bool = False) -> Body:
    """A source arrow pointing from ``a`` to ``b`` (the driven point)."""
    h = HALF_LENGTH
    head = f.poly([(h - 9, -5.0), (h, 0.0), (h - 9, 5.0)], fill="#000", closed=True)
    prims = [f.line(-h, 0, h - 8, 0, width=2.4 if bold else 1.2, dash=dash), head]
    if double:
        prims.append(f.poly([(h - 17, -5.0), (h - 8, 0.0), (h - 17, 5.0)], fill="#000",
                            closed=True))
    return Body(tuple(prims), f.pt(-h, 0), f.pt(h, 0))


def mass_block(x: float, y: float, lines: tuple[str, ...]) -> tuple[tuple, float, float]:
    """A mass as a block centred at (x, y) with its label inside.

    Returns the primitives, the block's width and height [px].
    """
    from .geometry import LINE_H, text_width

    w = max(text_width(t) for t in lines) + 12
    hgt = len(lines) * LINE_H + 8
    prims = [Rect(x - w / 2, y - hgt / 2, w, hgt, fill="#e8e8e8", width=1.6)]
    for i, t in enumerate(lines):
        base = y - hgt / 2 + 4 + (i + 0.78) * LINE_H
        prims.append(Text(x, base, t, "middle", bold=i == 0))
    return tuple(prims), w, hgt


def frame_ground(x0: float, x1: float, y: float) -> Hatch:
    """The inertial frame: a hatched line."""
    return Hatch(x0, x1, y)


def wire(p: tuple[float, float], q: tuple[float, float]) -> Line:
    return Line(p[0], p[1], q[0], q[1])


def dot(x: float, y: float) -> Polyline:
    """A junction dot (a small filled square, cheap in both backends)."""
    return Polyline(((x - 2, y - 2), (x + 2, y - 2), (x + 2, y + 2), (x - 2, y + 2)),
                    width=0.5, fill="#000", closed=True)


#: kind → symbol of a two-terminal mechanical element
MECHANICAL = {"spring": spring, "damper": damper, "inerter": inerter,
              "velocity": arrow, "force": lambda f: arrow(f, bold=True),
              "displacement": lambda f: arrow(f, double=True),
              "follower": lambda f: arrow(f, dash=True)}
