"""The circuit of any netlist, drawn on rails: ``schematic_svg``.

Every element of the flattened netlist is one ``g.el`` keyed by its
``Element.key``; a bundled two-port of ``netlists/lib/twoports.lib`` (motor,
transformer, gyrator, …) or an element of ``netlists/lib/nonlinear.lib`` (end-stop,
friction, asymmetric damper) is one labelled box keyed by its instance name, its
inside not drawn; a user subcircuit instance is a ``g.inst`` box whose inside
is a hidden ``g.expansion`` of the same ``<svg>`` (nested instances nest).  In
the force–voltage view ``origin`` maps each dual element to the mobility key it
stands for; the others (ammeters, coupling transformers) are ``g.el.aux``.
"""
from __future__ import annotations

from typing import Mapping

from .. import elements as el
from ..analogy import text as tx
from ..analogy.nonlinear import declared  # the one test of "a nonlinear library element"
from ..analogy.reading import _is_library  # the one test of "a bundled two-port"
from ..netlist import Instance, Netlist
from .geometry import Drawing
from .layout import Item, Region
from .scene import Node, compose
from .svg import to_svg
from .symbols_elec import ELECTRICAL

__all__ = ["schematic_drawing", "schematic_svg", "si", "Hierarchy"]

_PREFIX = {"f": "f", "p": "p", "n": "n", "u": "µ", "m": "m", "k": "k", "meg": "M", "g": "G",
           "t": "T"}
VIEWS = ("mobility", "force-voltage")


def si(x: float, unit: str) -> str:
    """A circuit value with an SI prefix and its unit, three digits: ``66.7 µH``."""
    text = tx.short(x)
    for suffix in ("meg", "f", "p", "n", "u", "m", "k", "g", "t"):
        if text.endswith(suffix) and text[:-len(suffix)].replace(".", "").lstrip("-").isdigit():
            return f"{text[:-len(suffix)]} {_PREFIX[suffix]}{unit}"
    return f"{text} {unit}"


class Hierarchy:
    """Which elements and instances a netlist draws in each scope.

    ``library`` holds the instances of bundled two-ports and of the nonlinear
    elements of ``lib/nonlinear.lib`` (drawn as boxes, their inside skipped); the
    other instances are user subcircuits (drawn as boxes with an expansion).
    """

    def __init__(self, netlist: Netlist):
        self.netlist = netlist
        self.library = {i.name for i in netlist.instances
                        if _is_library(netlist, i) or declared(netlist, i) is not None}
        self.instances = [i for i in netlist.instances if not self._in_library(i.scope)]

    def _in_library(self, scope: str) -> bool:
        return any(scope == x or scope.startswith(x + ".") for x in self.library)

    def elements(self, scope: str) -> list[el.Element]:
        return [e for e in self.netlist.elements if e.scope == scope]

    def children(self, scope: str) -> list[Instance]:
        return [i for i in self.instances if i.scope == scope]

    def keys(self) -> list[str]:
        """Every key a complete view draws once: elements outside library two-ports and
        the library instances."""
        return ([e.key for e in self.netlist.elements if not self._in_library(e.scope)]
                + sorted(self.library))


def local(name: str) -> str:
    """The name inside its subcircuit: ``c.xh.cm1`` → ``cm1``."""
    return name.split(".")[-1]


def _source(e: el.Source, unit: str) -> str:
    bits = []
    if e.dc is not None and (e.dc or not e.ac_mag):
        bits.append(f"dc {e.dc:g}")
    if e.ac_mag or e.ac_phase:
        bits.append(f"ac {e.ac_mag:g}" + (f"∠{e.ac_phase:g}°" if e.ac_phase else ""))
    if e.waveform is not None:
        bits.append(e.waveform.keyword)
    return " ".join(bits or ["0"]) + f" {unit}"


def element_item(e: el.Element, key: str, cls: str = "el",
                 hier: Hierarchy | None = None) -> Item:
    """The item of one primitive element in a circuit view."""
    name = local(e.name) if e.scope else e.name
    if isinstance(e, el.Resistor):
        return Item(key, e.nodes, "R", (name, si(e.value, "Ω")), cls)
    if isinstance(e, el.Inductor):
        return Item(key, e.nodes, "L", (name, si(e.value, "H")), cls)
    if isinstance(e, el.Capacitor):
        return Item(key, e.nodes, "C", (name, si(e.value, "F")), cls)
    if isinstance(e, el.VoltageSource):
        return Item(key, e.nodes, "V", (name, _source(e, "V")), cls)
    if isinstance(e, el.CurrentSource):
        return Item(key, e.nodes, "I", (name, _source(e, "A")), cls)
    if isinstance(e, (el.VCVS, el.VCCS)):
        ctrl = f"v({e.nodes[2]},{e.nodes[3]})"
        gain = f"{e.value:g}" + (" S" if isinstance(e, el.VCCS) else "")
        return Item(key, e.nodes[:2], e.letter.upper(), (name, f"{gain}·{ctrl}"), cls)
    if isinstance(e, (el.CCCS, el.CCVS)):
        gain = f"{e.value:g}" + (" Ω" if isinstance(e, el.CCVS) else "")
        return Item(key, e.nodes[:2], e.letter.upper(), (name, f"{gain}·i({e.control})"),
                    cls)
    if isinstance(e, el.Mutual) and hier is not None:
        coupled = [x for x in hier.netlist.elements if x.key in
                   {n.lower() for n in e.inductors}]
        nodes = coupled[0].nodes if coupled else ("0",)
        return Item(key, nodes, "box", (name, f"{' ↔ '.join(e.inductors)}", f"k = {e.value:g}"),
                    cls)
    return Item(key, tuple(e.nodes) or ("0",), "box", (name, type(e).__name__), cls)


def instance_item(inst: Instance, key: str, cls: str = "el") -> Item:
    """A bundled two-port (or a user subcircuit's box, ``cls="inst"``)."""
    params = " ".join(f"{k}={v:.4g}" for k, v in inst.params)
    label = (inst.local_name or inst.name, inst.subckt) + ((params,) if params else ())
    return Item(key, inst.nodes, "box", label, cls, inst.name if cls == "inst" else "")


def _first_source(elements: list[el.Element]) -> tuple[str, ...]:
    for e in elements:
        if isinstance(e, (el.VoltageSource, el.CurrentSource)):
            return tuple(n for n in e.nodes if n != el.GROUND)
    return ()


def _circuit_node(hier: Hierarchy, scope: str, origin: Mapping[str, str] | None,
                  title: str, start: tuple[str, ...]) -> Node:
    items: list[Item] = []
    elements = [e for e in hier.elements(scope)]
    for e in elements:
        if origin is None:
            items.append(element_item(e, e.key, hier=hier))
        elif e.key in origin:
            items.append(element_item(e, origin[e.key], hier=hier))
        else:
            items.append(element_item(e, "", "el aux", hier))
    expansions = []
    for inst in hier.children(scope):
        if inst.name in hier.library:
            key = inst.name if origin is None else origin.get(inst.name, "")
            items.append(instance_item(inst, key, "el" if key else "el aux"))
            continue
        items.append(instance_item(inst, inst.name, "inst"))
        sub = _circuit_node(hier, inst.name, origin, f"{inst.local_name or inst.name}: "
                            f"{inst.subckt} ({', '.join(inst.nodes)})", inst.nodes)
        expansions.append((inst.name, sub))
    region = Region(title, tuple(items), "electrical", start or _first_source(elements))
    return Node(region, (), tuple(expansions))


def schematic_drawing(netlist: Netlist, *, view: str = "mobility",
                      origin: Mapping[str, str] | None = None,
                      title: str | None = None) -> Drawing:
    """The circuit of a netlist as a :class:`~circuits.drawing.geometry.Drawing`.

    Parameters
    ----------
    netlist : Netlist
        Any parsed netlist.
    view : {"mobility", "force-voltage"}
        The ``data-view`` of the drawing.
    origin : mapping of str to str, optional
        Dual element key (or two-port instance name) → the mobility key it
        stands for; elements not in it are auxiliary (``g.el.aux``,
        ``data-el=""``).  ``None``: every element is keyed by itself.
    title : str, optional
        Title of the main region (default: the netlist's title).
    """
    if view not in VIEWS:
        raise ValueError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")
    hier = Hierarchy(netlist)
    root = _circuit_node(hier, "", origin, title or netlist.title, ())
    return compose(root, ELECTRICAL, view, netlist.title)


def schematic_svg(netlist: Netlist, *, view: str = "mobility",
                  origin: Mapping[str, str] | None = None, title: str | None = None) -> str:
    """The circuit of a netlist as one ``<svg data-view=…>`` element (text).

    See :func:`schematic_drawing` for the parameters.
    """
    return to_svg(schematic_drawing(netlist, view=view, origin=origin, title=title))
