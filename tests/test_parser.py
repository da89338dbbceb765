"""The netlist front end: every supported feature, with the parsed values checked.

Expected values are written independently (SI numbers computed by hand or with
``math``), never read back from the parser.
"""
import math
import re
import subprocess
from pathlib import Path

import pytest
from rounding import EPS, NGSPICE_PRINT

from circuits import (
    CCCS,
    CCVS,
    VCCS,
    VCVS,
    AcSpec,
    Capacitor,
    CurrentSource,
    Inductor,
    Mutual,
    NetlistError,
    NoiseSpec,
    OpSpec,
    PrintSpec,
    Probe,
    Pulse,
    Pwl,
    Resistor,
    Sin,
    TranSpec,
    TrNoise,
    VoltageSource,
    parse_file,
    parse_string,
)

DATA = Path(__file__).resolve().parent / "data"
LIB = Path(__file__).resolve().parent.parent / "netlists" / "lib" / "twoports.lib"


def net(body: str, title: str = "test circuit", **kw):
    return parse_string(f"{title}\n{body}", **kw)


def warning_texts(n) -> list[str]:
    return [w.message for w in n.warnings]


# --------------------------------------------------------------------------- title
def test_first_line_is_the_title_and_not_parsed():
    n = parse_string("RC low-pass filter\nR1 in out 1k\nC1 out 0 1u\n")
    assert n.title == "RC low-pass filter"
    assert [e.name for e in n.elements] == ["R1", "C1"]
    assert n.warnings == ()


@pytest.mark.parametrize("first", ["R1 a 0 1k", "V1 in 0 DC 1", "C2 a b {c}", ".param x=1",
                                   "X1 a b sub", "E1 a 0 b 0 2", ".ac dec 10 1 1k"])
def test_title_that_looks_like_a_card_is_warned_about(first):
    n = parse_string(f"{first}\nR9 a 0 1\n")
    assert n.title == first
    assert [e.name for e in n.elements] == ["R9"]  # the first line is still not parsed
    (w,) = n.warnings
    assert w.loc.line == 1 and w.loc.col == 1
    assert "title" in w.message and "add a title line" in w.message


@pytest.mark.parametrize("title", ["Low pass filter", "Inerter seat suspension model",
                                   "Very simple circuit", "RC filter with 3 poles",
                                   "Quarter car, ISD", "...and more", "X marks the spot"])
def test_ordinary_titles_are_not_warned_about(title):
    assert net("R1 a 0 1", title=title).warnings == ()


def test_title_card_overrides_and_keeps_spelling():
    n = net(".title Seat  (ISD) model ; comment\nR1 a 0 1\n")
    assert n.title == "Seat  (ISD) model"


def test_empty_text_is_a_netlist_with_a_warning():
    n = parse_string("")
    assert n.title == "" and n.elements == ()
    assert any("no elements" in m for m in warning_texts(n))


# --------------------------------------------------------------------------- lines
def test_comments():
    n = net("""* full-line comment
   * indented comment
R1 a b 1k ; semicolon comment
R2 b c 2k $ dollar comment
R3 c 0 3k;tight
R4 c d$e 4k
""")
    assert [(e.name, e.nodes, e.value) for e in n.elements] == [
        ("R1", ("a", "b"), 1e3), ("R2", ("b", "c"), 2e3), ("R3", ("c", "0"), 3e3),
        ("R4", ("c", "d$e"), 4e3)]  # '$' inside a word is not a comment


def test_continuation_lines():
    n = net("""V1 in 0
+ DC 2
* a comment between continuation lines is allowed
+ AC 1
+ 45
R1 in
+ 0
+ 10k
""")
    v = n.element("V1")
    assert (v.dc, v.ac_mag, v.ac_phase) == (2.0, 1.0, 45.0)
    r = n.element("R1")
    assert r.nodes == ("in", "0") and r.value == 1e4
    assert r.loc.line == 7  # an element's location is where its card starts


def test_blank_lines_tabs_and_crlf():
    n = parse_string("title\r\n\r\nR1\ta\t0\t1k\r\n   \r\nC1 a 0 1u\r\n")
    assert [(e.name, e.loc.line) for e in n.elements] == [("R1", 3), ("C1", 5)]


def test_form_feed_does_not_shift_line_numbers():
    n = parse_string("title\nR1 a 0 1k \x0c\nC1 a 0 1u\n")
    assert n.element("C1").loc.line == 3


def test_end_is_read_past_as_ngspice_39_does():
    """ngspice 39 turns the true .end into a comment and reads on (inpcom.c; checked live in
    tests/test_conformance_decks.py): a card after it is part of the circuit."""
    n = net("R1 a 0 1\n.END\nR2 a 0 2\n.end\n")
    assert [e.name for e in n.elements] == ["R1", "R2"]


def test_control_block_is_skipped_with_a_warning():
    n = net("R1 a 0 1\n.control\nrun\nplot v(a)\n.endc\nR2 a 0 2\n")
    assert [e.name for e in n.elements] == ["R1", "R2"]
    (w,) = n.warnings
    assert w.loc.line == 3 and ".control" in w.message


# --------------------------------------------------------------------------- names
def test_case_insensitive_names_nodes_and_ground():
    n = net("r1 IN Out 1K\nC1 out GND 1U\nL1 Out gnd 1M\nR2 in 0 1meg\n")
    assert n.element("R1") is n.element("r1")
    assert "R1" in n and "c1" in n and "nope" not in n
    assert n.element("R1").name == "r1"  # the spelling of the file is kept
    assert n.element("r1").nodes == ("in", "out")
    assert n.element("C1").nodes == ("out", "0")
    assert n.element("L1").nodes == ("out", "0")
    assert n.element("L1").value == 1e-3
    assert n.nodes == ("in", "out")
    assert any("milli" in m for m in warning_texts(n))  # 1M


def test_netlist_counts_and_iteration():
    n = net("R1 a 0 1\nR2 a 0 2\nC1 a 0 1\n")
    assert len(n) == 3 and [e.name for e in n] == ["R1", "R2", "C1"]
    assert n.counts() == {"Resistor": 2, "Capacitor": 1}


# --------------------------------------------------------------------------- values
def test_passive_elements():
    n = net("R1 a b 15k\nL1 b c 66.7u ic=2m\nC1 c 0 10uF IC = 1.5\nC2 c 0 {2*3}p\n"
            .replace("{2*3}p", "6p"))
    r, l, c1, c2 = n.elements
    assert isinstance(r, Resistor) and (r.nodes, r.value, r.expr) == (("a", "b"), 15e3, None)
    assert isinstance(l, Inductor) and (l.value, l.ic) == (66.7e-6, 2e-3)
    assert isinstance(c1, Capacitor) and (c1.value, c1.ic) == (10e-6, 1.5)
    assert c2.value == 6e-12 and c2.ic is None


def test_mil_is_a_length_in_element_values():
    """Outside braces 'mil' is 25.4e-6 as in ngspice; inside it is an error (test_parser_errors)."""
    assert net("R1 a 0 2.5mil\n").element("R1").value == 63.5e-6


def test_element_values_from_expressions():
    n = net(".param k=15k m=80\nLk a b {1/k}\nCm b 0 {m}\nR1 a 0 '2*m'\n")
    assert n.element("Lk").value == 1 / 15e3
    assert n.element("Lk").expr == "1/k"
    assert n.element("Cm").value == 80.0
    assert n.element("R1").value == 160.0


def test_params():
    n = net("""
.param m=80 k=15k
.param c={2*sqrt(k*m)*0.3}   zeta = 0.3
.param wn = {sqrt(k/m)} fn={wn/(2*pi)}
.param late={early*2}
.param early=5
.param spaced = 2 * 3
.param Upper=1 b=upper+1
R1 a 0 {c}
""")
    assert n.param("m") == 80.0 and n.param("K") == 15e3
    assert n.param("c") == 2 * math.sqrt(15e3 * 80) * 0.3
    assert n.param("zeta") == 0.3
    assert n.param("fn") == math.sqrt(15e3 / 80) / (2 * math.pi)
    assert n.param("late") == 10.0  # defined before its dependency
    assert n.param("spaced") == 6.0
    assert n.param("b") == 2.0
    assert n.element("R1").value == 2 * math.sqrt(15e3 * 80) * 0.3
    assert [p.name for p in n.params][:3] == ["m", "k", "c"]
    assert dict((p.name, p.expr) for p in n.params)["fn"] == "wn/(2*pi)"


def test_param_redefinition_warns_and_last_wins():
    n = net(".param a=1\n.param a=2\nR1 x 0 {a}\n")
    assert n.param("a") == 2.0 and n.element("R1").value == 2.0
    assert any("redefined" in m for m in warning_texts(n))


def test_param_suffix_warning():
    n = net(".param r=1M\nR1 a 0 {r}\n")
    assert n.param("r") == 1e-3
    (w,) = n.warnings
    assert "milli" in w.message and w.loc.line == 2 and w.loc.col == 10


# --------------------------------------------------------------------------- sources
def test_source_dc_and_ac_fields():
    n = net("""V1 a 0 5
V2 b 0 DC 3.3
V3 c 0 AC 1
V4 d 0 AC 2 90
V5 e 0 dc 1 ac 0.5 -45
I1 f 0 2m
I2 g 0
V6 h 0 AC
R1 a b 1
""")
    expect = {"V1": (5.0, 0.0, 0.0), "V2": (3.3, 0.0, 0.0), "V3": (None, 1.0, 0.0),
              "V4": (None, 2.0, 90.0), "V5": (1.0, 0.5, -45.0), "I1": (2e-3, 0.0, 0.0),
              "I2": (None, 0.0, 0.0), "V6": (None, 1.0, 0.0)}
    for name, (dc, mag, phase) in expect.items():
        s = n.element(name)
        assert (s.dc, s.ac_mag, s.ac_phase) == (dc, mag, phase), name
        assert s.waveform is None
    assert isinstance(n.element("I1"), CurrentSource)
    assert isinstance(n.element("V1"), VoltageSource)
    assert n.element("V1").dc_value() == 5.0
    assert n.element("V3").dc_value() == 0.0
    assert n.element("I2").dc_value() == 0.0


def test_sin_source():
    n = net("V1 a 0 SIN(0.5 2 50 1m 3 90)\nV2 b 0 sin 0 1 1k\nV3 c 0 SIN(1, 2)\n"
            "V4 d 0 DC 7 SIN(1 2 3)\n")
    assert n.element("V1").waveform == Sin(0.5, 2.0, 50.0, 1e-3, 3.0, 90.0)
    assert n.element("V2").waveform == Sin(0.0, 1.0, 1e3)
    w3 = n.element("V3").waveform
    assert (w3.vo, w3.va, w3.freq, w3.td, w3.theta, w3.phase) == (1.0, 2.0, None, 0.0, 0.0, 0.0)
    # waveform at t = 0 when DC is absent: vo + va·sin(phase), as ngspice's .op (test_tran_waveforms)
    assert n.element("V1").dc_value() == 2.5
    assert n.element("V4").dc_value() == 7.0


def test_pulse_source_with_defaults_left_open():
    n = net("V1 a 0 PULSE(0 5 1u 2n 3n 10u 20u)\nV2 b 0 PULSE(-1 1)\nV3 c 0 PULSE(0 1 2m 1u)\n")
    assert n.element("V1").waveform == Pulse(0.0, 5.0, 1e-6, 2e-9, 3e-9, 10e-6, 20e-6)
    p2 = n.element("V2").waveform
    assert (p2.v1, p2.v2, p2.td, p2.tr, p2.tf, p2.pw, p2.per) == (-1.0, 1.0, 0.0, None, None,
                                                                   None, None)
    assert n.element("V3").waveform == Pulse(0.0, 1.0, 2e-3, 1e-6)
    assert n.element("V2").dc_value() == -1.0


def test_pwl_inline():
    n = net(".param t1=1m\nV1 a 0 PWL(0 0 {t1} 1 2m 0.5)\nI1 b 0 pwl(0,1, 1,2)\n")
    w = n.element("V1").waveform
    assert isinstance(w, Pwl)
    assert w.times == (0.0, 1e-3, 2e-3) and w.values == (0.0, 1.0, 0.5) and w.file is None
    assert n.element("I1").waveform == Pwl((0.0, 1.0), (1.0, 2.0))
    assert n.element("V1").dc_value() == 0.0


def test_pwl_file_relative_to_the_netlist(tmp_path):
    (tmp_path / "road").mkdir()
    (tmp_path / "road" / "profile.txt").write_text(
        "* time value\n0 0\n1m, 0.5  # half\n\n2m 1\n3e-3 -0.25\n")
    main = tmp_path / "seat.net"
    main.write_text("seat\nV1 a 0 PWL file=road/profile.txt\nV2 b 0 PWL(file=\"road/profile.txt\")"
                    "\nR1 a b 1\n")
    n = parse_file(main)
    for name in ("V1", "V2"):
        w = n.element(name).waveform
        assert w.times == (0.0, 1e-3, 2e-3, 3e-3)
        assert w.values == (0.0, 0.5, 1.0, -0.25)
        assert Path(w.file) == (tmp_path / "road" / "profile.txt").resolve()


def test_pwl_file_from_data_dir():
    n = parse_file(DATA / "pwl_source.net")
    w = n.element("Vroad").waveform
    assert w.times == (0.0, 0.5, 1.0, 1.5) and w.values == (0.0, 0.01, -0.01, 0.0)


def test_trnoise_source():
    n = net("V1 a 0 TRNOISE(20m 1m 0 0)\nI1 b 0 trnoise(1 10u)\nV2 c 0 DC 0 AC 1 "
            "TRNOISE(0.1 2m 0 0 0 0 0)\n")
    assert n.element("V1").waveform == TrNoise(20e-3, 1e-3, 0.0, 0.0)
    assert n.element("I1").waveform == TrNoise(1.0, 10e-6)
    v2 = n.element("V2")
    assert v2.waveform == TrNoise(0.1, 2e-3) and (v2.dc, v2.ac_mag) == (0.0, 1.0)


def test_dc_without_a_value_before_a_waveform_is_dc_0():
    # ngspice 39 runs `DC trnoise(...)` (ngspice's examples/transient-noise/rts-1.cir);
    # checked live, `V1 1 0 DC sin(0 1 1k)` gives 0 V at the operating point
    n = net("VW 21 0 DC  trnoise(1m 1u 1.0 0.1m)\nV1 1 0 DC sin(0 1 1k)\n")
    assert n.element("VW").dc == 0.0 and n.element("VW").waveform == TrNoise(1e-3, 1e-6, 1.0, 1e-4)
    assert n.element("V1").dc == 0.0 and n.element("V1").waveform.freq == 1e3


# --------------------------------------------------------------------------- controlled
def test_controlled_sources_and_coupling():
    n = net("""V1 in 0 1
Vs in m 0
R1 m 0 1k
E1 e 0 in 0 {2*5}
G1 g 0 in 0 1m
F1 f 0 Vs 3
H1 h 0 VS 50
Rx e g 1
Ry f h 1
La e 0 1m
Lb g 0 4m
K1 La Lb 0.5
""")
    e, g, f, h = (n.element(x) for x in ("E1", "G1", "F1", "H1"))
    assert isinstance(e, VCVS) and e.nodes == ("e", "0", "in", "0") and e.value == 10.0
    assert isinstance(g, VCCS) and g.nodes == ("g", "0", "in", "0") and g.value == 1e-3
    assert isinstance(f, CCCS) and f.nodes == ("f", "0") and f.control == "Vs"
    assert f.value == 3.0
    assert isinstance(h, CCVS) and h.control.lower() == "vs" and h.value == 50.0
    k = n.element("K1")
    assert isinstance(k, Mutual) and k.value == 0.5 and k.nodes == ()
    assert k.inductors == ("La", "Lb") and k.inductances == (1e-3, 4e-3)


# --------------------------------------------------------------------------- subckt
SEAT = """
.subckt isd top bot params: k=10k c=100 b=50
Lk top bot {1/k}
Rc top mid {1/c}
Cb mid bot {b}
.ends isd
"""


def test_subckt_flattening_names_nodes_and_defaults():
    n = net(SEAT + "V1 road 0 AC 1\nX1 road seat isd\nCm seat gnd 80\n")
    names = [e.name for e in n.elements]
    assert names == ["V1", "l.x1.lk", "r.x1.rc", "c.x1.cb", "Cm"]
    assert n.element("l.x1.lk").nodes == ("road", "seat")
    assert n.element("r.x1.rc").nodes == ("road", "x1.mid")  # internal node is prefixed
    assert n.element("c.x1.cb").nodes == ("x1.mid", "seat")
    assert n.element("l.x1.lk").value == 1 / 10e3
    assert n.element("r.x1.rc").value == 1 / 100.0
    assert n.element("c.x1.cb").value == 50.0
    assert n.element("L.X1.LK").scope == "x1"
    (inst,) = n.instances
    assert (inst.name, inst.subckt, inst.nodes, inst.local_name) == ("x1", "isd",
                                                                     ("road", "seat"), "X1")
    assert inst.params == (("k", 10e3), ("c", 100.0), ("b", 50.0))
    sub = n.subckt("ISD")
    assert sub.ports == ("top", "bot") and len(sub.body) == 3
    assert dict(sub.default_text) == {"k": "10k", "c": "100", "b": "50"}


def test_subckt_parameter_overrides_in_the_callers_scope():
    n = net(".param kk=20k\n" + SEAT + "X1 a 0 isd k={kk*2} b=1\nX2 a 0 isd params: c=5\n"
            "V1 a 0 1\n")
    x1, x2 = n.instances
    assert x1.params == (("k", 40e3), ("c", 100.0), ("b", 1.0))
    assert x2.params == (("k", 10e3), ("c", 5.0), ("b", 50.0))
    assert x1.param("K") == 40e3
    assert n.element("l.x1.lk").value == 1 / 40e3
    assert n.element("c.x1.cb").value == 1.0
    assert n.element("r.x2.rc").value == 1 / 5.0
    assert dict(x1.param_text) == {"k": "kk*2", "b": "1"}


def test_subckt_defaults_may_use_globals_and_each_other():
    n = net(".param base=3\n.subckt s a b r1={base} r2={2*r1}\nR1 a b {r1}\nR2 a b {r2}\n.ends\n"
            "X1 n 0 s\nX2 n 0 s r1=10\n")
    assert n.element("r.x1.r2").value == 6.0
    assert n.element("r.x2.r1").value == 10.0
    assert n.element("r.x2.r2").value == 20.0  # the default follows the override


def test_local_param_inside_subckt():
    n = net(""".subckt div top bot mid params: ratio=0.5 rt=1k
.param rlow={rt*ratio} rhigh={rt - rlow}
R1 top mid {rhigh}
R2 mid bot {rlow}
.ends
.param rlow=999
X1 a 0 m div ratio=0.25
X2 a 0 n div
R9 a 0 {rlow}
""")
    assert n.element("r.x1.r1").value == 750.0 and n.element("r.x1.r2").value == 250.0
    assert n.element("r.x2.r1").value == 500.0 and n.element("r.x2.r2").value == 500.0
    assert n.element("R9").value == 999.0  # the local .param does not leak out
    assert n.param("rlow") == 999.0


def test_nested_instances():
    n = net(""".subckt leaf p q r=1
R1 p mid {r}
R2 mid q {r}
.ends
.subckt branch a b r=2
X1 a m leaf r={r*10}
X2 m b leaf
C1 m 0 1u
.ends
V1 in 0 1
Xtop in out branch r=3
Rl out 0 1k
""")
    assert [i.name for i in n.instances] == ["xtop", "xtop.x1", "xtop.x2"]
    assert [i.scope for i in n.instances] == ["", "xtop", "xtop"]
    x1 = n.instances[1]
    assert x1.nodes == ("in", "xtop.m") and x1.params == (("r", 30.0),)
    assert n.instances[2].params == (("r", 1.0),)
    expect = {
        "r.xtop.x1.r1": (("in", "xtop.x1.mid"), 30.0),
        "r.xtop.x1.r2": (("xtop.x1.mid", "xtop.m"), 30.0),
        "r.xtop.x2.r1": (("xtop.m", "xtop.x2.mid"), 1.0),
        "r.xtop.x2.r2": (("xtop.x2.mid", "out"), 1.0),
        "c.xtop.c1": (("xtop.m", "0"), 1e-6),
    }
    for name, (nodes, value) in expect.items():
        e = n.element(name)
        assert (e.nodes, e.value) == (nodes, value), name
    assert n.element("r.xtop.x1.r1").scope == "xtop.x1"


def test_controlled_sources_inside_subckt_refer_to_local_names():
    n = parse_string(f"motor test\n.include {LIB}\nV1 m 0 AC 1\nXm m 0 e 0 motor km=9\n"
                     "Re e 0 2\n")
    e1, vs, f1 = (n.element(x) for x in ("e.xm.e1", "v.xm.vsense", "f.xm.f1"))
    assert e1.value == 3.0 and f1.value == 3.0  # sqrt(km)
    assert f1.control == "v.xm.vsense"
    assert e1.nodes == ("e", "xm.x", "m", "0") and vs.nodes == ("xm.x", "0")
    assert f1.nodes == ("0", "m")


def test_subckt_defined_after_use_and_ground_inside():
    n = net("X1 a sub1\n.subckt sub1 p\nR1 p 0 1\nC1 p gnd 1\n.ends\n")
    assert n.element("r.x1.r1").nodes == ("a", "0")
    assert n.element("c.x1.c1").nodes == ("a", "0")


def test_subckt_with_k_and_f_inside():
    n = net(""".subckt coupled a b
Vs a m 0
L1 m 0 1m
L2 b 0 4m
K1 L1 L2 1
F1 b 0 Vs 2
.ends
X1 p q coupled
""")
    k = n.element("k.x1.k1")
    assert k.inductors == ("l.x1.l1", "l.x1.l2") and k.inductances == (1e-3, 4e-3)
    assert n.element("f.x1.f1").control == "v.x1.vs"


# --------------------------------------------------------------------------- include
def test_include_relative_to_each_file(tmp_path):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "parts.lib").write_text(
        "* library\n.include more/extra.inc\n.subckt rr a b\nR1 a b {rv}\n.ends\n")
    (tmp_path / "lib" / "more").mkdir()
    (tmp_path / "lib" / "more" / "extra.inc").write_text(".param rv=47\nC9 z 0 1n\n")
    main = tmp_path / "main.net"
    main.write_text("main\n.INCLUDE lib/parts.lib\nX1 a 0 rr\n.inc 'lib/more/../more/x.inc'\n"
                    .replace(".inc 'lib/more/../more/x.inc'\n", ""))
    n = parse_file(main)
    assert n.element("r.x1.r1").value == 47.0
    assert n.element("C9").nodes == ("z", "0")
    assert n.element("C9").loc.line == 2
    assert Path(n.element("C9").loc.path).resolve() == tmp_path / "lib" / "more" / "extra.inc"
    assert [Path(f).resolve().name for f in n.files] == ["main.net", "parts.lib", "extra.inc"]


def test_include_quoted_names_and_inc_abbreviation(tmp_path):
    (tmp_path / "my parts.inc").write_text("R7 a 0 7\n")
    (tmp_path / "b.inc").write_text("R8 a 0 8\n")
    (tmp_path / "main.net").write_text('t\n.include "my parts.inc"\n.inc b.inc\n')
    n = parse_file(tmp_path / "main.net")
    assert [e.value for e in n.elements] == [7.0, 8.0]


def test_include_from_parse_string_with_a_path(tmp_path):
    (tmp_path / "x.inc").write_text("R1 a 0 5\n")
    n = parse_string("t\n.include x.inc\n", path=str(tmp_path / "virtual.net"))
    assert n.element("R1").value == 5.0


def test_include_twice_without_cycle_is_fine(tmp_path):
    (tmp_path / "p.inc").write_text(".param q=3\n")
    (tmp_path / "main.net").write_text("t\n.include p.inc\n.include p.inc\nR1 a 0 {q}\n")
    n = parse_file(tmp_path / "main.net")
    assert n.element("R1").value == 3.0


def test_include_cycle_is_an_error_not_a_hang(tmp_path):
    (tmp_path / "a.inc").write_text(".include b.inc\nR1 a 0 1\n")
    (tmp_path / "b.inc").write_text("R2 b 0 1\n.include a.inc\n")
    (tmp_path / "main.net").write_text("t\n.include a.inc\n")
    with pytest.raises(NetlistError) as info:
        parse_file(tmp_path / "main.net")
    (d,) = info.value.diagnostics
    assert "include cycle" in d.message and "a.inc -> b.inc -> a.inc" in d.message
    assert d.loc.line == 2 and d.loc.col == 10
    assert Path(d.loc.path).name == "b.inc"


def test_end_in_an_included_file_is_read_past_too(tmp_path):
    """As ngspice 39 (checked live: a card after an included file's .end carries current)."""
    (tmp_path / "p.inc").write_text("R1 a 0 1\n.end\nR2 a 0 2\n")
    (tmp_path / "main.net").write_text("t\n.include p.inc\nR3 a 0 3\n")
    assert [e.name for e in parse_file(tmp_path / "main.net")] == ["R1", "R2", "R3"]


# --------------------------------------------------------------------------- cards
def test_ac_cards():
    n = net("R1 a 0 1\n.ac dec 20 0.1 100\n.ac OCT 5 1 1k\n.ac lin 101 0 1meg\n")
    assert n.analyses == (AcSpec("dec", 20, 0.1, 100.0), AcSpec("oct", 5, 1.0, 1e3),
                          AcSpec("lin", 101, 0.0, 1e6))
    assert n.analyses[0].kind == "ac" and n.analyses[0].loc.line == 3


def test_tran_cards():
    n = net("R1 a 0 1\n.tran 1m 1\n.tran 1u 10m 2m\n.tran 10u 5 1 1m UIC\n.tran 1m 1 uic\n")
    assert n.analyses == (TranSpec(1e-3, 1.0), TranSpec(1e-6, 10e-3, 2e-3),
                          TranSpec(10e-6, 5.0, 1.0, 1e-3, True),
                          TranSpec(1e-3, 1.0, 0.0, None, True))


def test_noise_cards():
    n = net("V1 in 0 AC 1\nR1 in out 1k\nR2 out ref 1k\nR3 ref 0 1\n"
            ".noise v(out) V1 dec 10 1 10k\n.noise V(OUT, ref) v1 lin 5 1 2 3\n"
            ".noise v(out,gnd) V1 oct 2 10 20\n")
    a, b, c = n.analyses
    assert a == NoiseSpec("out", "0", "V1", "dec", 10, 1.0, 10e3, None)
    assert b == NoiseSpec("out", "ref", "v1", "lin", 5, 1.0, 2.0, 3)
    assert c.ref == "0"
    assert a.kind == "noise"


def test_op_and_order_of_analyses():
    n = net("R1 a 0 1\n.op\n.ac lin 2 1 2\n.OP\n")
    assert n.analyses == (OpSpec(), AcSpec("lin", 2, 1.0, 2.0), OpSpec())
    assert n.analyses[0].kind == "op"


def test_print_probes():
    n = net("""V1 a 0 AC 1
R1 a b 1k
L1 b 0 1m
.print ac v(b) v(a,b) vdb(b) vm(b) vp(b) vr(b) vi(b) v(b, GND) i(V1) I(l1) idb(V1)
.print tran v(a) i(v1)
.print noise onoise inoise
.print op v(b)
""")
    ac, tran, noise, op = n.prints
    assert isinstance(ac, PrintSpec) and ac.analysis == "ac"
    assert ac.outputs == (Probe("v", ("b",)), Probe("v", ("a", "b")), Probe("v", ("b",), "db"),
                          Probe("v", ("b",), "m"), Probe("v", ("b",), "p"),
                          Probe("v", ("b",), "r"), Probe("v", ("b",), "i"),
                          Probe("v", ("b", "0")), Probe("i", ("v1",)), Probe("i", ("l1",)),
                          Probe("i", ("v1",), "db"))
    assert [p.text for p in ac.outputs[:3]] == ["v(b)", "v(a,b)", "vdb(b)"]
    assert tran == PrintSpec("tran", (Probe("v", ("a",)), Probe("i", ("v1",))))
    assert noise.outputs == (Probe("noise", ("onoise",)), Probe("noise", ("inoise",)))
    assert noise.outputs[0].text == "onoise"
    assert op.analysis == "op"


def test_options():
    n = net("R1 a 0 1\n.options reltol=1e-6 METHOD=Gear noopiter seed = 42\n.option gmin=1p\n"
            ".opt reltol=1m\n")
    assert n.options == (("reltol", 1e-6), ("method", "gear"), ("noopiter", True),
                         ("seed", 42.0), ("gmin", 1e-12), ("reltol", 1e-3))
    assert n.option("RELTOL") == 1e-3  # the last one wins
    assert n.option("seed") == 42.0
    assert n.option("missing", "dflt") == "dflt"


def test_analysis_values_from_params():
    n = net(".param fmax=1k npts=20\nR1 a 0 1\n.ac dec {npts} 1 {fmax}\n.tran {1/fmax} 1\n")
    assert n.analyses == (AcSpec("dec", 20, 1.0, 1e3), TranSpec(1e-3, 1.0))


# --------------------------------------------------------------------------- files
def test_parse_file_data_netlist():
    n = parse_file(DATA / "seat_isd.net")
    assert n.title == "Seat with an ISD strut (mobility analogy)"
    assert n.path.endswith("seat_isd.net")
    assert n.param("c") == 2 * 0.3 * math.sqrt(15e3 * 80)
    assert {type(e).__name__ for e in n.elements} == {"VoltageSource", "Inductor", "Resistor",
                                                      "Capacitor"}
    assert n.element("Cm").nodes == ("seat", "0")
    assert n.element("c.xisd.cb").value == 50.0
    assert n.element("l.xisd.lk").value == 1 / 20e3
    assert n.analyses == (AcSpec("dec", 20, 0.1, 100.0), TranSpec(1e-3, 2.0))
    assert n.prints[0].outputs == (Probe("v", ("seat",)), Probe("v", ("seat", "road"), "db"))
    assert n.warnings == ()


def test_twoport_library_parses_and_defines_its_subckts():
    n = parse_file(LIB)
    assert {s.name for s in n.subckts} == {"transformer", "gyrator", "motor", "motor_fv"}
    assert n.subckt("motor").ports == ("mp", "mn", "ep", "en")
    assert dict(n.subckt("gyrator").default_text) == {"r": "1"}


# --------------------------------------------------------------------------- ngspice
SUBCKT_SEMANTICS = """subckt parameter semantics
.param base=3 rlow=999 kk=20
.subckt s p r1={base} r2={2*r1}
R1 p 0 {r2}
.ends
.subckt div p q params: ratio=0.5 rt=1k
.param rlow={rt*ratio} rhigh={rt - rlow}
R1 p 0 {rhigh}
R2 q 0 {rlow}
.ends
.subckt leaf p r=1
R1 p 0 {r}
.ends
.subckt branch p q r=2
X1 p leaf r={r*10}
X2 q leaf
.ends
I1 0 n1 1
X1 n1 s
I2 0 n2 1
X2 n2 s r1=10
I3 0 n3 1
I4 0 n4 1
X3 n3 n4 div ratio=0.25
I5 0 n5 1
R5 n5 0 {rlow}
I6 0 n6 1
I7 0 n7 1
Xb n6 n7 branch r={kk/4}
I8 0 n8 1
I9 0 n9 1
Xc n8 n9 branch
"""


@pytest.mark.ngspice
def test_subckt_parameter_semantics_match_ngspice(ngspice, tmp_path):
    """1 A into each flattened resistor to ground: ngspice's v(node) is its R.

    Covers defaults that use globals and each other, overrides evaluated in the
    caller, local .param shadowing a global, and nested instances."""
    n = parse_string(SUBCKT_SEMANTICS)
    ours = {e.nodes[0]: e.value for e in n.elements if isinstance(e, Resistor)}
    assert len(ours) == 9
    cir = tmp_path / "sub.cir"
    cir.write_text(SUBCKT_SEMANTICS + ".control\nset numdgt=15\nop\nprint "
                   + " ".join(f"v({k})" for k in sorted(ours)) + "\n.endc\n.end\n")
    out = subprocess.run([ngspice, "-b", str(cir)], capture_output=True, text=True,
                         timeout=60).stdout
    got = {k: float(v) for k, v in re.findall(r"v\((n\d)\) = (\S+)", out)}
    assert set(got) == set(ours), out
    # printed to 16 digits; a few operations per value on each side, and v = 1 A·R
    for node, value in ours.items():
        assert value == pytest.approx(got[node], rel=NGSPICE_PRINT + 8 * EPS), node
