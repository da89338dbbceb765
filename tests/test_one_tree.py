"""One series–parallel tree, one admittance recursion, one mechatronic writer (issue 21).

The admittance of a series–parallel network is computed by exactly one recursion,
:func:`isd.synthesis.network.fold_admittance` (exact polynomials and complex arrays are
its arithmetics); independent oracles live only in ``tests/``.  The guard reads the
source: a function that tells series from parallel (``isinstance(x, Parallel)``,
``node[0] == PARALLEL``, …) and multiplies or divides is an admittance recursion.
"""
from __future__ import annotations

import ast
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("netlists", "circuits", "analog", "isd")
#: The one recursion: (module, function).
THE_ONE = {("isd.synthesis.network", "fold_admittance.rec")}
_SP_WORDS = {"Parallel", "Series", "PARALLEL", "SERIES"}
_KINDS = {"spring", "damper", "inerter"}
_LETTERS = {"c", "k", "b"}


def _discriminates(fn: ast.AST) -> bool:
    """Tells a series from a parallel connection: isinstance against Parallel/Series, or
    a comparison with PARALLEL/SERIES or the letters 'P'/'S'."""
    for node in ast.walk(fn):
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                and node.func.id == "isinstance" and len(node.args) == 2
                and any(isinstance(n, (ast.Name, ast.Attribute))
                        and (getattr(n, "id", None) or getattr(n, "attr", None)) in _SP_WORDS
                        for n in ast.walk(node.args[1]))):
            return True
        if isinstance(node, ast.Compare):
            for n in [node.left, *node.comparators]:
                if isinstance(n, ast.Name) and n.id in _SP_WORDS:
                    return True
                if isinstance(n, ast.Attribute) and n.attr in _SP_WORDS:
                    return True
                if isinstance(n, ast.Constant) and n.value in ("P", "S"):
                    return True
    return False


def _arithmetic(fn: ast.AST) -> bool:
    """Multiplies or divides, and speaks of the Laplace variable ``s`` or an element kind
    (a drawing's layout also multiplies over the tree, but knows neither)."""
    nodes = list(ast.walk(fn))
    return (any(isinstance(n, ast.BinOp) and isinstance(n.op, (ast.Mult, ast.Div)) for n in nodes)
            and any((isinstance(n, ast.Name) and n.id == "s")
                    or (isinstance(n, ast.Constant) and n.value in _KINDS)
                    or (isinstance(n, ast.Compare) and any(
                        isinstance(x, ast.Constant) and x.value in _LETTERS
                        for x in [n.left, *n.comparators])) for n in nodes))


def tree_recursions(source: str) -> list[str]:
    """Qualified names of the functions of ``source`` that compute an admittance over a
    series–parallel tree (innermost function only)."""
    found: list[str] = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                name = prefix + child.name
                inner = [c for c in ast.walk(child) if c is not child
                         and isinstance(c, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))]
                # the function's own body, nested functions judged on their own
                own = ast.Module(body=[s for s in child.body
                                       if not isinstance(s, (ast.FunctionDef,
                                                             ast.AsyncFunctionDef))],
                                 type_ignores=[])
                if _discriminates(own) and _arithmetic(own):
                    found.append(name)
                if inner:
                    visit(child, name + ".")
            elif isinstance(child, ast.ClassDef):
                visit(child, prefix + child.name + ".")
            else:
                visit(child, prefix)

    visit(ast.parse(source), "")
    return found


def _all() -> set[tuple[str, str]]:
    out = set()
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            module = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out.update((module, f) for f in tree_recursions(path.read_text(encoding="utf-8")))
    return out


def test_exactly_one_tree_admittance_recursion():
    assert _all() == THE_ONE


def test_the_guard_sees_a_second_recursion():
    """The copies this replaced (isd.search.enumerate's numeric walk over the tuple tree,
    the synthesis tree's numpy walk) are each flagged."""
    tuple_walk = '''
def admittance(net, s):
    def y(node):
        if is_leaf(node):
            return v if node == "c" else v / s
        parts = [y(ch) for ch in node[1]]
        if node[0] == PARALLEL:
            return sum(parts)
        return 1.0 / sum(1.0 / p for p in parts)
    return y(net)
'''
    dataclass_walk = '''
def _tree_eval(t, s):
    if isinstance(t, Leaf):
        return t.value * s
    ys = [_tree_eval(p, s) for p in t.parts]
    if isinstance(t, Parallel):
        return np.sum(ys, axis=0)
    return 1.0 / np.sum([1.0 / y for y in ys], axis=0)
'''
    assert tree_recursions(tuple_walk) == ["admittance.y"]
    assert tree_recursions(dataclass_walk) == ["_tree_eval"]


def test_search_tree_is_the_synthesis_tree():
    """Every searched network of up to three elements converts (isd.search.enumerate.to_tree)
    into the synthesis tree whose exact admittance, evaluated, is the numeric one, and whose
    placement and subcircuit are from_tree's and Network.subckt's."""
    from isd.search.enumerate import admittance, element_names, network, networks, subckt, to_tree
    from isd.synthesis.network import Leaf, from_tree, leaves, tree_admittance

    s = 2j * np.pi * np.logspace(-1, 2, 7)
    for n in range(1, 4):
        for net in networks(n):
            tree = to_tree(net)
            assert [lf.name for lf in leaves(tree)] == element_names(net)
            assert all(isinstance(lf, Leaf) for lf in leaves(tree))
            num, den = tree_admittance(tree)
            want = np.array([complex(num.eval(x)) / complex(den.eval(x)) for x in s])
            assert np.max(np.abs(admittance(net, s) / want - 1)) <= 1e-12
            assert network(net) == from_tree(tree)
            assert subckt(net).split("\n", 1)[1] == from_tree(tree).subckt(
                "TNET", notes=[], comments=False)


def test_a_network_without_a_tree_has_no_second_admittance():
    """The nodal-analysis admittance is an oracle of the tests (tests/oracles.py), not a
    fallback of the package: a network without its tree says so."""
    import pytest

    from isd.synthesis.network import Network, element

    net = Network((element("damper", "c1", "p", "n", 100.0),))
    with pytest.raises(ValueError, match="series-parallel tree"):
        net.admittance_poly()
    with pytest.raises(ValueError, match="series-parallel tree"):
        net.evaluate(1j)
