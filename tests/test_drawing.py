"""circuits.drawing: every bundled netlist drawn in its three views, each element once,
no two element bodies overlapping, and the symbols' geometry checked."""
from __future__ import annotations

import dataclasses
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from circuits import parse_file, parse_string
from circuits.analogy import read_mechanical
from circuits.drawing import mechanical_drawing, overlaps, schematic_drawing, to_svg
from circuits.drawing.geometry import Drawing, Frame, Group, Line, Rect, walk
from circuits.drawing.schematic import Hierarchy
from circuits.drawing.symbols_mech import damper
from circuits.drawing.views import dual_origin, views
from circuits.errors import NetlistError

ROOT = Path(__file__).resolve().parents[1]
NETLISTS = sorted((ROOT / "netlists").glob("*.net"))
SVG = "{http://www.w3.org/2000/svg}"


def _reading(netlist):
    """The reading of what can be read: a netlist the strict reading refuses is read
    without the cards it names (the page's tolerant reading does the same)."""
    try:
        return read_mechanical(netlist), set()
    except NetlistError as exc:
        lines = {(d.loc.path, d.loc.line) for d in exc.diagnostics}
    bad_inst = {i.name for i in netlist.instances if (i.loc.path, i.loc.line) in lines}
    keep = [e for e in netlist.elements if (e.loc.path, e.loc.line) not in lines
            and e.scope not in bad_inst]
    dropped = {e.key for e in netlist.elements if e not in keep and e.scope not in bad_inst}
    sub = dataclasses.replace(netlist, elements=tuple(keep), instances=tuple(
        i for i in netlist.instances if i.name not in bad_inst))
    return dataclasses.replace(read_mechanical(sub), netlist=netlist), dropped | bad_inst


def _keys(svg_text: str) -> list[str]:
    """data-el of every non-auxiliary g.el of an SVG (parsed: it must be well-formed)."""
    root = ET.fromstring(svg_text)
    return [g.get("data-el") for g in root.iter(f"{SVG}g")
            if "el" in (g.get("class") or "").split() and "aux" not in g.get("class").split()]


@pytest.mark.parametrize("path", NETLISTS, ids=lambda p: p.name)
def test_every_view_draws_each_element_once_without_overlap(path):
    net = parse_file(str(path))
    expected = sorted(Hierarchy(net).keys())
    mobility = schematic_drawing(net)
    svg = to_svg(mobility)
    assert ET.fromstring(svg).get("data-view") == "mobility"
    assert sorted(_keys(svg)) == expected
    assert overlaps(mobility) == []

    reading, dropped = _reading(net)
    mech = mechanical_drawing(reading)
    unread = dict(mech.unread)
    assert set(unread) >= dropped
    assert sorted(_keys(to_svg(mech)) + list(unread)) == expected
    assert overlaps(mech) == []
    if dropped:
        return   # no force-voltage dual of a partial reading
    v = views(reading)
    fv_keys = _keys(to_svg(v.force_voltage))
    assert len(fv_keys) == len(set(fv_keys))
    assert set(fv_keys) == set(expected) - set(unread)
    assert overlaps(v.force_voltage) == []


ODD = {
    "mutual": "k\nV1 a 0 ac 1\nL1 a 0 1m\nL2 b 0 1m\nK1 L1 L2 0.9\nR1 b 0 1\n.end\n",
    "tline": "t\nV1 a 0 ac 1\nR1 a b 50\nT1 b 0 c 0 z0=50 td=1n\nR2 c 0 50\n.end\n",
    "self-loop": "s\nV1 a 0 ac 1\nR1 a a 5\nR2 a 0 1\n.end\n",
    "no source": "n\nR1 a b 1\nC1 b 0 1\n.end\n",
    "controlled": ("c\nV1 a 0 ac 1\nR1 a 0 1\nG1 b 0 a 0 2\nH1 c 0 V1 3\nF1 d 0 V1 2\n"
                   "R2 b 0 1\nR3 c 0 1\nR4 d 0 1\n.end\n"),
    "empty subckt": "e\n.subckt z a\n.ends z\nV1 a 0 ac 1\nR1 a 0 1\nXz a z\n.end\n",
    "zero C": "z\nV1 a 0 ac 1\nR1 a b 1\nC1 b 0 0\nC2 b 0 1\n.end\n",
    "displacement": "d\nIx 0 x ac 1\nLx x 0 1\nEb base 0 x 0 1\nLk base m 1m\nCm m 0 10\n.end\n",
}


@pytest.mark.parametrize("name", ODD)
def test_odd_netlists_are_drawn_and_their_unread_elements_listed(name):
    net = parse_string(ODD[name])
    expected = sorted(Hierarchy(net).keys())
    d = schematic_drawing(net)
    assert sorted(_keys(to_svg(d))) == expected and overlaps(d) == []
    reading, dropped = _reading(net)
    mech = mechanical_drawing(reading)
    assert set(dict(mech.unread)) >= dropped
    assert sorted(_keys(to_svg(mech)) + [k for k, _ in mech.unread]) == expected
    assert overlaps(mech) == []
    if not dropped:
        fv = _keys(to_svg(views(reading).force_voltage))
        # the dual stands for every element (a displacement source's three too), but
        # for what the reading dropped as having no effect
        gone = {k for k, why in mech.unread if "dropped" in why}
        assert sorted(fv) == sorted(set(expected) - gone)


def test_unreadable_elements_are_listed_with_the_reason():
    net = parse_file(str(ROOT / "netlists" / "gyrator_inductor.net"))
    reading, dropped = _reading(net)
    assert dropped == {"x1"}
    mech = mechanical_drawing(reading)
    assert dict(mech.unread) == {"x1": "no mechanical reading"}
    # a tolerant reading's own reason is used when it gives one
    told = type("R", (), {"__getattr__": lambda self, a: getattr(reading, a),
                          "unread": (("X1", "a gyrator has no mechanical reading"),)})()
    assert dict(mechanical_drawing(told).unread) == {"x1": "a gyrator has no mechanical reading"}


def test_crafted_overlap_is_detected():
    a = Group((Rect(0, 0, 10, 10),), "el", (("data-el", "a"),))
    b = Group((Rect(5, 5, 10, 10),), "el", (("data-el", "b"),))
    c = Group((Rect(16.5, 0, 10, 10),), "el", (("data-el", "c"),))   # apart, strokes too
    hidden = Group((Group((Rect(20, 2, 4, 4),), "el", (("data-el", "d"),)),), "expansion",
                   hidden=True)
    found = overlaps(Drawing(40, 20, "mobility", Group((a, b, c, hidden))))
    assert sorted(map(sorted, found)) == [["a", "b"], ["c", "d"]]
    # a real layout with one element moved onto another fails the check
    d = schematic_drawing(parse_file(str(ROOT / "netlists" / "two_mass.net")))
    groups = [g for g in d.root.children if isinstance(g, Group) and g.cls == "el"]
    first, second = groups[0], groups[1]
    (fx, fy), (sx, sy) = _corner(first), _corner(second)
    moved = _shift(second, fx - sx, fy - sy)
    kids = tuple(moved if g is second else g for g in d.root.children)
    bad = dataclasses.replace(d, root=dataclasses.replace(d.root, children=kids))
    assert (first.attr("data-el"), second.attr("data-el")) in overlaps(bad)


def _corner(g: Group) -> tuple[float, float]:
    from circuits.drawing.geometry import bbox

    b = bbox(g)
    return b[0], b[1]


def _shift(g: Group, dx: float, dy: float) -> Group:
    def move(p):
        if isinstance(p, Group):
            return _shift(p, dx, dy)
        fields = {f.name: getattr(p, f.name) for f in dataclasses.fields(p)}
        for k in ("x", "x0", "x1", "cx"):
            if k in fields:
                fields[k] += dx
        for k in ("y", "y0", "y1", "cy"):
            if k in fields:
                fields[k] += dy
        if "points" in fields:
            fields["points"] = tuple((x + dx, y + dy) for x, y in p.points)
        return type(p)(**fields)
    return dataclasses.replace(g, children=tuple(move(c) for c in g.children))


def _on_segment(p, seg: Line, tol=1e-9) -> bool:
    (x, y), (x0, y0, x1, y1) = p, (seg.x0, seg.y0, seg.x1, seg.y1)
    cross = (x1 - x0) * (y - y0) - (y1 - y0) * (x - x0)
    inside = min(x0, x1) - tol <= x <= max(x0, x1) + tol and min(y0, y1) - tol <= y <= max(
        y0, y1) + tol
    return abs(cross) < tol and inside


@pytest.mark.parametrize("frame", [Frame(50, 50), Frame(50, 50, reverse=True),
                                   Frame(50, 50, horizontal=True)])
def test_dashpot_wires_reach_cylinder_and_piston(frame):
    """The a wire ends on the cylinder's closed end; the b wire on the rod, whose other
    end lies on the piston, which is inside the cylinder (between its walls)."""
    body = damper(frame)
    assert _on_segment(body.a, body.part("cylinder_end"))
    rod, piston = body.part("rod"), body.part("piston")
    ends = [(rod.x0, rod.y0), (rod.x1, rod.y1)]
    assert body.b in ends
    inner = ends[1 - ends.index(body.b)]
    assert _on_segment(inner, piston)


def test_synthesis_schematic_draws_through_the_engine(tmp_path):
    """The synthesis report's dashpots: in the drawing itself each cylinder end and rod
    end is the end point of a wire (no gap between wire and symbol)."""
    from isd.synthesis.drawing import schematic_drawing as sp_drawing
    from isd.synthesis.drawing import schematic_png, schematic_svg
    from isd.synthesis.network import Leaf, Parallel, Series, from_tree

    tree = Parallel((Leaf("damper", 600.0, "c11"),
                     Series((Leaf("spring", 1.7e4, "k11"),
                             Parallel((Leaf("damper", 3.5, "c33"),
                                       Series((Leaf("damper", 45.7, "c22"),
                                               Leaf("inerter", 444.6, "b1")))))))))
    net = from_tree(tree)
    d = sp_drawing(net, "t")
    wires = [p for g in walk(d.root) if g.cls == "wires" for p in g.children
             if isinstance(p, Line)]
    ends = {(round(x, 9), round(y, 9)) for w in wires for x, y in ((w.x0, w.y0), (w.x1, w.y1))}
    dampers = [g for g in walk(d.root) if g.attr("data-el") in ("c11", "c33", "c22")]
    assert len(dampers) == 3
    for g in dampers:
        end, rod = g.children[0], g.children[4]     # symbols_mech.damper's order
        mid = ((end.x0 + end.x1) / 2, (end.y0 + end.y1) / 2)
        assert (round(mid[0], 9), round(mid[1], 9)) in ends
        assert (round(rod.x1, 9), round(rod.y1, 9)) in ends
    assert overlaps(d) == []
    assert sorted(_keys(schematic_svg(net, "t"))) == ["b1", "c11", "c22", "c33", "k11"]
    schematic_png(str(tmp_path / "s.png"), net, "t")
    head = (tmp_path / "s.png").read_bytes()[:24]
    assert head[:4] == b"\x89PNG"
    w, h = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    assert (w, h) == (round(d.width), round(d.height))   # one drawing px = one pixel


def test_mechanical_labels_name_bodies_and_values():
    reading = read_mechanical(parse_file(str(ROOT / "netlists" / "seat_mechatronic.net")))
    svg = ET.fromstring(to_svg(mechanical_drawing(reading)))
    text = {g.get("data-el"): " | ".join(t.text for t in g.iter(f"{SVG}text"))
            for g in svg.iter(f"{SVG}g") if g.get("class") == "el"}
    assert text["c.xh.cm2"] == "pelvis | m = 27 kg"
    assert text["lk1"] == "k1 | k = 15 000 N/m"
    assert text["cb0"].startswith("b0 | ball screw b = 87.93 kg")
    assert "motor" in text["xm"] and "km = 4055 H·N/m" in text["xm"]
    assert text["re1"] == "Re1 | 6.4 Ω"          # the motor's network, beside it
    assert text["vbase"] == "base | v: ac 1 m/s"


def test_dual_elements_are_the_analogues_of_their_mobility_keys():
    """Mass C = m ↔ L = m, spring L = 1/k ↔ C = 1/k, damper R = 1/c ↔ R = c."""
    net = parse_file(str(ROOT / "netlists" / "seat_mechatronic.net"))
    reading = read_mechanical(net)
    fv = reading.network.to_force_voltage()
    origin = dual_origin(reading, fv)
    mob = {e.key: e for e in net.elements}
    checked = 0
    for e in fv.netlist().elements:
        if e.key not in origin or e.scope:
            continue
        m = mob[origin[e.key]]
        if m.letter == "v":     # a velocity source is a current source in the dual
            assert (e.letter, e.ac_mag) == ("i", m.ac_mag)
            checked += 1
            continue
        electrical = origin[e.key] in ("re1", "le", "re3", "re2", "ce")
        want = {("c", "l"): m.value, ("l", "c"): m.value, ("r", "r"): 1 / m.value}
        if electrical:
            assert (e.letter, e.value) == (m.letter, pytest.approx(m.value, rel=1e-12))
        else:
            assert e.value == pytest.approx(want[(m.letter, e.letter)], rel=1e-12)
        checked += 1
    assert checked == len([k for k in origin.values() if k != "xm"])
    assert origin["xm"] == "xm" and origin["lb0"] == "cb0"


def test_subcircuits_nest_as_hidden_expansions():
    net = parse_string("""nested
.subckt inner a
Cm a 0 5
Lk a b 1m
Cb b 0 2
.ends inner
.subckt outer a
Rc a p 0.01
Xi p inner
.ends outer
V1 base 0 ac 1
Xo base outer
.end
""")
    svg = ET.fromstring(to_svg(schematic_drawing(net)))
    expansions = {g.get("data-inst"): g for g in svg.iter(f"{SVG}g")
                  if g.get("class") == "expansion"}
    boxes = [g.get("data-inst") for g in svg.iter(f"{SVG}g") if g.get("class") == "inst"]
    assert sorted(boxes) == sorted(expansions) == ["xo", "xo.xi"]
    assert all(g.get("display") == "none" for g in expansions.values())
    inner = [g.get("data-el") for g in expansions["xo.xi"].iter(f"{SVG}g")
             if g.get("class") == "el"]
    assert sorted(inner) == ["c.xo.xi.cb", "c.xo.xi.cm", "l.xo.xi.lk"]
    assert expansions["xo.xi"] in list(expansions["xo"].iter(f"{SVG}g"))   # nested inside
    box_of_inner = [g for g in expansions["xo"].iter(f"{SVG}g") if g.get("class") == "inst"]
    assert [g.get("data-inst") for g in box_of_inner] == ["xo.xi"]


def test_engine_imports_no_heavy_library():
    code = ("import sys, circuits.drawing, circuits.drawing.views, circuits.drawing.mpl; "
            "print(sorted(m for m in ('matplotlib', 'sympy', 'lcapy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, check=True).stdout.strip()
    assert out == "[]"
