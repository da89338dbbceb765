"""The nonlinear mechanical elements of ``netlists/lib/nonlinear.lib``, read by declaration.

An ``X`` instance of the library's ``endstop``, ``coulomb`` or ``asymdamper`` is one
mechanical element between its two points ``a`` and ``b`` (force on ``b`` = the current
from ``a`` through the element to ``b``, as for a spring or a damper).  It is recognised by
its declaration — the subcircuit's name, two ports and the library's parameter names —
never by reading the B expressions inside: those are the library's business, and what
they compute is stated in the file and in ``docs/analogy.md``.  Its parameters are the
instance's (SI units).

The elements have no place in the linear network (:class:`~.network.MechanicalNetwork`):
no immittance Y(s), no force–voltage dual is written for them.  A reading keeps them in
:attr:`~circuits.analogy.reading.Reading.nonlinear`.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import ClassVar

import netlists

from ..netlist import Instance, Netlist
from .mechanics import MechanicalElement, MechanicalError, _positive

__all__ = ["LIBRARY", "NonlinearElement", "EndStop", "CoulombFriction", "AsymmetricDamper",
           "KINDS", "declared", "from_instance", "NOTE"]

LIBRARY = "nonlinear.lib"
NOTE = ("End-stops, Coulomb friction and asymmetric dampers are instances of lib/"
        "nonlinear.lib, read by their declaration (subcircuit name and parameters); being "
        "nonlinear they have no immittance Y(s) and no force–voltage dual here.")


@dataclass(frozen=True)
class NonlinearElement(MechanicalElement):
    """A nonlinear one-port between points ``a`` and ``b`` (force on ``b``, −F on ``a``)."""

    a: str = ""
    b: str = ""

    subckt: ClassVar[str] = ""
    #: (parameter, unit, zero allowed) in the library's order
    parameters: ClassVar[tuple[tuple[str, str, bool], ...]] = ()

    def __post_init__(self) -> None:
        self._normalise("a", "b")
        if self.a == self.b:
            raise MechanicalError(f"{self.name}: both ends on node '{self.a}' (no force)")
        for p, unit, zero_ok in self.parameters:
            _positive(self.name, f"{self.kind} {p}", getattr(self, p), unit, zero_ok)

    @property
    def nodes(self) -> tuple[str, str]:
        return (self.a, self.b)

    def values(self) -> tuple[tuple[str, float, str], ...]:
        """``(parameter, value, unit)`` in the library's order."""
        return tuple((p, getattr(self, p), unit) for p, unit, _ in self.parameters)


@dataclass(frozen=True)
class EndStop(NonlinearElement):
    """Bump stop: no force while |x| ≤ ``gap`` [m]; beyond, ``k`` [N/m] and ``c`` [N·s/m]
    on the penetration, clipped so that it only pushes.  x = x(a) − x(b)."""

    gap: float = 0.0
    k: float = 0.0
    c: float = 0.0

    kind: ClassVar[str] = "end-stop"
    subckt: ClassVar[str] = "endstop"
    parameters: ClassVar = (("gap", "m", True), ("k", "N/m", False), ("c", "N·s/m", True))
    #: the library's internal node whose voltage is x(a) − x(b) [m] (its integrator)
    displacement: ClassVar[str] = "x"


@dataclass(frozen=True)
class CoulombFriction(NonlinearElement):
    """Dry friction ``f0``·tanh(v/``v0``): ``f0`` [N] sliding, ``v0`` [m/s] stick band."""

    f0: float = 0.0
    v0: float = 0.0

    kind: ClassVar[str] = "Coulomb friction"
    subckt: ClassVar[str] = "coulomb"
    parameters: ClassVar = (("f0", "N", False), ("v0", "m/s", False))


@dataclass(frozen=True)
class AsymmetricDamper(NonlinearElement):
    """``cc`` [N·s/m] in compression (v(a,b) < 0), ``cr`` [N·s/m] in rebound (v(a,b) > 0)."""

    cc: float = 0.0
    cr: float = 0.0

    kind: ClassVar[str] = "asymmetric damper"
    subckt: ClassVar[str] = "asymdamper"
    parameters: ClassVar = (("cc", "N·s/m", True), ("cr", "N·s/m", True))


KINDS: dict[str, type[NonlinearElement]] = {
    c.subckt: c for c in (EndStop, CoulombFriction, AsymmetricDamper)}


@lru_cache(maxsize=1)
def _declarations() -> dict[str, tuple[int, frozenset[str]]]:
    """Subcircuit → (number of ports, parameter names), as the shipped library declares."""
    from ..parser import parse_file  # the library is parsed once, when first needed

    lib = parse_file(netlists.lib(LIBRARY))
    return {s.name: (len(s.ports), frozenset(n for n, _ in s.default_text))
            for s in lib.subckts}


def declared(netlist: Netlist, inst: Instance) -> type[NonlinearElement] | None:
    """The element class an instance stands for, if its subcircuit is declared as the
    library's (same name, two ports, the same parameter names); else None."""
    cls = KINDS.get(inst.subckt)
    if cls is None or inst.subckt not in _declarations():
        return None
    try:
        s = netlist.subckt(inst.subckt)
    except (KeyError, LookupError):
        return None
    ports, params = _declarations()[inst.subckt]
    same = len(s.ports) == ports and frozenset(n for n, _ in s.default_text) == params
    return cls if same else None


def from_instance(cls: type[NonlinearElement], inst: Instance, name: str) -> NonlinearElement:
    """The element of an instance, its parameters the instance's (SI units).

    Raises
    ------
    MechanicalError
        A parameter out of range (negative, or a zero stiffness).
    """
    values = dict(inst.params)
    a, b = inst.nodes
    return cls(name, a, b, **{p: values[p] for p, _, _ in cls.parameters})
