"""One model of a mechanical network: isd.synthesis builds circuits.analogy's.

Two independent oracles:

* the exact admittance T(jω) of the synthesis *tree* (series–parallel
  composition in ``Fraction`` arithmetic, written out here, evaluated at 50
  digits), against our AC solver on the mobility netlist that
  ``circuits.analogy.MechanicalNetwork`` writes from the network's *elements*;
  the tolerance is the direct solve's rounding bound from the system's
  conditioning (:func:`rounding.ac_direct_bound`, Higham's LU bound);
* the analogy reader: the text ``python -m isd.synth`` writes, read back by
  :func:`circuits.analogy.read_mechanical`, gives the same elements, nodes and
  values (bit for bit), and Formula 14's motor network.
"""
from __future__ import annotations

import json
from fractions import Fraction
from functools import lru_cache
from pathlib import Path

import mpmath
import numpy as np
import pytest
from rounding import ac_direct_bound

from analog.ac import ac
from circuits import parse_file, parse_string
from circuits.analogy import (
    Damper,
    ElectricalElement,
    Inerter,
    MechanicalNetwork,
    MechatronicInerter,
    Spring,
    VelocitySource,
    read_mechanical,
)
from isd.synthesis import FIVE_ELEMENT, FormNotApplicable, Leaf, Parallel, synthesise
from isd.synthesis.cli import main

PAPER = {p.name: p.value for p in parse_file(Path(__file__).resolve().parents[1] / "netlists"
                                             / "lib" / "paper_params.lib").params}
#: Regular biquadratics (exact coefficients, highest power first) and the printed Table 2.
BIQUADRATICS = {
    "a": ((1, 3, 1), (1, 1, 1)),
    "b": ((2, 5, 3), (1, 4, 2)),
    "d": ((4, 10, 3), (1, 3, 1)),
    "e": ((1, 1, 1), (3, 7, 1)),
    "f": ((1, 2, 2), (1, 1, 3)),
    "g": ((1, 5, 1), (3, 7, 1)),
    # Table 2 as printed in lib/paper_params.lib (its decimal texts as exact rationals)
    "table2": tuple(tuple(Fraction(repr(PAPER[f"t2_{x}{i}"])) for i in (2, 1, 0))
                    for x in "ab"),
}
#: The catalogue's five-element forms and the general Foster/Cauer forms.
FORMS = [f.name for f in FIVE_ELEMENT] + ["foster1", "foster2", "cauer1", "cauer2"]
FREQS = np.logspace(-2, 3, 26) * 1.000123  # [Hz], off integer-born poles and zeros
_KIND = {Spring: "spring", Damper: "damper", Inerter: "inerter"}


#: The (biquadratic, form) pairs that realise, declared so that collecting the tests
#: synthesises nothing (the synthesis runs in the tests that need it, once per process);
#: ``test_the_declared_realisations_are_exactly_those_that_apply`` keeps this list true.
PAIRS = (
    ("a", "foster-z-kb"), ("a", "cauer1"), ("a", "cauer2"), ("b", "five-C3"), ("b", "five-C4"),
    ("b", "foster-y-kb"), ("b", "cauer1"), ("d", "five-B1"), ("d", "five-B2"), ("d", "five-C1"),
    ("d", "five-C2"), ("d", "foster-y-bb"), ("d", "foster-z-bb"), ("d", "foster1"),
    ("d", "foster2"), ("d", "cauer1"), ("d", "cauer2"), ("e", "five-D1"), ("e", "five-D2"),
    ("e", "foster-y-kb"), ("e", "cauer2"), ("f", "five-B3"), ("f", "five-B4"), ("f", "cauer2"),
    ("g", "five-A3"), ("g", "five-A4"), ("g", "five-D3"), ("g", "five-D4"), ("g", "foster-y-kk"),
    ("g", "foster-z-kk"), ("g", "foster1"), ("g", "foster2"), ("g", "cauer1"), ("g", "cauer2"),
    ("table2", "five-A1"), ("table2", "five-A2"), ("table2", "foster-y-kb"),
    ("table2", "foster-z-kb"), ("table2", "cauer1"),
)


@lru_cache(maxsize=None)
def realisation(bq: str, form: str):
    """The synthesis of biquadratic ``bq`` by ``form`` (FormNotApplicable if it does not apply)."""
    num, den = BIQUADRATICS[bq]
    return synthesise([Fraction(x) for x in num], [Fraction(x) for x in den], form=form)


@pytest.mark.slow
def test_the_declared_realisations_are_exactly_those_that_apply():
    applies = []
    for bq in BIQUADRATICS:
        for form in FORMS:
            try:
                realisation(bq, form)
            except FormNotApplicable:
                continue
            applies.append((bq, form))
    assert tuple(applies) == PAIRS


def test_the_realisations_cover_every_family():
    forms = {form for _, form in PAIRS}
    for family in ("five-A", "five-B", "five-C", "five-D", "foster-y", "foster-z", "foster1",
                   "foster2", "cauer"):
        assert any(f.startswith(family) for f in forms), family
    assert {f.name for f in FIVE_ELEMENT} <= forms          # all 22 catalogue forms
    assert len(PAIRS) >= 39


# --------------------------------------------------------------------------- oracle 1
def _poly_add(p, q):
    n = max(len(p), len(q))
    p, q = [Fraction(0)] * (n - len(p)) + p, [Fraction(0)] * (n - len(q)) + q
    return [a + b for a, b in zip(p, q)]


def _poly_mul(p, q):
    out = [Fraction(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            out[i + j] += a * b
    return out


def _exact_admittance(tree, value):
    """(num, den) of the tree's admittance, Fraction coefficients highest power first:
    damper c, spring k/s, inerter b·s; parallel adds, series adds impedances."""
    if isinstance(tree, Leaf):
        v = value(tree)
        return {"damper": ([v], [Fraction(1)]), "spring": ([v], [Fraction(1), Fraction(0)]),
                "inerter": ([v, Fraction(0)], [Fraction(1)])}[tree.kind]
    n, d = _exact_admittance(tree.parts[0], value)
    for part in tree.parts[1:]:
        n2, d2 = _exact_admittance(part, value)
        if isinstance(tree, Parallel):
            n, d = _poly_add(_poly_mul(n, d2), _poly_mul(n2, d)), _poly_mul(d, d2)
        else:  # Y = Y1·Y2/(Y1 + Y2)
            n, d = _poly_mul(n, n2), _poly_add(_poly_mul(d, n2), _poly_mul(d2, n))
    return n, d


def _circuit_values(netlist) -> dict[str, Fraction]:
    """Mechanical value of each element, exactly, from the circuit the solver sees:
    c = 1/R, k = 1/L, b = C (the parsed doubles as rationals)."""
    out = {}
    for e in netlist.elements:
        letter, name = e.name[0].upper(), e.name[1:].lower()
        if letter in "RLC":
            x = Fraction(e.value)
            out[name] = x if letter == "C" else 1 / x
    return out


@pytest.mark.parametrize("bq, form", PAIRS, ids=[f"{b}-{f}" for b, f in PAIRS])
def test_mobility_netlist_of_the_mechanical_network_is_the_trees_exact_admittance(bq, form):
    net = realisation(bq, form).network
    mech = net.to_mechanical()
    assert isinstance(mech, MechanicalNetwork)
    assert [(_KIND[type(e)], e.name, e.nodes, e.value) for e in mech.elements] == [
        (e.kind, e.name, e.nodes, e.value) for e in net.elements]
    # port p driven at 1 m/s, port n held: the force into the hold is T(jω)·1
    bench = mech.add(VelocitySource("drive", net.p, ac=1.0), VelocitySource("hold", net.n))
    netlist = bench.to_netlist(outputs=["i(vhold)"])
    values = _circuit_values(netlist)
    assert set(values) == {e.name for e in net.elements}
    num, den = _exact_admittance(net.tree, lambda lf: values[lf.name])
    # direct LU at each frequency: its backward-error bound (Higham) holds for any
    # network; the modal path's bound does not cover its state-space reduction
    res = ac(netlist, FREQS, method="direct")
    with mpmath.workdps(50):
        exact = np.array([complex(mpmath.polyval([mpmath.mpf(c.numerator) / c.denominator
                                                  for c in num], s)
                                  / mpmath.polyval([mpmath.mpf(c.numerator) / c.denominator
                                                    for c in den], s))
                          for s in (mpmath.mpc(0, w) for w in 2.0 * np.pi * FREQS)])
    tol = ac_direct_bound(res.system, FREQS, res.x)[:, res.system.branch_row("Vhold")]
    # + the final rounding of the exact value to a double
    tol = tol + np.finfo(float).eps * np.abs(exact)
    err = np.abs(res["i(vhold)"] - exact)
    assert np.all(err <= tol), (bq, form, float(np.max(err / np.abs(exact))))


# --------------------------------------------------------------------------- oracle 2
@pytest.fixture(scope="module")
def synth_dir(tmp_path_factory):
    spec = {"name": "rt", "numerator": [4, 10, 3], "denominator": [1, 3, 1], "km": 4055,
            "b0": 87.93}
    d = tmp_path_factory.mktemp("rt")
    (d / "T.json").write_text(json.dumps(spec))
    assert main([str(d / "T.json"), "-o", str(d / "out")]) == 0
    return d / "out", synthesise([4, 10, 3], [1, 3, 1]).network


def _bench_name(node: str, p: str, n: str) -> str:
    return {p: "base", n: "seat"}.get(node, "m_" + node)


@pytest.mark.slow
def test_written_mechanical_net_reads_back_as_the_same_elements(synth_dir):
    out, net = synth_dir
    reading = read_mechanical(parse_file(out / "mechanical.net"))
    got = {e.name: e for e in reading.network.elements}
    assert got.pop("base") == VelocitySource("base", "base", dc=0.0, ac=1.0)
    assert got.pop("seat") == VelocitySource("seat", "seat", dc=0.0)
    assert len(got) == len(net) == 5
    for e in net.elements:
        back = got[e.name]
        assert type(back) is type(e) and back.value == e.value          # bit for bit
        assert back.nodes == tuple(_bench_name(x, net.p, net.n) for x in e.nodes)


@pytest.mark.slow
def test_written_network_lib_reads_back_as_the_same_elements(synth_dir):
    out, net = synth_dir
    deck = ("T\n" + (out / "network.lib").read_text()
            + "Vd a 0 ac 1\nVh b 0 dc 0\nXt a b TNET\n.end\n")
    got = {e.name: e for e in read_mechanical(parse_string(deck)).network.elements}
    ports = {net.p: "a", net.n: "b"}
    for e in net.elements:
        back = got["xt." + e.name]
        assert type(back) is type(e) and back.value == e.value
        assert back.nodes == tuple(ports.get(x, "xt." + x) for x in e.nodes)


@pytest.mark.slow
def test_written_electrical_net_reads_back_as_formula_14(synth_dir):
    out, net = synth_dir
    reading = read_mechanical(parse_file(out / "electrical.net"))
    (motor,) = [e for e in reading.network.elements if isinstance(e, MechatronicInerter)]
    assert (motor.nodes, motor.km, motor.inertance, motor.terminals) == (
        ("base", "seat"), 4055.0, 87.93, ("e", "0"))
    letter = {Damper: "R", Spring: "L", Inerter: "C"}
    ren = {net.p: "e", net.n: "0"}
    want = {ElectricalElement(letter[type(e)], e.name[1:], *(ren.get(x, "e_" + x)
                                                            for x in e.nodes),
                              e.value / 4055 if isinstance(e, Inerter) else 4055 / e.value)
            for e in net.elements}
    assert set(motor.network) == want
    data = json.loads((out / "synthesis.json").read_text())
    assert {x["name"] for x in data["electrical"]} == {x.card_name for x in want}
