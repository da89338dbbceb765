"""A searched network as a mechatronic inerter: b0 ∥ motor + the Formula 14 R/L/C network,
written by isd.synthesis.mechatronic (the one writer of the device)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from analog.immittance import admittance
from circuits import parse_string
from isd.search.enumerate import (
    element_names,
    expression,
    network,
    networks,
    parse_expression,
    subckt,
)
from isd.search.mechatronic import mechatronic_subckt, row_subckt
from isd.synthesis.mechatronic import mechatronic_lib, to_electrical
from isd.synthesis.network import Leaf, Parallel, Series, from_tree


def _y(text: str, sub: str, s: np.ndarray) -> np.ndarray:
    num, den = admittance(parse_string(f"bench\n{text}\nXd a 0 {sub}\nRleak a 0 1e12\n.end\n"), "a")
    return np.polyval(num, s) / np.polyval(den, s)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_device_admittance_is_b0_s_plus_t(n):
    """Every network of n elements at random values: the mechatronic device's admittance
    (motor as an ideal transformer of ratio √km, mobility analogy) equals b0·s + T(s).  Both
    sides are exact reductions of small, well-scaled circuits (a few states): their rounding
    is far below 1e-9."""
    rng = np.random.default_rng(n)
    s = 2j * np.pi * np.logspace(-2, 3, 40)
    for net in networks(n):
        names = element_names(net)
        scale = {"c": 1e3, "k": 1e4, "b": 1e2}
        values = {m: scale[m[0]] * float(np.exp(rng.uniform(-1, 1))) for m in names}
        tnet = subckt(net, values=values)
        b0 = float(rng.uniform(0, 100))
        got = _y(mechatronic_subckt(network(net, values), b0, 4055.0), "TMECH", s)
        want = _y(tnet, "TNET", s) + b0 * s
        assert np.max(np.abs(got / want - 1)) <= 1e-9, net


def test_device_runs_in_ngspice(ngspice, tmp_path):
    """ngspice 39 on the same device: i(V) of a unit velocity source equals b0·s + T(s)."""
    from analog.ngspice import run

    net = [x for x in networks(3)][5]
    values = {m: {"c": 800.0, "k": 2e4, "b": 150.0}[m[0]] for m in element_names(net)}
    tnet = subckt(net, values=values)
    text = (f"mechatronic device\n{mechatronic_subckt(network(net, values), 30.0, 4055.0)}\n"
            "Va a 0 dc 0 ac 1\nXd a 0 TMECH\n.ac dec 10 0.01 1k\n.print ac i(Va)\n.end\n")
    res = run(text, cwd=tmp_path, executable=ngspice)
    f = np.real(res.ac["frequency"])
    s = 2j * np.pi * f
    want = _y(tnet, "TNET", s) + 30.0 * s
    got = -res.ac["i(va)"]  # i(Va) flows into the source's + terminal: the device draws −i(Va)
    assert np.max(np.abs(got / want - 1)) <= 1e-6


def test_search_device_is_what_synthesis_mechatronic_writes():
    """The search's TMECH of a stored row (no SPICE text re-read: the row has no subckt)
    is, byte for byte, isd.synthesis.mechatronic's writer on the same network built by
    hand as a synthesis tree (c1 ∥ [k1 — (c2 ∥ [c3 — b1])])."""
    v = {"c1": 633.29, "k1": 16291.0, "c2": 1.1, "c3": 45.09, "b1": 439.0}
    tree = Parallel((Leaf("damper", v["c1"], "c1"),
                     Series((Leaf("spring", v["k1"], "k1"),
                             Parallel((Leaf("damper", v["c2"], "c2"),
                                       Series((Leaf("damper", v["c3"], "c3"),
                                               Leaf("inerter", v["b1"], "b1")))))))))
    want = mechatronic_lib(to_electrical(from_tree(tree), 4055.0), 30.0)
    net = parse_expression("c ∥ (k + (c ∥ (c + b)))")
    row = {"network": expression(net), "values": json.dumps({**v, "b0": 30.0}), "b0": 30.0}
    assert row_subckt(row, 4055.0) == want
    assert mechatronic_subckt(network(net, v), 30.0, 4055.0) == want


def test_report_writes_the_synthesis_device(tmp_path):
    """isd.search.report's best_mechatronic.lib text is the synthesis writer's, and its
    admittance check against the stored TNET passes."""
    from isd.search.report import _mechatronic
    from isd.synthesis.mechatronic import km_study

    net = networks(3)[5]
    values = {m: {"c": 800.0, "k": 2e4, "b": 150.0}[m[0]] for m in element_names(net)}
    row = {"network": expression(net), "values": json.dumps({**values, "b0": 12.5}), "b0": 12.5,
           "subckt": subckt(net, values=values)}
    text, rel = _mechatronic(row)
    assert text == mechatronic_lib(to_electrical(network(net, values), km_study()), 12.5)
    assert rel <= 1e-9
