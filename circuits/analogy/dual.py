"""The force-voltage (impedance) netlist of a mechanical network.

Force is voltage and velocity is current here.  The textbook route — the
planar graph dual of the mobility circuit — fails for non-planar networks, so
the netlist is built from the mechanics instead, one loop per velocity:

* every moving point ``n`` gets a **point loop** from ground back to ground,
  opened by a 0 V ammeter ``Vv_<n>``; its current is v(n) [m/s].  Each element
  between ``n`` and the frame is one link of that loop: a mass is ``L = m``, a
  spring ``C = 1/k``, a damper ``R = c``, a force source a voltage source, a
  velocity source a current source.  KVL around the loop is Newton's law for
  the point: the link voltages are the forces on it.
* the elements between the same two moving points ``a`` and ``b`` (mechanically
  in parallel: they share the relative velocity) form one **pair loop**, in
  series (their forces add), opened by the ammeter ``Vv<k>_<a>_<b>``.  Two 1:1
  ideal transformers (``transformer`` from the two-port library) couple it to
  the point loops: ``Xt<k>a`` in loop ``a`` and ``Xt<k>b``, reversed, in loop
  ``b``.  Their secondaries drive v(a) into the pair loop's node and draw v(b)
  out of it, so the pair loop carries v(a) − v(b); their primaries put the pair's
  force +F into loop ``a`` and −F into loop ``b``.

No planarity is needed and every element keeps its own force (a link voltage)
and velocity (an ammeter current).  The motor of a mechatronic inerter becomes
the gyrator ``motor_fv`` (r = K) in its pair loop, with the same electrical
network behind it; a follower is a unity-gain F copying the followed point's
loop current.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Callable, Mapping, Sequence

from ..elements import GROUND
from ..netlist import Netlist
from ..parser import parse_string
from . import spice
from .mechanics import (
    Damper,
    DisplacementSource,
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
from .spice import DEFAULT_AC, two_port_text

if TYPE_CHECKING:  # pragma: no cover  (network imports this module)
    from .network import MechanicalNetwork

_HEADER = """\
* Force-voltage (impedance) analogy: voltage = force [N], current = velocity [m/s].
* One loop per moving point (ammeter Vv_<point>: its current is the point's velocity);
* the elements between two moving points a, b form a series "pair loop" (ammeter
* Vv<k>_<a>_<b>: v(a) - v(b)), coupled into the loops of a and b by 1:1 ideal
* transformers Xt<k>a, Xt<k>b.  mass m: L = m; spring k: C = 1/k; damper c: R = c;
* inerter b: L = b; force source: V; velocity source: I; motor: gyrator r = sqrt(km)."""

Link = Callable[[str, str], list[str]]   # element-oriented nodes (n1, n2) -> cards


@dataclass(frozen=True)
class ForceVoltage:
    """A force-voltage netlist and where to read each mechanical quantity in it.

    Attributes
    ----------
    text : str
        The ``.net`` text (runs in ngspice 39 and in this project).
    velocity : mapping of str to str
        Point → probe of its velocity [m/s], e.g. ``"i(vv_seat)"``.
    element_velocity : mapping of str to (str, int)
        Element name → (probe, sign): relative velocity v(a) − v(b) [m/s] of the
        element is ``sign * result[probe]``.
    element_force : mapping of str to str
        Element name → voltage probe of its force [N] (the force on ``b``, as in
        the mobility netlist's current from ``a`` to ``b``).
    origin : mapping of str to (str, str)
        Dual element key (lower case; an instance's name) → (mechanical element
        name, part) it stands for: part ``""`` for the element itself,
        ``"inertance"`` for a motor's ball screw, the card name (``"Re1"``) for
        an element of a motor's network, ``"drive"`` / ``"derivative"`` for a
        displacement source's V and 1 F.  Ammeters and coupling transformers
        stand for no element and are not in it.
    """

    text: str
    velocity: Mapping[str, str] = field(default_factory=dict)
    element_velocity: Mapping[str, tuple[str, int]] = field(default_factory=dict)
    element_force: Mapping[str, str] = field(default_factory=dict)
    origin: Mapping[str, tuple[str, str]] = field(default_factory=dict)

    def netlist(self, path: str = "<string>") -> Netlist:
        """The text, parsed."""
        return parse_string(self.text, path)


class _Chain:
    """One loop: an ammeter then links in series, from ``start`` back to ground."""

    def __init__(self, prefix: str, start: str, ammeter: str, comment: str):
        self.prefix, self.start, self.ammeter, self.comment = prefix, start, ammeter, comment
        self.links: list[tuple[Link, int, str | None]] = []  # (builder, orientation, element)

    def add(self, link: Link, sign: int, element: str | None = None) -> None:
        self.links.append((link, sign, element))

    def cards(self, spans: dict[str, tuple[str, str]]) -> list[str]:
        nodes = [f"{self.prefix}_{j}" for j in range(1, len(self.links) + 1)] + [GROUND]
        out = [f"* {self.comment}", f"{self.ammeter} {self.start} {nodes[0]} 0"]
        for j, (link, sign, element) in enumerate(self.links):
            n1, n2 = nodes[j], nodes[j + 1]
            ends = (n1, n2) if sign > 0 else (n2, n1)
            out += link(*ends)
            if element is not None:  # an element's span may cover several links
                first = spans.get(element, ends)
                spans[element] = (first[0], ends[1]) if sign > 0 else (ends[0], first[1])
        return out


def to_force_voltage(network: MechanicalNetwork, analyses: Sequence[str] = (DEFAULT_AC,),
                     velocities: Sequence[str] | None = None) -> ForceVoltage:
    """Write the force-voltage (impedance) netlist of a mechanical network.

    Parameters
    ----------
    network : MechanicalNetwork
        The mechanics (SI units).
    analyses : sequence of str
        Analysis cards, written as given.
    velocities : sequence of str, optional
        Points whose velocity is printed (``.print ac i(Vv_<point>)``); default all.

    Returns
    -------
    ForceVoltage
        The text and the probe of every point velocity, element velocity and
        element force.  The construction (point loops, pair loops, 1:1
        transformers) is described in the module docstring.

    Raises
    ------
    MechanicalError
        If a point is only sensed by a follower (it has no loop of its own), or
        a motor's electrical node collides with a generated node name.
    """
    params = spice.ParamNames()
    pcards: list[str] = []
    aux: list[str] = []
    loops = {n: _Chain(f"loop_{n}", GROUND, f"Vv_{n}", f"point {n}: loop current = "
                       f"velocity of {n} [m/s]") for n in network.nodes}
    pairs: dict[tuple[str, str], tuple[int, _Chain]] = {}
    used: set[str] = set()
    for e in network.elements:
        links, extra, pc = _links(e, params)
        pcards += pc
        aux += extra
        used.add(type(e).__name__)
        a, b = e.nodes
        if GROUND in (a, b):
            point, sign = (a, 1) if b == GROUND else (b, -1)
            chain = loops[point]
        else:
            if (b, a) in pairs:
                key, sign = (b, a), -1
            else:
                key, sign = (a, b), 1
            if key not in pairs:
                k = len(pairs) + 1
                node = f"pair{k}_{key[0]}_{key[1]}"
                pairs[key] = (k, _Chain(node, node, f"Vv{k}_{key[0]}_{key[1]}",
                                        f"pair {key[0]}-{key[1]}: loop current = v({key[0]}) - "
                                        f"v({key[1]}); elements in series = in parallel "
                                        "mechanically"))
                loops[key[0]].add(_transformer(f"Xt{k}a", node, False), 1)
                loops[key[1]].add(_transformer(f"Xt{k}b", node, True), 1)
            chain = pairs[key][1]
        for link in links:
            chain.add(link, sign, e.name)
    for n, chain in loops.items():
        if not chain.links:
            raise MechanicalError(f"point '{n}' is only followed by a follower: it has no "
                                  "element of its own")
    spans: dict[str, tuple[str, str]] = {}
    body: list[str] = []
    for chain in list(loops.values()) + [c for _, c in pairs.values()]:
        body += chain.cards(spans)
    _check_collisions(network, loops, pairs)
    velocity = {n: f"i({c.ammeter.lower()})" for n, c in loops.items()}
    e_vel: dict[str, tuple[str, int]] = {}
    for e in network.elements:
        a, b = e.nodes
        if GROUND in (a, b):
            e_vel[e.name] = (velocity[a if b == GROUND else b], 1 if b == GROUND else -1)
        else:
            key, sign = ((a, b), 1) if (a, b) in pairs else ((b, a), -1)
            e_vel[e.name] = (f"i({pairs[key][1].ammeter.lower()})", sign)
    forces = {name: f"v({s[0]},{s[1]})" for name, s in spans.items()}
    defs = [two_port_text("transformer")] if pairs else []
    if "MechatronicInerter" in used:
        defs.append(two_port_text("motor_fv"))
    show = list(velocities) if velocities is not None else list(network.nodes)
    unknown = [n for n in show if n.lower() not in velocity]
    if unknown:
        raise MechanicalError(f"no moving point '{unknown[0]}' in the network")
    outs = [velocity[n.lower()] for n in show]
    text = "\n".join([network.title + " (force-voltage analogy)", _HEADER, *pcards, *defs,
                      *aux, *body, *analyses, *spice.print_cards(outs), ".end"]) + "\n"
    origin = {k: v for e in network.elements for k, v in _origin(e).items()}
    return ForceVoltage(text, MappingProxyType(velocity), MappingProxyType(e_vel),
                        MappingProxyType(forces), MappingProxyType(origin))


def _origin(e: MechanicalElement) -> dict[str, tuple[str, str]]:
    """The dual cards :func:`_links` writes for ``e`` (lower-case keys) → (e, part)."""
    if isinstance(e, (Mass, Spring, Damper, Inerter)):
        return {f"{e.impedance[0]}{e.name}".lower(): (e.name, "")}
    if isinstance(e, VelocitySource):
        return {f"i{e.name}".lower(): (e.name, "")}
    if isinstance(e, ForceSource):
        return {f"v{e.name}".lower(): (e.name, "")}
    if isinstance(e, DisplacementSource):
        return {f"f{e.name}".lower(): (e.name, ""), f"v{e.name}".lower(): (e.name, "drive"),
                f"c{e.name}".lower(): (e.name, "derivative")}
    if isinstance(e, Follower):   # one F per moving control node; the first stands for it
        return {(f"f{e.name}" if e.ctrl != GROUND else f"f{e.name}_r").lower(): (e.name, "")}
    if isinstance(e, MechatronicInerter):
        out = {f"x{e.name}".lower(): (e.name, "")}
        if e.inertance > 0:
            out[f"l{e.inertance_name}".lower()] = (e.name, "inertance")
        out.update({x.card_name.lower(): (e.name, x.card_name) for x in e.network})
        return out
    return {}  # pragma: no cover


def _transformer(name: str, pair_node: str, reverse: bool) -> Link:
    secondary = f"0 {pair_node}" if reverse else f"{pair_node} 0"
    sign = "-F" if reverse else "+F"
    return lambda n1, n2: [spice.with_comment(
        f"{name} {n1} {n2} {secondary} transformer n=1", f"{sign} of {pair_node} here")]


def _value_link(letter: str, name: str, expr: str, ic: float | None, comment: str) -> Link:
    def cards(n1: str, n2: str) -> list[str]:
        card = f"{letter}{name} {n1} {n2} {{{expr}}}"
        if ic is not None:
            card += f" ic={spice.num(ic)}"
        return [spice.with_comment(card, comment)]
    return cards


def _links(e: MechanicalElement, params: spice.ParamNames) -> tuple[list[Link], list[str],
                                                                     list[str]]:
    """(links in the element's own orientation, auxiliary cards, .param cards)."""
    if isinstance(e, (Mass, Spring, Damper, Inerter)):
        p = params.get(e.name)
        letter, inverse = e.impedance
        ic = getattr(e, "v0", None) if letter == "L" else getattr(e, "f0", None)
        link = _value_link(letter, e.name, f"1/{p}" if inverse else p, ic, f"{e.kind} {e.name}")
        return [link], [], [spice.param_card(p, e.value, f"{e.kind} {e.symbol} [{e.unit}]")]
    if isinstance(e, VelocitySource):
        return [lambda n1, n2: [spice.with_comment(f"I{e.name} {n1} {n2}{spice.drive(e)}",
                                                   "prescribed velocity [m/s]")]], [], []
    if isinstance(e, ForceSource):
        return [lambda n1, n2: [spice.with_comment(f"V{e.name} {n1} {n2}{spice.drive(e)}",
                                                   "force source [N]")]], [], []
    if isinstance(e, DisplacementSource):
        x = e.aux_node
        aux = [f"* displacement source {e.name}: x(t) [m] across 1 F draws -dx/dt",
               f"V{e.name} {x} 0{spice.drive(e)}", f"C{e.name} {x} 0 1"]
        return [lambda n1, n2: [spice.with_comment(f"F{e.name} {n1} {n2} V{e.name} -1",
                                                   "velocity dx/dt [m/s]")]], aux, []
    if isinstance(e, Follower):
        def follow(n1: str, n2: str) -> list[str]:
            out = []
            if e.ctrl != GROUND:
                out.append(spice.with_comment(f"F{e.name} {n1} {n2} Vv_{e.ctrl} 1",
                                              f"velocity of {e.ctrl} (one-way)"))
            if e.ctrl_ref != GROUND:
                out.append(f"F{e.name}_r {n1} {n2} Vv_{e.ctrl_ref} -1")
            return out
        return [follow], [], []
    if isinstance(e, MechatronicInerter):
        return _motor_links(e, params)
    raise MechanicalError(f"unknown element type {type(e).__name__}")  # pragma: no cover


def _motor_links(e: MechatronicInerter, params: spice.ParamNames):
    pk = params.get("k" + e.name)
    pcards = [spice.param_card(pk, e.km, f"motor constant km = K^2 of {e.name} [H*N/m]")]
    links: list[Link] = []
    if e.inertance > 0:
        pb = params.get(e.inertance_name)
        pcards.append(spice.param_card(pb, e.inertance, "ball-screw inertance [kg]"))
        links.append(_value_link("L", e.inertance_name, pb, None, "ball-screw inerter"))
    ep, en = e.terminals
    links.append(lambda n1, n2: [spice.with_comment(
        f"X{e.name} {n1} {n2} {ep} {en} motor_fv km={{{pk}}}", "motor: gyrator r = K")])
    aux = [f"* electrical network of {e.name} (unchanged: it is electrical in both analogies)"]
    for x in e.network:
        p = params.get(x.card_name)
        pcards.append(spice.param_card(p, x.value, f"[{x.unit[x.kind]}] of {e.name}'s network"))
        card = f"{x.card_name} {x.n1} {x.n2} {{{p}}}" + (f" ic={spice.num(x.ic)}"
                                                         if x.ic is not None else "")
        aux.append(card)
    return links, aux, pcards


def _check_collisions(network: MechanicalNetwork, loops: dict, pairs: dict) -> None:
    generated = {c.prefix for c in loops.values()} | {c.prefix for _, c in pairs.values()}
    for e in network.elements:
        if isinstance(e, MechatronicInerter):
            for n in e.electrical_nodes:
                if any(n == g or n.startswith(g + "_") for g in generated):
                    raise MechanicalError(f"{e.name}: electrical node '{n}' collides with a "
                                          "node name of the force-voltage construction")
