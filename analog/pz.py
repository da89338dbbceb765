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
from scipy.sparse.csgraph import connected_components, minimum_spanning_tree

from circuits import CurrentSource, Netlist, PzSpec, VoltageSource

from .errors import SingularCircuitError
from .mna import MnaSystem, assemble, require_linear
from .results import write_csv_atomic
from .statespace import FINITE_TOL, balance_pencil, structurally_singular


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
    r, c, gamma = balance_pencil(A, E)
    As, Es = r[:, None] * A * c[None, :], gamma * (r[:, None] * E * c[None, :])
    w, vl, vr = sla.eig(As, Es, left=True, right=True, homogeneous_eigvals=True)
    alpha, beta = w
    if np.any((np.abs(alpha) <= 1e-13 * np.abs(As).max(initial=0.0))
              & (np.abs(beta) <= 1e-13 * np.abs(Es).max(initial=0.0))):
        raise SingularCircuitError(singular)
    # finite by both tests: QZ's |β| > FINITE_TOL·|α| (its exact β = 0 of structural
    # infinite modes) and the staircase's count (its rank decisions remove the split
    # Jordan blocks at infinity that pass the first test)
    k = min(_finite_count(As, Es, singular),
            int(np.count_nonzero(np.abs(beta) > FINITE_TOL * np.abs(alpha))))
    # most finite first: |α|/(|α| + |β|) orders as |α/β| without overflowing at α ≈ 0
    finite = np.argsort(np.abs(alpha) / (np.abs(alpha) + np.abs(beta)), kind="stable")[:k]
    lam = alpha[finite] / beta[finite]
    # first-order error of each computed eigenvalue (backward error eps on A and E):
    # eps·‖y‖‖x‖(‖A‖ + |λ|‖E‖)/|yᴴEx|, unit-norm vectors; huge for a split Jordan block
    y, x = vl[:, finite], vr[:, finite]
    yEx = np.abs(np.sum(y.conj() * (Es @ x), axis=0))
    norm_a, norm_e = np.linalg.norm(As, 2), np.linalg.norm(Es, 2)
    with np.errstate(divide="ignore"):
        err = np.finfo(float).eps * (norm_a + np.abs(lam) * norm_e) / yEx
    roots, mult = _multiple(lam, err, np.abs(lam).max(initial=0.0))
    return gamma * roots, mult


def _multiple(lam: np.ndarray, err: np.ndarray, norm: float) -> tuple[np.ndarray, np.ndarray]:
    """Group the eigenvalues a defective (Jordan) root was split into by rounding.

    A root of multiplicity m is computed as m values on a circle of radius up to
    ≈ |λ|·(c·eps)^(1/m) (c = 64·n) around it, each with a huge first-order error
    ``err`` (its left and right eigenvectors are almost orthogonal through E); their
    mean is accurate to ≈ eps (the trace of the invariant subspace is well
    conditioned).  A cluster is one root when its radius is within both bounds
    (:func:`fits`): rounding cannot tell its members apart, while distinct roots,
    however close, are computed to better than their distance.  Clusters are found top
    down (:func:`split`), and each is reported as its mean, repeated exactly m times.
    Values below ``c·eps·norm`` are the origin (indistinguishable from 0).

    Returns
    -------
    roots : complex ndarray, each cluster's mean repeated m times
    mult : int ndarray, the multiplicity of each entry of ``roots``
    """
    n = len(lam)
    ceps = 64 * max(n, 1) * np.finfo(float).eps
    lam = np.where(np.abs(lam) <= ceps * norm, 0.0, lam).astype(complex)

    def fits(group: np.ndarray) -> bool:
        # one root if the values are within the Jordan radius of their mean and within the
        # first-order error of each of them (c·err): rounding cannot tell them apart,
        # while distinct roots, however close, are computed to better than their distance
        m, mu = len(group), lam[group].mean()
        radius = np.abs(lam[group] - mu).max()
        return bool(radius <= abs(mu) * ceps ** (1.0 / m)
                    and radius <= 64 * n * err[group].min())

    def split(group: np.ndarray) -> list[np.ndarray]:
        # top down: values a and b are linked for clusters of `cap` members when closer than
        # 2·max(|a|,|b|)·ceps^(1/cap), i.e. for cap ≥ c_ab = log(ceps) / log(|a−b| / 2max);
        # a piece (connected component) that fits its own size is kept, one that does not
        # is split at the next cap that disconnects it (below its minimum spanning tree's
        # largest c_ab).  A big Jordan circle is never grown from pairs: two neighbours on
        # it are far from fitting as a double root.
        out: list[np.ndarray] = []
        todo = [(group, len(group))]
        while todo:
            piece, cap = todo.pop()
            if len(piece) == 1 or fits(piece):
                out.append(piece)
                continue
            z = lam[piece]
            size = np.maximum(np.abs(z)[:, None], np.abs(z)[None, :])
            ratio = np.abs(z[:, None] - z[None, :]) / (2 * np.where(size > 0, size, 1.0))
            with np.errstate(divide="ignore"):
                c = np.where(ratio < 1, np.log(ceps) / np.log(np.minimum(ratio, 1 - 1e-16)), np.inf)
            c = np.maximum(c, 1.0)  # equal values: linked at any cap (a weight > 0 for the graph)
            widest = minimum_spanning_tree(np.where(np.isfinite(c), c, 0.0)).max()
            connected = connected_components(np.isfinite(c), directed=False)[0] == 1
            cap = min(cap, len(piece), int(np.ceil(widest)) if connected else cap) - 1
            link = c <= cap
            _, label = connected_components(link, directed=False)
            todo += [(piece[label == k], cap) for k in range(label.max() + 1)]
        return out

    members = {k: list(g) for k, g in enumerate(split(np.arange(n)))} if n else {}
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
    require_linear(circuit, "pz", "poles and zeros are computed on the linear circuit only; "
                   ".ac runs about the operating point")
    if spec is None:
        specs = [a for a in circuit.analyses if isinstance(a, PzSpec)]
        if not specs:
            raise ValueError("no .pz card in the netlist and no PzSpec given")
        spec = specs[0]
    from .tline import refuse_pz
    refuse_pz(circuit)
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
