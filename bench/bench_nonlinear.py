"""The 1 000-diode ladder's ``.dc`` sweep (Newton at every point) and the clamp deck's
transient against ngspice 39.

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

The transient: the clamp deck (sine through 1 kΩ into a diode with RS, CJO and TT, a
10 nF capacitor, a ``tanh`` B source and a hysteresis S switch reading the clamped
node) over 100 ms (100 periods) at ngspice's default tolerances, ``.tran 10u 100m``.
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


CLAMP = """clamp deck
V1 in 0 sin(0 5 1k)
R1 in out 1k
D1 out 0 dmod
C1 out 0 10n
B1 b 0 V={tanh(v(out))}
Rb b 0 1k
S1 s 0 out 0 smod
Rs s 0 1k
Vs s1 0 1
Rs1 s1 s 1k
.model dmod d is=1e-14 n=1.2 cjo=2p tt=1n rs=5
.model smod sw vt=0.3 vh=0.1 ron=10 roff=1meg
.tran 10u 100m
.print tran v(out) v(b) v(s)
.end
"""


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
    clamp_transient(ng)
    return 0


def clamp_transient(ng: str) -> None:
    """The clamp deck's 100 ms transient: ngspice's whole run, ours as a process and
    in-process, and the largest difference on ngspice's time points."""
    import numpy as np

    from analog.ngspice import run
    from analog.transient import tran
    from circuits import parse_file

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp, "clamp.cir")
        path.write_text(CLAMP)
        net = parse_file(path)
        ref = run(path).plot("tran")
        t = np.real(ref["time"])
        res = tran(net, times=t, probes=["v(out)"])
        worst = float(np.max(np.abs(res["v(out)"] - np.real(ref["v(out)"]))))
        t_ng = wall([ng, "-b", str(path)], tmp)
        t_proc = wall([sys.executable, "-m", "analog", str(path)], tmp)
        t_in = median_time(lambda: tran(net), REPEAT)
    print(f"clamp deck, .tran 10u 100m: largest difference of v(out) from ngspice on its "
          f"{len(t)} points {worst:.2e} V")
    print(f"  ngspice -b (whole run)       {t_ng:8.3f} s")
    print(f"  python -m analog (process)   {t_proc:8.3f} s   ratio {t_proc / t_ng:6.2f}")
    print(f"  analog.transient.tran        {t_in:8.3f} s   ratio {t_in / t_ng:6.2f}")


if __name__ == "__main__":
    sys.exit(main())
