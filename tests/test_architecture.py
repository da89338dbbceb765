"""The package map holds: layers point one way, no import circles, commands stay shells.

The import graph is read from the source (every ``import`` statement, at module level
or inside a function, except under ``if TYPE_CHECKING:``), so a lazy import that
closes a circle counts as a circle.
"""
from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("netlists", "circuits", "analog", "isd")
#: Who may import whom: each package only from those before it.
LAYERS = {"netlists": set(), "circuits": {"netlists"}, "analog": {"netlists", "circuits"},
          "isd": {"netlists", "circuits", "analog"}}
#: The commands (``python -m …``): thin shells and argument parsers; library modules
#: never import them.
COMMANDS = {"isd.synth", "isd.optimize", "isd.transmissibility", "isd.networks", "isd.__main__",
            "isd.study.__main__", "isd.search.__main__", "circuits.__main__",
            "circuits.analogy.__main__", "analog.__main__"}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}


def _type_checking(node: ast.AST) -> bool:
    return isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The project modules ``name`` imports (a package import of a submodule counts as
    that submodule)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if _type_checking(node):
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[:len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return {m for m in found if m in known and m != name}


@pytest.fixture(scope="module")
def graph() -> nx.DiGraph:
    modules = _modules()
    g = nx.DiGraph()
    g.add_nodes_from(modules)
    for name, path in modules.items():
        g.add_edges_from((name, m) for m in _imports(name, path, set(modules)))
    return g


def _parents(module: str) -> set[str]:
    parts = module.split(".")
    return {".".join(parts[:i]) for i in range(1, len(parts))}


def test_no_import_circles(graph):
    # a package's __init__ re-exporting its submodules is not a circle
    g = nx.DiGraph((a, b) for a, b in graph.edges if b not in _parents(a))
    circles = sorted(sorted(c) for c in nx.strongly_connected_components(g) if len(c) > 1)
    assert circles == []


def test_layers_point_one_way(graph):
    wrong = [(a, b) for a, b in graph.edges
             if a.split(".")[0] != b.split(".")[0]
             and b.split(".")[0] not in LAYERS[a.split(".")[0]]]
    assert wrong == []


def test_no_library_module_imports_a_command(graph):
    wrong = [(a, b) for a, b in graph.edges if b in COMMANDS and a not in COMMANDS]
    assert wrong == []


def test_commands_are_shells(graph):
    """A command module holds its argument parsing only: at most 120 lines."""
    modules = _modules()
    long = {c: n for c in COMMANDS if c in modules
            if (n := len(modules[c].read_text(encoding="utf-8").splitlines())) > 120}
    assert long == {}


def test_no_module_over_500_lines():
    long = {n: k for n, p in _modules().items()
            if (k := len(p.read_text(encoding="utf-8").splitlines())) > 500}
    assert long == {}


def _rooms() -> dict[str, tuple[int, str]]:
    """``isd`` module → (floor, room) from the table of ``docs/architecture.md``."""
    import re

    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    rooms = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 4 or not cells[0].isdigit():
            continue
        floor = int(cells[0])
        package = re.search(r"isd(\.\w+)?", cells[1]).group(0)
        for name in re.findall(r"`(\w+)`", cells[3]):
            rooms[f"{package}.{name}"] = (floor, package)
    return rooms


def test_the_architecture_table_lists_every_isd_module():
    listed = set(_rooms())
    modules = {m for m, p in _modules().items() if m.startswith("isd.")
               and p.name != "__init__.py" and m not in {"isd.study.__main__", "isd.search.__main__"}}
    assert sorted(modules - listed) == [] and sorted(listed - modules) == []


def test_imports_follow_the_floors_of_the_architecture_table(graph):
    """A room imports only from rooms on lower floors, from its own room, or from the
    top floor's base modules; the commands (shells) may import anything."""
    rooms = _rooms()
    wrong = []
    for a, b in graph.edges:
        if a not in rooms or b not in rooms or a in COMMANDS or b in COMMANDS:
            continue
        (fa, ra), (fb, rb) = rooms[a], rooms[b]
        if ra != rb and not fb < fa and not (fb == 0 and rb == "isd"):
            wrong.append((a, b))
    assert wrong == []
