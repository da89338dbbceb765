"""One API: package-level exports, one exception root per package, one registry of defaults."""
import ast
import importlib
import inspect
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import analog
import circuits
import isd

ROOT = Path(__file__).resolve().parent.parent
ROOTS = {"circuits": circuits.CircuitError, "analog": analog.AnalogError, "isd": isd.IsdError}
BUILTIN = (ValueError, ArithmeticError, LookupError, RuntimeError, OSError, ImportError)


def _modules(package: str):
    pkg = importlib.import_module(package)
    for info in pkgutil.walk_packages(pkg.__path__, package + "."):
        if info.name.endswith("__main__"):
            continue
        yield importlib.import_module(info.name)


@pytest.mark.parametrize("package", sorted(ROOTS))
def test_every_exception_of_a_package_has_its_root(package):
    """Each exception class a package defines derives from the package's one root, and a
    public one also from the builtin that says what kind of failure it is."""
    root, seen = ROOTS[package], []
    for mod in _modules(package):
        for name, cls in vars(mod).items():
            if (inspect.isclass(cls) and issubclass(cls, BaseException)
                    and cls.__module__ == mod.__name__):
                seen.append(cls)
                assert issubclass(cls, root), f"{mod.__name__}.{name} is not a {root.__name__}"
                if not name.startswith("_") and cls is not root:
                    assert issubclass(cls, BUILTIN), f"{mod.__name__}.{name}: no builtin kind"
    assert root in seen and len(seen) >= 3


@pytest.mark.parametrize("package", ["analog", "isd"])
def test_package_level_exports_resolve_and_are_documented(package):
    pkg = importlib.import_module(package)
    assert pkg.__all__ == sorted(set(pkg.__all__), key=pkg.__all__.index)
    for name in pkg.__all__:
        obj = getattr(pkg, name)
        if callable(obj):
            assert inspect.getdoc(obj), f"{package}.{name} has no docstring"
    assert set(pkg.__all__) <= set(dir(pkg))
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        getattr(pkg, "nonexistent")


def test_importing_the_packages_loads_no_heavy_module():
    """The exports are lazy: ``import analog, isd`` loads neither scipy nor the optimisers."""
    code = ("import sys, analog, isd, circuits; "
            "print(sorted(m for m in ('scipy', 'matplotlib', 'lcapy', 'sympy', 'isd.design.optimize') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_exports_are_the_module_objects():
    from analog.ac import ac
    from isd.design.optimize import pso
    from isd.study.pipeline import run
    assert analog.ac is ac and isd.pso is pso and isd.run_study is run


def test_numerical_defaults_are_written_once():
    """No module of ``analog`` assigns a name that :mod:`analog.defaults` holds: the value
    is written in one place and imported."""
    from analog import defaults
    registry = {n for n in vars(defaults) if n.isupper()}
    offenders = []
    for path in sorted((ROOT / "analog").glob("*.py")):
        if path.name == "defaults.py":
            continue
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.Assign):
                for target in node.targets:
                    names = target.elts if isinstance(target, ast.Tuple) else [target]
                    offenders += [f"{path.name}:{node.lineno} {t.id}" for t in names
                                  if isinstance(t, ast.Name) and t.id in registry]
    assert not offenders, offenders
