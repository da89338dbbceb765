"""Regularity (Jiang & Smith) of the functions a network family realises.

Jiang and Smith (IEEE TAC 2011) call a positive-real function Z regular when the
smallest value of Re Z(jω) or of Re Z(jω)⁻¹ over ω is reached at ω = 0 or ω = ∞.
Regular biquadratics are the ones the simplest networks reach, so whether a
family realises non-regular functions says what it adds beyond them.

A family is the set of admittances T(s) [N·s/m] of one network for all positive
element values.  :func:`family_regularity` decides it on exact samples: integer
element values (log-uniform over six decades, seeded by the network), the
admittance's integer coefficients from :func:`isd.search.symbolic.admittance_poly`,
the exact certificate :func:`isd.synthesis.positive_real.certify` on the first and its
regularity decision alone (:func:`isd.synthesis.pr_regular.regular`) on the others.  A
non-regular sample proves the family is not all regular (the witness values are
returned); regular samples only support that it is.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import lru_cache
from typing import Mapping

import numpy as np

from isd.search.enumerate import Network, expression, parse_expression
from isd.search.symbolic import admittance_poly, symbol_names

#: Samples per family.
SAMPLES = 24
#: Element values are integers 10^u with u uniform in [0, DECADES].
DECADES = 6.0


@dataclass(frozen=True)
class Regularity:
    """Regularity of a family on exact samples.

    Attributes
    ----------
    samples : int
        Sampled element-value sets.
    regular : bool
        True when every sampled T(s) is regular (evidence, not proof); False
        when one is not (a proof, with ``witness``).
    witness : dict of str to int, or None
        Element values [N·s/m, N/m, kg] of a non-regular sample.
    """

    samples: int
    regular: bool
    witness: dict | None = None


def coefficients_at(net: Network, values: dict[str, int]) -> tuple[list[int], list[int]]:
    """Exact integer coefficients (highest power of s first) of T(s) = N/D at
    integer element values."""
    names = symbol_names(net)
    out = []
    for p in admittance_poly(net):
        deg = max(m[0] for m in p.monoms())
        c = [0] * (deg + 1)
        for m, coef in p.terms():
            v = int(coef)
            for e, name in zip(m[1:], names):
                v *= values[name] ** e
            c[m[0]] += v
        out.append(c[::-1])
    return out[0], out[1]


def _seed(net: Network) -> int:
    return int.from_bytes(hashlib.sha256(expression(net).encode()).digest()[:8], "big")


def family_regularity(net: Network | str, samples: int = SAMPLES) -> Regularity:
    """Whether every sampled function of the family is regular (see the module).

    Parameters
    ----------
    net : network or expression
    samples : int
        Seeded samples; the first has every element equal to 1.

    Raises
    ------
    ArithmeticError
        A sampled T(s) is not positive real: no passive network gives that, so
        the admittance or the certificate is wrong.
    """
    net = parse_expression(net) if isinstance(net, str) else net
    return _family_regularity(expression(net), int(samples))


@lru_cache(maxsize=4096)
def _family_regularity(expr: str, samples: int) -> Regularity:
    from isd.synthesis.positive_real import certify
    from isd.synthesis.pr_regular import regular

    net = parse_expression(expr)
    names = symbol_names(net)
    rng = np.random.default_rng(_seed(net))
    for k in range(samples):
        values = {n: 1 if k == 0 else int(round(10 ** rng.uniform(0.0, DECADES)))
                  for n in names}
        coefficients = coefficients_at(net, values)
        # the first sample is certified in full (a check of the admittance); the others
        # only need the regularity decision, with Re T(jω) ≥ 0 still checked
        if k == 0:
            cert = certify(*coefficients)
            reg = cert.regular if cert.positive_real else None
            why = cert.violated
        else:
            reg = regular(*coefficients)
            why = "Re T(jω) ≥ 0"
        if reg is None:
            raise ArithmeticError(f"{expr} at {values}: T(s) is not positive real "
                                  f"({why}); a passive network cannot give that")
        if not reg:
            return Regularity(k + 1, False, values)
    return Regularity(samples, True)


def exact_certificate(net, values: Mapping[str, float], tf_of_netlist):
    """The exact PR certificate of the network at its stored (binary floating-point) values.

    The admittance's coefficients are computed exactly from the values as rationals
    (:func:`coefficients_at`), so a passive network is certified
    whatever rounding its float coefficients would carry.  The stored subcircuit's own
    T(s) (``tf_of_netlist``: numerator and denominator, highest power first, e.g.
    :func:`isd.search.exact_mna.exact_admittance` of its MNA, every stamped double as a
    rational) must match it: compared exactly at s = 10⁻²…10⁴ rad/s on the positive real
    axis, where a PR T(s) is real and positive (no pole or zero), so the one difference
    left is how the subcircuit's text rounds the values (its stamps, e.g. L = 1/k, are
    doubles), of order eps per element.

    Returns
    -------
    certificate, mismatch : Certificate, str or None
        ``mismatch`` says how the subcircuit's T(s) differs (None when it agrees).
    """
    from fractions import Fraction

    from isd.defaults import TF_CHECK_RTOL
    from isd.synthesis.positive_real import certify

    num, den = coefficients_at(net, {k: Fraction(v) for k, v in values.items()})
    cert = certify(num, den)
    stored = [[Fraction(c) for c in part] for part in tf_of_netlist]

    def at(coeffs, x: Fraction) -> Fraction:
        out = Fraction(0)
        for c in coeffs:
            out = out * x + Fraction(c)
        return out

    rel = 0.0
    for k in range(13):
        x = Fraction(10) ** (k // 2 - 2) * (3 if k % 2 else 1)  # 0.01, 0.03, 0.1, … 1e4
        exact_den, stored_den = at(den, x), at(stored[1], x)
        if exact_den == 0 or stored_den == 0:
            return cert, f"the stored subcircuit's T(s) has a pole at s = {float(x):g} rad/s"
        y = at(num, x) / exact_den
        if y == 0:
            return cert, f"the network's T(s) vanishes at s = {float(x):g} rad/s"
        rel = max(rel, abs(float((at(stored[0], x) / stored_den) / y - 1)))
    if not rel <= TF_CHECK_RTOL:
        return cert, f"the stored subcircuit's T(s) differs from the network's by {rel:.2e}"
    return cert, None
