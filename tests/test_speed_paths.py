"""What keeps a run fast (issue 18 item 5) without changing what it computes.

* the command's default path imports neither networkx nor numpy's f2py/testing packages
  (numpy.ma it may: numpy 2.4's own ``np.unique`` imports it),
  and scipy's array-API copy of numpy still answers those names (loaded on demand);
* tokens make their locations on demand, equal to the ones the lexer always gave;
* the parser pauses the garbage collector and gives it back as it found it, errors too.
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
