"""The test suite's own contract (issue 21, item 5): all cores and a per-test timeout by
default, a fast tier, deterministic hypothesis, no wall-clock assertions, no skip when
run as root."""
from __future__ import annotations

import re
import tomllib
from pathlib import Path

import hypothesis

ROOT = Path(__file__).resolve().parent.parent
INI = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
TESTS = sorted((ROOT / "tests").glob("*.py"))
CLOCK = re.compile(r"\b(perf_counter|monotonic|time\.time|process_time)\b")


def test_defaults_run_on_all_cores_with_a_timeout():
    opts = INI["addopts"].split()
    assert opts[opts.index("-n") + 1] == "auto"
    assert "no:benchmark" in opts          # its xdist warning is an error here
    assert 60 <= INI["timeout"] <= 600
    assert any(m.startswith("slow:") for m in INI["markers"])


def test_hypothesis_is_deterministic():
    s = hypothesis.settings.default
    assert s.derandomize and s.database is None and not s.print_blob and s.deadline is None


def test_the_fast_tier_exists():
    marked = [p.name for p in TESTS if "pytest.mark.slow" in p.read_text(encoding="utf-8")]
    assert len(marked) >= 5, marked


def test_no_wall_clock_assertions():
    """Timing claims belong in bench/; a test asserting on elapsed time fails under load."""
    bad = []
    for path in TESTS:
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if CLOCK.search(line) and re.match(r"\s*(assert|while|if)\b", line):
                bad.append(f"{path.name}:{n}: {line.strip()}")
    assert not bad, bad


def test_nothing_is_skipped_for_running_as_root():
    bad = [p.name for p in TESTS if p.name != Path(__file__).name
           and re.search(r"skip\w*\([^)]*\broot\b", p.read_text(encoding="utf-8"))]
    assert not bad, bad
