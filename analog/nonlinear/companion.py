"""The equations of one transient (or DC) point and their Newton–Raphson solve.

At a time point the integration formula (:mod:`analog.nonlinear.integrate`) turns
``G x + f(x) + d/dt q_tot(x) = B u`` with ``q_tot = C x + q(x)`` into the algebraic
system ``F(x) = G x + f(x) + a0·q_tot(x) + hist − B u = 0`` with the Jacobian
``G + ∂f/∂x + a0·(C + ∂q/∂x)``; DC is ``a0 = 0``, ``hist = 0``.

The Newton iteration follows ngspice's ``NIiter``/``NIconvTest``: at least two
iterations, every unknown within ``reltol·max(|x|, |x_old|) + vntol`` (node
voltages) or ``+ abstol`` (branch currents), no group limiting and every group's
own convergence test passed; at most ``itl`` iterations.  Dense below the linear
path's sparse threshold, a sparse LU (SuperLU) above it.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..mna import MnaSystem
from .device import DeviceGroup, EvalContext, Index, groups_for

__all__ = ["Equations", "Point", "NewtonFailure", "equations"]


@dataclass(frozen=True)
class Point:
    """The groups' contributions summed at one ``x``.

    Attributes
    ----------
    f, q : ndarray (n,)
        Device currents [A] and charges [C] by row.
    jf, jq : tuple of ndarray
        ``(rows, cols, vals)`` of ∂f/∂x and ∂q/∂x.
    """

    f: np.ndarray
    q: np.ndarray
    jf: tuple[np.ndarray, np.ndarray, np.ndarray]
    jq: tuple[np.ndarray, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class NewtonFailure:
    """Why a Newton solve stopped: the unknown furthest from converging and the device
    (group key) that was not converged, after ``iterations``."""

    iterations: int
    unknown: int | None
    device: str | None
    singular: bool = False


@dataclass(frozen=True, eq=False)
class Equations:
    """A netlist's linear MNA plus its device groups.

    Attributes
    ----------
    system : MnaSystem
        The linear part (``analog.mna.assemble``).
    groups : list of DeviceGroup
        One per nonlinear element kind.
    """

    system: MnaSystem
    groups: list[DeviceGroup]
    G: Any = field(repr=False)
    C: Any = field(repr=False)
    sparse: bool = False

    @property
    def size(self) -> int:
        return self.system.size

    def load(self, x: np.ndarray, ctx: EvalContext, states: Sequence[Any]) -> Point:
        """Every group's contribution at ``x``, summed by row."""
        n = self.size
        f = np.zeros(n)
        q = np.zeros(n)
        jr, jc, jv, cr, cc, cv = [], [], [], [], [], []
        for g, st in zip(self.groups, states):
            lo = g.load(x, ctx, st)
            if len(lo.f_rows):
                f += np.bincount(lo.f_rows, lo.f_vals, minlength=n)
            if len(lo.q_rows):
                q += np.bincount(lo.q_rows, lo.q_vals, minlength=n)
            jr.append(lo.j_rows)
            jc.append(lo.j_cols)
            jv.append(lo.j_vals)
            cr.append(lo.c_rows)
            cc.append(lo.c_cols)
            cv.append(lo.c_vals)
        cat = (lambda a: np.concatenate(a) if a else np.zeros(0))
        return Point(f, q, (cat(jr).astype(np.intp), cat(jc).astype(np.intp), cat(jv)),
                     (cat(cr).astype(np.intp), cat(cc).astype(np.intp), cat(cv)))

    def jacobian(self, base, p: Point, a0: float):
        """``base + ∂f/∂x + a0·∂q/∂x`` (``base = G + a0·C``), dense or CSC."""
        n = self.size
        rows = np.concatenate([p.jf[0], p.jq[0]])
        cols = np.concatenate([p.jf[1], p.jq[1]])
        vals = np.concatenate([p.jf[2], a0 * p.jq[2]]) if a0 else \
            np.concatenate([p.jf[2], np.zeros(len(p.jq[2]))])
        if self.sparse:
            return (base + sp.csc_matrix((vals, (rows, cols)), shape=(n, n))).tocsc()
        J = base.copy()
        if len(vals):
            J.ravel()[:] += np.bincount(rows * n + cols, vals, minlength=n * n)
        return J

    def solve(self, J, r: np.ndarray) -> np.ndarray | None:
        """``J⁻¹ r``, or ``None`` where ``J`` is singular."""
        try:
            if self.sparse:
                return spla.splu(J).solve(r)
            out = np.linalg.solve(J, r)
        except (np.linalg.LinAlgError, RuntimeError):
            return None
        return out if np.all(np.isfinite(out)) else None

    def newton(self, x0: np.ndarray, ctx: EvalContext, states: Sequence[Any], a0: float,
               hist: np.ndarray, rhs: np.ndarray, itl: int, reltol: float, vntol: float,
               abstol: float, held=None) -> tuple[np.ndarray, Point] | NewtonFailure:
        """Solve ``G x + f + a0·q_tot + hist = rhs`` from ``x0`` (ngspice's NIiter).

        ``held`` optionally replaces rows by ``v = value`` (``.ic`` nodes of the
        transient's operating point): ``(rows, values, scale)``.
        Returns the solution and the groups' contributions there, or why it failed.
        """
        base = self.G + a0 * self.C if a0 else self.G
        if self.sparse:
            base = sp.csc_matrix(base)
        n_nodes = len(self.system.nodes)
        tol_abs = np.full(self.size, abstol)
        tol_abs[:n_nodes] = vntol
        x = np.array(x0, dtype=float)
        worst = None
        for it in range(1, itl + 1):
            p = self.load(x, ctx, states)
            qtot = self.C @ x + p.q
            r = self.G @ x + p.f + (a0 * qtot + hist if a0 else 0.0) - rhs
            J = self.jacobian(base, p, a0)
            if held is not None:
                J, r = _hold(J, r, x, held, self.sparse)
            dx = self.solve(J, -r)
            if dx is None:
                return NewtonFailure(it, None, None, singular=True)
            x_new = x + dx
            limited = False
            for g, st in zip(self.groups, states):
                lim = g.limit(x_new, x, ctx, st)
                if lim is not None:
                    x_new, limited = lim, True
            ctx_it = ctx if not ctx.init_junctions else _float(ctx)
            err = np.abs(x_new - x) - (reltol * np.maximum(np.abs(x_new), np.abs(x)) + tol_abs)
            ok = it > 1 and not limited and not np.any(err > 0)
            device = None
            if ok:
                for g, st in zip(self.groups, states):
                    device = g.converged(x_new, x, ctx_it, st)
                    if device is not None:
                        ok = False
                        break
            worst = (int(np.argmax(err)), device)
            x, ctx = x_new, ctx_it
            if ok:
                return x, self.load(x, ctx, states)
        return NewtonFailure(itl, worst[0] if worst else None, worst[1] if worst else None)


def _float(ctx: EvalContext) -> EvalContext:
    from dataclasses import replace
    return replace(ctx, init_junctions=False)


def _hold(J, r, x, held, sparse):
    """Rows of ``.ic`` nodes read ``scale·(v − value) + (branch currents) = 0``: the node
    columns cleared, a branch current entering the row kept (ngspice's ZeroNoncurRow,
    ``scale`` 1e10 there, else 1)."""
    rows, values, scale, n_nodes = held
    J = J.tolil() if sparse else J.copy()
    r = r.copy()
    for k, row in enumerate(rows):
        keep = np.asarray(J[row, n_nodes:].toarray() if sparse else J[row, n_nodes:]).ravel()
        J[row, :n_nodes] = 0.0
        J[row, row] = scale[k]
        r[row] = scale[k] * (x[row] - values[k]) + keep @ x[n_nodes:]
    return (J.tocsc() if sparse else J), r


def equations(system: MnaSystem, kinds=None) -> Equations:
    """The equations of an assembled netlist: its linear part and its device groups."""
    index = Index(system.node_row, system.branch_row, system.size)
    groups = groups_for(system.netlist.elements, index, kinds)
    G, C = system.G, system.C
    sparse = system.is_sparse
    if sparse:
        G, C = sp.csc_matrix(G), sp.csc_matrix(C)
    else:
        G, C = np.asarray(G, dtype=float), np.asarray(C, dtype=float)
    return Equations(system, groups, G, C, sparse)
