"""The frequency-response hook of the teaching page (dependency inversion).

The page (:mod:`circuits.analogy.page`) plots the transmissibility of a netlist's
declared probes, but a frequency response is numerics, which belong to ``analog``,
and ``circuits`` never imports ``analog``.  So ``circuits`` states what it needs —
:class:`ResponseProvider`, a callable netlist → :class:`Response` — and finds an
implementation at run time through the standard plugin mechanism: the entry points
of group :data:`GROUP` (``importlib.metadata.entry_points``).  ``analog`` registers
``analog.frequency_response:respond`` there (``pyproject.toml``); any other package
may register its own.  Without one, :func:`provider` returns None and the page says
the plot needs the ``analog`` package.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Protocol, Sequence

from ..netlist import Netlist

__all__ = ["GROUP", "Response", "ResponseProvider", "provider"]

#: Entry-point group a frequency-response provider registers under.
GROUP = "isd_circuits.frequency_response"


@dataclass(frozen=True)
class Response:
    """A small-signal frequency response of some probes of a netlist.

    Attributes
    ----------
    freqs : tuple of float
        Frequencies [Hz], increasing.
    values : mapping of str to tuple of complex
        Probe text as asked (``v(seat)``) → its phasor at each frequency, per unit
        input (node voltage [V]; in the mobility analogy a velocity [m/s] per m/s or
        per N of the input source).
    method : str
        How the provider solved it (for the page's caption).
    """

    freqs: tuple[float, ...]
    values: Mapping[str, tuple[complex, ...]] = field(default_factory=dict)
    method: str = ""


class ResponseProvider(Protocol):
    """What a provider is: ``provider(netlist, probes, source) -> Response``.

    Parameters
    ----------
    netlist : Netlist
        The parsed netlist; the provider picks the frequencies (its first ``.ac``
        card, or a default band).
    probes : sequence of str
        Probe texts, ``v(node)`` or ``v(a,b)``.
    source : str or None
        The independent source driven with a unit phasor (every other source set
        to zero); None: the sources' own ``AC`` values.
    """

    def __call__(self, netlist: Netlist, probes: Sequence[str],
                 source: str | None = None) -> Response: ...


def provider() -> ResponseProvider | None:
    """The first registered provider of :data:`GROUP` (by entry-point name), or None."""
    from importlib.metadata import entry_points

    for ep in sorted(entry_points(group=GROUP), key=lambda e: e.name):
        try:
            return ep.load()
        except Exception:   # a broken plugin must not take the page down: try the next
            continue
    return None
