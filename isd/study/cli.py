"""``python -m isd.study``: reproduce the study, optimise, synthesise, report.

Exit codes: 0 ok; 2 bad configuration (the key is named) or output directory in
use; 3 the optimum could not be realised.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

from circuits.cliutil import (
    BAD_INPUT,
    OK,
    BadInput,
    CannotWrite,
    Failed,
    add_out,
    add_version,
    at_least,
    check_out_dir,
    run_command,
)
from circuits.errors import CircuitError


def _epilog() -> str:
    from isd.study.config import config_help
    return (config_help() + "\n\nexit codes: 0 ok; 2 bad configuration (the key is named) or "
            "--out not empty without --force;\n  3 a self-check failed or the optimum could not "
            "be realised; 4 --out cannot be written")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m isd.study",
        description="Reproduce the mechatronic-inerter seat study from the bundled netlists, "
                    "optimise a realisable ISD seat and write a report.",
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=_epilog())
    add_out(parser, default="out/study", help="output directory (default: out/study)")
    add_version(parser)
    parser.add_argument("--seed", type=int, help="random seed of the optimiser and the time simulation")
    parser.add_argument("--config", help="JSON or TOML settings (the keys are listed below)")
    parser.add_argument("--force", action="store_true", help="write into an existing, non-empty --out")
    parser.add_argument("--workers", type=at_least(0), metavar="K",
                        help="run the transients with end-stops on a local Dask cluster of K "
                             "processes (default: one per core when Dask, the 'search' extra, "
                             "is installed, else 0: in this process)")
    args = parser.parse_args(argv)
    from isd.errors import EXIT_CODES
    return run_command(lambda: _main(args), {**EXIT_CODES, FileNotFoundError: BAD_INPUT})


def _main(args) -> int:
    from dataclasses import replace

    from isd.study.config import load_config
    out = Path(args.out)
    check_out_dir(out)  # found before the run, not after minutes of computing
    config = load_config(args.config)
    workers = _workers(args.workers)
    if args.seed is not None:
        config = replace(config, seed=args.seed)
    if out.exists() and any(out.iterdir()) and not args.force:
        raise BadInput(f"{out} exists and is not empty; use --force to write into it or pick "
                       "another --out")
    from isd.errors import IsdError
    from isd.study import report
    from isd.study.pipeline import run
    try:
        result = run(config, workers=workers)
    except (ValueError, ArithmeticError) as exc:
        if isinstance(exc, (IsdError, CircuitError)):
            raise
        # a numerical failure of the model itself (e.g. params that make the seat unstable)
        raise Failed(f"the study cannot be computed with this configuration: {exc}") from None
    if not result.optimized.feasible:
        raise Failed("the optimiser found no design meeting the constraints; nothing is "
                     "reported as an optimum (try more particles/iterations or a larger SWS "
                     "limit)")
    synthesised = _synthesise(result, out)
    if synthesised is None:
        raise Failed("the optimized T(s) could not be synthesised (see above)")
    described = {"optimized/": "the optimized T(s) synthesised (as python -m isd.synth "
                               "optimized/T.json would): mechanical.net, electrical.net, .cir "
                               "decks, network.lib, mechatronic.lib, synthesis.json, report.md, "
                               "schematics"}
    try:  # the report, figures and synthesised circuits: one set, all or nothing
        report.write(result, out, described, synthesised)
    except OSError as exc:
        raise CannotWrite(str(exc)) from None
    print(report.headline(result))
    print(f"\nseat RMS reduction of the optimized design: "
          f"{100 * (1 - result.optimized.metrics['rms.seat'] / result.metrics['passive']['rms']['seat']):.2f} % "
          f"(paper's design: {100 * (1 - result.metrics['paper_isd']['rms']['seat'] / result.metrics['passive']['rms']['seat']):.2f} %)")
    print(f"report: {out / 'report.md'}   ({result.timings['total']:.1f} s)")
    return OK


def _workers(asked: int | None) -> int:
    """``--workers`` as given (Dask checked for now, not after the linear study), else one
    per core with Dask installed, else 0."""
    import os

    from isd.cluster import have_distributed
    if asked is not None:
        if asked > 0 and not have_distributed():
            from circuits.lazy import require
            require("distributed", "search", "--workers (the runs with end-stops on Dask)")
        return asked
    return (os.cpu_count() or 1) if have_distributed() else 0


def _synthesise(result, out: Path) -> dict[str, str | bytes] | None:
    """The optimized T(s) synthesised with the synthesis library: ``optimized/<file>`` →
    content, the T.json that ``python -m isd.synth`` reproduces them from included (None,
    with the reason printed, when it cannot be realised)."""
    import json
    from fractions import Fraction

    from isd.synthesis import SynthesisError, synthesise
    from isd.synthesis.outputs import build_outputs
    from isd.synthesis.selfcheck import SelfCheckFailed
    from isd.synthesis.tjson import TSpec, default_km

    best = result.optimized
    target = out / "optimized"
    num, den = result.transfer["numerator"], result.transfer["denominator"]
    km = float(result.config.params.get("km", default_km()))
    t_json = {"name": "optimized", "numerator": num, "denominator": den,
              "b0": best.design["b0"], "km": km, "units": "N*s/m"}
    # the coefficients exactly as T.json holds them (its decimal text), as isd.synth reads them
    spec = TSpec("optimized", tuple(Fraction(repr(float(c))) for c in num),
                tuple(Fraction(repr(float(c))) for c in den), float(best.design["b0"]), km)
    try:
        syn = synthesise(spec.numerator, spec.denominator, "auto", None)
        files, _ = build_outputs(spec, syn, str(target))
    except (SynthesisError, SelfCheckFailed, ArithmeticError, ValueError) as exc:
        print(f"error: the optimized T(s): {exc}", file=sys.stderr)
        return None
    files = {"T.json": json.dumps(t_json, indent=2) + "\n", **files}
    return {f"optimized/{name}": data for name, data in files.items()}

