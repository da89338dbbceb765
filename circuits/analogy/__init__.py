"""The mechanical-electrical analogy, both ways and in both conventions.

* :mod:`~circuits.analogy.mechanics` — mechanical elements (mass, spring,
  damper, inerter, force/velocity/displacement sources, follower, mechatronic
  inerter) and the analogy table;
* :class:`MechanicalNetwork` — an immutable network that writes its
  force-current (mobility) netlist (:meth:`~MechanicalNetwork.to_net`, or a
  ``.subckt`` block, :meth:`~MechanicalNetwork.subckt_text`); :func:`mobility_cards`
  is the one card writer (``isd.synthesis`` and ``isd.synthesis.mechatronic`` write
  through it);
* :func:`read_mechanical` — a mobility netlist read back as mechanics, each
  element's reading stated, impossible readings reported with ``path:line:col``;
* :func:`to_force_voltage` — the force-voltage (impedance) netlist of a
  network, built without planarity from one loop per point and ideal
  transformers (see ``docs/analogy.md``).

``python -m circuits.analogy FILE [--dual] [--to mechanical] [-o OUT]`` is the
teaching command line.  Nothing here imports ``analog``, ``isd``, lcapy or
matplotlib.
"""
from .dual import ForceVoltage, to_force_voltage
from .mechanics import (
                        ANALOGY,
                        AnalogyRow,
                        Damper,
                        DisplacementSource,
                        ElectricalElement,
                        Follower,
                        ForceSource,
                        Inerter,
                        Mass,
                        MechanicalElement,
                        MechanicalError,
                        MechanicalSource,
                        MechatronicInerter,
                        Spring,
                        VelocitySource,
)
from .network import DEFAULT_AC, MechanicalNetwork, electrical, mobility_cards
from .reading import ElementReading, NodeReading, Reading, read_mechanical

__all__ = [
    "ANALOGY", "AnalogyRow", "Damper", "DisplacementSource", "ElectricalElement", "Follower",
    "ForceSource", "Inerter", "Mass", "MechanicalElement", "MechanicalError", "MechanicalSource",
    "MechatronicInerter", "Spring", "VelocitySource", "DEFAULT_AC", "MechanicalNetwork",
    "electrical", "mobility_cards", "ForceVoltage", "to_force_voltage", "ElementReading",
    "NodeReading", "Reading", "read_mechanical",
]
