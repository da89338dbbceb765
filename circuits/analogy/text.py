"""Words for the readings: element statements, node map, the text and Markdown reports."""
from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING

from .. import elements as el
from ..netlist import Instance
from . import spice
from .mechanics import (
    Damper,
    DisplacementSource,
    ElectricalElement,
    Follower,
    ForceSource,
    Inerter,
    Mass,
    MechanicalElement,
    MechanicalSource,
    MechatronicInerter,
    Spring,
    VelocitySource,
)
from .nonlinear import AsymmetricDamper, CoulombFriction, EndStop, NonlinearElement
from .records import NodeReading

if TYPE_CHECKING:  # pragma: no cover
    from .network import MechanicalNetwork
    from .reading import Reading

ARROW = "→"
_SUFFIX = {-15: "f", -12: "p", -9: "n", -6: "u", -3: "m", 0: "", 3: "k", 6: "meg", 9: "g",
           12: "t"}


def q(x: float) -> str:
    """A mechanical value to six significant digits, thousands grouped: ``15 000``."""
    text = f"{x:.6g}"
    if not math.isfinite(x):
        return text
    if "e" in text:
        if not 1e-4 <= abs(x) < 1e12:
            return text
        text = format(float(text), "f").rstrip("0").rstrip(".")
    sign, text = ("-", text[1:]) if text.startswith("-") else ("", text)
    whole, _, frac = text.partition(".")
    if len(whole) >= 5:
        groups = []
        while whole:
            groups.insert(0, whole[-3:])
            whole = whole[:-3]
        whole = " ".join(groups)
    return sign + whole + ("." + frac if frac else "")


def short(x: float) -> str:
    """A circuit value to three significant digits with a SPICE suffix: ``66.7u``."""
    if x == 0 or not math.isfinite(x):
        return f"{x:g}"
    exp3 = 3 * math.floor(math.log10(abs(x)) / 3)
    if exp3 not in _SUFFIX:
        return f"{x:.3g}"
    mant = float(f"{x / 10.0 ** exp3:.3g}")
    if abs(mant) >= 1000 and exp3 + 3 in _SUFFIX:
        mant, exp3 = mant / 1000, exp3 + 3
    return f"{mant:g}{_SUFFIX[exp3]}"


def eng(x: float, unit: str) -> str:
    """A mechanical value with an SI prefix: ``200 kN/m``, ``25 mm``, ``1 mm/s``."""
    if x == 0 or not math.isfinite(x):
        return f"{q(x)} {unit}"
    exp3 = max(-6, min(6, 3 * math.floor(math.log10(abs(x)) / 3)))
    return f"{q(x / 10.0 ** exp3)} {dict(zip((-6, -3, 0, 3, 6), 'µm kM'))[exp3].strip()}{unit}"


def drive(s: MechanicalSource) -> str:
    return spice.drive_text(s) or "dc 0"


def card(e: el.Element | Instance) -> str:
    """A compact card of a netlist element or instance, values to three digits."""
    if isinstance(e, Instance):
        params = "".join(f" {k}={v:g}" for k, v in e.params)
        return f"{e.local_name or e.name} {' '.join(e.nodes)} {e.subckt}{params}"
    if isinstance(e, el.Mutual):
        return f"{e.name} {e.inductors[0]} {e.inductors[1]} {e.value:g}"
    nodes = " ".join(e.nodes)
    if isinstance(e, el.Source):
        bits = []
        if e.dc is not None:
            bits.append(f"dc {e.dc:g}")
        if e.ac_mag or e.ac_phase:
            bits.append(f"ac {e.ac_mag:g}" + (f" {e.ac_phase:g}" if e.ac_phase else ""))
        if e.waveform is not None:
            bits.append(e.waveform.keyword)
        return f"{e.name} {nodes}" + "".join(" " + b for b in bits)
    if isinstance(e, (el.CCCS, el.CCVS)):
        return f"{e.name} {nodes} {e.control} {e.value:g}"
    if isinstance(e, (el.VCVS, el.VCCS)):
        return f"{e.name} {nodes} {e.value:g}"
    value = getattr(e, "value", None)   # a T line has no single value
    return f"{e.name} {nodes}" + ("" if value is None else f" {short(value)}")


def _pt(n: str) -> str:
    return "the frame" if n == el.GROUND else n


def statement(m: MechanicalElement) -> str:
    """What a mechanical element is, in words with SI units."""
    if isinstance(m, Mass):
        return f"mass m = {q(m.m)} kg at {m.node} (capacitor to ground: a mass)"
    if isinstance(m, (Spring, Damper)):
        anchored = " (anchored to the inertial frame)" if el.GROUND in m.nodes else ""
        return (f"{m.kind} {m.symbol} = {q(m.value)} {m.unit} between {_pt(m.a)} and "
                f"{_pt(m.b)}{anchored}")
    if isinstance(m, Inerter):
        return (f"inerter b = {q(m.inertance)} kg between {m.a} and {m.b} (capacitor between "
                "two moving points: an inerter)")
    if isinstance(m, VelocitySource):
        rel = f" relative to {m.ref}" if m.ref != el.GROUND else ""
        return f"velocity source: v({m.node}){rel} prescribed, {drive(m)}"
    if isinstance(m, ForceSource):
        return (f"force source: force on {_pt(m.node)}, reaction on {_pt(m.ref)}, {drive(m)}")
    if isinstance(m, DisplacementSource):
        rel = f" relative to {m.ref}" if m.ref != el.GROUND else ""
        return (f"displacement source {m.name}: x({m.node}){rel} prescribed, imposed as the "
                f"velocity dx/dt = v({m.aux_node})")
    if isinstance(m, Follower):
        ctrl = m.ctrl if m.ctrl_ref == el.GROUND else f"{m.ctrl} relative to {m.ctrl_ref}"
        node = m.node if m.ref == el.GROUND else f"{m.node} relative to {m.ref}"
        return (f"follower: {node} moves with the velocity of {ctrl} (one-way coupling: no "
                f"reaction on {m.ctrl})")
    if isinstance(m, NonlinearElement):
        return nonlinear_statement(m)
    if isinstance(m, MechatronicInerter):
        names = ", ".join(x.card_name for x in m.network) or "nothing (open circuit: no force)"
        return (f"mechatronic inerter {m.name}: motor K = √km = {m.k:.4g} V·s/m between "
                f"{_pt(m.a)} and {_pt(m.b)}, an ideal transformer (e = K·v, F = K·i); "
                f"terminals ({m.terminals[0]}, {m.terminals[1]}) closed by {names}: "
                "F/v = km·Y_e(s)")
    return m.kind  # pragma: no cover


def nonlinear_statement(m: NonlinearElement) -> str:
    """An element of ``lib/nonlinear.lib`` in words (force on b = the current a → b)."""
    a, b = _pt(m.a), _pt(m.b)
    if isinstance(m, EndStop):
        damping = f"{eng(m.c, 'N·s/m')} damping" if m.c else "no damping"
        return (f"end-stop: no force inside ±{eng(m.gap, 'm')}, then a {eng(m.k, 'N/m')} spring "
                f"with {damping} between {a} and {b}; it only pushes (never pulls the points "
                "back into contact)")
    if isinstance(m, CoulombFriction):
        return (f"Coulomb friction between {a} and {b}: F = {eng(m.f0, 'N')}·tanh(v/"
                f"{eng(m.v0, 'm/s')}), sliding at {eng(m.f0, 'N')}; within ~{eng(m.v0, 'm/s')} "
                f"of rest a stiff damper of {eng(m.f0 / m.v0, 'N·s/m')} stands in for sticking")
    if isinstance(m, AsymmetricDamper):
        return (f"asymmetric damper between {a} and {b}: {eng(m.cc, 'N·s/m')} in compression "
                f"(v({m.a}) < v({m.b})), {eng(m.cr, 'N·s/m')} in rebound (v({m.a}) > v({m.b}))")
    return m.kind  # pragma: no cover - every kind of the library is listed above


def electrical_statement(x: ElectricalElement, motor: str, km: float | None) -> str:
    """An element of a motor's network, with its mechanical equivalent (Formula 14)."""
    unit = x.unit[x.kind]
    head = f"electrical: {x.kind} = {q(x.value)} {unit} in the network of motor {motor}"
    return head if km is None else f"{head} (acts as {acts_as(x, km)})"


def acts_as(x: ElectricalElement, km: float) -> str:
    """The mechanical element an R, L or C behind a motor of constant km acts as."""
    return {"R": f"a damper c = km/R = {q(km / x.value)} N·s/m",
            "L": f"a spring k = km/L = {q(km / x.value)} N/m",
            "C": f"an inerter b = km·C = {q(km * x.value)} kg"}[x.kind]


def node_readings(network: MechanicalNetwork, aux: dict[str, str]) -> tuple[NodeReading, ...]:
    """Node ↔ body map: which body's velocity each node voltage is."""
    touching: dict[str, list[MechanicalElement]] = {n: [] for n in network.nodes}
    for e in network.elements:
        for n in e.nodes:
            if n in touching:
                touching[n].append(e)
    out = []
    for n, es in touching.items():
        masses = [e for e in es if isinstance(e, Mass)]
        driven = [e for e in es if isinstance(e, (VelocitySource, Follower, DisplacementSource))
                  and e.ref == el.GROUND and e.node == n]
        bits = []
        if len(masses) == 1:
            bits.append(f"velocity of mass {masses[0].name} ({q(masses[0].m)} kg)")
        elif masses:
            total = sum(m.m for m in masses)
            bits.append(f"velocity of one rigid body carrying masses "
                        f"{', '.join(m.name for m in masses)} ({q(total)} kg in all)")
        for d in driven:
            if isinstance(d, Follower):
                bits.append(f"follows the velocity of {d.ctrl} (follower '{d.name}')")
            else:
                bits.append(f"{d.kind[:-7]} prescribed ({d.kind} '{d.name}')")
        if not bits:
            bits.append("massless point joining " + ", ".join(e.name for e in es))
        out.append(NodeReading(n, "; ".join(bits)))
    motors = {e.name: e for e in network.elements if isinstance(e, MechatronicInerter)}
    for m in motors.values():
        for n in m.electrical_nodes:
            what = (f"terminal of motor {m.name}: voltage = back-emf e = K·v [V]"
                    if n == m.terminals[0] else f"electrical node of motor {m.name}'s network [V]")
            out.append(NodeReading(n, what, "electrical"))
    for n, name in aux.items():
        out.append(NodeReading(n, f"derivative node of displacement source {name}: voltage = "
                               "dx/dt [m/s]", "auxiliary"))
    return tuple(out)


def report(reading: "Reading") -> str:
    """The teaching text: each element's reading, the node map, the notes."""
    cards = [r.card for r in reading.elements]
    width = min(max((len(c) for c in cards), default=0), 48)
    lines = [f"{reading.netlist.path}: {reading.netlist.title}",
             "read in the force-current (mobility) analogy: node voltage = velocity [m/s], "
             "current = force [N], node 0 = the inertial frame", "", "elements"]
    for r in reading.elements:
        lines.append(f"  {r.card.ljust(width)}  {ARROW}  {r.statement}")
    nodes = reading.nodes
    nwidth = min(max((len(n.node) for n in nodes), default=0), 24)
    lines += ["", "nodes (node voltage = velocity of)"]
    for n in nodes:
        lines.append(f"  {n.node.ljust(nwidth)}  {n.statement}")
    if reading.notes:
        lines += ["", "how ambiguous cards were read"]
        lines += [f"  - {t}" for t in reading.notes]
    return "\n".join(lines) + "\n"


def _md(text: str) -> str:
    return text.replace("|", "\\|")


def markdown(reading: "Reading") -> str:
    """The mechanical summary table (Markdown)."""
    net = reading.network
    lines = [f"# {net.title}", "",
             f"Mechanical reading of `{reading.netlist.path}` (force-current analogy: node "
             "voltage = velocity [m/s], current = force [N], node 0 = the inertial frame).", "",
             "| element | kind | between | value | unit | netlist |",
             "|---|---|---|---|---|---|"]
    cards: dict[str, list[str]] = {}
    for r in reading.elements:
        if r.element is not None:
            where = f"line {r.loc.line}"
            if r.loc.path != reading.netlist.path:
                where += f" of {os.path.basename(r.loc.path)}"
            cards.setdefault(r.element.lower(), []).append(f"`{_md(r.card)}` ({where})")
    for e in net.elements:
        a, b = e.nodes
        value, unit = value_unit(e)
        lines.append(f"| {_md(e.name)} | {e.kind} | {_pt(a)} – {_pt(b)} | {value} | {unit} | "
                     f"{'; '.join(cards.get(e.key, []))} |")
    for e in reading.nonlinear:
        value, unit = value_unit(e)
        lines.append(f"| {_md(e.name)} | {e.kind} | {_pt(e.a)} – {_pt(e.b)} | {value} | {unit} | "
                     f"{'; '.join(cards.get(e.key, []))} |")
    motors = [e for e in net.elements if isinstance(e, MechatronicInerter)]
    if motors:
        lines += ["", "| motor | electrical element | nodes | value | acts as |", "|---|---|---|---|---|"]
        for m in motors:
            for x in m.network:
                lines.append(f"| {_md(m.name)} | {x.card_name} | {x.n1} – {x.n2} | "
                             f"{q(x.value)} {x.unit[x.kind]} | "
                             f"{acts_as(x, m.km)} |")
    lines += ["", "| node | velocity of |", "|---|---|"]
    lines += [f"| {_md(n.node)} | {_md(n.statement)} |" for n in reading.nodes]
    if reading.notes:
        lines += ["", "Notes:", ""] + [f"- {_md(t)}" for t in reading.notes]
    return "\n".join(lines) + "\n"


def value_unit(e: MechanicalElement) -> tuple[str, str]:
    """The value (``k = 15 000``) and its unit (``N/m``) of a mechanical element."""
    if isinstance(e, (Mass, Spring, Damper, Inerter)):
        return f"{e.symbol} = {q(e.value)}", e.unit
    if isinstance(e, MechanicalSource):
        return drive(e).replace(f" {e.unit}", ""), e.unit
    if isinstance(e, Follower):
        return "gain 1", "m/s per m/s"
    if isinstance(e, NonlinearElement):
        return ", ".join(f"{p} = {q(v)} {u}" for p, v, u in e.values()), ""
    if isinstance(e, MechatronicInerter):
        b = f", b = {q(e.inertance)} kg" if e.inertance else ""
        return f"km = {q(e.km)}{b}", "H·N/m"
    return "", ""  # pragma: no cover
