"""The state a transient starts from when the netlist has ``.ic`` cards.

Without ``uic`` ngspice 39 computes the transient's operating point with each ``.ic``
node held: in the node's KCL row the entries of node voltages are cleared and the row
reads ``v = ic`` (``1e10·v + branch currents = 1e10·ic`` when a branch current — a
voltage source's or an inductor's — enters the row, which it cannot clear); the right
side of that row is replaced, so a current source into the node no longer counts.
This module does the same, on the same matrix.  With ``uic`` there is no operating
point: the ``.ic`` node voltages (other nodes 0 V) are the initial vector, and a
capacitor's or inductor's own ``ic=`` overrides what they imply for it.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import scipy.sparse as sp

from circuits.elements import Capacitor, Inductor

from .defaults import IC_CONDUCTANCE
from .mna import MnaSystem


def held_op(system: MnaSystem, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """DC solution with the netlist's ``.ic`` nodes held at their values [V, A].

    Returns ``(state, printed)``: ``printed`` is every unknown as ngspice 39 writes it at
    t = 0 (a source's current included); ``state`` is the vector a transient integrates
    from, the same but for the voltage sources' (V, E, H) currents, zero when a held node's
    row holds a branch current.  Such a source's current then absorbs 1e10·(ic − v)
    (ngspice prints −5e9 A at t = 0 for a 1 V source on a node with .ic 0.5); it is no
    state, and left in the vector it would leak into the states through rounding: the
    transient recomputes it."""
    from .op import solve_dc

    n_nodes = len(system.nodes)
    G = system.G.tolil(copy=True) if system.is_sparse else np.array(system.G, dtype=float)
    rhs = np.array(rhs, dtype=float)
    held_by_branch = False
    for node, value in system.netlist.ic:
        r = system.node_row(node)
        if sp.issparse(G):
            row = G.getrow(r).toarray().ravel()
        else:
            row = G[r].copy()
        has_branch = bool(np.any(row[n_nodes:] != 0.0))
        row[:n_nodes] = 0.0
        row[r] = IC_CONDUCTANCE if has_branch else 1.0
        G[r, :] = row
        rhs[r] = row[r] * value
        held_by_branch |= has_branch
    if sp.issparse(G):
        G = G.tocsr()
    printed = solve_dc(replace(system, G=G), rhs, "tran")
    if not held_by_branch:
        return printed, printed
    state = printed.copy()
    for k, name in enumerate(system.branches):
        if name[:1].lower() in "veh":
            state[n_nodes + k] = 0.0
    return state, printed


def uic_vector(system: MnaSystem) -> np.ndarray:
    """Initial vector of a ``uic`` run before element ``ic=``: the ``.ic`` node voltages."""
    x = np.zeros(system.size)
    for node, value in system.netlist.ic:
        x[system.node_row(node)] = value
    return x


def uic_state(system: MnaSystem) -> np.ndarray:
    """The MNA vector a ``uic`` transient starts from: the ``.ic`` node voltages
    (:func:`uic_vector`), each inductor's ``ic=`` current and each capacitor's ``ic=``
    voltage (least squares where capacitors' ``ic=`` share nodes) [V, A]."""
    x = uic_vector(system)
    rows, vals = [], []
    for e in system.netlist.elements:
        if isinstance(e, Inductor) and e.ic is not None:
            x[system.branch_row(e.name)] = e.ic
        elif isinstance(e, Capacitor) and e.ic is not None:
            a, b = system.node_row(e.nodes[0]), system.node_row(e.nodes[1])
            row = np.zeros(system.size)
            if a is not None:
                row[a] = 1.0
            if b is not None:
                row[b] = -1.0
            rows.append(row)
            vals.append(e.ic)
    if rows:
        R = np.array(rows)
        x += np.linalg.lstsq(R, np.array(vals) - R @ x, rcond=None)[0]
    return x
