"""What keeps a run fast (issue 18 item 5) without changing what it computes.

* the command's default path imports neither networkx nor numpy's f2py/testing packages
  (numpy.ma it may: numpy 2.4's own ``np.unique`` imports it),
  and scipy's array-API copy of numpy still answers those names (loaded on demand);
* tokens make their locations on demand, equal to the ones the lexer always gave;
* the parser pauses the garbage collector and gives it back as it found it, errors too;
  the command keeps it off until the netlist is frozen.
"""
from __future__ import annotations

import gc
import os
import subprocess
import sys
from pathlib import Path

import pytest

from circuits import NetlistError, parse_string
from circuits.errors import DiagnosticSink, SourceLoc
from circuits.lexer import Token, lex_text

ROOT = Path(__file__).resolve().parents[1]

PROBE = """
import sys
from analog.cli import main
main([sys.argv[1]])
heavy = [m for m in ("networkx", "numpy.f2py", "numpy.testing") if m in sys.modules]
import scipy._lib.array_api_compat.numpy as xp
import numpy
assert xp.testing is numpy.testing and xp.float64 is numpy.float64
from scipy._lib._array_api import array_namespace
assert array_namespace(numpy.ones(2)) is xp
print("heavy:", heavy)
"""


def test_the_default_path_leaves_networkx_and_numpys_test_packages_alone(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    deck = ROOT / "netlists" / "rc_lowpass.net"
    out = subprocess.run([sys.executable, "-c", PROBE, str(deck)], capture_output=True,
                         text=True, env=env, cwd=tmp_path, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "heavy: []"


def test_tokens_make_the_locations_the_lexer_gave():
    text = "t\nR1 a  b {2*k}  ; note\n+ tc1=1 'x y' \"s\"\n.param k=1\n"
    src = lex_text(text, "deck.cir", DiagnosticSink())
    card = src.cards[0]
    cols = [(t.text, t.kind, t.loc.line, t.loc.col) for t in card.tokens]
    assert cols == [("R1", "word", 2, 1), ("a", "word", 2, 4), ("b", "word", 2, 7),
                    ("2*k", "expr", 2, 9), ("tc1", "word", 3, 3), ("=", "punct", 3, 6),
                    ("1", "word", 3, 7), ("x y", "expr", 3, 9), ("s", "string", 3, 15)]
    assert card.tokens[4].loc == SourceLoc("deck.cir", 3, 3, "+ tc1=1 'x y' \"s\"")
    made = Token("R1", "word", SourceLoc("deck.cir", 2, 1, "R1 a  b {2*k}  ; note"))
    assert made.loc == card.tokens[0].loc and made.text == "R1"


@pytest.mark.parametrize("enabled", [True, False])
def test_the_parser_gives_the_collector_back_as_it_found_it(enabled):
    was = gc.isenabled()
    try:
        gc.enable() if enabled else gc.disable()
        parse_string("t\nR1 a 0 1k\nV1 a 0 1\n.op\n")
        assert gc.isenabled() is enabled
        with pytest.raises(NetlistError):
            parse_string("t\nR1 a 0 one\n.op\n")
        assert gc.isenabled() is enabled
    finally:
        gc.enable() if was else gc.disable()


COLLECTIONS = """
import gc, sys
import circuits
from analog.cli import main
parse, parsing, before_freeze = circuits.parse_file, [], []
def parse_file(*args):  # collections from the call on count
    parsing.append(True)
    return parse(*args)
circuits.parse_file = parse_file
gc.callbacks.append(lambda phase, info: phase == "start" and parsing
                    and gc.get_freeze_count() == 0 and before_freeze.append(info["generation"]))
main([sys.argv[1], "--out", sys.argv[2]])
print("collections before the freeze:", before_freeze)
"""


def test_the_command_freezes_the_netlist_before_the_collector_runs(tmp_path):
    """No collection walks the parsed netlist (0.28 s at 100 000 cards): the collector
    stays off from parsing until the netlist is frozen."""
    deck = tmp_path / "ladder.cir"
    deck.write_text("ladder\nV1 n0 0 dc 1\n" + "".join(
        f"R{i} n{i} n{i + 1} 1k\nC{i} n{i + 1} 0 1n\n" for i in range(300)) + ".op\n.end\n")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", COLLECTIONS, str(deck), str(tmp_path / "o")],
                         capture_output=True, text=True, env=env, cwd=tmp_path, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "collections before the freeze: []"


def test_words_only_cards_locate_every_token_as_the_regex_lexer():
    """The str.split fast path's lazily counted columns: blanks, tabs, a form feed (both
    str.split and the regex's \\s take it as a blank) and a trailing comment."""
    import re
    lines = ["  R1\tn1   n2 10 ; x", "C1 a b 1 $ c", "\fL1  a\t\tb 1m", "V1 a 0 5"]
    src = lex_text("t\n" + "\n".join(lines) + "\n", "deck.cir", DiagnosticSink())
    for card, line in zip(src.cards, lines):
        body = re.split(r";|\s\$\s", line)[0]
        want = [(m[0], m.start() + 1) for m in re.finditer(r"\S+", body)]
        assert [(t.text, t.loc.col) for t in card.tokens] == want
        assert card.loc == SourceLoc("deck.cir", card.loc.line, want[0][1], line)


def test_elements_built_without_init_equal_the_dataclass_ones():
    import dataclasses
    import pickle

    from circuits import elements as el
    from circuits.construct import construct, maker
    loc = SourceLoc("deck.cir", 2, 1, "R1 a b 10")
    fast = maker(el.Resistor, "name", "loc", "scope", "nodes", "value", "expr")(
        "R1", loc, "", ("a", "b"), 10.0, None)
    slow = el.Resistor(name="R1", nodes=("a", "b"), loc=loc, value=10.0)
    for e in (fast, construct(el.Resistor, name="R1", nodes=("a", "b"), loc=loc, value=10.0)):
        assert e == slow and repr(e) == repr(slow) and hash(e) == hash(slow)
        assert e.m == 1.0 and e.loc is loc and pickle.loads(pickle.dumps(e)) == slow
        assert dataclasses.replace(e, m=2.0) == dataclasses.replace(slow, m=2.0)
        with pytest.raises(dataclasses.FrozenInstanceError):
            e.value = 1.0
    with pytest.raises(TypeError, match="nodes"):
        construct(el.Resistor, name="R1")
    with pytest.raises(TypeError, match="bogus"):
        maker(el.Resistor, "name", "nodes", "bogus")("R1", (), 1)


PLAIN = """plain cards, each also as the general path reads it
R1 In n1 10
  r2 n1 GND 2.2k
C1 n1 0 1n
L1 N1 n2 10u
cX n2 gnd 47p
.subckt cell a b
R1 a mid 5
C1 mid b 2n
L7 mid 0 1m
.ends
X1 n2 0 cell
X2 n1 n2 cell
V1 In 0 dc 1
.end
"""


def _fields(e):
    return (type(e), e.name, e.nodes, getattr(e, "value", None), getattr(e, "expr", None),
            e.scope, e.loc.path, e.loc.line, e.loc.col, getattr(e, "m", None))


def test_plain_cards_built_from_their_words_equal_the_general_paths_elements():
    """A line of words only becomes its element without tokens; with an inline comment
    (which only the general path reads) every card gives the same element."""
    general = "\n".join(line + " ; general path" if line and line[0] not in ".*" and k else line
                        for k, line in enumerate(PLAIN.splitlines())) + "\n"
    lazy = lex_text(PLAIN, "<string>", DiagnosticSink()).cards
    assert sum(c.words is not None for c in lazy) == 11  # all but the dot cards
    fast, slow = parse_string(PLAIN), parse_string(general)
    assert [_fields(e) for e in fast.elements] == [_fields(e) for e in slow.elements]
    assert len(fast.elements) == 12 and fast.nodes == slow.nodes


@pytest.mark.parametrize("card, message", [
    ("R1 a 0 0", "zero resistance"),      # the general path's refusal, located
    ("R1 a 0 1M", "read as milli"),       # and its warning
])
def test_plain_cards_the_general_path_must_read_keep_its_messages(card, message):
    deck = f"t\nV1 a 0 1\n{card}\n.op\n"
    try:
        net = parse_string(deck)
        texts = [w.format() for w in net.warnings]
    except NetlistError as exc:
        texts = [str(exc)]
    assert any(message in t and "<string>:3:" in t for t in texts), texts


def test_a_continued_words_line_is_one_card():
    net = parse_string("t\nR1 a 0\n+ 10\nR2 a\n+ 0 20\nV1 a 0 1\n.op\n")
    assert [(e.name, e.nodes, e.value) for e in net.elements[:2]] == [
        ("R1", ("a", "0"), 10.0), ("R2", ("a", "0"), 20.0)]


def test_a_netlist_whose_subcircuit_holds_words_cards_pickles_and_copies():
    """A .subckt body keeps its cards (words cards too): the netlist must still pickle
    (Dask sends netlists to workers) and deep-copy to an equal netlist."""
    import copy
    import pickle
    net = parse_string(PLAIN)
    assert any(c.words is not None for s in net.subckts for c in s.body)
    for other in (pickle.loads(pickle.dumps(net)), copy.deepcopy(net)):
        assert other == net and other.subckts[0].body == net.subckts[0].body
        assert [c.loc for c in other.subckts[0].body] == [c.loc for c in net.subckts[0].body]
