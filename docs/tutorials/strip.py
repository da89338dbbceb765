"""Strip outputs and execution counts from the tutorials, in place.

``python docs/tutorials/strip.py [NOTEBOOK ...]`` (default: every ``*.ipynb`` beside this
file).  Run it before committing a notebook you executed; ``tests/test_tutorials.py``
fails on a notebook that carries outputs.  Needs ``nbformat`` (the ``test`` extra).
"""
from __future__ import annotations

import sys
from pathlib import Path


def strip(path: Path) -> bool:
    """Remove outputs, execution counts and run metadata of ``path``; True if it changed."""
    import nbformat

    nb = nbformat.read(path, as_version=4)
    before = path.read_text(encoding="utf-8")
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
        cell.metadata.pop("execution", None)
    # the kernel's version details are the runner's, not the lesson's
    nb.metadata["language_info"] = {"name": nb.metadata.get("language_info", {}).get("name",
                                                                                     "python")}
    after = nbformat.writes(nb) + "\n"
    if after != before:
        # written whole through a temporary file, so an interrupted run leaves the old copy
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(after, encoding="utf-8")
        tmp.replace(path)
    return after != before


def main(argv: list[str]) -> int:
    paths = [Path(a) for a in argv] or sorted(Path(__file__).parent.glob("*.ipynb"))
    for p in paths:
        if not p.is_file():
            print(f"error: {p}: no such notebook", file=sys.stderr)
            return 2
    for p in paths:
        print(f"{p}: {'stripped' if strip(p) else 'already clean'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
