"""The device group of behavioural sources (:class:`circuits.behavioural.Behavioural`).

Sources whose expressions are the same tree (controls numbered in order of
appearance, so ``B1 … I=tanh(v(a)/0.1)`` and ``B2 … I=tanh(v(b)/0.1)`` compute alike)
form one *part*.  A part of a few instances is evaluated by its trees compiled once into
one Python function of floats (:func:`circuits.expr_compile.compile_trees`: the value and
the derivatives that are not 0, shared subtrees once), one call per instance; a larger
part by the tree evaluator on arrays over its instances
(:func:`circuits.expr_array.evaluate_array` with the B-source functions), so a thousand
friction sources cost one call per tree.  Where the compiled function meets a value that
is not finite it declines and the tree evaluator decides (its rules make the result NaN).
The rows, columns and factors of every value are laid out once (:class:`_Layout`); a load
fills one flat vector of values and scatters it by those indices.

A current source (``I=``, G) adds ``F`` to the KCL row of n+ and ``−F`` to n-; a
voltage source (``V=``, E) has its branch row ``v(n+) − v(n-) − F = 0`` (the incidence is
in the linear ``G``), so it adds ``−F`` there.  ``F`` carries the instance's
temperature factor and ``m``.  ngspice 39 applies no source-stepping factor to B
sources (``asrcload.c``), so neither is one applied here.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from circuits.behavioural import Behavioural, array_functions
from circuits.expr import BinOp, Call, Name, Node, Num, walk
from circuits.expr_array import evaluate_array
from circuits.expr_compile import compile_trees

from .device import EvalContext, Index, Loaded

__all__ = ["BehaviouralGroup", "build"]


#: parts of at most this many instances are evaluated by their compiled function, one
#: call per instance; larger ones by the tree evaluator on arrays (numpy's per-call cost
#: is then shared by the instances)
SCALAR_INSTANCES = 16


@dataclass(frozen=True)
class _Part:
    """Instances that share one expression tree.

    ``cols[:, k]`` is the unknown read by control ``#k`` of each instance (``size``:
    the ground, read as 0); ``rows_p``/``rows_n`` the rows the value enters with sign
    + and − (``size`` where there is none); ``scale`` the factor of each instance;
    ``trees`` the value tree and the derivative trees that are not 0 (``controls``: the
    control each derivative is taken by); ``compiled`` their compiled function (``None``:
    the tree evaluator on arrays).
    """

    tree: Node
    derivatives: tuple[Node, ...]
    cols: np.ndarray
    rows_p: np.ndarray
    rows_n: np.ndarray
    scale: np.ndarray
    trees: tuple[Node, ...] = ()
    controls: tuple[int, ...] = ()
    compiled: Any = None


@dataclass(frozen=True, eq=False)
class _Layout:
    """Where each part's values go: the flat vector of all values (per part, instance by
    instance for a compiled part, tree by tree for an array part) → ``f`` and ``∂f/∂x``
    entries, ground rows and columns dropped, sign and factor in ``*_mul``."""

    parts: tuple[_Part, ...]
    f_rows: np.ndarray
    f_src: np.ndarray
    f_mul: np.ndarray
    j_rows: np.ndarray
    j_cols: np.ndarray
    j_src: np.ndarray
    j_mul: np.ndarray
    src: np.ndarray = field(default_factory=lambda: np.zeros(0, np.intp))
    mul: np.ndarray = field(default_factory=lambda: np.zeros(0))
    scalars: Any = None


class BehaviouralGroup:
    """All behavioural sources of a circuit (the :class:`~analog.nonlinear.device.DeviceGroup`
    protocol)."""

    #: no charges: the solvers skip this group where only charges are asked for
    has_charges = False
    #: no limiting (``limit`` is always None): Newton skips the call
    limits = False

    def __init__(self, elements: Sequence[Behavioural], index: Index):
        self.keys = tuple(e.key for e in elements)
        self.size = index.size
        self.elements = tuple(elements)
        self._index = index
        self._layout_at: dict[float, _Layout] = {}
        self._times = _breakpoint_times(elements)

    # ---------------------------------------------------------------- structure
    def parts(self, temp: float) -> tuple[_Part, ...]:
        """The parts at circuit temperature ``temp`` [°C] (the factors depend on it)."""
        return self.layout(temp).parts

    def layout(self, temp: float) -> _Layout:
        """The parts and their scatter at circuit temperature ``temp`` [°C] (cached)."""
        if temp not in self._layout_at:
            self._layout_at[temp] = _layout(self._build_parts(temp), self.size)
        return self._layout_at[temp]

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
            first = members[0]
            controls = tuple(k for k, d in enumerate(first.derivatives)
                             if not (isinstance(d, Num) and d.value == 0.0))
            trees = (first.tree, *(first.derivatives[k] for k in controls))
            compiled = compile_trees(trees, cols.shape[1]) \
                if len(members) <= SCALAR_INSTANCES else None
            parts.append(_Part(first.tree, first.derivatives, cols, rows_p, rows_n, scale,
                               trees, controls, compiled))
        return tuple(parts)

    # ---------------------------------------------------------------- protocol
    def initial_state(self) -> Any:
        return None

    def values(self, x: np.ndarray, ctx: EvalContext) -> np.ndarray:
        """Every part's trees at ``x``, flat in the layout's order."""
        lay = self.layout(ctx.temp)
        xl = x.tolist()
        xl.append(0.0)
        out = lay.scalars(xl, float(ctx.time), float(ctx.temp))
        arrays: list[tuple[int, np.ndarray]] = []
        at = 0
        for part in lay.parts:
            count, width = len(part.scale), len(part.trees)
            if part.compiled is None:
                xg = np.asarray(xl)
                env = {"time": ctx.time, "temper": ctx.temp}
                env.update({f"#{k}": xg[part.cols[:, k]] for k in range(part.cols.shape[1])})
                arrays.append((at, np.concatenate(
                    [np.broadcast_to(evaluate_array(t, env, array_functions()), (count,))
                     for t in part.trees])))
            at += count * width
        vals = np.array(out)
        for at, v in arrays:
            vals[at:at + len(v)] = v
        return vals

    def load(self, x: np.ndarray, ctx: EvalContext, state: Any) -> Loaded:
        """``f`` and ``∂f/∂x`` of every source at ``x`` (no charges)."""
        lay = self.layout(ctx.temp)
        if not len(lay.src):
            return Loaded()
        both = self.values(x, ctx)[lay.src] * lay.mul
        nf = len(lay.f_src)
        return Loaded(f_rows=lay.f_rows, f_vals=both[:nf], j_rows=lay.j_rows,
                      j_cols=lay.j_cols, j_vals=both[nf:])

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


def _evaluated(part: _Part, args: list[float], time: float, temp: float) -> list[float]:
    """One instance's trees by the tree evaluator (where the compiled function declined:
    a value that is not finite, whose rules are the evaluator's)."""
    env = {f"#{k}": v for k, v in enumerate(args)}
    env.update(time=time, temper=temp)
    return [float(evaluate_array(t, env, array_functions())) for t in part.trees]


def _layout(parts: tuple[_Part, ...], n: int) -> _Layout:
    f_rows, f_src, f_mul, j_rows, j_cols, j_src, j_mul = ([] for _ in range(7))
    at = 0
    for part in parts:
        count, width = len(part.scale), len(part.trees)
        inst = np.arange(count)
        # the flat position of tree t of instance i
        pos = (at + inst[:, None] * width + np.arange(width)) if part.compiled is not None \
            else (at + np.arange(width) * count + inst[:, None])
        for rows, sign in ((part.rows_p, 1.0), (part.rows_n, -1.0)):
            f_rows.append(rows), f_src.append(pos[:, 0]), f_mul.append(sign * part.scale)
            for t, k in enumerate(part.controls, start=1):
                j_rows.append(rows), j_cols.append(part.cols[:, k])
                j_src.append(pos[:, t]), j_mul.append(sign * part.scale)
        at += count * width

    def cat(items, dtype):
        return np.concatenate(items).astype(dtype) if items else np.zeros(0, dtype)

    fr, fs, fm = cat(f_rows, np.intp), cat(f_src, np.intp), cat(f_mul, float)
    jr, jc, js, jm = (cat(j_rows, np.intp), cat(j_cols, np.intp), cat(j_src, np.intp),
                      cat(j_mul, float))
    keep, jkeep = fr < n, (jr < n) & (jc < n)
    return _Layout(parts, fr[keep], fs[keep], fm[keep], jr[jkeep], jc[jkeep], js[jkeep],
                   jm[jkeep], np.concatenate([fs[keep], js[jkeep]]),
                   np.concatenate([fm[keep], jm[jkeep]]), _scalars(parts))


def _scalars(parts: tuple[_Part, ...]):
    """One function ``(xl, time, temper) → list`` calling every compiled part's function
    once per instance, its controls' positions written in (an array part leaves zeros
    where :meth:`BehaviouralGroup.values` puts its values)."""
    lines = ["def scalars(xl, time, temper):", "    out = []"]
    space: dict[str, Any] = {"evaluated": _evaluated}
    for p, part in enumerate(parts):
        width = len(part.trees)
        if part.compiled is None:
            lines.append(f"    out.extend([0.0] * {len(part.scale) * width})")
            continue
        space[f"f{p}"], space[f"part{p}"] = part.compiled.function, part
        for cols in part.cols.tolist():
            args = "".join(f"xl[{c}], " for c in cols)
            lines += [f"    r = f{p}({args}time, temper)",
                      f"    out.extend(r if r is not None else "
                      f"evaluated(part{p}, [{args}], time, temper))"]
    lines.append("    return out")
    exec(compile("\n".join(lines) + "\n", "<b-sources>", "exec"), space)  # noqa: S102
    return space["scalars"]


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
