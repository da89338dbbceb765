"""Netlists: SPICE-compatible text ⇄ an immutable netlist ⇄ its graph.

This layer has no numerics beyond reading values; it never imports ``analog``
or ``isd``, nor lcapy or matplotlib (those are loaded lazily by the writers
that need them).
"""
from .directives import (
                         AcSpec,
                         NoiseSpec,
                         OpSpec,
                         PrintSpec,
                         Probe,
                         PzSpec,
                         SensSpec,
                         SpSpec,
                         TranSpec,
)
from .elements import (
                         CCCS,
                         CCVS,
                         GROUND,
                         KINDS,
                         VCCS,
                         VCVS,
                         Capacitor,
                         CurrentSource,
                         Element,
                         Exp,
                         Inductor,
                         Mutual,
                         Pulse,
                         Pwl,
                         Resistor,
                         Sin,
                         Source,
                         Stamper,
                         TrNoise,
                         VoltageSource,
)
from .errors import CircuitError, Diagnostic, NetlistError, SourceLoc
from .netlist import Instance, Netlist, Param, SubcktDef
from .parser import parse_file, parse_string
from .units import format_value, parse_value

__all__ = [
    "AcSpec", "NoiseSpec", "OpSpec", "PrintSpec", "Probe", "PzSpec", "SensSpec", "SpSpec", "TranSpec", "CCCS", "CCVS", "GROUND",
    "KINDS", "VCCS", "VCVS", "Capacitor", "CurrentSource", "Element", "Inductor", "Mutual",
    "Exp", "Pulse", "Pwl", "Resistor", "Sin", "Source", "Stamper", "TrNoise", "VoltageSource",
    "CircuitError", "Diagnostic", "NetlistError", "SourceLoc", "Instance", "Netlist", "Param", "SubcktDef",
    "parse_file", "parse_string", "format_value", "parse_value",
]
