"""Stationary variances of a seat design in exact rational arithmetic.

Where the floating-point evaluators cannot be trusted (a mode within rounding of the
jω axis, or two float paths that differ beyond their conditioning), the design's
variances are computed exactly, as a third, independent method:

* the transfers source → node velocities from the netlist's own MNA pencil, every
  stamped double an exact rational (:func:`isd.search.exact_mna.transfers`);
* the road's shaping filter F(s) = C (sI − A)⁻¹ B + D likewise, from its float matrices;
* per output (an acceleration s·V, or the working space ∫ ΔV dt = ΔV/s) the transfer
  from white noise, reduced by its exact gcd, and its H2 integral
  I = (1/2π) ∫ |H(jω)|² dω by the polynomial equation
  c(s) c(−s) = d(s) X(−s) + d(−s) X(s), deg X < n, which gives I = x_{n−1} / d_0
  (H = c/d strictly proper, d strictly Hurwitz, d_0 its leading coefficient);
* variance = (psd / 2) · I for white noise of one-sided PSD ``psd``.

The one rounding left is that of the stamps and the filter's doubles themselves.
"""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

__all__ = ["exact_metrics", "h2_integral"]


def h2_integral(num, den) -> Fraction:
    """(1/2π) ∫ |num(jω)/den(jω)|² dω over the real line, exactly.

    Parameters
    ----------
    num, den : sympy.Poly over QQ
        ``den`` strictly Hurwitz, ``deg num < deg den``.

    Raises
    ------
    ValueError
        If the transfer is not strictly proper (the integral diverges).
    """
    import sympy as sp
    from sympy.polys.matrices import DomainMatrix

    s = den.gen
    n = den.degree()
    if num.is_zero:
        return Fraction(0)
    if num.degree() >= n:
        raise ValueError("the transfer is not strictly proper: infinite variance")
    mirror = sp.Poly(den.as_expr().subs(s, -s), s, domain="QQ")
    target = num * sp.Poly(num.as_expr().subs(s, -s), s, domain="QQ")
    # column i: the even coefficients of d(s)(−s)^i + d(−s) s^i, the terms of x_i
    cols = []
    for i in range(n):
        term = den * sp.Poly((-s) ** i, s, domain="QQ") + mirror * sp.Poly(s ** i, s, domain="QQ")
        cols.append([term.coeff_monomial(s ** (2 * r)) for r in range(n)])
    M = DomainMatrix([[sp.QQ.from_sympy(cols[i][r]) for i in range(n)] for r in range(n)], (n, n), sp.QQ)
    rhs = DomainMatrix([[sp.QQ.from_sympy(target.coeff_monomial(s ** (2 * r)))] for r in range(n)],
                       (n, 1), sp.QQ)
    x = M.lu_solve(rhs).to_Matrix()
    value = sp.Rational(x[n - 1]) / den.LC()
    return Fraction(int(value.p), int(value.q))


def _filter(drive):
    """``(numerator, denominator)`` of the shaping filter u/w over QQ."""
    import sympy as sp

    s = sp.Symbol("s")

    def q(x) -> sp.Rational:
        f = Fraction(float(x))
        return sp.Rational(f.numerator, f.denominator)

    A = sp.Matrix(drive.A.shape[0], drive.A.shape[1], lambda i, j: q(drive.A[i, j]))
    B = sp.Matrix(drive.B.shape[0], 1, lambda i, j: q(drive.B[i, 0]))
    C = sp.Matrix(1, drive.C.shape[1], lambda i, j: q(drive.C[0, j]))
    M = s * sp.eye(A.shape[0]) - A
    den = sp.Poly(M.det(method="berkowitz"), s, domain="QQ")
    num = sp.Poly(sp.expand((C * M.adjugate(method="berkowitz") * B)[0, 0]
                            + q(drive.D[0, 0]) * den.as_expr()), s, domain="QQ")
    # the filter's relative degree from its float Markov parameters C Aᵏ B: one within
    # rounding of its product's size is a structural zero (a cascade's C B = 0 comes out
    # as ~1e-15), so its numerator coefficient is zero (with the earlier ones zero, the
    # coefficient of s^(q−1−k) is exactly C Aᵏ B)
    order, eps = drive.A.shape[0], np.finfo(float).eps
    coeffs = [num.coeff_monomial(s ** i) for i in range(order + 1)]
    if drive.D[0, 0] == 0:
        power = np.eye(order)
        for k in range(order):
            markov = float((drive.C @ power @ drive.B)[0, 0])
            size = (np.abs(drive.C) @ np.abs(power) @ np.abs(drive.B))[0, 0]
            if abs(markov) > 64 * eps * size:
                break
            coeffs[order - 1 - k] = 0
            power = power @ drive.A
    num = sp.Poly(sum(c * s ** i for i, c in enumerate(coeffs)), s, domain="QQ")
    return num, den, s


def exact_metrics(final, drive, roles, got=None) -> dict[str, float]:
    """Every probe's RMS acceleration [m/s²] and the RMS working space [m], exactly.

    Parameters
    ----------
    final : Netlist
        The seat at the design.
    drive : ShapingFilter
        White noise → the seat's input velocity [m/s].
    roles : Roles
        The seat's declared input, probes, working space and transmissibility pair.
    got : optional
        :func:`isd.search.exact_mna.output_transfers` of its outputs, if already made.

    Raises
    ------
    ValueError
        If an output has no finite stationary variance (a pole on or right of the jω axis,
        or a transfer that is not strictly proper), or the netlist is not decidable.
    """
    import sympy as sp

    from isd.ride.comfort_metrics import derived
    from isd.search.exact_mna import output_transfers, seat_outputs
    from isd.synthesis.positive_real import strictly_hurwitz

    outputs = seat_outputs(roles)
    if got is None:
        got = output_transfers(final, roles.source, outputs)
    if isinstance(got, str):
        raise ValueError(got)
    den, numerators = got
    fnum, fden, fs = _filter(drive)
    s = den.gen
    fnum, fden = (sp.Poly(p.as_expr().subs(fs, s), s, domain="QQ") for p in (fnum, fden))
    out = {}
    for probe, a, b, integral in outputs:
        name = probe if integral else f"rms.{probe}"
        c = (numerators[a] - numerators[b]) * fnum
        d = den * fden
        if integral:
            d = d * sp.Poly(s, s, domain="QQ")
        else:
            c = c * sp.Poly(s, s, domain="QQ")  # the acceleration s·V
        if c.is_zero:
            out[name] = 0.0
            continue
        g = sp.gcd(c, d)
        c, d = sp.quo(c, g), sp.quo(d, g)
        if not strictly_hurwitz(d):
            raise ValueError(f"{name}: a pole on or right of the jω axis: no stationary response")
        out[name] = math.sqrt(float(Fraction(drive.psd) / 2 * h2_integral(c, d)))
    out.update(derived(out, roles.transmissibility))
    return out
