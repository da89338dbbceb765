"""``.model NAME TYPE (PARAMS)`` cards → frozen :class:`Model` records.

ngspice 39 reads a model card with or without the parentheses, with ``,`` between
parameters and over ``+`` continuation lines; names and parameters are
case-insensitive.  Models are looked up at the element card that names them,
wherever the ``.model`` card stands; one defined inside a ``.subckt`` is local to
it (and to the subcircuits nested in it) and hides a global one of the same name,
as ngspice 39 does (checked live: ``x1:dmod`` beside ``dmod``).

Types: ``D`` (junction diode), ``SW`` (voltage switch) and ``CSW`` (current switch).
The semiconductors with more than one junction (BJT, JFET, MOSFET, MESFET) and
the other device types are refused with a message that says so.  A parameter
ngspice 39 does not know for the type is an error at its ``line:col`` (ngspice
only warns and ignores it: a misspelt ``CJ0`` would silently be zero), and one it
knows but this simulator does not model is an error too, never silently ignored.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from .errors import SourceLoc
from .lexer import Token

__all__ = ["Model", "ModelParam", "build_model", "find_model", "read_models", "OUT_OF_SCOPE",
           "MODEL_TYPES"]


@dataclass(frozen=True)
class ModelParam:
    """One parameter of a ``.model`` card: canonical name (lower case), value [SI],
    and where it was written (``written`` is the name as spelt: ``cj0``, ``PB``)."""

    name: str
    value: float
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)
    written: str = field(default="", compare=False)


@dataclass(frozen=True)
class Model:
    """A device model: name (lower case), type (``d``, ``sw``, ``csw``) and the
    parameters given on its card (defaults are the device's business)."""

    name: str
    kind: str
    params: tuple[ModelParam, ...] = ()
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)

    def get(self, name: str, default: float) -> float:
        """The value of parameter ``name`` (canonical), or ``default`` if not given."""
        for p in self.params:
            if p.name == name:
                return p.value
        return default

    def given(self, name: str) -> bool:
        """Whether parameter ``name`` (canonical) is on the card."""
        return any(p.name == name for p in self.params)


#: model types → what they model, as messages say it
MODEL_TYPES = {"d": "junction diode", "sw": "voltage-controlled switch",
               "csw": "current-controlled switch"}

#: supported parameters of each type: spelling → canonical name (ngspice's aliases)
_SUPPORTED = {
    "d": {"is": "is", "js": "is", "n": "n", "rs": "rs", "cjo": "cjo", "cj0": "cjo",
          "cj": "cjo", "vj": "vj", "pb": "vj", "m": "m", "mj": "m", "tt": "tt", "bv": "bv",
          "ibv": "ibv", "ib": "ibv", "fc": "fc", "eg": "eg", "xti": "xti", "tnom": "tnom",
          "tref": "tnom", "nbv": "nbv", "area": "area", "level": "level",
          # flicker-noise coefficients: no noise analysis of nonlinear devices here, and
          # they change no DC or transient value
          "kf": "kf", "af": "af"},
    "sw": {"vt": "vt", "vh": "vh", "ron": "ron", "roff": "roff"},
    "csw": {"it": "it", "ih": "ih", "ron": "ron", "roff": "roff"},
}
#: the rest of what ngspice 39 knows for each type (its model listing, checked live):
#: known, not modelled here, so refused rather than ignored
_KNOWN_ONLY = {
    "d": ("jsw trs trs1 trs2 ns tt1 ttt1 ttt2 tm1 tm2 cjp cjsw php mjsw ikf ik ikr pj "
          "tlev tlevc cta ctc ctp tpb tvj tphp jtun jtunsw ntun xtitun keg fcs tcv isr nr "
          "fv_max bv_max id_max te_max pd_max rth0 cth0 lm lp wm wp xom xoi xm xp").split(),
    "sw": [],
    "csw": [],
}
#: type flags ngspice accepts as a parameter of their own type (``.model m d (d)``)
_FLAGS = {"d": "d", "sw": "sw", "csw": "csw"}

#: element letters of the semiconductors with more than one junction
OUT_OF_SCOPE_LETTERS = {"q": "bipolar transistor (BJT)", "m": "MOSFET", "j": "JFET",
                        "z": "MESFET"}
#: device types ngspice 39 has that are out of this simulator's scope
OUT_OF_SCOPE = {
    "npn": "bipolar transistor (BJT)", "pnp": "bipolar transistor (BJT)",
    "nmos": "MOSFET", "pmos": "MOSFET", "vdmos": "MOSFET (VDMOS)",
    "njf": "JFET", "pjf": "JFET", "nmf": "MESFET", "pmf": "MESFET",
    "nhfet": "HFET", "phfet": "HFET",
}
_OTHER = {"r": "resistor model", "c": "capacitor model", "l": "inductor model",
          "ltra": "lossy transmission line", "urc": "uniform RC line",
          "txl": "lossy transmission line (TXL)", "cpl": "coupled lines (CPL)",
          "sp": "semiconductor device", "isource": "current source model",
          "vsource": "voltage source model"}

SCOPE_NOTE = ("BJTs, MOSFETs, JFETs and MESFETs are out of scope of this simulator "
              "(diodes D, switches S/W and B sources are its nonlinear devices)")


def find_model(chain: list[dict[str, Model]], name: str) -> Model | None:
    """The model ``name`` (lower case) in the innermost scope of ``chain`` defining it."""
    for models in reversed(chain):
        if name in models:
            return models[name]
    return None


def read_models(cards, scope) -> dict[str, Model]:
    """The models of one scope's cards (other cards skipped), by lower-case name.

    A second definition of a name is a warning and the first is used: ngspice 39 uses
    the first without a word (checked live), which hides the mistake.
    """
    models: dict[str, Model] = {}
    for card in cards:
        if card.head != ".model":
            continue
        m = build_model(list(card.tokens), scope)
        if m is None:
            continue
        if m.name in models:
            scope.sink.warning(card.tokens[1].loc, f".model '{card.tokens[1].text}' redefined "
                               f"(first at {models[m.name].loc.relative_to(card.loc)}); the "
                               "first definition is used, as in ngspice 39")
            continue
        models[m.name] = m
    return models


def build_model(tokens: list[Token], scope) -> Model | None:
    """A ``.model`` card's tokens → its :class:`Model`; errors go to ``scope``'s sink
    (a :class:`circuits.cards.Scope`, which also evaluates ``{expr}`` values)."""
    from .cards import CardError

    try:
        return _build(tokens, scope)
    except CardError:
        return None


def _build(tokens: list[Token], scope) -> Model:
    card = tokens[0]
    if len(tokens) < 3 or tokens[1].kind != "word" or tokens[2].kind != "word":
        last = tokens[-1]
        scope.fail(last.loc.at_col(last.loc.col + len(last.text)),
                   "expected .model NAME TYPE (PARAM=VALUE ...)")
    name, kind_tok = tokens[1], tokens[2]
    kind = kind_tok.lower
    if kind in OUT_OF_SCOPE:
        scope.fail(kind_tok.loc, f".model {name.text} {kind_tok.text}: the "
                   f"{OUT_OF_SCOPE[kind]} is not supported; {SCOPE_NOTE}")
    if kind not in _SUPPORTED:
        what = _OTHER.get(kind)
        scope.fail(kind_tok.loc, f".model {name.text}: " + (
            f"type '{kind_tok.text}' ({what}) is not supported" if what else
            f"unknown model type '{kind_tok.text}'") + " (supported: D, SW, CSW)")
    body = [t for t in tokens[3:] if not (t.kind == "punct" and t.text in "(),")]
    supported, known = _SUPPORTED[kind], set(_KNOWN_ONLY[kind])
    params: dict[str, ModelParam] = {}
    i = 0
    while i < len(body):
        t = body[i]
        if t.kind == "word" and t.lower == _FLAGS[kind] and (
                i + 1 >= len(body) or body[i + 1].text != "="):
            i += 1  # the type flag (ngspice's IOPU "d"/"sw"/"csw"): no effect
            continue
        if t.kind != "word" or i + 2 >= len(body) or body[i + 1].text != "=":
            scope.fail(t.loc, f".model {name.text}: expected PARAM=VALUE, got '{t.text}'")
        low = t.lower
        if low not in supported:
            if low in known:
                scope.fail(t.loc, f".model {name.text} {kind_tok.text}: parameter '{t.text}' "
                           "(known to ngspice 39) is not modelled by this simulator "
                           f"(supported: {_listing(kind)})")
            scope.fail(t.loc, f".model {name.text} {kind_tok.text}: ngspice 39 knows no "
                       f"parameter '{t.text}' for a {MODEL_TYPES[kind]} "
                       f"(supported: {_listing(kind)})")
        value = scope.value(body[i + 2], f".model {name.text} parameter '{t.text}'")[0]
        canon = supported[low]
        if canon in params:
            scope.sink.warning(t.loc, f".model {name.text}: '{t.text}' given twice (also as "
                               f"'{params[canon].written}'); the last wins")
        params[canon] = ModelParam(canon, value, t.loc, t.text)
        i += 3
    _check(kind, params, name.text, scope)
    return Model(name.lower, kind, tuple(params.values()), card.loc)


def _listing(kind: str) -> str:
    return ", ".join(sorted({k.upper() for k in _SUPPORTED[kind]}))


def _check(kind: str, params: dict[str, ModelParam], name: str, scope) -> None:
    """Values a device cannot work with, refused at the parameter."""
    def bad(key: str, test: Callable[[float], bool], rule: str) -> None:
        p = params.get(key)
        if p is not None and not test(p.value):
            scope.fail(p.loc, f".model {name}: {p.written} must be {rule}, got {p.value:g}")

    if kind == "d":
        bad("is", lambda v: v > 0, "> 0 A")
        bad("n", lambda v: v > 0, "> 0")
        bad("nbv", lambda v: v > 0, "> 0")
        bad("rs", lambda v: v >= 0, ">= 0 Ohm")
        bad("cjo", lambda v: v >= 0, ">= 0 F")
        bad("vj", lambda v: v > 0, "> 0 V")
        bad("tt", lambda v: v >= 0, ">= 0 s")
        bad("m", lambda v: v < 1, "< 1")
        bad("fc", lambda v: v < 1, "< 1")
        bad("area", lambda v: v > 0, "> 0")
        _clamp(params, "m", 0.9, name, scope, "grading coefficient")
        _clamp(params, "fc", 0.95, name, scope, "coefficient")
        _clamp(params, "eg", 0.1, name, scope, "activation energy", low=True)
        bad("level", lambda v: v == 1, "1 (the SPICE2 junction diode; ngspice's level 3 "
            "geometry form is not modelled)")
    else:
        bad("ron", lambda v: v > 0, "> 0 Ohm")
        bad("roff", lambda v: v > 0, "> 0 Ohm")


def _clamp(params: dict[str, ModelParam], key: str, bound: float, name: str, scope,
           what: str, low: bool = False) -> None:
    """ngspice 39's limits of M, FC and EG (diotemp.c): the value is replaced, with a
    warning, as ngspice does."""
    p = params.get(key)
    if p is not None and (p.value < bound if low else p.value > bound):
        scope.sink.warning(p.loc, f".model {name}: {what} {p.written}={p.value:g} too "
                           f"{'small' if low else 'large'}, limited to {bound:g} (as ngspice 39)")
        params[key] = ModelParam(key, bound, p.loc, p.written)
