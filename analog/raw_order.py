"""The order in which ngspice 39 lists branch currents in its rawfile plots.

ngspice numbers its equations as its devices set themselves up (CKTsetup): device kind
by kind in the order of its device table — ``F`` (cccs), ``H`` (ccvs), ``L`` (ind),
``T`` (tra), ``E`` (vcvs), ``V`` (vsrc) among the kinds that own or look up a branch —
and, within a kind, the instances in *reverse* netlist order (each new instance is put
at the head of its model's list; subcircuit elements stand where their ``X`` card
does).  An ``H``'s own branch comes first, then its controlling ``V`` source's, made
there if it has none yet; an ``F`` makes its controlling source's; a ``V`` already made
is not listed again.  The node voltages come first, in order of first appearance (as
:mod:`analog.mna` numbers them).  Checked live on the Operating Point, DC transfer
characteristic, AC and Transient plots (the same order in all four).
"""
from __future__ import annotations

from circuits import Netlist

#: ngspice's device-table order of the kinds that make branch equations (``T``, tra,
#: between ind and vcvs: checked live, though ngspice's T vectors are internal nodes, not
#: our two branch currents ``t1#i1``, ``t1#i2``).
SETUP_ORDER = ("f", "h", "l", "t", "e", "v")


def ngspice_branch_order(netlist: Netlist, branches: tuple[str, ...]) -> list[str]:
    """``branches`` (the names owning a branch current) in ngspice 39's rawfile order.

    A branch of a kind outside :data:`SETUP_ORDER` keeps its netlist order after the
    others (no such kind was checked against ngspice)."""
    owners = {b.lower(): b for b in branches}
    out: list[str] = []
    seen: set[str] = set()

    def take(name: str) -> None:
        key = name.lower()
        if key in owners and key not in seen:
            seen.add(key)
            out.append(owners[key])

    by_kind: dict[str, list] = {k: [] for k in SETUP_ORDER}
    for e in netlist.elements:
        if e.letter in by_kind:
            by_kind[e.letter].append(e)
    for kind in SETUP_ORDER:
        for e in reversed(by_kind[kind]):
            for name in (e.name,) if e.n_branches <= 1 else e.branch_names:
                take(name)  # an F owns none: nothing to take
            if kind in ("f", "h"):
                take(e.control)
    out += [b for b in branches if b.lower() not in seen]
    return out
