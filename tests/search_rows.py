"""The stored rows of a search directory, as the search tests and the cluster bench read
them: every row by (network, scenario), and equality up to the wall-time column."""
from __future__ import annotations

import re
import sqlite3
from pathlib import Path

#: Columns that differ between two runs of the same search (wall time).
TIME_DEPENDENT = frozenset({"seconds"})


def rows(directory) -> dict[tuple[str, str], dict]:
    """Every row of ``directory/results.sqlite`` by (network, scenario)."""
    db = sqlite3.connect(Path(directory) / "results.sqlite")
    try:
        cur = db.execute("SELECT * FROM results")
        names = [d[0] for d in cur.description]
        return {(r[0], r[2]): dict(zip(names, r)) for r in cur}
    finally:
        db.close()


def stored(directory) -> int:
    """Rows stored so far (0 while the file or its table is being made)."""
    if not (Path(directory) / "results.sqlite").exists():
        return 0
    try:
        return len(rows(directory))
    except sqlite3.OperationalError:
        return 0


def failures(directory) -> list[tuple]:
    """The rows of table ``failures``."""
    db = sqlite3.connect(Path(directory) / "results.sqlite")
    try:
        return db.execute("SELECT * FROM failures").fetchall()
    finally:
        db.close()


def same(a: dict, b: dict) -> bool:
    """Equal rows, but for the wall time."""
    return {k: v for k, v in a.items() if k not in TIME_DEPENDENT} == \
        {k: v for k, v in b.items() if k not in TIME_DEPENDENT}


def counts(stdout: str) -> tuple[int, int, int]:
    """(computed now, stored before, failed) of ``python -m isd.search``'s summary line."""
    m = re.search(r"(\d+) computed now, (\d+) stored before, (\d+) failed", stdout)
    if not m:
        raise AssertionError(f"no summary line in the search's output: {stdout!r}")
    return int(m.group(1)), int(m.group(2)), int(m.group(3))
