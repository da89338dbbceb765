"""``python -m circuits``: check a netlist, convert it to another form, or print the
driving-point admittance and impedance of a port.

Exit codes: 0 success; 2 bad input (unreadable file, syntax or topology
errors, refused output file, bad arguments).
"""
from __future__ import annotations

import argparse
import sys
from typing import Sequence, TextIO

from . import fileio
from .cliutil import BAD_INPUT, OK, BadInput, add_out, add_version, run_command
from .elements import KINDS
from .errors import NetlistError
from .immittance import MAX_ELEMENTS, MAX_SYMBOLIC_ELEMENTS
from .netlist import Netlist
from .parser import SUPPORTED_CARDS, parse_file
from .writer import analysis_card, to_lcapy, to_net, to_ngspice

#: Analyses ``check`` knows (the values of ``circuits.graph.ANALYSES``).
CHECK_ANALYSES = ("op", "ac", "tran", "noise", "ngspice", "dc", "tf")
FORMATS = ("net", "ngspice", "lcapy")

_EPILOG = """\
A netlist is a SPICE (ngspice-compatible) text file: the first line is the title,
'*' starts a comment line, ';' an inline comment, '+' continues the previous line.
Values take SPICE suffixes (f p n u m k meg g t; 'M' is milli as in SPICE) or
{expressions} of .param names.  Ground is node 0 (or gnd).

Elements:
@ELEMENTS@
  subckt    X<name> nodes... subcktname [param=value ...]

Cards: @CARDS@

Mechanics (force-current analogy): mass m -> C=m to ground, inerter b -> C=b
between nodes, spring k -> L=1/k, damper c -> R=1/c; velocity is voltage, force is
current.  Two-ports (transformer, gyrator, motor) live in netlists/lib/twoports.lib.

Examples:
  python -m circuits check seat.net --analysis ac
  python -m circuits convert seat.net --to ngspice -o seat.cir
  python -m circuits convert seat.net --to ngspice --hier
  python -m circuits convert seat.net --to lcapy
  python -m circuits immittance netlists/seat_isd_network.net --port base seat --only @network

Exit codes: 0 ok, 2 bad input (parse or topology errors, refused output).
"""


_IMMITTANCE = f"""\
Print the driving-point admittance Y(s) and impedance Z(s) = 1/Y(s) between nodes P
and N of FILE as ratios of polynomials in s, highest power first, solved exactly (the
elements' MNA stamps, determinants by sympy).  Every independent source is set to zero
(V shorted, I opened); initial conditions are ignored; common factors are cancelled.

Numeric (default): the values as typed (1.5k is 1500, {{1/c11}} with c11=400 is 1/400),
so coefficients are exact rationals (printed as 63329/100) wherever every value that
enters them is; the output says which are (a literal of more than 15 significant
digits, a function such as min() or a tc1/m= scaling makes them floats).  Both
denominators monic.  Y(s) is also printed factored over the rationals, with its zeros
and poles (exact when rational, else numerical).
--symbolic: a value written as an expression of .param names keeps it, so the
symbols are the parameters (Rc11 base seat {{1/c11}} gives c11); a value given as a
number becomes a symbol named after its element (R1 a b 1k gives R1); parameters
named like lcapy/sympy names (s, t, f, gamma...) are written p_<name>.  The
symbols' values are listed.

--only NAME...: the immittance of those elements alone: every other element is
removed (opened), the selected sources are zeroed as above.  NAME is an element
(Rc11; inside a subcircuit its flat name, c.xh.cm1), a subcircuit instance (Xh), a
definition with one instance (seat_human), or @network for the netlist's declared
'*@ network ...' list.  A part that does not touch ground is measured between P and N.

Units: Y in S, Z in Ω.  In the mobility analogy (velocity = voltage, force =
current) Y = F/v [N·s/m] is the mechanical admittance between the two points and
Z = v/F [m/(N·s)].

Size: at most {MAX_ELEMENTS} components numerically, {MAX_SYMBOLIC_ELEMENTS} symbolically
(two-ports count once); for numeric coefficients of larger circuits use
analog.immittance.admittance(netlist, P, N).

Exit codes: 0 ok (an open port prints Y(s) = 0); 2 bad input: unreadable file,
netlist errors, unknown node, P equal to N, a short-circuited port (Y infinite),
a singular circuit or one too large, an --only name the netlist does not have
(FILE:line:col for a '*@ network' member), a port node the selection does not touch,
a selection that leaves the port open, a refused output file.

Examples:
  python -m circuits immittance netlists/t_network.net --port base 0 --symbolic
  python -m circuits immittance netlists/seat_isd_network.net --port base seat --only @network
  python -m circuits immittance netlists/seat_isd_network.net --port seat 0 --only Xh -o y.txt
"""


def _epilog() -> str:
    from .controlled import LinearCurrent, LinearVoltage
    from .tline import TransmissionLine
    more = (LinearVoltage, LinearCurrent, TransmissionLine)  # forms beyond one class a letter
    elements = "\n".join(f"  {cls.description}" for cls in (*KINDS.values(), *more))
    return _EPILOG.replace("@ELEMENTS@", elements).replace("@CARDS@", ", ".join(SUPPORTED_CARDS))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (its ``--help`` lists the element library)."""
    p = argparse.ArgumentParser(
        prog="python -m circuits", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Check SPICE netlists of linear circuits, convert them, and print "
        "port immittances.",
        epilog=_epilog())
    add_version(p)
    sub = p.add_subparsers(dest="command", metavar="{check,convert,immittance}")
    c = sub.add_parser("check", help="parse a netlist and report topology problems",
                       description="Parse FILE, print a summary and every diagnostic "
                       "(parse warnings, floating nodes, voltage loops, current cut-sets).",
                       formatter_class=argparse.RawDescriptionHelpFormatter, epilog=_epilog())
    c.add_argument("file", metavar="FILE", help="netlist to check")
    c.add_argument("--analysis", choices=CHECK_ANALYSES, default=None,
                   help="check for this analysis (default: the netlist's analysis cards); "
                   "'op' and 'ngspice' also apply the DC checks (L short, C open)")
    v = sub.add_parser("convert", help="write the netlist as .net, ngspice .cir or lcapy text",
                       description="Convert FILE. Without -o the result goes to stdout.")
    v.add_argument("file", metavar="FILE", help="netlist to convert")
    v.add_argument("--to", choices=FORMATS, required=True, dest="fmt",
                   help="net: canonical netlist with subcircuits inlined; ngspice: a "
                   "self-contained deck for 'ngspice -b' (flattened unless --hier); "
                   "lcapy: lcapy netlist text (two-ports as TF/GY)")
    add_out(v, "--output", dest="output", metavar="OUT", help="write to OUT (atomically)")
    v.add_argument("--hier", action="store_true",
                   help="ngspice only: keep the subcircuit hierarchy (definitions inlined)")
    v.add_argument("--force", action="store_true", help="overwrite OUT if it exists")
    m = sub.add_parser("immittance", help="print the admittance Y(s) and impedance Z(s) "
                       "between two nodes", formatter_class=argparse.RawDescriptionHelpFormatter,
                       description=_IMMITTANCE)
    m.add_argument("file", metavar="FILE", help="netlist to solve")
    m.add_argument("--port", nargs=2, metavar=("P", "N"), required=True,
                   help="the port's nodes: Y is the current into P (out of N) per volt of "
                   "v(P) - v(N); N may be 0 (ground)")
    m.add_argument("--only", nargs="+", metavar="NAME",
                   help="the immittance of these elements alone (every other element "
                   "removed, i.e. opened): element names, one subcircuit instance or "
                   "definition, or @network for the netlist's '*@ network' list")
    m.add_argument("--symbolic", action="store_true",
                   help="coefficients in the .param names the values are written with, and "
                   "in element names for numeric values (default: numbers)")
    add_out(m, "--output", dest="output", metavar="OUT", help="write to OUT (atomically) instead "
                   "of stdout")
    m.add_argument("--force", action="store_true", help="overwrite OUT if it exists")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 ok, 2 bad input)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error (2): report, do not exit
        return int(exc.code or 0)
    if args.command is None:
        parser.print_help(sys.stderr)
        return BAD_INPUT
    if args.command == "check":
        return run_command(lambda: _check(args.file, args.analysis, sys.stdout, sys.stderr))
    if args.command == "immittance":
        return run_command(lambda: _immittance(args, sys.stdout, sys.stderr))
    return run_command(lambda: _convert(args, sys.stdout, sys.stderr))


def _load(path: str, err: TextIO) -> Netlist | None:
    try:
        netlist = parse_file(path)
    except NetlistError as exc:
        print(exc, file=err)
        n = len(exc.diagnostics)
        print(f"{path}: {n} error{'s' if n != 1 else ''}", file=err)
        return None
    return netlist


def _check(path: str, analysis: str | None, out: TextIO, err: TextIO) -> int:
    netlist = _load(path, err)
    if netlist is None:
        return BAD_INPUT
    from . import graph  # here, not at the top: networkx is not needed to convert

    diags = graph.check(netlist, analysis)
    info = graph.summary(netlist)
    names = {e.letter: type(e).__name__ for e in reversed(netlist.elements)}
    kinds = ", ".join(f"{letter.upper()} ({names.get(letter, KINDS.get(letter))}) {n}"
                      for letter, n in info["elements"].items())
    print(f"title:      {netlist.title}", file=out)
    print(f"nodes:      {info['nodes']} (+ ground)", file=out)
    print(f"elements:   {len(netlist.elements)}" + (f": {kinds}" if kinds else ""), file=out)
    insts = ", ".join(f"{i.name} ({i.subckt})" for i in netlist.instances)
    print(f"instances:  {len(netlist.instances)}" + (f": {insts}" if insts else ""), file=out)
    cards = "; ".join(analysis_card(a) for a in netlist.analyses) or "none"
    print(f"analyses:   {cards}", file=out)
    findings = list(netlist.warnings) + list(diags)
    for d in findings:
        print(d.format(), file=err)
    errors = sum(d.severity == "error" for d in findings)
    warnings = len(findings) - errors
    print(f"{path}: {errors} error{'s' if errors != 1 else ''}, "
          f"{warnings} warning{'s' if warnings != 1 else ''}", file=err)
    return BAD_INPUT if errors else OK


def _open(args: argparse.Namespace, err: TextIO):
    """The netlist of a command that may write ``--output``: refuses an existing output
    first (before any work), prints the netlist's warnings; None after an error."""
    if args.output is not None:
        refusal = fileio.refusal(args.output, args.file, force=args.force)
        if refusal:
            raise BadInput(refusal)
    netlist = _load(args.file, err)
    if netlist is not None:
        for w in netlist.warnings:
            print(w.format(), file=err)
    return netlist


def _emit(args: argparse.Namespace, text: str, netlist, out: TextIO, err: TextIO) -> int:
    """Text to stdout, or to ``--output`` — never over the netlist's own files (it and its
    includes)."""
    if args.output is None:
        out.write(text)
        return OK
    fileio.write_output(args.output, text, args.file, netlist.files)
    print(f"wrote {args.output}", file=err)
    return OK


def _convert(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    if args.hier and args.fmt != "ngspice":
        raise BadInput("--hier applies to --to ngspice only (.net output always keeps the "
                       "hierarchy; lcapy output is flat)")
    netlist = _open(args, err)
    if netlist is None:
        return BAD_INPUT
    if args.fmt == "net":
        text = to_net(netlist)
    elif args.fmt == "ngspice":
        text = to_ngspice(netlist, flatten=not args.hier)
    else:
        text = to_lcapy(netlist)
    return _emit(args, text, netlist, out, err)


def _immittance(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from .immittance import PortError, format_immittance, port_immittance
    from .selection import SelectionError

    netlist = _open(args, err)
    if netlist is None:
        return BAD_INPUT
    p, n = args.port
    try:
        result = port_immittance(netlist, p, n, symbolic=args.symbolic, only=args.only)
    except (PortError, SelectionError) as exc:
        text = str(exc)  # a message located in a file names it already
        raise BadInput(text if text.startswith(tuple(netlist.files) + (args.file,))
                       else f"{args.file}: {text}") from None
    return _emit(args, format_immittance(result, netlist.title), netlist, out, err)
