"""The mechanical network and its force-current (mobility) netlist."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence

from ..elements import GROUND
from ..netlist import Netlist
from ..parser import parse_string
from . import spice
from .dual import to_force_voltage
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
    normal_node,
)
from .spice import DEFAULT_AC, two_port_text

_HEADER = """\
* Force-current (mobility) analogy: node voltage = velocity [m/s], branch current =
* force [N], node 0 = the inertial frame.  mass m: C = m to ground; spring k: L = 1/k;
* damper c: R = 1/c; inerter b: C = b between two nodes; force source: I; velocity
* source: V; motor (e = K*v, F = K*i): ideal transformer of ratio K = sqrt(km)."""


@dataclass(frozen=True)
class MechanicalNetwork:
    """An immutable translational mechanical network.

    Build it from a list, ``MechanicalNetwork((Mass("m1", "seat", 22), ...))``,
    or step by step, ``MechanicalNetwork().mass("m1", "seat", 22).spring(...)``
    (each method returns a new network).  Units: kg, N/m, N·s/m, N, m/s, m.

    Parameters
    ----------
    elements : tuple of MechanicalElement
        In order; names unique (case-insensitive).
    title : str
        First line of the netlists written from it.

    Raises
    ------
    MechanicalError
        Duplicate names, a follower sensing a point that is not in the network,
        a motor network sharing nodes with the mechanics, two netlist cards of
        the same name.
    """

    elements: tuple[MechanicalElement, ...] = ()
    title: str = "mechanical network"

    def __post_init__(self) -> None:
        object.__setattr__(self, "elements", tuple(self.elements))
        if "\n" in self.title:
            raise MechanicalError("the title must be one line")
        seen: dict[str, str] = {}
        for e in self.elements:
            if not isinstance(e, MechanicalElement):
                raise MechanicalError(f"not a mechanical element: {e!r}")
            if e.key in seen:
                raise MechanicalError(f"duplicate element name '{e.name}'")
            seen[e.key] = e.name
        mech = set(self.nodes)
        for e in self.elements:
            if isinstance(e, Follower):
                for n in (e.ctrl, e.ctrl_ref):
                    if n != GROUND and n not in mech:
                        raise MechanicalError(f"{e.name}: follows point '{n}', which no other "
                                              "element of the network touches")
            if isinstance(e, MechatronicInerter):
                shared = set(e.electrical_nodes) & mech
                if shared:
                    raise MechanicalError(f"{e.name}: electrical node(s) {sorted(shared)} are "
                                          "also mechanical points")
        owners: dict[str, str] = {}
        for e in self.elements:
            if isinstance(e, MechatronicInerter):
                for n in e.electrical_nodes:
                    if owners.setdefault(n, e.name) != e.name:
                        raise MechanicalError(f"{e.name}: electrical node '{n}' also belongs to "
                                              f"{owners[n]}; motors need separate networks")
        cards: set[str] = set()
        for card in _card_names(self.elements):
            if card.lower() in cards:
                raise MechanicalError(f"two netlist elements would be called '{card}'")
            cards.add(card.lower())

    # -- construction
    @classmethod
    def from_elements(cls, elements: Iterable[MechanicalElement],
                      title: str = "mechanical network") -> "MechanicalNetwork":
        """A network of the given elements."""
        return cls(tuple(elements), title)

    def add(self, *elements: MechanicalElement) -> "MechanicalNetwork":
        """A new network with ``elements`` appended."""
        return dataclasses.replace(self, elements=self.elements + elements)

    def mass(self, name: str, node: str, m: float, v0: float | None = None):
        """Add mass ``m`` [kg] at ``node``."""
        return self.add(Mass(name, node, m, v0))

    def spring(self, name: str, a: str, b: str, k: float, f0: float | None = None):
        """Add a spring ``k`` [N/m] between ``a`` and ``b``."""
        return self.add(Spring(name, a, b, k, f0))

    def damper(self, name: str, a: str, b: str, c: float):
        """Add a damper ``c`` [N·s/m] between ``a`` and ``b``."""
        return self.add(Damper(name, a, b, c))

    def inerter(self, name: str, a: str, b: str, inertance: float, v0: float | None = None):
        """Add an inerter of inertance ``inertance`` [kg] between ``a`` and ``b``."""
        return self.add(Inerter(name, a, b, inertance, v0))

    def force(self, name: str, node: str, ref: str = GROUND, **drive):
        """Add a force source [N] on ``node`` (reaction on ``ref``); drive: dc, ac, phase,
        waveform."""
        return self.add(ForceSource(name, node, ref, **drive))

    def velocity(self, name: str, node: str, ref: str = GROUND, **drive):
        """Add a prescribed velocity v(node) − v(ref) [m/s]."""
        return self.add(VelocitySource(name, node, ref, **drive))

    def displacement(self, name: str, node: str, ref: str = GROUND, **drive):
        """Add a prescribed displacement x(node) − x(ref) [m] (realised as dx/dt)."""
        return self.add(DisplacementSource(name, node, ref, **drive))

    def follower(self, name: str, node: str, ctrl: str, ref: str = GROUND,
                 ctrl_ref: str = GROUND):
        """Add a one-way coupling v(node) − v(ref) = v(ctrl) − v(ctrl_ref)."""
        return self.add(Follower(name, node, ctrl, ref, ctrl_ref))

    def mechatronic(self, name: str, a: str, b: str, km: float,
                    network: Sequence[ElectricalElement], terminals: tuple[str, str] | None = None,
                    inertance: float = 0.0, inertance_name: str | None = None):
        """Add a mechatronic inerter: ball screw ``inertance`` [kg] ∥ motor ``km``
        [H·N/m] closed by ``network``."""
        return self.add(MechatronicInerter(name, a, b, km, tuple(network), terminals,
                                           inertance, inertance_name))

    # -- queries
    @property
    def nodes(self) -> tuple[str, ...]:
        """Mechanical points (ground excluded) in order of first appearance."""
        seen: dict[str, None] = {}
        for e in self.elements:
            seen.update((n, None) for n in e.nodes if n != GROUND)
        return tuple(seen)

    def element(self, name: str) -> MechanicalElement:
        """The element called ``name`` (case-insensitive); KeyError if absent."""
        for e in self.elements:
            if e.key == name.lower():
                return e
        raise KeyError(name)

    def __iter__(self):
        return iter(self.elements)

    def __len__(self) -> int:
        return len(self.elements)

    # -- netlists
    def to_net(self, analyses: Sequence[str] = (DEFAULT_AC,),
               outputs: Sequence[str] | None = None, notes: Sequence[str] = ()) -> str:
        """The force-current (mobility) netlist as ``.net`` text.

        Parameters
        ----------
        analyses : sequence of str
            Analysis cards written as given (default ``.ac dec 100 0.1 100``).
        outputs : sequence of str, optional
            ``.print ac`` outputs; default the velocity ``v(node)`` of every point.
        notes : sequence of str
            One-line comments written after the analogy header.

        Returns
        -------
        str
            Runs unmodified in ngspice 39 and in this project: one ``.param``
            per element value (named after the element), the motor two-port
            inlined, each card commented with its mechanical meaning.
        """
        pcards, cards, uses_motor = _deck(self.elements, True)
        outs = list(outputs) if outputs is not None else [f"v({n})" for n in self.nodes]
        lines = [self.title, _HEADER, *(f"* {x}" for x in notes),
                 *(spice.param_card(*p) for p in pcards)]
        if uses_motor:
            lines.append(two_port_text("motor"))
        lines += cards + list(analyses) + spice.print_cards(outs) + [".end"]
        return "\n".join(lines) + "\n"

    def subckt_text(self, name: str, ports: Sequence[str],
                    defaults: Mapping[str, str] | None = None, comments: bool = True,
                    width: int = 100) -> str:
        """The mobility network as a ``.subckt NAME ports params: ...`` block.

        Parameters
        ----------
        name : str
            Subcircuit name.
        ports : sequence of str
            Points of the network that are the subcircuit's pins, in order
            (``"0"`` is never a pin: it is the global ground, the inertial frame).
        defaults : mapping of str to str, optional
            ``.param`` name → default text written after ``name=`` in the
            ``params:`` list (e.g. ``{five_a1_c11}``); other parameters default
            to their values in SI units (the names are those of :meth:`params`).
        comments : bool
            Comment each card with its mechanical meaning.
        width : int
            The ``.subckt`` line is continued with ``+`` beyond this many characters.

        Returns
        -------
        str
            The motor two-port (if a mechatronic inerter is present) followed
            by the block; every element value is a subcircuit parameter named
            after its element, so an instance can override it.

        Raises
        ------
        MechanicalError
            A port that is not a point of the network, or is ground.
        """
        pins = tuple(normal_node(p, "port") for p in ports)
        for p in pins:
            if p == GROUND or p not in self.nodes:
                raise MechanicalError(f"port '{p}' is not a point of the network")
        pcards, cards, uses_motor = _deck(self.elements, comments)
        defaults = dict(defaults or {})
        unknown = set(defaults) - {p[0] for p in pcards}
        if unknown:
            raise MechanicalError(f"no parameter(s) {sorted(unknown)} to give defaults to")
        params = [f"{p}={defaults.get(p, spice.num(v))}" for p, v, _ in pcards]
        head = spice.wrap(f".subckt {name} {' '.join(pins)}"
                          + (" params: " + " ".join(params) if params else ""), width)
        lines = ([two_port_text("motor")] if uses_motor else []) + [head, *cards, f".ends {name}"]
        return "\n".join(lines) + "\n"

    def params(self) -> dict[str, float]:
        """``.param`` name → value [SI] of every parameter the writers use, in order."""
        return {p: v for p, v, _ in _deck(self.elements, False)[0]}

    def renamed(self, nodes: Mapping[str, str]) -> "MechanicalNetwork":
        """The same network with its nodes renamed by ``nodes`` (others kept).

        The renaming applies to mechanical points and motor networks' nodes
        alike; ground may be a target but is never renamed.
        """
        table = {normal_node(k): normal_node(v) for k, v in nodes.items()}
        if table.get(GROUND, GROUND) != GROUND:
            raise MechanicalError("ground (node 0, the inertial frame) cannot be renamed")
        return dataclasses.replace(self, elements=tuple(_renamed(e, table)
                                                        for e in self.elements))

    def to_netlist(self, analyses: Sequence[str] = (DEFAULT_AC,),
                   outputs: Sequence[str] | None = None, path: str = "<string>") -> Netlist:
        """The mobility netlist, parsed (see :meth:`to_net`)."""
        return parse_string(self.to_net(analyses, outputs), path)

    def to_force_voltage(self, analyses: Sequence[str] = (DEFAULT_AC,),
                         velocities: Sequence[str] | None = None):
        """The force-voltage (impedance) netlist; see :func:`circuits.analogy.dual`."""

        return to_force_voltage(self, analyses, velocities)


def _card_names(elements: Iterable[MechanicalElement]) -> list[str]:
    """Every netlist element name the mobility writer would produce."""
    out = []
    for e in elements:
        if isinstance(e, (Mass, Inerter)):
            out.append("C" + e.name)
        elif isinstance(e, Spring):
            out.append("L" + e.name)
        elif isinstance(e, Damper):
            out.append("R" + e.name)
        elif isinstance(e, ForceSource):
            out.append("I" + e.name)
        elif isinstance(e, VelocitySource):
            out.append("V" + e.name)
        elif isinstance(e, Follower):
            out.append("E" + e.name)
        elif isinstance(e, DisplacementSource):
            out += ["I" + e.name, "L" + e.name, "E" + e.name]
        elif isinstance(e, MechatronicInerter):
            out += ["X" + e.name] + [x.card_name for x in e.network]
            if e.inertance > 0:
                out.append("C" + e.inertance_name)
    return out


_NODE_FIELDS = {Mass: ("node",), Spring: ("a", "b"), Damper: ("a", "b"), Inerter: ("a", "b"),
                ForceSource: ("node", "ref"), VelocitySource: ("node", "ref"),
                DisplacementSource: ("node", "ref"),
                Follower: ("node", "ctrl", "ref", "ctrl_ref")}


def _renamed(e: MechanicalElement, table: Mapping[str, str]) -> MechanicalElement:
    def r(n: str) -> str:
        return table.get(n, n)

    if isinstance(e, MechatronicInerter):
        return dataclasses.replace(
            e, a=r(e.a), b=r(e.b), terminals=tuple(map(r, e.terminals)),
            network=tuple(dataclasses.replace(x, n1=r(x.n1), n2=r(x.n2)) for x in e.network))
    return dataclasses.replace(e, **{f: r(getattr(e, f)) for f in _NODE_FIELDS[type(e)]})


def mobility_cards(elements: Iterable[MechanicalElement], comments: bool = True
                   ) -> tuple[list[str], list[str]]:
    """The force-current (mobility) cards of ``elements``: the one card writer.

    Parameters
    ----------
    elements : iterable of MechanicalElement
        Springs [N/m], dampers [N·s/m], inerters and masses [kg], sources,
        followers and mechatronic inerters, on their own nodes.
    comments : bool
        Comment each card with its mechanical meaning (``; spring between a and b``).

    Returns
    -------
    (params, cards) : tuple of list of str
        ``.param <name>=<value>`` cards, one per element value (named after the
        element), and the element cards referring to them: damper
        ``R<name> a b {1/c}``, spring ``L<name> a b {1/k}``, inerter and mass
        ``C<name> a b {b}``, a motor's network ``R|L|C<name> n1 n2 {value}``.
        A mechatronic inerter's cards need the ``motor`` two-port
        (:func:`circuits.library.two_port_text`) in the same deck.
    """
    pcards, cards, _ = _deck(elements, comments)
    return [spice.param_card(*p) for p in pcards], cards


def _deck(elements: Iterable[MechanicalElement], comments: bool
          ) -> tuple[list[tuple[str, float, str]], list[str], bool]:
    """(parameters as (name, value, comment), cards, whether a motor is used)."""
    params = spice.ParamNames()
    pcards: list[tuple[str, float, str]] = []
    cards: list[str] = []
    uses_motor = False
    for e in elements:
        p, c = _mobility_cards(e, params)
        pcards += p
        cards += c if comments else [_bare(x) for x in c if not x.startswith("*")]
        uses_motor |= isinstance(e, MechatronicInerter)
    return pcards, cards, uses_motor


def _bare(card: str) -> str:
    """A card without its trailing ``; comment``."""
    head, sep, _ = card.partition(" ; ")
    return head.rstrip() if sep else card


def _value_card(letter: str, name: str, nodes: tuple[str, str], expr: str,
                ic: float | None, comment: str) -> str:
    card = f"{letter}{name} {nodes[0]} {nodes[1]} {{{expr}}}"
    if ic is not None:
        card += f" ic={spice.num(ic)}"
    return spice.with_comment(card, comment)


def _mobility_cards(e: MechanicalElement, params: spice.ParamNames
                    ) -> tuple[list[tuple[str, float, str]], list[str]]:
    """(parameters, element cards) of one element in the force-current analogy."""
    where = " and ".join(n if n != GROUND else "the frame" for n in e.nodes)
    if isinstance(e, (Mass, Spring, Damper, Inerter)):
        p = params.get(e.name)
        letter, inverse = e.mobility
        expr = f"1/{p}" if inverse else p
        ic = getattr(e, "v0", None) if letter == "C" else getattr(e, "f0", None)
        at = f"at {e.node}" if isinstance(e, Mass) else f"between {where}"
        return ([(p, e.value, f"{e.kind} {e.symbol} [{e.unit}]")],
                [_value_card(letter, e.name, e.nodes, expr, ic, f"{e.kind} {at}")])
    if isinstance(e, ForceSource):
        card = f"I{e.name} {e.ref} {e.node}{spice.drive(e)}"
        return [], [spice.with_comment(card, f"force [N] on {e.node}, reaction on "
                                       f"{'the frame' if e.ref == GROUND else e.ref}")]
    if isinstance(e, VelocitySource):
        card = f"V{e.name} {e.node} {e.ref}{spice.drive(e)}"
        return [], [spice.with_comment(card, f"velocity [m/s] of {e.node} prescribed"
                                       + (f" relative to {e.ref}" if e.ref != GROUND else ""))]
    if isinstance(e, Follower):
        card = f"E{e.name} {e.node} {e.ref} {e.ctrl} {e.ctrl_ref} 1"
        return [], [spice.with_comment(card, f"{e.node} follows the velocity of {e.ctrl} "
                                       "(one-way)")]
    if isinstance(e, DisplacementSource):
        x = e.aux_node
        return [], [
            f"* displacement source {e.name}: x(t) [m] as a current into 1 H gives dx/dt [m/s]",
            spice.with_comment(f"I{e.name} 0 {x}{spice.drive(e)}", "displacement x(t) [m]"),
            spice.with_comment(f"L{e.name} {x} 0 1", "v(x_node) = dx/dt"),
            spice.with_comment(f"E{e.name} {e.node} {e.ref} {x} 0 1",
                               f"velocity of {e.node} = dx/dt"),
        ]
    if isinstance(e, MechatronicInerter):
        return _motor_cards(e, params, where)
    raise MechanicalError(f"unknown element type {type(e).__name__}")  # pragma: no cover


def _motor_cards(e: MechatronicInerter, params: spice.ParamNames,
                 where: str) -> tuple[list[tuple[str, float, str]], list[str]]:
    pk = params.get("k" + e.name)
    pcards = [(pk, e.km, f"motor constant km = K^2 of {e.name} [H*N/m]")]
    cards = [f"* mechatronic inerter {e.name}: ball screw || motor (ideal transformer, "
             f"K = {spice.sqrt_text(e.km)}) closed by its network"]
    if e.inertance > 0:
        pb = params.get(e.inertance_name)
        pcards.append((pb, e.inertance, "ball-screw inertance [kg]"))
        cards.append(_value_card("C", e.inertance_name, e.nodes, pb, None,
                                 f"ball-screw inerter between {where}"))
    ep, en = e.terminals
    cards.append(spice.with_comment(f"X{e.name} {e.a} {e.b} {ep} {en} motor km={{{pk}}}",
                                    "mechanical port, electrical port"))
    for x in e.network:
        p = params.get(x.card_name)
        pcards.append((p, x.value, f"[{x.unit[x.kind]}] of {e.name}'s network"))
        cards.append(_value_card(x.kind, x.name, x.nodes, p, x.ic, "electrical"))
    return pcards, cards


def electrical(kind: str, name: str, n1: str, n2: str, value: float,
               ic: float | None = None) -> ElectricalElement:
    """Shorthand for :class:`ElectricalElement`."""
    return ElectricalElement(kind, name, n1, n2, value, ic)  # type: ignore[arg-type]
