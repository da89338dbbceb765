"""The immutable netlist: flattened elements plus the hierarchy they came from."""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from functools import cached_property
from typing import Iterator

from .annotations import Annotation
from .directives import AcSpec, NoiseSpec, OpSpec, PrintSpec, TranSpec
from .elements import GROUND, Element
from .errors import Diagnostic, SourceLoc
from .lexer import Card


@dataclass(frozen=True)
class Param:
    """A resolved ``.param``: name (lower case), value, defining expression text."""

    name: str
    value: float
    expr: str
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)


@dataclass(frozen=True)
class SubcktDef:
    """A ``.subckt`` definition kept as its cards (evaluated at each instance)."""

    name: str
    ports: tuple[str, ...]
    defaults: tuple[tuple[str, Card], ...]  # parameter name, card holding its value token
    body: tuple[Card, ...]
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)
    default_text: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class Instance:
    """One ``X`` instance: hierarchical name, subcircuit, connected nodes, parameters."""

    name: str
    subckt: str
    nodes: tuple[str, ...]
    params: tuple[tuple[str, float], ...]
    scope: str = ""
    local_name: str = ""
    param_text: tuple[tuple[str, str], ...] = field(default=(), compare=False)
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)
    m: float = 1.0  # the card's m= multiplier (circuits.multiplier)

    def param(self, name: str) -> float:
        return dict(self.params)[name.lower()]


@dataclass(frozen=True)
class Netlist:
    """A parsed, flattened netlist.

    Attributes
    ----------
    title : str
        The first line of the file.
    elements : tuple of Element
        All primitive elements after subcircuit expansion, in file order.
        Names inside subcircuits are hierarchical (``R.X1.R1``), internal nodes
        ``x1.node``; ground is ``"0"``.
    instances : tuple of Instance
        Every subcircuit instance, nested ones included.
    subckts : tuple of SubcktDef
        Definitions available to the file (its own and included ones).
    params : tuple of Param
        Global parameters, resolved.
    analyses, prints, options
        Parsed ``.ac/.tran/.noise/.op``, ``.print`` and ``.options`` cards.
    warnings : tuple of Diagnostic
        Non-fatal findings (``1M`` read as milli, skipped ``.control``...).
    files : tuple of str
        The file and the files it included.
    path : str
        The file (``"<string>"`` for text).
    annotations : tuple of Annotation
        The ``*@`` comments of the top file, in order, each with its location
        (what an application reads its roles from; see :mod:`circuits.annotations`).
    measures : tuple of MeasSpec
        The ``.meas`` cards, in order (:mod:`circuits.dotcards_meas`).
    fours : tuple of FourSpec
        The ``.four`` cards, in order.
    ic, nodeset : tuple of (str, float)
        ``.ic`` and ``.nodeset`` node voltages [V] (:mod:`circuits.initial`).
    """

    title: str
    elements: tuple[Element, ...]
    instances: tuple[Instance, ...] = ()
    subckts: tuple[SubcktDef, ...] = ()
    params: tuple[Param, ...] = ()
    analyses: tuple[AcSpec | TranSpec | NoiseSpec | OpSpec, ...] = ()
    prints: tuple[PrintSpec, ...] = ()
    options: tuple[tuple[str, object], ...] = ()
    warnings: tuple[Diagnostic, ...] = field(default=(), compare=False)
    files: tuple[str, ...] = field(default=(), compare=False)
    path: str = field(default="<string>", compare=False)
    annotations: tuple[Annotation, ...] = field(default=(), compare=False)
    measures: tuple = ()
    fours: tuple = ()
    ic: tuple[tuple[str, float], ...] = ()
    nodeset: tuple[tuple[str, float], ...] = ()

    @cached_property
    def element_types(self) -> frozenset[type]:
        """The classes of its elements: one scan, then every "is there a T line, a
        diode, a B source?" of the solvers is a set lookup."""
        return frozenset(map(type, self.elements))

    @cached_property
    def _by_key(self) -> dict[str, Element]:
        return {e.key: e for e in self.elements}

    def element(self, name: str) -> Element:
        """The element called ``name`` (case-insensitive); ``KeyError`` if absent."""
        return self._by_key[name.lower()]

    def __contains__(self, name: str) -> bool:
        return name.lower() in self._by_key

    def __iter__(self) -> Iterator[Element]:
        return iter(self.elements)

    def __len__(self) -> int:
        return len(self.elements)

    @cached_property
    def nodes(self) -> tuple[str, ...]:
        """All nodes except ground, in order of first appearance."""
        seen: dict[str, None] = {}
        for e in self.elements:
            for n in e.nodes:
                if n != GROUND:
                    seen.setdefault(n, None)
        for e in self.elements:  # a diode's internal node: after all, as ngspice makes it
            for n in getattr(e, "internal_nodes", ()):
                seen.setdefault(n, None)
        return tuple(seen)

    def param(self, name: str) -> float:
        """Value of a global ``.param``."""
        for p in self.params:
            if p.name == name.lower():
                return p.value
        raise KeyError(name)

    def option(self, name: str, default: object = None) -> object:
        """Value of a ``.options`` entry (the last one wins)."""
        value = default
        for k, v in self.options:
            if k == name.lower():
                value = v
        return value

    def counts(self) -> Counter:
        """Number of elements of each class name."""
        return Counter(type(e).__name__ for e in self.elements)

    def subckt(self, name: str) -> SubcktDef:
        for s in self.subckts:
            if s.name == name.lower():
                return s
        raise KeyError(name)
