"""``python -m isd.networks``: list the network classes, print one, or write or check
``networks.lib`` (a thin shell over :mod:`isd.design.networks`)."""
from __future__ import annotations

from typing import Sequence

__all__ = ["main"]

#: The generated library (bundled lib/ of :mod:`netlists`); equal to
#: ``isd.design.networks.LIBRARY_FILE`` (tested), named here so that --help loads no numerics.
LIBRARY_FILE = "networks.lib"


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m isd.networks [CLASS [--seat [--absolute] | --toml]] [-o FILE]``, or
    ``--write -o FILE``, or ``--check``: list the classes, print one class's ``TNET``
    subcircuit, the generic seat switched to it or its design variables as a study's
    ``[variables]`` table; write the generated ``networks.lib`` to FILE (never into the
    installed package unless FILE names it), or check the installed one.  Exit codes: 0 ok (``--check``: up to date); 1 ``--check``: stale; 2 bad input (an
    unknown class, options that conflict or would be ignored) or an existing ``--out``
    without ``--force``; 4 ``--out`` cannot be written."""
    import argparse
    import sys

    from circuits.cliutil import add_out, add_version, run_command

    ap = argparse.ArgumentParser(prog="python -m isd.networks", description=main.__doc__)
    add_version(ap)
    add_out(ap, metavar="FILE", help="write what would be printed (or, with --write, the "
            "library) to FILE (atomically)")
    ap.add_argument("--force", action="store_true", help="replace an existing --out FILE")
    ap.add_argument("cls", nargs="?", help="a class: print its .subckt TNET")
    ap.add_argument("--seat", action="store_true", help="print the generic seat (the bundled seat_tnet.net) with this class")
    ap.add_argument("--absolute", action="store_true",
                    help="with --seat: absolute .include paths (run from anywhere)")
    ap.add_argument("--toml", action="store_true", help="print its [variables] table")
    ap.add_argument("--write", action="store_true",
                    help=f"write the generated {LIBRARY_FILE} to -o FILE (required; e.g. "
                    f"-o netlists/lib/{LIBRARY_FILE} in a source checkout)")
    ap.add_argument("--check", action="store_true",
                    help=f"fail (exit 1) if the installed lib/{LIBRARY_FILE} is stale")
    args = ap.parse_args(argv)
    return run_command(lambda: _main(args, sys.stdout))


def _conflict(args) -> str | None:
    """Why these options cannot go together (one would be ignored), or None."""
    given = [f"--{o}" for o in ("write", "check", "seat", "toml", "absolute") if getattr(args, o)]
    if args.write and args.check:
        return "choose one of --write and --check"
    if (args.write or args.check) and args.cls:
        return f"{given[0]} is about the whole library: a CLASS ({args.cls}) is not used"
    if (args.write or args.check) and (args.seat or args.toml or args.absolute):
        return f"{given[0]} does not combine with {given[1]}"
    if args.check and args.out:
        return "--check checks the installed library; -o is not used"
    if args.write and not args.out:
        return f"--write needs -o FILE (e.g. -o netlists/lib/{LIBRARY_FILE} in a checkout)"
    if args.seat and args.toml:
        return "choose one of --seat and --toml"
    if (args.seat or args.toml) and not args.cls:
        return f"{'--seat' if args.seat else '--toml'} needs a CLASS"
    if args.absolute and not args.seat:
        return "--absolute applies to --seat only"
    return None


def _main(args, out) -> int:
    import netlists
    from circuits.cliutil import OK, BadInput, check_out_file
    from circuits.fileio import write_atomic
    conflict = _conflict(args)
    if conflict:
        raise BadInput(conflict)
    if args.cls:
        try:
            _lib().network_class(args.cls)
        except KeyError as exc:
            raise BadInput(exc.args[0]) from None
    if args.check:
        path = netlists.lib(LIBRARY_FILE)
        stale = not path.is_file() or path.read_text(encoding="utf-8") != _lib().library_text()
        fix = f"python -m isd.networks --write -o {path} --force"
        print(f"{path}: {f'stale ({fix})' if stale else 'up to date'}", file=out)
        return int(stale)
    text = _lib().library_text() if args.write else _listing(args)
    if args.out is None:
        print(text, end="", file=out)
        return OK
    check_out_file(args.out, args.force)
    write_atomic(args.out, text)  # an OSError is exit 4, naming the file
    if args.write:
        print(f"wrote {args.out}", file=out)
    return OK


def _listing(args) -> str:
    """What ``python -m isd.networks`` prints for ``args`` (no --write / --check)."""
    if args.cls and args.seat:
        return _lib().seat_text(args.cls, absolute=args.absolute)
    if args.cls and args.toml:
        cls = _lib().network_class(args.cls)
        lines = ["[variables]"]
        lines += [f"{v.name} = {{ low = {v.low:g}, high = {v.high:g} }}  # {q.kind} [{q.unit}]"
                  for v, q in zip(cls.variables(), cls.parameters)]
        lines.append('b0 = { low = 0, high = 200, scale = "linear" }  # inerter [kg]')
        return "\n".join(lines) + "\n"
    if args.cls:
        return _lib().tnet(args.cls)[0]
    return "".join(f"{cls.subckt_name:22s} {cls.structure}\n" for cls in _lib().classes().values())



def _lib():
    """:mod:`isd.design.networks`, imported when a command needs it (after the options)."""
    from isd.design import networks
    return networks

if __name__ == "__main__":
    raise SystemExit(main())
