"""``.pz``: poles and zeros [rad/s] against hand-solved transfer functions and ngspice 39."""
from __future__ import annotations

import numpy as np
import pytest

from analog.ngspice import run
from analog.pz import pz
from circuits import NetlistError, parse_string
from circuits.writer import to_net

TWIN_T = """balanced twin-T notch: zeros at ±j/(RC) whatever the load
V1 in 0 dc 0 ac 1
R1 in a 10k
R2 a out 10k
C3 a 0 2n
C1 in b 1n
C2 b out 1n
R3 b 0 5k
RL out 0 {load}
.pz in 0 out 0 vol {which}
.end
"""

SERIES_RLC = """series RLC band-pass, output across R
V1 in 0 ac 1
L1 in m 10m
C1 m out 1u
R1 out 0 {r}
.pz in 0 out 0 vol pz
.end
"""

DECKS = {
    "ladder": """RC and RLC ladder
V1 in 0 dc 0 ac 1
R1 in out 1k
C1 out 0 100n
R2 out m 1k
L1 m q 10m
C2 q 0 1u
.pz in 0 q 0 vol pz
.end
""",
    "sallen_key": """Sallen-Key low-pass on a VCVS of gain 2
V1 in 0 ac 1
R1 in a 10k
R2 a b 10k
C1 a out 10n
C2 b 0 10n
E1 out 0 b 0 2
.pz in 0 out 0 vol pz
.end
""",
    "current_input": """transimpedance of an RLC tank driven by a current
I1 0 top ac 1
R1 top 0 1k
L1 top m 1m
R2 m 0 5
C1 top 0 1u
.pz top 0 m 0 cur pz
.end
""",
    "added_port_source": """input port with no source of the deck: a 0 V source is added
V1 in 0 ac 1
R1 in a 1k
C1 a 0 1u
R2 a b 2k
C2 b 0 1u
.pz a 0 b 0 vol pz
.end
""",
}


def as_set(z: np.ndarray) -> np.ndarray:
    return np.asarray(sorted(np.asarray(z, dtype=complex), key=lambda c: (round(c.real, 3), c.imag)))


@pytest.mark.parametrize("load", ["1meg", "3k"])
def test_twin_t_zeros_are_on_the_axis_at_one_over_rc(load):
    res = pz(parse_string(TWIN_T.format(load=load, which="zer")))
    notch = res.zeros[np.abs(res.zeros.imag) > 0]
    assert len(notch) == 2
    np.testing.assert_allclose(np.sort(notch.imag), [-1e5, 1e5], rtol=1e-12)
    assert np.abs(notch.real).max() <= 1e-9 * 1e5
    assert len(res.poles) == 0  # "zer" asks for zeros only


@pytest.mark.parametrize("r", [10.0, 100.0, 1000.0])
def test_series_rlc_matches_its_transfer_function(r):
    """H = sRC / (LC s² + RC s + 1): a zero at 0, poles at the quadratic's roots."""
    L, C = 10e-3, 1e-6
    res = pz(parse_string(SERIES_RLC.format(r=r)))
    want = np.roots([L * C, r * C, 1.0])
    np.testing.assert_allclose(as_set(res.poles), as_set(want), rtol=1e-12)
    assert len(res.zeros) == 1 and abs(res.zeros[0]) <= 1e-9 * abs(want).max()


@pytest.mark.ngspice
@pytest.mark.parametrize("name", sorted(DECKS))
def test_poles_and_zeros_agree_with_ngspice(name, ngspice):
    text = DECKS[name]
    res = pz(parse_string(text))
    plot = run(text, executable=ngspice).plot("pz")
    theirs = {"pole": [], "zero": []}
    for key, v in plot.vectors.items():
        theirs["pole" if "pole" in key else "zero"].append(complex(v[0]))
    for kind, ours in (("pole", res.poles), ("zero", res.zeros)):
        want = np.asarray(theirs[kind], dtype=complex)
        assert len(ours) == len(want), (kind, ours, want)
        if len(want):
            scale = np.abs(want).max()
            np.testing.assert_allclose(as_set(ours), as_set(want), rtol=0, atol=1e-9 * scale)


def test_pz_cards_are_checked_and_written():
    net = parse_string(DECKS["current_input"])
    assert ".pz top 0 m 0 cur pz" in to_net(net)
    with pytest.raises(NetlistError, match=r":3:1: error: \.pz needs"):
        parse_string("t\nR1 a 0 1\n.pz a 0 a\n.end\n")
    with pytest.raises(NetlistError, match=r"\.pz input must be vol or cur"):
        parse_string("t\nR1 a 0 1\n.pz a 0 a 0 volt pz\n.end\n")
    with pytest.raises(NetlistError, match=r"\.pz: no node 'zz'"):
        parse_string("t\nR1 a 0 1\n.pz a 0 zz 0 vol pz\n.end\n")
