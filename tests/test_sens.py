"""``.sens``: exact adjoint sensitivities against sympy derivatives of a hand-solved circuit,
central differences of the AC solution, and ngspice 39 (which perturbs)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import sympy as sp

from analog.ac import ac
from analog.ngspice import run
from analog.sens import sens
from circuits import NetlistError, parse_string
from circuits.writer import to_net

DC_DECK = """divider with a current source and a VCVS
V1 in 0 dc 2
R1 in out 1k
R2 out 0 3k
I1 0 out dc 1m
E1 e 0 out 0 4
RE e 0 1k
L1 e f 1m
RF f 0 2k
.sens v(f)
.end
"""

AC_DECK = """ac sensitivity: RLC with a coupled inductor and a VCVS
V1 in 0 dc 1 ac 1 30
R1 in out 1k
C1 out 0 100n
L1 out m 10m
R2 m 0 50
L2 q 0 5m
K1 L1 L2 0.5
R3 q 0 100
E1 e 0 out 0 3
RE e 0 1k
.sens v(e) ac dec 3 100 10k
.end
"""


def test_dc_sensitivities_are_the_derivatives_of_the_solved_circuit():
    """v(f) = 4·(V1/R1 + I1)/(1/R1 + 1/R2) (L1 shorts at DC); sympy differentiates it."""
    V1, R1, R2, I1, k = sp.symbols("V1 R1 R2 I1 k")
    y = k * (V1 / R1 + I1) / (1 / R1 + 1 / R2)
    at = {V1: 2, R1: 1000, R2: 3000, I1: sp.Rational(1, 1000), k: 4}
    res = sens(parse_string(DC_DECK))
    for name, sym in (("v1", V1), ("r1", R1), ("r2", R2), ("i1", I1), ("e1_gain", k)):
        want = float(sp.diff(y, sym).subs(at))
        assert res[name] == pytest.approx(want, rel=1e-12), name
    assert res["re"] == 0 and res["rf"] == 0  # no current flows into the output's load path


def _perturbed(net, name: str, factor: float):
    """The netlist with one element value scaled; a coupling keeps the mutual inductance it
    was built with (ngspice's definition of an inductor's sensitivity)."""
    elements = tuple(dataclasses.replace(e, value=e.value * factor)
                     if e.name.lower() == name else e for e in net.elements)
    return dataclasses.replace(net, elements=elements)


def test_ac_sensitivities_match_central_differences():
    net = parse_string(AC_DECK)
    res = sens(net)
    assert "k1" not in res.names
    for name in ("r1", "c1", "l1", "r2", "l2", "r3", "e1"):
        key = name + "_gain" if name == "e1" else name
        e = next(x for x in net.elements if x.name.lower() == name)
        d = 1e-5
        up = ac(_perturbed(net, name, 1 + d), res.freqs)["v(e)"]
        dn = ac(_perturbed(net, name, 1 - d), res.freqs)["v(e)"]
        fd = (up - dn) / (2 * d * e.value)
        got = res[key]
        # central difference: truncation ~d² = 1e-10 relative, rounding ~eps/d = 2e-11
        assert np.abs(got - fd).max() <= 1e-7 * np.abs(fd).max(), key
    assert np.all(res["v1"] == 0)  # a source's DC value does not move the AC output
    # the output is linear in the only source's phasor: ∂y/∂mag = y/mag (mag = 1 here)
    y = ac(net, res.freqs)["v(e)"]
    np.testing.assert_allclose(res["v1_acmag"], y, rtol=1e-12)


@pytest.mark.ngspice
def test_dc_sensitivities_agree_with_ngspice(ngspice):
    res = sens(parse_string(DC_DECK))
    ref = run(DC_DECK, executable=ngspice).plot("sens")
    for name, value in zip(res.names, res.values):
        want = ref[f"v({name})"][0]
        # ngspice perturbs each parameter by 1e-6 of its value: ~1e-6 relative error
        assert value == pytest.approx(want, rel=2e-6, abs=1e-12), name


@pytest.mark.ngspice
def test_ac_sensitivities_agree_with_ngspice_at_its_first_frequency(ngspice):
    """ngspice 39's AC sensitivities are right at the first point of the sweep only (beyond
    it a resistor's derivative drops to 0); the central-difference test covers the rest."""
    res = sens(parse_string(AC_DECK))
    ref = run(AC_DECK, executable=ngspice).plot("sens")
    np.testing.assert_allclose(ref["frequency"], res.freqs, rtol=1e-12)
    for k, name in enumerate(res.names):
        want = ref[f"v({name})"][0]
        assert abs(res.values[0, k] - want) <= 1e-6 * max(abs(want), 1e-30) + 1e-15, name


def test_sens_cards_are_checked_and_written():
    assert ".sens v(e) ac dec 3 100 10k" in to_net(parse_string(AC_DECK))
    with pytest.raises(NetlistError, match=r"\.sens v\(zz\): no node 'zz'"):
        parse_string("t\nV1 a 0 1\nR1 a 0 1\n.sens v(zz)\n.end\n")
    with pytest.raises(NetlistError, match=r"a DC sweep of \.sens is not supported"):
        parse_string("t\nV1 a 0 1\nR1 a 0 1\n.sens v(a) dc V1 0 1 0.1\n.end\n")
