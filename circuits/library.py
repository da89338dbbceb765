"""Subcircuit text and ``.param`` values of a netlist library file.

A library file (``.lib``) is an ordinary netlist of ``.subckt`` definitions and
global ``.param`` cards.  Writers that must emit self-contained netlists inline
the text read here instead of keeping their own copies, and code that needs a
library value reads it here instead of repeating the number.

This module knows no project layout: every function takes the library's path.
The project's own libraries are package data of :mod:`netlists`
(``netlists.lib("twoports.lib")``).  Files are read once per process.
"""
from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

from .errors import CircuitError
from .parser import parse_file

__all__ = ["LibraryError", "LibraryNotFound", "subckt_text", "lib_params", "lib_param"]


class LibraryError(CircuitError, LookupError):
    """A library file lacks the subcircuit or ``.param`` asked for, or is missing."""


class LibraryNotFound(LibraryError, FileNotFoundError):
    """The library file does not exist."""


def _existing(path: str | os.PathLike) -> Path:
    path = Path(path)
    if not path.is_file():
        raise LibraryNotFound(f"netlist library file {path} not found")
    return path.resolve()


@lru_cache(maxsize=None)
def _subckt_blocks(path: Path) -> Mapping[str, str]:
    """Lower-case subcircuit name → its ``.subckt`` … ``.ends`` lines, verbatim."""
    blocks: dict[str, str] = {}
    name, depth, lines = None, 0, []
    for line in path.read_text(encoding="utf-8").splitlines():
        words = line.split()
        key = words[0].lower() if words else ""
        if name is None:
            if key == ".subckt" and len(words) > 1:
                name, depth, lines = words[1].lower(), 1, [line]
            continue
        lines.append(line)
        depth += (key == ".subckt") - (key == ".ends")  # a nested definition stays inside
        if depth == 0:
            blocks[name] = "\n".join(lines)
            name = None
    return MappingProxyType(blocks)


def subckt_text(path: str | os.PathLike, name: str) -> str:
    """Text of subcircuit ``name`` of the library file ``path``, for inlining.

    Parameters
    ----------
    path : path-like
        The library file.
    name : str
        The subcircuit (case-insensitive).

    Returns
    -------
    str
        The lines from ``.subckt name`` through ``.ends``, exactly as in the file,
        joined by newlines, without a final newline.

    Raises
    ------
    LibraryNotFound
        The file is absent.
    LibraryError
        It defines no subcircuit ``name``.
    """
    path = _existing(path)
    blocks = _subckt_blocks(path)
    try:
        return blocks[name.lower()]
    except KeyError:
        raise LibraryError(f"{path} defines no subcircuit '{name}' (it has: "
                           f"{', '.join(blocks) or 'none'})") from None


@lru_cache(maxsize=None)
def _params(path: Path) -> Mapping[str, float]:
    return MappingProxyType({p.name: p.value for p in parse_file(path).params})


def lib_params(path: str | os.PathLike) -> Mapping[str, float]:
    """Every global ``.param`` of the library file ``path``, evaluated (SI units).

    Returns
    -------
    Mapping[str, float]
        Read-only, lower-case parameter name → value.

    Raises
    ------
    LibraryNotFound
        The file is absent.
    circuits.NetlistError
        The file does not parse.
    """
    return _params(_existing(path))


def lib_param(path: str | os.PathLike, param: str) -> float:
    """The value of ``.param <param>`` of the library file ``path`` (SI units).

    Raises
    ------
    LibraryNotFound
        The file is absent.
    LibraryError
        It defines no such ``.param``.
    """
    values = lib_params(path)
    try:
        return values[param.lower()]
    except KeyError:
        raise LibraryError(f"{path} has no '.param {param}'") from None
