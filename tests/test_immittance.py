"""Driving-point immittances (analog.immittance) against closed forms, lcapy and the
catalogue's exact admittances.

Tolerance of the catalogue comparison: 1e-9 relative, per coefficient, after
normalising the denominator to be monic.  The coefficients come from roots (two
backward-stable eigenvalue problems, the port shorted and opened) and one gain,
and a product of left-half-plane roots expands without cancellation, so the
relative error of every coefficient is about eps·Σ κ_i, κ_i the relative
condition number ‖x_i‖‖y_i‖/|y_iᴴx_i|·‖A‖/|λ_i| of each root.  The test computes
that estimate for every sampled network (element values over two decades
around a seat's: small, well-scaled networks) and requires it to stay below
1e-11, which leaves the 1e-9 tolerance a margin of 100 (the errors measured are
about 2e-14).  Spreading element values over six decades raises the estimate,
and the error with it, to about 1e-6.
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg as sla

from analog.errors import AnalysisError, SingularCircuitError
from analog.immittance import admittance, impedance, port_system
from analog.mna import assemble
from analog.statespace import state_space
from circuits import parse_string
from isd.design.networks import classes, network_class

EPS = np.finfo(float).eps
#: Element scales [N·s/m, N/m, kg] around which random values are drawn (two decades).
SCALE = {"damper": 1.0e3, "spring": 1.0e4, "inerter": 1.0e2}


def _net(body: str):
    return parse_string("bench\n" + body.strip() + "\n.end\n")


def _monic(num, den):
    num, den = np.asarray(num, dtype=float), np.asarray(den, dtype=float)
    return num / den[0], den / den[0]


def _rel(a, b) -> float:
    """Largest per-coefficient relative difference (an exact zero must be matched exactly)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a, b)
    scale = np.abs(b)
    if np.any((scale == 0) & (a != 0)):
        return np.inf
    with np.errstate(invalid="ignore"):
        return float(np.nan_to_num(np.abs(a - b) / scale).max())


# --------------------------------------------------------------------------- closed forms
R, L, C = 2.0, 3.0, 5.0
CLOSED = {  # body: (num, den) of Y(s) between p and ground, den monic
    "R1 p 0 2": ([1 / R], [1.0]),
    "L1 p 0 3": ([1 / L], [1.0, 0.0]),
    "C1 p 0 5": ([C, 0.0], [1.0]),  # improper: a capacitor (inerter) across the port
    "R1 p 0 2\nC1 p 0 5": ([C, 1 / R], [1.0]),
    "R1 p a 2\nC1 a 0 5": ([1 / R, 0.0], [1.0, 1 / (R * C)]),
    "R1 p a 2\nL1 a 0 3": ([1 / L], [1.0, R / L]),
    # series R–L–C: Y = (s/L)/(s² + (R/L)s + 1/(LC))
    "R1 p a 2\nL1 a b 3\nC1 b 0 5": ([1 / L, 0.0], [1.0, R / L, 1 / (L * C)]),
    # parallel R ∥ L ∥ C: Y = (C s² + s/R + 1/L)/s
    "R1 p 0 2\nL1 p 0 3\nC1 p 0 5": ([C, 1 / R, 1 / L], [1.0, 0.0]),
    # C ∥ (L — C2): Y = C s + (s/L)/(s² + 1/(L C2)), C2 = 7
    "C1 p 0 5\nL1 p a 3\nC2 a 0 7": ([C, 0.0, C / (L * 7) + 1 / L, 0.0], [1.0, 0.0, 1 / (L * 7)]),
}


@pytest.mark.parametrize("body", sorted(CLOSED))
def test_closed_forms(body):
    num, den = admittance(_net(body), "p")
    want_n, want_d = CLOSED[body]
    assert _rel(num, want_n) <= 1e-13 and _rel(den, want_d) <= 1e-13, (num, den)


def test_floating_port_and_impedance():
    # port p–q, neither grounded; ground joins both sides: R2 to p, C1 to q.
    # Y = 1/(R1 + s L1) + 1/(R2 + 1/(s C1)) = (15s² + 65s + 1)/(165s² + 113s + 2)
    net = _net("R1 p a 2\nL1 a q 3\nC1 q 0 5\nR2 p 0 11")
    num, den = admittance(net, "p", "q")
    wn, wd = _monic([15.0, 65.0, 1.0], [165.0, 113.0, 2.0])
    assert _rel(num, wn) <= 1e-13 and _rel(den, wd) <= 1e-13
    znum, zden = impedance(net, "p", "q")
    wz = _monic([165.0, 113.0, 2.0], [15.0, 65.0, 1.0])
    assert _rel(znum, wz[0]) <= 1e-13 and _rel(zden, wz[1]) <= 1e-13


def test_a_network_without_ground():
    # a two-terminal network alone (no element at node 0): Y = c + k/s of a damper ∥ spring
    text = network_class("ck-parallel").subckt("TNET", {"c1": 700.0, "k1": 2.0e4})
    floating = admittance(_net(text + "Xt a b TNET"), "a", "b")
    grounded = admittance(_net(text + "Xt a 0 TNET"), "a")
    assert _rel(floating[0], [700.0, 2.0e4]) <= 1e-13 and _rel(floating[1], [1.0, 0.0]) == 0
    assert all(_rel(x, y) <= 1e-13 for x, y in zip(floating, grounded))


def test_other_sources_are_zeroed_and_systems_accepted():
    body = "V1 x 0 dc 1 ac 1\nR1 p x 2\nI1 0 p dc 1 ac 1\nC1 p 0 5"
    net = _net(body)
    num, den = admittance(net, "p")
    assert _rel(num, [5.0, 0.5]) <= 1e-13 and _rel(den, [1.0]) <= 1e-13
    n2, d2 = admittance(assemble(net), "p")  # an MnaSystem gives the same
    assert np.array_equal(num, n2) and np.array_equal(den, d2)


def test_open_and_shorted_ports():
    num, den = admittance(_net("R1 p a 2\nR2 b 0 3"), "p")  # nothing returns from p
    assert list(num) == [0.0] and list(den) == [1.0]
    with pytest.raises(ZeroDivisionError):
        impedance(_net("R1 p a 2\nR2 b 0 3"), "p")
    with pytest.raises(SingularCircuitError):
        admittance(_net("V1 p 0 dc 0\nR1 p 0 2"), "p")
    with pytest.raises(AnalysisError):
        admittance(_net("R1 p 0 2"), "p", "p")
    with pytest.raises(KeyError):
        admittance(_net("R1 p 0 2"), "nowhere")
    assert port_system(_net("R1 p 0 2"), "p").branches[-1] == "v_port"


# --------------------------------------------------------------------------- lcapy
LCAPY = {  # name: (netlist body with exact rationals, port p, port n)
    "ladder": ("R1 1 2 3\nL1 2 3 1/2\nC1 3 0 2/7\nR2 2 0 5\nC2 1 0 1/3", "1", "0"),
    "bridge": ("R1 1 2 2\nL1 1 3 3/2\nC1 2 3 1/5\nR2 2 0 7\nL2 3 0 2\nC2 1 0 1/4", "1", "0"),
    "floating": ("R1 1 2 3\nC1 2 3 2\nL1 3 4 5\nR2 4 1 7\nC2 4 0 1/3\nR3 3 0 2", "1", "3"),
}


@pytest.mark.parametrize("name", sorted(LCAPY))
def test_against_lcapy(name):
    import lcapy  # ~1.5 s import: only here
    import sympy

    body, p, n = LCAPY[name]
    Y = lcapy.Circuit(body).admittance(p, n)
    s = lcapy.s.sympy
    want = [[float(c) for c in sympy.Poly(x.sympy, s).all_coeffs()] for x in (Y.N, Y.D)]
    lines = [ln.split() for ln in body.splitlines()]
    ours = "\n".join(" ".join(w[:3] + [repr(float(Fraction(w[3])))]) for w in lines)
    num, den = admittance(_net(ours), p, n)
    wn, wd = _monic(*want)
    assert _rel(num, wn) <= 1e-12 and _rel(den, wd) <= 1e-12, (num, wn, den, wd)


# --------------------------------------------------------------------------- the catalogue
def _condition_estimate(net) -> float:
    """eps·Σ κ_i over the roots of both benches (see the module docstring)."""
    total = 0.0
    for drive in ("voltage", "current"):
        A = state_space(port_system(net, "p", "0", drive)).A
        if not A.shape[0]:
            continue
        lam, vl, vr = sla.eig(A, left=True, right=True)
        norm = np.linalg.norm(A, 2)
        for i, x in enumerate(lam):
            if abs(x) > 1e-12 * norm:  # roots at the origin are set exactly
                total += (np.linalg.norm(vl[:, i]) * np.linalg.norm(vr[:, i])
                          / abs(vl[:, i].conj() @ vr[:, i]) * norm / abs(x))
    return EPS * total


@pytest.mark.slow
def test_every_catalogue_class_at_random_values():
    rng = np.random.default_rng(20240519)
    worst, worst_estimate = 0.0, 0.0
    for cls in classes().values():
        for _ in range(3):
            values = {q.name: SCALE[q.kind] * 10 ** rng.uniform(-1, 1) for q in cls.parameters}
            net = _net(cls.subckt("TNET", values) + "Xt p 0 TNET")
            num, den = admittance(net, "p")
            exact = [[float(c) for c in poly.all_coeffs()]
                     for poly in cls.network(values).admittance_poly()]
            err = max(_rel(a, b) for a, b in zip((num, den), _monic(*exact)))
            estimate = _condition_estimate(net)
            assert err <= 1e-9, (cls.name, values, err)
            assert estimate <= 1e-11, (cls.name, values, estimate)
            worst, worst_estimate = max(worst, err), max(worst_estimate, estimate)
    print(f"catalogue classes: worst coefficient error {worst:.2g}, "
          f"conditioning estimate {worst_estimate:.2g}")


def test_capacitor_with_a_huge_leak_is_not_singular():
    """68 F across the port with a 1e12 Ω leak (time constant 6.8e13 s): Y = 68 s + 1e-12.
    The pencil is regular; a singularity test at an absolute level would call it singular
    once the time scale of the circuit is normalised."""
    from circuits import parse_string

    num, den = admittance(parse_string("leaky C\nC1 a 0 68\nRleak a 0 1e12\n.end\n"), "a")
    assert list(den) == [1.0]
    np.testing.assert_allclose(num, [68.0, 1e-12], rtol=1e-12)
