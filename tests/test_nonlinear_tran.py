"""The nonlinear transient (analog.nonlinear.tran): ngspice's step control, point by point,
and nonlinear charges against an independent ODE solution.

Until the device parts land, the junction here is a private device group written for the
test (ngspice's diode equations with IS and N, ``dioload.c``; pnjlim; a diffusion charge
TT·I), reached through ``groups_for``'s ``kinds``.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pytest

from analog.ngspice import run
from analog.nonlinear.device import Loaded
from analog.nonlinear.tran import tran
from circuits import parse_string
from circuits.elements import Element

VT = 1.3806226e-23 * 300.15 / 1.6021918e-19  # ngspice's kT/q at 27 °C [V] (const.h)


@dataclass(frozen=True)
class Junction(Element):
    """A test-only diode: anode, cathode, IS [A], N, TT [s]."""

    isat: float = 1e-14
    n: float = 1.0
    tt: float = 0.0

    def stamp(self, s) -> None:  # nothing linear
        pass


class _JunctionGroup:
    def __init__(self, elements, index):
        self.keys = tuple(e.name for e in elements)
        node = [(index.node(e.nodes[0]), index.node(e.nodes[1])) for e in elements]
        self.a = np.array([-1 if a is None else a for a, _ in node])
        self.k = np.array([-1 if k is None else k for _, k in node])
        self.isat = np.array([e.isat for e in elements])
        self.vte = np.array([e.n for e in elements]) * VT
        self.tt = np.array([e.tt for e in elements])
        self.vcrit = self.vte * np.log(self.vte / (np.sqrt(2) * self.isat))

    def _vd(self, x):
        xg = np.append(x, 0.0)
        return xg[self.a] - xg[self.k]

    def _iv(self, vd, gmin):
        fwd = vd >= -3 * self.vte
        e = np.exp(np.where(fwd, vd, 0.0) / self.vte)
        arg = (3 * self.vte / (np.where(fwd, -1.0, vd) * np.e)) ** 3
        cd = np.where(fwd, self.isat * (e - 1), -self.isat * (1 + arg))
        gd = np.where(fwd, self.isat * e / self.vte, self.isat * 3 * arg / np.where(fwd, -1.0, vd))
        return cd + gmin * vd, gd + gmin

    def initial_state(self):
        return None

    def load(self, x, ctx, state):
        vd = self._vd(x) if not ctx.init_junctions else self.vcrit
        cd, gd = self._iv(vd, ctx.gmin)
        qd, cq = self.tt * (cd - ctx.gmin * vd), self.tt * (gd - ctx.gmin)
        rows, sign = np.concatenate([self.a, self.k]), np.r_[np.ones(len(vd)), -np.ones(len(vd))]
        keep = rows >= 0
        # the Jacobian: ∂I/∂v_a = gd, ∂I/∂v_k = −gd in the anode row, negated in the cathode row
        jr = np.concatenate([rows, rows])
        jc = np.concatenate([self.a, self.a, self.k, self.k])
        jv = np.concatenate([sign, -sign])
        jkeep = (jr >= 0) & (jc >= 0)
        g2, c2 = np.tile(gd, 4), np.tile(cq, 4)
        return Loaded(rows[keep], (sign * np.tile(cd, 2))[keep], jr[jkeep], jc[jkeep],
                      (jv * g2)[jkeep], rows[keep], (sign * np.tile(qd, 2))[keep],
                      jr[jkeep], jc[jkeep], (jv * c2)[jkeep])

    def limit(self, x_new, x_old, ctx, state):
        vnew, vold = self._vd(x_new), self._vd(x_old)
        big = (vnew > self.vcrit) & (np.abs(vnew - vold) > 2 * self.vte)
        arg = (vnew - vold) / self.vte
        up = np.where(vold > 0, np.where(arg > 0, vold + self.vte * (2 + np.log(np.abs(arg - 2) + (arg <= 0))),
                                         vold - self.vte * (2 + np.log(np.abs(2 - arg)))),
                      self.vte * np.log(np.maximum(vnew, 1e-300) / self.vte))
        floor = np.where(vold > 0, -vold - 1, 2 * vold - 1)
        low = ~big & (vnew < 0) & (vnew < floor)
        if not (big.any() or low.any()):
            return None
        vlim = np.where(big, up, np.where(low, floor, vnew))
        out = x_new.copy()
        # the anode takes the change (the test circuits' cathodes are ground or fixed)
        for j in np.flatnonzero(big | low):
            if self.a[j] >= 0:
                out[self.a[j]] += vlim[j] - vnew[j]
        return out

    def converged(self, x, x_old, ctx, state):
        vd, vo = self._vd(x), self._vd(x_old)
        cd, _ = self._iv(vd, ctx.gmin)
        co, go = self._iv(vo, ctx.gmin)
        hat = co + go * (vd - vo)
        bad = np.abs(hat - cd) > 1e-3 * np.maximum(np.abs(hat), np.abs(cd)) + 1e-12
        return self.keys[int(np.argmax(bad))] if bad.any() else None

    def accept(self, x, ctx, state):
        return state

    def breakpoints(self, tstop):
        return ()


def build(elements, index):
    return _JunctionGroup(elements, index)


KINDS = {"Junction": f"{__name__}:build"}


def _with_junction(text: str, name: str, a: str, k: str, **params):
    net = parse_string(text)
    return dataclasses.replace(net, elements=net.elements + (Junction(name, (a, k), **params),))


DECK_RC = """rc pulse and inductor
V1 in 0 pulse(0 1 1m 0.2m 0.3m 2m 5m)
R1 in out 1k
C1 out 0 1u
R2 out mid 2k
C2 mid 0 0.5u
L1 mid 0 10
.options reltol=1e-6 abstol=1e-15 vntol=1e-9 {method}
.tran 0.1m 10m
.end
"""

DECK_UIC = """uic, .ic, tstart and tmax
V1 in 0 sin(0.5 1 1k 0.2m)
R1 in out 1k
C1 out 0 1u ic=0.3
R2 out mid 2k
C2 mid 0 0.5u
L1 mid 0 10 ic=1m
.ic v(mid)=0.2
.options reltol=1e-6 abstol=1e-15 vntol=1e-9
.tran 0.05m 5m 1m 0.02m uic
.end
"""


RELTOL, VNTOL, ABSTOL = 1e-6, 1e-9, 1e-15  # the decks' .options


def _steps_agree(deck: str, net, probes, kinds=None):
    """ngspice's own time points, to its reltol, and values within what its Newton test
    accepts at a point (reltol·|v| + vntol, or abstol for a current): the same algorithm
    (steps, orders, rejections), the rounding of its solves apart."""
    ng = run(deck).plot("tran")
    ours = tran(net, at_steps=True, probes=probes, kinds=kinds)
    tn = np.real(ng["time"])
    assert len(ours.time) == len(tn)
    np.testing.assert_allclose(ours.time, tn, rtol=RELTOL, atol=0)
    for p in probes:
        ref = np.real(ng[p])
        floor = VNTOL if p.startswith("v") else ABSTOL
        np.testing.assert_allclose(ours[p], ref, rtol=0,
                                   atol=RELTOL * np.max(np.abs(ref)) + floor, err_msg=p)
    return ours


@pytest.mark.ngspice
@pytest.mark.parametrize("method", ["", "method=gear"])
def test_time_points_and_values_are_ngspices_step_by_step(ngspice, method):
    # the same algorithm: ngspice's accepted points reproduced to rounding (the Newton
    # updates' order of operations differs), so the values agree far below reltol·|v|
    deck = DECK_RC.format(method=method)
    probes = ["v(out)", "v(mid)", "i(l1)"]
    _steps_agree(deck, parse_string(deck), probes)


@pytest.mark.ngspice
def test_uic_ic_tstart_and_tmax_follow_ngspice(ngspice):
    # with uic ngspice writes no t = 0 point; .ic sets the node, ic= the elements
    _steps_agree(DECK_UIC, parse_string(DECK_UIC), ["v(out)", "v(mid)", "i(l1)"])

