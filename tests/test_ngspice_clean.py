"""Every bundled and emitted deck runs clean in ngspice 39: no error, no singular matrix
(with its gmin/source-stepping rescue), and a printed table for every analysis it prints.

ngspice -b exits 0 on many of these conditions, so its output is read: an analysis that
ngspice skips ("no data saved") or rescues from a singular operating point would give
numbers a user cannot trust.
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from circuits import parse_file

ROOT = Path(__file__).resolve().parent.parent
NETLISTS = sorted((ROOT / "netlists").glob("*.net"))
TROUBLE = re.compile(r"error|singular matrix|no data saved|gmin|source stepping", re.I)
TABLE = {"ac": "Index   frequency", "tran": "Index   time", "noise": "Index   frequency"}


def run_clean(ngspice: str, path: Path) -> None:
    """Run ``ngspice -b`` on ``path``; fail on trouble or a missing table."""
    r = subprocess.run([ngspice, "-b", str(path)], capture_output=True, text=True, timeout=120,
                       cwd=path.parent)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out[-3000:]
    bad = [ln for ln in out.splitlines() if TROUBLE.search(ln)]
    assert not bad, (path.name, bad[:5])
    net = parse_file(path)
    for kind in {p.analysis for p in net.prints} & {a.kind for a in net.analyses} & set(TABLE):
        assert TABLE[kind] in out, (path.name, f"no .{kind} table printed")


@pytest.mark.ngspice
@pytest.mark.parametrize("path", NETLISTS, ids=[p.name for p in NETLISTS])
def test_bundled_decks_run_clean(ngspice, path):
    run_clean(ngspice, path)


@pytest.mark.slow
@pytest.mark.ngspice
@pytest.mark.parametrize("path", NETLISTS, ids=[p.name for p in NETLISTS])
def test_converted_decks_run_clean(ngspice, path, tmp_path):
    out = tmp_path / (path.stem + ".cir")
    r = subprocess.run([sys.executable, "-m", "circuits", "convert", str(path), "--to", "ngspice",
                        "-o", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    run_clean(ngspice, out)


SPECS = {
    "study": ROOT / "netlists" / "study_T.json",
    # a spring straight across the two velocity sources (a V–L–V loop at DC)
    "spring_damper": {"name": "kc", "numerator": [500, 20000], "denominator": [1, 0], "b0": 30},
    "inerter_spring": {"name": "kb", "numerator": [40, 0, 20000], "denominator": [1, 0],
                       "b0": 0},
}


@pytest.mark.slow
@pytest.mark.ngspice
@pytest.mark.parametrize("name", sorted(SPECS))
def test_synthesised_decks_run_clean(ngspice, name, tmp_path):
    spec = SPECS[name]
    if isinstance(spec, dict):
        path = tmp_path / f"{name}.json"
        path.write_text(json.dumps(spec))
    else:
        path = spec
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "isd.synth", str(path), "-o", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    decks = sorted(out.glob("*.net")) + sorted(out.glob("*.cir"))
    assert {p.name for p in decks} == {"mechanical.net", "electrical.net", "mechanical.cir",
                                       "electrical.cir"}
    for deck in decks:
        if deck.suffix == ".net":
            run_clean(ngspice, deck)
        else:  # the .cir has no .print cards of its own kind checked by parse_file: run it
            r = subprocess.run([ngspice, "-b", str(deck)], capture_output=True, text=True,
                               timeout=120, cwd=deck.parent)
            text = r.stdout + r.stderr
            assert r.returncode == 0 and not TROUBLE.search(text) and TABLE["ac"] in text, \
                (deck.name, text[-2000:])
