"""The 1 000-diode ladder's ``.dc`` sweep (Newton at every point) against ngspice 39.

Deck: ``V1`` drives a ladder of 1 000 series resistors (10 Ω) with a diode (``.model dmod
D is=1e-14``) from every rung to ground: 1 000 node voltages, one branch current, 1 000
junctions; ``.dc V1 0 5 0.05`` (101 points) at ``reltol=1e-6 abstol=1e-15 vntol=1e-9``,
``.print dc`` of three nodes (ngspice's table, our summary).

Timed, medians of ``REPEAT`` (after a warm-up): ``ngspice -b deck`` and ``python -m
analog deck`` as fresh processes, and in this process the sweep alone
(:func:`analog.dc.dc` on the parsed netlist).  Prints the ratios ours / ngspice (target
≤ 1) and the largest difference from ngspice's rawfile.  Run: ``python
bench/bench_nonlinear.py [points]`` (default 101 points; more amortise the start-up of
both programs).
"""
from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import USER_ENV, environment, median_time, ngspice_or_say

REPEAT = 5
DIODES = 1000


def deck(points: int) -> str:
    lines = ["diode ladder", "V1 n0 0 5"]
    lines += [f"R{k} n{k} n{k + 1} 10" for k in range(DIODES)]
    lines += [f"D{k} n{k + 1} 0 dmod" for k in range(DIODES)]
    step = 5.0 / (points - 1)
    return "\n".join(lines + [".model dmod d is=1e-14",
                              ".options reltol=1e-6 abstol=1e-15 vntol=1e-9",
                              f".dc V1 0 5 {step!r}", ".print dc v(n1) v(n500) v(n1000)",
                              ".end", ""])


def wall(cmd: list[str], cwd: str) -> float:
    def once() -> float:
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                       check=True, env=USER_ENV)
        return time.perf_counter() - t0
    once()
    return statistics.median(once() for _ in range(REPEAT))


def main() -> int:
    ng = ngspice_or_say()
    if ng is None:
        return 1
    import numpy as np

    from analog.dc import dc
    from analog.ngspice import run
    from circuits import parse_file

    points = int(sys.argv[1]) if len(sys.argv) > 1 else 101
    print(environment())
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp, "ladder.cir")
        path.write_text(deck(points))
        net = parse_file(path)
        res = dc(net)
        ref = run(path).plot("dc")
        worst = max(float(np.max(np.abs(res[f"v({n})"] - np.real(ref[f"v({n})"]))
                                 / np.maximum(np.abs(np.real(ref[f"v({n})"])), 1e-9)))
                    for n in ("n1", "n10", "n500", "n1000"))
        t_ng = wall([ng, "-b", str(path)], tmp)
        t_proc = wall([sys.executable, "-m", "analog", str(path)], tmp)
        t_in = median_time(lambda: dc(net), REPEAT)
    print(f"1 000-diode ladder, .dc {points} points: largest relative difference from "
          f"ngspice {worst:.2e}")
    print(f"  ngspice -b (whole run)       {t_ng:8.3f} s")
    print(f"  python -m analog (process)   {t_proc:8.3f} s   ratio {t_proc / t_ng:6.2f}")
    print(f"  analog.dc.dc (in-process)    {t_in:8.3f} s   ratio {t_in / t_ng:6.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
