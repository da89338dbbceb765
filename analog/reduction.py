"""Exact state space of many noise-driven designs of one circuit, in one pass.

A white-noise shaping filter (``xf' = Af xf + Bf w``, ``u = Cf xf``) drives one
source of the circuit ``C x' + G x = B u``.  Together they form the descriptor
system ``E z' = A z + B w``, ``z = [xf; x]``, which is reduced for every design
to ``ξ' = A ξ + B w``, ``z = P ξ + D w`` with ``ξ = [xf; ξc]``: the filter
states come first and stay untouched, so ``A`` is block lower-triangular
(the filter drives the circuit, never the reverse).

The transformations depend on the circuit's *structure* only and are found once
per structure, on a representative design:

* the kernel of the circuit's ``C`` (nodes without capacitance, source branch
  currents, floating capacitor groups) by an SVD with a rank threshold;
* for index 2 (a voltage source fixing a capacitor voltage — a velocity source
  driving an inerter), the constraint rows and a pivoted choice of the
  eliminated coordinates.

Each design of the group is verified to share the structure (the structurally
zero blocks vanish to rounding, the retained blocks are well conditioned) and
is then reduced with products and solves only, which are analytic in the matrix
entries: complex-step derivatives pass through exactly.  Designs with another
structure (a value of exactly zero removes a branch) get their own plan.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg as sla

from .batch import BatchSystem
from .defaults import COND_LIMIT, JOIN_COND, MAX_PLANS, RANK_TOL, STRUCTURE_TOL
from .statespace import _equilibrate


@dataclass(frozen=True, eq=False)
class BatchStateSpace:
    """Exact state space of N filtered-noise-driven designs.

    ``ξ' = A ξ + B w``, ``z = P ξ + D w``, ``z = [filter states; MNA unknowns]``,
    ``w`` white noise of one-sided PSD ``psd``; the first ``filter_order``
    states are the filter's.  ``valid[k]`` is False where design ``k`` could
    not be reduced (singular pencil, index above 2, or numerically degenerate).

    Attributes
    ----------
    groups : tuple of (indices, A, B, P, D, plan)
        Per structure: the designs' indices and stacked ``A (g, r, r)``,
        ``B (g, r, 1)``, ``P (g, q + n, r)``, ``D (g, q + n, 1)``; ``plan``
        identifies the structure (the same object across calls of one
        :class:`Reducer`).
    """

    groups: tuple[tuple, ...]
    designs: int
    filter_order: int
    psd: float
    valid: np.ndarray


def combine(batch: BatchSystem, source: str, filt) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Descriptor form ``E z' = A z + B w`` of *white noise → filter → source → circuit*.

    ``filt`` is an :class:`analog.stochastic.ShapingFilter` (its feed-through
    ``D`` puts white noise on the source directly, as the first-order road
    velocity does); every other source of the circuit is zero.
    """
    names = [s.lower() for s in batch.template.inputs]
    if source.lower() not in names:
        raise KeyError(f"no independent source '{source}' in the circuit "
                       f"(sources: {', '.join(batch.template.inputs) or 'none'})")
    j = names.index(source.lower())
    N, n, q = batch.designs, batch.size, filt.A.shape[0]
    E = np.zeros((N, q + n, q + n), dtype=batch.G.dtype)
    A = np.zeros_like(E)
    E[:, :q, :q] = np.eye(q)
    E[:, q:, q:] = batch.C
    A[:, :q, :q] = filt.A
    A[:, q:, :q] = batch.B[:, [j]] @ filt.C
    A[:, q:, q:] = -batch.G
    B = np.zeros((q + n, 1))
    B[:q] = filt.B
    B[q:] = batch.B[:, [j]] @ filt.D  # a filter with feed-through puts noise on the source
    return E, A, B


class Reducer:
    """Reduces batches of one circuit driven through one filter; keeps the plans.

    Plans (structures) found on earlier calls are tried first, so a design loop
    pays for the SVDs once per structure.
    """

    def __init__(self, source: str, filt):
        self.source, self.filt = source, filt
        self.q = filt.A.shape[0]
        self._plans: list[_Plan] = []

    def __call__(self, batch: BatchSystem) -> BatchStateSpace:
        E, A, B = combine(batch, self.source, self.filt)
        N = E.shape[0]
        groups, valid = [], np.zeros(N, dtype=bool)
        keys, which = _patterns(batch)
        for j, key in enumerate(keys):
            self._reduce(np.flatnonzero(which == j), key, E, A, B, groups, valid)
        return BatchStateSpace(tuple(groups), N, self.q, float(self.filt.psd), valid)

    def _reduce(self, todo, key, E, A, B, groups, valid) -> None:
        """Reduce the designs ``todo`` of one sparsity pattern ``key``."""
        plans = [p for p in self._plans if p.key == key]
        tried = 0
        while len(todo):
            if tried < len(plans):
                plan = plans[tried]
                tried += 1
                new = False
            else:
                rep = int(todo[0])
                plan = _Plan.build(E[rep].real, A[rep].real, self.q)
                if plan is None:
                    todo = todo[1:]  # the representative itself cannot be reduced
                    continue
                plan = replace(plan.with_conserved(E[rep].real, A[rep].real, B.real), key=key)
                tried = len(plans) + 1
                new = True
            # Designs join a plan only when its retained blocks are well conditioned for
            # them (JOIN_COND): a near-singular block (b0 = 1e-10 kg in a plan built with
            # b0 = 50 kg) would cost accuracy, and the answer would depend on which plan
            # happened to be tried first.  Such a design gets a plan built on itself.
            ok, mats = plan.apply(E[todo], A[todo], B, JOIN_COND)
            if new:
                if not ok[0]:
                    ok0, mats0 = plan.apply(E[todo[:1]], A[todo[:1]], B, COND_LIMIT)
                    if not ok0[0]:  # the representative fails its own checks: degenerate
                        todo = todo[1:]
                        continue
                    ok = ok.copy()
                    ok[0] = True  # its own plan, at the plain singularity limit
                    mats = tuple(np.concatenate([m0, m[1:]]) for m0, m in zip(mats0, mats))
                self._plans.append(plan)
                del self._plans[:-MAX_PLANS]  # a long design loop keeps the recent structures
                plans.append(plan)
                tried = len(plans)
            if np.any(ok):
                idx = todo[ok]
                groups.append((idx,) + tuple(m[ok] for m in mats) + (plan,))
                valid[idx] = True
                todo = todo[~ok]


def _patterns(batch: BatchSystem) -> tuple[list[bytes], np.ndarray]:
    """The distinct sparsity patterns of the designs' ``G`` and ``C`` (of their real parts:
    a complex step is the same structure) and each design's pattern index.  An element
    value of exactly 0 (or an open 1/R = 0) removes a branch, which may change the
    reduction or add a conserved mode: designs share plans only within one pattern."""
    N = batch.designs
    nz = np.concatenate([(batch.G.real != 0).reshape(N, -1), (batch.C.real != 0).reshape(N, -1)],
                        axis=1)
    packed = np.packbits(nz, axis=1)
    uniq, which = np.unique(packed, axis=0, return_inverse=True)
    return [u.tobytes() for u in uniq], np.asarray(which).reshape(-1)


def reduce_driven(batch: BatchSystem, source: str, filt) -> BatchStateSpace:
    """One-off :class:`Reducer` call."""
    return Reducer(source, filt)(batch)


@dataclass(frozen=True, eq=False)
class _Plan:
    """One structure: scalings, bases and pivots from a representative design."""

    r_scale: np.ndarray
    c_scale: np.ndarray
    U: np.ndarray          # [range | kernel] rows of E (filter block: identity)
    V: np.ndarray          # [range | kernel] columns of E
    rank: int
    Pa: np.ndarray | None  # bases of the algebraic block (index 2 only)
    Qa: np.ndarray | None
    q2: int                # rank of the algebraic block
    pivots: np.ndarray | None  # ζ1 coordinates eliminated by the constraints
    free: np.ndarray | None    # ζ1 coordinates kept as states (filter first)
    q: int = 0                 # filter order: E11 = diag(filter block, circuit block)
    conserved: tuple | None = None  # (p, o, J, Jc) of the undriven modes at s = 0 (relaxed)
    key: bytes = b""                # the sparsity pattern of G and C it was built for

    @staticmethod
    def build(E: np.ndarray, A: np.ndarray, q: int) -> _Plan | None:
        if not (np.all(np.isfinite(E)) and np.all(np.isfinite(A))):
            return None
        nz = E.shape[0]
        r, c = _equilibrate(A, E)
        Es, As = r[:, None] * E * c[None, :], r[:, None] * A * c[None, :]
        # SVD of the circuit block only: the filter coordinates stay as they are
        Uc, s, Vch = np.linalg.svd(Es[q:, q:])
        top = max(s[0] if len(s) else 0.0, np.abs(Es[:q, :q]).max(initial=0.0), 1e-300)
        rc = int(np.count_nonzero(s > RANK_TOL * top))
        U, V = np.eye(nz), np.eye(nz)
        U[q:, q:], V[q:, q:] = Uc, Vch.T
        # columns: [filter | circuit range | circuit kernel]
        rank = q + rc
        A22 = U[:, rank:].T @ As @ V[:, rank:]
        m = nz - rank
        if m == 0:
            return _Plan(r, c, U, V, rank, None, None, 0, None, None, q)
        Pa, sa, Qah = np.linalg.svd(A22)
        scale = max(np.abs(As).max(), 1e-300)
        q2 = int(np.count_nonzero(sa > RANK_TOL * scale))
        if q2 == m:
            return _Plan(r, c, U, V, rank, None, None, m, None, None, q)
        K = Pa[:, q2:].T @ U[:, rank:].T @ As @ V[:, :rank]  # constraints K ζ1 = 0
        m2 = m - q2
        # eliminate circuit coordinates only, so the filter states remain states
        _, R, perm = sla.qr(K[:, q:], pivoting=True)
        if m2 > rc or abs(R[m2 - 1, m2 - 1]) <= RANK_TOL * max(np.abs(K).max(), 1e-300):
            return None  # dependent constraints: a singular pencil or index above 2
        pivots = q + perm[:m2]
        free = np.concatenate([np.arange(q), q + perm[m2:]])
        return _Plan(r, c, U, V, rank, Pa, Qah.T, q2, pivots, free, q)

    def with_conserved(self, E: np.ndarray, A: np.ndarray, B: np.ndarray) -> _Plan:
        """This plan, relaxing the representative's undriven modes at s = 0 (if any).

        A loop of springs conserves its flux (the loop's preload), a cutset of
        inerters its momentum: the reduced circuit block ``As`` is singular, and
        ``ℓᵀ ξ`` is constant for its left null vectors ``ℓ`` (extended over the
        filter states, ``ℓfᵀ = −ℓsᵀ Asf Af⁻¹``) when ``ℓᵀ B = 0``.  The relaxed
        state ``ℓᵀ ξ = 0`` (no preload, no trapped momentum) removes them exactly;
        a stationary variance does not depend on the conserved value.  Modes at
        s = 0 that the noise drives (a free mass) are kept: they have no
        stationary response.  ``p`` are the circuit coordinates eliminated (the
        largest entries of ``ℓ``, by pivoted QR), ``J`` the columns of ``As``
        that determine ``ℓ`` per design by a solve.
        """
        ok, mats = self.apply(E[None], A[None], B, COND_LIMIT)
        q = self.q
        if not ok[0] or mats[0].shape[1] == q:
            return self
        Ar = mats[0][0].real
        As = Ar[q:, q:]
        Ab, (d, _) = sla.matrix_balance(As, permute=False, separate=True)  # Ab = D⁻¹ As D
        Ub, s, _ = np.linalg.svd(Ab)
        m = int(np.count_nonzero(s <= RANK_TOL * max(s[0], 1e-300)))
        if m == 0:
            return self
        ell = Ub[:, -m:] / d[:, None]            # ℓᵀ As = 0
        _, _, perm = sla.qr(ell.T, pivoting=True)
        p, o = np.sort(perm[:m]), np.sort(perm[m:])
        _, _, permc = sla.qr(Ab[o, :], pivoting=True)
        J, Jc = np.sort(permc[:len(o)]), np.sort(permc[len(o):])
        plan = replace(self, conserved=(p, o, J, Jc))
        # keep only modes the noise does not drive (checked on the representative too)
        if not plan._relax(mats[0], mats[1], mats[2], COND_LIMIT)[0][0]:
            return self
        return plan

    def _relax(self, Ared, Bred, Pz, limit):
        """Remove the conserved modes of :meth:`with_conserved` from reduced designs:
        (ok mask, A, B, P) with ``ξ = T ξr`` on the relaxed subspace ``ℓᵀ ξ = 0``."""
        p, o, J, Jc = self.conserved
        q = self.q
        g, m = Ared.shape[0], len(p)
        As, Asf, Af = Ared[:, q:, q:], Ared[:, q:, :q], Ared[:, :q, :q]
        Minv, ok = _inverse(As[:, o][:, :, J], limit)
        Lt = np.zeros((g, m, As.shape[1]), dtype=Ared.dtype)   # ℓᵀ with ℓ_p = I
        Lt[:, :, p] = np.eye(m)
        Lt[:, :, o] = -(As[:, p][:, :, J] @ Minv)
        # the remaining columns of ℓᵀ As vanish when the design shares the conserved mode
        res = np.abs(Lt @ As[:, :, Jc]).max(axis=(1, 2))
        ok &= res <= STRUCTURE_TOL * np.maximum((np.abs(Lt) @ np.abs(As)).max(axis=(1, 2)), 1e-300)
        if q:  # ℓfᵀ Af + ℓsᵀ Asf = 0: the conserved combination includes the filter states
            Lf = -np.swapaxes(np.linalg.solve(np.swapaxes(Af, 1, 2),
                                              np.swapaxes(Lt @ Asf, 1, 2)), 1, 2)
            L = np.concatenate([Lf, Lt], axis=2)
        else:
            L = Lt
        drive = np.abs(L @ Bred).max(axis=(1, 2))
        ok &= drive <= STRUCTURE_TOL * np.maximum((np.abs(L) @ np.abs(Bred)).max(axis=(1, 2)), 1e-300)
        keep = np.concatenate([np.arange(q), q + o])
        T = np.zeros((g, Ared.shape[1], len(keep)), dtype=Ared.dtype)
        T[:, keep, np.arange(len(keep))] = 1.0
        T[:, q + p, :] = -L[:, :, keep]
        return ok, Ared[:, keep, :] @ T, Bred[:, keep], Pz @ T

    def apply(self, E: np.ndarray, A: np.ndarray, B: np.ndarray, limit: float = COND_LIMIT):
        """Reduce designs (g, nz, nz) with this structure: (ok mask, (A, B, P, D)); the
        retained blocks must have condition numbers below ``limit``."""
        g, nz = E.shape[0], E.shape[1]
        r, c, U, V, k = self.r_scale, self.c_scale, self.U, self.V, self.rank
        Es = U.T @ (r[:, None] * E * c[None, :]) @ V
        As = U.T @ (r[:, None] * A * c[None, :]) @ V
        Bs = U.T @ (r[:, None] * B)
        ok = np.ones(g, dtype=bool)
        if k < nz:  # E's kernel must be structural
            e_scale = np.abs(Es).max(axis=(1, 2))
            off = np.maximum(np.abs(Es[:, k:, :]).max(axis=(1, 2)),
                             np.abs(Es[:, :, k:]).max(axis=(1, 2)))
            ok &= off <= STRUCTURE_TOL * e_scale
        E11inv, good = _block_inverse(Es[:, :k, :k], self.q, limit)
        ok &= good
        A11, A12, A21, A22 = As[:, :k, :k], As[:, :k, k:], As[:, k:, :k], As[:, k:, k:]
        B1, B2 = Bs[:k], Bs[k:]
        V1, V2 = V[:, :k], V[:, k:]
        if self.Pa is None:  # index 1 (or an ODE)
            if nz - k:
                A22inv, good = _inverse(A22, limit)
                ok &= good
                X = -A22inv @ A21  # ζ2 = X ζ1 + Xb w
                Xb = -A22inv @ B2
                Ared = E11inv @ (A11 + A12 @ X)
                Bred = E11inv @ (B1 + A12 @ Xb)
                Pz = V1 + V2 @ X
                D = V2 @ Xb
            else:
                Ared = E11inv @ A11
                Bred = E11inv @ B1
                Pz = np.broadcast_to(V1, (g, nz, k)).copy()
                D = np.zeros((g, nz, 1), dtype=Ared.dtype)
        else:
            q2, Pa, Qa = self.q2, self.Pa, self.Qa
            R2 = Pa.T @ A22 @ Qa  # [[S, 0], [0, 0]] for every design of the group
            a_scale = np.abs(As).max(axis=(1, 2))
            off = np.maximum(np.abs(R2[:, q2:, :]).max(axis=(1, 2)),
                             np.abs(R2[:, :, q2:]).max(axis=(1, 2)))
            ok &= off <= STRUCTURE_TOL * a_scale
            Sinv, good = _inverse(R2[:, :q2, :q2], limit)
            ok &= good
            R = Pa.T @ A21
            Ra, Kc = R[:, :q2], R[:, q2:]
            Bp = Pa.T @ B2
            Ba, Bk = Bp[:q2], Bp[q2:]
            # a constraint on the states that follows white noise has no stationary answer
            ok &= bool(np.abs(Bk).max(initial=0.0) <= STRUCTURE_TOL * max(np.abs(Bs).max(), 1e-300))
            m2 = Kc.shape[1]
            G12 = A12 @ Qa
            Ga, Gb = G12[:, :, :q2], G12[:, :, q2:]
            Kainv, good = _inverse(Kc[:, :, self.pivots], limit)
            ok &= good
            N = np.zeros((g, k, k - m2), dtype=As.dtype)  # ζ1 = N ξ
            N[:, self.pivots, :] = -Kainv @ Kc[:, :, self.free]
            N[:, self.free, :] = np.eye(k - m2)
            Y = -Sinv @ Ra  # η1 = Y ζ1 + Yb w
            Yb = -Sinv @ Ba
            M_F = E11inv @ ((A11 + Ga @ Y) @ N)
            M_Gb = E11inv @ Gb
            M_B = E11inv @ (B1 + Ga @ Yb)
            Hinv, good = _inverse(Kc @ M_Gb, limit)  # hidden constraint K ζ1' = 0
            ok &= good
            Z_F = -Hinv @ (Kc @ M_F)  # η2 = Z_F ξ + Z_B w
            Z_B = -Hinv @ (Kc @ M_B)
            Ared = (M_F + M_Gb @ Z_F)[:, self.free, :]
            Bred = (M_B + M_Gb @ Z_B)[:, self.free, :]
            Qa1, Qa2 = Qa[:, :q2], Qa[:, q2:]
            Pz = V1 @ N + V2 @ (Qa1 @ (Y @ N) + Qa2 @ Z_F)
            D = V2 @ (Qa1 @ Yb + Qa2 @ Z_B)
        Pz = c[None, :, None] * Pz
        D = c[None, :, None] * D
        Bred = np.broadcast_to(Bred, (g,) + Bred.shape[-2:]).copy()
        if self.conserved is not None:
            with np.errstate(all="ignore"):
                good, Ared, Bred, Pz = self._relax(Ared, Bred, Pz, limit)
            ok &= good
        finite = np.all(np.isfinite(Ared), axis=(1, 2)) & np.all(np.isfinite(Pz), axis=(1, 2))
        return ok & finite, (Ared, Bred, Pz, D)


def _block_inverse(M: np.ndarray, q: int, limit: float = None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_inverse` of ``diag(D, M22)`` with a diagonal filter block ``D`` (q × q):
    the filter coordinates are not rotated, so the off-diagonal blocks are exact zeros."""
    if q == 0:
        return _inverse(M, limit)
    inv22, good = _inverse(M[:, q:, q:], limit)
    d = np.diagonal(M[:, :q, :q], axis1=1, axis2=2)
    inv = np.zeros_like(M)
    inv[:, q:, q:] = inv22
    idx = np.arange(q)
    with np.errstate(all="ignore"):
        inv[:, idx, idx] = 1.0 / d
    good &= np.all(np.isfinite(1.0 / np.where(d == 0, np.nan, d)), axis=1)
    return inv, good


def _inverse(M: np.ndarray, limit: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Inverses of a stack and a mask of the well-conditioned ones (1-norm
    condition number below :data:`COND_LIMIT`); rejected entries are replaced."""
    g, n = M.shape[0], M.shape[-1]
    if n == 0:
        return np.zeros_like(M), np.ones(g, dtype=bool)
    finite = np.all(np.isfinite(M), axis=(1, 2))
    Ms = M.copy()
    Ms[~finite] = np.eye(n)
    with np.errstate(all="ignore"):
        try:
            inv = np.linalg.inv(Ms)
            good = finite & np.ones(g, dtype=bool)
        except np.linalg.LinAlgError:  # a singular one in the stack: one at a time
            inv = np.empty_like(Ms)
            good = finite.copy()
            for i in range(g):
                try:
                    inv[i] = np.linalg.inv(Ms[i])
                except np.linalg.LinAlgError:
                    inv[i], good[i] = np.eye(n), False
        cond = np.abs(Ms).sum(axis=1).max(axis=1) * np.abs(inv).sum(axis=1).max(axis=1)
    good &= np.isfinite(cond) & (cond < (COND_LIMIT if limit is None else limit))
    inv[~good] = np.eye(n)
    return inv, good
