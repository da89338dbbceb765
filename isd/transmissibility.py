"""``python -m isd.transmissibility``: the seat transmissibility plots (a thin shell over
:func:`isd.seat.transmissibility.curves` and :func:`isd.seat.transmissibility.plot`)."""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Sequence

from circuits.cliutil import (
    OK,
    BadInput,
    CannotWrite,
    add_out,
    add_version,
    check_out_dir,
    run_command,
)

__all__ = ["main"]

#: Bounds of the sweep: a seat's transmissibility is a 0.1–100 Hz matter; a plot needs no
#: more than this many points (10 million took 491 s and 7.6 GB).
MAX_FREQUENCY = 1e6
MAX_POINTS = 100_000


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m isd.transmissibility``; returns the exit code (0 ok, 2 bad input, 3 a
    singular circuit, 4 cannot write)."""
    p = argparse.ArgumentParser(
        prog="python -m isd.transmissibility",
        description="Plot the seat, head and viscera acceleration transmissibility "
        "|a/a_base| = |v/v_base| (unit base velocity) of the passive, ISD-network and "
        "mechatronic seats (netlists/seat_*.net), AC analysis by this project's solver.",
        epilog="exit codes: 0 ok; 2 bad input, or PNGs that exist without --force; 3 a "
               "singular circuit; 4 the PNGs cannot be written")
    add_out(p, "--output", dest="output", metavar="DIR", default="out",
                   help="directory for the PNGs (created if missing; default: out)")
    p.add_argument("--fmin", type=float, default=0.5, help="lowest frequency [Hz] (0.5)")
    p.add_argument("--fmax", type=float, default=20.0, help="highest frequency [Hz] (20)")
    p.add_argument("--points", type=int, default=400, help="log-spaced points (400)")
    p.add_argument("--force", action="store_true", help="replace existing PNGs")
    add_version(p)
    try:
        args = p.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    from isd.errors import EXIT_CODES
    return run_command(lambda: _main(args), EXIT_CODES)


def _main(args) -> int:
    if not (math.isfinite(args.fmin) and math.isfinite(args.fmax)
            and 0 < args.fmin < args.fmax <= MAX_FREQUENCY):
        raise BadInput(f"need 0 < --fmin < --fmax <= {MAX_FREQUENCY:g} Hz (finite), got "
                       f"--fmin {args.fmin:g} --fmax {args.fmax:g}")
    if not 2 <= args.points <= MAX_POINTS:
        raise BadInput(f"need 2 <= --points <= {MAX_POINTS}, got {args.points}")
    out = Path(args.output)
    check_out_dir(out)  # before the sweep, not after it
    # here, not at the top: a Ctrl-C while numpy and the models load is a clean exit 130
    import numpy as np

    from circuits.fileio import write_set
    from isd.seat.transmissibility import PARTS, curves, plot
    names = ["transmissibility.png"] + [f"transmissibility_{b}.png" for b in PARTS]
    existing = [n for n in names if (out / n).exists()]
    if existing and not args.force:
        raise BadInput(f"{out / existing[0]} already exists (use --force to replace)")
    freqs = np.geomspace(args.fmin, args.fmax, args.points)
    data = curves(freqs)  # a netlist or role error is exit 2, a singular circuit 3
    problem = write_set(out, plot(data, freqs), force=True)  # all or nothing, atomically
    if problem:
        raise CannotWrite(problem)
    paths = [out / n for n in names]
    for label, per_body in data.items():
        peaks = ", ".join(f"{b} {v.max():.3f} at {freqs[v.argmax()]:.2f} Hz"
                          for b, v in per_body.items())
        print(f"{label}: peak {peaks}")
    for path in paths:
        print(f"wrote {path}", file=sys.stderr)
    return OK


if __name__ == "__main__":
    raise SystemExit(main())
