"""Constructs of real-world ngspice decks, one deck each, against ngspice 39 live.

The decks are written here (none is copied from a public project); each uses one construct
that public linear decks use and that ngspice 39 accepts: bare parameter names as values,
``dc=``/``ac=`` source keywords, resistor instance parameters, parenthesised node groups,
``K = 0``, nested ``.subckt``, ``.global``, ``.plot`` as an output card, and the output
cards ngspice accepts without effect here (``.probe``, ``.meas``, ``.print`` without an
analysis, an output naming a missing node).
"""
from __future__ import annotations

import numpy as np
import pytest

from analog.ac import ac
from analog.ngspice import run
from analog.noise import noise
from analog.op import op
from circuits import parse_string

DECKS = {
    "bare_parameter_names": """bare parameter names as values
.param rval=2k vdd=3 gain=4
V1 in 0 dc vdd ac 1
R1 in out rval
R2 out 0 1k
E1 e 0 out 0 gain
RE e 0 1k
V2 p 0 PULSE(0 vdd 1m 1u 1u 1m 2m)
RP p 0 1k
""",
    "keyword_source_values": """dc= and ac= source keywords
V1 in 0 dc=2 ac=1
I1 0 out dc=1m ac=0.5m
R1 in out 1k
R2 out 0 3k
""",
    "resistor_instance_parameters": """resistor ac=, m=, tc1=, tc2=, dtemp=, noisy=
V1 in 0 dc 1 ac 1
R1 in out 1k
R2 out 0 1k ac=3k tc1=0.001 tc2=1e-5 dtemp=5 m=2
R3 out 0 10k noisy=0
R4 out 0 20k tc1=-0.002 dtemp=-10
""",
    "parenthesised_node_groups": """E and G with parenthesised node groups
V1 in 0 dc 1 ac 1
R1 in 0 1k
E1 (e 0) (in 0) 10
RE e 0 1k
G1 (g 0) (e 0) 1m
RG g 0 2k
""",
    "zero_coupling": """K = 0 leaves the inductors uncoupled
V1 in 0 dc 0 ac 1
R1 in a 10
L1 a 0 1m
V2 in2 0 dc 0 ac 1
R2 in2 b 10
L2 b 0 4m
K1 L1 L2 0
""",
    "nested_subckt": """a subcircuit defined inside another
.subckt stage in out
.subckt leg a b
R1 a b 1k
C1 b 0 100n
.ends leg
X1 in mid leg
X2 mid out leg
.ends stage
V1 in 0 dc 1 ac 1
X1 in out stage
R9 out 0 10k
""",
    "global_net": """.global names a net shared by every subcircuit
.global vcc
.subckt bias out
R1 vcc out 10k
R2 out 0 10k
.ends bias
VCC vcc 0 dc 5 ac 1
X1 b1 bias
X2 b2 bias
R3 b1 b2 1k
""",
    "nested_subckt_scopes": """two parents, each with its own nested 'leg'
.subckt one a
.subckt leg p
R1 p 0 4k
.ends leg
X1 a leg
R1 a 0 4k
.ends one
.subckt two a
.subckt leg p
R1 p 0 2k
.ends leg
X1 a leg
R1 a 0 2k
.ends two
V1 in 0 dc 1 ac 1
R1 in b1 1k
R2 in b2 1k
X1 b1 one
X2 b2 two
""",
    "negative_coupling": """a negative coupling coefficient reverses the dot convention
V1 in 0 dc 0 ac 1
R1 in a 10
L1 a 0 1m
R2 b 0 10
L2 b 0 4m
K1 L1 L2 -0.7
""",
}

OUTPUTS = {
    "bare_parameter_names": ["v(out)", "v(e)"],
    "keyword_source_values": ["v(out)"],
    "resistor_instance_parameters": ["v(out)"],
    "parenthesised_node_groups": ["v(e)", "v(g)"],
    "zero_coupling": ["v(a)", "v(b)"],
    "nested_subckt": ["v(out)", "v(x1.mid)"],
    "global_net": ["v(b1)", "v(b2)"],
    "negative_coupling": ["v(a)", "v(b)"],
    "nested_subckt_scopes": ["v(b1)", "v(b2)"],
}


def deck(name: str) -> str:
    outs = " ".join(OUTPUTS[name])
    return (DECKS[name] + f".op\n.ac dec 5 10 100k\n.noise v({OUTPUTS[name][0][2:-1]}) "
            f"{'V1' if 'V1 ' in DECKS[name] else 'VCC'} dec 5 10 100k\n.print ac {outs}\n"
            ".print noise all\n.save all\n.end\n")


@pytest.mark.ngspice
@pytest.mark.parametrize("name", sorted(DECKS))
def test_deck_agrees_with_ngspice(name, ngspice):
    text = deck(name)
    net = parse_string(text)
    ref = run(text, executable=ngspice)
    a = ac(net)
    assert np.allclose(a.freqs, ref.ac["frequency"], rtol=1e-12, atol=0)
    for p in OUTPUTS[name]:
        want = ref.ac[p]
        assert np.abs(a[p] - want).max() <= 1e-9 * np.abs(want).max(), p
        assert op(net)[p] == pytest.approx(ref.op[p][0], rel=1e-9, abs=1e-15), p
    # ngspice's Boltzmann constant is 1.38064852e-23 against the exact 1.380649e-23:
    # spectral densities differ by √(1 + 3.5e-7)
    np.testing.assert_allclose(noise(net).onoise, ref.noise["onoise_spectrum"], rtol=1e-6)


def test_plot_is_an_output_card_and_accepted_cards_warn():
    net = parse_string("""output cards
V1 in 0 dc 1 ac 1
R1 in out 1k
C1 out 0 1u
.plot ac vdb(out)
.probe v(out)
.meas ac fc when vdb(out)=-3
.print v(out)
.print ac v(out) v(nowhere)
.ac dec 5 10 10k
.end
""")
    outputs = [p.text for spec in net.prints for p in spec.outputs]
    assert outputs == ["vdb(out)"]  # ngspice 39 prints nothing of a line with a missing node
    messages = [w.message for w in net.warnings]
    assert any(".probe is accepted and ignored" in m for m in messages)
    assert not any(".meas" in m for m in messages)  # evaluated now (tests/test_measure.py)
    assert [m.name for m in net.measures] == ["fc"]
    assert any(".print without an analysis type" in m for m in messages)
    assert any("no node 'nowhere'" in m and "the card is ignored" in m for m in messages)
    lines = {w.message.split()[0]: w.loc.line for w in net.warnings}
    assert lines[".probe"] == 6


def test_written_decks_keep_the_resistor_parameters():
    from circuits.writer import to_net
    net = parse_string(deck("resistor_instance_parameters"))
    again = parse_string(to_net(net))
    r2 = [e for e in again.elements if e.name == "R2"][0]
    assert (r2.ac, r2.m, r2.tc1, r2.tc2, r2.dtemp) == (3e3, 2.0, 1e-3, 1e-5, 5.0)
    r3 = [e for e in again.elements if e.name == "R3"][0]
    assert r3.noisy is False


def test_lines_ngspice_reads_leniently():
    """'%' comment lines, a .control block left open, .print pz all, and |k| > 1: ngspice
    39 warns and runs each; so do we, with a warning where ngspice warns."""
    net = parse_string("""lenient lines
% a comment in another simulator's style
V1 in 0 dc 0 ac 1
R1 in out 1k
C1 out 0 1n
L1 out 0 1m
L2 x 0 1m
R2 x 0 1k
K1 L1 L2 1.005
.pz in 0 out 0 vol pz
.print pz all
.control
run
""")
    messages = " | ".join(w.message for w in net.warnings)
    assert "'%' is taken as a comment" in messages
    assert "not closed by .endc" in messages
    assert "|k| > 1" in messages
    assert [a.kind for a in net.analyses] == ["pz"] and not net.prints


@pytest.mark.ngspice
def test_nested_definitions_stay_local_and_are_written_nested(ngspice):
    """ngspice keeps a nested .subckt local to its parent; so do we, and the written deck
    nests it again, so ngspice reads our output the same way."""
    from circuits.writer import to_net, to_ngspice
    net = parse_string(deck("nested_subckt_scopes"))
    assert op(net)["v(b1)"] == pytest.approx(2 / 3, rel=1e-14)   # 1k over 4k || 4k
    assert op(net)["v(b2)"] == pytest.approx(0.5, rel=1e-14)     # 1k over 2k || 2k
    again = parse_string(to_net(net))
    assert op(again)["v(b1)"] == op(net)["v(b1)"] and op(again)["v(b2)"] == op(net)["v(b2)"]
    ref = run(to_ngspice(net), executable=ngspice).op
    assert ref["v(b2)"][0] == pytest.approx(0.5, rel=1e-12)
