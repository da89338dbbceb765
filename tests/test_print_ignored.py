""".print outputs ngspice 39 cannot read, and the small .param/.subckt quirks it runs.

ngspice 39 never stops for a .print card: an output it cannot read is "can't parse '…':
ignored" and nothing of that line is printed (checked live here); the card is ignored with
a located warning (circuits.printcheck).  The quirks (one-argument max/min, a .param that
is not real, an undeclared subcircuit parameter, a port listed twice) are checked against
one ngspice run.
"""
from __future__ import annotations

import re
import subprocess

import pytest

from analog.ngspice import run
from analog.op import op
from circuits import NetlistError, parse_string

MARK = "«"

#: Each unreadable form, and what ngspice 39 says of it at parse time (checked live).
UNREADABLE = [
    ("i(*)", "*#branch"), ("p(*)", "*"), ("W(*)", "*"), ("ID(*)", "*"),
    ("V(x1:n1)", "x1:n1"), ("file=foo.prn", "file={foo.prn}"), ("N(bogo)", "bogo"),
    ("VOLT0", "volt0"), ("i(I1)", "i1#branch"), ("i(R1)", "r1#branch"),
]
PRINT_DECK = """print forms
V1 1 0 DC 1
R1 1 2 1k
R2 2 0 1k
I1 0 2 DC 1m
.op
.tran 1u 3u
{cards}.print tran v(2) i(V1)
.end
"""


@pytest.mark.ngspice
def test_unreadable_print_cards_are_ignored_as_ngspice(ngspice, tmp_path):
    cards = "".join(f".print tran v(1) {form}\n" for form, _ in UNREADABLE)
    cards += ".print tran v(1) v(2)+unk\n.print homotopy v(2)\n"
    text = PRINT_DECK.format(cards=cards)
    deck = tmp_path / "p.cir"
    deck.write_text(text)
    out = subprocess.run([ngspice, "-b", str(deck)], capture_output=True, text=True,
                         cwd=tmp_path, timeout=60)
    out = out.stdout + out.stderr
    for _, said in UNREADABLE:
        assert f"can't parse '{said}': ignored" in out, said
    assert "no homotopy analysis found" in out
    # only the last card's table is printed: ngspice prints nothing of the others
    heads = re.findall(r"^Index\s+time\s+(.*)$", out, re.MULTILINE)
    assert {h.split()[0] for h in heads} == {"v(2)"}
    net = parse_string(text)
    assert [[p.text for p in s.outputs] for s in net.prints] == [["v(2)", "i(v1)"]]
    ignored = [w for w in net.warnings if "the card is ignored" in w.message]
    assert sorted(w.loc.line for w in ignored) == list(range(8, 8 + len(UNREADABLE) + 2))
    ref = run(text, executable=ngspice).op  # the analyses run as in ngspice
    got = op(net)
    for p in ("v(1)", "v(2)", "i(v1)"):
        assert got[p] == pytest.approx(ref[p][0], rel=1e-12), p


@pytest.mark.parametrize("body, pattern", [
    (".print tran «vm(a)", r"vm\(a\): magnitude/phase modifiers are for \.print ac"),
    (".print noise «vm(a)", r"vm\(a\): magnitude/phase modifiers are for \.print ac"),
    (".print ac v(a) «i(R1)", r"i\(r1\): R1 has no branch current"),
    (".print ac «i(Vq)", r"i\(vq\): no such element"),
    (".print «homotopy v(a)", r"\.print analysis must be one of ac, tran, noise, op, dc"),
    ("«.print ac", r"\.print needs an analysis type and at least one output"),
    (".print ac «v(a", r"'v\(' is not closed"),
    (".print ac «v()", r"v\(\) takes one or two nodes"),
    (".print ac «i(a,b)", r"i\(\) takes one element"),
    (".print ac «q(a)", r"expected an output like v\(node\)"),
    (".print ac «VOLT0", r"expected an output like v\(node\), v\(a,b\) or i\(Vname\), got 'VOLT0'"),
    (".print tran «p(*)", r"in the \.print output 'p\(\*\)': expected a number"),
    (".print tran «file=x.prn", r"got 'file'"),
    (".print ac v(a) «V(x1:n1)", r"v\(x1:n1\): no node 'x1:n1' in the netlist"),
    (".print noise «log(onoise)", r"got 'log'"),
    (".print noise «{onoise*2}", r"expression outputs are for \.print tran, ac and dc"),
    (".print ac «{v(a)+unk}", r"'unk' is neither an output"),
    (".plot ac «i(*)", r"i\(\*\): no such element"),
])
def test_unreadable_print_warning_is_located(body, pattern):
    before = body[:body.index(MARK)]
    text = f"t\nV1 a 0 1\nR1 a 0 1\n{body.replace(MARK, '')}\n.ac dec 1 1 10\n.end\n"
    net = parse_string(text)
    (w,) = [w for w in net.warnings if "the card is ignored" in w.message]
    assert re.search(pattern, w.message), w.message
    assert (w.loc.line, w.loc.col) == (4, len(before) + 1), w.format()
    assert "ngspice 39 cannot read it" in w.message and not net.prints


QUIRKS = """quirks
.param a={max(0.25)+10} b={max(7)} c={min(0.5)} d={min(2)} r0={log10(-1)} r1={r0*2}
V1 1 0 DC 1
R1 1 0 {a}
R2 1 0 {b}
R3 1 0 {c}
R4 1 0 {d}
X1 1 2 dup
R9 2 0 1
X2 1 3 sr r=3 zz=4
R10 3 0 1
.subckt dup b b
r1 b 0 2
.ends
.subckt sr p q r=10
r1 p q {r}
.ends
.op
.end
"""


@pytest.mark.ngspice
def test_param_and_subckt_quirks_as_ngspice(ngspice):
    ref = run(QUIRKS, executable=ngspice).op
    net = parse_string(QUIRKS)
    got = op(net)
    # 1/11 + 1/7 + 1/0.5 + 1/1 (max(x) = max(x, 1), min(x) = min(x, 1)) + 1/2 (the dup
    # port is node 1, its first listing) + 1/4 (r=3 taken, zz ignored)
    assert got["i(v1)"] == pytest.approx(-(1 / 11 + 1 / 7 + 2 + 1 + 0.5 + 0.25), rel=1e-14)
    for p in ("v(1)", "v(2)", "v(3)", "i(v1)"):
        assert got[p] == pytest.approx(ref[p][0], rel=1e-12, abs=1e-15), p
    messages = [w.message for w in net.warnings]
    for m in ("max() with one argument", "min() with one argument",
              "parameter 'r0': log10() is undefined for -1.0: not a real number",
              "parameter 'r1': parameter 'r0' is not a real number",
              "port 'b' is listed twice", "no parameter 'zz' (declared: r); ignored"):
        assert any(m in w for w in messages), m


@pytest.mark.parametrize("body, pattern", [
    # ngspice 39: "unknown parameter (nan)", simulation interrupted (checked live)
    (".param r0={log10(-1)}\nR2 a 0 {«r0}", r"in resistor value: parameter 'r0' is not a "
     r"real number \(log10\(\) is undefined for -1.0\); ngspice 39 stops here too"),
    # ngspice 39: "Undefined parameter [v]", fatal (checked live)
    (".param p={«v(a)+1}", r"parameter 'p': v\(\) is a circuit quantity"),
    # ngspice 39 makes this C a B source with an integrator (inpcom.c): not supported
    # (an R is: tests/test_solution_dependent.py)
    ("C2 a 0 {«V(a)*1n}", r"v\(\) is a circuit quantity, unknown when this value"),
])
def test_values_ngspice_stops_on_are_refused(body, pattern):
    lines = body.split("\n")
    k = next(i for i, ln in enumerate(lines) if MARK in ln)
    text = "t\nV1 a 0 1\nR1 a 0 1\n" + body.replace(MARK, "") + "\n.op\n.end\n"
    with pytest.raises(NetlistError) as info:
        parse_string(text)
    (d,) = info.value.diagnostics
    assert re.search(pattern, d.message), d.message
    assert (d.loc.line, d.loc.col) == (4 + k, lines[k].index(MARK) + 1), d.format()
