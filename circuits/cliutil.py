"""What every command line of the project shares: ``--version`` and the output option.

One convention (see the README's "Command line"): results go to ``-o/--out``; the older
spellings of each command (``--output``, ``--outdir``) stay as aliases.
"""
from __future__ import annotations

import argparse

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
