"""Banded LU after reverse Cuthill–McKee: the sparse solves of narrow circuits.

A ladder, a chain of seats or a transmission-line model has an MNA matrix that the
reverse Cuthill–McKee ordering turns into a band a few entries wide.  LAPACK's banded
LU with partial pivoting (``zgbsv``) then costs
``n·kl·(kl + ku)`` operations and no symbolic analysis: on the 10 000-element RC
ladder (5 002 unknowns) a frequency point takes 0.2 ms against SuperLU's 3.5 ms, whose
ordering and symbolic factorisation are redone at every point.  A tridiagonal band
(``kl = ku = 1``: a ladder) goes to ``zgtsv``, the same elimination with partial
pivoting in one pass: 2.0 ms against ``zgbsv``'s 3.5 ms on 50 002 unknowns, whose
per-column BLAS calls dominate so narrow a band.  Wide bands (meshes,
power grids) fill the band instead and stay with SuperLU: :func:`plan` decides from
the structure alone (:data:`~analog.defaults.BAND_MAX_WIDTH`).

Partial pivoting within the band is the same backward-stable elimination as
SuperLU's (row interchanges widen the upper band to ``kl + ku``, which the storage
holds), so the answers agree to rounding.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .defaults import BAND_MAX_WIDTH


@dataclass(frozen=True)
class BandPlan:
    """A symmetric permutation and the band it leaves.

    ``perm[k]`` is the original index of the ``k``-th unknown (``inv`` the inverse);
    ``kl``/``ku`` are the numbers of sub- and super-diagonals of the permuted matrix.
    """

    perm: np.ndarray
    inv: np.ndarray
    kl: int
    ku: int

    @property
    def ldab(self) -> int:
        """Rows of LAPACK's band storage: the band and the ``kl`` rows pivoting fills."""
        return 2 * self.kl + self.ku + 1

    def band(self, A) -> np.ndarray:
        """The permuted sparse matrix ``A`` (on the plan's pattern) in band storage."""
        coo = A.tocoo()
        i, j = self.inv[coo.row], self.inv[coo.col]
        ab = np.zeros((self.ldab, len(self.perm)), dtype=coo.data.dtype)
        np.add.at(ab, (self.kl + self.ku + i - j, j), coo.data)
        return ab


def plan(pattern, max_width: int = BAND_MAX_WIDTH) -> BandPlan | None:
    """The band plan of a square sparse ``pattern``, or None when its band after RCM
    is wider than ``max_width`` (``kl + ku``)."""
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    n = pattern.shape[0]
    sym = (abs(pattern) + abs(pattern.T)).tocsr()
    perm = np.asarray(reverse_cuthill_mckee(sym, symmetric_mode=True), dtype=np.intp)
    inv = np.empty(n, dtype=np.intp)
    inv[perm] = np.arange(n)
    coo = pattern.tocoo()
    d = inv[coo.row] - inv[coo.col]
    kl, ku = int(max(0, d.max(initial=0))), int(max(0, -d.min(initial=0)))
    if kl + ku > max_width:
        return None
    return BandPlan(perm, inv, kl, ku)


def solve_pencil(p: BandPlan, G, C, w: np.ndarray, rhs: np.ndarray,
                 L: np.ndarray | None = None) -> tuple[np.ndarray, int]:
    """Solve ``(G + jωC) x = rhs`` at every ω of ``w`` [rad/s]; G, C sparse on the plan's
    pattern, rhs (n,) or (n, k).

    Returns the solutions (F, n[, k]), or the outputs ``L x`` (F, p[, k]) when an output
    matrix ``L`` (p, n) is given (only those are kept: a sweep of a large circuit need
    not hold every unknown at every frequency), and the index of the first singular
    frequency (−1 if none).
    """
    vector = rhs.ndim == 1
    R = np.asarray(rhs[:, None] if vector else rhs, dtype=complex)[p.perm]
    gb, cb = p.band(G).astype(complex), p.band(C).astype(complex)
    Lp = None if L is None else np.asarray(L)[:, p.perm]  # L x = L[:, perm] x_permuted
    rows = len(p.perm) if Lp is None else Lp.shape[0]
    out = np.empty((len(w), rows, R.shape[1]), dtype=complex)
    solve = _tridiagonal(p, gb, cb, R) if p.kl == p.ku == 1 else _general(p, gb, cb, R)
    for k, wk in enumerate(w):
        x = solve(wk)
        if x is None:
            return out, k
        out[k] = x[p.inv] if Lp is None else Lp @ x
    return (out[..., 0] if vector else out), -1


def _general(p: BandPlan, gb: np.ndarray, cb: np.ndarray, R: np.ndarray):
    """ω → the permuted solution by ``zgbsv`` (None when singular)."""
    from scipy.linalg.lapack import zgbsv

    gb, cb = np.asfortranarray(gb), np.asfortranarray(cb)  # LAPACK's order: no copy a call
    ab = np.empty_like(gb, order="F")

    def solve(wk: float):
        np.multiply(cb, 1j * wk, out=ab)
        np.add(ab, gb, out=ab)
        _, _, x, info = zgbsv(p.kl, p.ku, ab, R, overwrite_ab=1)
        return x if info == 0 else None
    return solve


def _tridiagonal(p: BandPlan, gb: np.ndarray, cb: np.ndarray, R: np.ndarray):
    """ω → the permuted solution by ``zgtsv`` (None when singular); the three diagonals
    are the band storage's rows ``kl + ku − 1``, ``kl + ku`` and ``kl + ku + 1``."""
    from scipy.linalg.lapack import zgtsv

    mid = p.kl + p.ku
    g = (gb[mid - 1, 1:], gb[mid], gb[mid + 1, :-1])  # (super, main, sub)-diagonal
    c = (cb[mid - 1, 1:], cb[mid], cb[mid + 1, :-1])

    def solve(wk: float):
        du, d, dl = (gk + 1j * wk * ck for gk, ck in zip(g, c))
        *_, x, info = zgtsv(dl, d, du, R, overwrite_dl=1, overwrite_d=1, overwrite_du=1)
        return x if info == 0 else None
    return solve
