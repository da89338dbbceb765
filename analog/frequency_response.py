"""``analog``'s frequency-response provider for ``circuits``' teaching page.

Registered under the entry-point group ``isd_circuits.frequency_response``
(:data:`circuits.analogy.response.GROUP`, see ``pyproject.toml``), so the page in
``circuits`` plots a transmissibility without importing ``analog``.  It is one
call of :func:`analog.ac.ac`.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from circuits import AcSpec, Netlist
from circuits.analogy.response import Response

from .ac import ac
from .mna import assemble

__all__ = ["respond", "DEFAULT_BAND"]

#: Band [Hz] and points per decade when the netlist has no ``.ac`` card.
DEFAULT_BAND = (0.1, 100.0, 50)


def respond(netlist: Netlist, probes: Sequence[str], source: str | None = None) -> Response:
    """AC response of ``probes`` over the netlist's first ``.ac`` grid (or :data:`DEFAULT_BAND`).

    Parameters
    ----------
    netlist : Netlist
    probes : sequence of str
        ``v(node)`` / ``v(a,b)`` texts.
    source : str or None
        Source driven with a unit phasor (the others zero); None: the sources'
        ``AC`` values.

    Returns
    -------
    Response
        Frequencies [Hz] and each probe's phasor [V per unit input].

    Raises
    ------
    ValueError
        ``source`` is not an independent source of the netlist.
    """
    system = assemble(netlist)
    u = None
    if source is not None:
        names = [n.lower() for n in system.inputs]
        if source.lower() not in names:
            raise ValueError(f"no independent source '{source}' (sources: "
                             f"{', '.join(system.inputs) or 'none'})")
        u = np.zeros(len(names), dtype=complex)
        u[names.index(source.lower())] = 1.0
    if any(isinstance(a, AcSpec) for a in netlist.analyses):
        freqs = None
    else:
        lo, hi, per = DEFAULT_BAND
        freqs = np.logspace(np.log10(lo), np.log10(hi), int(per * np.log10(hi / lo)) + 1)
    res = ac(system, freqs, u=u, probes=list(probes))
    return Response(tuple(float(f) for f in res.freqs),
                    {p: tuple(complex(z) for z in res[p]) for p in probes}, res.method)
