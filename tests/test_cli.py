"""``python -m circuits``: exit codes, messages, and output files that are never clobbered."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

from circuits import KINDS, parse_file, parse_string
from circuits.cli import CHECK_ANALYSES, main

ROOT = Path(__file__).resolve().parent.parent
LIB = ROOT / "netlists" / "lib" / "twoports.lib"

GOOD = f"""Divider behind a transformer
.include {LIB}
.param r1=1k
V1 in 0 DC 1 AC 1
R1 in mid {{r1}}
X1 out 0 mid 0 transformer n=2
R2 out 0 4k
.ac dec 5 10 1k
.op
"""


def _write(tmp_path, text, name="in.net") -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_help_lists_the_element_library(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for cls in KINDS.values():
        assert cls.description in out
    assert "check" in out and "convert" in out and "Exit codes" in out


def test_no_command_and_bad_arguments_exit_2(tmp_path, capsys):
    assert main([]) == 2
    assert main(["convert", _write(tmp_path, GOOD)]) == 2  # --to is required
    assert "--to" in capsys.readouterr().err
    assert main(["check", "x.net", "--analysis", "dc"]) == 2


def test_check_summary_of_a_good_file(tmp_path, capsys):
    assert main(["check", _write(tmp_path, GOOD)]) == 0
    cap = capsys.readouterr()
    assert "Divider behind a transformer" in cap.out
    assert "nodes:      4 (+ ground)" in cap.out  # in mid out x1.x
    for kind in ("E (VCVS) 1", "F (CCCS) 1", "R (Resistor) 2", "V (VoltageSource) 2"):
        assert kind in cap.out
    assert "instances:  1: x1 (transformer)" in cap.out
    assert ".ac dec 5 10 1k; .op" in cap.out
    assert "0 errors, 0 warnings" in cap.err


def test_check_reports_topology_errors_with_locations(tmp_path, capsys):
    path = _write(tmp_path, "floating\nV1 a 0 AC 1\nR1 a 0 1k\nC1 b c 1u\n.ac dec 5 1 10\n")
    assert main(["check", path]) == 2
    err = capsys.readouterr().err
    assert f"{path}:4:" in err and "error:" in err
    assert "C1 b c 1u" in err and "^" in err  # the source line and a caret


def test_check_analysis_changes_the_verdict(tmp_path, capsys):
    # a capacitor cut-set: fine for AC; at DC its node keeps zero charge (a warning)
    text = "t\nV1 a 0 AC 1\nC1 a b 1u\nC2 b 0 1u\n.ac dec 5 1 10\n"
    path = _write(tmp_path, text, "cut.net")
    assert main(["check", path, "--analysis", "ac"]) == 0
    assert "warning:" not in capsys.readouterr().err
    assert main(["check", path, "--analysis", "op"]) == 0
    assert "warning: node 'b' has no DC path to ground" in capsys.readouterr().err
    # a DC current into that node has no operating point: an error at DC only
    driven = _write(tmp_path, text + "I1 0 b dc 1m\n", "driven.net")
    assert main(["check", driven, "--analysis", "ac"]) == 0
    assert main(["check", driven, "--analysis", "op"]) == 2
    assert "error: node 'b' has no DC path to ground (only C1 (line 3), C2 (line 4), I1 (line 6)) " \
        "and I1 (line 6) drives it" in capsys.readouterr().err


def test_check_prints_parse_warnings(tmp_path, capsys):
    path = _write(tmp_path, "milli\nV1 a 0 AC 1\nR1 a 0 1M\n.ac dec 5 1 10\n")
    assert main(["check", path]) == 0
    err = capsys.readouterr().err
    assert f"{path}:3:" in err and "warning" in err and "meg" in err


def test_parse_errors_exit_2_with_caret_and_no_traceback(tmp_path):
    path = _write(tmp_path, "bad\nR1 a 0 1k\nR2 a b zz\nQ1 a b c npn\n")
    for cmd in (["check", path], ["convert", path, "--to", "net"]):
        proc = subprocess.run([sys.executable, "-m", "circuits", *cmd], cwd=ROOT,
                              capture_output=True, text=True)
        assert proc.returncode == 2
        assert "Traceback" not in proc.stderr
        assert f"{path}:3:8: error:" in proc.stderr and f"{path}:4:1: error:" in proc.stderr
        assert "R2 a b zz\n           ^" in proc.stderr
        assert "2 errors" in proc.stderr and proc.stdout == ""


def test_unreadable_file_exits_2(tmp_path, capsys):
    missing = str(tmp_path / "missing.net")
    assert main(["check", missing]) == 2
    err = capsys.readouterr().err
    # the file as a whole: no line or column to point at
    assert err.startswith(f"{missing}: error: cannot read netlist") and ":0:" not in err
    assert main(["convert", str(tmp_path), "--to", "net"]) == 2  # a directory
    assert "cannot read netlist" in capsys.readouterr().err


def test_convert_to_stdout_round_trips(tmp_path, capsys):
    path = _write(tmp_path, GOOD)
    for fmt in ("net", "ngspice"):
        assert main(["convert", path, "--to", fmt]) == 0
        out = capsys.readouterr().out
        assert parse_string(out).elements == parse_file(path).elements
    assert main(["convert", path, "--to", "ngspice", "--hier"]) == 0
    assert ".subckt transformer" in capsys.readouterr().out
    assert main(["convert", path, "--to", "lcapy"]) == 0
    assert "TFx1 out 0 mid 0 2.0" in capsys.readouterr().out
    assert main(["convert", path, "--to", "net", "--hier"]) == 2
    assert "--hier applies to --to ngspice only" in capsys.readouterr().err


def test_convert_writes_a_new_file_atomically(tmp_path, capsys):
    path = _write(tmp_path, GOOD)
    out = tmp_path / "out" / "deck.cir"
    out.parent.mkdir()
    assert main(["convert", path, "--to", "ngspice", "-o", str(out)]) == 0
    assert os.listdir(out.parent) == ["deck.cir"]  # no temporary file left behind
    assert main(["convert", path, "--to", "ngspice"]) == 0
    assert out.read_text() == capsys.readouterr().out


def test_convert_refuses_existing_output_unless_forced(tmp_path, capsys):
    path = _write(tmp_path, GOOD)
    out = tmp_path / "out.net"
    out.write_text("keep me\n")
    assert main(["convert", path, "--to", "net", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "already exists" in err and "--force" in err
    assert out.read_text() == "keep me\n"
    assert main(["convert", path, "--to", "net", "-o", str(out), "--force"]) == 0
    assert parse_file(out).elements == parse_file(path).elements


def test_convert_never_overwrites_its_input(tmp_path, capsys):
    path = _write(tmp_path, GOOD)
    before = Path(path).read_text()
    for extra in ([], ["--force"]):
        assert main(["convert", path, "--to", "net", "-o", path, *extra]) == 2
        assert "input file" in capsys.readouterr().err
    # the same file through another spelling, and a file the netlist includes
    other = os.path.join(os.path.dirname(path), ".", os.path.basename(path))
    assert main(["convert", path, "--to", "net", "-o", other, "--force"]) == 2
    lib_copy = tmp_path / "lib.inc"
    lib_copy.write_text(LIB.read_text())
    inc = _write(tmp_path, GOOD.replace(str(LIB), "lib.inc"), "inc.net")
    assert main(["convert", inc, "--to", "net", "-o", str(lib_copy), "--force"]) == 2
    assert "the netlist reads it" in capsys.readouterr().err
    assert Path(path).read_text() == before and lib_copy.read_text() == LIB.read_text()


def test_check_analyses_match_graph():
    from circuits import graph
    assert CHECK_ANALYSES == graph.ANALYSES


@pytest.mark.parametrize("fmt", ["net", "ngspice", "lcapy"])
def test_module_entry_point(tmp_path, fmt):
    path = _write(tmp_path, GOOD)
    proc = subprocess.run([sys.executable, "-m", "circuits", "convert", path, "--to", fmt],
                          cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.strip()


def test_a_redefinition_names_the_file_of_the_first_definition(tmp_path, capsys):
    (tmp_path / "inc.lib").write_text("* values\n.param k1=1\n")
    net = _write(tmp_path, "t\n.include inc.lib\n.param k1=2\nR1 1 0 {k1}\nV1 1 0 1\n.op\n")
    assert main(["check", net]) == 0
    err = capsys.readouterr().err
    first = os.path.relpath(tmp_path / "inc.lib")  # a path valid from here
    assert f"{net}:3:8: warning: parameter 'k1' redefined (first at {first}:2)" in err
    same = _write(tmp_path, "t\n.param k1=1\n.param k1=2\nR1 1 0 {k1}\nV1 1 0 1\n.op\n", "same.net")
    assert main(["check", same]) == 0
    assert "(first at line 2)" in capsys.readouterr().err
