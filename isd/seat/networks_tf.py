"""T(s) of a netlist's declared suspension network, from the netlist itself.

The ``*@ network`` annotation names the elements (or subcircuit instances)
that form the network between the working-space nodes ``*@ sws a b``.  Its
admittance ``T(s) = F/v`` [N·s/m] (force through the network per relative
velocity, mobility analogy) is found exactly: the members
(:func:`circuits.selection.select`, as ``python -m circuits immittance --only @network``)
are copied into a netlist of their own, whose driving-point admittance
:func:`analog.immittance.admittance` gives as polynomials.
"""
from __future__ import annotations

import numpy as np

from circuits import GROUND, Netlist
from isd.errors import RoleError
from isd.seat.roles import Roles, roles_of


def declared_network_tf(net: Netlist, roles: Roles | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(num, den)`` of T(s), highest power first, ``den`` monic.

    Raises
    ------
    RoleError
        If the netlist declares no ``network`` or ``sws`` role.
    """
    from analog.immittance import admittance

    return admittance(declared_network(net, roles), "p", GROUND)


def declared_network(net: Netlist, roles: Roles | None = None) -> Netlist:
    """The declared network's members alone, between port node ``p`` and ground.

    Raises
    ------
    RoleError
        If the netlist declares no ``network`` or ``sws`` role.
    """
    roles = roles_of(net) if roles is None else roles
    if not roles.network or not roles.sws:
        raise RoleError(f"{net.path}: declare the suspension network and its nodes "
                        "(*@ network NAME ... and *@ sws A B) to compute its T(s)")
    from dataclasses import replace

    from circuits.selection import SelectionError, select

    try:  # the one reading of member names (elements, instances), as `immittance --only`
        members = select(net, roles.network).elements
    except SelectionError as exc:
        raise RoleError(f"{net.path}: the declared network: {exc}") from None
    a, b = (n.lower() for n in roles.sws)
    def port(node: str) -> str:
        """The port's nodes renamed p and ground; an inner node called p moves aside."""
        if node == b:
            return GROUND
        if node == a:
            return "p"
        return "p.inner" if node == "p" else node

    chosen = [replace(e, nodes=tuple(port(n) for n in e.nodes)) for e in members]
    return Netlist(title="T(s) of the declared network", elements=tuple(chosen), path=net.path)
