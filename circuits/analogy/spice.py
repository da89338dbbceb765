"""Text pieces shared by the mobility and the force-voltage writers.

Numbers are written with :func:`circuits.writer.number_text`, so that parsing
the text gives back exactly the same floats.  The two-port subcircuits are not
kept here: writers inline the text of the bundled ``twoports.lib``
(:func:`two_port_text`, package data of :mod:`netlists`), so that a generated
netlist needs no ``.include`` and the library stays their only definition.
"""
from __future__ import annotations

import math
import re

import netlists

from ..expr import CONSTANTS, FUNCTIONS
from ..library import subckt_text
from ..writer import number_text, waveform_text
from .mechanics import MechanicalSource

_IDENT = re.compile(r"[a-z_][a-z0-9_]*\Z")
# names an expression or ngspice reads as something else
_RESERVED = frozenset(FUNCTIONS) | frozenset(CONSTANTS) | {"time", "temp", "hertz", "e", "i",
                                                           "j", "x", "gnd"}


#: The analysis card of a written netlist unless another is asked for.
DEFAULT_AC = ".ac dec 100 0.1 100"

#: The two-port library the writers inline (``transformer``, ``gyrator``, ``motor``,
#: ``motor_fv``).
TWO_PORTS = "twoports.lib"


def two_port_text(name: str) -> str:
    """Text of subcircuit ``name`` of the bundled ``twoports.lib``, for inlining.

    Parameters
    ----------
    name : str
        ``transformer``, ``gyrator``, ``motor`` or ``motor_fv`` (case-insensitive).

    Returns
    -------
    str
        The lines from ``.subckt name`` through ``.ends``, exactly as in the file.

    Raises
    ------
    circuits.library.LibraryError
        The file is absent or defines no subcircuit ``name``.
    """
    return subckt_text(netlists.lib(TWO_PORTS), name)


# one spelling of numbers and waveforms for every writer
num = number_text
waveform = waveform_text


def drive(s: MechanicalSource) -> str:
    """`` dc X ac M P waveform`` of a source (leading space), SI units of the source."""
    parts = []
    if s.dc is not None:
        parts.append(f"dc {num(s.dc)}")
    if s.ac != 0 or s.phase != 0:
        parts.append(f"ac {num(s.ac)}" + (f" {num(s.phase)}" if s.phase else ""))
    if s.waveform is not None:
        parts.append(waveform(s.waveform))
    return "".join(" " + p for p in parts)


def drive_text(s: MechanicalSource) -> str:
    """Human-readable drive: ``ac 1 m/s``, ``dc 0 N`` ..."""
    bits = []
    if s.dc is not None and (s.dc != 0 or (s.ac == 0 and s.waveform is None)):
        bits.append(f"dc {s.dc:g} {s.unit}")
    if s.ac != 0 or s.phase != 0:
        bits.append(f"ac {s.ac:g} {s.unit}" + (f" at {s.phase:g}°" if s.phase else ""))
    if s.waveform is not None:
        bits.append(f"{s.waveform.keyword.upper()} waveform [{s.unit}]")
    return ", ".join(bits)


class ParamNames:
    """Unique ``.param`` names derived from element names (local to one writer call)."""

    def __init__(self) -> None:
        self.taken: set[str] = set()

    def get(self, wanted: str) -> str:
        base = re.sub(r"\W", "_", wanted.lower())
        if not _IDENT.match(base) or base in _RESERVED:
            base = "p_" + base
        name, k = base, 2
        while name in self.taken:
            name, k = f"{base}_{k}", k + 1
        self.taken.add(name)
        return name


def _ascii(comment: str) -> str:
    return comment.replace("·", "*").replace("√", "sqrt ").replace("–", "-").replace("Ω", "Ohm")


def param_card(name: str, value: float, comment: str) -> str:
    return f".param {name}={num(value)}".ljust(30) + f" ; {_ascii(comment)}"


def with_comment(card: str, comment: str) -> str:
    return card.ljust(44) + f" ; {_ascii(comment)}" if comment else card


def print_cards(outputs: list[str], width: int = 96) -> list[str]:
    """``.print ac ...`` with ``+`` continuation lines."""
    if not outputs:
        return []
    lines, cur = [], ".print ac"
    for o in outputs:
        if len(cur) + 1 + len(o) > width and cur != ".print ac":
            lines.append(cur)
            cur = "+"
        cur += " " + o
    return lines + [cur]


def sqrt_text(x: float) -> str:
    """√x to four significant digits, for comments."""
    return f"{math.sqrt(x):.4g}"


def wrap(line: str, width: int = 100) -> str:
    """A long card split at spaces into ``+`` continuation lines of at most ``width``
    characters (a single word longer than that stays whole)."""
    out = [""]
    for w in line.split(" "):
        if out[-1] and len(out[-1]) + 1 + len(w) > width:
            out.append("+")
        out[-1] = (out[-1] + " " + w).strip()
    return "\n".join(out)
