"""The device group of behavioural sources (:class:`circuits.behavioural.Behavioural`).

Sources whose expressions are the same tree (controls numbered in order of
appearance, so ``B1 … I=tanh(v(a)/0.1)`` and ``B2 … I=tanh(v(b)/0.1)`` compute alike)
form one *part*: its value and its derivative trees are evaluated once per Newton
iteration on arrays over the part's instances (:func:`circuits.expr_array.evaluate_array`
with the B-source functions), so a thousand friction sources cost one call per tree.

A current source (``I=``, G) adds ``F`` to the KCL row of n+ and ``−F`` to n-; a
voltage source (``V=``, E) has its branch row ``v(n+) − v(n-) − F = 0`` (the incidence is
in the linear ``G``), so it adds ``−F`` there.  ``F`` carries the instance's
temperature factor and ``m``.  ngspice 39 applies no source-stepping factor to B
sources (``asrcload.c``), so neither is one applied here.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from circuits.behavioural import Behavioural, array_functions
from circuits.expr import BinOp, Call, Name, Node, Num, walk
from circuits.expr_array import evaluate_array

from .device import EMPTY_INDEX, EvalContext, Index, Loaded

__all__ = ["BehaviouralGroup", "build"]


@dataclass(frozen=True)
class _Part:
    """Instances that share one expression tree.

    ``cols[:, k]`` is the unknown read by control ``#k`` of each instance (``size``:
    the ground, read as 0); ``rows_p``/``rows_n`` the rows the value enters with sign
    + and − (``size`` where there is none); ``scale`` the factor of each instance.
    """

    tree: Node
    derivatives: tuple[Node, ...]
    cols: np.ndarray
    rows_p: np.ndarray
    rows_n: np.ndarray
    scale: np.ndarray


class BehaviouralGroup:
    """All behavioural sources of a circuit (the :class:`~analog.nonlinear.device.DeviceGroup`
    protocol)."""

    def __init__(self, elements: Sequence[Behavioural], index: Index):
        self.keys = tuple(e.key for e in elements)
        self.size = index.size
        self.elements = tuple(elements)
        self._index = index
        self._parts_at: dict[float, tuple[_Part, ...]] = {}
        self._times = _breakpoint_times(elements)

    # ---------------------------------------------------------------- structure
    def parts(self, temp: float) -> tuple[_Part, ...]:
        """The parts at circuit temperature ``temp`` [°C] (the factors depend on it)."""
        if temp not in self._parts_at:
            self._parts_at[temp] = self._build_parts(temp)
        return self._parts_at[temp]

    def _build_parts(self, temp: float) -> tuple[_Part, ...]:
        ix, n = self._index, self.size
        by_tree: dict[tuple[str, str], list[Behavioural]] = {}
        for e in self.elements:
            by_tree.setdefault((e.key_text, e.kind), []).append(e)

        def node(name: str) -> int:
            k = ix.node(name)
            return n if k is None else k

        parts = []
        for (_, kind), members in by_tree.items():
            cols = np.array([[node(c.args[0]) if c.quantity == "v" else ix.branch(c.args[0])
                              for c in e.terms] for e in members], dtype=np.intp)
            cols = cols.reshape(len(members), len(members[0].terms))
            if kind == "v":
                rows_p = np.array([ix.branch(e.name) for e in members], dtype=np.intp)
                rows_n = np.full(len(members), n, dtype=np.intp)
                sign = -1.0
            else:
                rows_p = np.array([node(e.nodes[0]) for e in members], dtype=np.intp)
                rows_n = np.array([node(e.nodes[1]) for e in members], dtype=np.intp)
                sign = 1.0
            scale = sign * np.array([e.factor(temp) for e in members])
            parts.append(_Part(members[0].tree, members[0].derivatives, cols, rows_p,
                               rows_n, scale))
        return tuple(parts)

    # ---------------------------------------------------------------- protocol
    def initial_state(self) -> Any:
        return None

    def load(self, x: np.ndarray, ctx: EvalContext, state: Any) -> Loaded:
        """``f`` and ``∂f/∂x`` of every source at ``x`` (no charges)."""
        n = self.size
        xg = np.append(np.asarray(x, dtype=float), 0.0)
        funcs = array_functions()
        f_rows, f_vals, j_rows, j_cols, j_vals = [], [], [], [], []
        for part in self.parts(ctx.temp):
            count = len(part.scale)
            env = {"time": ctx.time, "temper": ctx.temp}
            env.update({f"#{k}": xg[part.cols[:, k]] for k in range(part.cols.shape[1])})

            def value(tree: Node) -> np.ndarray:
                return np.broadcast_to(evaluate_array(tree, env, funcs), (count,))

            f = value(part.tree) * part.scale
            for rows, sign in ((part.rows_p, 1.0), (part.rows_n, -1.0)):
                f_rows.append(rows)
                f_vals.append(sign * f)
                for k, d in enumerate(part.derivatives):
                    if isinstance(d, Num) and d.value == 0.0:
                        continue
                    j_rows.append(rows)
                    j_cols.append(part.cols[:, k])
                    j_vals.append(sign * value(d) * part.scale)
        if not f_rows:
            return Loaded()
        fr, fv = np.concatenate(f_rows), np.concatenate(f_vals)
        keep = fr < n
        if j_rows:
            jr, jc, jv = np.concatenate(j_rows), np.concatenate(j_cols), np.concatenate(j_vals)
            jk = (jr < n) & (jc < n)
            jr, jc, jv = jr[jk], jc[jk], jv[jk]
        else:
            jr = jc = EMPTY_INDEX
            jv = np.zeros(0)
        return Loaded(f_rows=fr[keep], f_vals=fv[keep], j_rows=jr, j_cols=jc, j_vals=jv)

    def limit(self, x_new, x_old, ctx, state):
        return None  # ngspice limits no B-source control

    def converged(self, x, x_old, ctx, state):
        return None

    def accept(self, x, ctx, state):
        return state

    def breakpoints(self, tstop: float) -> Sequence[float]:
        """The corners in time: the points of ``pwl(time ± c, …)`` and the steps of
        ``u``/``uramp``/``u2`` and comparisons of ``time ± c`` [s]."""
        return sorted(t for t in self._times if 0.0 < t <= tstop)


def _time_shift(node: Node) -> float | None:
    """c for ``time − c`` / ``time + (−c)`` / ``time`` (else None)."""
    if isinstance(node, Name) and node.name == "time":
        return 0.0
    if (isinstance(node, BinOp) and node.op in "+-" and isinstance(node.left, Name)
            and node.left.name == "time" and isinstance(node.right, Num)):
        return node.right.value if node.op == "-" else -node.right.value
    return None


def _breakpoint_times(elements: Sequence[Behavioural]) -> set[float]:
    out: set[float] = set()
    for e in elements:
        for n in walk(e.tree):
            if isinstance(n, Call) and n.func == "pwl":
                c = _time_shift(n.args[0])
                if c is not None:
                    out.update(p.value + c for p in n.args[1::2])
            elif isinstance(n, Call) and n.func in ("u", "uramp", "u2") + tuple(
                    f"{c}0" for c in ("eq", "ne", "gt", "lt", "ge", "le")):
                c = _time_shift(n.args[0])
                if c is not None:
                    out.update((c, c + 1.0) if n.func == "u2" else (c,))
            elif isinstance(n, BinOp) and n.op in ("<", "<=", ">", ">=", "==", "!="):
                for a, b in ((n.left, n.right), (n.right, n.left)):
                    c = _time_shift(a)
                    if c is not None and isinstance(b, Num):
                        out.add(b.value + c)
    return out


def build(elements: Sequence[Behavioural], index: Index) -> BehaviouralGroup:
    """The group of ``elements`` (the :data:`~analog.nonlinear.device.KINDS` builder)."""
    return BehaviouralGroup(elements, index)
