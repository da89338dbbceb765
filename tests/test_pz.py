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


def _agrees_with_ngspice(text: str, ngspice: str) -> None:
    """Our poles and zeros equal ngspice's, counted with multiplicity, to 1e-9 of the
    largest (ngspice's Muller iteration on the determinant: ~1e-13 on these decks)."""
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


@pytest.mark.ngspice
@pytest.mark.parametrize("name", sorted(DECKS))
def test_poles_and_zeros_agree_with_ngspice(name, ngspice):
    _agrees_with_ngspice(DECKS[name], ngspice)


def test_pz_cards_are_checked_and_written():
    net = parse_string(DECKS["current_input"])
    assert ".pz top 0 m 0 cur pz" in to_net(net)
    with pytest.raises(NetlistError, match=r":3:1: error: \.pz needs"):
        parse_string("t\nR1 a 0 1\n.pz a 0 a\n.end\n")
    with pytest.raises(NetlistError, match=r"\.pz input must be vol or cur"):
        parse_string("t\nR1 a 0 1\n.pz a 0 a 0 volt pz\n.end\n")
    with pytest.raises(NetlistError, match=r"\.pz: no node 'zz'"):
        parse_string("t\nR1 a 0 1\n.pz a 0 zz 0 vol pz\n.end\n")


def series_rl_chain(n: int, r: float, l: float) -> str:
    """One loop of n (R, L) stages: the inductor currents are all one current, so the
    only pole is −R/L and the n − 1 other inductors are an index-2 infinite mode."""
    lines = ["series R-L chain", "V1 in 0 dc 0 ac 1"]
    prev = "in"
    for k in range(1, n + 1):
        lines += [f"R{k} {prev} m{k} {r}", f"L{k} m{k} {'0' if k == n else f'n{k}'} {l}"]
        prev = f"n{k}"
    return "\n".join(lines + [f".pz in 0 m{n} 0 vol pz", ".end"]) + "\n"


def buffered_stages(n: int, r: list[float], element: str, value: float) -> str:
    """n sections (series R or L, then C or R to ground) isolated by unity VCVS buffers:
    H is the product of the sections' first-order transfers."""
    lines = ["buffered sections", "V1 in 0 dc 0 ac 1"]
    prev = "in"
    for k in range(1, n + 1):
        if element == "C":
            lines += [f"R{k} {prev} a{k} {r[k - 1]}", f"C{k} a{k} 0 {value}"]
        else:  # series L, shunt R: pole −R/L
            lines += [f"L{k} {prev} a{k} {value}", f"R{k} a{k} 0 {r[k - 1]}"]
        if k < n:
            lines.append(f"E{k} b{k} 0 a{k} 0 1")
        prev = f"b{k}"
    return "\n".join(lines + [f".pz in 0 a{n} 0 vol pz", ".end"]) + "\n"


@pytest.mark.parametrize("n", range(1, 21))
@pytest.mark.parametrize("r,l", [(1e3, 1e-3), (1e-3, 1e3), (1e-3, 1.0)])
def test_series_rl_chain_has_one_pole_at_minus_r_over_l(n, r, l):
    """H = sL / (R + sL) whatever n: the chain of n stages is one R = nR, L = nL.

    Before the staircase count, (1e-3 Ω, 1 kH) gave a spurious second pole for every n ≥ 2
    (−1.1e10 rad/s at n = 4), (1e-3 Ω, 1 H) for n ≥ 14."""
    res = pz(parse_string(series_rl_chain(n, r, l)))
    np.testing.assert_allclose(res.poles, [-r / l], rtol=1e-12)
    assert len(res.zeros) == 1 and abs(res.zeros[0]) <= 1e-12 * r / l


@pytest.mark.parametrize("n", range(1, 21))
def test_buffered_rl_ladder_poles_are_minus_r_over_l_per_stage(n):
    r = [1e3 * k for k in range(1, n + 1)]
    """Poles −R_k/L exactly; the tolerance is each pole's condition number: the cascade
    x_k' = a_k (x_{k−1} − x_k) with a_k = R_k/L, distinct and equally spaced, has badly
    conditioned eigenvectors (κ ≈ 1e4 at n = 14), whatever method computes them."""
    import scipy.linalg as sla
    res = pz(parse_string(buffered_stages(n, r, "L", 1e-3)))
    a = np.asarray(r) / 1e-3
    cascade = np.diag(-a) + np.diag(a[1:], -1)
    lam, yl, xr = sla.eig(cascade, left=True, right=True)
    kappa = 1.0 / np.abs(np.sum(yl.conj() * xr, axis=0))  # unit-norm left/right vectors
    order = np.argsort(lam.real)
    tol = 64 * n * np.finfo(float).eps * kappa[order] * np.abs(cascade).sum(axis=1).max()
    got = np.sort(res.poles.real)
    # first-order bound (×4: at κ·eps ≈ 1e-9 the second-order terms show at n ≥ 15)
    assert np.all(np.abs(got - np.sort(-a)) <= 4 * np.maximum(tol, 1e-12 * a.max())), (got, -a)
    # their sum is the trace, well conditioned whatever κ
    np.testing.assert_allclose(got.sum(), -a.sum(), rtol=1e-12)
    assert not np.any(res.poles.imag) and len(res.zeros) == 0
    assert list(res.pole_multiplicity) == [1] * n


@pytest.mark.parametrize("n", [2, 3, 5, 12, 20])
@pytest.mark.parametrize("element,r", [("L", 1e3), ("L", 1e5), ("C", 5e4)])
def test_equal_sections_give_one_multiple_pole(n, element, r):
    """n equal buffered sections at −20 rad/s: one root, multiplicity n, exact.

    Rounding splits it by ≈ eps^(1/n) (series L / shunt R at n = 3: 1.1e-8 to 7.8e-8
    relative before; n = 20: a circle of radius 3 rad/s)."""
    value = r / 20 if element == "L" else 1 / (20 * r)
    res = pz(parse_string(buffered_stages(n, [r] * n, element, value)))
    assert res.distinct("poles") == [(res.poles[0], n)]
    np.testing.assert_allclose(res.poles, [-20.0] * n, rtol=1e-12)
    assert list(res.pole_multiplicity) == [n] * n
    d = res.to_dict()
    assert d["pole_multiplicity"] == [n] * n and d["zero_multiplicity"] == []


def test_close_distinct_poles_stay_distinct():
    """Poles 1e-6 apart (relative) are computed to κ·eps ≈ 2e-10 of it: two roots."""
    r = [5e4, 5e4 * (1 + 1e-6)]
    res = pz(parse_string(buffered_stages(2, r, "C", 1e-6)))
    assert list(res.pole_multiplicity) == [1, 1]
    np.testing.assert_allclose(np.sort(res.poles.real), np.sort([-20.0, -20.0 / (1 + 1e-6)]),
                               rtol=1e-9)


def test_zeros_at_the_origin_are_one_root_of_multiplicity_n():
    """Shunt inductors to ground: H ∝ s⁴ at low frequency (four zeros at s = 0)."""
    text = ("shunt R-L ladder\nV1 in 0 ac 1\nR1 in n1 1k\nL1 n1 0 1m\nR2 n1 n2 1k\nL2 n2 0 1m\n"
            "R3 n2 n3 1k\nL3 n3 0 1m\nR4 n3 n4 1k\nL4 n4 0 1m\n.pz in 0 n4 0 vol pz\n.end\n")
    res = pz(parse_string(text))
    assert res.distinct("zeros") == [(0j, 4)] and len(res.poles) == 4


def test_csv_rows_carry_the_multiplicity(tmp_path):
    import csv
    res = pz(parse_string(buffered_stages(3, [1e3] * 3, "L", 50.0)))
    res.to_csv(tmp_path / "pz.csv")
    with open(tmp_path / "pz.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["kind", "re", "im", "multiplicity"]
    assert [r[0] for r in rows[1:]] == ["pole"] * 3 and {r[3] for r in rows[1:]} == {"3"}
    assert {float(r[1]) for r in rows[1:]} == {float(res.poles[0].real)}


LIVE = {
    "series_chain_4": series_rl_chain(4, 1e-3, 1e3),
    "series_chain_7": series_rl_chain(7, 1e-3, 1.0),
    "buffered_rl_5": buffered_stages(5, [1e3, 2e3, 3e3, 4e3, 5e3], "L", 1e-3),
    "triple_rl": buffered_stages(3, [1e3] * 3, "L", 50.0),
    "triple_rc": buffered_stages(3, [5e4] * 3, "C", 1e-6),
    "shunt_rl_4": """shunt R-L ladder
V1 in 0 ac 1
R1 in n1 1k
L1 n1 0 1m
R2 n1 n2 1k
L2 n2 0 1m
R3 n2 n3 1k
L3 n3 0 1m
R4 n3 n4 1k
L4 n4 0 1m
.pz in 0 n4 0 vol pz
.end
""",
}


@pytest.mark.ngspice
@pytest.mark.parametrize("name", sorted(LIVE))
def test_ladders_and_repeated_roots_agree_with_ngspice(name, ngspice):
    _agrees_with_ngspice(LIVE[name], ngspice)


def shunt_rl_cascade(r: list[float], l: float, which: str = "pol") -> str:
    """Shunt R ‖ L stages driven by a current, each the next one's input through a unity
    VCCS (ngspice's tests/polezero/pz2.cir has four, 1e7 to 1e9 Ω on 1 H): the poles are
    −R_k/L, one per stage, and the transimpedance ∝ sⁿ has n zeros at the origin."""
    lines = ["shunt R-L cascade", "I1 1 0 dc 0 ac 1"]
    for k, rk in enumerate(r, 1):
        if k > 1:
            lines.append(f"G{k} {k} 0 {k - 1} 0 1")
        lines += [f"R{k} {k} 0 {rk}", f"L{k} {k} 0 {l}"]
    return "\n".join(lines + [f".pz 1 0 {len(r)} 0 cur {which}", ".end"]) + "\n"


def lead_sections(r: list[float], c: float) -> str:
    """Buffered sections R_k in series, then R_k + C to ground: H_k = (1 + sR_kC) /
    (1 + 2sR_kC), a zero at −1/(R_kC) and a pole at −1/(2R_kC) per section."""
    lines = ["buffered lead sections", "V1 in 0 dc 0 ac 1"]
    prev = "in"
    for k, rk in enumerate(r, 1):
        lines += [f"RA{k} {prev} a{k} {rk}", f"RB{k} a{k} m{k} {rk}", f"C{k} m{k} 0 {c}"]
        if k < len(r):
            lines.append(f"E{k} b{k} 0 a{k} 0 1")
        prev = f"b{k}"
    return "\n".join(lines + [f".pz in 0 a{len(r)} 0 vol pz", ".end"]) + "\n"


@pytest.mark.parametrize("n", [2, 3, 4, 8, 12, 20])
@pytest.mark.parametrize("decades", [6, 10])
def test_stage_values_spread_over_decades_keep_every_pole(n, decades):
    """Stage poles spread over six or ten decades (up to 1e13 rad/s) are each found, to
    1e-12: neighbours at least a factor 2 apart are well conditioned roots of a cascade
    (closer ones lose accuracy as κ·eps grows, whatever the method: see
    :func:`test_buffered_rl_ladder_poles_are_minus_r_over_l_per_stage`).  Before the pencil was
    balanced with its time scale (:func:`analog.statespace.balance_pencil`), the shunt
    cascade kept 1 to 4 of its n poles (pz2.cir: one of four), the index-k infinite
    modes' eps^(1/k) splitting swallowing the stages far from the pencil's unit."""
    r = list(10.0 ** np.linspace(0, decades, n) * 1e3)
    res = pz(parse_string(shunt_rl_cascade(r, 1.0, "pz")))
    np.testing.assert_allclose(np.sort(res.poles.real), np.sort(-np.asarray(r)), rtol=1e-12)
    assert not np.any(res.poles.imag) and list(res.pole_multiplicity) == [1] * n
    assert res.distinct("zeros") == [(0j, n)]
    res = pz(parse_string(lead_sections(r, 1e-6)))
    rc = np.asarray(r) * 1e-6
    np.testing.assert_allclose(np.sort(res.poles.real), np.sort(-0.5 / rc), rtol=1e-12)
    np.testing.assert_allclose(np.sort(res.zeros.real), np.sort(-1.0 / rc), rtol=1e-12)
    assert not np.any(res.zeros.imag) and list(res.zero_multiplicity) == [1] * n


SPREAD = {
    "shunt_cascade_pz2": shunt_rl_cascade([1.019524e9, 8.296965e8, 8.652054e7, 1.060594e7], 1.0),
    "shunt_cascade_6_decades": shunt_rl_cascade([1e3, 3e4, 1e6, 2e7, 1e9], 1e-3),
    "lead_sections_5_decades": lead_sections([1e2, 1e3, 1e4, 1e5, 1e7], 1e-9),
}


@pytest.mark.ngspice
@pytest.mark.parametrize("name", sorted(SPREAD))
def test_spread_stages_agree_with_ngspice(name, ngspice):
    _agrees_with_ngspice(SPREAD[name], ngspice)
