"""The study's passive seat with end-stops and friction, 100 s of road, against ngspice 39.

Deck: :func:`isd.study.nonlinear.deck` (the study's own builder) — the bundled passive
seat with its occupant on the quarter car, an ``endstop`` (±50 mm, 200 kN/m, 1 kN·s/m)
and a ``coulomb`` friction (50 N, 10 mm/s) of ``netlists/lib/nonlinear.lib`` between
seat and base (:class:`isd.study.nonlinear.Stops`' defaults), driven by a seeded ISO 8608
class D road at 108 km/h as an inline PWL of 20 001 points (every 5 ms), ``.tran 5m
100``, three outputs.

Timed, medians of ``--repeat`` (default 5, after a warm-up): ``ngspice -b deck`` (the
whole run), ``python -m analog deck`` (the whole process: start-up, parse, transient,
printing) and, in this process, :func:`analog.nonlinear.tran.tran` on the parsed netlist.
Prints the ratios ours / ngspice (issue 19's targets: in-process ≤ 0.5, process ≤ 1), the
steps both took, and the agreement of the study's metrics (seat RMS, VDV, impacts) on the
deck's output grid.  Run: ``python bench/bench_nonlinear_seat.py [--seconds S] [--repeat
N]``.

Measured on the quiet 2-core machine, python 3.11, numpy 2.4, ngspice 39, medians of 3,
with the study's deck tolerances (``.options reltol=1e-4 abstol=1e-6``,
:data:`isd.study.nonlinear.RELTOL`): 126 280 accepted steps here (15 676 rejected); seat
RMS 4.83102 against ngspice's 4.83103 m/s², VDV 13.8031 against 13.8032, peak 43.679
against 43.681 m/s², 16 impacts both::

    run                           wall       cpu     ratio wall
    ngspice -b (whole run)       11.87 s   11.87 s    1
    python -m analog (process)   23.20 s   23.50 s    1.95   target <= 1
    analog tran (in-process)     21.11 s   21.18 s    1.78   target <= 0.5

At ngspice's default reltol (1e-3) the same deck took 93 002 steps (2 294 rejected) and
ran at 1.62 (in-process) and 1.60 (process) × ngspice's 7.2 s, but the two agreed only to
6e-4 in seat RMS and 3.6e-3 in VDV.  ngspice's time per step grows with the road's PWL
(a linear search per evaluation: 24 µs a step on 20 s of road, 78 µs on 100 s); ours does
not (a bisection), and is about 150 µs a point.  Before the B sources were compiled
(``circuits.expr_compile``) and Newton's dense path cut, the same deck needed about
2.5 ms a point.  What is left is Python's floor, measured on the 10 s deck: about 50 µs a
Newton iteration (device loads 12, residual and Jacobian 9, LAPACK 9, the rest of the
iteration 21) and 70 µs a point outside Newton (truncation error, prediction, history,
sources).
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from _common import environment, ngspice_or_say, timed


def seat_deck(seconds: float, seed: int = 1) -> str:
    """The passive seat deck with the study's stops on ``seconds`` of class D road at
    108 km/h (seeded)."""
    import numpy as np

    from isd.ride.road import Road
    from isd.seat.models import NETLISTS, load
    from isd.study import nonlinear as nl

    road = Road.iso("D", 108.0)
    t, v = road.velocity_realisation(seconds, 5e-3, np.random.default_rng(seed))
    lib = (NETLISTS / "lib" / "nonlinear.lib").read_text(encoding="utf-8")
    return nl.deck(load("seat_passive"), load("quarter_car"), lib, t, v, nl.Stops(),
                   f"passive seat with end-stops and friction, class D at 108 km/h, "
                   f"{seconds:g} s, seed {seed}")


def median_wall(cmd: list[str], cwd: str, repeat: int) -> tuple[float, float]:
    """Median wall and CPU time [s] of ``repeat`` fresh processes (after a warm-up)."""
    timed(cmd, cwd)
    runs = [timed(cmd, cwd) for _ in range(repeat)]
    return statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)


def ngspice_run(path: Path):
    """ngspice's run on the deck's output grid (every grid time is a PWL point)."""
    import numpy as np

    from analog.ngspice import run
    from isd.study import nonlinear as nl

    p = run(path).tran
    t = np.real(p.vectors["time"])
    dt, stop = (float(x) for x in next(ln for ln in path.read_text().splitlines()
                                       if ln.startswith(".tran")).split()[1:3])
    grid = dt * np.arange(int(round(stop / dt)) + 1)
    return nl.Run(grid, *(np.interp(grid, t, np.real(p.vectors[k]))
                          for k in ("i(vam)", "v(xstop.x)", "i(vstop)")))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=100.0)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    ng = ngspice_or_say()
    if ng is None:
        return 1
    from analog.nonlinear.tran import tran
    from circuits import parse_file
    from isd.study import nonlinear as nl

    print(environment())
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp, "seat_stops.net")
        path.write_text(seat_deck(args.seconds))
        net = parse_file(path)
        ours = tran(net)
        stops = nl.Stops()
        mine = nl.metrics(nl.Run(ours.time, ours["i(vam)"], ours["v(xstop.x)"],
                                 ours["i(vstop)"]), stops.gap, settle=min(5.0, args.seconds / 4))
        theirs = nl.metrics(ngspice_run(path), stops.gap, settle=min(5.0, args.seconds / 4))
        t_ng, c_ng = median_wall([ng, "-b", str(path)], tmp, args.repeat)
        t_proc, c_proc = median_wall([sys.executable, "-m", "analog", str(path)], tmp,
                                     args.repeat)
        tran(net)
        walls, cpus = [], []
        for _ in range(args.repeat):
            w0, c0 = time.perf_counter(), time.process_time()
            tran(net)
            walls.append(time.perf_counter() - w0)
            cpus.append(time.process_time() - c0)
        t_in, c_in = statistics.median(walls), statistics.median(cpus)
    print(f"passive seat, end-stops and friction, class D 108 km/h, {args.seconds:g} s: "
          f"{ours.stats['steps']} steps ({ours.stats['rejected']} rejected)")
    for key in ("seat_rms", "seat_vdv", "impacts", "peak_seat"):
        print(f"  {key:10s} ours {mine[key]:.6g}  ngspice {theirs[key]:.6g}")
    print(f"  {'':28s} {'wall':>8s}   {'cpu':>8s}   ratio (wall)")
    print(f"  ngspice -b (whole run)       {t_ng:8.3f} s {c_ng:8.3f} s")
    print(f"  python -m analog (process)   {t_proc:8.3f} s {c_proc:8.3f} s   "
          f"{t_proc / t_ng:6.2f}  (target <= 1)")
    print(f"  analog tran (in-process)     {t_in:8.3f} s {c_in:8.3f} s   "
          f"{t_in / t_ng:6.2f}  (target <= 0.5)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
