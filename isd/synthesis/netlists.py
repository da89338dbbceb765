"""SPICE text for a synthesised mechanical network (force–current analogy).

Velocity ↔ voltage, force ↔ current; damper c → R = 1/c, spring k → L = 1/k,
inerter b → C = b (between two nodes).  The test bench drives the network
between ``base`` (port p) and ``seat`` (port n) with a unit velocity source
``Vbase`` and holds the seat with a 0 V source ``Vseat``, so
``i(Vseat) = T(jω)`` and ``i(Vbase) = −T(jω)`` (SPICE: the current into a
source's + terminal).

No card is formatted here: the network is converted to
:class:`circuits.analogy.MechanicalNetwork` (:meth:`Network.to_mechanical`)
and written by its mobility writer (:meth:`~circuits.analogy.MechanicalNetwork.to_net`,
:meth:`~circuits.analogy.MechanicalNetwork.subckt_text`), so that the text reads
back through :func:`circuits.analogy.read_mechanical`.  Everything written here
runs unmodified in ngspice 39 and in this project's parser.
"""
from __future__ import annotations

from circuits.analogy import VelocitySource
from isd.synthesis.network import Network

__all__ = ["AC_CARD", "NOOPAC", "mechanical_netlist", "network_lib", "bench_nodes"]

#: Default sweep of the written test benches [Hz].
AC_CARD = ".ac dec 20 0.01 1000"
#: The decks are linear and AC only: ngspice 39 skips its operating point, which a spring
#: between the two velocity sources (a loop of voltage-defined branches at DC) makes singular.
NOOPAC = ".options noopac"


def bench_nodes(net: Network) -> dict[str, str]:
    """Node of the network → node of the test bench: ports ``base`` and ``seat``,
    internal nodes prefixed ``m_``."""
    return {x: {net.p: "base", net.n: "seat"}.get(x, "m_" + x) for x in net.nodes()}


def mechanical_netlist(net: Network, title: str = "synthesised network T(s)",
                       ac_card: str = AC_CARD) -> str:
    """A runnable ``.net``: T network between ``base`` and ``seat``, unit velocity
    source, ``.ac`` sweep and ``.print ac i(vseat) i(vbase)``.

    Parameters
    ----------
    net : Network
        Springs [N/m], dampers [N·s/m] and inerters [kg] between ports ``p``, ``n``.
    title : str
        First line (one line).
    ac_card : str
        The ``.ac`` card [Hz].

    Returns
    -------
    str
        ``i(Vseat) = T(jω)`` [N·s/m] for the 1 m/s velocity of ``base``.
    """
    mech = (net.to_mechanical(title).renamed(bench_nodes(net))
            .add(VelocitySource("base", "base", dc=0.0, ac=1.0),
                 VelocitySource("seat", "seat", dc=0.0)))
    return mech.to_net((ac_card, NOOPAC), ["i(vseat)", "i(vbase)"],
                       notes=[f"structure: {net.describe()}",
                              "i(Vseat) = T(jw) [N*s/m] for the unit velocity of base."])


def network_lib(net: Network, name: str = "TNET") -> str:
    """Library text: ``.subckt TNET p n`` whose admittance is T(s) [N·s/m]."""
    head = [f"* {name}: mechanical admittance T(s) [N*s/m] in the mobility analogy",
            f"* structure: {net.describe()}",
            f"* use:  X1 a b {name}    (force from a to b = T(s)*(v(a) - v(b)))"]
    return "\n".join(head) + "\n" + net.subckt(name)
