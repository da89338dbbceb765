"""Pole-zero analysis (``.pz``) of linear circuits, from the exact descriptor system.

For the transfer ``H(s) = (v(n3) − v(n4)) / input`` with the input a voltage across the
port (n1, n2) (``vol``) or a current into it (``cur``), with every independent source set
to zero (V shorted, I opened):

* the **poles** are the natural frequencies of that circuit: the finite generalised
  eigenvalues of ``(−G, C)`` (how many are finite: a staircase rank decision,
  :func:`_finite_count`);
* the **zeros** are the finite roots of ``det [[G + sC, −b], [cᵀ, 0]] = 0`` (the
  Rosenbrock pencil of the descriptor system), with the same equilibration and
  finite/infinite rule.

A root of multiplicity m is listed m times with one value and its multiplicity
(:func:`_multiple`).

Both are in rad/s (s-plane), as ngspice reports them.  For ``vol`` the port is driven
by a voltage source: the deck's own source across it, else a 0 V source added for the
analysis.  A mode that the input cannot reach or the output cannot see is a pole and a
zero at once (its factors cancel in H); both lists keep it, as ngspice's determinant
method does.
"""
from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from circuits import CurrentSource, Netlist, PzSpec, VoltageSource

from .errors import SingularCircuitError
from .mna import MnaSystem, assemble
from .results import write_csv_atomic
from .statespace import FINITE_TOL, _equilibrate, _time_scale, structurally_singular


@dataclass(frozen=True, eq=False)
class PzResult:
    """Poles and zeros [rad/s] of one ``.pz`` card (complex, sorted by modulus).

    A root of multiplicity m appears m times, each time with the same value (the mean of
    the cluster rounding split it into), so ``len(poles)`` is the number of poles as
    ngspice counts them; ``pole_multiplicity[k]`` is the multiplicity of ``poles[k]``
    (likewise for zeros).
    """

    spec: PzSpec
    poles: np.ndarray
    zeros: np.ndarray
    system: MnaSystem = field(repr=False)
    pole_multiplicity: np.ndarray = field(repr=False)
    zero_multiplicity: np.ndarray = field(repr=False)

    def distinct(self, kind: str = "poles") -> list[tuple[complex, int]]:
        """``[(root, multiplicity), ...]`` [rad/s]: each distinct pole (or zero) once."""
        roots = getattr(self, kind)
        mult = getattr(self, f"{kind[:-1]}_multiplicity")
        out: list[tuple[complex, int]] = []
        for z, m in zip(roots, mult):
            if not out or out[-1][0] != z:
                out.append((complex(z), int(m)))
        return out

    def to_dict(self) -> dict:
        """``{"poles": [[re, im], ...], "zeros": [...], "pole_multiplicity": [...],
        "zero_multiplicity": [...]}`` [rad/s]; a multiple root is listed m times."""
        out: dict = {k: [[float(z.real), float(z.imag)] for z in v]
                     for k, v in (("poles", self.poles), ("zeros", self.zeros))}
        out["pole_multiplicity"] = [int(m) for m in self.pole_multiplicity]
        out["zero_multiplicity"] = [int(m) for m in self.zero_multiplicity]
        return out

    def to_csv(self, path: str | os.PathLike) -> None:
        """``kind,re,im,multiplicity`` [rad/s], one row per pole or zero (a root of
        multiplicity m on m identical rows)."""
        kinds = ["pole"] * len(self.poles) + ["zero"] * len(self.zeros)
        values = np.concatenate([self.poles, self.zeros]).astype(complex)
        mult = np.concatenate([self.pole_multiplicity, self.zero_multiplicity]).astype(int)
        write_csv_atomic(path, ["kind", "re", "im", "multiplicity"],
                         [kinds, list(values.real), list(values.imag), [int(m) for m in mult]])

    def plot(self, ax=None):
        """Pole-zero map in the s-plane [rad/s] (matplotlib, lazily)."""
        from .plotting import plot_pz
        return plot_pz(self, ax=ax)


def _port_system(netlist: Netlist, spec: PzSpec) -> tuple[MnaSystem, str]:
    """The netlist with the analysis's input source (the deck's own, or one added)."""
    port = {spec.in_p, spec.in_n}
    want = VoltageSource if spec.input == "vol" else CurrentSource
    for e in netlist.elements:
        if isinstance(e, want) and set(e.nodes) == port:
            return assemble(netlist), e.name
    name = "vpz_input" if spec.input == "vol" else "ipz_input"
    nodes = (spec.in_p, spec.in_n) if spec.input == "vol" else (spec.in_n, spec.in_p)
    extra = want(name=name, nodes=nodes, dc=0.0, ac_mag=1.0)
    return assemble(dataclasses.replace(netlist, elements=netlist.elements + (extra,))), name


def _finite_count(A: np.ndarray, E: np.ndarray, singular: str) -> int:
    """How many finite eigenvalues the regular pencil ``A − λE`` has.

    Van Dooren's staircase for the eigenvalue at infinity: a right null space ``V₂`` of
    ``E`` (an SVD rank decision) and the rows ``Q₂`` orthogonal to ``A V₂`` make the pencil
    block triangular, ``[[Q₂ᵀ(A − λE)V₁, 0], [·, R]]`` with ``R`` constant and
    invertible: those are infinite eigenvalues.  Repeated until ``E`` of what is left has
    full rank, whose order is the count.  Why not decide on the eigenvalues themselves:
    an infinite eigenvalue of index k (a series chain of inductors, a voltage source
    across capacitors) is a Jordan block that rounding splits by ``eps^(1/k)``, so its
    computed ``β/α`` can pass for a finite pole (a spurious −1e10 rad/s on a four-stage
    series R–L chain); here it is a rank decision on ``E`` at the rounding level ``eps``,
    far below the cut ``FINITE_TOL`` (relative to ``max(‖A‖, ‖E‖)`` of the equilibrated,
    time-scaled pencil).
    """
    level = FINITE_TOL * max(np.abs(A).max(initial=0.0), np.abs(E).max(initial=0.0))
    while A.shape[0]:
        _, sv, Vt = np.linalg.svd(E)
        r = int(np.count_nonzero(sv > level))
        if r == A.shape[0]:
            break
        V1, V2 = Vt[:r].T, Vt[r:].T
        Q, R = sla.qr(A @ V2)  # full Q: the last rows of Qᵀ annihilate A V₂
        if np.abs(np.diag(R)).min() <= level:
            # A and E share a null vector: det(A − λE) ≡ 0
            raise SingularCircuitError(singular)
        Q2 = Q[:, A.shape[0] - r:]
        A, E = Q2.T @ A @ V1, Q2.T @ E @ V1
    return A.shape[0]


def _finite_roots(A: np.ndarray, E: np.ndarray, singular: str) -> tuple[np.ndarray, np.ndarray]:
    """Finite eigenvalues of ``A − λE`` and their multiplicities (see :func:`_multiple`).

    The values come from QZ on the whole equilibrated pencil (backward stable, and it
    keeps the exact zeros of the MNA structure, e.g. a zero at the origin), the number
    of them the smaller of QZ's and :func:`_finite_count`'s: the k most finite (largest
    ``|β/α|``).
    """
    if A.shape[0] == 0:
        return np.zeros(0, dtype=complex), np.zeros(0, dtype=int)
    r, c = _equilibrate(A, E)
    As, Es = r[:, None] * A * c[None, :], r[:, None] * E * c[None, :]
    gamma = _time_scale(As, Es)
    alpha, beta = sla.eigvals(As, gamma * Es, homogeneous_eigvals=True)
    if np.any((np.abs(alpha) <= 1e-13 * np.abs(As).max(initial=0.0))
              & (np.abs(beta) <= 1e-13 * gamma * np.abs(Es).max(initial=0.0))):
        raise SingularCircuitError(singular)
    # finite by both tests: QZ's |β| > FINITE_TOL·|α| (its exact β = 0 of structural
    # infinite modes) and the staircase's count (its rank decisions remove the split
    # Jordan blocks at infinity that pass the first test)
    k = min(_finite_count(As, gamma * Es, singular),
            int(np.count_nonzero(np.abs(beta) > FINITE_TOL * np.abs(alpha))))
    finite = np.argsort(-np.abs(beta) / np.maximum(np.abs(alpha), np.finfo(float).tiny))[:k]
    lam = alpha[finite] / beta[finite]
    roots, mult = _multiple(lam, np.abs(lam).max(initial=0.0))
    return gamma * roots, mult


def _multiple(lam: np.ndarray, norm: float) -> tuple[np.ndarray, np.ndarray]:
    """Group the eigenvalues a defective (Jordan) root was split into by rounding.

    A root of multiplicity m whose Jordan chain couples with strength ≈ |λ| (cascaded
    equal sections) is computed as m values on a circle of radius ≈ |λ|·(c·eps)^(1/m)
    around it (backward error c·eps, c = 64·n); their mean is accurate to ≈ eps (the
    trace of the invariant subspace is well conditioned).  Clusters are grown from the
    closest pairs and kept while every member is within that radius of the mean; each
    is then reported as its mean, repeated exactly m times.  Values below
    ``c·eps·‖F‖`` are the origin (indistinguishable from 0 in double precision).

    Returns
    -------
    roots : complex ndarray, each cluster's mean repeated m times
    mult : int ndarray, the multiplicity of each entry of ``roots``
    """
    n = len(lam)
    ceps = 64 * n * np.finfo(float).eps
    lam = np.where(np.abs(lam) <= ceps * norm, 0.0, lam).astype(complex)
    parent = list(range(n))
    members = {k: [k] for k in range(n)}

    def root(k):
        while parent[k] != k:
            k = parent[k]
        return k

    if n > 1:
        i, j = np.triu_indices(n, 1)
        size = np.maximum(np.abs(lam[i]), np.abs(lam[j]))
        rel = np.abs(lam[i] - lam[j]) / np.where(size > 0, size, 1.0)
        keep = rel <= 2 * ceps ** (1.0 / n) + (size == 0)
        order = np.argsort(rel[keep], kind="stable")
        for a, b in zip(i[keep][order], j[keep][order]):
            ra, rb = root(int(a)), root(int(b))
            if ra == rb:
                continue
            group = members[ra] + members[rb]
            mu = lam[group].mean()
            if np.abs(lam[group] - mu).max() <= abs(mu) * ceps ** (1.0 / len(group)):
                parent[rb] = ra
                members[ra] = group
                del members[rb]
    roots, mult = [], []
    for group in members.values():
        roots += [lam[group].mean()] * len(group)
        mult += [len(group)] * len(group)
    return np.asarray(roots, dtype=complex), np.asarray(mult, dtype=int)


def _sorted(z: np.ndarray, m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    z = np.asarray(z, dtype=complex)
    # a real circuit's roots come in conjugate pairs: clean the rounding of real and of
    # imaginary ones (parts below 1e-12 of the modulus)
    tiny = 1e-12 * np.abs(z)
    z = np.where(np.abs(z.imag) <= tiny, 0.0, z.imag) * 1j + np.where(np.abs(z.real) <= tiny, 0.0,
                                                                          z.real)
    order = np.lexsort((z.imag, np.abs(z)))
    return z[order], np.asarray(m, dtype=int)[order]


def pz(circuit: Netlist, spec: PzSpec | None = None) -> PzResult:
    """Poles and zeros [rad/s] of a ``.pz`` card (default: the netlist's first).

    Raises
    ------
    SingularCircuitError
        When the circuit is singular, or the output does not depend on the input.
    """
    if spec is None:
        specs = [a for a in circuit.analyses if isinstance(a, PzSpec)]
        if not specs:
            raise ValueError("no .pz card in the netlist and no PzSpec given")
        spec = specs[0]
    system, source = _port_system(circuit, spec)
    G, C = system.dense()
    none = (np.zeros(0, dtype=complex), np.zeros(0, dtype=int))
    poles, zeros = none, none
    if spec.which in ("pol", "pz"):
        if system.size and structurally_singular(G, C):
            from .diagnostics import explain
            raise explain(system, G + C, "ac")
        poles = _finite_roots(-G, C, "pole-zero analysis: the circuit is singular "
                              "(det(G + sC) vanishes for every s)")
    if spec.which in ("zer", "pz"):
        b = system.B[:, system.inputs.index(source)]
        c = np.zeros(system.size)
        for node, sign in ((spec.out_p, 1.0), (spec.out_n, -1.0)):
            row = system.node_row(node)
            if row is not None:
                c[row] += sign
        n = system.size
        A = np.zeros((n + 1, n + 1))
        E = np.zeros((n + 1, n + 1))
        A[:n, :n], A[:n, n], A[n, :n] = -G, b, -c
        E[:n, :n] = C
        zeros = _finite_roots(A, E, "pole-zero analysis: the transfer is identically zero or "
                              "undetermined (the output does not depend on the input)")
    (p, pm), (z, zm) = _sorted(*poles), _sorted(*zeros)
    return PzResult(spec, p, z, system, pm, zm)
