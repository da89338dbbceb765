"""``python -m isd.networks``: list the network classes, print one, or write or check
``networks.lib`` (a thin shell over :mod:`isd.design.networks`)."""
from __future__ import annotations

from typing import Sequence

from isd.design.networks import (
    LIBRARY_FILE,
    SEAT_FILE,
    classes,
    library_text,
    network_class,
    seat_text,
    tnet,
)

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m isd.networks [CLASS [--seat | --toml]] [--write | --check]``: list the
    classes, print one class's ``TNET`` subcircuit, the generic seat switched to it or
    its design variables as a study's ``[variables]`` table, or write or check
    ``networks.lib``.  Exit codes: 0 ok (``--check``: up to date); 1 ``--check``: stale;
    2 bad input (an unknown class) or an existing ``--out`` without ``--force``;
    4 ``--out`` cannot be written."""
    import argparse
    import os
    import sys

    import netlists
    from circuits.cliutil import add_out, add_version
    from circuits.fileio import write_atomic

    ap = argparse.ArgumentParser(prog="python -m isd.networks", description=main.__doc__)
    add_version(ap)
    add_out(ap, metavar="FILE", help="write what would be printed to FILE (atomically)")
    ap.add_argument("--force", action="store_true", help="replace an existing --out FILE")
    ap.add_argument("cls", nargs="?", help="a class: print its .subckt TNET")
    ap.add_argument("--seat", action="store_true", help=f"print {SEAT_FILE} with this class")
    ap.add_argument("--absolute", action="store_true",
                    help="with --seat: absolute .include paths (run from anywhere)")
    ap.add_argument("--toml", action="store_true", help="print its [variables] table")
    ap.add_argument("--write", action="store_true", help=f"regenerate lib/{LIBRARY_FILE}")
    ap.add_argument("--check", action="store_true", help=f"fail if lib/{LIBRARY_FILE} is stale")
    args = ap.parse_args(argv)
    if args.cls:
        try:
            network_class(args.cls)
        except KeyError as exc:
            print(f"error: {exc.args[0]}", file=sys.stderr)
            return 2
    path = netlists.lib(LIBRARY_FILE)
    if args.write:
        write_atomic(path, library_text())
        print(f"wrote {path}")
        return 0
    if args.check:
        stale = not path.is_file() or path.read_text(encoding="utf-8") != library_text()
        print(f"{path}: {'stale (python -m isd.networks --write)' if stale else 'up to date'}")
        return int(stale)
    text = _listing(args)
    if args.out is None:
        print(text, end="")
        return 0
    if os.path.isdir(args.out):
        print(f"error: --out {args.out} is a directory; name a file", file=sys.stderr)
        return 4
    if os.path.exists(args.out) and not args.force:
        print(f"error: {args.out} exists; use --force to replace it", file=sys.stderr)
        return 2
    try:
        write_atomic(args.out, text)
    except OSError as exc:
        print(f"error: cannot write {args.out}: {exc.strerror or exc}", file=sys.stderr)
        return 4
    return 0


def _listing(args) -> str:
    """What ``python -m isd.networks`` prints for ``args`` (no --write / --check)."""
    if args.cls and args.seat:
        return seat_text(args.cls, absolute=args.absolute)
    if args.cls and args.toml:
        cls = network_class(args.cls)
        lines = ["[variables]"]
        lines += [f"{v.name} = {{ low = {v.low:g}, high = {v.high:g} }}  # {q.kind} [{q.unit}]"
                  for v, q in zip(cls.variables(), cls.parameters)]
        lines.append('b0 = { low = 0, high = 200, scale = "linear" }  # inerter [kg]')
        return "\n".join(lines) + "\n"
    if args.cls:
        return tnet(args.cls)[0]
    return "".join(f"{cls.subckt_name:22s} {cls.structure}\n" for cls in classes().values())


if __name__ == "__main__":
    raise SystemExit(main())
