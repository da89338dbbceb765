"""The teaching page (``python -m circuits.analogy FILE --html OUT.html``) and its parts.

Oracles: the page's own parse as XML, the immittance ``python -m circuits immittance``
prints for the same port, the transmissibility of ``isd.seat.transmissibility`` (one
AC sweep of ``analog``), the netlist's own elements and annotations.  The drawings
are ``circuits.drawing``'s (its own tests check their geometry).
"""
from __future__ import annotations

import importlib.metadata
import json
import re
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import sympy

import netlists
from circuits import parse_file
from circuits import writer as cw
from circuits.analogy import read_mechanical
from circuits.analogy import response as resp
from circuits.analogy.cli import main
from circuits.analogy.page import page_html
from circuits.analogy.page_math import FORMULA_LIMIT, choose_port, formula
from circuits.cli import main as circuits_main
from circuits.errors import NetlistError

ROOT = Path(__file__).resolve().parents[1]
NETS = sorted(p.name for p in netlists.directory().glob("*.net"))
NS = {"h": "http://www.w3.org/1999/xhtml", "s": "http://www.w3.org/2000/svg",
      "m": "http://www.w3.org/1998/Math/MathML"}
F_SOURCE = """F source: a current-controlled current source has no mechanical reading
Vbase base 0 dc 0 ac 1
Lk base seat 1m
Cm seat 0 10
Vs seat x 0
Ff x 0 Vs 2
Rx x 0 1
.ac dec 10 0.1 100
.end
"""


def _keys_of(netlist):
    """The contract's keys: every element, a bundled two-port instance as one box."""
    boxes = {i.name for i in netlist.instances if i.subckt in cw.TWO_PORT_BODIES}
    inside = [e.key for e in netlist.elements
              if not any(e.scope == b or (e.scope or "").startswith(b + ".") for b in boxes)]
    return inside + sorted(boxes)


@pytest.fixture
def registered(monkeypatch):
    """Entry points as the installed package declares them in pyproject.toml (the editable
    install's metadata may predate the declaration)."""
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["entry-points"]
    eps = [importlib.metadata.EntryPoint(n, v, g) for g, d in declared.items() for n, v in d.items()]
    monkeypatch.setattr(importlib.metadata, "entry_points",
                        lambda group=None: [e for e in eps if e.group == group])
    return eps


def _tree(text: str) -> ET.Element:
    assert text.startswith("<!DOCTYPE html>\n")
    return ET.fromstring(text.split("\n", 1)[1])


def _write(tmp_path, name, *extra):
    out = tmp_path / (Path(name).stem + ".html")
    code = main([str(netlists.directory() / name), "--html", str(out), *extra])
    return code, out


# ------------------------------------------------------------------ every bundled netlist
@pytest.mark.parametrize("name", NETS)
def test_every_bundled_netlist_gets_a_page(name, tmp_path, registered, capsys):
    code, out = _write(tmp_path, name)
    err = capsys.readouterr().err
    assert code == 0, err
    assert "Traceback" not in err and f"wrote {out}" in err
    root = _tree(out.read_text(encoding="utf-8"))
    netlist = parse_file(netlists.directory() / name)
    views = {s.get("data-view"): s for s in root.iter(f"{{{NS['s']}}}svg") if s.get("data-view")}
    assert set(views) == {"mechanical", "mobility", "force-voltage"}
    unread = {li.get("data-el") for li in root.iterfind(".//h:ul[@id='unread']/h:li", NS)}
    keys = set(_keys_of(netlist))
    rows = [tr.get("data-el") for tr in root.iterfind(".//h:table[@id='correspondence']//h:tr", NS)
            if tr.get("data-el")]
    assert len(rows) == len(set(rows)) and set(rows) == keys
    for view, svg in views.items():
        drawn = [g.get("data-el") for g in svg.iter(f"{{{NS['s']}}}g")
                 if "el" in (g.get("class") or "").split() and g.get("data-el")]
        assert len(drawn) == len(set(drawn)), view
        assert set(drawn) == set(rows) - (unread if view == "mechanical" else set()), view
    readings = json.loads(root.find(".//h:script[@id='readings']", NS).text)
    assert set(readings) == set(rows) and all("→" in t for t in readings.values())
    assert root.find(".//h:code[@id='netlist-file']", NS).text.endswith(name)
    maths = list(root.iter(f"{{{NS['m']}}}math"))
    # small enough, or its declared network, or the circuit without the loads on one node
    assert maths, err
    declared = any(a.key in ("probe", "output") for a in netlist.annotations)
    assert bool(root.find(".//s:svg[@class='plot']", NS) is not None) == declared


def test_a_gyrator_or_an_f_source_is_listed_unread(tmp_path, capsys):
    bad = tmp_path / "f_source.net"
    bad.write_text(F_SOURCE)
    for path, key, words in ((bad, "ff", "has no mechanical reading"),
                             (netlists.directory() / "gyrator_inductor.net", "x1", "gyrator")):
        out = tmp_path / f"{key}.html"
        assert main([str(path), "--html", str(out)]) == 0
        err = capsys.readouterr().err
        assert re.search(rf"{re.escape(str(path))}:\d+:1: no mechanical reading: {key}: ", err)
        root = _tree(out.read_text())
        items = root.findall(".//h:ul[@id='unread']/h:li", NS)
        assert [li.get("data-el") for li in items] == [key] and words in items[0].text
        mech = root.find(".//s:svg[@data-view='mechanical']", NS)
        assert key not in {g.get("data-el") for g in mech.iter(f"{{{NS['s']}}}g")}
        dual = root.find(".//s:svg[@data-view='force-voltage']", NS)
        assert [g.get("data-el") for g in dual.iter(f"{{{NS['s']}}}g")].count(key) == 1
        # the strict reading (the default) still refuses the netlist
        with pytest.raises(NetlistError, match=words):
            read_mechanical(parse_file(path))


def test_the_tolerant_reading_keeps_the_rest():
    net = parse_file(netlists.directory() / "gyrator_inductor.net")
    r = read_mechanical(net, strict=False)
    assert [(u.key, u.loc.line) for u in r.unread] == [("x1", 31)]
    assert {e.key for e in r.elements} == {e.key for e in net.elements if not e.scope}
    assert read_mechanical(parse_file(netlists.directory() / "two_mass.net"), strict=False).unread == ()


# ------------------------------------------------------------------ files and bad input
def test_refuses_to_overwrite_and_never_writes_over_the_netlist(tmp_path, capsys):
    out = tmp_path / "page.html"
    out.write_text("keep me")
    src = tmp_path / "msd.net"
    src.write_text((netlists.directory() / "mass_spring_damper.net").read_text())
    assert main([str(src), "--html", str(out)]) == 2
    assert out.read_text() == "keep me" and "--force" in capsys.readouterr().err
    assert main([str(src), "--html", str(src), "--force"]) == 2
    assert src.read_text().startswith((netlists.directory() / "mass_spring_damper.net").read_text()[:20])
    assert main([str(src), "--html", str(out), "--force"]) == 0
    assert out.read_text().startswith("<!DOCTYPE html>")


def test_bad_input_is_a_located_error(tmp_path, capsys):
    bad = tmp_path / "bad.net"
    bad.write_text("t\nR1 a 0 oops\n.end\n")
    assert main([str(bad), "--html", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:2:" in err and "Traceback" not in err
    assert not (tmp_path / "x.html").exists()
    msd = str(netlists.directory() / "mass_spring_damper.net")
    assert main([msd, "--html", str(tmp_path / "y.html"), "--port", "nowhere", "0"]) == 2
    assert "'nowhere' is not a node" in capsys.readouterr().err
    assert main([msd, "--port", "base", "0"]) == 2
    assert main([msd, "--html", str(tmp_path / "z.html"), "--dual"]) == 2


# ------------------------------------------------------------------ the formula
def _cli_admittance(path, p, n, capsys, *extra):
    assert circuits_main(["immittance", str(path), "--port", p, n, *extra]) == 0
    text = capsys.readouterr().out
    lines = text.splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("Y(s) = N(s)/D(s)"))
    num, den = (sympy.sympify(lines[k + j].split("=", 1)[1]) for j in (1, 2))
    return num / den


@pytest.mark.parametrize("name,port", [("t_network.net", None), ("two_mass.net", ("seat", "occupant")),
                                       ("seat_isd_network.net", None)])
def test_the_formula_is_what_the_immittance_command_prints(name, port, tmp_path, capsys):
    path = netlists.directory() / name
    extra = ["--port", *port] if port else []
    code, out = _write(tmp_path, name, *extra)
    err = capsys.readouterr().err
    assert code == 0
    p, n = port or re.search(r"port (\S+) – (\S+):", err).groups()
    root = _tree(out.read_text())
    math = next(root.iter(f"{{{NS['m']}}}math"))
    alone = "declared network alone" in "".join(root.find(".//h:section[@id='immittance']",
                                                          NS).itertext())
    assert alone == (name == "seat_isd_network.net")
    page_y = sympy.sympify(math.get("data-y"))
    cli_y = _cli_admittance(path, p, n, capsys, *(["--only", "@network"] if alone else []))
    assert sympy.simplify(page_y - cli_y) == 0
    # and the typeset formula, read back from its MathML, is that Y(s) to the 6 digits shown
    outer = list(math[0])
    typeset = sympy.sympify(_infix(outer[[x.text for x in outer].index("=") + 1]))
    s = sympy.Symbol("s")
    for got, want in zip(sympy.fraction(sympy.cancel(typeset)), sympy.fraction(page_y)):
        g, w = sympy.Poly(got, s).all_coeffs(), sympy.Poly(want, s).all_coeffs()
        np.testing.assert_allclose(np.array(g, float) / float(g[0]),
                                   np.array(w, float) / float(w[0]), rtol=6e-6)


def _infix(node) -> str:
    """Presentation MathML (mrow, mn, mi, mo, msup, mfrac) as sympy text."""
    tag = node.tag.rsplit("}", 1)[-1]
    kids = [_infix(k) for k in node]
    if tag in ("mn", "mi"):
        return node.text
    if tag == "mo":
        return {"\u2062": "*", "\u00b7": "*"}.get(node.text, node.text)
    if tag == "msup":
        return f"({kids[0]})**({kids[1]})"
    if tag == "mfrac":
        return f"(({kids[0]})/({kids[1]}))"
    return "(" + " ".join(kids) + ")"


def test_without_its_load_the_seat_is_its_suspension():
    """Above the limit the seated human (Xh, on the seat node only) is left out, and said."""
    s = sympy.Symbol("s")
    net = parse_file(netlists.directory() / "seat_passive.net")
    assert len(net.elements) > FORMULA_LIMIT
    f = formula(net, choose_port(net))
    assert "without the load xh (seat_human) on seat" in f.scope
    # the spring and damper in parallel, from the values the netlist holds: c + k/s
    r, inv_k = (next(e for e in net.elements if e.key == k).value for k in ("rc1", "lk1"))
    y = sympy.lambdify(s, f.result.expression)
    w = 2j * np.pi * np.array([0.1, 1.0, 10.0, 100.0])   # [rad/s]
    np.testing.assert_allclose(y(w), 1 / r + 1 / (inv_k * w), rtol=1e-13)   # a few roundings
    page = page_html(net, response=None)
    assert "<math" in page.html and "without the load" in page.html


def test_the_mechatronic_seat_formula_is_the_suspension_the_command_prints(capsys):
    path = netlists.directory() / "seat_mechatronic.net"
    net = parse_file(path)
    f = formula(net, choose_port(net))
    assert f.mathml and "xh (seat_human)" in f.scope
    only = "Lk1 Cb0 Xm Re1 Le Re3 Re2 Ce".split()
    assert sympy.simplify(f.result.expression
                          - _cli_admittance(path, "base", "seat", capsys, "--only", *only)) == 0


def test_above_the_limit_the_page_says_why(tmp_path, capsys):
    n = FORMULA_LIMIT // 2 + 1   # an RC ladder of 2n > limit elements, no load to leave out
    cards = [f"R{k} n{k} n{k + 1} 1k\nC{k} n{k + 1} 0 1u" for k in range(n)]
    deck = tmp_path / "ladder.net"
    deck.write_text("ladder\nV1 n0 0 ac 1\n" + "\n".join(cards) + "\n.end\n")
    page = page_html(parse_file(deck), ("n0", "0"), response=None)
    assert "<math" not in page.html and f"more than the {FORMULA_LIMIT} this page solves" in page.html
    short = page_html(parse_file(netlists.directory() / "rc_lowpass.net"), ("in", "0"),
                      response=None)
    assert "short-circuited" in short.html and "<math" not in short.html


# ------------------------------------------------------------------ the plot
def test_the_plot_is_analogs_transmissibility(registered):
    from isd.seat.transmissibility import transmissibility

    net = parse_file(netlists.directory() / "seat_passive.net")
    page = page_html(net)
    data = json.loads(_tree(page.html).find(".//h:script[@id='plot-data']", NS).text)
    freqs = np.array(data["freqs"])
    pick = [0, 57, 150, len(freqs) - 1]
    want = transmissibility(net, freqs[pick], parts=tuple(data["curves"]))
    for part, curve in data["curves"].items():
        np.testing.assert_allclose(np.array(curve)[pick], want[part], rtol=1e-9)
    assert data["base"] == "base" and data["source"] == "Vbase"


def test_without_a_provider_the_page_says_so(monkeypatch):
    monkeypatch.setattr(importlib.metadata, "entry_points", lambda group=None: [])
    assert resp.provider() is None
    page = page_html(parse_file(netlists.directory() / "seat_passive.net"))
    assert "needs the analog package" in page.html and 'class="plot"' not in page.html


def test_the_provider_is_found_by_entry_point_and_a_broken_one_skipped(monkeypatch, registered):
    from analog.frequency_response import respond

    assert resp.provider() is respond
    broken = importlib.metadata.EntryPoint("0broken", "no_such_module:f", resp.GROUP)
    monkeypatch.setattr(importlib.metadata, "entry_points",
                        lambda group=None: [broken, *registered] if group == resp.GROUP else [])
    assert resp.provider() is respond


def test_the_port_is_the_declared_one_else_the_networks_else_the_first_sources(tmp_path):
    import shutil

    from circuits.analogy.page_math import choose_port

    shutil.copytree(netlists.directory() / "lib", tmp_path / "lib")
    text = (netlists.directory() / "seat_isd_network.net").read_text()
    (tmp_path / "a.net").write_text(text.replace("*@ sws base seat\n", ""))
    port = choose_port(parse_file(tmp_path / "a.net"))
    assert (port.p, port.n, port.removed) == ("base", "seat", None) and "network" in port.why
    (tmp_path / "b.net").write_text(text.replace("*@ sws base seat\n", "").replace(
        "*@ network Rc11 Lk11 Rc33 Rc22 Cb1\n", ""))
    port = choose_port(parse_file(tmp_path / "b.net"))
    assert (port.p, port.n, port.removed) == ("base", "0", "vbase") and "Vbase" in port.why
    port = choose_port(parse_file(tmp_path / "b.net"), ("SEAT", "gnd"))
    assert (port.p, port.n, port.removed) == ("seat", "0", None)


def test_a_network_with_no_dual_still_gets_its_page(monkeypatch):
    from circuits.analogy import MechanicalError, MechanicalNetwork

    def refuse(self, *a, **k):
        raise MechanicalError("k1: a name the dual cannot use")

    monkeypatch.setattr(MechanicalNetwork, "to_force_voltage", refuse)
    page = page_html(parse_file(netlists.directory() / "two_mass.net"), response=None)
    dual = _tree(page.html).find(".//s:svg[@data-view='force-voltage']", NS)
    keys = [g.get("data-el") for g in dual.iter(f"{{{NS['s']}}}g") if g.get("data-el")]
    assert sorted(keys) == sorted(e.key for e in parse_file(netlists.directory()
                                                             / "two_mass.net").elements)
    assert "no force–voltage dual: k1: a name the dual cannot use" in page.html
