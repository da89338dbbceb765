"""The tutorials in docs/tutorials run from a clean kernel and are stored stripped.

Each notebook is executed with nbclient (kernel ``python3``, working directory a fresh
temporary folder, a time limit per cell); an exception in any cell — including a failed
``assert`` comparing two analyses — fails the test.  The stored files must carry no
outputs and no execution counts, so the repository holds lessons, not results.
"""
from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TUTORIALS = ROOT / "docs" / "tutorials"
NOTEBOOKS = ("01-analogy-in-ten-minutes.ipynb", "02-from-T-to-a-mechatronic-inerter.ipynb",
             "03-the-seat-study.ipynb")
#: Per cell [s]: each notebook runs in well under a minute; this only stops a hang.
CELL_TIMEOUT = 120

_MISSING = [m for m in ("nbformat", "nbclient", "ipykernel") if importlib.util.find_spec(m) is None]
needs_jupyter = pytest.mark.skipif(
    bool(_MISSING), reason=f"{', '.join(_MISSING)} not installed (pip install -e '.[test]')")


def _read(name: str):
    import nbformat

    return nbformat.read(TUTORIALS / name, as_version=4)


def test_the_tutorials_are_the_ones_listed():
    """A notebook added to docs/tutorials is executed here too (or the list is wrong)."""
    assert sorted(p.name for p in TUTORIALS.glob("*.ipynb")) == sorted(NOTEBOOKS)


@needs_jupyter
@pytest.mark.parametrize("name", NOTEBOOKS)
def test_stored_notebook_is_stripped_and_a_lesson(name):
    import nbformat

    nb = _read(name)
    nbformat.validate(nb)
    assert nb.nbformat == 4
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, f"{name}: no code cells"
    dirty = [i for i, c in enumerate(nb.cells) if c.cell_type == "code"
             and (c.outputs or c.execution_count is not None)]
    assert not dirty, (f"{name}: cells {dirty} carry outputs or execution counts; strip them "
                       f"(python docs/tutorials/strip.py)")
    prose = [c for c in nb.cells if c.cell_type == "markdown"]
    # a lesson, not a script: prose between the code, and the first cell says what it is
    assert nb.cells[0].cell_type == "markdown" and nb.cells[0].source.startswith("# ")
    assert len(prose) >= len(code) - 1


@needs_jupyter
@pytest.mark.slow
@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_runs_from_a_clean_kernel(name, tmp_path):
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError

    nb = _read(name)
    client = NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    try:
        client.execute()
    except CellExecutionError as exc:
        pytest.fail(f"{name}: a cell failed:\n{exc}")
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    text = "\n".join(o.get("text", "") for o in outputs)
    # a warning in a lesson is a bug in it (the suite treats warnings as errors too)
    stderr = [o.text for o in outputs if o.output_type == "stream" and o.name == "stderr"]
    assert not stderr, f"{name} wrote to stderr:\n" + "\n".join(stderr)
    # each lesson plots its comparison
    assert any("image/png" in o.get("data", {}) for o in outputs), f"{name}: no figure shown"
    if os.environ.get("ISD_REQUIRE_NGSPICE") == "1":
        # CI installs ngspice: the cross-check must have run, not printed its skip line
        assert "skipped: ngspice" not in text
    # the repository's copy is untouched by running it
    assert not any(c.outputs for c in _read(name).cells if c.cell_type == "code")
