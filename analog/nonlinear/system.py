"""A nonlinear circuit's equations at one ``x``: residual, Jacobians and the Newton solve.

The linear part is :func:`analog.mna.assemble`'s ``G, C, B``; the nonlinear elements are
the device groups of :func:`analog.nonlinear.device.groups_for`.  At ``x`` (SI units)::

    F(x) = G x + f(x) − s·B u          (the DC residual [A or V])
    J(x) = G + ∂f/∂x                   (its exact Jacobian [S or 1])
    Cq(x) = C + ∂q/∂x                  (the charge Jacobian [F or H], transient and AC)

The Newton matrix is solved as the linear path solves its matrices: dense LAPACK up to
:data:`~analog.defaults.SPARSE_THRESHOLD` unknowns; above, LAPACK's banded LU after
reverse Cuthill–McKee where the band is narrow (:mod:`analog.banded`; a diode ladder's
is tridiagonal, solved by LAPACK's ``gtsv``; the pattern, hence the plan, is computed
once), else SuperLU (``splu``).  The pattern of ``G`` plus the groups' triplets is fixed while the
groups return the same rows and columns, so each iteration only scatters values.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import cache, cached_property
from typing import Any, Mapping, Sequence

import numpy as np
import scipy.sparse as sp

from circuits import Netlist

from ..defaults import IC_CONDUCTANCE
from ..mna import MnaSystem, assemble, small_signal_system
from .device import DeviceGroup, EvalContext, Index, Loaded, groups_for

__all__ = ["Hold", "NonlinearSystem", "JacobianSolver", "build", "linearised"]


@dataclass(frozen=True)
class Hold:
    """Node voltages held during a Newton solve (``.nodeset``, a transient's ``.ic``).

    As ngspice's CKTload: the held node's KCL row loses its node-voltage entries and reads
    ``v = value``, or ``g·v + (branch currents) = g·value`` with ``g`` =
    :data:`~analog.initial.IC_CONDUCTANCE` when a branch current enters the row.

    Attributes
    ----------
    rows : ndarray of int
        Unknown indices of the held nodes.
    values : ndarray
        Their voltages [V].
    """

    rows: np.ndarray
    values: np.ndarray


@dataclass(frozen=True, eq=False)
class NonlinearSystem:
    """The linear MNA system and the device groups of a nonlinear netlist.

    Attributes
    ----------
    mna : MnaSystem
        The linear part (nonlinear elements stamp only what they own that is linear).
    groups : tuple of DeviceGroup
        One group per nonlinear element kind.
    index : Index
        Node and branch positions the groups were built with.
    g_rows, g_cols, g_vals : ndarray
        ``G`` as COO triplets (duplicates summed).
    c_rows, c_cols, c_vals : ndarray
        ``C`` as COO triplets (the transient's ``a0·C`` companion term).
    """

    mna: MnaSystem
    groups: tuple[DeviceGroup, ...]
    index: Index
    g_rows: np.ndarray = field(repr=False)
    g_cols: np.ndarray = field(repr=False)
    g_vals: np.ndarray = field(repr=False)
    c_rows: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0, np.intp))
    c_cols: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0, np.intp))
    c_vals: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))

    @property
    def size(self) -> int:
        return self.mna.size

    @property
    def n_nodes(self) -> int:
        return len(self.mna.nodes)

    def labels(self) -> list[str]:
        """``v(node)`` and ``i(element)`` of each unknown, in order."""
        return ([f"v({n})" for n in self.mna.nodes]
                + [f"i({b.lower()})" for b in self.mna.branches])

    def initial_states(self) -> list[Any]:
        return [g.initial_state() for g in self.groups]

    def loads(self, x: np.ndarray, ctx: EvalContext, states: Sequence[Any]) -> list[Loaded]:
        # an exponential overflowing far from the solution is a failed iteration (the
        # solve sees inf and reports it), not a warning
        with np.errstate(over="ignore", invalid="ignore"):
            return [g.load(x, ctx, s) for g, s in zip(self.groups, states)]

    def residual(self, x: np.ndarray, ctx: EvalContext, states: Sequence[Any],
                 rhs: np.ndarray, diag_gmin: float = 0.0, hold: Hold | None = None,
                 a0: float = 0.0, hist: np.ndarray | None = None,
                 loaded: list[Loaded] | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``F(x)`` and the triplets of ``J(x)``.

        At a transient time point the integration formula makes the charges' currents
        ``a0·(C x + q(x)) + hist`` (:mod:`analog.nonlinear.integrate`):
        ``F = G x + f(x) + a0·(C x + q(x)) + hist − rhs`` and
        ``J = G + ∂f/∂x + a0·(C + ∂q/∂x)``.

        Parameters
        ----------
        x : ndarray
            The unknowns [V, A].
        ctx : EvalContext
        states : sequence
            Each group's accepted state.
        rhs : ndarray
            ``s·B u`` [A or V], the source-stepping factor already applied.
        diag_gmin : float
            A conductance [S] from every node to ground (ngspice's ``diagGmin`` of gmin
            stepping).
        hold : Hold, optional
            Node voltages held (see :class:`Hold`).
        a0 : float
            The formula's weight of the new charge [1/s] (0: DC).
        hist : ndarray, optional
            The formula's part of the charges' currents fixed during the step [A or V].
        loaded : list of Loaded, optional
            The groups' contributions at ``x`` when already evaluated.
        """
        if loaded is None:
            loaded = self.loads(x, ctx, states)
        n = self.size
        F = self.mna.G @ x - rhs
        for ld in loaded:
            if len(ld.f_rows):
                F += np.bincount(ld.f_rows, ld.f_vals, minlength=n)
        rows = [self.g_rows] + [ld.j_rows for ld in loaded]
        cols = [self.g_cols] + [ld.j_cols for ld in loaded]
        vals = [self.g_vals] + [ld.j_vals for ld in loaded]
        if a0:
            q = self.mna.C @ x
            for ld in loaded:
                if len(ld.q_rows):
                    q += np.bincount(ld.q_rows, ld.q_vals, minlength=n)
            F += a0 * q
            if hist is not None:
                F += hist
            rows += [self.c_rows] + [ld.c_rows for ld in loaded]
            cols += [self.c_cols] + [ld.c_cols for ld in loaded]
            vals += [a0 * self.c_vals] + [a0 * ld.c_vals for ld in loaded]
        if diag_gmin:
            nodes = np.arange(self.n_nodes)
            F[:self.n_nodes] += diag_gmin * x[:self.n_nodes]
            rows.append(nodes), cols.append(nodes), vals.append(np.full(self.n_nodes, diag_gmin))
        r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
        if hold is not None and len(hold.rows):
            r, c, v, F = _held(self.n_nodes, n, r, c, v, F, x, hold)
        return F, r, c, v

    def jacobian(self, x: np.ndarray, ctx: EvalContext, states: Sequence[Any]):
        """``G + ∂f/∂x`` at ``x``, in ``G``'s format (dense or CSR)."""
        loaded = self.loads(x, ctx, states)
        return _add(self.mna.G, [(ld.j_rows, ld.j_cols, ld.j_vals) for ld in loaded])

    def charge_jacobian(self, x: np.ndarray, ctx: EvalContext, states: Sequence[Any]):
        """``C + ∂q/∂x`` at ``x``, in ``C``'s format (dense or CSR)."""
        loaded = self.loads(x, ctx, states)
        return _add(self.mna.C, [(ld.c_rows, ld.c_cols, ld.c_vals) for ld in loaded])

    def charged(self) -> list[tuple[int, DeviceGroup]]:
        """The groups that may have charges, with their positions."""
        return [(k, g) for k, g in enumerate(self.groups) if getattr(g, "has_charges", True)]

    @cached_property
    def _dense_g_c(self) -> tuple[np.ndarray, np.ndarray]:
        return (np.array(self.mna.G, dtype=float, order="F"),
                np.array(self.mna.C, dtype=float, order="F"))

    def dense_base(self, a0: float, diag_gmin: float = 0.0) -> np.ndarray:
        """``G + a0·C`` (plus ``diag_gmin`` on the node rows), dense and column-major (the
        order LAPACK factors in place): the part of a Newton matrix fixed during a solve."""
        G, C = self._dense_g_c
        M = G + a0 * C if a0 else G.copy(order="F")
        if diag_gmin:
            k = np.arange(self.n_nodes)
            M[k, k] += diag_gmin
        return M

    def dense_residual(self, x: np.ndarray, loaded: list[Loaded], base: np.ndarray,
                       rhs: np.ndarray, a0: float, hist: np.ndarray | None,
                       solver: "JacobianSolver") -> tuple[np.ndarray, np.ndarray]:
        """:meth:`residual` of a dense system without held nodes, on the matrix of
        :meth:`dense_base`: ``F`` and ``J`` (column-major), the groups' triplets scattered
        by the positions ``solver`` keeps for their fixed patterns."""
        n = self.size
        F = base @ x - rhs
        if hist is not None:
            F += hist
        flats, vals = [], []
        for ld in loaded:
            if len(ld.f_rows):
                F += np.bincount(ld.f_rows, ld.f_vals, minlength=n)
            if len(ld.j_rows):
                flats.append(solver.flat(ld.j_rows, ld.j_cols))
                vals.append(ld.j_vals)
            if a0 and len(ld.q_rows):
                F += a0 * np.bincount(ld.q_rows, ld.q_vals, minlength=n)
            if a0 and len(ld.c_rows):
                flats.append(solver.flat(ld.c_rows, ld.c_cols))
                vals.append(a0 * ld.c_vals)
        if not flats:
            return F, base.copy(order="F")
        flat = flats[0] if len(flats) == 1 else np.concatenate(flats)
        val = vals[0] if len(vals) == 1 else np.concatenate(vals)
        return F, base + np.bincount(flat, val, minlength=n * n).reshape(n, n).T

    def newton_rhs(self, x: np.ndarray, loaded: list[Loaded], rhs: np.ndarray, a0: float,
                   hist: np.ndarray | None) -> np.ndarray:
        """``J x − F(x)`` of :meth:`dense_residual`, formed without the linear part, which
        cancels exactly: ``rhs − hist`` plus each group's ``∂f/∂x·x − f`` and
        ``a0·(∂q/∂x·x − q)``.  Solving ``J x_new`` for it is ngspice's Newton iteration:
        where the circuit is linear the new point repeats to the last bit, whereas a step
        ``−J⁻¹F`` carries the rounding of ``F``'s cancellation (``a0·C·x + hist``, large
        against the residual at short steps) into every unknown, which a branch current
        measured through ``a0·C`` amplifies past ``abstol``."""
        n = self.size
        b = np.array(rhs, dtype=float)
        if hist is not None:
            b -= hist
        for ld in loaded:
            if len(ld.f_rows):
                b -= np.bincount(ld.f_rows, ld.f_vals, minlength=n)
            if len(ld.j_rows):
                b += np.bincount(ld.j_rows, ld.j_vals * x[ld.j_cols], minlength=n)
            if a0 and len(ld.q_rows):
                b -= a0 * np.bincount(ld.q_rows, ld.q_vals, minlength=n)
            if a0 and len(ld.c_rows):
                b += a0 * np.bincount(ld.c_rows, ld.c_vals * x[ld.c_cols], minlength=n)
        return b

    def charges(self, x: np.ndarray, ctx: EvalContext, states: Sequence[Any]) -> np.ndarray:
        """``C x + q(x)`` [C or Wb] per row."""
        return self.mna.C @ x + self.device_charges(x, ctx, states)

    def device_charges(self, x: np.ndarray, ctx: EvalContext, states: Sequence[Any]
                       ) -> np.ndarray:
        """``q(x)`` [C or Wb] per row: the groups' charges alone."""
        out = np.zeros(self.size)
        charged = self.charged()
        if not charged:
            return out
        with np.errstate(over="ignore", invalid="ignore"):
            loaded = [g.load(x, ctx, states[k]) for k, g in charged]
        for ld in loaded:
            if len(ld.q_rows):
                out += np.bincount(ld.q_rows, ld.q_vals, minlength=self.size)
        return out

    def charge_rows(self, x: np.ndarray, ctx: EvalContext, states: Sequence[Any]
                    ) -> np.ndarray:
        """The rows where a group puts a charge (sorted, each once)."""
        with np.errstate(over="ignore", invalid="ignore"):
            rows = [g.load(x, ctx, states[k]).q_rows for k, g in self.charged()]
        return np.unique(np.concatenate(rows + [np.zeros(0, np.intp)])).astype(np.intp)


def _held(n_nodes, n, r, c, v, F, x, hold: Hold):
    """The triplets and residual with the held rows replaced (see :class:`Hold`)."""
    is_held = np.zeros(n, dtype=bool)
    is_held[hold.rows] = True
    in_row = is_held[r]
    branch_entry = in_row & (c >= n_nodes) & (v != 0.0)
    has_branch = np.zeros(n, dtype=bool)
    has_branch[r[branch_entry]] = True
    g = np.where(has_branch[hold.rows], IC_CONDUCTANCE, 1.0)
    keep = ~in_row | (c >= n_nodes)
    r, c, v = r[keep], c[keep], v[keep]
    F = F.copy()
    kept_branch = is_held[r]
    F[hold.rows] = g * (x[hold.rows] - hold.values)
    F += np.bincount(r[kept_branch], v[kept_branch] * x[c[kept_branch]], minlength=n)
    return (np.concatenate([r, hold.rows]), np.concatenate([c, hold.rows]),
            np.concatenate([v, g]), F)


def _add(base, triplets):
    parts = [t for t in triplets if len(t[0])]
    if not parts:
        return base
    r, c, v = (np.concatenate([t[k] for t in parts]) for k in range(3))
    extra = sp.coo_matrix((v, (r, c)), shape=base.shape)
    if sp.issparse(base):
        return (base + extra).tocsr()
    return base + extra.toarray()


class JacobianSolver:
    """Solves ``J Δ = b`` from COO triplets, keeping the pattern's plan between calls.

    Dense up to the linear path's sparse threshold; banded LU after RCM on a narrow
    pattern; SuperLU otherwise.  The plan is rebuilt only when the triplets' rows and
    columns change.
    """

    def __init__(self, n: int, sparse: bool):
        self.n, self.sparse = n, sparse
        self._key: tuple[np.ndarray, np.ndarray] | None = None
        self._band = None
        self._flat: np.ndarray | None = None
        self._flats: dict[tuple[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._floor: tuple[tuple, np.ndarray] | None = None

    def floor(self, n_nodes: int, vntol: float, abstol: float) -> np.ndarray:
        """The absolute tolerances of the unknowns: ``vntol`` [V] for the node voltages,
        ``abstol`` [A] for the branch currents (kept between solves)."""
        key = (n_nodes, vntol, abstol)
        if self._floor is None or self._floor[0] != key:
            out = np.full(self.n, abstol)
            out[:n_nodes] = vntol
            self._floor = (key, out)
        return self._floor[1]

    def flat(self, r: np.ndarray, c: np.ndarray) -> np.ndarray:
        """Column-major positions ``c·n + r`` of triplets, kept for arrays a group hands
        back unchanged at every load (its fixed pattern; the entry holds them, so their
        identity is theirs)."""
        hit = self._flats.get((id(r), id(c)))
        if hit is not None and hit[0] is r and hit[1] is c:
            return hit[2]
        out = c * self.n + r
        if len(self._flats) < 64:
            self._flats[id(r), id(c)] = (r, c, out)
        return out

    def solve_dense(self, J: np.ndarray, b: np.ndarray) -> np.ndarray | None:
        """``J Δ = b`` by LAPACK's ``getrf``/``getrs`` (``dgesv``) in place, ``J``
        column-major; ``None`` where ``J`` is singular or the solution not finite."""
        _, _, out, info = _dgesv()(J, b, overwrite_a=1, overwrite_b=1)
        return out if info == 0 and np.isfinite(out).all() else None

    def _plan(self, r: np.ndarray, c: np.ndarray) -> None:
        self._key = (r.copy(), c.copy())
        self._band, self._flat = None, None
        n = self.n
        if not self.sparse:
            self._flat = r * n + c
            return
        from ..banded import plan

        pattern = sp.coo_matrix((np.ones(len(r)), (r, c)), shape=(n, n)).tocsr()
        pattern = pattern + sp.identity(n, format="csr")
        band = plan(pattern)
        if band is not None:
            self._band = band
            i, j = band.inv[r], band.inv[c]
            if band.kl <= 1 and band.ku <= 1:
                # tridiagonal (a ladder): LAPACK's gtsv, 4× faster than gbsv's per-column
                # calls at this width; rows of (3, n): super, diagonal, sub
                self._flat = np.where(i < j, i, np.where(i == j, n + i, 2 * n + j))
            else:
                self._flat = (band.kl + band.ku + i - j) * n + j

    def solve(self, r: np.ndarray, c: np.ndarray, v: np.ndarray, b: np.ndarray) -> np.ndarray | None:
        """The solution, or ``None`` where ``J`` is singular (to working precision)."""
        n = self.n
        key = self._key
        if key is None or len(key[0]) != len(r) or not (np.array_equal(key[0], r)
                                                       and np.array_equal(key[1], c)):
            self._plan(r, c)
        if not self.sparse:
            J = np.bincount(self._flat, v, minlength=n * n).reshape(n, n)
            try:
                out = np.linalg.solve(J, b)
            except np.linalg.LinAlgError:
                return None
            return out if np.all(np.isfinite(out)) else None
        if self._band is not None:
            from scipy.linalg.lapack import dgbsv

            p = self._band
            if p.kl <= 1 and p.ku <= 1:
                from scipy.linalg.lapack import dgtsv

                t = np.bincount(self._flat, v, minlength=3 * n).reshape(3, n)
                _, _, _, x, info = dgtsv(t[2, :-1], t[1], t[0, :-1], b[p.perm], overwrite_dl=1,
                                         overwrite_d=1, overwrite_du=1, overwrite_b=1)
                return x[p.inv] if info == 0 and np.all(np.isfinite(x)) else None
            ab = np.bincount(self._flat, v, minlength=p.ldab * n).reshape(p.ldab, n)
            _, _, x, info = dgbsv(p.kl, p.ku, ab, b[p.perm], overwrite_ab=1, overwrite_b=1)
            return x[p.inv] if info == 0 and np.all(np.isfinite(x)) else None
        import scipy.sparse.linalg as spla

        J = sp.csc_matrix((v, (r, c)), shape=(n, n))
        try:
            out = spla.splu(J).solve(b)
        except RuntimeError:
            return None
        return out if np.all(np.isfinite(out)) else None


@cache
def _dgesv():
    from scipy.linalg.lapack import dgesv

    return dgesv


def build(circuit: Netlist | MnaSystem, kinds: Mapping[str, str] | None = None) -> NonlinearSystem:
    """The nonlinear system of a netlist (or of its assembled linear part).

    Parameters
    ----------
    circuit : Netlist or MnaSystem
    kinds : mapping, optional
        Element class name → ``"module:builder"`` (default
        :data:`analog.nonlinear.device.KINDS`).
    """
    mna = circuit if isinstance(circuit, MnaSystem) else assemble(circuit)
    index = Index(node=mna.node_row, branch=mna.branch_row, size=mna.size)
    groups = tuple(groups_for(mna.netlist.elements, index, kinds))
    G, C = sp.coo_matrix(mna.G), sp.coo_matrix(mna.C)
    G.sum_duplicates()
    C.sum_duplicates()
    return NonlinearSystem(mna, groups, index, G.row.astype(np.intp), G.col.astype(np.intp),
                           G.data.astype(float), C.row.astype(np.intp), C.col.astype(np.intp),
                           C.data.astype(float))


def linearised(nsys: NonlinearSystem, x: np.ndarray, ctx: EvalContext,
               states: Sequence[Any]) -> MnaSystem:
    """The small-signal system about ``x``: ``G + ∂f/∂x``, ``C + ∂q/∂x`` (and a resistor's
    ``ac=`` value), for the linear AC, ``.tf`` analyses; ``operating_point`` records ``x``."""
    base = small_signal_system(nsys.mna)
    loaded = nsys.loads(x, ctx, states)
    G = _add(base.G, [(ld.j_rows, ld.j_cols, ld.j_vals) for ld in loaded])
    C = _add(base.C, [(ld.c_rows, ld.c_cols, ld.c_vals) for ld in loaded])
    return dataclasses.replace(base, G=G, C=C, small_signal=True,
                               operating_point=np.array(x, dtype=float))
