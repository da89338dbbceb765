"""The ngspice conformance matrix (docs/ngspice-conformance.md) is machine-checked.

* every *supported* row names test node ids that exist (file, function; a parametrised id
  is allowed) and, unless the row says *closed form*, whose test runs ngspice;
* every *refused* (*accepted*) row carries a one-line deck fragment and the exact error
  (warning) it gives: the fragment is parsed as line 2 of a deck and the message asserted
  with its ``path:line:col``;
* rows *planned: <engineer>* are listed by an xfail, not failed.
"""
from __future__ import annotations

import ast
import re
from functools import lru_cache
from pathlib import Path

import pytest

from circuits import NetlistError, parse_file

ROOT = Path(__file__).resolve().parents[1]
MATRIX = ROOT / "docs" / "ngspice-conformance.md"
HEADER = "| construct | manual | status | evidence |"
STATUSES = ("supported", "refused", "accepted")
#: `fragment` → `line:col: message`; a fragment's " ⏎ " separates its lines
EXAMPLE = re.compile(r"^`(?P<frag>[^`]+)` → `(?P<line>\d+):(?P<col>\d+): (?P<msg>.+)`$")
TEST_ID = re.compile(r"`(tests/[\w/]+\.py)::(\w+)(\[[^`]*\])?`")
#: What follows each fragment: a closed circuit, so only the fragment can be refused.
TAIL = "V9 v9 0 1\nR9 v9 0 1k\n.end\n"


def _cells(line: str) -> list[str]:
    """The cells of a markdown table row (``\\|`` is a literal bar)."""
    parts = re.split(r"(?<!\\)\|", line.strip().strip("|"))
    return [p.strip().replace("\\|", "|") for p in parts]


def rows() -> list[tuple[int, str, str, str]]:
    """(line number, construct, status, evidence) of every row of every matrix table."""
    out, in_table = [], False
    for n, line in enumerate(MATRIX.read_text(encoding="utf-8").splitlines(), 1):
        if line.strip() == HEADER:
            in_table = True
            continue
        if in_table and line.startswith("|---"):
            continue
        if in_table and line.startswith("|"):
            construct, _, status, evidence = _cells(line)
            out.append((n, construct, status, evidence))
        else:
            in_table = False
    return out


ROWS = rows()


def _of(*statuses: str) -> list:
    return [pytest.param(r, id=f"L{r[0]}") for r in ROWS if r[2] in statuses]


def test_every_row_has_a_known_status():
    assert len(ROWS) >= 120
    bad = [(n, s) for n, _, s, _ in ROWS if s not in STATUSES and not s.startswith("planned: ")]
    assert not bad, bad


@lru_cache(maxsize=None)
def _functions(path: str) -> dict[str, str]:
    """Test function name → its source (with decorators), and '<module>' → the module."""
    text = (ROOT / path).read_text(encoding="utf-8")
    found = {"<module>": text}
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            start = min([d.lineno for d in node.decorator_list] + [node.lineno])
            found[node.name] = "\n".join(text.splitlines()[start - 1:node.end_lineno])
    return found


@pytest.mark.parametrize("row", _of("supported"))
def test_supported_rows_name_tests_that_exist_and_run_ngspice(row):
    n, construct, _, evidence = row
    ids = TEST_ID.findall(evidence)
    assert ids, f"line {n} ({construct}): no test node id in {evidence!r}"
    for path, name, _param in ids:
        assert (ROOT / path).is_file(), f"line {n}: no file {path}"
        funcs = _functions(path)
        assert name in funcs, f"line {n}: no test {name} in {path}"
        if "closed form" not in evidence:
            assert "ngspice" in funcs[name], (
                f"line {n} ({construct}): {path}::{name} does not run ngspice; say "
                "'closed form' if it checks a closed form")


def _diagnostics(fragment: str, tmp_path: Path) -> tuple[Path, list[str], list[str]]:
    path = tmp_path / "deck.cir"
    path.write_text("conformance fragment\n" + fragment.replace(" ⏎ ", "\n") + "\n" + TAIL)
    try:
        net = parse_file(path)
    except NetlistError as exc:
        return path, [d.format().splitlines()[0] for d in exc.diagnostics
                      if d.severity == "error"], []
    return path, [], [w.format().splitlines()[0] for w in net.warnings]


@pytest.mark.parametrize("row", _of("refused", "accepted"))
def test_refused_and_accepted_rows_give_their_message_where_they_say(row, tmp_path):
    n, construct, status, evidence = row
    m = EXAMPLE.match(evidence)
    assert m, f"line {n} ({construct}): evidence must be `fragment` → `line:col: message`"
    path, errors, warnings = _diagnostics(m["frag"], tmp_path)
    got = errors if status == "refused" else warnings
    if status == "accepted":
        assert not errors, errors
    want = f"{path}:{m['line']}:{m['col']}: {'error' if status == 'refused' else 'warning'}: "
    msg = m["msg"]
    if msg.endswith(" …"):  # the rest lists what is supported, a list that grows
        hits = [g for g in got if g.startswith(want + msg[:-2])]
    else:
        hits = [g for g in got if g == want + msg]
    assert hits, f"line {n} ({construct}): want {want + msg!r}, got {got!r}"


def test_planned_rows_are_reported():
    planned = [f"L{n} {c} ({s})" for n, c, s, _ in ROWS if s.startswith("planned: ")]
    if planned:
        pytest.xfail(f"{len(planned)} rows planned in other branches: " + "; ".join(planned))
