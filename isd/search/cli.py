"""``python -m isd.search --max-elements N (--count | --list | -o DIR [options])``.

``--count`` / ``--list``: the reduced series–parallel spring–damper–inerter
networks of 1 … N elements.  ``-o DIR``: the network search — every network ×
every road scenario optimised on Dask workers, results in ``DIR/results.sqlite``
(:mod:`isd.search.run`).

Exit codes: 0 ok, 2 bad input, 3 numerical failure (a task failed or a stored
optimum failed its re-check or PR certificate), 4 the results cannot be
written, 130 interrupted (the stored results are kept; rerun to resume).
"""
from __future__ import annotations

import argparse
import sys
from typing import Sequence, TextIO

from circuits.cliutil import (
    BAD_INPUT,
    CANNOT_WRITE,
    FAILED,
    INTERRUPTED,
    OK,
    BadInput,
    CannotWrite,
    Failed,
    at_least,
    check_out_dir,
)
from isd.defaults import NETLIST_CHECK_RTOL
from isd.search.enumerate import MAX_ELEMENTS, count, expression, networks
from isd.search.task import B0_RANGE, RANGES, SETTINGS

#: Options of the search, ignored by --count and --list.
SEARCH_OPTIONS = ("out", "workers", "scheduler", "scenarios", "particles", "iterations", "seed",
                  "limit")

EPILOG = f"""\
networks: series-parallel one-ports of springs k, dampers c and inerters b, each
counted once (series and parallel are associative and commutative) and reduced (no
two elements of the same kind directly in series or in parallel); 3, 6, 20, 90,
432, 2202, 11700, 64242 networks of exactly 1 ... 8 elements.  Expressions use
'∥' for parallel and '+' for series, e.g. c ∥ (k + (c ∥ (c + b))).
N is at most {MAX_ELEMENTS}.

search (-o DIR): one task per network x scenario.  The seat is netlists/seat_tnet.net
(k1 || b0 || T(s), five-DOF human) with T(s) the network; a seeded PSO (+ SLSQP polish)
minimises the seat RMS acceleration with SWS <= the passive seat's SWS (Formula 9's J
is recorded too), over dampers {RANGES['c'][0]:g}-{RANGES['c'][1]:g} N*s/m, springs \
{RANGES['k'][0]:g}-{RANGES['k'][1]:g} N/m,
inerters {RANGES['b'][0]:g}-{RANGES['b'][1]:g} kg (log) and b0 {B0_RANGE[0]:g}-{B0_RANGE[1]:g} kg \
(linear); each optimum is re-checked by the
one-design netlist path and its T(s) certified positive-real.  Results are stored in
DIR/results.sqlite (table results, one row per network and scenario) as they arrive.
An existing DIR is resumed: stored tasks are not run again (a resumed search must
use the same --seed, --particles, --iterations, --no-polish); --force deletes the
stored results and starts afresh.
A network that forms a loop of springs (e.g. springs alone joining base and seat,
beside k1) or a cutset of inerters has a conserved mode at s = 0 (an indeterminate
preload, a trapped momentum): it is evaluated in the relaxed state (no preload, no
trapped momentum), which leaves every RMS unchanged; column 'conserved' names it
('spring-loop' or 'inerter-cutset'), and the summary counts such networks.
scenarios: default ISO 8608 classes B, C, D at 36, 72, 108 km/h; --scenarios FILE is
JSON or TOML: a list 'scenarios' of tables {{name, road_class, speed_kmh}}.
workers: --workers K starts a local Dask cluster of K single-threaded processes
(0: no Dask, run in this process); --scheduler ADDRESS uses a running cluster whose
workers have this package installed (reached before DIR is written: an unreachable
scheduler is exit 2 and leaves DIR as it was; a worker lost mid-run loses no task).
exit codes: 0 ok, 2 bad input, 3 numerical failure, 4 cannot write, 130 interrupted."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):                      # "error: ..." and exit 2
        self.exit(BAD_INPUT, f"error: {message}\n(see {self.prog} --help)\n")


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
                            "network search, or run the search.", epilog=EPILOG)
    p.add_argument("--max-elements", type=_element_count, metavar="N",
                   help=f"networks of 1 ... N elements (1 <= N <= {MAX_ELEMENTS})")
    p.add_argument("--count", action="store_true",
                   help="print 'elements=<n> networks=<count>' for n = 1 ... N")
    p.add_argument("--list", action="store_true",
                   help="print '<n>\\t<expression>' for every network of 1 ... N elements")
    p.add_argument("-o", "--out", metavar="DIR",
                   help="search directory (results.sqlite; resumed if it holds results)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=at_least(0), metavar="K",
                       help="local Dask worker processes (default 2; 0: no Dask)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a running Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--scenarios", metavar="FILE", help="road scenarios (JSON or TOML)")
    p.add_argument("--particles", type=at_least(2), metavar="P",
                   help=f"PSO particles per task (default {SETTINGS['particles']})")
    p.add_argument("--iterations", type=at_least(1), metavar="I",
                   help=f"PSO iterations per task (default {SETTINGS['iterations']})")
    p.add_argument("--seed", type=int, metavar="S", help="search seed (default 1)")
    p.add_argument("--no-polish", action="store_true", help="skip the SLSQP polish of each optimum")
    p.add_argument("--limit", type=at_least(0), metavar="K",
                   help="stop after K new results (rerun to continue)")
    p.add_argument("--force", action="store_true",
                   help="delete the results stored in DIR and start afresh (default: resume)")
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    return p


def main(argv: Sequence[str] | None = None, out: TextIO | None = None,
         err: TextIO | None = None) -> int:
    """Run the command line; returns the exit code."""
    from circuits.cliutil import run_command
    from isd.errors import EXIT_CODES
    from isd.search.store import StoreError
    out, err = out or sys.stdout, err or sys.stderr
    args = build_parser().parse_args(argv)
    return run_command(lambda: _main(args, out, err), {**EXIT_CODES, StoreError: CANNOT_WRITE},
                       err=err)


def _main(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    if args.max_elements is None:
        raise BadInput("--max-elements N is required")
    if args.count or args.list:
        given = [f"--{o.replace('_', '-')}" for o in SEARCH_OPTIONS if getattr(args, o) is not None]
        given += ["--force"] * args.force + ["--no-polish"] * args.no_polish
        for o in given:
            print(f"warning: {o} is ignored with --count/--list", file=err)
        for n in range(1, args.max_elements + 1):
            if args.count:
                print(f"elements={n} networks={count(n)}", file=out)
            if args.list:
                for net in networks(n):
                    print(f"{n}\t{expression(net)}", file=out)
        return OK
    if args.out is None:
        raise BadInput("give --count, --list, or -o DIR to run the search")
    check_out_dir(args.out)  # before the cluster starts, not after
    return _search(args, out, err)


def _search(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from isd.errors import InputError
    from isd.search.run import run_search
    from isd.search.scenarios import load_scenarios
    from isd.search.store import StoreError

    try:
        scenarios = load_scenarios(args.scenarios) if args.scenarios else None
        summary = run_search(
            args.max_elements, args.out, scenarios,
            particles=args.particles or SETTINGS["particles"],
            iterations=args.iterations or SETTINGS["iterations"], polish=not args.no_polish,
            seed=1 if args.seed is None else args.seed,
            workers=2 if args.workers is None else args.workers, scheduler=args.scheduler,
            force=args.force, limit=args.limit, err=err)
    except (InputError, StoreError):
        raise
    except Exception as exc:  # no traceback on the command line
        raise Failed(f"the search failed: {type(exc).__name__}: {exc}") from None
    print(f"results: {summary.path} ({summary.total} tasks: {summary.computed} computed now, "
          f"{summary.resumed} stored before, {len(summary.failures)} failed; "
          f"{summary.seconds:.1f} s)", file=out)
    print(report(summary.path, args.max_elements), file=out, end="")
    try:
        from isd.search.report import write_report
        written = write_report(summary.path.parent, args.max_elements)
        print(f"report: {summary.path.parent / written[0]}", file=out)
    except OSError as exc:
        raise CannotWrite(f"cannot write the report: {exc.strerror or exc}") from None
    except Exception as exc:  # the results are stored; say why the report is missing
        raise Failed(f"the report failed ({type(exc).__name__}: {exc}); the results are in "
                     f"{summary.path}, and a rerun writes the report again") from None
    for f in summary.failures[:5]:
        print(f"error: {f['network']} on {f['scenario']}: {f['error']}", file=err)
    if summary.failures:
        print(f"error: {len(summary.failures)} task(s) failed (kept in table failures; "
              "a rerun retries them)", file=err)
    for r in summary.check_failures[:5]:
        print(f"error: {r['network']} on {r['scenario']}: the one-design re-check differs by "
              f"{r['netlist_check_rel']:.3g} (relative; allowed "
              f"{r.get('netlist_check_tol') or NETLIST_CHECK_RTOL:.3g})", file=err)
    for r in summary.ill_conditioned[:5]:
        print(f"warning: {r['network']} on {r['scenario']}: an ill-conditioned optimum (an almost "
              f"undamped mode: its variances are uncertain at {r['netlist_check_tol']:.2g}); the "
              f"one-design re-check differs by {r['netlist_check_rel']:.3g}", file=err)
    if summary.uncertified:
        print(f"warning: {len(summary.uncertified)} optimum(s) not certified positive-real by "
              "isd.synthesis.positive_real.certify (column pr_reason), e.g. "
              f"{summary.uncertified[0]['network']}: {summary.uncertified[0]['pr_reason']}",
              file=err)
    if summary.failures or summary.check_failures:
        return FAILED
    if summary.interrupted:
        left = summary.total - summary.resumed - summary.computed
        if args.limit is not None:  # stopped as asked
            print(f"stopped with {left} task(s) left: rerun the same command to resume", file=err)
            return OK
        print(f"error: interrupted with {left} task(s) left (the stored results are kept: "
              "rerun the same command to resume)", file=err)
        return INTERRUPTED
    return OK


def report(path, max_elements: int) -> str:
    """Per scenario and element count: networks stored, feasible, and the best one."""
    from isd.search.report import summarise
    from isd.search.store import Store

    with Store(path.parent) as store:
        rows = [r for r in store.rows() if r["elements"] <= max_elements]
    lines = []
    for name, table in summarise(rows).items():
        r0 = next(r for r in rows if r["scenario"] == name)
        lines.append(f"scenario {name} (class {r0['road_class']}, {r0['speed_kmh']:g} km/h; "
                     f"passive seat RMS {r0['passive_seat_rms']:.4f} m/s^2, "
                     f"SWS {1e3 * r0['passive_sws']:.3f} mm)")
        lines.append(f"  {'n':>2} {'nets':>5} {'feas':>5} {'s=0':>5}  {'seat RMS':>8} "
                     f"{'reduct':>7} {'SWS/p':>6} {'J9':>6}  best network")
        for n, nets, feas, loops, b in table:
            if b is None:
                lines.append(f"  {n:>2} {nets:>5} {0:>5} {loops:>5}  (none feasible)")
                continue
            lines.append(f"  {n:>2} {nets:>5} {len(feas):>5} {loops:>5}  {b['seat_rms']:>8.4f} "
                         f"{100 * b['reduction']:>6.2f}% {b['sws'] / b['passive_sws']:>6.3f} "
                         f"{b['formula9']:>6.4f}  {b['network']}")
    return "\n".join(lines) + ("\n" if lines else "")
