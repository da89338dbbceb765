"""T(s) of a netlist's declared suspension network, from the netlist itself.

The ``*@ network`` annotation names the elements (or subcircuit instances)
that form the network between the working-space nodes ``*@ sws a b``.  Its
admittance ``T(s) = F/v`` [N·s/m] (force through the network per relative
velocity, mobility analogy) is found exactly: the members are copied into a
netlist of their own, whose driving-point admittance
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
    roles = roles_of(net) if roles is None else roles
    if not roles.network or not roles.sws:
        raise RoleError(f"{net.path}: declare the suspension network and its nodes "
                        "(*@ network NAME ... and *@ sws A B) to compute its T(s)")
    members = {m.lower() for m in roles.network}
    a, b = (n.lower() for n in roles.sws)

    def inside(e) -> bool:
        scope = e.scope
        while scope:
            if scope in members:
                return True
            scope = scope.rpartition(".")[0]
        return e.key in members

    def port(node: str) -> str:
        return GROUND if node == b else node

    from dataclasses import replace

    from analog.immittance import admittance

    chosen = [replace(e, nodes=tuple(port(n) for n in e.nodes)) for e in net.elements if inside(e)]
    return admittance(Netlist(title="T(s) of the declared network", elements=tuple(chosen),
                              path=net.path), a, GROUND)
