"""Independent sub-circuits of one MNA system.

Circuits that share only the ground node (e.g. 1000 seats in one netlist) have a
block-diagonal MNA system after permutation.  Each block is solved on its own,
and blocks with identical matrices share one state-space reduction.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .mna import MnaSystem


@dataclass(frozen=True, eq=False)
class Block:
    """Unknown indices ``rows`` of the parent system and the sub-system on them."""

    rows: np.ndarray
    inputs: np.ndarray
    system: MnaSystem
    key: str


def split(system: MnaSystem) -> list[Block]:
    """Split into independent blocks (connected components of the matrix pattern)."""
    B = system.B
    n_nodes = len(system.nodes)
    if system.is_sparse:
        pattern = (abs(system.G) + abs(system.C)).tocsr()
    else:
        pattern = sp.csr_matrix((system.G != 0) | (system.C != 0))
    count, labels = connected_components(pattern, directed=False)
    if count == 1:  # the common case: one circuit, no copies or hashing needed
        rows = np.arange(system.size)
        cols = np.flatnonzero(np.any(B != 0, axis=0))
        sub = system if len(cols) == B.shape[1] else replace(
            system, B=B[:, cols], inputs=tuple(system.inputs[j] for j in cols))
        return [Block(rows, cols, sub, "single")]
    order = np.argsort(labels, kind="stable")
    bounds = np.searchsorted(labels[order], np.arange(count + 1))
    if system.is_sparse:
        # permuted once, so that every block is a contiguous slice (linear in the block count)
        Gp = system.G[order][:, order].tocsr()
        Cp = system.C[order][:, order].tocsr()
        take = lambda M, a, b: M[a:b][:, a:b].toarray()  # noqa: E731
    else:
        Gp, Cp = system.G[np.ix_(order, order)], system.C[np.ix_(order, order)]
        take = lambda M, a, b: M[a:b, a:b].copy()  # noqa: E731
    blocks = []
    for k in range(count):
        a, b = bounds[k], bounds[k + 1]
        rows = order[a:b]
        cols = np.flatnonzero(np.any(B[rows] != 0, axis=0))
        Gb, Cb = take(Gp, a, b), take(Cp, a, b)
        Bb = B[np.ix_(rows, cols)]
        digest = hashlib.sha1(b"".join(np.ascontiguousarray(m).tobytes() for m in (Gb, Cb, Bb))
                              + repr((Gb.shape, Bb.shape)).encode()).hexdigest()
        node_rows = rows[rows < n_nodes]
        branch_rows = rows[rows >= n_nodes] - n_nodes
        sub = replace(system, G=Gb, C=Cb, B=Bb,
                      nodes=tuple(system.nodes[i] for i in node_rows),
                      branches=tuple(system.branches[i] for i in branch_rows),
                      inputs=tuple(system.inputs[j] for j in cols),
                      noise_sources=())
        blocks.append(Block(rows, cols, sub, digest))
    return blocks
