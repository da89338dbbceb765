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

Measured on the 2-core machine shared with other jobs (load average 4–7 during the run,
so the wall times carry the others' turns; the CPU times are this job's), python 3.11,
numpy 2.4, ngspice 39, medians of 5.  Both programs took the same path: 93 002 accepted
steps here (2 294 rejected), 92 940 in ngspice (2 266 rejected); seat RMS 4.8300 against
ngspice's 4.8271 m/s², VDV 13.82 against 13.77, 16 impacts both::

    run                           wall       cpu     ratio wall (cpu)
    ngspice -b (whole run)       19.1 s     9.95 s    1
    python -m analog (process)   41.4 s    17.9 s     2.16 (1.80)   target <= 1
    analog tran (in-process)     25.5 s    12.7 s     1.34 (1.27)   target <= 0.5

On a quiet machine ngspice's whole run is 8.0 s (``.options acct``: 7.5 s of analysis,
5.9 s of it loading the matrix, 201 757 Newton iterations at 95 206 time points).
Before the B sources were compiled (``circuits.expr_compile``) and Newton's dense path
cut, the same deck needed about 2.5 ms a point, some 240 s.  What is left is Python's
floor, measured on the 10 s deck: about 50 µs a Newton iteration (device loads 12, residual and Jacobian 9, LAPACK 9, the rest of the iteration
21) and 70 µs a point outside Newton (truncation error, prediction, history, sources).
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
