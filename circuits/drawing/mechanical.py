"""The mechanism a mobility netlist stands for: ``mechanical_svg(reading)``.

Drawn from a :class:`~circuits.analogy.reading.Reading`: the inertial frame
hatched at the bottom, each moving point a rail named as its body (seat,
pelvis, …), a mass as the block on its body's rail, springs, dashpots and
inerters between rails, sources as arrows into the point they drive, a
mechatronic inerter's motor as a box whose electrical network is drawn beside
the mechanism, an end-stop, a friction element or an asymmetric damper of
``lib/nonlinear.lib`` as a labelled box between its two points.  Keys are the mobility netlist's (``Element.key``, or the motor
instance's name); the ball-screw capacitor a reading merged into its motor is
drawn as the inerter it is.  An element with no mechanical reading is left out
and returned in ``Drawing.unread`` with the reason, never raised.
"""
from __future__ import annotations

from .. import elements as el
from ..analogy import text as tx
from ..analogy.mechanics import (
    Damper,
    DisplacementSource,
    Follower,
    ForceSource,
    Inerter,
    Mass,
    MechatronicInerter,
    Spring,
    VelocitySource,
)
from ..analogy.nonlinear import AsymmetricDamper, CoulombFriction, EndStop, NonlinearElement
from ..analogy.reading import Reading
from ..netlist import Instance
from .geometry import Drawing
from .layout import Item, Region
from .scene import Node, compose
from .schematic import Hierarchy, element_item, local
from .svg import to_svg
from .symbols_elec import ELECTRICAL
from .symbols_mech import MECHANICAL

__all__ = ["mechanical_drawing", "mechanical_svg", "reading_keys", "NO_READING"]

NO_READING = "no mechanical reading"
_SYMBOLS = {**MECHANICAL, **ELECTRICAL}


def reading_keys(reading: Reading) -> dict[str, object]:
    """Mobility key → its :class:`~circuits.analogy.records.ElementReading`.

    A reading names each card by its compact card text (``tx.card``); the same
    function applied to the netlist's elements and instances gives the key back.
    """
    net = reading.netlist
    by_card = {tx.card(e): e.key for e in net.elements}
    by_card.update({tx.card(i): i.name for i in net.instances})
    return {by_card[r.card]: r for r in reading.elements if r.card in by_card}


def _unread_reasons(reading: Reading) -> dict[str, str]:
    """Reasons a tolerant reading gives for what it could not read (duck-typed:
    records with ``key`` and ``reason``, or (key, reason) pairs)."""
    out = {}
    for rec in getattr(reading, "unread", ()) or ():
        key = getattr(rec, "key", None) or rec[0]
        out[str(key).lower()] = getattr(rec, "reason", None) or str(rec[1])
    return out


def body_name(node: str) -> str:
    """A point's body name: its node name inside its subcircuit (``xh.pelvis`` → pelvis)."""
    return "frame" if node == el.GROUND else local(node)


def _item(key: str, m, source, label0: str) -> Item | str:
    """The item of one mechanical element, or why it is not drawn."""
    if isinstance(m, Mass):
        return Item(key, (m.node,), "mass", (body_name(m.node), f"m = {tx.q(m.m)} kg"))
    if isinstance(m, (Spring, Damper, Inerter)):
        return Item(key, (m.a, m.b), m.kind, (label0, f"{m.symbol} = {tx.q(m.value)} {m.unit}"))
    if isinstance(m, VelocitySource):
        return Item(key, (m.ref, m.node), "velocity", (label0, f"v: {tx.drive(m)}"))
    if isinstance(m, ForceSource):
        return Item(key, (m.ref, m.node), "force", (label0, f"F: {tx.drive(m)}"))
    if isinstance(m, DisplacementSource):
        if not isinstance(source, el.VCVS):
            return f"part of displacement source {m.name} (drawn as its arrow)"
        return Item(key, (m.ref, m.node), "displacement", (label0, f"x: {tx.drive(m)}"))
    if isinstance(m, Follower):
        return Item(key, (m.ref, m.node), "follower", (label0, f"follows v({m.ctrl})"))
    if isinstance(m, NonlinearElement):
        return Item(key, (m.a, m.b), "box", (label0,) + _nonlinear_label(m))
    if isinstance(m, MechatronicInerter):
        if isinstance(source, Instance):
            ep, en = m.terminals
            return Item(key, (m.a, m.b), "box", (label0, "motor", f"km = {tx.q(m.km)} H·N/m",
                                                 f"network ({ep}, {en}) →"))
        return Item(key, (m.a, m.b), "inerter", (local(m.inertance_name or label0),
                                                 f"ball screw b = {tx.q(m.inertance)} kg"))
    return NO_READING  # pragma: no cover - every element kind is listed above


def _nonlinear_label(m: NonlinearElement) -> tuple[str, ...]:
    """The kind and value lines of a nonlinear element's box (three lines)."""
    if isinstance(m, EndStop):
        return (f"end-stop ±{tx.eng(m.gap, 'm')}", f"k = {tx.eng(m.k, 'N/m')}",
                f"c = {tx.eng(m.c, 'N·s/m')}")
    if isinstance(m, CoulombFriction):
        return (m.kind, f"F0 = {tx.eng(m.f0, 'N')}", f"v0 = {tx.eng(m.v0, 'm/s')}")
    if isinstance(m, AsymmetricDamper):
        return (m.kind, f"cc = {tx.eng(m.cc, 'N·s/m')}", f"cr = {tx.eng(m.cr, 'N·s/m')}")
    return ()  # pragma: no cover - every kind of the library is listed above


class _Builder:
    """State of one mechanical drawing: which key goes where."""

    def __init__(self, reading: Reading):
        self.reading = reading
        self.hier = Hierarchy(reading.netlist)
        self.readings = reading_keys(reading)
        self.mech = {m.name: m for m in reading.network.elements + reading.nonlinear}
        self.motors = [m for m in reading.network.elements if isinstance(m, MechatronicInerter)]
        self.told = _unread_reasons(reading)
        self.unread: list[tuple[str, str]] = []

    def classify(self, key: str, source) -> tuple[str, Item | None]:
        """("mech" | motor name, item), or ("", None) when the key is left out."""
        r = self.readings.get(key)
        if r is None:
            self.unread.append((key, self.told.get(key, NO_READING)))
            return "", None
        m = self.mech.get(r.element) if r.element else None
        if m is None:
            motor = next((x for x in self.motors if isinstance(source, el.Element)
                          and set(source.nodes) <= set(x.electrical_nodes) | {el.GROUND}), None)
            if motor is not None and r.statement.startswith("electrical"):
                return motor.name, element_item(source, key)
            self.unread.append((key, r.statement))
            return "", None
        # a mechanical element is called by its mechanical name (k1, not Lk1); the
        # motor by its instance card (Xm), as the reading's statement does
        name = source.local_name if isinstance(source, Instance) else local(m.name)
        got = _item(key, m, source, name)
        if isinstance(got, str):
            self.unread.append((key, got))
            return "", None
        return "mech", got

    def node(self, scope: str, title: str, start: tuple[str, ...]) -> Node:
        items: list[Item] = []
        networks: dict[str, list[Item]] = {}
        expansions = []
        sources: list = list(self.hier.elements(scope))
        for inst in self.hier.children(scope):
            if inst.name in self.hier.library:
                sources.append(inst)
        for s in sorted(sources, key=lambda s: self.reading.netlist.elements.index(s)
                        if isinstance(s, el.Element) else self._position(s)):
            key = s.key if isinstance(s, el.Element) else s.name
            where, item = self.classify(key, s)
            if item is None:
                continue
            (items if where == "mech" else networks.setdefault(where, [])).append(item)
        for inst in self.hier.children(scope):
            if inst.name in self.hier.library:
                continue
            label = (inst.local_name or inst.name, inst.subckt)
            items.append(Item(inst.name, inst.nodes, "box", label, "inst", inst.name))
            expansions.append((inst.name, self.node(
                inst.name, f"{label[0]}: {inst.subckt} at {', '.join(map(body_name, inst.nodes))}",
                inst.nodes)))
        names = {n: body_name(n) for it in items for n in it.nodes}
        beside = []
        for motor, its in networks.items():
            m = self.mech[motor]
            beside.append(Node(Region(f"electrical network of motor {motor} (port "
                                      f"{m.terminals[0]}, {m.terminals[1]})", tuple(its),
                                      "electrical", m.terminals)))
        region = Region(title, tuple(items), "frame", start or _driven(items), names)
        return Node(region, tuple(beside), tuple(expansions))

    def _position(self, inst: Instance) -> int:
        """Where an instance stands in file order: at its first element."""
        elements = self.reading.netlist.elements
        return min((k for k, e in enumerate(elements) if e.scope == inst.name),
                   default=len(elements))


def _driven(items: list[Item]) -> tuple[str, ...]:
    """The points the sources drive: where the breadth-first order starts."""
    return tuple(it.nodes[1] for it in items
                 if it.symbol in ("velocity", "force", "displacement", "follower"))


def mechanical_drawing(reading: Reading, title: str | None = None) -> Drawing:
    """The mechanism of a reading as a :class:`~circuits.drawing.geometry.Drawing`.

    Parameters
    ----------
    reading : Reading
        From :func:`circuits.analogy.read_mechanical`.
    title : str, optional
        Title of the main region (default: the netlist's title).

    Returns
    -------
    Drawing
        ``view="mechanical"``; ``unread`` lists (key, reason) of every element
        of the netlist left out (no mechanical reading).
    """
    b = _Builder(reading)
    root = b.node("", title or reading.netlist.title, ())
    return compose(root, _SYMBOLS, "mechanical", reading.netlist.title, tuple(b.unread))


def mechanical_svg(reading: Reading, title: str | None = None) -> str:
    """The mechanism of a reading as one ``<svg data-view="mechanical">`` element.

    The keys left out, with the reason, are :func:`mechanical_drawing`'s ``unread``.
    """
    return to_svg(mechanical_drawing(reading, title))
