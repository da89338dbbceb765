"""Located refusals of the cards of tests/test_cards_ngspice.py: each case marks the expected
position with ``«``; the message names the construct and what to write instead."""
import re

import pytest

from circuits import NetlistError, parse_string

MARK = "«"
HEAD = "errors\nV1 a 0 1\nR1 a b 1k\nC1 b 0 1u\n"
CASES = [
    # .ic / .nodeset
    ("«.ic", r"\.ic needs at least one v\(node\)=value \(write \.ic v\(node\)=value"),
    (".ic «i(a)=1", r"expected v\(node\)=value in \.ic, got 'i\(a\)=1'"),
    (".ic v(a«,b)=1", r"expected v\(node\)=value in \.ic, got ','.*no differences"),
    (".ic v(«0)=1", r"\.ic v\(0\): ground is always 0 V"),
    (".ic v(«zz)=1", r"\.ic v\(zz\): no node 'zz' in the circuit \(nodes: a, b\)"),
    (".ic v(b)={1«/0}", r"in \.ic value of v\(b\) \[V\]: division by zero"),
    (".nodeset v(«q)=1", r"\.nodeset v\(q\): no node 'q'"),
    (".nodeset «v(b)", r"expected v\(node\)=value in \.nodeset, got 'v\(b\)'"),
    (".subckt s p\n.ic v(«q)=1\nR1 p 0 1\n.ends\nX1 a s", r"\.ic v\(x1\.q\): no node 'x1\.q'"),
    # .func
    (".func «f(x) = {g(x)}\n.func g(y) = {f(y)}", r"recursive \.func: f -> g -> f"),
    (".func «sqrt(x) = {x}", r"'sqrt' is a built-in function; choose another name"),
    (".func f(x, «x) = {x}", r"argument 'x' is listed twice"),
    (".func f(x) = {x+«}", r"\.func f: expected a number, name or '\('"),
    (".func f(x) = {x}\n.param p={«f(1, 2)}", r"function f\(x\) takes 1 argument\(s\), got 2"),
    (".func f(x) = {1/x}\nR2 b 0 {«f(0)}", r"in resistor value: division by zero"),
    (".func «f", r"\.func needs a name, its arguments in parentheses and a body"),
    (".func f(x«)", r"\.func f has no body"),
    (".func f(x«) =", r"\.func f has no body"),
    # .csparam
    (".csparam q={«zz}", r"parameter 'q': undefined parameter 'zz'"),
    (".csparam q=1\nR2 b 0 {«q}", r"undefined parameter 'q'"),
    # m=
    ("R2 b 0 1k m=«0", r"R2: the multiplier m must be > 0, got 0"),
    ("C2 b 0 1u m=«{-1}", r"C2: the multiplier m must be > 0, got -1"),
    ("E1 c 0 a 0 2 «m=2", r"E1: ngspice 39 takes no m= on a VCVS \(E\) card"),
    (".subckt s p\nR1 p 0 1\n.ends\nX1 a s m=«-2", r"X1: the multiplier m must be > 0"),
    # the .sp noise flag
    (".sp lin 2 1 2 «2", r"\.sp noise flag must be 0 or 1, got 2 \(write \.sp dec\|oct\|lin N"),
    (".sp lin 2 1 2 1 «x", r"unexpected 'x' after the \.sp noise flag"),
    # .lib without a file (text input: nothing on disk)
    (".lib «nofile.lib tt", r"cannot read library file 'nofile\.lib'"),
    (".lib nofile.lib tt «extra", r"\.lib takes a file and a section name"),
    ("«.lib tt\nR2 b 0 1\n.endl", r"'\.lib tt' defines a library section"),
    ("«.endl", r"\.endl without a library section"),
]


def _position(text: str) -> tuple[str, int, int]:
    before = text[:text.index(MARK)]
    return text.replace(MARK, ""), before.count("\n") + 1, len(before) - before.rfind("\n")


@pytest.mark.parametrize("case", CASES, ids=[re.sub(r"\s+", " ", c[0].replace(MARK, ""))[:40]
                                             for c in CASES])
def test_located_refusal(case, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text, line, col = _position(HEAD + case[0] + "\n")
    with pytest.raises(NetlistError) as info:
        parse_string(text)
    first = info.value.diagnostics[0]
    assert re.search(case[1], first.message), first.message
    assert (first.loc.line, first.loc.col) == (line, col), first.format()


def test_warnings_name_what_ngspice_does():
    net = parse_string(HEAD + ".subckt s p gnd\nR1 p gnd 1k m=2\n.ends\nX1 a 0 s m=3\n"
                       ".ic v(b)=1 v(b)=2\n")
    text = "\n".join(w.format() for w in net.warnings)
    assert "port 'gnd' is ground inside the subcircuit (as ngspice 39)" in text
    assert "m=2 on R1 inside a subcircuit is replaced by the instance's multiplier m=3" in text
    assert ".ic: v(b) given twice; the last value wins" in text
    assert net.ic == (("b", 2.0),)
    assert net.element("R.X1.R1").resistance == pytest.approx(1e3 / 3)
