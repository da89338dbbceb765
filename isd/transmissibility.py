"""Seat-acceleration transmissibility of the study's seats: passive, ISD network, mechatronic.

With a unit base velocity the AC node voltage of a body is its velocity
transmissibility, and because a(jω) = jω·v(jω) for base and body alike it is
also the acceleration transmissibility |a_body/a_base| = |v_body/v_base|.

Command line::

    python -m isd.transmissibility [-o DIR] [--fmin 0.5] [--fmax 20] [--force]

writes ``transmissibility.png`` (seat, head and viscera side by side) and one
``transmissibility_<body>.png`` per body into DIR (default ``out``), and prints
each curve's peak.  matplotlib is imported only to plot.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from analog.ac import ac
from analog.errors import SingularCircuitError
from circuits import NetlistError, Netlist, parse_file
from circuits.cliutil import add_out, add_version

NETLISTS = Path(__file__).resolve().parent.parent / "netlists"
#: Design label → netlist file (in ``netlists/``).
DESIGNS: dict[str, str] = {
    "passive (k1 ∥ c1)": "seat_passive.net",
    "ISD network (k1 ∥ b0 ∥ T(s), Table 3)": "seat_isd_network.net",
    "mechatronic (k1 ∥ b0 ∥ motor + Table 4)": "seat_mechatronic.net",
}
#: Body → node of the seat netlists.
BODIES: dict[str, str] = {"seat": "seat", "head": "xh.head", "viscera": "xh.viscera"}
EXIT_OK, EXIT_BAD_INPUT, EXIT_NUMERICAL, EXIT_CANNOT_WRITE = 0, 2, 3, 4


def transmissibility(netlist: Netlist, nodes: Sequence[str], freqs: np.ndarray,
                     base: str = "base") -> dict[str, np.ndarray]:
    """|v(node)/v(base)| for each node over ``freqs``.

    Parameters
    ----------
    netlist : Netlist
        A mobility netlist whose base moves with a velocity source.
    nodes : sequence of str
        Nodes (bodies) to report.
    freqs : ndarray
        Frequencies [Hz].
    base : str
        The base node.

    Returns
    -------
    dict of str to ndarray
        Acceleration (= velocity) transmissibility of each node, dimensionless.
    """
    res = ac(netlist, np.asarray(freqs, dtype=float),
             probes=[f"v({n})" for n in (base, *nodes)])
    vb = res[f"v({base})"]
    return {n: np.abs(res[f"v({n})"] / vb) for n in nodes}


def curves(freqs: np.ndarray, netlists: Path = NETLISTS,
           designs: Mapping[str, str] = DESIGNS,
           bodies: Mapping[str, str] = BODIES) -> dict[str, dict[str, np.ndarray]]:
    """Transmissibility of every body for every design: ``curves[design][body]``."""
    out = {}
    for label, name in designs.items():
        t = transmissibility(parse_file(netlists / name), list(bodies.values()), freqs)
        out[label] = {body: t[node] for body, node in bodies.items()}
    return out


def plot(data: Mapping[str, Mapping[str, np.ndarray]], freqs: np.ndarray,
         out_dir: Path) -> list[Path]:
    """Write the combined and the per-body PNGs; returns their paths."""
    from matplotlib.figure import Figure  # lazily: only plotting needs matplotlib

    bodies = list(next(iter(data.values())))
    paths = []

    def draw(ax, body: str) -> None:
        styles = ("-", "-", "--", ":", "-.")  # the mechatronic curve lies on the ISD one
        for k, (label, per_body) in enumerate(data.items()):
            ax.semilogx(freqs, per_body[body], styles[k % len(styles)], label=label)
        ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"|a_{body} / a_base|")
        ax.set_title(f"{body} acceleration transmissibility")
        ax.grid(True, which="both", alpha=0.3)

    fig = Figure(figsize=(5 * len(bodies), 4), layout="constrained")
    for k, body in enumerate(bodies):
        draw(fig.add_subplot(1, len(bodies), k + 1), body)
    fig.axes[0].legend(fontsize=8)
    paths.append(out_dir / "transmissibility.png")
    fig.savefig(paths[-1], dpi=120)
    for body in bodies:
        fig = Figure(figsize=(6, 4), layout="constrained")
        ax = fig.add_subplot()
        draw(ax, body)
        ax.legend(fontsize=8)
        paths.append(out_dir / f"transmissibility_{body}.png")
        fig.savefig(paths[-1], dpi=120)
    return paths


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
    names = ["transmissibility.png"] + [f"transmissibility_{b}.png" for b in BODIES]
    existing = [n for n in names if (out / n).exists()]
    if existing and not args.force:
        print(f"error: {out / existing[0]} already exists (use --force to replace)",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    freqs = np.geomspace(args.fmin, args.fmax, args.points)
    try:
        data = curves(freqs)
    except NetlistError as exc:
        print(exc, file=sys.stderr)
        return EXIT_BAD_INPUT
    except SingularCircuitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_NUMERICAL
    try:
        os.makedirs(out, exist_ok=True)
        paths = plot(data, freqs, out)
    except OSError as exc:
        print(f"error: cannot write to '{out}': {exc.strerror or exc}", file=sys.stderr)
        return EXIT_CANNOT_WRITE
    for label, per_body in data.items():
        peaks = ", ".join(f"{b} {v.max():.3f} at {freqs[v.argmax()]:.2f} Hz"
                          for b, v in per_body.items())
        print(f"{label}: peak {peaks}")
    for path in paths:
        print(f"wrote {path}", file=sys.stderr)
    return EXIT_OK


if __name__ == "__main__":
    raise SystemExit(main())
