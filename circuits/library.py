"""The bundled netlist library ``netlists/lib/``: its subcircuit text and ``.param`` values.

The library files are the one source of the two-port subcircuits and of the
study's parameters.  Writers that must emit self-contained netlists inline the
text read here instead of keeping their own copies, and Python code that needs
a library value reads it here instead of repeating the number.

The directory is found relative to this package (``<repository>/netlists/lib``),
as for the bundled netlists, so the project must run from its source tree
(``pip install -e .``).  Files are read once per process.
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

from .errors import CircuitError
from .parser import parse_file

__all__ = ["LIBRARY", "LibraryError", "library_file", "two_port_text", "lib_params", "lib_param"]

#: The library directory, ``netlists/lib`` of the repository.
LIBRARY = Path(__file__).resolve().parents[1] / "netlists" / "lib"


class LibraryError(CircuitError, LookupError):
    """A library file lacks the subcircuit or ``.param`` asked for."""


def library_file(name: str) -> Path:
    """Path of ``netlists/lib/<name>``.

    Raises
    ------
    FileNotFoundError
        The file is absent (the project is not run from its source tree).
    """
    path = LIBRARY / name
    if not path.is_file():
        raise FileNotFoundError(f"netlist library file {path} not found: run the project from its "
                                "source tree (pip install -e .) so that netlists/lib/ is available")
    return path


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


def two_port_text(name: str) -> str:
    """Text of subcircuit ``name`` of ``netlists/lib/twoports.lib``, for inlining.

    Parameters
    ----------
    name : str
        ``transformer``, ``gyrator``, ``motor`` or ``motor_fv`` (case-insensitive).

    Returns
    -------
    str
        The lines from ``.subckt name`` through ``.ends``, exactly as in the file,
        joined by newlines, without a final newline.

    Raises
    ------
    FileNotFoundError
        ``twoports.lib`` is absent.
    LibraryError
        It defines no subcircuit ``name``.
    """
    path = library_file("twoports.lib")
    blocks = _subckt_blocks(path)
    try:
        return blocks[name.lower()]
    except KeyError:
        raise LibraryError(f"{path} defines no subcircuit '{name}' (it has: "
                           f"{', '.join(blocks) or 'none'})") from None


@lru_cache(maxsize=None)
def _params(path: Path) -> Mapping[str, float]:
    return MappingProxyType({p.name: p.value for p in parse_file(path).params})


def lib_params(name: str) -> Mapping[str, float]:
    """Every global ``.param`` of ``netlists/lib/<name>``, evaluated (SI units).

    Returns
    -------
    Mapping[str, float]
        Read-only, lower-case parameter name → value.

    Raises
    ------
    FileNotFoundError
        The file is absent.
    circuits.NetlistError
        The file does not parse.
    """
    return _params(library_file(name))


def lib_param(name: str, param: str) -> float:
    """The value of ``.param <param>`` of ``netlists/lib/<name>`` (SI units).

    Raises
    ------
    FileNotFoundError
        The file is absent.
    LibraryError
        The file defines no such ``.param``.
    """
    values = lib_params(name)
    try:
        return values[param.lower()]
    except KeyError:
        raise LibraryError(f"{LIBRARY / name} has no '.param {param}'") from None
