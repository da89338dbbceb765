"""Package-level names that import their module on first use.

``analog`` and ``isd`` export their user functions at package level, but a
command such as ``python -m analog`` must not pay for scipy or the optimisers
when it does not use them: each name is resolved (PEP 562) the first time it
is read.  Some functions share their module's name (``analog.ac`` is the
function, defined in the module ``analog/ac.py``); importing such a module
must not replace the exported function by the module object, so the package
keeps its exports over the import system's submodule attributes.
"""
from __future__ import annotations

import importlib
import sys
import types
from typing import Mapping


class _Package(types.ModuleType):
    """A package whose exported names win over submodules of the same name."""

    _exports: Mapping[str, str] = {}

    def __getattr__(self, name: str):
        try:
            target = self._exports[name]
        except KeyError:
            raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}") from None
        module, _, attribute = target.partition(":")
        value = getattr(importlib.import_module(f"{self.__name__}.{module}"), attribute or name)
        self.__dict__[name] = value  # resolved once
        return value

    def __setattr__(self, name: str, value) -> None:
        if name in self._exports and isinstance(value, types.ModuleType):
            return  # the import system binding a submodule: the export keeps the name
        super().__setattr__(name, value)

    def __dir__(self):
        return sorted(set(self._exports) | set(self.__dict__))


def lazy_exports(package: str, table: Mapping[str, str]) -> None:
    """Make ``package`` export ``name → submodule`` lazily.

    Parameters
    ----------
    package : str
        The package's ``__name__`` (call this from its ``__init__``).
    table : mapping of str to str
        Exported name → the submodule (relative, e.g. ``"ac"``) that defines it, or
        ``"module:attribute"`` when the exported name differs from the module's.
    """
    module = sys.modules[package]
    module.__class__ = _Package
    object.__setattr__(module, "_exports", dict(table))


def require(module: str, extra: str, purpose: str) -> types.ModuleType:
    """Import ``module`` of the optional dependency group ``extra``, or say how to get it.

    Parameters
    ----------
    module : str
        The module to import (``lcapy``, ``distributed``).
    extra : str
        The package extra that installs it (``symbolic``, ``search``).
    purpose : str
        What needs it, for the message.

    Raises
    ------
    circuits.errors.MissingExtra
        The module cannot be imported.
    """
    from .errors import MissingExtra

    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtra(f"{purpose} needs the optional package '{module.split('.')[0]}', "
                           f"which is not installed: pip install 'isd-circuits[{extra}]'") from None
