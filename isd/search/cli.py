"""``python -m isd.search --max-elements N --count``: the reduced series–parallel
spring–damper–inerter networks of 1 … N elements.

Exit codes: 0 ok, 2 bad input (or a search option that is not implemented yet).
"""
from __future__ import annotations

import argparse
import sys
from typing import Sequence, TextIO

from .enumerate import MAX_ELEMENTS, count, expression, networks

#: Options of the network search to come: declared, refused for now.
NOT_IMPLEMENTED = ("out", "workers", "scheduler", "scenarios")

EPILOG = f"""\
networks: series-parallel one-ports of springs k, dampers c and inerters b, each
counted once (series and parallel are associative and commutative) and reduced (no
two elements of the same kind directly in series or in parallel); 3, 6, 20, 90,
432, 2202, 11700, 64242 networks of exactly 1 ... 8 elements.  Expressions use
'∥' for parallel and '+' for series, e.g. c ∥ (k + (c ∥ (c + b))).
N is at most {MAX_ELEMENTS}.  --out, --workers, --scheduler, --scenarios belong to
the optimisation search over the networks, which is not implemented yet."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):                      # "error: ..." and exit 2
        self.exit(2, f"error: {message}\n(see {self.prog} --help)\n")


def _element_count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer from 1 to {MAX_ELEMENTS}, "
                                         f"got {text!r}") from None
    if not 1 <= n <= MAX_ELEMENTS:
        raise argparse.ArgumentTypeError(f"must be from 1 to {MAX_ELEMENTS}, got {n}")
    return n


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m isd.search``."""
    from isd import __version__
    p = _Parser(prog="python -m isd.search", formatter_class=argparse.RawDescriptionHelpFormatter,
                description="Enumerate the spring-damper-inerter networks of an exhaustive "
                            "network search.", epilog=EPILOG)
    p.add_argument("--max-elements", type=_element_count, metavar="N",
                   help=f"networks of 1 ... N elements (1 <= N <= {MAX_ELEMENTS})")
    p.add_argument("--count", action="store_true",
                   help="print 'elements=<n> networks=<count>' for n = 1 ... N")
    p.add_argument("--list", action="store_true",
                   help="print '<n>\\t<expression>' for every network of 1 ... N elements")
    p.add_argument("--out", metavar="DIR", help="output directory (not implemented yet)")
    p.add_argument("--workers", type=int, metavar="W",
                   help="parallel optimisation workers (not implemented yet)")
    p.add_argument("--scheduler", metavar="NAME", help="work scheduler (not implemented yet)")
    p.add_argument("--scenarios", metavar="FILE", help="road/load scenarios (not implemented yet)")
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    return p


def main(argv: Sequence[str] | None = None, out: TextIO | None = None,
         err: TextIO | None = None) -> int:
    """Run the command line; returns the exit code."""
    out, err = out or sys.stdout, err or sys.stderr
    args = build_parser().parse_args(argv)
    pending = [f"--{o}" for o in NOT_IMPLEMENTED if getattr(args, o) is not None]
    if not (args.count or args.list):
        what = f"{pending[0]} is" if pending else "the network search is"
        print(f"error: {what} not implemented yet; use --count or --list", file=err)
        return 2
    if args.max_elements is None:
        print("error: --max-elements N is required", file=err)
        return 2
    for o in pending:
        print(f"warning: {o} is not implemented yet; ignored", file=err)
    for n in range(1, args.max_elements + 1):
        if args.count:
            print(f"elements={n} networks={count(n)}", file=out)
        if args.list:
            for net in networks(n):
                print(f"{n}\t{expression(net)}", file=out)
    return 0
