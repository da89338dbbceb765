"""The best network of a search as a mechatronic inerter: b0 ∥ motor + R/L/C network.

The study's Formula 14 maps each mechanical element of the network onto the motor's
external network with the same topology: damper c → R = Km/c [Ω], spring k → L = Km/k
[H], inerter b → C = b/Km [F]; the ball-screw inertance b0 stays mechanical.  In the
mobility analogy the motor (``netlists/lib/twoports.lib``) is an ideal transformer of
ratio √Km, so the device's admittance is b0·s + Km·Y_e(s) = b0·s + T(s).

The mapping and the subcircuit are :mod:`isd.synthesis.mechatronic`'s
(:func:`~isd.synthesis.mechatronic.to_electrical`,
:func:`~isd.synthesis.mechatronic.mechatronic_lib`): the one writer of the device.
"""
from __future__ import annotations

from typing import Any, Mapping

from isd.synthesis.mechatronic import mechatronic_lib, to_electrical
from isd.synthesis.network import Network


def mechatronic_subckt(net: Network, b0: float, km: float | None = None,
                       name: str = "TMECH") -> str:
    """``.subckt TMECH p n``: b0 between p and n, the motor from p–n to its electrical port
    e–0, and the network mapped by Formula 14 on e–0.

    Parameters
    ----------
    net : isd.synthesis.network.Network
        The network at its element values [N·s/m, N/m, kg]
        (:func:`isd.search.enumerate.network` of a searched one).
    b0 : float
        The ball-screw inertance [kg], ≥ 0.
    km : float, optional
        Motor constant [H·N/m]; default the study's (:func:`isd.synthesis.mechatronic.km_study`).
    name : str
        The subcircuit name.

    Raises
    ------
    ValueError
        A km that is not positive and finite, or a mapped value that overflows.
    """
    return mechatronic_lib(to_electrical(net, km), b0, name)


def row_subckt(row: Mapping[str, Any], km: float | None = None) -> str:
    """:func:`mechatronic_subckt` of a stored result row (its ``network``, ``values``
    and ``b0``; :func:`isd.search.store.row_network`)."""
    from isd.search.store import row_network

    return mechatronic_subckt(row_network(row), float(row["b0"]), km)
