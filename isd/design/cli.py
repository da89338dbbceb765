"""``python -m isd.optimize SPEC.toml [-o DIR] [--seed N] [--force]``.

Exit codes: 0 ok (a feasible optimum), 2 bad input (the key or file:line:col is
named, or outputs that exist without ``--force``), 3 numerical failure (no
feasible design, or a failed self-check), 4 the outputs cannot be written.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Sequence

from isd.defaults import ITERATIONS, PARTICLES, PENALTY, ROAD_CLASS, SPEED_KMH

EPILOG = f"""\
specification (TOML; SI units; paths relative to the file, else the bundled netlists/):
  netlist = "seat_isd_network.net"   the circuit whose .params are designed; its *@ annotations
                                     declare the roles (input source, probes, sws, transmissibility)
  reference = "seat_passive.net"     design the objective and relative constraints compare against
  [input]   road_class = "{ROAD_CLASS}" (ISO 8608 A-H), speed_kmh = {SPEED_KMH:g}, road_form = "standard"|"paper",
            white_noise = "one-sided-unit"|"two-sided-unit",
            vehicle = "quarter_car.net" (one-way: the road drives it, its *@ output drives the
            netlist's *@ input; omit it for a two-way netlist whose *@ input is the road)
  [variables] NAME = {{ low = L, high = H, scale = "log"|"linear" }}   any global .param
  [objective] terms = {{ "rms.seat" = 1.0, ... }}, normalise = true, penalty = {PENALTY:g}
            metrics: rms.<probe> [m/s^2], wk.<probe> (ISO 2631-1 Wk) [m/s^2], sws [m],
            transmissibility, seat_factor [%]
  [[constraints]] metric = "sws", max = 1.0, relative = true   (metric <= max x reference)
  [optimizer] method = "pso"|"de", particles = {PARTICLES}, iterations = {ITERATIONS}, seed = 1,
            polish = true (SLSQP with the constraints, L-BFGS-B without; exact gradients),
            init = true (one particle starts at the netlist's own values)
  [roles]   overrides of the netlist's declarations: input, probes, sws, transmissibility
  [params]  .param overrides for every netlist of the spec

outputs (DIR, default out/<spec stem>): optimum.json (variables, at_bounds (the variables
within sqrt(ftol) of a bound of their range: "low"/"high"), objective, every metric, each
constraint with its margin, feasible, checks) and optimum.net (the netlist with the optimum
substituted; runs in ngspice 39).
exit codes: 0 ok (a feasible optimum); 2 bad input (the key or file:line:col is named, e.g. a
  negative low of a variable that sets an R, L or C value) or outputs that exist without --force; 3 numerical failure (no feasible design: the best one
  found is printed and nothing is written; or a failed self-check); 4 the outputs cannot be
  written; 130 interrupted
"""


def main(argv: Sequence[str] | None = None) -> int:
    from circuits.cliutil import add_out, add_version, run_command
    parser = argparse.ArgumentParser(
        prog="python -m isd.optimize", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Optimise the .param design variables of a seat netlist for ride comfort "
                    "(exact stationary response to an ISO 8608 road).", epilog=EPILOG)
    parser.add_argument("spec", help="the specification (TOML)")
    add_out(parser, help="output directory (default: out/<spec stem>)")
    parser.add_argument("--seed", type=int, help="random seed (overrides optimizer.seed)")
    parser.add_argument("--force", action="store_true", help="replace existing output files")
    add_version(parser)
    args = parser.parse_args(argv)
    from isd.errors import EXIT_CODES
    return run_command(lambda: _main(args), EXIT_CODES)


def _main(args) -> int:
    from circuits.cliutil import OK, BadInput, CannotWrite, Failed, check_out_dir
    from circuits.fileio import write_set
    from isd.design.runspec import run
    from isd.design.spec import load_spec
    from isd.errors import CheckError
    if args.out:
        check_out_dir(args.out)  # before reading the spec and the search, not after them
    spec = load_spec(args.spec)
    out = Path(args.out) if args.out else Path("out") / spec.path.stem
    check_out_dir(out)
    existing = [n for n in ("optimum.json", "optimum.net") if (out / n).exists()]
    if existing and not args.force:
        raise BadInput(f"{out / existing[0]} already exists (use --force to replace it)")
    try:
        r = run(spec, seed=args.seed)
    except ArithmeticError as exc:
        if isinstance(exc, CheckError):  # names its check itself
            raise
        raise Failed(f"numerical failure: {exc}") from None
    for w in r.built.warnings:
        print(f"warning: {w}", file=sys.stderr)
    print(_table(r))
    if not r.result.feasible:  # all or nothing: an infeasible best is no optimum to write
        raise Failed("no design meets the constraints; nothing is written (the best one found "
                     "is above; try more particles/iterations or looser constraints)")
    files = {"optimum.json": json.dumps(summary(r), indent=2) + "\n", "optimum.net": optimum_net(r)}
    problem = write_set(out, files, force=args.force, inputs=[str(spec.path)])
    if problem:
        raise CannotWrite(problem)
    print(f"written: {out / 'optimum.json'}, {out / 'optimum.net'}")
    return OK


def summary(r) -> dict:
    """optimum.json: the run's result, constraints, checks and conventions."""
    res, b = r.result, r.built
    return {"spec": str(b.spec.path), "netlist": str(b.spec.netlist),
            "reference": str(b.spec.reference) if b.spec.reference else None,
            "input": dict(b.spec.road, vehicle=str(b.spec.vehicle) if b.spec.vehicle else None,
                          coupling="one-way" if b.spec.vehicle else "two-way (one netlist)"),
            **res.to_dict(), "reference_metrics": dict(b.reference), "checks": dict(r.checks),
            "warnings": list(b.warnings),
            "units": {"rms.*": "m/s^2", "wk.*": "m/s^2", "sws": "m", "transmissibility": "1",
                      "seat_factor": "%", "variables": "SI units of each .param"},
            "conventions": {"analogy": "force-current (mobility): velocity = voltage, force = current",
                            "psd": "one-sided", "rms": "exact stationary (Lyapunov)",
                            "white_noise": b.spec.road["white_noise"]}}


def optimum_net(r) -> str:
    """The netlist with the optimum substituted (self-contained; roles kept)."""
    from circuits.parametric import Parametric
    from circuits.writer import to_net

    b, res = r.built, r.result
    net = Parametric(b.netlist, list(b.problem.names)).netlist_at(res.design)
    title, _, body = to_net(net).partition("\n")  # the body starts with the annotations
    head = [title, f"* Optimum of {b.spec.path.name} ({res.method}; objective {res.objective:.6g}; "
                   f"{'feasible' if res.feasible else 'INFEASIBLE'}):",
            "* " + ", ".join(f"{k}={v:.6g}" for k, v in res.design.items())]
    return "\n".join(head + [body])


def _table(r) -> str:
    res, ref = r.result, r.built.reference
    lines = [f"{'metric':<22}{'optimum':>14}{'reference':>14}{'change':>10}"]
    for k, v in res.metrics.items():
        if k in ref and ref[k]:
            lines.append(f"{k:<22}{v:>14.6g}{ref[k]:>14.6g}{100 * (v / ref[k] - 1):>9.2f}%")
        else:
            lines.append(f"{k:<22}{v:>14.6g}")
    for c in res.constraints:
        lines.append(f"constraint {c['metric']} <= {c['bound']:.6g}: "
                     f"{'ok' if c['satisfied'] else 'VIOLATED'} (margin {100 * c['margin']:.3g} %)")
    if res.at_bounds:  # the box, not the physics, stopped the optimum there
        lines.append("at bounds: " + ", ".join(
            f"{n} = {res.design[n]:.6g} (variables.{n}.{side})" for n, side in res.at_bounds.items())
            + "; the optimum may lie beyond them")
    lines.append(f"objective {res.objective:.6g} ({res.method}, {res.evaluations} evaluations, "
                 f"{res.seconds:.2f} s); batched vs netlist {r.checks['batched_vs_netlist_rel']:.2g}")
    return "\n".join(lines)
