"""Drawings of a netlist as SVG text (no third-party dependency) and PNG (matplotlib).

``mechanical_svg(reading)`` draws the mechanism a mobility netlist stands for,
``schematic_svg(netlist, view=…, origin=…)`` a circuit (the mobility netlist or
its force–voltage dual); both lay out one geometry (:mod:`.geometry`) on rails
(:mod:`.layout`) that :func:`overlaps` checks and both backends (:mod:`.svg`,
:mod:`.mpl`) draw.  Each drawn element is ``<g class="el" data-el=KEY>``.
"""
from __future__ import annotations

from .geometry import Drawing, overlaps
from .mechanical import mechanical_drawing, mechanical_svg
from .schematic import schematic_drawing, schematic_svg
from .svg import to_svg

__all__ = ["Drawing", "overlaps", "mechanical_drawing", "mechanical_svg", "schematic_drawing", "schematic_svg", "to_svg"]
