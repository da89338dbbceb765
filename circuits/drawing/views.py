"""The three views of one mobility netlist, keyed alike: mechanism, circuit, dual.

``dual_origin`` turns the dual writer's map (dual card → mechanical element and
part, :attr:`circuits.analogy.dual.ForceVoltage.origin`) into dual key →
mobility key, so a click on an element can light it in all three drawings.
"""
from __future__ import annotations

from dataclasses import dataclass

from .. import elements as el
from ..analogy.dual import ForceVoltage
from ..analogy.reading import Reading
from ..netlist import Instance
from .geometry import Drawing
from .mechanical import mechanical_drawing, reading_keys
from .schematic import schematic_drawing

__all__ = ["Views", "dual_origin", "views"]

#: which netlist element of a displacement source each dual part stands for
_DISPLACEMENT = {"": el.VCVS, "drive": el.CurrentSource, "derivative": el.Inductor}


def dual_origin(reading: Reading, fv: ForceVoltage) -> dict[str, str]:
    """Dual element key → the key of the mobility element it stands for.

    Parameters
    ----------
    reading : Reading
        The mechanical reading of the mobility netlist.
    fv : ForceVoltage
        ``reading.network.to_force_voltage()``.

    Returns
    -------
    dict of str to str
        Only the dual elements that stand for a mobility element (not the
        ammeters and the coupling transformers).
    """
    net = reading.netlist
    sources: dict[str, object] = {e.key: e for e in net.elements}
    sources.update({i.name: i for i in net.instances})
    by_name: dict[str, list[str]] = {}
    for key, r in reading_keys(reading).items():
        if r.element is not None:
            by_name.setdefault(r.element, []).append(key)
    motors = {m.name: m for m in reading.network.elements if hasattr(m, "network")}
    out = {}
    for dual_key, (name, part) in fv.origin.items():
        keys = by_name.get(name, [])
        if name in motors and part not in ("", "inertance"):
            x = next(x for x in motors[name].network if x.card_name == part)
            keys = [e.key for e in net.elements if e.letter == x.kind.lower()
                    and tuple(e.nodes) == x.nodes and e.value == x.value]
        elif name in motors:
            want = Instance if part == "" else el.Capacitor
            keys = [k for k in keys if isinstance(sources[k], want)]
        elif part in _DISPLACEMENT and len(keys) > 1:
            keys = [k for k in keys if isinstance(sources[k], _DISPLACEMENT[part])]
        if keys:
            out[dual_key] = keys[0]
    return out


@dataclass(frozen=True)
class Views:
    """The mechanical, mobility and force–voltage drawings of one netlist."""

    mechanical: Drawing
    mobility: Drawing
    force_voltage: Drawing


def views(reading: Reading) -> Views:
    """All three views of a reading's netlist (the dual from its mechanics)."""
    fv = reading.network.to_force_voltage()
    dual = fv.netlist(f"{reading.netlist.path or '<netlist>'} (force-voltage)")
    return Views(mechanical_drawing(reading),
                 schematic_drawing(reading.netlist, view="mobility"),
                 schematic_drawing(dual, view="force-voltage", origin=dual_origin(reading, fv),
                                   title=f"force–voltage dual: {reading.netlist.title}"))
