"""Hostile input is bounded: located errors, a capped report, never a traceback or a
process that eats memory."""
from __future__ import annotations

import subprocess
import sys

import pytest

from circuits import NetlistError, parse_string
from circuits.errors import MAX_SHOWN


def run(*args, timeout=120):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.slow
@pytest.mark.parametrize("card", [".include /dev/zero", "I1 0 a pwl file=/dev/zero"])
def test_endless_files_are_refused_by_size(tmp_path, card):
    path = tmp_path / "zero.cir"
    path.write_text(f"z\n{card}\nR1 a 0 1\n.tran 1m 1\n.end\n")
    for tool in (["-m", "circuits", "check"], ["-m", "analog"]):
        r = run(*tool, str(path))
        assert r.returncode == 2, r.stderr
        out = r.stdout + r.stderr
        assert f"{path}:2:" in out and "MiB an input may have" in out and "Traceback" not in out


@pytest.mark.parametrize("card,where,what", [
    (".ac lin 1e9 1 10", 9, "1e+09 frequencies, above the limit"),
    (".ac dec 1e8 1 1e6", 9, "frequencies, above the limit"),
    (".tran 1f 1k", 7, "1e+18 output steps, above the limit"),
    (".options seed=abc", 15, "option seed needs a number, got 'abc'"),
    (".options seed=1.5", 15, "option seed needs a whole number"),
    (".options reltol=big", 17, "option reltol needs a number"),
])
def test_sizes_and_options_are_checked_where_they_are_written(card, where, what):
    with pytest.raises(NetlistError) as info:
        parse_string(f"z\nV1 a 0 ac 1\nR1 a 0 1\n{card}\n.end\n")
    (d,) = info.value.diagnostics
    assert d.loc.line == 4 and d.loc.col == where and what in d.message


@pytest.mark.slow
def test_many_errors_are_counted_not_all_printed(tmp_path):
    path = tmp_path / "many.cir"
    path.write_text("many\n" + "".join(f"R{i} a 0 zz\n" for i in range(20000)) + ".end\n")
    r = run("-m", "circuits", "check", str(path))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    out = r.stdout + r.stderr
    assert out.count(": error:") == MAX_SHOWN
    assert f"and {20000 - MAX_SHOWN} more error(s) not shown" in out and len(out) < 20000


@pytest.mark.slow
def test_a_megabyte_line_is_echoed_as_a_window(tmp_path):
    path = tmp_path / "long.cir"
    path.write_text("long\nR1 a 0 1k " + "x=1 " * 250000 + "zz\n.end\n")
    r = run("-m", "circuits", "check", str(path))
    out = r.stdout + r.stderr
    assert r.returncode == 2 and "got 'zz'" in out and len(out) < 2000
    src, caret = [ln for ln in out.splitlines() if ln.startswith("    ")][:2]
    assert src[len(caret) - 1:].startswith("zz")  # the caret points at the offending text


def test_bytes_that_are_not_utf8_in_a_card_are_an_error(tmp_path):
    """Two node names that differ only in non-UTF-8 bytes would merge into one node; the
    card is refused where the byte is (comments may hold anything)."""
    path = tmp_path / "latin1.cir"
    path.write_bytes(b"t\n* a comment with \xe9 is fine\nV1 n\xe9 0 dc 1\nR1 n\xe8 0 1k\n.op\n.end\n")
    r = run("-m", "circuits", "check", str(path))
    out = r.stdout + r.stderr
    assert r.returncode == 2 and f"{path}:3:5: error: bytes that are not UTF-8" in out
    assert f"{path}:4:5: error" in out and ":2:" not in out


def test_a_redefined_subcircuit_keeps_the_first_definition_as_ngspice():
    from analog.op import op

    net = parse_string("dup\n.subckt div a b\nR1 a b 1k\n.ends\n.subckt div a b\nR1 a b 3k\n"
                       ".ends\nV1 in 0 dc 1\nX1 in 0 div\n.op\n.end\n")
    assert any("the first definition is used" in w.message for w in net.warnings)
    assert op(net)["i(V1)"] == pytest.approx(-1e-3, rel=1e-12)  # ngspice 39: -1.00000e-03


def test_a_nul_byte_in_a_card_is_an_error_where_it_is(tmp_path):
    """'a<NUL>b' would be a node of its own (ngspice's C strings end at the NUL): refused,
    located at the byte; a NUL in a comment is harmless."""
    path = tmp_path / "nul.cir"
    path.write_bytes(b"t\n* a comment with \x00 is fine\nR1 a\x00b 0 1k\nV1 a 0 dc 1\n.op\n.end\n")
    r = run("-m", "circuits", "check", str(path))
    out = r.stdout + r.stderr
    assert r.returncode == 2 and f"{path}:3:5: error: a NUL byte" in out, out
    assert ":2:" not in out and "Traceback" not in out
    with pytest.raises(NetlistError) as info:
        parse_string("t\nV1 a 0 dc 1\nR1 a 0 1k\nR2 a\x00b 0 1k\n.op\n.end\n")
    (d,) = info.value.diagnostics
    assert (d.loc.line, d.loc.col) == (4, 5) and "NUL" in d.message


@pytest.mark.parametrize("card,col", [
    ("R2 a 0 1e400", 8), ("R2 a 0 -1e400", 8), ("R2 a 0 1e306k", 8), ("R2 a 0 {1e400}", 9),
    ("R2 a 0 {1e308*10}", 14), ("R2 a 0 {exp(1000)}", 9), (".param x=1e400", 10),
])
def test_a_value_beyond_the_float_range_is_said_to_overflow(card, col):
    with pytest.raises(NetlistError) as info:
        parse_string(f"t\nV1 a 0 dc 1\nR1 a 0 1k\n{card}\n.op\n.end\n")
    (d,) = info.value.diagnostics
    assert (d.loc.line, d.loc.col) == (4, col), d
    assert "overflows the float range" in d.message and "not a number" not in d.message, d
