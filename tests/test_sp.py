"""``.sp``: S-, Y- and Z-parameters of ports, against closed forms and ngspice 39 live."""
from __future__ import annotations

import numpy as np
import pytest

from analog.ngspice import run
from analog.op import op
from analog.sp import sp
from circuits import NetlistError, parse_string
from circuits.writer import to_net

SERIES = """a series resistor between two 50 ohm ports
V1 a 0 dc 0 ac 1 portnum 1 z0 50
V2 b 0 dc 0 ac 1 portnum 2
R1 a b {r}
.sp lin 3 1k 1meg
.end
"""

DECKS = {
    "lc_t_network": """LCL T network between two 50 ohm ports
V1 in 0 dc 0 ac 1 portnum 1 z0 50
V2 out 0 dc 0 ac 1 portnum 2 z0 50
L1 in m 100n
C1 m 0 40p
L2 m out 100n
.sp lin 21 1meg 200meg
.end
""",
    "unequal_z0_three_ports": """three ports of unequal impedance on an RC star
V1 a 0 dc 0 ac 1 portnum 1 z0 50
V2 b 0 dc 0 ac 1 portnum 2 z0 75
V3 c 0 dc 0 ac 1 portnum 3 z0 25
R1 a s 20
R2 b s 30
R3 c s 10
C1 s 0 1n
.sp dec 10 1meg 1g
.end
""",
}


@pytest.mark.parametrize("r", [10.0, 50.0, 1e3])
def test_series_resistor_matches_its_closed_form(r):
    """S11 = R/(R + 2 z0), S21 = 2 z0/(R + 2 z0); Y = [[1, −1], [−1, 1]]/R is singular, so
    there are no Z-parameters (NaN; ngspice 39 crashes with a segmentation fault here)."""
    res = sp(parse_string(SERIES.format(r=r)))
    s11, s21 = r / (r + 100.0), 100.0 / (r + 100.0)
    np.testing.assert_allclose(res.S[:, 0, 0], s11, rtol=1e-12)
    np.testing.assert_allclose(res.S[:, 1, 0], s21, rtol=1e-12)
    np.testing.assert_allclose(res.Y[0], np.array([[1, -1], [-1, 1]]) / r, rtol=1e-12)
    assert np.all(np.isnan(res.Z))


@pytest.mark.ngspice
@pytest.mark.parametrize("name", sorted(DECKS))
def test_parameters_agree_with_ngspice(name, ngspice):
    text = DECKS[name]
    res = sp(parse_string(text))
    plot = run(text, executable=ngspice).plot("sp")
    np.testing.assert_allclose(plot["frequency"], res.freqs, rtol=1e-12)
    for n, v in res.vectors().items():
        want = plot[f"v({n.lower()})"]
        assert np.abs(v - want).max() <= 1e-9 * np.abs(want).max(), n


@pytest.mark.ngspice
def test_a_port_has_its_z0_in_every_analysis(ngspice):
    deck = """port source in .op
V1 in 0 dc 1 portnum 1 z0 50
R1 in 0 150
.op
.end
"""
    assert op(parse_string(deck))["v(in)"] == pytest.approx(0.75, rel=1e-14)
    assert run(deck, executable=ngspice).op["v(in)"][0] == pytest.approx(0.75, rel=1e-12)


def test_ports_are_checked_and_written():
    text = SERIES.format(r=10)
    assert "portnum 2 z0 50" in to_net(parse_string(text))
    with pytest.raises(NetlistError, match=r"\.sp needs ports"):
        parse_string("t\nV1 a 0 ac 1\nR1 a 0 1\n.sp lin 2 1 2\n.end\n")
    with pytest.raises(NetlistError, match=r"numbered 1\.\.2 once each"):
        parse_string("t\nV1 a 0 portnum 1\nV2 b 0 portnum 3\nR1 a b 1\n.sp lin 2 1 2\n.end\n")
    with pytest.raises(NetlistError, match=r"portnum/z0 belong to voltage sources"):
        parse_string("t\nI1 a 0 portnum 1\nR1 a 0 1\n.end\n")
