"""The mechanical reading of ``lib/nonlinear.lib``'s elements: words, the summary table, the
page (a labelled box in the mechanism, no dual), found by declaration only."""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import netlists
from analog.ngspice import run
from circuits import parse_string
from circuits.analogy import read_mechanical
from circuits.analogy.cli import main
from circuits.analogy.nonlinear import AsymmetricDamper, CoulombFriction, EndStop
from circuits.analogy.page import page_html
from circuits.errors import NetlistError

NS = {"h": "http://www.w3.org/1999/xhtml", "s": "http://www.w3.org/2000/svg"}
LIB = netlists.lib("nonlinear.lib")
SEAT = f"""seat on its suspension with an end-stop, friction and an asymmetric damper
.include {LIB}
Vb base 0 dc 0 ac 1 sin(0 0.3 2)
Cm seat 0 80
Lk seat base {{1/15k}}
Xstop seat base endstop gap=25m k=200k c=1k
Xf seat base coulomb f0=50 v0=1m
Xd seat base asymdamper cc=500 cr=2k
.tran 1m 1
.end
"""


def test_each_element_reads_in_words_with_its_instance_values():
    r = read_mechanical(parse_string(SEAT, path="seat.net"))
    words = {x.key: x.statement for x in r.elements}
    assert words["xstop"].startswith("end-stop: no force inside ±25 mm, then a 200 kN/m spring "
                                     "with 1 kN·s/m damping between seat and base; it only pushes")
    assert words["xf"].startswith("Coulomb friction between seat and base: F = 50 N·tanh(v/1 mm/s)")
    assert words["xd"] == ("asymmetric damper between seat and base: 500 N·s/m in compression "
                           "(v(seat) < v(base)), 2 kN·s/m in rebound (v(seat) > v(base))")
    assert r.nonlinear == (EndStop("stop", "seat", "base", 0.025, 200e3, 1e3),
                           CoulombFriction("f", "seat", "base", 50.0, 1e-3),
                           AsymmetricDamper("d", "seat", "base", 500.0, 2e3))
    # the integrator inside is not a mass, its leak not a damper: the instance is one element
    assert [m.name for m in r.network.elements] == ["b", "m", "k"]
    node = {n.node: n for n in r.nodes}["xstop.x"]
    assert node.domain == "auxiliary" and "x(seat) − x(base) [m]" in node.statement
    assert any("lib/nonlinear.lib" in n for n in r.notes)


def test_the_library_defaults_fill_what_the_card_leaves_out():
    r = read_mechanical(parse_string(SEAT.replace(" gap=25m k=200k c=1k", " k=1meg")))
    assert r.nonlinear[0] == EndStop("stop", "seat", "base", 0.025, 1e6, 1e3)


def test_found_by_declaration_not_by_the_expressions_inside():
    # a copy of the library's end-stop under another name is not read as one ...
    copy = LIB.read_text().split(".subckt endstop", 1)[1].split(".ends endstop")[0]
    renamed = SEAT.replace(f".include {LIB}", f".include {LIB}\n.subckt bumper{copy}.ends bumper"
                           ).replace("Xstop seat base endstop", "Xstop seat base bumper")
    r = read_mechanical(parse_string(renamed), strict=False)
    assert "stop" not in {m.name for m in r.nonlinear}
    assert {u.key for u in r.unread} >= {"b.xstop.bx", "b.xstop.bf"}
    # ... nor is a subcircuit named endstop that declares other parameters: it is read
    # as what it holds (here a damper)
    other = SEAT.replace(f".include {LIB}", ".subckt endstop a b params: k=1\nRk a b {1/k}\n"
                         ".ends endstop").replace(" gap=25m k=200k c=1k", " k=2")
    other = "\n".join(ln for ln in other.splitlines() if not ln.startswith(("Xf", "Xd")))
    r = read_mechanical(parse_string(other))
    assert "stop" not in {m.name for m in r.nonlinear}
    assert ("xstop.k", 2.0) in {(m.name, getattr(m, "c", None)) for m in r.network.elements}


def test_a_b_source_of_no_library_element_has_no_reading():
    text = SEAT.replace(".tran", "Bx seat 0 I=0.1*v(seat)^3\n.tran")
    with pytest.raises(NetlistError, match=r":9:1: error: Bx: .*no mechanical reading.*"
                                           r"lib/nonlinear.lib"):
        read_mechanical(parse_string(text, path="seat.net"))
    r = read_mechanical(parse_string(text, path="seat.net"), strict=False)
    assert [u.key for u in r.unread] == ["bx"] and len(r.nonlinear) == 3


def test_an_impossible_parameter_is_a_located_error():
    text = SEAT.replace("k=200k", "k=-200k")
    with pytest.raises(NetlistError, match=r"seat.net:6:1: error: Xstop: .*k = -200000 N/m is "
                                           r"impossible"):
        read_mechanical(parse_string(text, path="seat.net"))


def test_the_mechanical_table_and_the_refused_dual(tmp_path, capsys):
    path = tmp_path / "seat.net"
    path.write_text(SEAT)
    assert main([str(path), "--to", "mechanical"]) == 0
    out = capsys.readouterr().out
    assert ("| stop | end-stop | seat – base | gap = 0.025 m, k = 200 000 N/m, c = 1000 N·s/m |  "
            "| `Xstop seat base endstop gap=0.025 k=200000 c=1000` (line 6) |") in out
    assert "| f | Coulomb friction | seat – base | f0 = 50 N, v0 = 0.001 m/s |" in out
    assert "| d | asymmetric damper | seat – base | cc = 500 N·s/m, cr = 2000 N·s/m |" in out
    assert main([str(path), "--dual"]) == 2
    err = capsys.readouterr().err
    assert "no force-voltage dual is written for nonlinear elements (end-stop stop" in err
    assert "Traceback" not in err


def test_the_page_draws_each_as_a_labelled_box_and_lists_a_plain_b_source(tmp_path):
    text = SEAT.replace(".tran", "Bx seat 0 I=0.1*v(seat)^3\n.tran")
    page = page_html(parse_string(text, path=str(tmp_path / "seat.net")), response=None)
    root = ET.fromstring(page.html.split("\n", 1)[1])
    views = {s.get("data-view"): s for s in root.iter(f"{{{NS['s']}}}svg") if s.get("data-view")}

    def drawn(view):
        return {g.get("data-el"): " ".join(t.text or "" for t in g.iter(f"{{{NS['s']}}}text"))
                for g in views[view].iter(f"{{{NS['s']}}}g") if g.get("data-el")}

    mech = drawn("mechanical")
    assert "end-stop ±25 mm" in mech["xstop"] and "k = 200 kN/m" in mech["xstop"]
    assert "Coulomb friction" in mech["xf"] and "asymmetric damper" in mech["xd"]
    assert "bx" not in mech and not any(k.startswith(("b.", "c.", "r.")) for k in mech)
    assert {"xstop", "xf", "xd", "bx"} <= set(drawn("mobility"))
    dual = drawn("force-voltage")
    assert "nonlinear: no force–voltage dual" in dual["xstop"]
    assert "no mechanical reading" in dual["bx"]
    unread = [li.get("data-el") for li in root.iterfind(".//h:ul[@id='unread']/h:li", NS)]
    assert unread == ["bx"]
    rows = {tr.get("data-el"): [td.text for td in tr.iterfind("h:td", NS)]
            for tr in root.iterfind(".//h:table[@id='correspondence']//h:tr", NS)
            if tr.get("data-el")}
    assert rows["xstop"][1:] == ["end-stop stop", "gap = 0.025 m, k = 200 000 N/m, c = 1000 N·s/m",
                                 "B sources of lib/nonlinear.lib (endstop)",
                                 "none written (nonlinear)"]
    assert any(re.search(r"no formula: nonlinear elements \(end-stop stop, Coulomb friction f, "
                         r"asymmetric damper d\) have no immittance", n) for n in page.notes)


@pytest.mark.ngspice
def test_the_seat_deck_runs_in_ngspice_as_written(ngspice):
    # the netlist the reading reads is the one ngspice runs: its integrator node is there
    tr = run(SEAT).plot("tran")
    assert np.all(np.isfinite(np.real(tr["v(xstop.x)"]))) and len(tr["time"]) > 100
