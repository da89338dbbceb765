"""Write the documentation's screenshots of the analogy page from the real pages.

    python docs/screenshots.py [-o docs/img] [NAME[:KEY] ...]

For each bundled netlist NAME (default: seat_isd_network with its inerter cb0 clicked,
seat_mechatronic with its motor xm) the page ``python -m circuits.analogy
netlists/NAME.net --html`` is built into a temporary folder, opened in headless chromium
(Debian's ``chromium`` and ``chromium-driver``, selenium from the ``browser`` extra) with
every subcircuit box open and element KEY clicked (highlighted in the three drawings, its
reading shown), and the drawings and the reading are saved as ``OUT/NAME.png`` (replaced:
these files are this script's own output). Exit 0 ok, 2 bad input or no
browser, 4 a file cannot be written.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import netlists
from circuits.analogy import browser as br
from circuits.analogy.cli import main as analogy_main
from circuits.cliutil import BadInput, run_command

DOCS = Path(__file__).resolve().parent
NAMES = ("seat_isd_network:cb0", "seat_mechatronic:xm")
#: What the picture shows: the three drawings (with their headings, in the elements that
#: hold them) and the reading of the clicked element.
AROUND = ":has(> svg[data-view]), #reading"


def screenshots(names, out: Path) -> list[Path]:
    """Build each page (``NAME`` or ``NAME:KEY``), open its boxes, click KEY and save its
    PNG into ``out``; returns the paths."""
    names = [n.partition(":")[::2] for n in names]
    for name, _ in names:      # every name checked before the browser starts
        if not Path(netlists.path(f"{name}.net")).is_file():
            raise BadInput(f"no bundled netlist {name}.net")
    driver = br.start()
    written = []
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for name, key in names:
                page = Path(tmp) / f"{name}.html"
                if analogy_main([str(netlists.path(f"{name}.net")), "--html", str(page)]) != 0:
                    raise BadInput(f"the page of {name}.net was not built")
                br.load(driver, page)
                br.open_expansions(driver)
                if key:
                    found = driver.find_elements(
                        "css selector", f'svg[data-view="mechanical"] g.el[data-el="{key}"]')
                    if not found:
                        raise BadInput(f"the mechanism of {name}.net has no element {key!r}")
                    br.click(driver, found[0], "g.el")
                errors = br.console_errors(driver)
                if errors:
                    raise BadInput(f"the page of {name}.net logs errors: {errors[0]}")
                written.append(br.screenshot(driver, out / f"{name}.png", around=AROUND))
                print(f"wrote {written[-1]}", file=sys.stderr)
    finally:
        driver.quit()
    return written


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python docs/screenshots.py", description=__doc__.split("\n")[0])
    p.add_argument("names", nargs="*", metavar="NAME", default=list(NAMES),
                   help="bundled netlist without .net, and the key of an element to click "
                   "(default: %(default)s)")
    p.add_argument("-o", "--out", type=Path, default=DOCS / "img", help="folder (default: docs/img)")
    args = p.parse_args(argv)

    def body() -> int:
        screenshots(args.names, args.out)
        return 0

    return run_command(body)


if __name__ == "__main__":
    sys.exit(main())
