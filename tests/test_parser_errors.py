"""Every error path: a NetlistError whose diagnostics have the right line, column and message.

Each case marks the expected position with ``«`` in the netlist text; the marker
is removed before parsing, and its line and column are the oracle.
"""
import re
from pathlib import Path

import pytest

from circuits import NetlistError, parse_file, parse_string

MARK = "«"


def expected_position(text: str) -> tuple[str, int, int]:
    """Remove the marker; return the clean text and the marker's 1-based line, column."""
    assert text.count(MARK) == 1, "exactly one marker per case"
    before = text[:text.index(MARK)]
    line = before.count("\n") + 1
    col = len(before) - (before.rfind("\n") + 1) + 1
    return text.replace(MARK, ""), line, col


def errors_of(text: str, **kw):
    with pytest.raises(NetlistError) as info:
        parse_string(text, **kw)
    return info.value.diagnostics


# (netlist body after the title line, message regex, more errors allowed?)
CASES = [
    # unsupported things, named with the line
    ("«Q1 c b e mod", r"'Q1' is a bipolar transistor \(BJT\): not supported; BJTs, MOSFETs"),
    ("D1 a 0 «dmod", r"D1: no \.model 'dmod' \(a D model, junction diode\) is defined"),
    ("«M1 d g s b nmos", r"'M1' is a MOSFET: not supported; .*out of scope"),
    ("«A1 a b mod", r"'A1' \(XSPICE code model\)"),
    ("S1 a b c d «sw", r"S1: no \.model 'sw' \(a SW model"),
    ("«Y1 a 0 b 0 z0=50", r"'Y1' \(transmission line\)"),
    ("«.foo bar", r"unsupported card '\.foo' \(supported: \.param, .*\.ac"),
    (".model dmod «npn", r"\.model dmod npn: the bipolar transistor \(BJT\) is not supported"),
    (".ic v(«a)=1", r"\.ic v\(a\): no node .a. in the circuit"),
    ("«.endc", r"\.endc without \.control"),
    ("«{1} a b", r"expected an element name or a dot card .* got '\{1\}'"),
    # values
    ("R1 a b «abc", r"'abc' is not a number for the resistor value; .*write \{abc\}"),
    ("R1 a b «0", r"zero resistance"),
    ("R1 a b {1«/0}", r"in resistor value: division by zero"),
    ("R1 a b { 2 * «sqrt(-1)}", r"sqrt\(\) is undefined for -1"),
    ("R1 a b {2*«k}", r"undefined parameter 'k'"),
    ("C1 a b '1+«foo(2)'", r"unknown function 'foo'"),
    ("L1 a b {(1+2«}", r"expected '\)', got end of expression"),
    ("R1 a b {«}", r"empty expression"),
    ("R1 a b «1e$", r"'1e\$' is not a number"),
    # fields
    ("R1 a b«", r"too few fields: expected R1 n1 n2 value"),
    ("G1 a 0 b«", r"too few fields: expected G1 n\+ n- nc\+ nc- gain"),
    ("R1 a b 1 «tc=1", r"unsupported parameter 'tc' for R1"),
    ("R1 a b 1 «ic=1", r"unsupported parameter 'ic' for R1"),
    ("L1 a b 1 «foo=2", r"unsupported parameter 'foo' for L1 \(supported: dtemp, ic, tc1, tc2\)"),
    ("C1 a b 1 «ic", r"expected key=value in C1, got 'ic'"),
    ("R1 a «( 1", r"expected a node name, got '\('"),
    ("E1 a 0 b 0 2 «3", r"only the linear form 'E1 n\+ n- nc\+ nc- gain'"),
    ("F1 a 0 Vs 2 «3\nVs a 0 0", r"only the linear form"),
    # controlled sources and coupling refer to real elements
    ("F1 a 0 «R9 2\nR9 a 0 1", r"controlling element 'R9' is a Resistor; it must be a voltage"),
    ("H1 a 0 «Vx 2", r"controlling element 'Vx' does not exist"),
    ("F1 a 0 «{} 2", r"expected the name of the controlling voltage source"),
    ("K1 L1 «L2 0.5\nL1 a 0 1", r"K1: 'L2' does not exist; K couples two inductors"),
    ("K1 «R1 L1 0.5\nL1 a 0 1\nR1 a 0 1", r"'R1' is a Resistor"),
    ("K1 L1 «L1 1\nL1 a 0 1", r"couples 'L1' with itself"),
    # sources
    ("V1 a 0 «foo", r"unexpected 'foo' in source \(expected DC, AC, SIN, EXP, PULSE, PWL, SFFM, AM or TRNOISE\)"),
    ("V1 a 0 1 «2", r"unexpected '2' in source"),
    ("V1 a 0 «DC", r"DC needs a value"),
    ("V1 a 0 AC 1 2 «3", r"unexpected '3' in source"),
    ("V1 a 0 «SIN(0)", r"SIN takes 2 to 6 values \(vo va freq td theta phase\), got 1"),
    ("V1 a 0 «PULSE(1 2 3 4 5 6 7 8 9)", r"PULSE takes 2 to 8 values \(v1 v2 td tr tf pw per np\), got 9"),
    ("V1 a 0 PULSE(0 1 1m «-1m 1m 2m 4m)", r"PULSE rise time tr must be >= 0 s, got -0\.001 \(ngspice 39 aborts"),
    ("V1 a 0 SIN(0 1 «a)", r"'a' is not a number for the SIN freq; .*write \{a\}"),
    ("V1 a 0 PWL(0 0 1 1 «0.5 2)", r"PWL times must increase: 0\.5 s after 1 s"),
    ("V1 a 0 PWL(0 0 «0 1)", r"PWL times must increase"),
    ("V1 a 0 «PWL(0 0 1)", r"PWL needs pairs of time value, got 3"),
    ("V1 a 0 TRNOISE(1 1m 0 «-1)", r"1/f amplitude namp must be >= 0"),
    ("V1 a 0 TRNOISE(1 «0)", r"sample interval nt must be > 0"),
    ("V1 a 0 SIN«(0 1 1k", r"'\(' of SIN is not closed"),
    ("V1 a 0 SIN(0 1) «PULSE(0 1)", r"one transient waveform"),
    ("V1 a 0 PWL file=«nope.txt", r"cannot read PWL file 'nope\.txt': No such file"),
    ("V1 a 0 PWL «file", r"write PWL file=<name>"),
    ("V1 a 0\n+ SIN(0 1 «foo)", r"'foo' is not a number for the SIN freq"),
    # parameters
    (".param «1a=3", r"'1a' cannot be a parameter name"),
    (".param «a-b=3", r"'a-b' cannot be a parameter name"),
    (".param «pi=3", r"'pi' is a built-in constant"),
    (".param «a", r"expected name=value in \.param, got 'a'"),
    (".param «a=", r"expected name=value"),
    ("«.param", r"\.param needs name=value"),
    (".param «a={b} b={a}", r"circular parameter definition: a -> b -> a"),
    (".param «a={a+1}", r"circular parameter definition: a -> a"),
    (".param x=1 «a={b} b={c*x} c={a}", r"circular parameter definition: a -> b -> c -> a"),
    (".param a={1 +«}", r"parameter 'a': expected a number, name or '\(', got end of expression"),
    (".param a = 2 * «b", r"parameter 'a': undefined parameter 'b'"),
    (".param a=«\"s\"", r"string values are not supported"),
    (".param a={«circular}", r"parameter 'a': undefined parameter 'circular'"),
    (".param a=1 b=1«/0", r"parameter 'b': division by zero"),
    # where ngspice 39 would compute something else, refuse instead of guessing
    (".param a=«2.5mil", r"parameter 'a': '2\.5mil': ngspice 39 reads 'mil' as milli"),
    ("R1 a b {«1mil*2}", r"in resistor value: '1mil': ngspice 39 reads 'mil' as milli"),
    (".param a={2^3«^2}", r"chained power .* add parentheses"),
    # lexical
    ("R1 a b «{1+2", r"unbalanced '\{': expression is not closed on this line"),
    ("R1 a b «\"x", r"unterminated \"quote\""),
    ("R1 a b 1«}", r"unbalanced '\}'"),
    ("«+ R1 a b 1", r"continuation line '\+' with nothing to continue"),
    # analysis cards
    (".ac «foo 10 1 2", r"sweep type must be dec, oct or lin, got 'foo'"),
    (".ac dec «1.5 1 2", r"number of points must be a positive integer, got 1\.5"),
    (".ac dec «0 1 2", r"positive integer"),
    (".ac dec 10 2 «1", r"fstop \(1 Hz\) is below fstart \(2 Hz\)"),
    (".ac dec 10 «0 1", r"a dec sweep needs fstart > 0 Hz"),
    (".ac lin 10 «-1 1", r"fstart must be >= 0 Hz"),
    (".ac dec 10 1 2 «3", r"unexpected '3' after \.ac sweep"),
    ("«.ac dec", r"\.ac needs: dec\|oct\|lin points fstart fstop"),
    (".ac dec 10 1 {1«/0}", r"in stop frequency \[Hz\]: division by zero"),
    (".tran «0 1", r"tstep must be > 0 s"),
    ("«.tran 1m", r"\.tran needs: tstep tstop"),
    (".tran 1m 1 «2", r"need 0 <= tstart < tstop"),
    (".tran 1m 1 0 «-1", r"tmax must be > 0 s"),
    (".tran 1m «abc", r"'abc' is not a number for the tstop \[s\]"),
    (".noise v(a) «R1 dec 10 1 2\nR1 a 0 1", r"\.noise input must be a V or I source, got 'R1'"),
    (".noise «i(V1) V1 dec 10 1 2\nV1 a 0 1", r"\.noise output must be v\(out\)"),
    ("«.noise v(a) Vq dec 10 1 2\nR1 a 0 1", r"input source 'Vq' is not an independent"),
    ("«.noise v(zz) V1 dec 1 1 2\nV1 a 0 1", r"\.noise: no node 'zz'"),
    ("«.noise", r"\.noise needs"),
    # .print cards ngspice 39 cannot read are ignored with a warning: tests/test_print_ignored.py
    (".op «1", r"\.op takes no arguments"),
    (".options «(", r"unexpected '\(' in \.options"),
    (".options a«=", r"option 'a=' needs a value"),
    # subcircuits
    ("«.ends", r"\.ends without \.subckt"),
    ("«.subckt s a b\nR1 a b 1", r"\.subckt 's' is not closed by \.ends"),
    ("«.subckt\n.ends", r"\.subckt needs a name"),
    (".subckt s a b\n«X1 a b s\n.ends\nX1 n 0 s", r"recursive subcircuit: s -> s"),
    (".subckt s a b\nX1 a b t\n.ends\n.subckt t a b\n«X1 a b s\n.ends\nX1 n 0 s",
     r"recursive subcircuit: s -> t -> s"),
    (".subckt s a b\n«.ac dec 1 1 2\nR1 a b 1\n.ends\nX1 n 0 s", r"\.ac inside a \.subckt"),
    ("«X1 n s\n.subckt s a b\nR1 a b 1\n.ends", r"X1: subcircuit 's' has 2 port\(s\) \(a b\), "
     r"got 1 node"),
    ("X1 a b «nosub", r"unknown subcircuit 'nosub' \(known: none defined\)"),
    ("X1 a b «nosub\n.subckt s1 a b\n.ends", r"unknown subcircuit 'nosub' \(known: s1\)"),
    ("«X1", r"expected X<name> nodes"),
    (".subckt s a b\nR1 a b 1\n.ends\nX1 n 0 s «q=2",
     r"subcircuit 's' has no parameter 'q' \(declared: none\): remove it or declare it"),
    (".subckt s a b r=1\nR1 a b {r}\n.ends\nX1 n 0 s r={1«/0}", r"in parameter 'r': division by zero"),
    (".subckt s a b r={1«/0}\nR1 a b {r}\n.ends\nX1 n 0 s", r"parameter 'r': division by zero",
     True),
    (".subckt s a b r={«nope}\nR1 a b {r}\n.ends\nX1 n 0 s",
     r"parameter 'r': undefined parameter 'nope'", True),
    (".subckt s a b\n.param q={«z*2}\nR1 a b {q}\n.ends\nX1 n 0 s",
     r"parameter 'q': undefined parameter 'z'", True),
    ("X1 n 0 s\n«X1 n 0 s\n.subckt s a b\nR1 a b 1\n.ends", r"duplicate instance name 'X1'"),
    # names
    ("R1 a 0 1\n«R1 b 0 2", r"duplicate element name 'R1' \(first defined at line 2\)"),
    ("r1 a 0 1\n«R1 b 0 2", r"duplicate element name 'R1'"),
    (".subckt s a b\nR1 a b 1\n«R1 a b 2\n.ends\nX1 n 0 s", r"duplicate element name 'r\.x1\.r1'"),
    # includes
    (".include «nonexist.inc", r"cannot include 'nonexist\.inc': No such file or directory"),
    (".include«", r"\.include takes exactly one file name"),
    (".include a «b", r"\.include takes exactly one file name"),
]


def _ids(case) -> str:
    return re.sub(r"\s+", " ", case[0].replace(MARK, ""))[:40]


@pytest.mark.parametrize("case", CASES, ids=[_ids(c) for c in CASES])
def test_error_line_column_and_message(case, tmp_path):
    body, pattern = case[0], case[1]
    more = len(case) > 2 and case[2]
    text, line, col = expected_position("test circuit\n" + body + "\n")
    # a path in a scratch directory: relative file names must not find anything
    diags = errors_of(text, path=str(tmp_path / "case.net"))
    assert all(d.severity == "error" for d in diags)
    if not more:
        assert len(diags) == 1, [d.format() for d in diags]
    first = diags[0]
    assert re.search(pattern, first.message), first.message
    assert (first.loc.line, first.loc.col) == (line, col), first.format()
    assert first.loc.path == str(tmp_path / "case.net")
    assert first.loc.text == text.split("\n")[line - 1]


def test_message_format_with_source_line_and_caret(tmp_path):
    path = tmp_path / "bad.net"
    path.write_text("bad netlist\n* comment\nR1 a b abc\n")
    with pytest.raises(NetlistError) as info:
        parse_file(path)
    expected = (f"{path}:3:8: error: 'abc' is not a number for the resistor value; "
                "to use a parameter write {abc}\n"
                "    R1 a b abc\n"
                "           ^")
    assert str(info.value) == expected
    assert info.value.diagnostics[0].format() == expected
    assert info.value.diagnostics[0].format(show_source=False) == expected.split("\n")[0]


def test_caret_under_the_expression_error_with_tabs():
    text = "t\nR1\ta\tb\t{ 1 +  /2}\n"
    (d,) = errors_of(text)
    assert (d.loc.line, d.loc.col) == (2, 15)
    head, src, caret = d.format().split("\n")
    assert head.startswith("<string>:2:15: error: in resistor value: expected a number")
    assert src == "    R1 a b { 1 +  /2}"  # a tab is one column, as counted
    assert caret == "    " + " " * 14 + "^"
    assert src[caret.index("^")] == "/"


def test_netlist_error_is_a_value_error():
    with pytest.raises(ValueError):
        parse_string("t\nQ1 a b c m\n")


def test_several_errors_in_one_file_are_all_reported_in_line_order():
    text = ("t\n"
            ".pz zz 0 a 0 vol pz\n"    # 2: checked last, reported in order
            "R1 a b xyz\n"             # 3
            "Q1 c b e mod\n"           # 4
            ".param p={1/0}\n"         # 5
            "C1 a 0 1u\n"
            "L1 a 0 {undefined}\n"     # 7
            ".tran 0 1\n"              # 8
            ".bogus\n")                # 9
    diags = errors_of(text)
    assert [d.loc.line for d in diags] == [2, 3, 4, 5, 7, 8, 9]
    assert [d.loc.col for d in diags] == [1, 8, 1, 12, 9, 7, 1]
    message = str(NetlistError(diags))
    assert message.count("error:") == 7


def test_warnings_are_not_errors():
    """A 1M warning does not make a file fail, and is not among a failing file's errors."""
    text = "t\nR1 a 0 1M\n"
    assert len(parse_string(text).warnings) == 1
    diags = errors_of(text + "R2 a 0 nope\n")
    assert len(diags) == 1 and diags[0].loc.line == 3


def test_error_in_a_subckt_body_is_reported_once_at_the_body_line():
    text = ("t\n.subckt s a b\n"
            "R1 a b {zz}\n"           # 3
            ".ends\nX1 n 0 s\nX2 n 0 s\nX3 m 0 s\n")
    (d,) = errors_of(text)
    assert (d.loc.line, d.loc.col, d.message) == (3, 9, "in resistor value: undefined "
                                                  "parameter 'zz'")


def test_error_in_an_included_file_names_that_file(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "parts.inc").write_text("* parts\nR5 a 0 5\nC5 a 0 five\n")
    main = tmp_path / "main.net"
    main.write_text("main\n.include sub/parts.inc\nR1 a 0 1\nR2 a 0 {1/0}\n")
    with pytest.raises(NetlistError) as info:
        parse_file(main)
    inc, top = info.value.diagnostics if "parts" in info.value.diagnostics[0].loc.path \
        else reversed(info.value.diagnostics)
    assert Path(inc.loc.path).resolve() == (tmp_path / "sub" / "parts.inc").resolve()
    assert (inc.loc.line, inc.loc.col) == (3, 8) and "'five'" in inc.message
    assert inc.loc.text == "C5 a 0 five"
    assert top.loc.path == str(main) and (top.loc.line, top.loc.col) == (4, 10)


def test_missing_include_inside_included_file_points_at_the_name(tmp_path):
    (tmp_path / "a.inc").write_text("R1 a 0 1\n.include   missing.inc\n")
    (tmp_path / "main.net").write_text("t\n.include a.inc\n")
    with pytest.raises(NetlistError) as info:
        parse_file(tmp_path / "main.net")
    (d,) = info.value.diagnostics
    assert (d.loc.line, d.loc.col) == (2, 12) and "missing.inc" in d.message


def test_include_cycle_of_a_file_with_itself(tmp_path):
    (tmp_path / "self.net").write_text("t\nR1 a 0 1\n.include self.net\n")
    with pytest.raises(NetlistError) as info:
        parse_file(tmp_path / "self.net")
    (d,) = info.value.diagnostics
    assert "include cycle: self.net -> self.net" in d.message
    assert (d.loc.line, d.loc.col) == (3, 10)


def test_unreadable_netlist_file(tmp_path):
    with pytest.raises(NetlistError, match="cannot read netlist"):
        parse_file(tmp_path / "nope.net")
    with pytest.raises(NetlistError, match="cannot read netlist"):
        parse_file(tmp_path)  # a directory


def test_pwl_file_errors_name_the_file_line(tmp_path):
    (tmp_path / "w.txt").write_text("0 0\n1 1\n0.5 2\n")
    (tmp_path / "x.txt").write_text("0 0\n1 one\n")
    (tmp_path / "y.txt").write_text("0 0 0\n")
    (tmp_path / "z.txt").write_text("* nothing\n")
    for name, message in [("w.txt", r"w\.txt:3: PWL times must increase"),
                          ("x.txt", r"x\.txt:2: .*'one'"),
                          ("y.txt", r"y\.txt:1: expected 'time value'"),
                          ("z.txt", r"PWL file 'z\.txt' has no points")]:
        text = f"t\nV1 a 0 PWL file={name}\nR1 a 0 1\n"
        (d,) = errors_of(text, path=str(tmp_path / "m.net"))
        assert re.search(message, d.message), d.message
        assert (d.loc.line, d.loc.col) == (2, 17)


def test_first_line_is_never_parsed_even_when_wrong():
    """A broken first line is the title: no error, but it does not vanish silently."""
    n = parse_string("R1 a b {{{\nR2 a 0 1\n")
    assert n.title == "R1 a b {{{" and [e.name for e in n.elements] == ["R2"]
    assert [(w.loc.line, w.loc.col) for w in n.warnings] == [(1, 1)]
