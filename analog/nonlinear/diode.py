"""The junction diodes of a circuit as one vectorised device group.

ngspice 39's level-1 diode (``src/spicelib/devices/dio``: dioload.c, diotemp.c,
dioconv.c; checked live), for the parameters :mod:`circuits.models` reads.  With
``vt = k·T/q``, ``vte = N·vt`` and the junction voltage ``vd`` (internal anode
node to cathode; the series resistance ``RS`` is a linear conductance the element
stamps itself), the current [A] is::

    vd ≥ −3·vte            IS·(exp(vd/vte) − 1)                  forward
    −BV ≤ vd < −3·vte      −IS·(1 + (3·vte/(e·vd))³)              reverse
    vd < −BV  (BV given)   −IS·exp(−(BV + vd)/(NBV·vt))           breakdown

plus ``gmin·vd`` in parallel.  ``BV`` here is the knee ngspice solves so that the
breakdown current at the model's ``BV`` is ``IBV``.  The charge [C] is the depletion
charge of ``CJO`` (linearised above ``FC·VJ``) plus the diffusion charge ``TT·I``
(the current without gmin).  ``IS``, ``CJO`` and ``VJ`` follow the device
temperature as in diotemp.c (``EG``, ``XTI``, ``N``; the silicon band-gap law of VJ).
Everything is an array over the diodes: one call per Newton iteration.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Sequence

import numpy as np

from .device import EvalContext, Index, Loaded, two_terminal

__all__ = ["DiodeGroup", "build", "CHARGE", "BOLTZMANN", "REFTEMP"]

#: ngspice 39's constants (src/include/ngspice/const.h): the 2014 CODATA values, which
#: its diode currents match to 1e-13 (the 2018 ones are 7e-6 off; checked live)
CHARGE = 1.6021766208e-19  # C
BOLTZMANN = 1.38064852e-23  # J/K
KELVIN = 273.15
REFTEMP = 300.15  # K, 27 °C: ngspice's reference of the band-gap law
_SQRT2 = np.sqrt(2.0)


@dataclass(frozen=True, eq=False)
class _Temps:
    """Temperature-adjusted parameters of every diode (arrays) [SI]."""

    vt: np.ndarray
    isat: np.ndarray
    vcrit: np.ndarray
    bv: np.ndarray      # the matched breakdown knee (inf where BV is not given)
    cj: np.ndarray
    vj: np.ndarray
    f1: np.ndarray
    f2: np.ndarray
    f3: np.ndarray
    depcap: np.ndarray


@dataclass(frozen=True, eq=False)
class DiodeGroup:
    """All diodes of a circuit (see the module docstring for the equations).

    Attributes are arrays over the diodes; ``anode``/``cathode`` are indices into
    ``x`` with ground mapped to ``size`` (an appended zero).
    """

    keys: tuple[str, ...]
    size: int
    anode: np.ndarray
    cathode: np.ndarray
    p: dict = field(repr=False)  # parameter name -> array
    off: np.ndarray = field(repr=False)
    has_bv: np.ndarray = field(repr=False)
    with_charge: bool = False

    @property
    def has_charges(self) -> bool:
        """Whether any diode has a junction or diffusion charge (CJO or TT)."""
        return self.with_charge

    # ------------------------------------------------------------------ contract
    def initial_state(self) -> Any:
        return None

    def accept(self, x: np.ndarray, ctx: EvalContext, state: Any) -> Any:
        return state

    def breakpoints(self, tstop: float) -> Sequence[float]:
        return ()

    def load(self, x: np.ndarray, ctx: EvalContext, state: Any) -> Loaded:
        t = self.temps(ctx.temp, ctx.tnom, ctx.reltol)
        vx = self.voltages(x)
        vd = np.where(self.off, 0.0, t.vcrit) if ctx.init_junctions else vx
        cdb, gdb = self.junction(vd, t)
        cd = cdb + ctx.gmin * vd
        gd = gdb + ctx.gmin
        if ctx.init_junctions:
            # the companion model is linearised at vd, not at x's voltage: the same
            # straight line, read at x (ngspice loads cd − gd·vd into the rhs)
            cd = cd + gd * (vx - vd)
        f_rows, f_vals, j_rows, j_cols, j_vals = self._stamp(cd, gd)
        if not self.with_charge:
            return Loaded(f_rows, f_vals, j_rows, j_cols, j_vals)
        q, c = self.charge(vd, t)
        tt = self.p["tt"]
        q_rows, q_vals, c_rows, c_cols, c_vals = self._stamp(q + tt * cdb, c + tt * gdb)
        return Loaded(f_rows, f_vals, j_rows, j_cols, j_vals, q_rows, q_vals,
                      c_rows, c_cols, c_vals)

    def limit(self, x_new: np.ndarray, x_old: np.ndarray, ctx: EvalContext,
              state: Any) -> np.ndarray | None:
        t = self.temps(ctx.temp, ctx.tnom, ctx.reltol)
        vnew, vold = self.voltages(x_new), self.voltages(x_old)
        vte = self.p["n"] * t.vt
        vtebrk = self.p["nbv"] * t.vt
        brk = self.has_bv & (vnew < np.minimum(0.0, -t.bv + 10.0 * vtebrk))
        bv = np.where(brk, t.bv, 0.0)
        # in breakdown the junction is limited mirrored about the knee (dioload.c)
        lim = pnjlim(vnew, vold, vte, t.vcrit)
        if brk.any():
            lim = np.where(brk, -(pnjlim(-(vnew + bv), -(vold + bv), vtebrk, t.vcrit) + bv),
                           lim)
        changed = lim != vnew
        if not changed.any():
            return None
        out = np.append(x_new, 0.0)
        k = np.flatnonzero(changed)
        a, c = self.anode[k], self.cathode[k]
        ground_anode = a == self.size
        # move the anode side (the internal node when RS > 0), else the cathode
        sel = ~ground_anode
        out[a[sel]] = out[c[sel]] + lim[k[sel]]
        out[c[ground_anode]] = -lim[k[ground_anode]]
        return out[:-1]

    def converged(self, x: np.ndarray, x_old: np.ndarray, ctx: EvalContext,
                  state: Any) -> str | None:
        t = self.temps(ctx.temp, ctx.tnom, ctx.reltol)
        vold, vnew = self.voltages(x_old), self.voltages(x)
        cd, gd = self.junction(vold, t)
        cd = cd + ctx.gmin * vold
        gd = gd + ctx.gmin
        # dioconv.c: the current the linearisation predicts against the one loaded
        cdhat = cd + gd * (vnew - vold)
        tol = ctx.reltol * np.maximum(np.abs(cdhat), np.abs(cd)) + ctx.abstol
        bad = np.flatnonzero(np.abs(cdhat - cd) > tol)
        return self.keys[bad[0]] if bad.size else None

    # ------------------------------------------------------------------ equations
    def voltages(self, x: np.ndarray) -> np.ndarray:
        """Junction voltages [V] at ``x``."""
        xe = np.append(x, 0.0)
        return xe[self.anode] - xe[self.cathode]

    def junction(self, vd: np.ndarray, t: _Temps) -> tuple[np.ndarray, np.ndarray]:
        """Junction current [A] and conductance [S] without gmin (dioload.c)."""
        vte = self.p["n"] * t.vt
        fwd = vd >= -3.0 * vte
        if fwd.all():  # every junction forward (a ladder conducting): the one branch
            ev = np.exp(vd / vte)
            return t.isat * (ev - 1.0), t.isat * ev / vte
        brk = ~fwd & self.has_bv & (vd < -t.bv)
        rev = ~fwd & ~brk
        cd = np.empty_like(vd)
        gd = np.empty_like(vd)
        ev = np.exp(np.where(fwd, vd, 0.0) / vte)
        cd[fwd] = (t.isat * (ev - 1.0))[fwd]
        gd[fwd] = (t.isat * ev / vte)[fwd]
        vr = np.where(rev, vd, -1.0)
        arg = (3.0 * vte / (vr * np.e)) ** 3
        cd[rev] = (-t.isat * (1.0 + arg))[rev]
        gd[rev] = (t.isat * 3.0 * arg / vr)[rev]
        vtebrk = self.p["nbv"] * t.vt
        evrev = np.exp(np.where(brk, -(t.bv + vd), 0.0) / vtebrk)
        cd[brk] = (-t.isat * evrev)[brk]
        gd[brk] = (t.isat * evrev / vtebrk)[brk]
        return cd, gd

    def charge(self, vd: np.ndarray, t: _Temps) -> tuple[np.ndarray, np.ndarray]:
        """Depletion charge [C] and capacitance [F] (dioload.c, FC linearisation)."""
        m = self.p["m"]
        low = vd < t.depcap
        arg = 1.0 - np.where(low, vd, 0.0) / t.vj
        sarg = np.exp(-m * np.log(arg))
        q_low = t.vj * t.cj * (1.0 - arg * sarg) / (1.0 - m)
        c_low = t.cj * sarg
        czof2 = t.cj / t.f2
        q_high = t.cj * t.f1 + czof2 * (t.f3 * (vd - t.depcap)
                                        + m / (2.0 * t.vj) * (vd * vd - t.depcap ** 2))
        c_high = czof2 * (t.f3 + m * vd / t.vj)
        return np.where(low, q_low, q_high), np.where(low, c_low, c_high)

    def temps(self, temp: float, tnom: float, reltol: float) -> _Temps:
        """The temperature-adjusted parameters at circuit TEMP/TNOM [°C] (cached)."""
        return _temps(self, temp, tnom, reltol)

    # ------------------------------------------------------------------ stamping
    def _stamp(self, i: np.ndarray, g: np.ndarray):
        """A two-terminal current ``i`` and its conductance ``g`` as rows and triplets
        (ground rows and columns dropped)."""
        return two_terminal(self.anode, self.cathode, self.size, i, g)


@lru_cache(maxsize=32)
def _temps(group: DiodeGroup, temp: float, tnom_c: float, reltol: float) -> _Temps:
    p = group.p
    tnom = np.where(np.isnan(p["tnom"]), tnom_c, p["tnom"]) + KELVIN
    T = np.where(np.isnan(p["temp"]), temp + p["dtemp"], p["temp"]) + KELVIN
    k_q = BOLTZMANN / CHARGE
    vt = k_q * T
    n, eg, xti, m = p["n"], p["eg"], p["xti"], p["m"]
    isat = p["is"] * p["area"] * np.exp((T / tnom - 1.0) * eg / (n * vt)
                                        + xti / n * np.log(T / tnom))

    def pbfact(temp_k):
        egfet = 1.16 - 7.02e-4 * temp_k * temp_k / (temp_k + 1108.0)
        arg = -egfet / (2.0 * BOLTZMANN * temp_k) + 1.1150877 / (BOLTZMANN * 2.0 * REFTEMP)
        return -2.0 * k_q * temp_k * (1.5 * np.log(temp_k / REFTEMP) + CHARGE * arg)

    fact1, fact2 = tnom / REFTEMP, T / REFTEMP
    pbo = (p["vj"] - pbfact(tnom)) / fact1
    gmaold = (p["vj"] - pbo) / pbo
    cj = p["cjo"] * p["area"] / (1.0 + m * (400e-6 * (tnom - REFTEMP) - gmaold))
    vj = pbfact(T) + fact2 * pbo
    gmanew = (vj - pbo) / pbo
    cj = cj * (1.0 + m * (400e-6 * (T - REFTEMP) - gmanew))
    fc = p["fc"]
    xfc = np.log(1.0 - fc)
    f1 = vj * (1.0 - np.exp((1.0 - m) * xfc)) / (1.0 - m)
    depcap = fc * vj
    over = depcap > 1.0  # ngspice limits VJ to 1/FC (with a warning)
    vj = np.where(over, 1.0 / fc, vj)
    depcap = np.where(over, fc * vj, depcap)
    vte = n * vt
    vcrit = vte * np.log(vte / (_SQRT2 * isat))
    bv = np.where(group.has_bv, _knee(p["bv"], p["ibv"], isat, p["nbv"] * vt, vt, reltol),
                  np.inf)
    return _Temps(vt, isat, vcrit, bv, cj, vj, f1, np.exp((1.0 + m) * xfc),
                  1.0 - fc * (1.0 + m), depcap)


def _knee(bv, ibv, isat, nvt, vt, reltol):
    """The breakdown knee ``xbv`` for which the reverse current at ``BV`` is ``IBV``
    (diotemp.c's fixed-point iteration, its 25 steps and its tolerance)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        cbv = np.asarray(ibv, dtype=float).copy()
        small = cbv < isat * bv / vt
        xbv = bv - nvt * np.log(1.0 + cbv / isat)
        done = small.copy()
        tol = reltol * cbv
        for _ in range(25):
            step = bv - nvt * np.log(cbv / isat + 1.0 - xbv / vt)
            xbv = np.where(done, xbv, step)
            xcbv = isat * (np.exp((bv - xbv) / nvt) - 1.0 + xbv / vt)
            done = done | (np.abs(xcbv - cbv) <= tol)
            if done.all():
                break
    return np.where(small, bv, xbv)


#: model parameter → default (ngspice 39's diosetup.c); nan: taken from the circuit
_DEFAULTS = {"is": 1e-14, "n": 1.0, "cjo": 0.0, "vj": 1.0, "m": 0.5, "tt": 0.0,
             "bv": np.inf, "ibv": 1e-3, "fc": 0.5, "eg": 1.11, "xti": 3.0,
             "tnom": np.nan}


def build(elements: Sequence[Any], index: Index) -> DiodeGroup:
    """The group of ``elements`` (:class:`circuits.devices.Diode`) at ``index``."""
    size = index.size

    def at(node: str) -> int:
        i = index.node(node)
        return size if i is None else i

    anode = np.array([at(e.junction[0]) for e in elements], dtype=np.intp)
    cathode = np.array([at(e.junction[1]) for e in elements], dtype=np.intp)
    p = {k: np.array([e.model.get(k, d) for e in elements], dtype=float)
         for k, d in _DEFAULTS.items()}
    p["nbv"] = np.array([e.model.get("nbv", e.model.get("n", 1.0)) for e in elements])
    p["area"] = np.array([e.area * e.m for e in elements], dtype=float)
    p["temp"] = np.array([np.nan if e.temp is None else e.temp for e in elements])
    p["dtemp"] = np.array([e.dtemp for e in elements], dtype=float)
    has_bv = np.array([e.model.given("bv") for e in elements], dtype=bool)
    return DiodeGroup(tuple(e.key for e in elements), size, anode, cathode, p,
                      np.array([e.off for e in elements], dtype=bool), has_bv,
                      bool(np.any(p["cjo"] > 0) or np.any(p["tt"] > 0)))


def pnjlim(vnew: np.ndarray, vold: np.ndarray, vt: np.ndarray,
           vcrit: np.ndarray) -> np.ndarray:
    """ngspice's junction-voltage limiting (devsup.c ``DEVpnjlim``), elementwise [V]:
    a forward step beyond ``vcrit`` grows logarithmically, a reverse step is bounded."""
    vnew, vold = np.asarray(vnew, dtype=float), np.asarray(vold, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        big = (vnew > vcrit) & (np.abs(vnew - vold) > 2.0 * vt)
        floor = np.where(vold > 0, -vold - 1.0, 2.0 * vold - 1.0)
        rev = np.where((vnew < 0) & (vnew < floor), floor, vnew)
        if not big.any():  # no forward step to limit: the logarithms are not needed
            return rev
        arg = (vnew - vold) / vt
        up = vold + vt * (2.0 + np.log(arg - 2.0))
        down = vold - vt * (2.0 + np.log(2.0 - arg))
        from_off = vt * np.log(vnew / vt)
        fwd = np.where(vold > 0, np.where(arg > 0, up, down), from_off)
    return np.where(big, fwd, rev)
