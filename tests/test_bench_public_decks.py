"""The public-decks bench refuses a missing record before it runs any deck."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[1] / "bench" / "public_decks.py"


def test_a_missing_update_record_is_refused_before_the_run(tmp_path):
    missing = tmp_path / "no-such-record.md"
    proc = subprocess.run([sys.executable, str(BENCH), "-k", "no deck has this name",
                           "--update", str(missing)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2
    assert f"--update {missing}: no such record" in proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    assert not missing.exists()
