"""Robustness: any text either parses or raises NetlistError; nothing else escapes.

Random text and mutations of valid netlists (tokens deleted, duplicated,
swapped or replaced, random characters inserted, truncation) are fed to
``parse_string``.  An IndexError, KeyError, RecursionError, ZeroDivisionError,
OverflowError... is a bug in the front end.
"""
import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from circuits import Netlist, NetlistError, parse_string
from circuits.errors import Diagnostic
from circuits.expr import ExprError, evaluate, parse_expr
from circuits.units import ValueSyntaxError, format_value, parse_value

SETTINGS = settings(max_examples=150, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow])

SEEDS = [
    """seat suspension, mobility analogy
.param m=80 k=15k c={2*sqrt(k*m)*0.3} b=50
.include parts.inc
Vroad road 0 DC 0 AC 1 0 PWL(0 0 1m 1 2m 0)
Lk road seat {1/k}
Rc road seat {1/c} ; damper
Cb road seat {b} $ inerter
Cm seat 0 {m}
Xisd road seat spring_damper kk=20k cc={c}
Iforce seat 0 SIN(0 1 2 0 0 0)
.ac dec 20 0.1 100
.tran 1m 1 0 1m uic
.noise v(seat) Vroad dec 10 1 100 5
.print ac vdb(seat) v(seat,road) vp(seat)
.options reltol=1e-6 method=gear
.end
""",
    """controlled sources
V1 in 0 DC 1 AC 1 90
Vsense in mid 0
R1 mid out 1k
E1 e 0 out 0 {gain}
G1 g 0 out 0 1m
F1 f 0 Vsense 2
H1 h 0 Vsense 50
Rl1 e 0 1k
Rl2 g 0 1k
Rl3 f 0 1k
Rl4 h 0 1k
L1 out 0 1m ic=0
L2 e 0 2m
K1 L1 L2 0.5
C1 out 0 1u ic=0
.param gain = 2 * 5
.op
.print op v(out) i(V1)
""",
    """sources and waveforms
V1 a 0 PULSE(0 1 1n 1n 1n 5u 10u)
V2 b 0 SIN 0 1 1k
I1 c 0 TRNOISE(1 1m 0 0)
V3 d 0 PWL file=wave.txt
R1 a b 1
R2 b c 1meg
R3 c d 1M
R4 d 0 2.5mil
.control
run
.endc
.subckt div top bot mid params: ratio=0.5 rt=1k
R1 top mid {rt*(1-ratio)}
R2 mid bot {rt*ratio}
.param half={ratio/2}
C1 mid bot {half*1u}
.ends div
X1 a 0 m div ratio=0.25
X2 a 0 n div
.tran 1u 100u
.print tran v(m) v(n)
""",
]

INCLUDE = """* included parts
.subckt spring_damper a b params: kk=10k cc=100
L1 a b {1/kk}
R1 a b {1/cc}
.ends
"""

VOCAB = ["(", ")", "{", "}", "=", ",", "'", '"', "+", "\n", "\n+ ", " ; ", " $ ", "*",
         ".subckt", ".ends", ".param", ".include", ".end", ".control", ".endc", ".title",
         ".ac", ".tran", ".noise", ".op", ".print", ".options", ".model",
         "X1", "R9", "L9", "C9", "V9", "E9", "F9", "K9", "Q1", "B1", "0", "gnd", "params:",
         "1M", "1meg", "1e999", "-1", "0", "{1/0}", "{a}", "{sqrt(-1)}", "{((((1))))}", "dec",
         "lin", "file=", "parts.inc", "wave.txt", "v(", "i(", "vdb(", "DC", "AC", "SIN(",
         "PULSE(", "PWL(", "TRNOISE(", "uic", "\t", "\x00", "é", "\r",
         # shapes that crashed earlier versions: empty braces/quotes where a name is
         # expected, exponents beyond Decimal's range, NUL in file names, a bare
         # .subckt, a parameter called like an internal message
         "{}", "''", '""', "\n{} ", '\n"" ', "1e999999999k", "1e99999999999999999999mil",
         '"a\x00b"', "\n.subckt\n", "{circular}", "{has}", "\nF9 a b {} 1\n",
         "\nK9 {} L9 1\n", "\n.noise v(a) {} dec 1 1 2\n", "\nX9 a b\n"]


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """A directory holding the files the seed netlists include."""
    d = tmp_path_factory.mktemp("fuzz")
    (d / "parts.inc").write_text(INCLUDE)
    (d / "wave.txt").write_text("0 0\n1m 1\n2m 0.5\n")
    return d


def _located_in(d: Diagnostic, path: str, lines: list[str]) -> None:
    """A diagnostic about the fuzzed file points into it: its line exists, its
    source text is that line, and its column is within the line (or just past it)."""
    if d.loc.path != path:
        return  # an included file
    assert 1 <= d.loc.line <= max(1, len(lines)), d
    line = lines[d.loc.line - 1] if lines else ""
    assert d.loc.text == line, d
    assert 1 <= d.loc.col <= len(line) + 1, d


def check(text: str, workdir) -> None:
    """``parse_string`` returns a Netlist or raises a well-formed NetlistError."""
    path = str(workdir / "fuzz.net")
    lines = re.split(r"\r\n|\r|\n", text)  # physical lines, as an editor numbers them
    try:
        net = parse_string(text, path=path)
    except NetlistError as exc:
        assert exc.diagnostics, "a NetlistError must carry diagnostics"
        for d in exc.diagnostics:
            assert isinstance(d, Diagnostic) and d.severity == "error"
            _located_in(d, path, lines)
            assert isinstance(d.format(), str)
        return
    assert isinstance(net, Netlist)
    for w in net.warnings:
        assert w.severity == "warning"
        _located_in(w, path, lines)


def test_seeds_are_valid(workdir):
    """The mutation corpus starts from netlists that parse (else mutations test little)."""
    for seed in SEEDS:
        net = parse_string(seed, path=str(workdir / "seed.net"))
        assert len(net.elements) >= 5


def _tokens(text: str) -> list[str]:
    return re.findall(r"\s+|[(){}=,'\"]|[^\s(){}=,'\"]+", text)


@st.composite
def mutated(draw):
    toks = _tokens(draw(st.sampled_from(SEEDS)))
    for _ in range(draw(st.integers(1, 6))):
        if not toks:
            break
        op = draw(st.sampled_from(["delete", "duplicate", "swap", "replace", "insert",
                                   "chars"]))
        i = draw(st.integers(0, len(toks) - 1))
        if op == "delete":
            del toks[i]
        elif op == "duplicate":
            toks.insert(i, toks[i])
        elif op == "swap":
            j = draw(st.integers(0, len(toks) - 1))
            toks[i], toks[j] = toks[j], toks[i]
        elif op == "replace":
            toks[i] = draw(st.sampled_from(VOCAB))
        elif op == "insert":
            toks.insert(i, draw(st.sampled_from(VOCAB)))
        else:
            toks.insert(i, draw(st.text(min_size=1, max_size=4)))
    text = "".join(toks)
    if draw(st.booleans()):
        text = text[:draw(st.integers(0, len(text)))]
    return text


@SETTINGS
@given(text=mutated())
def test_mutated_netlists(text, workdir):
    check(text, workdir)


@SETTINGS
@given(lines=st.lists(st.lists(st.sampled_from(VOCAB + ["a", "b", "1k", "2", "x", "sub"]),
                               max_size=8).map(" ".join), max_size=12))
def test_random_cards(lines, workdir):
    check("title\n" + "\n".join(lines), workdir)


@SETTINGS
@given(text=st.text(max_size=200))
def test_random_text(text, workdir):
    check(text, workdir)


@SETTINGS
@given(text=st.text(alphabet="RLCVIXKEFGH.+-*/^(){}=,;$'\"0123456789 .eEkKmMgGuUnNpPfF\n\t",
                    max_size=200))
def test_netlist_alphabet(text, workdir):
    check("t\n" + text, workdir)


@SETTINGS
@given(text=st.text(alphabet="0123456789+-*/^(),. eEkmgunpfa_sqrtpi", max_size=60))
def test_expressions_never_crash(text):
    """The expression parser/evaluator raises only ExprError."""
    try:
        value = evaluate(parse_expr(text), {"a": 2.0})
    except ExprError as exc:
        assert 0 <= exc.offset <= len(text)
        return
    assert isinstance(value, float)


@SETTINGS
@given(text=st.text(max_size=30))
def test_values_never_crash(text):
    """parse_value raises only ValueSyntaxError, and a number it returns re-formats."""
    try:
        value, _ = parse_value(text)
    except ValueSyntaxError:
        return
    assert parse_value(format_value(value))[0] == value


@pytest.mark.slow
@pytest.mark.parametrize("text", [
    "t\nR1 a 0 {" + "(" * 5000 + "1" + ")" * 5000 + "}\n",
    "t\nR1 a 0 {" + "-" * 5000 + "1}\n",
    "t\nR1 a 0 {" + "2^" * 5000 + "1}\n",
    "t\n" + "".join(f".param p{i}={{p{i - 1}*1}}\n" for i in range(1, 5000)) + ".param p0=1\n"
    + "R1 a 0 {p4999}\n",
    "t\n" + ".subckt s0 a b\nR1 a b 1\n.ends\n"
    + "".join(f".subckt s{i} a b\nX1 a b s{i - 1}\n.ends\n" for i in range(1, 200))
    + "X1 a 0 s199\n",
    "t\n" + "".join(f".subckt s{i} a b\nX1 a m s{i + 1}\nX2 m b s{i + 1}\n.ends\n"
                    for i in range(40)) + ".subckt s40 a b\nR1 a b 1\n.ends\nX1 a 0 s0\n",
], ids=["parens", "signs", "powers", "param-chain", "deep-subckts", "exponential"])
def test_pathological_nesting(text, workdir):
    """Deep nesting is an error or a result, never a RecursionError or a hang."""
    check(text, workdir)


def test_long_sum_evaluates():
    """A long left-leaning chain has no length limit (evaluated iteratively)."""
    assert evaluate(parse_expr("+".join(["1"] * 20000)), {}) == 20000.0
