"""T(s) of a netlist's declared suspension network, from the netlist itself.

The ``*@ network`` annotation names the elements (or subcircuit instances)
that form the network between the working-space nodes ``*@ sws a b``.  Its
admittance ``T(s) = F/v`` [N·s/m] (force through the network per relative
velocity, mobility analogy) is found exactly: the members are copied into a
test bench with a unit voltage source across the port, reduced to state space,
and converted to polynomials.
"""
from __future__ import annotations

import numpy as np

from analog.mna import assemble
from analog.statespace import state_space
from circuits import GROUND, Netlist, Probe, VoltageSource

from .errors import RoleError
from .roles import Roles, roles_of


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
    chosen = [replace(e, nodes=tuple(port(n) for n in e.nodes)) for e in net.elements if inside(e)]
    bench = Netlist(title="T(s) test bench", elements=tuple(chosen) + (
        VoltageSource("vport__", (a, GROUND), dc=0.0, ac_mag=1.0),), path=net.path)
    ss = state_space(assemble(bench))
    L = ss.system.output_matrix([Probe("i", ("vport__",))])
    C, D = ss.output(L)
    num = _ss_numerator(ss.A, ss.B, C, D)
    den = np.poly(ss.A) if ss.order else np.array([1.0])
    num = -num  # i(V) flows into the source's + terminal: the network draws −i(V)
    return _trim(num), den


def _ss_numerator(A, B, C, D) -> np.ndarray:
    """Numerator of C (sI − A)⁻¹ B + Σ_k D_k s^k over det(sI − A)."""
    n = A.shape[0]
    den = np.poly(A) if n else np.array([1.0])
    if n:
        from scipy.signal import ss2tf
        num, _ = ss2tf(A, B, C, D[0])
        num = np.atleast_2d(num)[0]
    else:
        num = D[0][0, 0] * den
    for k, Dk in enumerate(D[1:], start=1):
        if np.any(Dk):
            num = np.polyadd(num, np.polymul(Dk[0, 0] * np.r_[1.0, np.zeros(k)], den))
    return num


def _trim(p: np.ndarray) -> np.ndarray:
    p = np.asarray(p, dtype=float)
    scale = np.abs(p).max(initial=0.0)
    k = 0
    while k < len(p) - 1 and abs(p[k]) <= 1e-14 * scale:
        k += 1
    return p[k:]
