"""Mechanical elements of a translational network, and their circuit analogues.

Every element is a one-port between two points ``(a, b)`` of the network (node
``"0"`` is the inertial frame).  Its *force* ``F`` [N] is the force it exerts on
``b`` (and ``-F`` on ``a``); in the mobility netlist that is the current from
``a`` through the element to ``b``.  Its *velocity* is the relative velocity
``v(a) - v(b)`` [m/s], the voltage across it.  A spring's force is then
``k·(x(a) - x(b))``.

The two analogies (SI units throughout):

====================  ======  ==========================  ==========================
element               unit    force-current (mobility)    force-voltage (impedance)
====================  ======  ==========================  ==========================
mass m                kg      C = m, node to ground       L = m in the point's loop
spring k              N/m     L = 1/k                     C = 1/k
damper c              N·s/m   R = 1/c                     R = c
inerter b             kg      C = b between two nodes     L = b
force source F        N       current source I            voltage source V
velocity source v     m/s     voltage source V            current source I
displacement x        m       I = x into 1 H, unity E     V = x on 1 F, unity F
follower              —       unity-gain E                unity-gain F
mechatronic inerter   —       motor = transformer (√km)   motor_fv = gyrator (√km)
====================  ======  ==========================  ==========================

A displacement source has no single SPICE source: its velocity ``dx/dt`` has
the AC phasor ``jω·X``.  It is realised exactly, for AC and transient alike, as
the derivative: ``x(t)`` amperes into a 1 H inductor give ``dx/dt`` volts,
which a unity-gain E imposes as a velocity (mechanically: a force ``x`` on a
massless point held by a 1 N/m spring, whose velocity the base follows).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar, Literal, Mapping

from ..elements import GROUND, Waveform
from ..errors import CircuitError

__all__ = ["MechanicalError", "MechanicalElement", "Mass", "Spring", "Damper", "Inerter",
           "MechanicalSource", "ForceSource", "VelocitySource", "DisplacementSource",
           "Follower", "ElectricalElement", "MechatronicInerter", "ANALOGY", "AnalogyRow",
           "normal_node"]

# what a SPICE card accepts as one name token (no spaces, quotes, braces, '=', ',' ...)
_NAME = re.compile(r"""[^\s(){}=,;'"*+.][^\s(){}=,;'"]*\Z""")


class MechanicalError(CircuitError, ValueError):
    """A mechanical element or network that cannot exist (negative mass, ...)."""


def normal_node(node: str, what: str = "node") -> str:
    """Lower-case node name with ``gnd`` as ``"0"`` (SPICE nodes are case-insensitive)."""
    if not isinstance(node, str) or not _NAME.match(node):
        raise MechanicalError(f"{what} {node!r} is not a valid node name (no spaces, quotes, "
                              "braces, '=', ',' or ';')")
    low = node.lower()
    return GROUND if low in ("0", "gnd") else low


def _check_name(name: str) -> None:
    if not isinstance(name, str) or not _NAME.match(name):
        raise MechanicalError(f"element name {name!r} is not valid (no spaces, quotes, braces, "
                              "'=', ',' or ';')")


def _positive(owner: str, what: str, value: float, unit: str, zero_ok: bool = False) -> None:
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise MechanicalError(f"{owner}: {what} must be a finite number, got {value!r}")
    if value < 0 or (value == 0 and not zero_ok):
        need = "≥ 0" if zero_ok else "> 0"
        raise MechanicalError(f"{owner}: {what} = {value:g} {unit} is impossible ({what} {need})")


@dataclass(frozen=True)
class MechanicalElement:
    """Base class: a named one-port.  ``nodes`` is ``(a, b)``."""

    name: str

    kind: ClassVar[str] = ""
    symbol: ClassVar[str] = ""
    unit: ClassVar[str] = ""

    @property
    def nodes(self) -> tuple[str, str]:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def key(self) -> str:
        return self.name.lower()

    def _normalise(self, *attrs: str) -> None:
        _check_name(self.name)
        for a in attrs:
            object.__setattr__(self, a, normal_node(getattr(self, a), f"{self.name}: node"))


@dataclass(frozen=True)
class _Passive(MechanicalElement):
    """A linear passive one-port with one parameter ``value``."""

    # letters and whether the circuit value is 1/value, in each analogy
    mobility: ClassVar[tuple[str, bool]] = ("", False)
    impedance: ClassVar[tuple[str, bool]] = ("", False)

    @property
    def value(self) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def circuit_value(self, analogy: Literal["mobility", "impedance"]) -> float:
        """The value of the analogous R [Ω], L [H] or C [F]."""
        _, inverse = self.mobility if analogy == "mobility" else self.impedance
        return 1.0 / self.value if inverse else self.value


@dataclass(frozen=True)
class Mass(_Passive):
    """Mass ``m`` [kg] at ``node``; its force reference is always the inertial frame.

    ``v0``: initial velocity [m/s] (the capacitor's ``ic``), None for none given.
    """

    node: str = ""
    m: float = 0.0
    v0: float | None = None

    kind: ClassVar[str] = "mass"
    symbol: ClassVar[str] = "m"
    unit: ClassVar[str] = "kg"
    mobility: ClassVar[tuple[str, bool]] = ("C", False)
    impedance: ClassVar[tuple[str, bool]] = ("L", False)

    def __post_init__(self) -> None:
        self._normalise("node")
        if self.node == GROUND:
            raise MechanicalError(f"{self.name}: a mass on the inertial frame (node 0) does "
                                  "nothing; give the node it moves with")
        _positive(self.name, "mass m", self.m, "kg")

    @property
    def nodes(self) -> tuple[str, str]:
        return (self.node, GROUND)

    @property
    def value(self) -> float:
        return self.m


@dataclass(frozen=True)
class _TwoPoint(_Passive):
    a: str = ""
    b: str = ""

    def __post_init__(self) -> None:
        self._normalise("a", "b")
        if self.a == self.b:
            raise MechanicalError(f"{self.name}: both ends on node '{self.a}' (no force)")
        _positive(self.name, f"{self.kind} {self.symbol}", self.value, self.unit)

    @property
    def nodes(self) -> tuple[str, str]:
        return (self.a, self.b)


@dataclass(frozen=True)
class Spring(_TwoPoint):
    """Spring of stiffness ``k`` [N/m] between ``a`` and ``b``; ``f0``: initial force [N]."""

    k: float = 0.0
    f0: float | None = None

    kind: ClassVar[str] = "spring"
    symbol: ClassVar[str] = "k"
    unit: ClassVar[str] = "N/m"
    mobility: ClassVar[tuple[str, bool]] = ("L", True)
    impedance: ClassVar[tuple[str, bool]] = ("C", True)

    @property
    def value(self) -> float:
        return self.k


@dataclass(frozen=True)
class Damper(_TwoPoint):
    """Viscous damper ``c`` [N·s/m] between ``a`` and ``b``."""

    c: float = 0.0

    kind: ClassVar[str] = "damper"
    symbol: ClassVar[str] = "c"
    unit: ClassVar[str] = "N·s/m"
    mobility: ClassVar[tuple[str, bool]] = ("R", True)
    impedance: ClassVar[tuple[str, bool]] = ("R", False)

    @property
    def value(self) -> float:
        return self.c


@dataclass(frozen=True)
class Inerter(_TwoPoint):
    """Inerter of inertance ``inertance`` [kg]: F = b·d(v(a) − v(b))/dt.

    Between two moving points it is a capacitor between two nodes (never
    grounded); to the inertial frame it is the same physics as a mass.
    ``v0``: initial relative velocity [m/s].
    """

    inertance: float = 0.0
    v0: float | None = None

    kind: ClassVar[str] = "inerter"
    symbol: ClassVar[str] = "b"
    unit: ClassVar[str] = "kg"
    mobility: ClassVar[tuple[str, bool]] = ("C", False)
    impedance: ClassVar[tuple[str, bool]] = ("L", False)

    @property
    def value(self) -> float:
        return self.inertance


# --------------------------------------------------------------------------- sources
@dataclass(frozen=True)
class MechanicalSource(MechanicalElement):
    """A prescribed quantity between ``node`` and ``ref`` (default the frame).

    ``dc`` [unit], ``ac`` magnitude [unit], ``phase`` [degrees] and an optional
    transient ``waveform`` (``circuits.Sin``, ``Pulse``, ``Pwl``, ``TrNoise``)
    in the source's unit.  A source with nothing given is ``dc = 0``.
    """

    node: str = ""
    ref: str = GROUND
    dc: float | None = None
    ac: float = 0.0
    phase: float = 0.0
    waveform: Waveform | None = None

    def __post_init__(self) -> None:
        self._normalise("node", "ref")
        if self.node == self.ref:
            raise MechanicalError(f"{self.name}: node and reference are both '{self.node}'")
        for f in ("ac", "phase") + (("dc",) if self.dc is not None else ()):
            x = getattr(self, f)
            if not isinstance(x, (int, float)) or not math.isfinite(x):
                raise MechanicalError(f"{self.name}: {f} must be a finite number, got {x!r}")
        if self.dc is None and self.ac == 0 and self.phase == 0 and self.waveform is None:
            object.__setattr__(self, "dc", 0.0)  # what SPICE assumes; keeps round trips exact


@dataclass(frozen=True)
class ForceSource(MechanicalSource):
    """Force [N] applied to ``node``, its reaction to ``ref``: SPICE ``I ref node``."""

    kind: ClassVar[str] = "force source"
    symbol: ClassVar[str] = "F"
    unit: ClassVar[str] = "N"

    @property
    def nodes(self) -> tuple[str, str]:
        return (self.ref, self.node)


@dataclass(frozen=True)
class VelocitySource(MechanicalSource):
    """Prescribed velocity v(node) − v(ref) [m/s]: SPICE ``V node ref``."""

    kind: ClassVar[str] = "velocity source"
    symbol: ClassVar[str] = "v"
    unit: ClassVar[str] = "m/s"

    @property
    def nodes(self) -> tuple[str, str]:
        return (self.node, self.ref)


@dataclass(frozen=True)
class DisplacementSource(MechanicalSource):
    """Prescribed displacement x(node) − x(ref) [m], realised as its derivative.

    Mobility netlist: ``I<name> 0 x_<name>`` carries x [A = m] into
    ``L<name> x_<name> 0 1`` (1 H), whose voltage is dx/dt; ``E<name> node ref
    x_<name> 0 1`` imposes it as the velocity.  Exact for AC (jω·X) and for
    transients (a PWL displacement gives a stepwise velocity).
    """

    kind: ClassVar[str] = "displacement source"
    symbol: ClassVar[str] = "x"
    unit: ClassVar[str] = "m"

    @property
    def nodes(self) -> tuple[str, str]:
        return (self.node, self.ref)

    @property
    def aux_node(self) -> str:
        """The derivative circuit's node (voltage dx/dt [m/s])."""
        return f"x_{self.name}".lower()


@dataclass(frozen=True)
class Follower(MechanicalElement):
    """One-way coupling: v(node) − v(ref) = v(ctrl) − v(ctrl_ref), no reaction on ctrl.

    The unity-gain VCVS ``E<name> node ref ctrl ctrl_ref 1``: a seat base that
    follows the vehicle body without loading it (``vehicle_seat_isd.net``).
    """

    node: str = ""
    ctrl: str = ""
    ref: str = GROUND
    ctrl_ref: str = GROUND

    kind: ClassVar[str] = "follower"
    unit: ClassVar[str] = "m/s"

    def __post_init__(self) -> None:
        self._normalise("node", "ctrl", "ref", "ctrl_ref")
        if self.node == self.ref:
            raise MechanicalError(f"{self.name}: node and reference are both '{self.node}'")
        if self.ctrl == self.ctrl_ref:
            raise MechanicalError(f"{self.name}: follows the velocity between '{self.ctrl}' "
                                  "and itself (always 0)")

    @property
    def nodes(self) -> tuple[str, str]:
        return (self.node, self.ref)


# --------------------------------------------------------------------------- mechatronic
@dataclass(frozen=True)
class ElectricalElement:
    """R [Ω], L [H] or C [F] of a motor's external network; netlist name ``kind + name``.

    ``ic``: initial voltage (C) or current (L), as in SPICE.
    """

    kind: Literal["R", "L", "C"]
    name: str
    n1: str
    n2: str
    value: float
    ic: float | None = None

    unit: ClassVar[Mapping[str, str]] = MappingProxyType({"R": "Ω", "L": "H", "C": "F"})

    def __post_init__(self) -> None:
        kind = str(self.kind).upper()
        if kind not in ("R", "L", "C"):
            raise MechanicalError(f"{self.name}: electrical element kind must be R, L or C, "
                                  f"got {self.kind!r}")
        object.__setattr__(self, "kind", kind)
        _check_name(self.name)
        for a in ("n1", "n2"):
            object.__setattr__(self, a, normal_node(getattr(self, a), f"{self.card_name}: node"))
        if self.n1 == self.n2:
            raise MechanicalError(f"{self.card_name}: both pins on node '{self.n1}'")
        what = {"R": "resistance", "L": "inductance", "C": "capacitance"}[kind]
        _positive(self.card_name, what, self.value, self.unit[kind])

    @property
    def card_name(self) -> str:
        return self.kind + self.name

    @property
    def nodes(self) -> tuple[str, str]:
        return (self.n1, self.n2)


@dataclass(frozen=True)
class MechatronicInerter(MechanicalElement):
    """Ball-screw inerter + rotary motor + external electrical network (Formula 14).

    Between points ``a`` and ``b``: a ball screw of inertance ``inertance``
    [kg] (may be 0) in parallel with a motor of constant ``km`` = K²
    [H·N/m = (V·s/m)·(N/A)] whose terminals ``terminals = (ep, en)`` are
    closed by ``network`` (R, L, C only).  Motor relations, winding losses
    neglected: back-emf e = K·(v(a) − v(b)), force F = K·i.  Its force is
    F = (inertance·s + km·Y_e(s))·(v(a) − v(b)).  In the force-current netlist
    the motor is the ideal transformer ``motor`` (ratio K); in the
    force-voltage netlist the gyrator ``motor_fv``.  ``inertance_name`` names
    the ball-screw capacitor (default ``<name>_b``).
    """

    a: str = ""
    b: str = ""
    km: float = 0.0
    network: tuple[ElectricalElement, ...] = ()
    terminals: tuple[str, str] | None = None
    inertance: float = 0.0
    inertance_name: str | None = None

    kind: ClassVar[str] = "mechatronic inerter"
    unit: ClassVar[str] = "H·N/m"

    def __post_init__(self) -> None:
        self._normalise("a", "b")
        if self.a == self.b:
            raise MechanicalError(f"{self.name}: both ends on node '{self.a}' (no force)")
        _positive(self.name, "motor constant km", self.km, "H·N/m")
        _positive(self.name, "ball-screw inertance", self.inertance, "kg", zero_ok=True)
        terms = self.terminals or (f"e_{self.name}", GROUND)
        ep, en = (normal_node(t, f"{self.name}: motor terminal") for t in terms)
        if ep == en:
            raise MechanicalError(f"{self.name}: motor terminals are both '{ep}' (shorted)")
        object.__setattr__(self, "terminals", (ep, en))
        object.__setattr__(self, "network", tuple(self.network))
        if self.inertance_name is None:
            object.__setattr__(self, "inertance_name", f"{self.name}_b")
        _check_name(self.inertance_name)
        if not all(isinstance(x, ElectricalElement) for x in self.network):
            raise MechanicalError(f"{self.name}: network must hold ElectricalElement items")

    @property
    def nodes(self) -> tuple[str, str]:
        return (self.a, self.b)

    @property
    def k(self) -> float:
        """K = √km [V·s/m = N/A]."""
        return math.sqrt(self.km)

    @property
    def electrical_nodes(self) -> tuple[str, ...]:
        """Nodes of the electrical side, ground excluded, terminals first."""
        seen = dict.fromkeys(n for n in self.terminals if n != GROUND)
        for e in self.network:
            seen.update((n, None) for n in e.nodes if n != GROUND)
        return tuple(seen)


# --------------------------------------------------------------------------- the table
@dataclass(frozen=True)
class AnalogyRow:
    """One row of the analogy table (for documentation and ``--help``)."""

    kind: str
    unit: str
    mobility: str
    impedance: str


ANALOGY: tuple[AnalogyRow, ...] = (
    AnalogyRow("mass m", "kg", "C = m from the node to ground", "L = m in the point's loop"),
    AnalogyRow("spring k", "N/m", "L = 1/k", "C = 1/k"),
    AnalogyRow("damper c", "N·s/m", "R = 1/c", "R = c"),
    AnalogyRow("inerter b", "kg", "C = b between two nodes", "L = b"),
    AnalogyRow("force source", "N", "I (current source)", "V (voltage source)"),
    AnalogyRow("velocity source", "m/s", "V (voltage source)", "I (current source)"),
    AnalogyRow("displacement source", "m", "I = x into 1 H, unity-gain E", "V = x on 1 F, F"),
    AnalogyRow("follower", "m/s", "unity-gain E", "unity-gain F"),
    AnalogyRow("motor (e = K·v, F = K·i)", "km = K²", "transformer, ratio K", "gyrator, r = K"),
)

