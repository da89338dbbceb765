"""Enumeration of the reduced series–parallel spring–damper–inerter networks.

Oracles: an independent generating-function count; a closure of all binary
series/parallel combinations; our MNA (AC) on each network's subcircuit; direct
admittance arithmetic; sympy ``cancel``; lcapy.
"""
from __future__ import annotations

import io
import itertools
import math
import random
import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

from analog.ac import ac
from circuits import parse_string
from isd import __version__
from isd.search import (
    DEFAULT_VALUES,
    KINDS,
    admittance,
    combine,
    count,
    element_names,
    element_values,
    expression,
    is_leaf,
    kind_counts,
    networks,
    parse_expression,
    size,
    subckt,
)
from isd.search import symbolic as sym
from isd.search.cli import main

COUNTS = {1: 3, 2: 6, 3: 20, 4: 90, 5: 432, 6: 2202}
FIG3 = "c ∥ (k + (c ∥ (c + b)))"          # c11 ∥ [k11 — (c33 ∥ (c22 — b1))]
FREQS = np.array([0.07, 0.9, 4.0, 33.0, 410.0])   # [Hz]


# --------------------------------------------------------------------------- counting
def _counts_by_generating_function(nmax: int) -> list[int]:
    """Reduced networks of 1 … nmax elements, counted without enumerating.

    By series/parallel duality as many networks have a series root as a parallel
    one, a(n) each for n >= 2.  A series root's children form a multiset of at
    least two parts: leaves, at most one of each kind (generating function
    (1 + x)^3), and parallel-rooted networks, any number of each of the a(m) of
    size m (1/(1 − x^m)^a(m)).  The single-child term a(n) x^n cancels against
    the left side, so a(n) = [x^n] (1 + x)^3 · Π_{2<=m<n} (1 − x^m)^(−a(m)).
    """
    a = [0] * (nmax + 1)
    for n in range(2, nmax + 1):
        poly = [math.comb(3, j) if j <= 3 else 0 for j in range(n + 1)]
        for m in range(2, n):
            factor = [0] * (n + 1)           # (1 − x^m)^(−a) = Σ_j C(a+j−1, j) x^(mj)
            for j in range(n // m + 1):
                factor[m * j] = math.comb(a[m] + j - 1, j)
            poly = [sum(poly[i] * factor[d - i] for i in range(d + 1)) for d in range(n + 1)]
        a[n] = poly[n]
    return [3] + [2 * a[n] for n in range(2, nmax + 1)]


def test_counts_of_networks_up_to_six_elements():
    assert {n: count(n) for n in COUNTS} == COUNTS


def test_generating_function_agrees_with_enumeration_up_to_seven():
    gf = _counts_by_generating_function(8)
    assert gf[:6] == [3, 6, 20, 90, 432, 2202]
    assert [count(n) for n in range(1, 8)] == gf[:7]
    assert gf[7] == 64242


def _reduced(net) -> bool:
    if is_leaf(net):
        return net in KINDS
    kind, children = net
    leaves = [c for c in children if is_leaf(c)]
    return (kind in "SP" and len(children) >= 2 and len(set(leaves)) == len(leaves)
            and all(is_leaf(c) or (c[0] != kind and _reduced(c)) for c in children))


@pytest.mark.parametrize("n", range(1, 7))
def test_networks_are_reduced_distinct_and_canonical(n):
    nets = networks(n)
    assert len(set(nets)) == len(nets) == len({expression(x) for x in nets})
    for net in nets:
        assert size(net) == n and _reduced(net)
        assert parse_expression(expression(net)) == net          # prints one way, reads back
        if not is_leaf(net):                                      # children in canonical order
            assert combine(net[0], list(reversed(net[1]))) == net


def test_binary_closure_finds_exactly_the_enumerated_networks():
    """Every network is a series or parallel connection of two smaller ones."""
    closure = {1: set(KINDS)}
    for n in range(2, 7):
        found = set()
        for i in range(1, n // 2 + 1):
            for a, b in itertools.product(closure[i], closure[n - i]):
                for kind in "SP":
                    try:
                        found.add(combine(kind, [a, b]))
                    except ValueError:                            # same kinds would merge
                        pass
        closure[n] = found
        assert found == set(networks(n)), n


def test_merging_elements_are_rejected():
    with pytest.raises(ValueError, match="not reduced"):
        combine("S", ["k", ("P", ("c", "k")), "k"])
    with pytest.raises(ValueError, match="not reduced"):
        parse_expression("c ∥ (k + b) ∥ c")
    with pytest.raises(ValueError, match="mixed"):
        parse_expression("c + k ∥ b")
    assert combine("P", ["c", combine("P", ["k", "b"])]) == ("P", ("c", "k", "b"))


def test_fig3_network_is_among_the_five_element_networks():
    net = parse_expression("c11 || (k11 - (c33 || (c22 - b1)))")
    assert net in networks(5) and expression(net) == FIG3
    assert element_names(net) == ["c1", "k1", "c2", "c3", "b1"]
    assert kind_counts(net) == (3, 1, 1)


# --------------------------------------------------------------------------- SPICE
def _bench(net, values=None, instance_params: str = "") -> str:
    return ("admittance bench\n" + subckt(net, values=values)
            + "Vs base 0 dc 0 ac 1\nVseat seat 0 dc 0\n"
            + f"Xt base seat TNET {instance_params}\n.end\n")


def test_subcircuit_admittance_equals_tree_admittance_up_to_four_elements():
    s = 2j * np.pi * FREQS
    for n in range(1, 5):
        for net in networks(n):
            res = ac(parse_string(_bench(net)), FREQS, probes=["i(Vs)", "i(Vseat)"])
            y = admittance(net, s)
            for got in (-res["i(Vs)"], res["i(Vseat)"]):         # into p, out of n
                assert np.max(np.abs(got - y) / np.abs(y)) <= 1e-9, expression(net)


def test_subcircuit_text_and_parameter_defaults():
    net = parse_expression(FIG3)
    text = subckt(net)
    assert ".subckt TNET p n params: c1=1k k1=10k c2=1k c3=1k b1=100" in text  # circuits.analogy spelling
    # internal nodes are placed by isd.synthesis.network.from_tree, the one placement
    for card in ("Rc1 p n {1/c1}", "Lk1 p i1 {1/k1}", "Rc2 i1 n {1/c2}",
                 "Rc3 i1 i2 {1/c3}", "Cb1 i2 n {b1}", ".ends TNET"):
        assert card in text.splitlines()
    values = {"c": 633.29, "k1": 16291.0, "c2": 1.1, "c3": 45.09, "b1": 439.0}
    assert element_values(net, values)["c1"] == 633.29
    s = 2j * np.pi * FREQS
    res = ac(parse_string(_bench(net, values)), FREQS, probes=["i(Vseat)"])
    assert np.allclose(res["i(Vseat)"], admittance(net, s, values), rtol=1e-9)
    # an instance overrides a default
    res = ac(parse_string(_bench(net, instance_params="c1=700")), FREQS, probes=["i(Vseat)"])
    assert np.allclose(res["i(Vseat)"], admittance(net, s, {"c1": 700.0}), rtol=1e-9)
    with pytest.raises(ValueError, match="no element 'k2'"):
        subckt(net, values={"k2": 1.0})


def test_long_parameter_lists_are_continued():
    net = networks(7)[-1]
    text = subckt(net, width=60)
    assert all(len(line) <= 60 for line in text.splitlines()[1:] if line.startswith(("+", ".s")))
    res = ac(parse_string(_bench(net)), FREQS[:2], probes=["i(Vseat)"])
    assert np.allclose(res["i(Vseat)"], admittance(net, 2j * np.pi * FREQS[:2]), rtol=1e-9)


# --------------------------------------------------------------------------- symbolic
def _lambdified(net):
    names = sym.symbol_names(net)
    f = sp.lambdify([sp.Symbol("s")] + [sp.Symbol(x) for x in names],
                    sym.symbolic_admittance(net), "numpy")
    return lambda s, vals: f(s, *(vals[x] for x in names))


def test_symbolic_admittance_equals_tree_admittance():
    rng = np.random.default_rng(3)
    s = 2j * np.pi * FREQS
    for n in range(1, 5):
        for net in networks(n):
            vals = {nm: DEFAULT_VALUES[nm[0]] * rng.uniform(0.2, 5) for nm in element_names(net)}
            assert np.allclose(_lambdified(net)(s, vals), admittance(net, s, vals), rtol=1e-10)


def test_symbolic_fraction_is_reduced():
    for n in range(1, 5):
        for net in networks(n):
            num, den = sym.admittance_poly(net)
            assert num.gcd(den) == 1 and den.LC > 0


def _direct_sympy(net):
    """The admittance by plain sympy arithmetic on the tree."""
    names = iter(element_names(net))
    s = sp.Symbol("s")

    def y(node):
        if is_leaf(node):
            x = sp.Symbol(next(names))
            return {"c": x, "k": x / s, "b": x * s}[node]
        parts = [y(c) for c in node[1]]
        return sp.Add(*parts) if node[0] == "P" else 1 / sp.Add(*(1 / p for p in parts))

    return y(net)


@pytest.mark.slow
def test_mcmillan_degree():
    s = sp.Symbol("s")
    for n in range(1, 5):
        for net in networks(n):
            num, den = sp.fraction(sp.cancel(_direct_sympy(net)))
            degree = max(sp.degree(num, s), sp.degree(den, s))
            assert sym.mcmillan_degree(net) == degree <= sym.reactive_count(net), expression(net)
    assert sym.mcmillan_degree(parse_expression(FIG3)) == 2
    # three springs meeting at a node: one spring fewer in the degree
    assert sym.mcmillan_degree(parse_expression("k + (k ∥ (c + k))")) == 2
    deficient = [sum(sym.mcmillan_degree(x) < sym.reactive_count(x) for x in networks(n))
                 for n in range(1, 5)]
    assert deficient == [0, 0, 0, 8]


@pytest.mark.slow
def test_symbolic_admittance_matches_lcapy():
    import lcapy  # a heavy import (~1.5 s)

    rng = random.Random(7)
    sample = [parse_expression(FIG3)] + rng.sample(networks(4), 5) + rng.sample(networks(5), 4)
    for net in sample:
        port = {"p": "1", "n": "0"}
        cards = [line.split() for line in subckt(net).splitlines() if line[:1] in "RLC"]
        text = "\n".join(f"{e} {port.get(a, a)} {port.get(b, b)} {v}" for e, a, b, v in cards)
        y = lcapy.Circuit(text).admittance(1, 0).sympy
        y = y.subs({x: sp.Symbol(x.name) for x in y.free_symbols})
        assert sp.simplify(y - sym.symbolic_admittance(net)) == 0, expression(net)


# --------------------------------------------------------------------------- families
def test_renaming_classes_and_forms():
    # no two networks realise the same function up to renaming of same-kind elements
    for n in range(1, 5):
        assert len(sym.group(networks(n))) == count(n)
    key = sym.family_key(parse_expression("(c + k) ∥ (c + b)"))
    assert key[0] == (2, 1, 1)
    forms = [len(sym.group(networks(n), sym.form_key)) for n in range(1, 5)]
    assert forms == [3, 6, 13, 24]
    a, b = parse_expression("c ∥ (c + k)"), parse_expression("c + (c ∥ k)")
    assert sym.form_key(a) == sym.form_key(b) == ((0, 1), (0, 1), 3)
    assert sym.family_dimension(parse_expression(FIG3)) == 5
    assert sym.family_dimension(parse_expression("(c + k) ∥ (c + k)")) == 4


@pytest.mark.slow
def test_reparameterisation_equivalence():
    falling = [parse_expression(x) for x in ("c ∥ (c + k)", "c + (c ∥ k)")]
    rising = [parse_expression(x) for x in ("c ∥ (c + b)", "c + (c ∥ b)")]
    assert sym.same_family(*falling) and sym.same_family(*rising)
    assert not sym.realises(falling[0], rising[0]) and not sym.realises(rising[1], falling[1])
    classes = sym.reparameterisation_classes(networks(3))
    assert len(classes) == 14
    assert sorted(len(c) for c in classes if len(c) > 1) == [2] * 6


# --------------------------------------------------------------------------- command line
def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    try:
        rc = main(list(argv), out, err)
    except SystemExit as exc:               # argparse: --help, --version, bad arguments
        rc = exc.code
    return rc, out.getvalue(), err.getvalue()


def test_cli_count():
    rc, out, err = _run("--max-elements", "6", "--count")
    assert rc == 0 and not err
    assert out.splitlines() == [f"elements={n} networks={c}" for n, c in COUNTS.items()]


@pytest.mark.slow
@pytest.mark.parametrize("bad", ["0", "-1", "9", "x", "2.5"])
def test_cli_rejects_bad_element_counts(bad):
    proc = subprocess.run([sys.executable, "-m", "isd.search", "--max-elements", bad, "--count"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.startswith("error: ")
    assert "Traceback" not in proc.stderr and not proc.stdout


def test_cli_help_version_and_count_options(capsys):
    assert _run("--help")[0] == 0 and "--max-elements" in capsys.readouterr().out
    assert _run("--version")[0] == 0 and __version__ in capsys.readouterr().out
    rc, out, err = _run("--max-elements", "2", "--count", "--out", "d")
    assert rc == 0 and "ignored with --count/--list" in err and len(out.splitlines()) == 2
    rc, out, err = _run("--max-elements", "2", "--list")
    assert rc == 0 and out.splitlines()[3] == "2\tc + k"
    assert _run("--count")[0] == 2 and _run("--max-elements", "3")[0] == 2
