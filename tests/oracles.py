"""Independent oracles for the tests: stationary variances by frequency integration, and
the nodal-analysis admittance of a mechanical network (independent of its tree).

``var = ∫₀^∞ |H(j2πf)|² S(f) df`` with ``H`` from direct MNA solves
``(G + sC) x = B`` at each frequency (pointwise accurate, no state-space
reduction) times the drive filter's transfer, integrated by Gauss–Legendre rules
on [0, fmin] and on logarithmic segments up to fmax, plus the power-law tail
beyond fmax (its exponent measured at fmax and 2·fmax).  Two rules of different order give the quadrature
error, so a test can assert that the oracle has converged.
"""
from __future__ import annotations

import numpy as np

from analog.mna import assemble
from circuits import Probe


def psd_variance(net, source: str, drive, probe, kind: str = "rate",
                 fmin: float = 1e-5, fmax: float = 1e6, segments: int = 160,
                 nodes: int = 20):
    """``(variance, estimated relative quadrature error)`` of an output driven at ``source``
    (or arrays of them, for a list of probes).

    ``kind``: ``"value"`` (the probe itself), ``"rate"`` (its time derivative: × s) or
    ``"integral"`` (its time integral: / s).  The drive is a ShapingFilter
    (white noise of one-sided PSD ``drive.psd``).
    """
    system = assemble(net, sparse=False)
    G, C = system.dense()
    j = [s.lower() for s in system.inputs].index(source.lower())
    b = system.B[:, j]
    many = not isinstance(probe, str)
    L = system.output_matrix([Probe.from_text(p) for p in (probe if many else [probe])])

    def spectrum(f: np.ndarray) -> np.ndarray:
        s = 2j * np.pi * f
        y = np.linalg.solve(G[None] + s[:, None, None] * C[None],
                            np.broadcast_to(b[:, None], (len(s), len(b), 1)))[..., 0]
        h = (y @ L.T) * drive.transfer(f)[:, None]
        if kind == "rate":
            h = h * s[:, None]
        elif kind == "integral":
            h = h / s[:, None]
        return np.abs(h) ** 2 * drive.psd

    def tail() -> np.ndarray:
        # beyond fmax the spectrum falls as a power law a·f^-p: ∫ = f·S(f)/(p − 1) at fmax
        g1, g2 = spectrum(np.array([fmax, 2 * fmax]))
        with np.errstate(all="ignore"):
            p = np.log2(g1 / g2)
        return np.where((g1 > 0) & (p > 1.5), fmax * g1 / (p - 1), 0.0)

    def integral(n: int) -> float:
        x, w = np.polynomial.legendre.leggauss(n)
        edges = np.linspace(np.log(fmin), np.log(fmax), segments + 1)
        mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * np.diff(edges)
        lf = (mid[:, None] + half[:, None] * x[None, :]).ravel()
        f = np.concatenate([0.5 * fmin * (1 + x), np.exp(lf)])  # [0, fmin] linearly, then log
        wt = np.concatenate([0.5 * fmin * w / f[:n], (half[:, None] * w[None, :]).ravel()])
        return np.sum((wt * f)[:, None] * spectrum(f), axis=0) + tail()

    fine, coarse = integral(nodes), integral(nodes - 8)
    err = np.abs(fine - coarse) / fine
    return (fine, err) if many else (float(fine[0]), float(err[0]))


def richardson_gradient(cost, x: np.ndarray, h: float = 1e-3) -> np.ndarray:
    """Gradient of a scalar ``cost(X (1, d))[0]`` by central differences with steps h and
    h/2 combined as (4 D(h/2) − D(h))/3: truncation O(h⁴), rounding ~ eps·|J|/h."""
    def central(i, step):
        e = np.zeros_like(x)
        e[i] = step
        return (cost((x + e)[None, :])[0] - cost((x - e)[None, :])[0]) / (2 * step)

    return np.array([(4 * central(i, h / 2) - central(i, h)) / 3 for i in range(len(x))])


def nodal_admittance(network):
    """Exact admittance (num, den) of an ``isd.synthesis.network.Network`` by nodal analysis,
    independent of its series–parallel tree: Y = s⁻¹·det(A)/det(A without the p row and
    column), A = s·(nodal matrix) with node n as reference, entries polynomial: c·s, k, b·s²
    (exact element values where the synthesis computed them)."""
    import sympy as sp

    s = sp.Symbol("s")
    nodes = [x for x in network.nodes() if x != network.n]
    idx = {x: i for i, x in enumerate(nodes)}
    A = sp.zeros(len(nodes), len(nodes))
    for e in network.elements:
        x = network.exact.get(e.name)
        v = sp.Rational(x if x is not None else e.value)
        y = v * s if e.kind == "damper" else v if e.kind == "spring" else v * s ** 2
        i, j = (idx.get(x) for x in e.nodes)
        for a in (i, j):
            if a is not None:
                A[a, a] += y
        if i is not None and j is not None:
            A[i, j] -= y
            A[j, i] -= y
    ip = idx[network.p]
    keep = [k for k in range(len(nodes)) if k != ip]
    num = sp.Poly(A.det(method="berkowitz"), s, domain="QQ")
    den = sp.Poly(A.extract(keep, keep).det(method="berkowitz") if keep else 1, s,
                  domain="QQ") * sp.Poly(s, s, domain="QQ")
    return num, den
