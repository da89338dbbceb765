"""Rounding-error bounds for tests that compare two floating-point paths.

A tolerance between two computations of one quantity is the sum of their
rounding bounds, computed from the data (the problem's conditioning), not a
number that once passed: the bounds below hold for any correctly rounded
IEEE double arithmetic, whatever the CPU, BLAS kernel or summation order.
All are first-order (O(eps²) dropped) with generous constants.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla

EPS = np.finfo(float).eps
#: Relative rounding of a value ngspice prints with ``set numdgt=15`` (16 significant
#: digits, as also in its ASCII rawfiles): half a unit in the 16th digit.
NGSPICE_PRINT = 5e-16


def lu_solve_bound(M: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Componentwise bound of ``|x̂ − x|`` for ``M x = b`` solved by LU with partial
    pivoting: ``γ·|M⁻¹| |L||U| |x̂|`` with ``γ = 8·n·eps`` (Higham, *Accuracy and
    Stability*, Thm 9.3, ``γ_3n`` doubled for complex arithmetic).  ``M`` (..., n, n),
    ``x`` (..., n) or (..., n, k)."""
    M = np.asarray(M)
    n = M.shape[-1]
    Ms = M.reshape(-1, n, n)
    xs = np.asarray(x).reshape(len(Ms), n, -1)
    out = np.empty(xs.shape)
    for k, (Mk, xk) in enumerate(zip(Ms, xs)):
        P, L, U = sla.lu(Mk)
        out[k] = np.abs(np.linalg.inv(Mk)) @ (np.abs(P @ L) @ (np.abs(U) @ np.abs(xk)))
    return 8 * n * EPS * out.reshape(np.shape(x))


def ac_direct_bound(system, freqs: np.ndarray, x: np.ndarray) -> np.ndarray:
    """:func:`lu_solve_bound` of the direct AC solve ``(G + jωC) x = b`` (x: (F, n))."""
    G, C = system.dense()
    w = 2 * np.pi * np.asarray(freqs, dtype=float)
    return lu_solve_bound(G[None] + 1j * w[:, None, None] * C[None], x)


def modal_rounding_bound(system, freqs: np.ndarray, probe, conditioning: bool = False) -> np.ndarray:
    """Rounding bound of the modal evaluation ``Σ_i r_i/(s − λ_i) + Σ_k D_k s^k`` of one
    output driven by the sources' AC values: ``n·eps·(Σ_i |c_i||b_i| / |s − λ_i| +
    Σ_k |D_k u||s|^k)`` (the sum of absolute terms sets how much two evaluation orders
    may differ; no cancellation is assumed away).

    ``conditioning=True`` also covers the eigen-decomposition's own rounding against an
    exact response: eig is backward stable, so the modal data are those of a matrix
    within n·eps of ``A``, which moves the sum by at most ``cond(V)`` times the bound.
    """
    from analog.statespace import state_space

    ss = state_space(system)
    lam, V, Bv, cond = ss.modal
    u = system.ac_vector()
    L = system.output_matrix([probe])
    c = np.abs(L @ ss.P @ V)[0]
    s = 2j * np.pi * np.asarray(freqs)
    terms = (c * np.abs(Bv @ u))[None, :] / np.abs(s[:, None] - lam[None, :])
    direct = sum(np.abs((L @ Mk @ u)[0]) * np.abs(s) ** k for k, Mk in enumerate(ss.M))
    bound = 8 * system.size * EPS * (terms.sum(axis=1) + direct)
    return cond * bound if conditioning else bound


def horner_bound(coeffs, s) -> np.ndarray:
    """Bound of ``|p̂(s) − p(s)|`` for Horner's rule (``np.polyval``) of degree d:
    ``γ_2d·Σ|a_i||s|^i`` (Higham, eq. 5.3), doubled for complex ``s``."""
    a = np.abs(np.asarray(coeffs, dtype=float))
    return 2 * (len(a) - 1) * EPS * np.polyval(a, np.abs(s))


def rational_rel_bound(num, den, s) -> np.ndarray:
    """Relative rounding bound of ``polyval(num, s) / polyval(den, s)``."""
    return (horner_bound(num, s) / np.abs(np.polyval(num, s))
            + horner_bound(den, s) / np.abs(np.polyval(den, s)) + EPS)



def tree_rounding_bound(tree, s) -> np.ndarray:
    """Running first-order bound of ``|Ŷ(s) − Y(s)|`` for a series–parallel network
    evaluated as :meth:`isd.synthesis.Network.evaluate` does (sums of admittances,
    reciprocals of sums of impedances), against the same network with its element
    values unrounded: each value carries ``eps/2``, each complex operation ``2·eps``."""
    from isd.synthesis import Leaf, Parallel

    s = np.atleast_1d(np.asarray(s, dtype=complex))

    def walk(t):  # -> (computed value, bound of its error)
        if isinstance(t, Leaf):
            y = (np.full(s.shape, t.value, dtype=complex) if t.kind == "damper"
                 else t.value / s if t.kind == "spring" else t.value * s)
            return y, (EPS / 2 + (0.0 if t.kind == "damper" else 2 * EPS)) * np.abs(y)
        parts = [walk(p) for p in t.parts]
        k = len(parts)
        if isinstance(t, Parallel):  # Y = Σ y_i
            return (sum(y for y, _ in parts), sum(e for _, e in parts)
                    + 2 * k * EPS * sum(np.abs(y) for y, _ in parts))
        # series: Z = Σ 1/y_i, Y = 1/Z
        z = [1.0 / y for y, _ in parts]
        Z = sum(z)
        eZ = (sum(e / np.abs(y) ** 2 + 2 * EPS * np.abs(zi) for (y, e), zi in zip(parts, z))
              + 2 * k * EPS * sum(np.abs(zi) for zi in z))
        return 1.0 / Z, eZ / np.abs(Z) ** 2 + 2 * EPS / np.abs(Z)

    return walk(tree)[1]
