"""Stationary variances of many designs of one one-port, by polynomials of the fixed part.

When the designs of a netlist differ only in one R, L, C one-port (:mod:`analog.oneport`)
between nodes a and b, everything else — the noise filter, the circuit around the port,
the outputs — is reduced once.  With the port open and a current ``i`` injected into a,
the fixed circuit has the transfers ``H_yu`` (input source → output y), ``Z = v_ab / i``;
with the port shorted, ``H^s_yu``.  Over the open circuit's monic characteristic
polynomial ``D``:

    ``N_yu = D H_yu``,  ``N_Z = D Z``,  ``M_y = N_Z H^s_yu``

(``N_Z`` is, up to its leading coefficient, the shorted circuit's characteristic
polynomial: the two computations are compared as a check).  With the one-port drawing
``i = −Y v_ab``, ``Y = Ny/Dy``, the closed transfer is

    ``y/u = (Dy N_yu + Ny M_y) / (Dy D + Ny N_Z)``,

two fixed polynomial products per design.  A root s = 0 that the denominator and every
numerator share exactly (a loop of springs, a cutset of inerters: a mode the input does not
drive) is cancelled, as the Lyapunov path relaxes it.  Times the filter's ``Nf/Df`` (white noise →
source), ``s`` for a rate, ``1/s`` for an integral (its constant coefficient must vanish
exactly), a weighting filter where asked, the variance is ``(psd/2) ·`` the H2 integral of
:func:`analog.polyh2.h2_integral`.  The fixed polynomials come from the explicit state
space (:func:`analog.statespace.state_space`: QZ, then controller-Hessenberg,
:func:`analog.polyh2.transfer_polynomials`), checked against direct solves of the MNA
pencil at test frequencies.  Every product and the Routh recursion carry a first-order
error bound; a design whose bound exceeds :data:`analog.defaults.PORTPOLY_RTOL`, whose
Routh test fails, whose integral output does not vanish at s = 0, or whose values are not
finite is returned as not evaluated (the caller's general path decides it).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Mapping, Sequence

import numpy as np

from .batch import BatchAssembler
from .defaults import PORTPOLY_CHECK_RTOL, PORTPOLY_RTOL, PORTPOLY_SPOT_RTOL
from .errors import AnalogError
from .oneport import NotOnePort, OnePort, find_one_port
from .polyh2 import EPS, h2_integral, transfer_polynomials
from .statespace import state_space

__all__ = ["NotOnePort", "PortPolynomials"]


@dataclass(frozen=True)
class _Poly:
    """A linear map ``(2K, m)`` from ``z = [Dy, Ny]`` to polynomial coefficients."""

    T: np.ndarray

    def times(self, p: np.ndarray) -> "_Poly":
        """Times a fixed polynomial ``p`` (ascending)."""
        return _Poly(_conv(self.T, p))

    def shift(self, k: int) -> "_Poly":
        """Times ``s**k`` (k = −1 drops the constant coefficient)."""
        x = self.T
        if k >= 0:
            return _Poly(np.concatenate([np.zeros(x.shape[:-1] + (k,)), x], axis=-1))
        return _Poly(x[..., -k:])


def _conv(x: np.ndarray, p: np.ndarray) -> np.ndarray:
    out = np.zeros(x.shape[:-1] + (x.shape[-1] + len(p) - 1,))
    for i, c in enumerate(p):
        if c:
            out[..., i:i + x.shape[-1]] += c * x
    return out


class PortPolynomials:
    """The fixed part of a netlist around its designed one-port, reduced once.

    Parameters
    ----------
    netlist : Netlist
    varying : sequence of str
        Keys of the elements that vary between designs.
    source : str
        The input source the filter drives.
    filt : ShapingFilter
        White noise → the source's value.
    L : ndarray (p, n)
        Output rows over the MNA unknowns of the whole netlist.
    kinds : sequence of {"rate", "integral", "value"}
        Per row.
    weights : sequence of (row, (A, B, C, D))
        Extra outputs: row ``row`` (with its kind) through a SISO filter, appended in order.
    keep : sequence of str
        Nodes read by the outputs (never inside the one-port).

    Raises
    ------
    NotOnePort
        The varying elements are not one R, L, C one-port, or the fixed part cannot be
        reduced to polynomials that pass the check (the message says which).
    """

    def __init__(self, netlist, varying: Sequence[str], source: str, filt, L: np.ndarray,
                 kinds: Sequence[str], weights: Sequence = (), keep: Sequence[str] = ()):
        src = next((e for e in netlist.elements if e.key == source.lower()), None)
        keep = list(keep) + ([n for n in src.nodes] if src is not None else [])
        self.port: OnePort = find_one_port(netlist, varying, keep)
        self.psd = float(filt.psd)
        try:
            fixed = _fixed_polynomials(netlist, self.port, source, np.asarray(L, dtype=float))
        except AnalogError as exc:
            raise NotOnePort(f"the fixed part has no polynomial form: {exc}") from None
        D, Nyu, NZ, My, err = fixed
        K = self.port.order
        # the bases: z = e_j (j < K) gives Dy = s^j; z = e_{K+j} gives Ny = s^j
        def basis(p_dy, p_ny):
            w = max(p_dy.shape[-1], p_ny.shape[-1]) + K - 1
            T = np.zeros((2 * K,) + p_dy.shape[:-1] + (w,))
            for j in range(K):
                T[j, ..., j:j + p_dy.shape[-1]] = p_dy
                T[K + j, ..., j:j + p_ny.shape[-1]] = p_ny
            return _Poly(T)
        fnum, fden, fnum_err, _ = transfer_polynomials(
            filt.A, filt.B[:, 0], filt.C, np.asarray(filt.D).reshape(1, 1))
        fnum, _ = _clean(fnum[0], fnum_err[0], fden)
        den = basis(D, NZ).times(fden)
        num = basis(Nyu, My).times(fnum)
        shifts = {"value": 0, "rate": 1, "integral": -1}
        kinds = list(kinds)
        self._integral = [i for i, k in enumerate(kinds) if k == "integral"]
        self._n0 = num.T[:, self._integral, 0]               # constant coefficients (2K, q)
        rows = [_Poly(num.T[:, i]).shift(shifts[k]) for i, k in enumerate(kinds)]
        # a rate's own factor s is no part of a cancelled root at s = 0 (see variances)
        rate = [int(k == "rate") for k in kinds]
        self.groups = [(list(range(len(kinds))), den, rows, rate)]
        for j, (r, (Aw, Bw, Cw, Dw)) in enumerate(weights):
            wn, wd, wne, _ = transfer_polynomials(Aw, np.asarray(Bw)[:, 0], Cw,
                                                  np.asarray(Dw).reshape(1, 1))
            wn, _ = _clean(wn[0], wne[0], wd)
            self.groups.append(([len(kinds) + j], den.times(wd), [rows[r].times(wn)], [rate[r]]))
        self.outputs = len(kinds) + len(weights)
        #: the fixed polynomials' relative accuracy: N_Z two ways (at least a few roundings)
        self.check = err["check"]
        self.accuracy = max(self.check, 8 * K * EPS)

    # ------------------------------------------------------------------ per design
    def variances(self, values: Mapping[str, np.ndarray], n: int, rtol: float = PORTPOLY_RTOL):
        """Variances (N, outputs) and which designs were evaluated (N,) of bool.

        Parameters
        ----------
        values : mapping
            Element key → values (N,) of the one-port's members (real, or complex for
            a complex step).
        n : int
            N.
        rtol : float
            The largest accepted error bound relative to each variance.
        """
        Ny, Dy = self.port.admittance(values, n)
        z = np.concatenate([Dy, Ny], axis=1)                 # (N, 2K)
        cplx = np.iscomplexobj(z)
        var = np.full((n, self.outputs), np.nan, dtype=complex if cplx else float)
        ok = np.all(np.isfinite(z), axis=1)
        z = np.where(ok[:, None], z, 0.0)
        # an integral's constant coefficient must vanish exactly (no drift)
        if self._integral:
            ok &= np.all(z @ self._n0 == 0, axis=1)
        for cols, den, rows, rate in self.groups:
            d = z @ den.T
            width = max(r.T.shape[-1] for r in rows)
            nums = np.zeros((n, len(rows), width), dtype=var.dtype)
            for i, r in enumerate(rows):
                nums[:, i, :r.T.shape[-1]] = z @ r.T
            # the degree per design: trailing exact zeros of the denominator are dropped;
            # its leading exact zeros, a root s = 0 of the design's structure, are cancelled
            # when every output's numerator shares them (a rate's before its own factor s):
            # a loop of springs or a cutset of inerters, a mode at s = 0 that the input does
            # not drive (the relaxed state of analog.stochastic.relax).  A velocity that
            # lacks the root is a driven mode at s = 0 (a free mass pushed by the noise):
            # no stationary response, refused as the Lyapunov path refuses it
            nzd = d != 0
            deg = np.where(nzd.any(axis=1), d.shape[1] - 1 - np.argmax(nzd[:, ::-1], axis=1), -1)
            low = np.argmax(nzd, axis=1)
            for g, lo in np.unique(np.stack([deg, low], axis=1)[ok], axis=0):
                idx = np.flatnonzero(ok & (deg == g) & (low == lo))
                if g - lo < 1:
                    ok[idx] = False
                    continue
                if width > g:   # strictly proper: coefficients of degree ≥ g must be 0
                    proper = np.all(nums[idx][:, :, g:] == 0, axis=(1, 2))
                    ok[idx[~proper]] = False
                    idx = idx[proper]
                if lo:
                    shared = np.ones(len(idx), dtype=bool)
                    for i, extra in enumerate(rate):
                        shared &= np.all(nums[idx, i, :lo + extra] == 0, axis=1)
                    ok[idx[~shared]] = False
                    idx = idx[shared]
                if not len(idx):
                    continue
                numg = np.zeros((len(idx), len(rows), g - lo), dtype=nums.dtype)
                w = min(width, g)
                numg[..., :max(w - lo, 0)] = nums[idx][..., lo:w]
                I, stable, kappa = h2_integral(numg, d[idx, None, lo:g + 1], condition=not cplx)
                good = stable.all(axis=1)
                if kappa is not None:
                    good &= np.all(kappa * self.accuracy <= rtol, axis=1)
                var[idx[:, None], np.asarray(cols)[None, :]] = 0.5 * self.psd * I
                ok[idx[~good]] = False
        var[~ok] = np.nan
        return var, ok


def _clean(p: np.ndarray, err: np.ndarray, den: np.ndarray | None = None):
    """Coefficients within their rounding bound of 0 are 0 (the structure's zeros); with
    ``den``, so are those below :data:`STRUCTURAL_ZERO` of the largest on the frequency scale
    ``ω_c`` of den's roots (``|p_k| ω_c^k``): what the input matrices' own rounding makes
    of an exact zero (a filter from an earlier reduction has entries of 1e-23 where its
    structure has none, which would otherwise make a transfer look improper)."""
    p = np.where(np.abs(p) <= err, 0.0, p)
    if den is not None:
        scaled = np.abs(p) * _scale(den) ** np.arange(p.shape[-1])
        p = np.where(scaled <= STRUCTURAL_ZERO * scaled.max(axis=-1, keepdims=True), 0.0, p)
    return p, np.where(p == 0.0, 0.0, err)


#: Relative size (on the circuit's frequency scale) below which a coefficient is rounding.
STRUCTURAL_ZERO = 1e-12


def _fixed_polynomials(netlist, port: OnePort, source: str, L: np.ndarray):
    """``(D, N_yu, N_Z, M_y, errors)`` of the fixed part (see the module docstring)."""
    assembler = BatchAssembler(netlist, port.keys)
    t = assembler.template
    G0, C0 = assembler._G0, assembler._C0
    inner = set(port.inner)
    drop = [i for i, nd in enumerate(t.nodes) if nd in inner]
    drop += [len(t.nodes) + i for i, br in enumerate(t.branches) if br.lower() in port.keys]
    keep = np.setdiff1d(np.arange(t.size), drop)
    if np.any(L[:, drop]):
        raise NotOnePort("an output reads a node or current inside the one-port")
    names = [s.lower() for s in t.inputs]
    if source.lower() not in names:
        raise NotOnePort(f"no independent source '{source}'")
    j = names.index(source.lower())
    G, C, Lk = G0[np.ix_(keep, keep)], C0[np.ix_(keep, keep)], L[:, keep]
    bu = t.B[keep, j]
    e = np.zeros(len(keep))
    pos = {int(k): i for i, k in enumerate(keep)}
    a, b = (t.node_row(x) for x in port.terminals)
    if a is not None:
        e[pos[a]] += 1.0
    if b is not None:
        e[pos[b]] -= 1.0
    nodes = tuple(nd for i, nd in enumerate(t.nodes) if i not in set(drop))
    branches = tuple(br for br in t.branches if br.lower() not in port.keys)
    open_sys = replace(t, G=G, C=C, B=np.stack([bu, e], axis=1), nodes=nodes,
                       branches=branches, inputs=(t.inputs[j], "port"))
    so = state_space(open_sys)
    rows = np.vstack([Lk, e[None, :]])
    Co, Do = so.output(rows)
    Dmat = _feed(so, Co, Do)                                       # (p + 1, m, K)
    num_u, D, err_u, errD = transfer_polynomials(so.A, so.B[:, 0], Co, Dmat[:, 0])
    num_i, _, err_i, _ = transfer_polynomials(so.A, so.B[:, 1], Co[-1:], Dmat[-1:, 1])
    n = len(keep)
    Gs = np.zeros((n + 1, n + 1))
    Gs[:n, :n], Gs[:n, n], Gs[n, :n] = G, e, e
    Cs = np.zeros((n + 1, n + 1))
    Cs[:n, :n] = C
    short = replace(t, G=Gs, C=Cs, B=np.concatenate([bu, [0.0]])[:, None], nodes=nodes,
                    branches=branches + ("port",), inputs=(t.inputs[j],))
    ss = state_space(short)
    Cs_, Ds_ = ss.output(np.hstack([Lk, np.zeros((Lk.shape[0], 1))]))
    num_s, den_s, err_s, errden_s = transfer_polynomials(ss.A, ss.B[:, 0], Cs_,
                                                         _feed(ss, Cs_, Ds_)[:, 0])
    k = len(den_s) - 1
    NZ, errNZ = _clean(num_i[0], err_i[0], D)
    num_s, err_s = _clean(num_s, err_s, den_s)
    if np.any(np.abs(NZ[k + 1:]) > errNZ[k + 1:]) or k >= len(NZ) or NZ[k] == 0:
        raise NotOnePort("the port impedance's degree differs from the shorted circuit's order")
    NZ, errNZ = NZ[:k + 1], errNZ[:k + 1]
    lead = NZ[k]
    den_s, errden_s = _clean(den_s, errden_s, den_s)
    # N_Z / lead and the shorted circuit's characteristic polynomial: one polynomial, twice
    # (compared on the frequency scale of its roots, as the coefficients act there)
    check = _scaled_difference(NZ / lead, den_s)
    if check > PORTPOLY_CHECK_RTOL:
        raise NotOnePort(f"the port impedance and the shorted circuit disagree ({check:.1e})")
    My, errMy = lead * num_s, abs(lead) * err_s + np.abs(num_s) * errNZ[k]
    Nyu, errNyu = _clean(num_u[:-1], err_u[:-1], D)
    D, errD = _clean(D, errD, D)
    miss = _spot_check(G, C, bu, e, Lk, D, Nyu, NZ, My, Gs, Cs)
    if miss > PORTPOLY_SPOT_RTOL:
        raise NotOnePort(f"the fixed polynomials miss the MNA solves by {miss:.1e}")
    return D, Nyu, NZ, My, {"D": errD, "Nyu": errNyu, "NZ": errNZ, "My": errMy, "check": check}


def _scale(den: np.ndarray) -> float:
    """The geometric mean of the magnitudes of den's roots [rad/s], those at s = 0 (within
    1e-8 of the largest) left out; 1 if none."""
    roots = np.abs(np.roots(den[::-1])) if len(den) > 1 else np.ones(1)
    roots = roots[roots > 1e-8 * roots.max(initial=0.0)]
    return float(np.exp(np.log(roots).mean())) if len(roots) else 1.0


def _scaled_difference(p: np.ndarray, q: np.ndarray) -> float:
    """``max_k |p_k − q_k| ω^k / max_k |q_k| ω^k`` on q's frequency scale ω."""
    w = _scale(q) ** np.arange(len(q))
    return float(np.max(np.abs(p - q) * w) / max(np.max(np.abs(q) * w), 1e-300))


def _feed(ss, C, D) -> np.ndarray:
    """Feed-through terms (p, m, K) of a state space's outputs, entries at the rounding level
    of the outputs' scale ``‖c‖‖b‖/‖A‖`` (or of the largest term) set to 0: the structure's."""
    Dm = np.stack(D, axis=-1)
    normA = max(np.abs(ss.A).max(initial=0.0), 1e-300)
    scale = (np.abs(C).sum(axis=1)[:, None] * np.abs(ss.B).max(axis=0, initial=0.0)[None, :]
             / normA)
    scale = np.maximum(scale[..., None], np.abs(Dm).max(axis=-1, keepdims=True))
    return np.where(np.abs(Dm) <= 1e-12 * scale, 0.0, Dm)


def _spot_check(G, C, bu, e, L, D, Nyu, NZ, My, Gs, Cs) -> float:
    """The largest relative miss of ``N_yu/D``, ``N_Z/D`` and ``M_y/N_Z`` against solves of
    the open and the shorted MNA pencils at test frequencies spread over the circuit's modes
    (the roots of D)."""
    roots = np.roots(D[::-1]) if len(D) > 1 else np.array([1.0])
    mags = np.abs(roots[np.abs(roots) > 0]) if np.any(np.abs(roots) > 0) else np.array([1.0])
    test = 1j * np.geomspace(mags.min() / 3, mags.max() * 3, 7) + 0.1 * mags.min()
    worst = 0.0
    for s in test:
        P = G + s * C
        try:
            X = np.linalg.solve(P, np.stack([bu, e], axis=1))
        except np.linalg.LinAlgError:
            continue
        Hyu, Z = L @ X[:, 0], e @ X[:, 1]
        try:
            Hs = L @ np.linalg.solve(Gs + s * Cs, np.concatenate([bu, [0.0]]))[:-1]
        except np.linalg.LinAlgError:
            continue
        pw = s ** np.arange(max(len(D), Nyu.shape[1], len(NZ), My.shape[1]))
        d, nz = D @ pw[:len(D)], NZ @ pw[:len(NZ)]
        for got, want in ((Nyu @ pw[:Nyu.shape[1]] / d, Hyu), (nz / d, Z),
                          (My @ pw[:My.shape[1]] / nz, Hs)):
            scale = np.maximum(np.abs(want), 1e-300)
            worst = max(worst, float(np.max(np.abs(np.atleast_1d(got - want))
                                            / np.max(np.atleast_1d(scale)))))
    return worst
