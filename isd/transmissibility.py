"""``python -m isd.transmissibility``: the seat transmissibility plots (a thin shell over
:func:`isd.seat.transmissibility.curves` and :func:`isd.seat.transmissibility.plot`)."""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Sequence

import numpy as np

from analog.errors import SingularCircuitError
from circuits import NetlistError
from circuits.cliutil import add_out, add_version
from circuits.fileio import write_set
from isd.errors import RoleError
from isd.seat.transmissibility import PARTS, curves, plot

__all__ = ["main"]

EXIT_OK, EXIT_BAD_INPUT, EXIT_NUMERICAL, EXIT_CANNOT_WRITE = 0, 2, 3, 4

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
    if not (math.isfinite(args.fmin) and math.isfinite(args.fmax)
            and 0 < args.fmin < args.fmax <= MAX_FREQUENCY):
        print(f"error: need 0 < --fmin < --fmax <= {MAX_FREQUENCY:g} Hz (finite), got "
              f"--fmin {args.fmin:g} --fmax {args.fmax:g}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not 2 <= args.points <= MAX_POINTS:
        print(f"error: need 2 <= --points <= {MAX_POINTS}, got {args.points}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = Path(args.output)
    names = ["transmissibility.png"] + [f"transmissibility_{b}.png" for b in PARTS]
    existing = [n for n in names if (out / n).exists()]
    if existing and not args.force:
        print(f"error: {out / existing[0]} already exists (use --force to replace)",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    freqs = np.geomspace(args.fmin, args.fmax, args.points)
    try:
        data = curves(freqs)
    except (NetlistError, RoleError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SingularCircuitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_NUMERICAL
    problem = write_set(out, plot(data, freqs), force=True)  # all or nothing, atomically
    if problem:
        print(f"error: {problem}", file=sys.stderr)
        return EXIT_CANNOT_WRITE
    paths = [out / n for n in names]
    for label, per_body in data.items():
        peaks = ", ".join(f"{b} {v.max():.3f} at {freqs[v.argmax()]:.2f} Hz"
                          for b, v in per_body.items())
        print(f"{label}: peak {peaks}")
    for path in paths:
        print(f"wrote {path}", file=sys.stderr)
    return EXIT_OK



if __name__ == "__main__":
    raise SystemExit(main())
