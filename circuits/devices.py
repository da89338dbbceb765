"""The nonlinear device elements ``D`` (diode), ``S`` and ``W`` (switches) and their cards.

Each names a ``.model`` (:mod:`circuits.models`) and is evaluated by a device group
of :mod:`analog.nonlinear` (``analog/nonlinear/diode.py``, ``switch.py``), which the
contract :mod:`analog.nonlinear.device` names by the class names here.  Through the
linear :class:`~circuits.elements.Stamper` they stamp only the linear part they own:
a diode's series resistance ``RS`` (between its anode and its internal node
``<name>#internal``, ngspice's name for it), nothing for a switch.

Cards, as ngspice 39 reads them (checked live)::

    Dname n+ n- model [area=A] [m=M] [off] [ic=V] [temp=°C] [dtemp=K]
    Sname n+ n- nc+ nc- model [on|off]
    Wname n+ n- vname model [on|off]

ngspice 39 refuses the positional area of older SPICE (``D1 a k dmod 2``: "could not
find a valid modelname"), and so does this parser, saying to write ``area=2``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, ClassVar

from .elements import Element, Stamper
from .lexer import Token
from .models import MODEL_TYPES, OUT_OF_SCOPE_LETTERS, SCOPE_NOTE, Model, find_model

__all__ = ["Diode", "VSwitch", "CSwitch", "DEVICE_KINDS", "DEVICE_LETTERS", "build_device"]


@dataclass(frozen=True)
class Diode(Element):
    """``D<name> n+ n- model [area=] [m=] [off] [ic=V] [temp=°C] [dtemp=K]``.

    ``area`` and ``m`` scale the saturation current, the junction capacitance and the
    conductance of ``RS`` by ``area·m`` (ngspice's diosetup.c); ``temp`` replaces the
    circuit temperature for this device, ``dtemp`` is added to it; ``off`` starts the
    junction at 0 V in the operating point's first iteration; ``ic`` is the junction
    voltage [V] of a transient with ``uic``.
    """

    model: Model = field(default=Model("", "d"))
    area: float = 1.0
    m: float = 1.0
    off: bool = False
    ic: float | None = None
    temp: float | None = None
    dtemp: float = 0.0

    letter: ClassVar[str] = "d"
    description: ClassVar[str] = ("diode     D<name> n+ n- model [area=] [m=] [off] [ic=V] "
                                  "[temp=C] [dtemp=K]")

    @property
    def internal(self) -> str | None:
        """The internal (anode-side) node between ``RS`` and the junction, if RS > 0."""
        return f"{self.key}#internal" if self.model.get("rs", 0.0) > 0 else None

    @property
    def internal_nodes(self) -> tuple[str, ...]:
        """Nodes the element adds to the circuit (ngspice creates them after every
        node of the netlist: :attr:`circuits.netlist.Netlist.nodes` lists them last)."""
        return (self.internal,) if self.internal else ()

    @property
    def junction(self) -> tuple[str, str]:
        """The junction's nodes (anode side, cathode)."""
        return (self.internal or self.nodes[0], self.nodes[1])

    def stamp(self, s: Stamper) -> None:
        if self.internal is None:
            return
        a, b = s.node(self.nodes[0]), s.node(self.internal)
        g = self.area * self.m / self.model.get("rs", 0.0)
        s.add_g(a, a, g)
        s.add_g(b, b, g)
        s.add_g(a, b, -g)
        s.add_g(b, a, -g)


@dataclass(frozen=True)
class VSwitch(Element):
    """``S<name> n+ n- nc+ nc- model [on|off]``: ``1/RON`` between n+ and n- while
    ``v(nc+, nc-)`` is above ``VT + VH``, ``1/ROFF`` below ``VT − VH``, the previous
    state in between (ngspice 39's swload.c).  ``on`` is ``True``/``False`` for the
    card's ``on``/``off`` flag, ``None`` without one."""

    model: Model = field(default=Model("", "sw"))
    on: bool | None = None

    letter: ClassVar[str] = "s"
    description: ClassVar[str] = "switch    S<name> n+ n- nc+ nc- model [on|off]"

    def stamp(self, s: Stamper) -> None:
        return  # state-dependent: all of it is the device group's


@dataclass(frozen=True)
class CSwitch(Element):
    """``W<name> n+ n- vname model [on|off]``: as :class:`VSwitch`, controlled by the
    current ``i(vname)`` through a voltage source against ``IT ± IH``."""

    control: str = ""
    model: Model = field(default=Model("", "csw"))
    on: bool | None = None

    letter: ClassVar[str] = "w"
    description: ClassVar[str] = "switch    W<name> n+ n- vname model [on|off]"

    def stamp(self, s: Stamper) -> None:
        return

    def controls(self) -> tuple[str, ...]:
        return (self.control,)


#: letter → class of the elements of this module
DEVICE_KINDS: dict[str, type[Element]] = {c.letter: c for c in (Diode, VSwitch, CSwitch)}
#: element letters :func:`build_device` builds: D S W, and Q J M Z that it refuses
DEVICE_LETTERS = "dswqjmz"
_MODEL_KIND = {"d": "d", "s": "sw", "w": "csw"}
_DIODE_KEYS = ("area", "m", "ic", "temp", "dtemp")


def build_device(tokens: list[Token], name: str,
                 nodes_of: Callable[[list[Token]], tuple[str, ...]], scope, loc, path: str,
                 rename: Callable[[str], str], models: list[dict[str, Model]],
                 mult: float | None = None) -> Element | None:
    """One D, S or W card → its element (Q J M Z: refused), or ``None`` (the error is in ``scope``'s sink).

    ``models`` are the model scopes open where the card stands, innermost last (its
    subcircuit's models hide global ones: :func:`circuits.models.find_model`); ``mult`` is the multiplier of the enclosing top-level ``X``,
    which replaces a diode's own ``m=`` as for every element (:mod:`circuits.multiplier`).
    """
    from .cards import CardError

    letter = tokens[0].lower[0]
    if letter in OUT_OF_SCOPE_LETTERS:
        scope.sink.error(loc, f"'{tokens[0].text}' is a {OUT_OF_SCOPE_LETTERS[letter]}: "
                         f"not supported; {SCOPE_NOTE}")
        return None
    n_nodes = {"d": 2, "s": 4, "w": 2}[letter]
    common = dict(name=name, loc=loc, scope=path)
    try:
        want = n_nodes + (2 if letter == "w" else 1)
        if len(tokens) < want:
            last = tokens[-1]
            syntax = {"d": "n+ n- model", "s": "n+ n- nc+ nc- model",
                      "w": "n+ n- vname model"}[letter]
            scope.fail(last.loc.at_col(last.loc.col + len(last.text)),
                       f"too few fields: expected {tokens[0].text} {syntax}")
        nodes = nodes_of(tokens[1:1 + n_nodes])
        k = n_nodes + 1
        control = None
        if letter == "w":
            control = rename(scope.name(tokens[k], "the controlling voltage source"))
            k += 1
        model = _model(tokens[k], tokens[0].text, _MODEL_KIND[letter], models, scope)
        rest = tokens[k + 1:]
        if letter == "d":
            return Diode(**common, nodes=nodes, model=model,
                         **_diode_fields(rest, tokens[0].text, model, scope, mult))
        flag = _switch_flag(rest, tokens[0].text, scope)
        if letter == "s":
            return VSwitch(**common, nodes=nodes, model=model, on=flag)
        return CSwitch(**common, nodes=nodes, control=control, model=model, on=flag)
    except CardError:
        return None


def _model(tok: Token, owner: str, kind: str, models: list, scope) -> Model:
    if tok.kind != "word":
        scope.fail(tok.loc, f"{owner}: expected the name of a {kind.upper()} model, "
                   f"got '{tok.text}'")
    model = find_model(models, tok.lower)
    if model is None:
        scope.fail(tok.loc, f"{owner}: no .model '{tok.text}' (a {kind.upper()} model, "
                   f"{MODEL_TYPES[kind]}) is defined")
    if model.kind != kind:
        scope.fail(tok.loc, f"{owner}: model '{tok.text}' is a {model.kind.upper()} model "
                   f"({MODEL_TYPES[model.kind]}); a {owner[0].upper()} card needs a "
                   f"{kind.upper()} model")
    return model


def _diode_fields(rest: list[Token], owner: str, model: Model, scope,
                  mult: float | None) -> dict:
    out: dict = {"area": model.get("area", 1.0)}
    i = 0
    while i < len(rest):
        t = rest[i]
        if t.kind == "word" and t.lower == "off" and (i + 1 >= len(rest)
                                                       or rest[i + 1].text != "="):
            out["off"] = True
            i += 1
            continue
        if t.kind == "word" and i + 2 < len(rest) and rest[i + 1].text == "=":
            key = t.lower
            if key not in _DIODE_KEYS:
                known = key in ("pj", "w", "l", "lm", "lp", "wm", "wp")
                scope.fail(t.loc, f"{owner}: " + (
                    f"instance parameter '{t.text}' (ngspice's level-3 geometry) is not "
                    "modelled" if known else f"unknown instance parameter '{t.text}'")
                    + " (supported: area= m= off ic= temp= dtemp=)")
            v = scope.value(rest[i + 2], f"{owner} {key}")[0]
            if key in ("area", "m") and not v > 0:
                scope.fail(rest[i + 2].loc, f"{owner}: {key} must be > 0, got {v:g}")
            out[key] = v
            i += 3
            continue
        if i == 0 and t.kind in ("word", "expr"):
            # ngspice 39: "could not find a valid modelname" (checked live)
            scope.fail(t.loc, f"{owner}: a positional area ('{t.text}') is refused by "
                       f"ngspice 39; write area={t.text if t.kind == 'word' else '{...}'}")
        scope.fail(t.loc, f"{owner}: unexpected '{t.text}' (expected area= m= off ic= "
                   "temp= dtemp=)")
    if mult is not None:  # inside an X with m=: its multiplier replaces the card's
        out["m"] = mult
    return out


def _switch_flag(rest: list[Token], owner: str, scope) -> bool | None:
    flag = None
    for t in rest:
        if t.kind == "word" and t.lower in ("on", "off"):
            flag = t.lower == "on"  # the last one wins, as ngspice's flags do
            continue
        scope.fail(t.loc, f"{owner}: unexpected '{t.text}' (a switch takes only ON or OFF "
                   "after its model)")
    return flag
