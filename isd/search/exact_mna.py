"""Exact rational transfers of a linear netlist from its own MNA pencil.

M(s) = G + s·C (:func:`analog.mna.assemble`, each element stamping itself) with every
stamped double taken as an exact rational; a determinant (and Cramer's numerators) as a
polynomial in s by exact evaluation at integer points and interpolation.  Used to decide
stationary responses (:mod:`isd.search.response`), to compute variances exactly
(:mod:`isd.search.exact_h2`) and to check a stored subcircuit's T(s).
"""
from __future__ import annotations

from fractions import Fraction
from typing import Sequence

import numpy as np

from circuits import elements as el

__all__ = ["exact_admittance", "output_transfers", "seat_outputs", "transfers"]


def seat_outputs(roles) -> list[tuple[str, str, str, bool]]:
    """A seat's declared outputs as ``(name, node_a, node_b, integral)``: each probe's
    velocity v(a) − v(b) [m/s] (b ground for a node velocity), and the working space, the
    integral of v(a) − v(b) between the ``sws`` nodes [m]."""
    from circuits import Probe

    outputs = []
    for name, text in roles.probes.items():
        args = Probe.from_text(text).args
        outputs.append((name, args[0], args[1] if len(args) > 1 else el.GROUND, False))
    if roles.sws:
        outputs.append(("sws", roles.sws[0].lower(), roles.sws[1].lower(), True))
    return outputs


def output_transfers(netlist, source: str, outputs):
    """:func:`transfers` to every node of ``outputs`` (:func:`seat_outputs`' form)."""
    return transfers(netlist, source, [n for _, a, b, _ in outputs for n in (a, b)])


def exact_admittance(netlist, p: str = "p") -> tuple[list[Fraction], list[Fraction]]:
    """Driving-point admittance Y(s) = I/V of port ``p``–ground, exactly: ``(num, den)``
    over Q, highest power first, from the netlist's own MNA pencil (:func:`transfers`, its
    stamped doubles as exact rationals).  In the mobility analogy Y = F/v [N·s/m].

    Raises
    ------
    ValueError
        If the port is open (Y ≡ 0) or the pencil is singular.
    """
    from circuits import Netlist

    drive = el.CurrentSource(name="Iport.exact", nodes=(el.GROUND, p), ac_mag=1.0)
    probe = Netlist(title=netlist.title, elements=(*netlist.elements, drive), path=netlist.path)
    got = transfers(probe, drive.name, [p])
    if isinstance(got, str):
        raise ValueError(f"no admittance at port {p}: {got}")
    den, numerators = got
    z = numerators[p]  # v(p) per ampere in: Z = z / den, so Y = den / z
    if z.is_zero:
        raise ValueError(f"port {p} is shorted: Y is infinite")
    g = den.gcd(z)
    y_num, y_den = den.quo(g), z.quo(g)
    lead = _fraction(y_den.LC())
    return ([_fraction(c) / lead for c in y_num.all_coeffs()],
            [_fraction(c) / lead for c in y_den.all_coeffs()])


def _fraction(q) -> Fraction:
    """A sympy rational as a :class:`fractions.Fraction`."""
    return Fraction(int(q.p), int(q.q))


def transfers(netlist, source: str, nodes_out: Sequence[str]):
    """Exact transfers source → node velocities: ``(det M, {node: numerator})``, sympy
    polynomials over Q in ``s`` with v(node)/u(source) = numerator / det M; or a string
    saying why the netlist is not one this decides.

    M(s) = G + s·C is the netlist's own MNA pencil (:func:`analog.mna.assemble`: every
    element stamps itself), its stamped doubles taken as exact rationals, so the verdict
    is about the very system the batched evaluator refused.

    Parameters
    ----------
    netlist : Netlist
        Any linear netlist; the input is the independent source ``source``.
    source : str
        The input's name.
    nodes_out : sequence of str
        Nodes whose numerators are wanted (ground included).
    """
    import sympy as sp

    from analog.mna import assemble

    system = assemble(netlist, sparse=False, small_signal=True)
    if source.lower() not in (x.lower() for x in system.inputs):
        return f"the input {source} is not an independent source of the netlist"
    column = [x.lower() for x in system.inputs].index(source.lower())
    G = [[Fraction(float(x)) for x in row] for row in np.asarray(system.G)]
    C = [[Fraction(float(x)) for x in row] for row in np.asarray(system.C)]
    rhs = [Fraction(float(x)) for x in system.B[:, column]]
    size = len(rhs)
    index = {n: i for i, n in enumerate(system.nodes)}

    def at(x: int, replaced: int | None) -> Fraction:
        """det M(x), or with column ``replaced`` replaced by the input column (Cramer)."""
        rows = [[g + x * c for g, c in zip(G[i], C[i])] for i in range(size)]
        if replaced is not None:
            for i in range(size):
                rows[i][replaced] = rhs[i]
        return _det(rows)

    s = sp.Symbol("s")
    points = list(range(size + 1))  # deg det(G + sC) <= rank C <= size

    def poly(replaced: int | None):
        return sp.Poly(_interpolate(points, [at(x, replaced) for x in points]), s, domain="QQ")

    den = poly(None)
    if den.is_zero:
        return "the circuit is singular (det M(s) ≡ 0)"
    numerators = {el.GROUND: sp.Poly(0, s, domain="QQ")}
    for n in nodes_out:
        if n not in numerators:
            if n not in index:
                return f"no node {n}"
            numerators[n] = poly(index[n])
    return den, numerators


def _det(rows: list[list[Fraction]]) -> Fraction:
    """Exact determinant by Gaussian elimination over the rationals."""
    a = [r[:] for r in rows]
    n, det = len(a), Fraction(1)
    for k in range(n):
        p = next((i for i in range(k, n) if a[i][k] != 0), None)
        if p is None:
            return Fraction(0)
        if p != k:
            a[k], a[p] = a[p], a[k]
            det = -det
        det *= a[k][k]
        for i in range(k + 1, n):
            f = a[i][k] / a[k][k]
            if f:
                a[i] = [x - f * y for x, y in zip(a[i], a[k])]
    return det


def _interpolate(xs: list[int], ys: list[Fraction]) -> list[Fraction]:
    """Coefficients (highest power first) of the polynomial through (xs, ys), exactly
    (Newton's divided differences)."""
    c = list(ys)
    n = len(xs)
    for j in range(1, n):
        for i in range(n - 1, j - 1, -1):
            c[i] = (c[i] - c[i - 1]) / (xs[i] - xs[i - j])
    coeffs = [Fraction(0)] * n  # ascending
    for i in range(n - 1, -1, -1):  # Horner on the Newton form
        shifted = [Fraction(0)] + coeffs[:-1]
        coeffs = [s_ - xs[i] * a for s_, a in zip(shifted, coeffs)]
        coeffs[0] += c[i]
    coeffs = coeffs[::-1]
    while len(coeffs) > 1 and coeffs[0] == 0:
        coeffs.pop(0)
    return coeffs
