"""Frozen circuit elements and the public stamping protocol.

Each element knows how to stamp itself into a modified-nodal-analysis (MNA)
descriptor system ``G x + C dx/dt = B u`` through a :class:`Stamper`; the
numerical layer (``analog``) implements the protocol.  Adding an element kind
touches one class here plus one row of :data:`KINDS`.

Conventions (SPICE): node ``0`` is ground; a two-terminal element's current is
positive from its first node through the element to its second node; an
independent current source ``I n+ n- x`` drives ``x`` amperes from ``n+``
through itself into ``n-``; ``i(V1)`` is the current into the ``+`` terminal.
Unknowns ``x``: node voltages, then the branch currents of V, E, H and L
elements (one each).  Rows: KCL (sum of currents leaving a node) and branch
equations.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar, Protocol

from .errors import SourceLoc
from .sourcewaves import Am, Pwl, Sffm, TrNoise, modulated_values, pwl_values
from .temperature import KELVIN, stamper_temperatures, tc_factor, tc_product

GROUND = "0"


class Stamper(Protocol):
    """What an element needs from an MNA assembler (implemented by ``analog.mna``).

    Indices are rows/columns of the unknown vector; ``None`` stands for ground
    and is ignored by the ``add_*`` methods.
    """

    def node(self, name: str) -> int | None:
        """Index of a node voltage (``None`` for ground)."""

    def branch(self, element: str) -> int:
        """Index of the branch current owned by the named element."""

    #: True while stamping the small-signal (AC, noise) matrices, where an element may
    #: differ from its DC stamp (a resistor's ``ac=``); False for DC and transient.
    small_signal: bool
    #: TEMP and TNOM [°C] (:mod:`circuits.temperature`; absent: 27 °C each).
    temp: float
    tnom: float

    def add_g(self, row: int | None, col: int | None, value: float) -> None:
        """Add ``value`` to the conductance/incidence matrix ``G``."""

    def add_c(self, row: int | None, col: int | None, value: float) -> None:
        """Add ``value`` to the dynamic matrix ``C`` (multiplies d/dt)."""

    def add_b(self, row: int | None, source: str, value: float) -> None:
        """Add ``value`` to the input column of independent source ``source``."""

    def add_noise(self, row_p: int | None, row_n: int | None, psd: float,
                  element: str) -> None:
        """A noise current of one-sided PSD ``psd`` [A²/Hz] between two nodes."""


# --------------------------------------------------------------------------- sources
@dataclass(frozen=True)
class Sin:
    """``SIN(vo va [freq [td [theta [phase]]]])``: offset, amplitude, Hz, s, 1/s, degrees.

    An omitted ``freq`` is ``None``; it and ``freq = 0`` mean ``1/tstop``
    (ngspice's default).  Until ``td`` the value is ``vo + va·sin(phase)``.
    """

    vo: float
    va: float
    freq: float | None = None
    td: float = 0.0
    theta: float = 0.0
    phase: float = 0.0

    keyword: ClassVar[str] = "sin"
    fields: ClassVar[tuple[str, ...]] = ("vo", "va", "freq", "td", "theta", "phase")
    required: ClassVar[int] = 2


@dataclass(frozen=True)
class Pulse:
    """``PULSE(v1 v2 [td [tr [tf [pw [per [np]]]]]])``: levels [V or A], times [s] and
    the number of pulses.

    Omitted fields are ``None``.  As in ngspice 39, a field that is omitted *or zero*
    takes its default when a transient runs: ``tr = tf = tstep``, ``pw = per = tstop``
    (so ``pw = 0`` holds ``v2`` to the end of the run); ``td`` defaults to 0 and may be
    negative.  ``np > 0`` ends the train after ``np`` periods (``v1`` from
    ``td + np·per`` on); omitted, zero or negative, it repeats without end.  Other
    negative fields are taken literally (ngspice 39 does not check them).
    """

    v1: float
    v2: float
    td: float = 0.0
    tr: float | None = None
    tf: float | None = None
    pw: float | None = None
    per: float | None = None
    np: float | None = None

    keyword: ClassVar[str] = "pulse"
    fields: ClassVar[tuple[str, ...]] = ("v1", "v2", "td", "tr", "tf", "pw", "per", "np")
    required: ClassVar[int] = 2


@dataclass(frozen=True)
class Exp:
    """``EXP(v1 v2 [td1 [tau1 [td2 [tau2]]]])``: two exponential edges [V or A, s].

    From ``v1`` the value rises towards ``v2`` after ``td1`` with time constant
    ``tau1`` and returns towards ``v1`` after ``td2`` with ``tau2``.  As in
    ngspice 39, a field that is omitted *or zero* takes its default when a
    transient runs: ``td1 = tau1 = tau2 = tstep`` and ``td2 = td1 + tstep``.
    """

    v1: float
    v2: float
    td1: float = 0.0
    tau1: float = 0.0
    td2: float = 0.0
    tau2: float = 0.0

    keyword: ClassVar[str] = "exp"
    fields: ClassVar[tuple[str, ...]] = ("v1", "v2", "td1", "tau1", "td2", "tau2")
    required: ClassVar[int] = 2


Waveform = Sin | Exp | Pulse | Pwl | TrNoise | Sffm | Am
WAVEFORMS: dict[str, type] = {w.keyword: w for w in (Sin, Exp, Pulse, Pwl, TrNoise, Sffm, Am)}


# --------------------------------------------------------------------------- elements
@dataclass(frozen=True)
class Element:
    """Base of all elements: a name (as written), its nodes, where it came from.

    ``scope`` is the subcircuit instance path (``""`` at top level) and
    ``local_name`` the name inside that subcircuit.
    """

    name: str
    nodes: tuple[str, ...]
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)
    scope: str = field(default="", compare=False, repr=False)

    letter: ClassVar[str] = ""
    n_branches: ClassVar[int] = 0
    description: ClassVar[str] = ""

    @property
    def key(self) -> str:
        """Case-insensitive identity of the element."""
        return self.name.lower()

    def stamp(self, s: Stamper) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def controls(self) -> tuple[str, ...]:
        """Names of elements whose branch current this element reads."""
        return ()


@dataclass(frozen=True)
class TwoTerminal(Element):
    """An element with one value between two nodes."""

    value: float = 0.0
    expr: str | None = field(default=None, compare=False)

    unit: ClassVar[str] = ""


@dataclass(frozen=True)
class Resistor(TwoTerminal):
    """``R<name> n1 n2 value [ac=R] [m=M] [tc1=T1] [tc2=T2] [dtemp=dT] [noisy=0|1]`` [Ω].

    As ngspice 39: the resistance at TEMP is ``value·(1 + tc1·ΔT + tc2·ΔT²)/m``, ``ΔT =
    TEMP + dtemp − TNOM`` [K] (:mod:`circuits.temperature`); ``ac=`` is that of the AC and
    noise analyses, scaled the same way (DC and transient use ``value``); the thermal
    noise is that of the DC resistance at ``TEMP + dtemp``, none with ``noisy=0``.
    """

    ac: float | None = None
    m: float = 1.0
    tc1: float = 0.0
    tc2: float = 0.0
    dtemp: float = 0.0
    noisy: bool = True

    letter: ClassVar[str] = "r"
    unit: ClassVar[str] = "Ohm"
    description: ClassVar[str] = ("resistor  R<name> n1 n2 value[Ohm] [ac=Ohm] [m=] [tc1=1/K] "
                                  "[tc2=1/K^2] [dtemp=K] [noisy=0|1]")
    options: ClassVar[tuple[str, ...]] = ("ac", "m", "tc1", "tc2", "dtemp", "noisy")

    def _factor(self, delta: float = 0.0) -> float:
        return tc_factor(self.tc1, self.tc2, delta + self.dtemp) / self.m

    @property
    def resistance(self) -> float:
        """DC (and transient) resistance [Ω] at TEMP = TNOM (plus ``dtemp``)."""
        return self.value * self._factor()

    @property
    def ac_resistance(self) -> float:
        """Small-signal resistance [Ω] at TEMP = TNOM: ``ac=`` if given, else :attr:`resistance`."""
        return self.resistance if self.ac is None else self.ac * self._factor()

    def stamp(self, s: Stamper) -> None:
        a, b = s.node(self.nodes[0]), s.node(self.nodes[1])
        temp, delta = stamper_temperatures(s)
        factor = self._factor(delta)
        g_dc = 1.0 / (self.value * factor)
        small = getattr(s, "small_signal", False) and self.ac is not None
        g = 1.0 / (self.ac * factor) if small else g_dc
        s.add_g(a, a, g)
        s.add_g(b, b, g)
        s.add_g(a, b, -g)
        s.add_g(b, a, -g)
        if self.noisy:
            s.add_noise(a, b, 4.0 * BOLTZMANN * (temp + KELVIN + self.dtemp) * g_dc, self.name)


@dataclass(frozen=True)
class Capacitor(TwoTerminal):
    """``C<name> n1 n2 value [ic=V] [tc1=] [tc2=] [dtemp=]`` [F], scaled as a resistor."""

    ic: float | None = None
    tc1: float = 0.0
    tc2: float = 0.0
    dtemp: float = 0.0

    letter: ClassVar[str] = "c"
    unit: ClassVar[str] = "F"
    description: ClassVar[str] = "capacitor C<name> n1 n2 value[F] [ic=V] [tc1=1/K] [tc2=1/K^2] [dtemp=K]"
    options: ClassVar[tuple[str, ...]] = ("ic", "tc1", "tc2", "dtemp")

    def stamp(self, s: Stamper) -> None:
        a, b = s.node(self.nodes[0]), s.node(self.nodes[1])
        c = self.value * tc_factor(self.tc1, self.tc2, stamper_temperatures(s)[1] + self.dtemp)
        s.add_c(a, a, c)
        s.add_c(b, b, c)
        s.add_c(a, b, -c)
        s.add_c(b, a, -c)


@dataclass(frozen=True)
class Inductor(TwoTerminal):
    """``L<name> n1 n2 value [ic=A] [tc1=] [tc2=] [dtemp=]`` [H], scaled as a resistor."""

    ic: float | None = None
    tc1: float = 0.0
    tc2: float = 0.0
    dtemp: float = 0.0

    letter: ClassVar[str] = "l"
    unit: ClassVar[str] = "H"
    n_branches: ClassVar[int] = 1
    description: ClassVar[str] = "inductor  L<name> n1 n2 value[H] [ic=A] [tc1=1/K] [tc2=1/K^2] [dtemp=K]"
    options: ClassVar[tuple[str, ...]] = ("ic", "tc1", "tc2", "dtemp")

    def stamp(self, s: Stamper) -> None:
        a, b, k = s.node(self.nodes[0]), s.node(self.nodes[1]), s.branch(self.name)
        _incidence(s, a, b, k)
        ind = self.value * tc_factor(self.tc1, self.tc2, stamper_temperatures(s)[1] + self.dtemp)
        s.add_c(k, k, -ind)  # v_a - v_b - L di/dt = 0


@dataclass(frozen=True)
class Mutual(Element):
    """``K<name> L1 L2 k``: 0 < k ≤ 1, M = k·√(L1·L2) at TEMP (each L's ``tcs`` tc1, tc2, dtemp)."""

    inductors: tuple[str, str] = ("", "")
    value: float = 0.0
    inductances: tuple[float, float] = (0.0, 0.0)
    expr: str | None = field(default=None, compare=False)
    tcs: tuple[tuple[float, float, float], ...] = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))

    letter: ClassVar[str] = "k"
    unit: ClassVar[str] = ""
    description: ClassVar[str] = "coupling  K<name> L1 L2 k (0 < k <= 1)"

    def stamp(self, s: Stamper) -> None:
        m = self.value * tc_product(self.inductances, self.tcs, stamper_temperatures(s)[1]) ** 0.5
        k1, k2 = s.branch(self.inductors[0]), s.branch(self.inductors[1])
        s.add_c(k1, k2, -m)
        s.add_c(k2, k1, -m)

    def controls(self) -> tuple[str, ...]:
        return self.inductors


@dataclass(frozen=True)
class Source(Element):
    """Independent source: DC value, AC phasor and an optional transient waveform."""

    dc: float | None = None
    ac_mag: float = 0.0
    ac_phase: float = 0.0
    waveform: Waveform | None = None

    def dc_value(self) -> float:
        """Operating-point value: ``DC`` if given, else the waveform at t = 0 (as ngspice)."""
        return self.dc if self.dc is not None else self.tran_value_at_zero()

    def tran_value_at_zero(self) -> float:
        """The waveform's value at t = 0, which sets the transient's initial point."""
        w = self.waveform
        if w is None:
            return self.dc or 0.0
        if isinstance(w, Sin):
            if w.td >= 0:
                return w.vo + w.va * math.sin(math.radians(w.phase))
            # a negative delay starts the damped sine before t = 0 (ngspice: time − td > 0)
            f = w.freq or 0.0  # 1/tstop is unknown here; only used when freq is given
            return w.vo + w.va * math.exp(w.td * w.theta) * math.sin(
                -2 * math.pi * f * w.td + math.radians(w.phase))
        if isinstance(w, (Pulse, Exp)):
            return w.v1
        if isinstance(w, Pwl):
            return float(pwl_values(w, 0.0))
        if isinstance(w, (Sffm, Am)):  # frequencies matter at t = 0 only for AM's td < 0
            return float(modulated_values(w, 0.0, math.inf))
        return 0.0


@dataclass(frozen=True)
class VoltageSource(Source):
    """A voltage source; with ``portnum N [z0 R]`` (ngspice 39) it is port N of an ``.sp``
    analysis and has the internal series resistance ``z0`` [Ω] (default 50) in every
    analysis: ``v(n+) − v(n−) − z0·i = value``."""

    portnum: int | None = None
    z0: float = 50.0

    letter: ClassVar[str] = "v"
    unit: ClassVar[str] = "V"
    n_branches: ClassVar[int] = 1
    description: ClassVar[str] = ("voltage   V<name> n+ n- [DC v] [AC mag [phase]] "
                                  "[SIN(..)|EXP(..)|PULSE(..)|PWL(..)|TRNOISE(..)] "
                                  "[portnum N [z0 Ohm]]")

    def stamp(self, s: Stamper) -> None:
        a, b, k = s.node(self.nodes[0]), s.node(self.nodes[1]), s.branch(self.name)
        _incidence(s, a, b, k)
        s.add_b(k, self.name, 1.0)
        if self.portnum is not None:
            s.add_g(k, k, -self.z0)


@dataclass(frozen=True)
class CurrentSource(Source):
    letter: ClassVar[str] = "i"
    unit: ClassVar[str] = "A"
    description: ClassVar[str] = ("current   I<name> n+ n- [DC i] [AC mag [phase]] "
                                  "[SIN(..)|EXP(..)|PULSE(..)|PWL(..)|TRNOISE(..)]")

    def stamp(self, s: Stamper) -> None:
        a, b = s.node(self.nodes[0]), s.node(self.nodes[1])
        s.add_b(a, self.name, -1.0)
        s.add_b(b, self.name, 1.0)


@dataclass(frozen=True)
class VCVS(Element):
    """``E<name> n+ n- nc+ nc- gain``: v(n+,n-) = gain·v(nc+,nc-)."""

    value: float = 0.0
    expr: str | None = field(default=None, compare=False)

    letter: ClassVar[str] = "e"
    unit: ClassVar[str] = "V/V"
    n_branches: ClassVar[int] = 1
    description: ClassVar[str] = "VCVS      E<name> n+ n- nc+ nc- gain[V/V]"

    def stamp(self, s: Stamper) -> None:
        a, b, k = s.node(self.nodes[0]), s.node(self.nodes[1]), s.branch(self.name)
        c, d = s.node(self.nodes[2]), s.node(self.nodes[3])
        _incidence(s, a, b, k)
        s.add_g(k, c, -self.value)
        s.add_g(k, d, self.value)


@dataclass(frozen=True)
class VCCS(Element):
    """``G<name> n+ n- nc+ nc- gm``: gm·v(nc+,nc-) flows n+ → n- through the source."""

    value: float = 0.0
    expr: str | None = field(default=None, compare=False)

    letter: ClassVar[str] = "g"
    unit: ClassVar[str] = "S"
    description: ClassVar[str] = "VCCS      G<name> n+ n- nc+ nc- gm[S]"

    def stamp(self, s: Stamper) -> None:
        a, b = s.node(self.nodes[0]), s.node(self.nodes[1])
        c, d = s.node(self.nodes[2]), s.node(self.nodes[3])
        g = self.value
        s.add_g(a, c, g)
        s.add_g(a, d, -g)
        s.add_g(b, c, -g)
        s.add_g(b, d, g)


@dataclass(frozen=True)
class CCCS(Element):
    """``F<name> n+ n- Vctrl gain``: gain·i(Vctrl) flows n+ → n- through the source."""

    control: str = ""
    value: float = 0.0
    expr: str | None = field(default=None, compare=False)

    letter: ClassVar[str] = "f"
    unit: ClassVar[str] = "A/A"
    description: ClassVar[str] = "CCCS      F<name> n+ n- Vcontrol gain[A/A]"

    def stamp(self, s: Stamper) -> None:
        a, b, kc = s.node(self.nodes[0]), s.node(self.nodes[1]), s.branch(self.control)
        s.add_g(a, kc, self.value)
        s.add_g(b, kc, -self.value)

    def controls(self) -> tuple[str, ...]:
        return (self.control,)


@dataclass(frozen=True)
class CCVS(Element):
    """``H<name> n+ n- Vctrl r``: v(n+,n-) = r·i(Vctrl)."""

    control: str = ""
    value: float = 0.0
    expr: str | None = field(default=None, compare=False)

    letter: ClassVar[str] = "h"
    unit: ClassVar[str] = "Ohm"
    n_branches: ClassVar[int] = 1
    description: ClassVar[str] = "CCVS      H<name> n+ n- Vcontrol r[Ohm]"

    def stamp(self, s: Stamper) -> None:
        a, b, k = s.node(self.nodes[0]), s.node(self.nodes[1]), s.branch(self.name)
        _incidence(s, a, b, k)
        s.add_g(k, s.branch(self.control), -self.value)

    def controls(self) -> tuple[str, ...]:
        return (self.control,)


def _incidence(s: Stamper, a: int | None, b: int | None, k: int) -> None:
    """Branch current k leaves node a, enters node b; branch row reads v_a − v_b."""
    s.add_g(a, k, 1.0)
    s.add_g(b, k, -1.0)
    s.add_g(k, a, 1.0)
    s.add_g(k, b, -1.0)

BOLTZMANN = 1.380649e-23  # J/K (exact, SI 2019)

#: The element library as data: SPICE letter → class.  The parser, the writers and
#: ``--help`` all read this table.
KINDS: dict[str, type[Element]] = {
    cls.letter: cls
    for cls in (Resistor, Capacitor, Inductor, VoltageSource, CurrentSource,
                VCVS, CCCS, VCCS, CCVS, Mutual)
}
