"""A private device group for the solver tests (no device of ``circuits`` needed).

``Junction`` is an ideal exponential junction ``i = Is·(exp(v/(N·Vt)) − 1)`` (no gmin, so
closed forms hold), with ngspice's ``pnjlim`` limiting on the anode and its device
current test; ``Cubic`` a conductance ``i = k·v³``.  Each is a frozen element that
stamps nothing (all of it is nonlinear), built into a group by :func:`build`.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from analog.nonlinear.device import Loaded
from circuits import parse_string
from circuits.elements import Element

VT = 0.025851991024560  # kT/q at 27 °C [V] (ngspice's CONSTKoverQ · 300.15 K)
#: the kinds table of these elements
KINDS = {"Junction": "nonlinear_private:build", "Cubic": "nonlinear_private:build"}


@dataclass(frozen=True)
class Junction(Element):
    is_: float = 1e-14
    n: float = 1.0
    limiting: bool = True

    def stamp(self, s) -> None:
        return None


@dataclass(frozen=True)
class Cubic(Element):
    k: float = 1.0
    letter: ClassVar[str] = "q"

    def stamp(self, s) -> None:
        return None


def with_elements(text: str, *extra: Element):
    """The netlist of ``text`` with the private elements appended."""
    net = parse_string(text)
    return dataclasses.replace(net, elements=net.elements + tuple(extra))


class Group:
    def __init__(self, elements, index):
        self.keys = tuple(e.key for e in elements)
        n = index.size
        # ground as index n: a dummy slot, so that every gather is one fancy index
        self.a = np.array([n if index.node(e.nodes[0]) is None else index.node(e.nodes[0])
                           for e in elements])
        self.b = np.array([n if index.node(e.nodes[1]) is None else index.node(e.nodes[1])
                           for e in elements])
        self.n = n
        self.cubic = isinstance(elements[0], Cubic)
        self.k = np.array([getattr(e, "k", 0.0) for e in elements])
        self.is_ = np.array([getattr(e, "is_", 1.0) for e in elements])
        self.nvt = np.array([getattr(e, "n", 1.0) * VT for e in elements])
        self.vcrit = self.nvt * np.log(self.nvt / (np.sqrt(2.0) * self.is_))
        self.limiting = all(getattr(e, "limiting", False) for e in elements)

    def _v(self, x):
        xx = np.append(x, 0.0)
        return xx[self.a] - xx[self.b]

    def _iv(self, v):
        if self.cubic:
            return self.k * v ** 3, 3.0 * self.k * v ** 2
        e = np.exp(v / self.nvt)
        return self.is_ * (e - 1.0), self.is_ * e / self.nvt

    def initial_state(self):
        return None

    def load(self, x, ctx, state):
        v = self._v(x)
        if ctx.init_junctions and not self.cubic:
            v = self.vcrit
        i, g = self._iv(v)
        if ctx.init_junctions and not self.cubic:
            i = i - g * (self._v(x) - v)  # the companion about vcrit, evaluated at x
        a, b, n = self.a, self.b, self.n
        rows = np.concatenate([a, b])
        vals = np.concatenate([i, -i])
        jr = np.concatenate([a, a, b, b])
        jc = np.concatenate([a, b, a, b])
        jv = np.concatenate([g, -g, -g, g])
        keep, jkeep = rows < n, (jr < n) & (jc < n)
        return Loaded(f_rows=rows[keep], f_vals=vals[keep], j_rows=jr[jkeep],
                      j_cols=jc[jkeep], j_vals=jv[jkeep])

    def limit(self, x_new, x_old, ctx, state):
        if self.cubic or not self.limiting:
            return None
        vnew, vold = self._v(x_new), self._v(x_old)
        big = (vnew > self.vcrit) & (np.abs(vnew - vold) > 2 * self.nvt)
        if not big.any():
            return None
        arg = 1.0 + (vnew - vold) / self.nvt
        lim = np.where(vold > 0,
                       np.where(arg > 0, vold + self.nvt * np.log(np.maximum(arg, 1e-300)),
                                self.vcrit),
                       self.nvt * np.log(np.maximum(vnew, 1e-300) / self.nvt))
        delta = np.where(big, lim - vnew, 0.0)
        out = np.append(x_new.copy(), 0.0)
        np.add.at(out, self.a, delta)
        return out[:-1]

    def converged(self, x, x_old, ctx, state):
        if self.cubic:
            return None
        v, vo = self._v(x), self._v(x_old)
        i, g = self._iv(vo)
        ihat = i + g * (v - vo)
        inew, _ = self._iv(v)
        bad = np.abs(ihat - inew) > 1e-6 * np.maximum(np.abs(ihat), np.abs(inew)) + 1e-15
        return self.keys[int(np.argmax(bad))] if bad.any() else None

    def accept(self, x, ctx, state):
        return state

    def breakpoints(self, tstop):
        return ()


def build(elements, index):
    return Group(elements, index)
