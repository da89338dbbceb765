"""The lcapy export of every bundled teaching netlist gives our own AC answers.

Oracle: lcapy solves the exported netlist symbolically; we evaluate its
s-domain node voltages and the driving-point impedance at the source port at a
few frequencies and compare with our MNA (≤ 1e-9 relative).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from analog.ac import ac
from circuits import VoltageSource, parse_file
from circuits.writer import to_lcapy

ROOT = Path(__file__).resolve().parents[1] / "netlists"
FILES = {  # file: (output node, source)
    "rc_lowpass.net": ("out", "V1"),
    "rlc_bandpass.net": ("out", "V1"),
    "gyrator_inductor.net": ("top", "V1"),
    "transformer_match.net": ("load", "V1"),
    "mass_spring_damper.net": ("mass", "Vbase"),
}
FREQS = np.array([0.37, 3.3, 47.0, 512.0, 7900.0])


def _lcapy_node(name: str) -> str:
    return name.replace(".", "_")


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(FILES))
def test_lcapy_export_matches_our_ac(name):
    import lcapy  # a runtime dependency, imported here because its import takes ~1.5 s
    import sympy

    net = parse_file(ROOT / name)
    out, src = FILES[name]
    assert out in net.nodes, f"{name}: expected node {out}"
    source = net.element(src)
    assert isinstance(source, VoltageSource)
    ours = ac(net, FREQS)
    cct = lcapy.Circuit(to_lcapy(net))
    s = sympy.Symbol("s")
    v_out = sympy.lambdify(s, cct[_lcapy_node(out)].V(lcapy.s).sympy, "numpy")
    np.testing.assert_allclose(v_out(2j * np.pi * FREQS), ours[f"v({out})"], rtol=1e-9)
    # driving-point impedance at the source port, the source removed; ours is v/(−i(V))
    assert source.nodes[1] == "0"
    plus = _lcapy_node(source.nodes[0])
    z_ours = ours[f"v({source.nodes[0]})"] / -ours[f"i({src})"]
    cct_open = lcapy.Circuit(to_lcapy(net)).remove(_lcapy_element(cct, src))
    z_fun = sympy.lambdify(s, cct_open.impedance(plus, 0).sympy, "numpy")
    np.testing.assert_allclose(z_fun(2j * np.pi * FREQS), z_ours, rtol=1e-9)


def _lcapy_element(cct, name: str) -> str:
    for key in cct.elements:
        if key.lower().replace("_", "") == name.lower().replace("_", "").replace(".", ""):
            return key
    raise KeyError(name)
