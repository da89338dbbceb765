"""One factorisation for a whole ``.dc`` sweep of a resistor, ``TEMP`` or a ``.param``.

Such a sweep changes only a few elements' stamps: the swept resistor, the elements with
``tc1``/``tc2`` (at DC only the resistors' stamps depend on the temperature: an inductor is
a short, a capacitor open), the elements a ``.param`` reaches.  Their stamps live on a
small set ``J`` of rows and columns, so every point's matrix is a low-rank update of the
nominal one,

    G(p) = G₀ + P_J M(p) P_Jᵀ,    M(p) = stamps(p) − stamps(nominal)   (s × s, s = |J|),

and the Woodbury identity solves it with the one factorisation of ``G₀``: with
``Z = G₀⁻¹ b`` and ``Y = G₀⁻¹ P_J`` (computed once),

    x(p) = Z − Y S⁻¹ M Z_J,    S = I + M Y_J.

For one resistor between grounded-or-not nodes this is Sherman–Morrison:
``S`` carries ``1 + Δg·uᵀG₀⁻¹u``.  Forming ``S`` costs a rounding error of about
``eps·(1 + ‖M Y_J‖)`` (its terms); when ``σ_min(S)`` is small against that — the new
circuit is nearly singular at the changed port, e.g. a resistor that is the only path
swept to 1e7 times its nominal value — the update loses ``1/ρ`` of its digits,
``ρ = σ_min(S)/(1 + ‖M Y_J‖₂)``, and that point gets a fresh factorisation of ``G(p)``
instead (re-stamped into the fixed pattern, never re-parsed or re-assembled).
"""
from __future__ import annotations

from dataclasses import replace
from typing import Sequence

import numpy as np

from circuits.elements import Element

from .defaults import DC_UPDATE_MAX_RANK, DC_UPDATE_MIN_RHO, RCOND_SINGULAR
from .mna import MnaStamper, MnaSystem
from .op import _equilibration, solve_dc


def _factor_solve(system: MnaSystem, rhs: np.ndarray) -> np.ndarray | None:
    """``G⁻¹ rhs`` (n, k) from one factorisation, or None when ``G`` is singular (the
    caller then takes :func:`~analog.op.solve_dc`'s relaxed path point by point)."""
    if system.is_sparse:
        import scipy.sparse.linalg as spla

        try:
            return spla.splu(system.G.tocsc()).solve(rhs)
        except RuntimeError:
            return None
    # the same test of singularity as solve_dc, on the equilibrated matrix
    r, k = _equilibration(system.G)
    Gs = r[:, None] * system.G * k[None, :]
    s = np.linalg.svd(Gs, compute_uv=False)
    if s.size and not s[-1] > RCOND_SINGULAR * s[0]:
        return None
    return k[:, None] * np.linalg.solve(Gs, r[:, None] * rhs)


class DcUpdate:
    """Solutions of ``G(p) x = rhs`` for the sweep points of a few changed elements.

    Parameters
    ----------
    system : MnaSystem
        The nominal circuit (``G₀``), at its own temperature.
    nominal : sequence of Element
        The netlist's own copies of every element that changes at some point.
    rhs : ndarray (n, k)
        The right-hand sides (the sources do not change between points).

    Attributes
    ----------
    fresh : list of int
        The calls (in order, from 0) ill-conditioned for the update, which got a fresh
        factorisation (every call does, unlisted, when ``G₀`` is singular or more than
        :data:`~analog.defaults.DC_UPDATE_MAX_RANK` rows change).
    """

    def __init__(self, system: MnaSystem, nominal: Sequence[Element], rhs: np.ndarray):
        self.system = system
        self.rhs = rhs
        self.nominal = tuple(nominal)
        self._rest = None
        self.fresh: list[int] = []
        self._calls = 0
        t = system
        self._stamper = MnaStamper(t.nodes, t.branches, t.inputs, False, t.temp, t.tnom)
        base = self._stamps(nominal, system.temp)
        self.J = sorted({i for r, c, _ in base for i in (r, c)})
        self._where = {j: a for a, j in enumerate(self.J)}
        self.M0 = self._matrix(base)
        s = len(self.J)
        E = np.zeros((system.size, s))
        E[self.J, np.arange(s)] = 1.0
        # beyond DC_UPDATE_MAX_RANK changed rows, or on a singular G₀ (an inductor loop,
        # a capacitor island: solve_dc's relaxed state), every point is a fresh solve
        both = _factor_solve(system, np.column_stack([rhs, E])) if s <= DC_UPDATE_MAX_RANK \
            else None
        self.Z = self.Y = None
        if both is not None:
            k = rhs.shape[1]
            self.Z, self.Y = both[:, :k], both[:, k:]

    def _stamps(self, elements: Sequence[Element], temp: float) -> list:
        st = self._stamper
        st.g, st.c, st.b, st.noise, st.temp = [], [], [], [], temp
        for e in elements:
            e.stamp(st)
        return st.g

    def _matrix(self, triplets) -> np.ndarray | None:
        """The s × s matrix of ``triplets`` on ``J``; None if one falls outside ``J``."""
        M = np.zeros((len(self.J), len(self.J)))
        for r, c, v in triplets:
            if r not in self._where or c not in self._where:
                return None
            M[self._where[r], self._where[c]] += v
        return M

    def solve(self, changed: Sequence[Element], temp: float) -> np.ndarray:
        """``x`` (n, k) with the elements ``changed`` (the same keys as ``nominal``) at
        circuit temperature ``temp`` [°C]."""
        call, self._calls = self._calls, self._calls + 1
        triplets = self._stamps(changed, temp)
        M = self._matrix(triplets)
        if M is not None and self.Z is not None:
            M = M - self.M0
            if not M.any():
                return self.Z.copy()
            MY = M @ self.Y[self.J]
            S = np.eye(len(self.J)) + MY
            sv = np.linalg.svd(S, compute_uv=False)
            # the Frobenius norm bounds ‖M Y_J‖₂ from above: never accepts more
            if sv[-1] >= DC_UPDATE_MIN_RHO * (1.0 + np.linalg.norm(MY)):
                return self.Z - self.Y @ np.linalg.solve(S, M @ self.Z[self.J])
            self.fresh.append(call)
        return self._fresh(triplets)

    def _fresh(self, triplets) -> np.ndarray:
        """A fresh factorisation of ``G(p)``: the unchanged elements' stamps (made once)
        plus the changed ones' — never ``G₀ − old + new``, whose cancellation an
        ill-conditioned point would inherit."""

        t = self.system
        if self._rest is None:
            keep = {e.key for e in self.nominal}
            self._rest = self._coo(self._stamps([e for e in t.netlist.elements
                                                 if e.key not in keep], t.temp))
        G = self._rest + self._coo(triplets)
        sysp = replace(t, G=G.tocsr() if t.is_sparse else G.toarray())
        x = _factor_solve(sysp, self.rhs)
        if x is not None:
            return x
        return np.column_stack([solve_dc(sysp, self.rhs[:, j].copy(), "dc")
                                for j in range(self.rhs.shape[1])])

    def _coo(self, triplets):
        import scipy.sparse as sp

        n = self.system.size
        if not triplets:
            return sp.coo_matrix((n, n))
        r, c, v = zip(*triplets)
        return sp.coo_matrix((v, (r, c)), shape=(n, n))


#: Element letters whose value enters only ``C`` (a capacitance, an inductance, a
#: coupling): at DC their incidence stamps in ``G`` do not change with it.
DYNAMIC_ONLY = ("c", "l", "k")


def point_changes(system: MnaSystem, sweeps: Sequence, keys: Sequence[tuple],
                  text: str | None):
    """What changes at each point of the non-source ``sweeps`` (resistor, ``TEMP``,
    ``.param``).

    Returns
    -------
    (nominal, points) or None
        ``nominal``: the netlist's own copies of every element that changes somewhere;
        ``points``: for each of ``keys`` (one value per sweep), the changed copies (same
        keys, same order) and the circuit temperature [°C].  None when a ``.param``
        reaches more than element values (a source's value, a card):
        :func:`circuits.parametric.Parametric` refuses it and the sweep re-parses.
    """
    netlist = system.netlist
    per_param = {}
    for k, s in enumerate(sweeps):
        if s.kind == "param":
            from circuits import NetlistError
            from circuits.parametric import Parametric

            values = np.array(sorted({key[k] for key in keys}))
            try:
                par = Parametric(netlist, [s.name], text=text)
                arrays = {e.key: e for e in par.elements({s.name: values})
                          if e.key in par.varying and e.letter not in DYNAMIC_ONLY}
            except NetlistError:
                return None
            if any(not np.all(np.isfinite(np.asarray(e.value, dtype=float)))
                   for e in arrays.values()):
                return None  # a point the parser refuses: the re-parse says where
            per_param[k] = ({v: i for i, v in enumerate(values.tolist())}, arrays)
    changing = set()
    for k, s in enumerate(sweeps):
        if s.kind == "r":
            changing.add(s.name)
        elif s.kind == "temp":
            changing |= {e.key for e in netlist.elements if e.letter not in DYNAMIC_ONLY
                         and (getattr(e, "tc1", 0.0) or getattr(e, "tc2", 0.0))}
        elif s.kind == "param":
            changing |= set(per_param[k][1])
    nominal = [e for e in netlist.elements if e.name.lower() in changing] \
        if len(changing) > 1 else [netlist.element(n) for n in changing]
    points = []
    for key in keys:
        now = {e.key: e for e in nominal}
        temp = system.temp
        for k, (s, v) in enumerate(zip(sweeps, key)):
            if s.kind == "param":
                index, arrays = per_param[k]
                i = index[v]
                for name, e in arrays.items():
                    now[name] = replace(now[name], value=float(np.asarray(e.value)[i]))
            elif s.kind == "temp":
                temp = v
        for s, v in zip(sweeps, key):
            if s.kind == "r":  # after a .param, as the re-parse would be overridden
                now[s.name] = replace(netlist.element(s.name), value=v, expr=None)
        points.append(([now[e.key] for e in nominal], temp))
    return nominal, points
