"""What one card and one node of a mobility netlist mean: the records of a reading."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from ..errors import SourceLoc

__all__ = ["ElementReading", "NodeReading", "Unread"]


@dataclass(frozen=True)
class ElementReading:
    """One netlist element (or X instance) and what it means mechanically."""

    card: str
    statement: str
    element: str | None
    loc: SourceLoc = field(default=SourceLoc(), compare=False)
    #: The netlist key it reads (``Element.key``, or ``Instance.name`` for an X instance).
    key: str = field(default="", compare=False)


@dataclass(frozen=True)
class NodeReading:
    """One node: mechanical point (voltage = velocity), electrical or auxiliary."""

    node: str
    statement: str
    domain: Literal["mechanical", "electrical", "auxiliary"] = "mechanical"


@dataclass(frozen=True)
class Unread:
    """An element (or bundled two-port instance) with no mechanical reading.

    Kept by ``read_mechanical(netlist, strict=False)``, which reads the rest.

    Attributes
    ----------
    key : str
        ``Element.key`` (``gx1``, ``c.xh.cm1``) or ``Instance.name`` (``xg``).
    reason : str
        Why it has no reading (the strict mode's error message).
    loc : SourceLoc
        Where the card is.
    """

    key: str
    reason: str
    loc: SourceLoc = field(default=SourceLoc(), compare=False)
