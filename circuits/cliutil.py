"""What every command line of the project shares: ``--version`` and the output option.

One convention (see the README's "Command line"): results go to ``-o/--out``; the older
spellings of each command (``--output``, ``--outdir``) stay as aliases.
"""
from __future__ import annotations

import argparse
import math

DISTRIBUTION = "isd-circuits"


def version() -> str:
    """The installed distribution's version (one source: ``pyproject.toml``)."""
    from importlib import metadata
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return "unknown (not installed)"


def add_version(parser: argparse.ArgumentParser) -> None:
    """``--version``: print ``prog version`` and exit 0."""
    parser.add_argument("--version", action="version", version=f"%(prog)s {version()}")


def add_out(parser: argparse.ArgumentParser, *aliases: str, dest: str = "out", **kwargs) -> None:
    """``-o/--out`` (plus the command's older spellings) into ``dest``."""
    parser.add_argument("-o", "--out", *aliases, dest=dest, **kwargs)


def unwritable(out) -> str | None:
    """Why the directory ``out`` cannot be created or written into — its nearest existing
    ancestor is a file or not writable — or None.  Checked before a long run, so that a bad
    ``--out`` is exit 4 at once, not after the computation."""
    import os
    from pathlib import Path
    probe = Path(out).resolve()
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        return f"cannot create the directory '{out}': '{probe}' is a file"
    if not os.access(probe, os.W_OK | os.X_OK):
        return f"cannot write into '{probe}'"
    return None


def finite_number(v: object) -> bool:
    """A JSON/TOML value that is a finite real number (not a bool, not an integer beyond
    the float range)."""
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return False
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


def shown(text: str, limit: int = 40) -> str:
    """``text`` for a message, shortened when it is long (a 5 000-digit number)."""
    return text if len(text) <= limit else f"{text[:limit - 16]}… ({len(text)} characters)"
