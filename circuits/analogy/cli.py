"""``python -m circuits.analogy FILE [--dual] [--to mechanical] [-o OUT] [--force]``,
or ``python -m circuits.analogy FILE --html OUT.html [--port P N] [--force]`` (the page).

Exit codes: 0 ok; 2 bad input (unreadable file, syntax errors, an element with
no mechanical reading, a refused output file, bad arguments).
"""
from __future__ import annotations

import argparse
import sys
from typing import Sequence, TextIO

from .. import fileio
from ..cliutil import BAD_INPUT, OK, BadInput, add_out, add_version, run_command
from ..errors import NetlistError
from ..parser import parse_file
from ..writer import analysis_card
from . import text as tx
from .mechanics import ANALOGY, MechanicalError
from .reading import read_mechanical


def _epilog() -> str:
    rows = "\n".join(f"  {r.kind:<26} {r.unit:<8} {r.mobility:<32} {r.impedance}"
                     for r in ANALOGY)
    return f"""\
The file is a SPICE netlist in the force-current (mobility) analogy: node voltage
= velocity [m/s], branch current = force [N], node 0 = the inertial frame.

  {'element':<26} {'unit':<8} {'force-current (mobility)':<32} force-voltage (impedance)
{rows}

Readings that could be ambiguous are stated: a capacitor to ground is a mass, a
capacitor between two other nodes an inerter; R, L, C behind a motor's electrical
port stay electrical.  Instances of lib/nonlinear.lib (endstop, coulomb, asymdamper)
are read as end-stops, dry friction and asymmetric dampers (they have no dual).  Negative values, rigid links (L = 0), F/G/H sources, gains
other than 1 and non-motor two-ports are errors naming the line.

--dual writes the force-voltage netlist: one loop per moving point (current =
velocity), the elements between two moving points in series in a "pair loop"
coupled to the two point loops by 1:1 ideal transformers; the motor becomes the
gyrator motor_fv.  No planarity is needed.

Examples:
  python -m circuits.analogy netlists/seat_isd_network.net
  python -m circuits.analogy netlists/seat_mechatronic.net --dual -o seat_fv.net
  python -m circuits.analogy netlists/two_mass.net --to mechanical -o two_mass.md
  python -m circuits.analogy netlists/seat_mechatronic.net --html seat.html

--html writes one self-contained teaching page (the mechanism, the circuit and its
dual side by side, the correspondences, Y(s) at --port or the declared port, the
transmissibility of the declared probes); elements with no mechanical reading are
listed on the page instead of being errors.

Exit codes: 0 ok, 2 bad input (errors are printed as path:line:col)."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (its ``--help`` carries the analogy table)."""
    p = argparse.ArgumentParser(
        prog="python -m circuits.analogy", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Read a force-current (mobility) netlist as mechanics: each element's "
        "mechanical meaning and the node-to-body map; or write its force-voltage dual.",
        epilog=_epilog())
    p.add_argument("file", metavar="FILE", help="mobility netlist (.net)")
    p.add_argument("--dual", action="store_true",
                   help="write the force-voltage (impedance) netlist instead of the reading")
    p.add_argument("--to", choices=("mechanical",), dest="to",
                   help="mechanical: a Markdown summary table of the mechanics")
    add_out(p, "--output", dest="output", metavar="OUT", help="write to OUT instead of stdout")
    p.add_argument("--html", metavar="OUT.html",
                   help="write the teaching page (HTML, self-contained) to OUT.html")
    p.add_argument("--port", nargs=2, metavar=("P", "N"),
                   help="with --html: the port of Y(s) (default: *@ sws, *@ network, or the "
                        "first source's nodes)")
    add_version(p)
    p.add_argument("--force", action="store_true", help="replace OUT if it exists")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:   # --help (0) or a usage error (2)
        return int(exc.code or 0)
    return run_command(lambda: run(args, sys.stdout, sys.stderr))


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Execute parsed arguments, writing to ``out``/``err``; returns the exit code, or
    raises :class:`circuits.cliutil.CommandError` for a refusal."""
    if args.dual and args.to:
        raise BadInput("choose one of --dual and --to mechanical")
    if args.html is not None or args.port:
        return _page(args, err)
    if args.output is not None:
        refusal = fileio.refusal(args.output, args.file, force=args.force)
        if refusal:
            raise BadInput(refusal)
    try:
        netlist = parse_file(args.file)
        reading = read_mechanical(netlist)
    except NetlistError as exc:
        print(exc, file=err)
        n = len([d for d in exc.diagnostics if d.severity == "error"])
        print(f"{args.file}: {n} error{'s' if n != 1 else ''}", file=err)
        return BAD_INPUT
    for w in netlist.warnings + reading.warnings:
        print(w.format(), file=err)
    if args.dual and reading.nonlinear:
        names = ", ".join(f"{m.kind} {m.name}" for m in reading.nonlinear)
        print(f"{args.file}: error: no force-voltage dual is written for nonlinear elements "
              f"({names})", file=err)
        return BAD_INPUT
    try:
        if args.dual:
            cards = [analysis_card(a) for a in netlist.analyses] or None
            fv = reading.network.to_force_voltage(*([cards] if cards else []))
            text = fv.text
        elif args.to == "mechanical":
            text = tx.markdown(reading)
        else:
            text = tx.report(reading)
    except MechanicalError as exc:
        print(f"{args.file}: error: {exc}", file=err)
        return BAD_INPUT
    if args.output is None:
        out.write(text)
        return OK
    # never over the netlist's own files (it and its includes)
    fileio.write_output(args.output, text, args.file, netlist.files)
    print(f"wrote {args.output}", file=err)
    return OK


def _page(args: argparse.Namespace, err: TextIO) -> int:
    """``--html``: the teaching page, written atomically, never over the netlist's files."""
    if args.html is None:
        raise BadInput("--port needs --html OUT.html (the page shows Y(s) at that port)")
    if args.dual or args.to or args.output is not None:
        raise BadInput("--html writes the page alone: drop --dual, --to and -o")
    refusal = fileio.refusal(args.html, args.file, force=args.force)
    if refusal:
        raise BadInput(refusal)
    try:
        netlist = parse_file(args.file)
    except NetlistError as exc:
        print(exc, file=err)
        n = len([d for d in exc.diagnostics if d.severity == "error"])
        print(f"{args.file}: {n} error{'s' if n != 1 else ''}", file=err)
        return BAD_INPUT
    if args.port:
        known = {"0", "gnd", *netlist.nodes}
        bad = [x for x in args.port if x.lower() not in known]
        if bad:
            raise BadInput(f"--port: '{bad[0]}' is not a node of {args.file}")
    from .page import page_html  # lazy: sympy and the drawing engine only for a page

    try:
        page = page_html(netlist, tuple(args.port) if args.port else None)
    except NetlistError as exc:
        print(exc, file=err)
        return BAD_INPUT
    for w in netlist.warnings:
        print(w.format(), file=err)
    for line in page.notes:
        print(line, file=err)
    fileio.write_output(args.html, page.html, args.file, netlist.files)
    print(f"wrote {args.html}", file=err)
    return OK
