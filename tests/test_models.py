""".model cards and the D, S and W cards: what they read, and every refusal located."""
import pytest

from circuits import NetlistError, parse_string
from circuits.devices import CSwitch, Diode, VSwitch

MARK = "«"


def _errors(body: str) -> list[str]:
    """Errors of ``body`` (after a title line) as ``line:col: message``."""
    with pytest.raises(NetlistError) as info:
        parse_string("title\n" + body.replace(MARK, "") + "\nV9 v9 0 1\nR9 v9 0 1k\n")
    return [f"{d.loc.line}:{d.loc.col}: {d.message}" for d in info.value.diagnostics
            if d.severity == "error"]


def _where(body: str) -> str:
    """``line:col`` of the « mark in ``body`` (line 1 is the title)."""
    before = body[:body.index(MARK)]
    return f"{before.count(chr(10)) + 2}:{len(before) - (before.rfind(chr(10)) + 1) + 1}"


def test_model_forms_scoping_and_elements():
    net = parse_string("""models
V1 a 0 1
D1 a 0 DMOD area=2 m=3 off ic=0.4 temp=50 dtemp=2
S1 a b a 0 smod ON
W1 b 0 v1 WMOD off
X1 a sub
.subckt sub p
.model dmod d (is=1e-10)
D2 p 0 dmod
.ends
.MODEL dmod D(IS=1e-14, RS={2*5} N=1.2
+ cj0=1p pb=0.8 mj=0.4)
.model smod sw vt=1 vh=-0.1 (ron=2)
.model wmod csw it=1m ih=0.1m
.model dmod d is=1
""")
    d1, s1, w1, d2 = (net.element(n) for n in ("D1", "S1", "W1", "d.x1.d2"))
    assert isinstance(d1, Diode) and isinstance(s1, VSwitch) and isinstance(w1, CSwitch)
    assert (d1.area, d1.m, d1.off, d1.ic, d1.temp, d1.dtemp) == (2, 3, True, 0.4, 50, 2)
    m = d1.model
    assert [(p.name, p.value) for p in m.params] == [
        ("is", 1e-14), ("rs", 10.0), ("n", 1.2), ("cjo", 1e-12), ("vj", 0.8), ("m", 0.4)]
    assert m.params[3].loc.line == 12 and m.params[3].loc.col == 3  # cj0 on the + line
    assert d2.model.get("is", 0) == 1e-10  # the subcircuit's own dmod hides the global one
    assert (s1.on, s1.model.get("vh", 0), s1.model.get("ron", 0)) == (True, -0.1, 2)
    assert (w1.on, w1.control) == (False, "v1")
    # RS > 0: the internal node, named as ngspice names it, after every netlist node
    assert net.nodes == ("a", "b", "d1#internal")
    assert d2.internal is None
    # ngspice 39 uses the first of two models of one name, silently: here with a warning
    assert any("redefined" in w.message and w.loc.line == 15 for w in net.warnings)


@pytest.mark.parametrize("body, message", [
    (".model dmod «npn (bf=100)", ".model dmod npn: the bipolar transistor (BJT) is not "
     "supported; BJTs, MOSFETs, JFETs and MESFETs are out of scope"),
    (".model m1 «PMOS", ".model m1 PMOS: the MOSFET is not supported; BJTs"),
    (".model j1 «njf", ".model j1 njf: the JFET is not supported"),
    (".model l1 «ltra r=1", ".model l1: type 'ltra' (lossy transmission line) is not supported"),
    (".model x1 «foo", ".model x1: unknown model type 'foo' (supported: D, SW, CSW)"),
    (".model dmod d (is=1e-14 «cjo0=1p)", ".model dmod d: ngspice 39 knows no parameter "
     "'cjo0' for a junction diode (supported: "),
    (".model dmod d «ikf=1", ".model dmod d: parameter 'ikf' (known to ngspice 39) is not "
     "modelled by this simulator"),
    (".model s sw vt=1 «it=1", ".model s sw: ngspice 39 knows no parameter 'it' for a "
     "voltage-controlled switch (supported: ROFF, RON, VH, VT)"),
    (".model w csw «vt=1", ".model w csw: ngspice 39 knows no parameter 'vt'"),
    (".model dmod d «is=-1", ".model dmod: is must be > 0 A, got -1"),
    (".model s sw «ron=0", ".model s: ron must be > 0 Ohm, got 0"),
    (".model dmod d «is", ".model dmod: expected PARAM=VALUE, got 'is'"),
    ("«Q1 c b 0 qmod", "'Q1' is a bipolar transistor (BJT): not supported; BJTs, MOSFETs"),
    ("«M1 d g s b nmos", "'M1' is a MOSFET: not supported"),
    ("«J1 d g s jmod", "'J1' is a JFET: not supported"),
    ("«Z1 d g s zmod", "'Z1' is a MESFET: not supported"),
    ("D1 a 0 «dx", "D1: no .model 'dx' (a D model, junction diode) is defined"),
    ("D1 a 0 «sm\n.model sm sw", "D1: model 'sm' is a SW model (voltage-controlled switch); "
     "a D card needs a D model"),
    ("D1 a 0 dm «2\n.model dm d", "D1: a positional area ('2') is refused by ngspice 39; "
     "write area=2"),
    ("D1 a 0 dm «pj=1\n.model dm d", "D1: instance parameter 'pj' (ngspice's level-3 "
     "geometry) is not modelled"),
    ("D1 a 0 dm «foo=1\n.model dm d", "D1: unknown instance parameter 'foo'"),
    ("D1 a 0 dm area=«0\n.model dm d", "D1: area must be > 0, got 0"),
    ("D1 a«", "too few fields: expected D1 n+ n- model"),
    ("S1 a 0 c 0 sm «maybe\n.model sm sw", "S1: unexpected 'maybe' (a switch takes only ON "
     "or OFF after its model)"),
    ("W1 a 0 «R9 wm\n.model wm csw", "W1: controlling element 'R9' is a Resistor; it must be "
     "a voltage source"),
    ("D1 a 0 dsub\nX1 a s\n.subckt s p\n.model dsub d\n.ends", None),
])
def test_refusals_are_located(body, message):
    if message is None:  # a subcircuit's model is not seen outside it
        assert any("no .model 'dsub'" in e for e in _errors(body))
        return
    got = _errors(body)
    want = f"{_where(body)}: {message}"
    assert any(g.startswith(want) for g in got), (want, got)


def test_model_limits_warn_as_ngspice():
    net = parse_string("t\nD1 a 0 dm\nV1 a 0 1\n.model dm d m=0.95 fc=0.99 eg=0.05\n")
    got = sorted(w.message.split(" too ")[0] for w in net.warnings)
    assert got == [".model dm: activation energy eg=0.05", ".model dm: coefficient fc=0.99",
                   ".model dm: grading coefficient m=0.95"]
    assert [p.value for p in net.element("D1").model.params] == [0.9, 0.95, 0.1]
