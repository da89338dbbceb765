"""A searched network as a mechatronic inerter: b0 ∥ motor + the Formula 14 R/L/C network."""
from __future__ import annotations

import numpy as np
import pytest

from analog.immittance import admittance
from circuits import parse_string
from isd.search.enumerate import element_names, networks, subckt
from isd.search.mechatronic import mechatronic_subckt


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
        got = _y(mechatronic_subckt(tnet, b0, 4055.0), "TMECH", s)
        want = _y(tnet, "TNET", s) + b0 * s
        assert np.max(np.abs(got / want - 1)) <= 1e-9, net


def test_device_runs_in_ngspice(ngspice, tmp_path):
    """ngspice 39 on the same device: i(V) of a unit velocity source equals b0·s + T(s)."""
    from analog.ngspice import run

    net = [x for x in networks(3)][5]
    values = {m: {"c": 800.0, "k": 2e4, "b": 150.0}[m[0]] for m in element_names(net)}
    tnet = subckt(net, values=values)
    text = (f"mechatronic device\n{mechatronic_subckt(tnet, 30.0, 4055.0)}\n"
            "Va a 0 dc 0 ac 1\nXd a 0 TMECH\n.ac dec 10 0.01 1k\n.print ac i(Va)\n.end\n")
    res = run(text, cwd=tmp_path, executable=ngspice)
    f = np.real(res.ac["frequency"])
    s = 2j * np.pi * f
    want = _y(tnet, "TNET", s) + 30.0 * s
    got = -res.ac["i(va)"]  # i(Va) flows into the source's + terminal: the device draws −i(Va)
    assert np.max(np.abs(got / want - 1)) <= 1e-6
