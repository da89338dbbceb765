"""The bundled netlists, libraries and specifications of the project (data only).

The files beside this module are the project's shipped data: the study's
netlists (``*.net``), the subcircuit libraries (``lib/*.lib``: the two-ports SPICE
lacks, the nonlinear mechanical elements, the seated human, the network classes, the study's parameters), the
optimiser's specifications (``*.toml``) and the study's T(s) (``study_T.json``).
They are package data, found through :mod:`importlib.resources`, so a wheel
installed anywhere carries them; nothing finds them relative to a source tree.

This package imports nothing of the project: it is the floor below
``circuits`` ← ``analog`` ← ``isd``.
"""
from __future__ import annotations

from importlib.resources import files
from pathlib import Path

__all__ = ["directory", "path", "lib"]


def directory() -> Path:
    """The folder of the bundled netlists (a real directory: ``.include`` needs one)."""
    return Path(str(files(__name__)))


def path(name: str) -> Path:
    """Path of the bundled file ``name`` (for example ``seat_passive.net`` or
    ``lib/twoports.lib``), whether or not it exists."""
    return directory() / name


def lib(name: str) -> Path:
    """Path of the bundled library file ``lib/<name>``, whether or not it exists."""
    return directory() / "lib" / name
