"""What one card and one node of a mobility netlist mean: the records of a reading."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from ..errors import SourceLoc

__all__ = ["ElementReading", "NodeReading"]


@dataclass(frozen=True)
class ElementReading:
    """One netlist element (or X instance) and what it means mechanically."""

    card: str
    statement: str
    element: str | None
    loc: SourceLoc = field(default=SourceLoc(), compare=False)


@dataclass(frozen=True)
class NodeReading:
    """One node: mechanical point (voltage = velocity), electrical or auxiliary."""

    node: str
    statement: str
    domain: Literal["mechanical", "electrical", "auxiliary"] = "mechanical"
