"""Formula 14 mapping, the study's Tables 2–4, and the conditioning of Table 2 → Table 3.

The tables are compared with ``netlists/lib/paper_params.lib`` read here by the
parser (``t2_*``, ``t4_*`` are the printed values), not through isd.synthesis.mechatronic's
loader, so that the loader is checked too.
"""
import json
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from rounding import EPS, modal_rounding_bound, rational_rel_bound, tree_rounding_bound

from circuits import parse_file, parse_string
from isd.synthesis import mechatronic as m
from isd.synthesis import synthesise

ROOT = Path(__file__).resolve().parents[1]
LIB = ROOT / "netlists" / "lib" / "paper_params.lib"
PAPER = {p.name: p.value for p in parse_file(LIB).params}
TABLE2 = {"numerator": tuple(PAPER[f"t2_a{i}"] for i in (2, 1, 0)),
          "denominator": tuple(PAPER[f"t2_b{i}"] for i in (2, 1, 0))}
TABLE4 = {k: PAPER["t4_" + k.lower()] for k in ("R1", "R2", "R3", "L", "C")}


# Fig. 3's network (c11 ∥ [k11 — (c33 ∥ (c22 — b1))]) as a circuit, values from the library
FIG3 = f"""Fig. 3 network of T(s), driven by a unit velocity across its port
.include {LIB}
V1 p 0 dc 0 ac 1
Rc11 p 0 {{1/c11}}
Lk11 p n1 {{1/k11}}
Rc33 n1 0 {{1/c33}}
Rc22 n1 n2 {{1/c22}}
Cb1 n2 0 {{b1}}
.end
"""


def _printed(name: str) -> str:
    """A value of the library exactly as printed there (the paper's digits)."""
    import re
    return re.search(rf"^\.param {name}=(\S+)", LIB.read_text(), re.M).group(1)


def _half_unit(text: str) -> float:
    from decimal import Decimal
    return 0.5 * 10.0 ** Decimal(text).as_tuple().exponent


def test_table3_to_table2():
    """Formula 13's coefficients on Table 3 (a) equal the admittance the simulator gives for
    the Fig. 3 circuit, and (b) round to Table 2 as printed (three significant figures)."""
    from rounding import ac_direct_bound

    from analog.ac import ac
    from analog.mna import assemble

    r = m.table3_to_table2()
    f = np.logspace(-2, 3, 26)
    s = 2j * np.pi * f
    system = assemble(parse_string(FIG3, str(ROOT / "netlists" / "fig3.net")))
    res = ac(system, f, method="direct")
    y = -res["i(v1)"]                       # the current driven into p by the unit velocity
    T = np.polyval(r["numerator"], s) / np.polyval(r["denominator"], s)
    # the direct solve's Skeel bound; each element value twice rounded (1/(1/c)) on the
    # circuit's side and once on Formula 13's (the tree bound, ×4); Horner's on the quadratics
    # and ≤ 8 roundings in each of Formula 13's sums of positive products
    tol = (ac_direct_bound(system, f, res.x)[:, system.branch_row("V1")]
           + 4 * tree_rounding_bound(m.table3_network().tree, s)
           + (rational_rel_bound(r["numerator"], r["denominator"], s) + 8 * EPS) * np.abs(T))
    assert np.all(np.abs(y - T) <= tol), np.max(np.abs(y - T) / tol)
    # Table 2 prints three significant figures: each exact coefficient lies within half a
    # unit of the printed third digit (t2_* as printed in the library)
    for side, names in (("numerator", ("t2_a2", "t2_a1", "t2_a0")),
                        ("denominator", ("t2_b2", "t2_b1", "t2_b0"))):
        for got, name in zip(r[side], names):
            text = _printed(name)
            mant, exp = text.lower().split("e")
            assert abs(got - float(text)) <= _half_unit(mant) * 10.0 ** int(exp), (name, got, text)
    assert r["matches"]


def test_table3_to_table4():
    r = m.table3_to_table4(4055)
    # Table 4 as printed: each value within half a unit of its last printed digit, except
    # R2 (printed 89.92 where 4055/45.09 = 89.9312: one unit of the last digit off)
    for k, v in r["values"].items():
        text = _printed("t4_" + k.lower())
        miss = abs(v - float(text)) - _half_unit(text)
        assert (miss > 0) == (k == "R2"), (k, v, text)
        assert r["digits"][k] == len(text.replace(".", "").lstrip("0"))
    assert 2 * _half_unit("89.92") < r["values"]["R2"] - 89.92 < 4 * _half_unit("89.92")
    assert r["matches"] == {"R1": True, "R2": False, "R3": True, "L": True, "C": True}
    assert m.table3_to_table4() == r                     # default: the library's km


def _sig(x, n):
    return float(f"{x:.{n - 1}e}")


def test_library_derives_table4_by_formula14():
    # the netlists' re1 ... ce are Formula 14 of Table 3, bit for bit, and round to the
    # printed t4_* at the digits printed (R2 excepted, as above)
    km, derived = PAPER["km"], {"R1": "re1", "R2": "re2", "R3": "re3", "L": "le", "C": "ce"}
    assert PAPER["re1"] == km / PAPER["c11"] and PAPER["re2"] == km / PAPER["c22"]
    assert PAPER["re3"] == km / PAPER["c33"] and PAPER["le"] == km / PAPER["k11"]
    assert PAPER["ce"] == PAPER["b1"] / km
    digits = {"R1": 2, "R2": 4, "R3": 5, "L": 2, "C": 2}
    assert {k: _sig(PAPER[v], digits[k]) == TABLE4[k] for k, v in derived.items()} == {
        "R1": True, "R2": False, "R3": True, "L": True, "C": True}
    assert _sig(PAPER["re2"], 3) == _sig(TABLE4["R2"], 3)
    # an override of the mechanical values or km moves the electrical ones
    new = {"c11": 500.0, "c22": 60.0, "c33": 2.5, "k11": 2e4, "b1": 300.0, "km": 3000.0}
    net = parse_file(LIB, params=new)
    assert (net.param("re1"), net.param("re2"), net.param("re3")) == (6.0, 50.0, 1200.0)
    assert (net.param("le"), net.param("ce")) == (0.15, 0.1)


def test_tables_are_read_from_the_library():
    assert m.table2() == TABLE2 and m.table4() == TABLE4
    assert m.table3() == {k: PAPER[k] for k in ("c11", "c22", "c33", "k11", "b1")}
    assert (m.km_study(), m.b0_study()) == (PAPER["km"], PAPER["b0"])
    # the former constants stay available, as the library's values
    assert (m.TABLE2, m.TABLE3, m.TABLE4) == (m.table2(), m.table3(), m.table4())
    assert (m.KM_STUDY, m.B0_STUDY) == (m.km_study(), m.b0_study())
    with pytest.raises(AttributeError):
        m.TABLE5
    # the study's T.json for isd.synth is the same Table 2, b0 and km
    spec = json.loads((ROOT / "netlists" / "study_T.json").read_text())
    assert (tuple(spec["numerator"]), tuple(spec["denominator"])) == (
        TABLE2["numerator"], TABLE2["denominator"])
    assert (spec["b0"], spec["km"]) == (PAPER["b0"], PAPER["km"])


def test_missing_library_value_is_a_clear_error(tmp_path, monkeypatch):
    import netlists
    from circuits import library

    monkeypatch.setattr(netlists, "lib", lambda name: tmp_path / name)
    with pytest.raises(FileNotFoundError, match="paper_params.lib not found"):
        m.km_study()
    (tmp_path / "paper_params.lib").write_text(
        "* partial copy\n.param km=4000 t4_r1=1 t4_r2=2 t4_r3=3 t4_l=4\n")
    assert m.km_study() == 4000.0
    with pytest.raises(library.LibraryError, match="has no '.param t4_c'") as err:
        m.table4()
    assert str(tmp_path / "paper_params.lib") in str(err.value)


def test_electrical_admittance_is_t_over_km_and_back():
    r = synthesise(*TABLE2.values())
    e = m.to_electrical(r.network, 4055)
    from isd.synthesis import round_trip_residual

    y = sp.lambdify(sp.Symbol("s"), e.admittance())(2j)
    T = np.polyval(TABLE2["numerator"], 2j) / np.polyval(TABLE2["denominator"], 2j)
    # e's exact admittance is T/km but for its values' rounding (two per value, km/c of a
    # rounded c: twice the tree bound covers it); both quadratics are evaluated in floats
    horner = rational_rel_bound(*TABLE2.values(), 2j)
    rel = 2 * horner + 2 * tree_rounding_bound(r.network.tree, 2j)[0] / abs(T) + EPS
    assert complex(y) * 4055 == pytest.approx(T, rel=rel)
    # km/(km/v): each value within 3 roundings of the exact one (c → km/c → c), and the
    # residual's coefficients sums of positive products of ≤ 5 values
    assert round_trip_residual(m.to_mechanical(e), *TABLE2.values()) <= 3 * len(r.network) * EPS
    back = m.to_mechanical(e)
    assert back.values() == pytest.approx(r.network.values(), rel=2 * EPS)
    v = r.network.values()
    assert e.values()["R11"] == pytest.approx(4055 / v["c11"]) and e.values()["C1"] == pytest.approx(v["b1"] / 4055)
    assert e.values()["L11"] == pytest.approx(4055 / v["k11"])


def test_table2_to_table3_is_ill_conditioned():
    c = m.conditioning()
    (a2, _, a0), (b2, _, b0) = TABLE2["numerator"], TABLE2["denominator"]
    assert c["c33_from_table2"] == pytest.approx(a0 / b0 - a2 / b2) == pytest.approx(3.4717, rel=1e-4)
    # the float closed form a0/b0 − a2/b2 cancels: its rounding is 2·eps·(|a0/b0| + |a2/b2|)
    # over |c33| (≈ 360·2·eps), against the exact synthesis rounded once
    cancel = (abs(a0 / b0) + abs(a2 / b2)) / abs(c["c33_from_table2"])
    assert c["synthesised"]["c33"] == pytest.approx(c["c33_from_table2"],
                                                    rel=2 * EPS * (cancel + 1))
    lo, hi = c["c33_range"]
    assert lo < 0 < 1.1 < hi      # rounding alone leaves even the sign of c33 open
    assert c["kappa"] > 1000


def test_electrical_netlist_mna():
    from analog.ac import ac
    from circuits import parse_string

    r = synthesise(*TABLE2.values())
    e = m.to_electrical(r.network)
    assert e.km == PAPER["km"]                           # default: the library's km
    b0 = PAPER["b0"]
    f = np.logspace(-1, 2, 31)
    res = ac(parse_string(m.electrical_netlist(e, b0)), f, probes=["i(vseat)"])
    y = res["i(vseat)"]
    s = 2j * np.pi * f
    T = np.polyval(TABLE2["numerator"], s) / np.polyval(TABLE2["denominator"], s)
    # the modal sum's rounding bound (with cond(V) for its eigen-decomposition) plus
    # Horner's and the sum's, ~3e-14 relative
    from circuits import Probe
    assert res.method == "modal"
    tol = (modal_rounding_bound(res.system, f, Probe("i", ("vseat",)), conditioning=True)
           + rational_rel_bound(*TABLE2.values(), s) * np.abs(T)
           + 2 * EPS * (np.abs(T) + b0 * np.abs(s)))
    assert np.all(np.abs(y - (T + b0 * s)) <= tol)


def test_written_motor_is_the_library_block():
    import re

    lib = (ROOT / "netlists" / "lib" / "twoports.lib").read_text()
    block = re.search(r"^\.subckt motor .*?^\.ends motor$", lib, re.M | re.S).group(0)
    e = m.to_electrical(m.table3_network())
    for text in (m.electrical_netlist(e, PAPER["b0"]), m.mechatronic_lib(e, PAPER["b0"])):
        assert text.count(".subckt motor ") == 1 and "\n" + block + "\n" in text
        assert ".include" not in text                    # self-contained


def test_table4_network_from_study_netlist():
    # the Table 3 network through Formula 14 gives Table 4 to its printed precision: within
    # half a unit of each printed last digit (R2, one unit off, is test_table3_to_table4's)
    e = m.to_electrical(m.table3_network(), 4055)
    v = e.values()
    for ours, printed in (("R11", "t4_r1"), ("R33", "t4_r3"), ("L11", "t4_l"), ("C1", "t4_c")):
        text = _printed(printed)
        assert abs(v[ours] - float(text)) <= _half_unit(text), (ours, v[ours], text)
