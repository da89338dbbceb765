"""Drawings of a netlist as SVG text (no third-party dependency) and PNG (matplotlib).

``mechanical_svg(reading)`` draws the mechanism a mobility netlist stands for,
``schematic_svg(netlist, view=…, origin=…)`` a circuit (the mobility netlist or
its force–voltage dual), ``views(reading)`` all three keyed alike.  They lay
out one geometry (:mod:`.geometry`) on rails (:mod:`.layout`) that
:func:`overlaps` checks and both backends (:mod:`.svg`, :mod:`.mpl`) draw.
Each drawn element is ``<g class="el" data-el=KEY>`` (its symbol and label
only); a subcircuit instance is ``<g class="inst" data-inst=NAME>`` with its
inside in ``<g class="expansion" data-inst=NAME display="none">`` (a page's CSS
rule on the class overrides the attribute to show it).
"""
from __future__ import annotations

from .geometry import Drawing, overlaps
from .mechanical import mechanical_drawing, mechanical_svg
from .schematic import schematic_drawing, schematic_svg
from .svg import to_svg
from .views import Views, dual_origin, views

__all__ = ["Drawing", "Views", "dual_origin", "mechanical_drawing", "mechanical_svg",
           "overlaps", "schematic_drawing", "schematic_svg", "to_svg", "views"]
