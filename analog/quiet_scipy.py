"""Import scipy without loading numpy's test, Fortran-wrapper and masked-array packages.

scipy (1.15 and later) builds an array-API copy of the ``numpy`` namespace on its first
import (``scipy._lib.array_api_compat.numpy``): it runs ``from numpy import *`` and reads
every name of ``dir(numpy)``, and numpy 2 imports its lazy subpackages (``f2py``,
``testing``, ``ma``, ``polynomial``, ``random`` …) when they are touched.  That costs
≈ 0.3 s of every process that uses scipy, none of which a simulation needs.

:func:`install` puts a finder on ``sys.meta_path`` that, only while that one module
executes, hides numpy's lazy subpackages not yet imported from ``numpy.__all__`` and
``dir(numpy)``, then gives the copy a module ``__getattr__`` that forwards those names
to numpy: the namespace answers every name as before, loading a subpackage only when
it is asked for.  Nothing is imported by :func:`install` itself.
"""
from __future__ import annotations

import importlib.abc
import importlib.util
import sys

#: The module that clones the numpy namespace.
TARGET = "scipy._lib.array_api_compat.numpy"
#: numpy's lazily imported subpackages that the clone would otherwise import.
LAZY = ("f2py", "testing", "ma", "polynomial", "random", "ctypeslib", "rec", "char",
        "strings", "test")


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name != TARGET:
            return None
        sys.meta_path.remove(self)  # once: from here on, the ordinary finders only
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        spec.loader = _Loader(spec.loader)
        return spec


class _Loader(importlib.abc.Loader):
    def __init__(self, inner):
        self.inner = inner

    def create_module(self, spec):
        return self.inner.create_module(spec)

    def exec_module(self, module):
        import numpy
        hidden = {n for n in LAZY if f"numpy.{n}" not in sys.modules}
        saved_all = numpy.__all__
        had_dir = "__dir__" in vars(numpy)
        saved_dir = numpy.__dir__
        numpy.__all__ = [n for n in saved_all if n not in hidden]
        numpy.__dir__ = lambda: [n for n in saved_dir() if n not in hidden]
        try:
            self.inner.exec_module(module)
        finally:
            numpy.__all__ = saved_all
            if had_dir:
                numpy.__dir__ = saved_dir
            else:
                del numpy.__dir__
        if "__getattr__" not in vars(module):
            def __getattr__(name: str):
                if name in hidden:
                    return getattr(numpy, name)
                raise AttributeError(f"module {module.__name__!r} has no attribute {name!r}")
            module.__getattr__ = __getattr__


def install() -> None:
    """Install the finder, unless scipy's clone already exists or the finder is in place."""
    if TARGET in sys.modules or any(isinstance(f, _Finder) for f in sys.meta_path):
        return
    sys.meta_path.insert(0, _Finder())
