"""Analysis and output cards parsed into frozen specifications.

Specs describe what to run; they never run anything (the ``analog`` layer does).
Frequencies are in Hz, times in seconds.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Literal

from .errors import SourceLoc

_PROBE_TEXT = re.compile(r"([vi])(m|p|r|i|db|)\(([^()]*)\)")

Sweep = Literal["dec", "oct", "lin"]


@dataclass(frozen=True)
class AcSpec:
    """``.ac dec|oct|lin N fstart fstop``: N points per decade/octave, or in total."""

    sweep: Sweep
    points: int
    fstart: float
    fstop: float
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)

    kind = "ac"


@dataclass(frozen=True)
class TranSpec:
    """``.tran tstep tstop [tstart [tmax]] [uic]``."""

    tstep: float
    tstop: float
    tstart: float = 0.0
    tmax: float | None = None
    uic: bool = False
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)

    kind = "tran"


@dataclass(frozen=True)
class NoiseSpec:
    """``.noise v(out[,ref]) SRC dec|oct|lin N fstart fstop [pts_per_summary]``."""

    output: str
    ref: str
    source: str
    sweep: Sweep
    points: int
    fstart: float
    fstop: float
    pts_per_summary: int | None = None
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)

    kind = "noise"


@dataclass(frozen=True)
class OpSpec:
    """``.op``: the DC operating point."""

    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)

    kind = "op"


@dataclass(frozen=True)
class PzSpec:
    """``.pz n1 n2 n3 n4 vol|cur pol|zer|pz``: poles and/or zeros [rad/s] of the transfer
    from the input port (n1, n2) to the output voltage v(n3) − v(n4); ``vol``: the input
    is a voltage across the port (shorted for the poles), ``cur``: a current into it."""

    in_p: str
    in_n: str
    out_p: str
    out_n: str
    input: Literal["vol", "cur"] = "vol"
    which: Literal["pol", "zer", "pz"] = "pz"
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)

    kind = "pz"


@dataclass(frozen=True)
class SensSpec:
    """``.sens v(a[,b])|i(Vx) [ac dec|oct|lin N fstart fstop]``: derivatives of one output
    with respect to every element's value, at DC or over a frequency sweep."""

    output: "Probe"
    sweep: Sweep | None = None
    points: int = 0
    fstart: float = 0.0
    fstop: float = 0.0
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)

    kind = "sens"


@dataclass(frozen=True)
class SpSpec:
    """``.sp dec|oct|lin N fstart fstop [1]``: S-, Y- and Z-parameters of the ports (voltage
    sources with ``portnum``) over a frequency sweep (ngspice 39); with the flag 1, also
    their noise parameters (``noise``)."""

    sweep: Sweep
    points: int
    fstart: float
    fstop: float
    noise: bool = False
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)

    kind = "sp"


Analysis = AcSpec | TranSpec | NoiseSpec | OpSpec | PzSpec | SensSpec | SpSpec


@dataclass(frozen=True)
class Probe:
    """An output quantity: ``v(a)``, ``v(a,b)``, ``i(V1)``, with an optional AC
    modifier ``m p r i db`` (``vm(a)``, ``vdb(a)``...).

    ``text`` is the canonical lower-case spelling used for CSV headers.
    """

    quantity: Literal["v", "i", "noise", "expr"]  # expr: args = (column name, expression)
    args: tuple[str, ...]
    modifier: str = ""

    @classmethod
    def from_text(cls, text: str) -> "Probe":
        """``"v(out)"``, ``"v(a,b)"``, ``"vdb(out)"``, ``"i(V1)"`` → Probe (case-insensitive)."""
        m = _PROBE_TEXT.fullmatch(text.strip().lower())
        if not m:
            raise ValueError(f"not an output like v(node), v(a,b) or i(Vname): {text!r}")
        q, mod, inner = m.group(1), m.group(2), m.group(3)
        args = tuple("0" if a.strip() == "gnd" else a.strip() for a in inner.split(","))
        if not all(args) or len(args) > (2 if q == "v" else 1):
            raise ValueError(f"wrong number of arguments in {text!r}")
        return cls(q, args, mod)

    @property
    def text(self) -> str:
        if self.quantity in ("noise", "expr"):
            return self.args[0]
        return f"{self.quantity}{self.modifier}({','.join(self.args)})"


@dataclass(frozen=True)
class PrintSpec:
    """``.print ac|tran|noise|op out1 out2 ...``."""

    analysis: str
    outputs: tuple[Probe, ...]
    loc: SourceLoc = field(default=SourceLoc(), compare=False, repr=False)
