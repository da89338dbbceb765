"""Electrical symbols: R (IEC box, so it never looks like a spring), L, C, sources,
controlled sources, the ground sign.

As in :mod:`circuits.drawing.symbols_mech`, a symbol is drawn in its
:class:`~circuits.drawing.geometry.Frame` from its ``a`` end (``u < 0``) to its
``b`` end and returns a :class:`~circuits.drawing.symbols_mech.Body`.  For a
source ``a`` is the netlist's first node (n+).
"""
from __future__ import annotations

import math

from .geometry import Frame, Line, Text
from .symbols_mech import HALF_LENGTH, HALF_WIDTH, Body

__all__ = ["ELECTRICAL", "resistor", "inductor", "capacitor", "vsource", "isource",
           "controlled", "ground_sign"]


def resistor(f: Frame) -> Body:
    h = HALF_LENGTH * 0.8
    return Body((f.rect(-h, -HALF_WIDTH * 0.55, h, HALF_WIDTH * 0.55),), f.pt(-h, 0),
                f.pt(h, 0))


def inductor(f: Frame) -> Body:
    """Four half-turns (semicircles on one side of the axis)."""
    h, turns = HALF_LENGTH * 0.9, 4
    r = h / turns
    pts = []
    for t in range(turns):
        c = -h + r * (2 * t + 1)
        pts += [(c - r * math.cos(a), r * math.sin(a))
                for a in (math.pi * k / 8 for k in range(9))][0 if t == 0 else 1:]
    return Body((f.poly(pts),), f.pt(-h, 0), f.pt(h, 0))


def capacitor(f: Frame) -> Body:
    g, w = 3.0, HALF_WIDTH
    return Body((f.line(-g, -w, -g, w, width=1.8), f.line(g, -w, g, w, width=1.8)),
                f.pt(-g, 0), f.pt(g, 0))


def vsource(f: Frame) -> Body:
    """Circle with + at the ``a`` end (n+)."""
    r = HALF_WIDTH * 1.2
    x1, y1 = f.pt(-r * 0.5, 0)
    x2, y2 = f.pt(r * 0.5, 0)
    return Body((f.circle(0, 0, r), Text(x1, y1 + 4, "+", "middle"),
                 Text(x2, y2 + 4, "−", "middle")), f.pt(-r, 0), f.pt(r, 0))


def isource(f: Frame) -> Body:
    """Circle with an arrow from n+ (``a``) to n- (``b``), the current's direction."""
    r = HALF_WIDTH * 1.2
    head = f.poly([(r * 0.2, -4.0), (r * 0.65, 0.0), (r * 0.2, 4.0)], fill="#000", closed=True)
    return Body((f.circle(0, 0, r), f.line(-r * 0.6, 0, r * 0.3, 0), head), f.pt(-r, 0),
                f.pt(r, 0))


def controlled(f: Frame, current: bool) -> Body:
    """Diamond: +/− for a controlled voltage (E, H), an arrow for a current (G, F)."""
    r = HALF_WIDTH * 1.3
    prims = [f.poly([(-r, 0.0), (0.0, r), (r, 0.0), (0.0, -r)], fill="#fff", closed=True)]
    if current:
        prims += [f.line(-r * 0.5, 0, r * 0.2, 0),
                  f.poly([(r * 0.1, -3.5), (r * 0.5, 0.0), (r * 0.1, 3.5)], fill="#000",
                         closed=True)]
    else:
        (x1, y1), (x2, y2) = f.pt(-r * 0.45, 0), f.pt(r * 0.45, 0)
        prims += [Text(x1, y1 + 4, "+", "middle"), Text(x2, y2 + 4, "−", "middle")]
    return Body(tuple(prims), f.pt(-r, 0), f.pt(r, 0))


def ground_sign(x: float, y: float) -> tuple[Line, ...]:
    """The electrical ground sign hanging below (x, y)."""
    return (Line(x, y, x, y + 6), Line(x - 8, y + 6, x + 8, y + 6), Line(x - 5, y + 9, x + 5, y + 9),
            Line(x - 2, y + 12, x + 2, y + 12))


#: kind → symbol of a two-terminal electrical element
ELECTRICAL = {"R": resistor, "L": inductor, "C": capacitor, "V": vsource, "I": isource,
              "E": lambda f: controlled(f, False), "H": lambda f: controlled(f, False),
              "G": lambda f: controlled(f, True), "F": lambda f: controlled(f, True)}
