"""A force-current (mobility) netlist read back as mechanics.

Each element gets one reading, stated in words; where a circuit element could
mean two things the rule is applied and said, never guessed silently:

* a capacitor with one node on ground is a **mass** (an inerter to the inertial
  frame is the same physics); between two other nodes it is an **inerter**;
* a single capacitor between the two mechanical points of a ``motor`` is that
  mechatronic inerter's ball-screw inertance (the same physics as a separate
  inerter there);
* R, L, C reached from a ``motor``'s electrical port (without passing through
  the mechanics) form its external network and stay electrical;
* a unity-gain E is a one-way velocity follower, or — with a current source and
  a 1 H inductor alone on its controlling node — a displacement source.

Impossible readings (negative mass, stiffness or damping, a rigid link, other
controlled sources, non-motor two-ports, mutual inductance) are errors naming
the line, all reported together as one :class:`~circuits.errors.NetlistError`;
``strict=False`` instead reads what can be read and lists the rest as
:class:`~circuits.analogy.records.Unread` (key, reason, location).
"""
from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

from .. import elements as el
from ..errors import Diagnostic, DiagnosticSink, NetlistError, SourceLoc
from ..lexer import card_text
from ..netlist import Instance, Netlist
from ..writer import TWO_PORT_BODIES
from . import nonlinear as nl
from . import text as tx
from .mechanics import (
    Damper,
    DisplacementSource,
    ElectricalElement,
    Follower,
    ForceSource,
    Inerter,
    Mass,
    MechanicalElement,
    MechanicalError,
    MechatronicInerter,
    Spring,
    VelocitySource,
)
from .network import MechanicalNetwork
from .patterns import displacement_patterns, field_loc
from .records import ElementReading, NodeReading, Unread

__all__ = ["ElementReading", "NodeReading", "Reading", "Unread", "read_mechanical"]

NOTE_MASS = ("A capacitor with one node on ground (0) is read as a mass at its other node: "
             "an inerter to the inertial frame would be the same physics, so it is a mass.")
NOTE_INERTER = ("A capacitor between two nodes other than ground is an inerter (force = "
                "b × relative acceleration), not a mass: a mass is always referenced to the "
                "inertial frame.")
NOTE_FOLLOWER = ("A unity-gain E is a one-way coupling: its output point follows the sensed "
                 "velocity without loading the sensed point (no reaction force).")
NOTE_MOTOR = ("A motor (library subcircuit 'motor') is an ideal transformer of ratio "
              "K = √km: e = K·v, F = K·i, so its mechanical admittance is km·Y_e(s) of the "
              "electrical network on its other port (Formula 14: c = km/R, k = km/L, b = km·C).")
NOTE_DISPLACEMENT = ("A current source and a 1 H inductor alone on a node sensed by a "
                     "unity-gain E are read as a displacement source: the inductor turns the "
                     "current x(t) into the velocity dx/dt.")
_REJECTED = {
    "transformer": "an ideal transformer between mechanical points would be a lever; it has "
                   "no reading here (only the motor two-port is read)",
    "gyrator": "a gyrator has no mechanical reading in the force-current analogy",
    "motor_fv": "'motor_fv' is the motor's force-voltage (gyrator) form; in a force-current "
                "netlist the motor is the transformer 'motor' (a gyrator here would give "
                "F/v = Z_e/km, orders of magnitude off)",
}


@dataclass(frozen=True)
class Reading:
    """The mechanical reading of a mobility netlist.

    Attributes
    ----------
    network : MechanicalNetwork
        The mechanics (SI units), element names taken from the netlist names
        without their SPICE letter (``Lk1`` → spring ``k1``, ``C.xh.cm1`` →
        mass ``xh.m1``).
    elements, nodes : tuples of ElementReading, NodeReading
        What each card and each node means, in file order.
    notes : tuple of str
        The rules applied where a reading could be ambiguous.
    warnings : tuple of Diagnostic
        Elements without a mechanical effect (zero capacitance), dropped.
    netlist : Netlist
        The netlist that was read.
    unread : tuple of Unread
        Elements with no mechanical reading, in file order (``strict=False`` only).
    nonlinear : tuple of NonlinearElement
        Instances of ``lib/nonlinear.lib`` (end-stops, friction, asymmetric dampers), in
        file order; they are not in :attr:`network` (no Y(s), no force–voltage dual).
    """

    network: MechanicalNetwork
    elements: tuple[ElementReading, ...]
    nodes: tuple[NodeReading, ...]
    notes: tuple[str, ...]
    warnings: tuple[Diagnostic, ...]
    netlist: Netlist = field(repr=False, compare=False)
    unread: tuple[Unread, ...] = ()
    nonlinear: tuple[nl.NonlinearElement, ...] = ()

    def cards_of(self, element: str) -> tuple[str, ...]:
        """Netlist names (as written) of the cards read as mechanical ``element``."""
        return tuple(r.card.split()[0] for r in self.elements
                     if r.element is not None and r.element.lower() == element.lower())


def _is_library(netlist: Netlist, inst: Instance) -> bool:
    spec = TWO_PORT_BODIES.get(inst.subckt)
    if spec is None:
        return False
    s = netlist.subckt(inst.subckt)
    body = tuple(" ".join(card_text(c.tokens).lower().split()) for c in s.body)
    return (s.ports, body, [n for n, _ in s.default_text]) == (spec[0], spec[1], [spec[2]])


class _Reader:
    """State of one :func:`read_mechanical` call."""

    def __init__(self, netlist: Netlist):
        self.net = netlist
        self.sink = DiagnosticSink()
        self.glob = {p.name: p.value for p in netlist.params}
        self.mech: list[tuple[MechanicalElement, el.Element | Instance]] = []
        self.readings: dict[int, ElementReading] = {}   # position in file -> reading
        self.order: dict[str, int] = {e.key: i for i, e in enumerate(netlist.elements)}
        self.notes: list[str] = []
        self.names: set[str] = set()
        self.cards: set[str] = set()
        self.aux: dict[str, str] = {}   # derivative node of a displacement source -> its name
        self.unread: dict[str, Unread] = {}   # key -> why it has no reading (all errors)
        self.nonlinear: list[tuple[nl.NonlinearElement, Instance]] = []
        self.nl_nodes: list[NodeReading] = []

    def instance_name(self, inst: Instance) -> str:
        """An instance's mechanical name: its card name without the X (``Xm`` → ``m``)."""
        name = (f"{inst.scope}." if inst.scope else "") + (inst.local_name[1:] or inst.name)
        if name.lower() in self.names:
            name = inst.name
        self.names.add(name.lower())
        return name

    # -- naming and values
    def name(self, e: el.Element, electrical: bool = False) -> str:
        """The netlist name without its letter (``Lk1`` → ``k1``), unless that is taken.

        Mechanical names must be unique among themselves; electrical ones as cards
        (letter + name), so ``Le`` and ``Ce`` become ``e`` and ``e``.
        """
        if e.scope:
            local = e.name[len(e.scope) + 3:]
            wanted = f"{e.scope}.{local[1:] or local}"
        else:
            wanted = e.name[1:] or e.name
        key = (e.letter + wanted).lower() if electrical else wanted.lower()
        taken = self.cards if electrical else self.names
        if key in taken:
            wanted = e.name
            key = (e.letter + wanted).lower() if electrical else wanted.lower()
        taken.add(key)
        return wanted

    def value(self, e: el.TwoTerminal, inverse: bool) -> float:
        """Mechanical value; exactly the .param when the card is ``{p}`` or ``{1/p}``."""
        expr = (e.expr or "").replace(" ", "").lower()
        if inverse and expr.startswith("1/") and expr[2:] in self.glob:
            p = self.glob[expr[2:]]
            if p != 0 and 1.0 / p == e.value:
                return p
        if not inverse and expr in self.glob and self.glob[expr] == e.value:
            return self.glob[expr]
        return 1.0 / e.value if inverse else e.value

    def where(self, e: el.Element) -> str:
        inst = next((i for i in self.net.instances if i.name == e.scope), None)
        return f" (in {inst.local_name}, line {inst.loc.line})" if inst else ""

    def error(self, e: el.Element | Instance, message: str, loc: SourceLoc | None = None) -> None:
        if isinstance(e, Instance):
            self.sink.error(loc or e.loc, f"{e.local_name or e.name}: {message}")
        else:
            self.sink.error(loc or e.loc, f"{e.name}: {message}{self.where(e)}")
        key = e.name if isinstance(e, Instance) else e.key
        old = self.unread.get(key)
        self.unread[key] = Unread(key, f"{old.reason}; {message}" if old else message, e.loc)

    def say(self, e: el.Element | Instance, statement: str, element: str | None) -> None:
        key = e.name if isinstance(e, Instance) else e.key
        self.readings[self.position(e)] = ElementReading(tx.card(e), statement, element, e.loc, key)

    def position(self, e: el.Element | Instance) -> int:
        """File order of an element; an instance stands where its first element stood."""
        if isinstance(e, Instance):
            return min((self.order[x.key] for x in self.net.elements if x.scope == e.name),
                       default=len(self.order))
        return self.order[e.key]

    def keep(self, m: MechanicalElement, source: el.Element | Instance) -> None:
        self.mech.append((m, source))


def read_mechanical(netlist: Netlist, strict: bool = True) -> Reading:
    """Read a force-current (mobility) netlist as a mechanical network.

    Parameters
    ----------
    netlist : Netlist
        Written in the mobility convention: node voltage = velocity [m/s],
        current = force [N], ground = the inertial frame.
    strict : bool
        True: any impossible reading is an error.  False: read what can be read
        and list the rest in :attr:`Reading.unread` (key, reason, location).

    Returns
    -------
    Reading
        The network, each element's and node's reading, and the notes.

    Raises
    ------
    NetlistError
        Strict only: every impossible reading, each as ``path:line:col: error: ...``.
    """
    r = _Reader(netlist)
    lib = {i.name: i for i in netlist.instances if _is_library(netlist, i)}
    for inst in lib.values():
        if inst.subckt != "motor":
            r.error(inst, _REJECTED[inst.subckt])
    found = {i.name: (i, c) for i in netlist.instances if (c := nl.declared(netlist, i))}
    rest = [e for e in netlist.elements if e.scope not in lib and e.scope not in found]
    motors = [i for i in lib.values() if i.subckt == "motor"]
    owner = _domains(r, rest, motors)
    displacement = displacement_patterns(rest, owner)
    consumed = {x.key for trio in displacement.values() for x in trio[1:]}
    networks: dict[str, list[tuple[ElectricalElement, el.Element]]] = defaultdict(list)
    kinds: set[str] = set()
    for e in rest:
        if e.key in consumed:
            continue
        if isinstance(e, el.Mutual):
            r.error(e, "mutual inductance couples two springs' forces through a field; it has "
                       "no mechanical reading")
            continue
        m = next((owner[n] for n in e.nodes if n in owner), None)
        if m is not None:
            _electrical(r, e, m, networks)
        else:
            kinds |= _mechanical(r, e, displacement.get(e.key))
    _motors(r, motors, networks)
    _nonlinear(r, found.values())
    if strict:
        r.sink.raise_if_errors()
    rules = [note for kind, note in (("mass", NOTE_MASS), ("inerter", NOTE_INERTER),
                                     ("follower", NOTE_FOLLOWER),
                                     ("displacement", NOTE_DISPLACEMENT)) if kind in kinds]
    r.notes[:0] = rules + ([NOTE_MOTOR] if motors else []) + ([nl.NOTE] if found else [])
    network = _network(r, strict)
    nodes = tx.node_readings(network, r.aux) + tuple(r.nl_nodes)
    unread = sorted(r.unread.values(), key=lambda u: (u.loc.path, u.loc.line, u.loc.col))
    return Reading(network, tuple(v for _, v in sorted(r.readings.items())), nodes,
                   tuple(dict.fromkeys(r.notes)), tuple(r.sink.warnings), netlist,
                   () if strict else tuple(unread),
                   tuple(m for m, i in sorted(r.nonlinear, key=lambda mi: r.position(mi[1]))))


def _network(r: _Reader, strict: bool) -> MechanicalNetwork:
    """The network of the kept elements; tolerant: drop each element it refuses, retry."""
    while True:
        try:
            ordered = sorted(r.mech, key=lambda ms: r.position(ms[1]))
            return MechanicalNetwork(tuple(m for m, _ in ordered), r.net.title)
        except MechanicalError as exc:   # e.g. a follower sensing a point nothing else touches
            k = next((k for k, (m, _) in enumerate(r.mech) if str(exc).startswith(m.name + ":")),
                     None)
            if strict or k is None:
                at = r.mech[k][1].loc if k is not None else (
                    r.net.elements[0].loc if r.net.elements else SourceLoc(r.net.path))
                raise NetlistError([Diagnostic(at, str(exc))]) from None
            r.readings.pop(r.position(r.mech[k][1]), None)
            r.error(r.mech.pop(k)[1], str(exc).split(": ", 1)[-1])


def _domains(r: _Reader, rest: list[el.Element], motors: list[Instance]) -> dict[str, str]:
    """Electrical node → the motor instance whose network it belongs to."""
    from networkx.utils import UnionFind  # networkx's: one union–find in the project
    uf = UnionFind()
    for e in rest:
        ns = [n for n in e.nodes if n != el.GROUND]
        for n in ns:
            uf[n]
        for a, b in zip(ns, ns[1:]):
            uf.union(a, b)
    claimed: dict[str, Instance] = {}
    for m in motors:
        mp, mn, ep, en = m.nodes
        if ep == en:
            r.error(m, f"its electrical port is shorted (both terminals on '{ep}')")
            continue
        mech = {uf[n] for n in (mp, mn) if n != el.GROUND}
        elec = {uf[n] for n in (ep, en) if n != el.GROUND}
        if mech & elec:
            r.error(m, f"its electrical port ({ep}, {en}) is connected to its mechanical side "
                       f"({mp}, {mn}) through other elements; the electrical network must be "
                       "separate")
            continue
        for root in elec:
            if root in claimed:
                r.error(m, f"shares its electrical network with {claimed[root].local_name}; "
                           "each motor needs its own")
            claimed[root] = m
    for m in motors:
        other = next((claimed[uf[n]] for n in m.nodes[:2] if n != el.GROUND
                      and uf[n] in claimed), None)
        if other is not None:
            r.error(m, f"its mechanical points are electrical nodes of motor "
                       f"{other.local_name}'s network")
    nodes = {n for e in rest for n in e.nodes if n != el.GROUND}
    nodes |= {n for m in motors for n in m.nodes[2:] if n != el.GROUND}
    return {n: claimed[uf[n]].name for n in nodes if uf[n] in claimed}


def _electrical(r: _Reader, e: el.Element, motor: str,
                networks: dict[str, list[tuple[ElectricalElement, el.Element]]]) -> None:
    local = motor.split(".")[-1][1:] or motor
    if not isinstance(e, (el.Resistor, el.Inductor, el.Capacitor)):
        r.error(e, f"{type(e).__name__} in the electrical network of motor {local}: only R, L "
                   "and C are read (a passive external network)")
        return
    kind = e.letter.upper()
    if e.value <= 0:
        r.error(e, f"{'negative' if e.value < 0 else 'zero'} {kind} = {e.value:g} in the "
                   f"electrical network of motor {local} is not passive", field_loc(e, 3))
        return
    name = r.name(e, electrical=True)
    ic = getattr(e, "ic", None)
    try:
        x = ElectricalElement(kind, name, e.nodes[0], e.nodes[1], e.value, ic)
    except MechanicalError as exc:
        r.error(e, str(exc))
        return
    networks[motor].append((x, e))
    r.say(e, tx.electrical_statement(x, local, None), None)


def _mechanical(r: _Reader, e: el.Element, trio) -> set[str]:
    """Read one element of the mechanical domain; returns the kinds of note it needs."""
    a, b = e.nodes[:2]
    if isinstance(e, (el.Resistor, el.Inductor, el.Capacitor)):
        return _passive(r, e)
    if a == b:
        r.error(e, f"both terminals on node '{a}': no mechanical reading")
        return set()
    try:
        if isinstance(e, el.VoltageSource):
            m = VelocitySource(r.name(e), a, b, e.dc, e.ac_mag, e.ac_phase, e.waveform)
        elif isinstance(e, el.CurrentSource):
            m = ForceSource(r.name(e), b, a, e.dc, e.ac_mag, e.ac_phase, e.waveform)
        elif isinstance(e, el.VCVS):
            if e.value != 1.0:
                r.error(e, f"gain {e.value:g}: only a unity-gain E (a follower, or the "
                           "derivative of a displacement source) has a mechanical reading",
                        field_loc(e, 5))
                return set()
            if trio is not None:
                src = trio[1]
                m = DisplacementSource(r.name(e), a, b, src.dc, src.ac_mag, src.ac_phase,
                                       src.waveform)
                r.keep(m, e)
                r.aux[e.nodes[2]] = m.name
                r.say(src, f"drives displacement source {m.name}: x(t) [m] = this current "
                           f"({tx.drive(m)})", m.name)
                r.say(trio[2], f"1 H: its voltage is dx/dt, the velocity of displacement "
                               f"source {m.name}", m.name)
                r.say(e, tx.statement(m), m.name)
                return {"displacement"}
            m = Follower(r.name(e), a, e.nodes[2], b, e.nodes[3])
        else:
            nonlinear = (" (a nonlinear force is read as an instance of lib/nonlinear.lib: "
                         "endstop, coulomb, asymdamper)" if e.letter == "b" else "")
            r.error(e, f"{type(e).__name__} ({e.letter.upper()}) has no mechanical reading: "
                       "only the motor two-port and a unity-gain E are read as controlled "
                       f"sources{nonlinear}")
            return set()
    except MechanicalError as exc:
        r.error(e, str(exc).split(": ", 1)[-1])
        return set()
    r.keep(m, e)
    r.say(e, tx.statement(m), m.name)
    return {"follower"} if isinstance(m, Follower) else set()


def _passive(r: _Reader, e: el.TwoTerminal) -> set[str]:
    a, b = e.nodes
    what = {"r": ("damping", "c = 1/R", "N·s/m"), "l": ("stiffness", "k = 1/L", "N/m"),
            "c": ("mass or inertance", "m = C", "kg")}[e.letter]
    if e.value < 0:
        mech = 1.0 / e.value if e.letter != "c" else e.value
        r.error(e, f"negative {what[0]}: {what[1]} = {mech:g} {what[2]} is impossible "
                   "(it must be > 0)", field_loc(e, 3))
        return set()
    if e.letter == "l" and e.value == 0:
        r.error(e, "zero inductance is an infinitely stiff spring (a rigid link): join the two "
                   "points into one node instead", field_loc(e, 3))
        return set()
    if a == b:
        r.error(e, f"both terminals on node '{a}': a {('damper', 'spring', 'capacitor')['rlc'.index(e.letter)]} "
                   "from a point to itself has no mechanical reading")
        return set()
    if e.letter == "c" and e.value == 0:
        r.sink.warning(field_loc(e, 3), f"{e.name}: zero capacitance: no mass or inertance; "
                       "dropped")
        r.say(e, "zero capacitance: no mechanical effect (dropped)", None)
        return set()
    name = r.name(e)
    ic = e.ic if isinstance(e, (el.Inductor, el.Capacitor)) else None
    try:
        if isinstance(e, el.Resistor):
            m: MechanicalElement = Damper(name, a, b, r.value(e, True))
            kind = set()
        elif isinstance(e, el.Inductor):
            m, kind = Spring(name, a, b, r.value(e, True), ic), set()
        elif el.GROUND in (a, b):
            node = b if a == el.GROUND else a
            v0 = None if ic is None else (ic if b == el.GROUND else -ic)
            m, kind = Mass(name, node, r.value(e, False), v0), {"mass"}
        else:
            m, kind = Inerter(name, a, b, r.value(e, False), ic), {"inerter"}
    except MechanicalError as exc:
        r.error(e, str(exc).split(": ", 1)[-1])
        return set()
    r.keep(m, e)
    r.say(e, tx.statement(m), m.name)
    return kind


def _motors(r: _Reader, motors: list[Instance], networks) -> None:
    """Build each motor's MechatronicInerter, merging a lone ball-screw capacitor."""
    for inst in motors:
        if any(d.loc == inst.loc for d in r.sink.errors):
            continue
        mp, mn, ep, en = inst.nodes
        name = r.instance_name(inst)
        inertance, iname = 0.0, None
        if el.GROUND not in (mp, mn):
            caps = [(k, m) for k, (m, src) in enumerate(r.mech) if isinstance(m, Inerter)
                    and {m.a, m.b} == {mp, mn}]
            if len(caps) == 1 and caps[0][1].v0 is None:
                k, cap = caps[0]
                inertance, iname = cap.inertance, cap.name
                src = r.mech.pop(k)[1]
                r.say(src, f"ball-screw inertance b = {tx.q(cap.inertance)} kg of mechatronic "
                           f"inerter {name} (the one inerter between the motor's points {mp} "
                           f"and {mn}; a separate inerter there is the same physics)", name)
                r.notes.append(f"{src.name} is read as the ball screw of {name}: it is the only "
                               f"inerter between {mp} and {mn}.")
            elif len(caps) > 1:
                r.notes.append(f"{len(caps)} inerters lie between the points of motor {name}; "
                               "none is taken as its ball screw (the physics is the same).")
        try:
            m = MechatronicInerter(name, mp, mn, inst.param("km"),
                                   tuple(x for x, _ in networks.get(inst.name, ())), (ep, en),
                                   inertance, iname)
        except MechanicalError as exc:
            r.error(inst, str(exc).split(": ", 1)[-1])
            continue
        r.keep(m, inst)
        r.say(inst, tx.statement(m), name)
        for x, src in networks.get(inst.name, ()):  # restate with the motor's constant
            r.say(src, tx.electrical_statement(x, name, m.km), None)


def _nonlinear(r: _Reader, found) -> None:
    """One element per instance of ``lib/nonlinear.lib``, its inside not read."""
    for inst, cls in found:
        name = r.instance_name(inst)
        try:
            m = nl.from_instance(cls, inst, name)
        except MechanicalError as exc:
            r.error(inst, str(exc).split(": ", 1)[-1])
            continue
        r.nonlinear.append((m, inst))
        r.say(inst, tx.statement(m), m.name)
        node = f"{inst.name}.{getattr(cls, 'displacement', '')}"
        if isinstance(m, nl.EndStop) and node in r.net.nodes:
            r.nl_nodes.append(NodeReading(node, f"displacement node of end-stop {m.name}: "
                                          f"voltage = x({m.a}) − x({m.b}) [m] (its integrator)",
                                          "auxiliary"))
