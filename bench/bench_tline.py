"""T lines in transient against ngspice 39, whole process as a user runs it.

Decks (written to a temporary directory):

* ``ladder``: a PULSE behind 50 Ω into a 50 Ω line (TD 2 ns) loaded by a 60-section RC
  ladder (10 Ω, 0.1 pF per section) ending in 50 Ω; ``.tran 0.05n 100n``;
* ``cascade``: ten lines in cascade (Z0 alternately 50 and 75 Ω, TD 0.5 ns each), a
  0.5 pF capacitor to ground at each of the nine junctions, 25 Ω source, 100 Ω load;
  ``.tran 0.05n 100n``.

Each runs as ``ngspice -b deck`` and ``python -m analog deck`` (the summary to stdout,
discarded), each a fresh process, medians of ``REPEAT`` of wall and of CPU time; then
``python -m analog`` on ``netlists/rc_lowpass.net`` (the process floor: interpreter,
numpy and scipy imports, parsing) and the transient itself in this process
(``analog.transient.tran`` after parsing, median of ``REPEAT``).  Prints each and the
ratios ours / ngspice.
Run:  ``python bench/bench_tline.py``
"""
from __future__ import annotations

import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import NETLISTS, environment, median_time, ngspice_or_say

REPEAT = 5


def ladder() -> str:
    cards = ["RC ladder behind a T line", "V1 in 0 DC 0 PULSE(0 1 1n 0.5n 0.5n 3n 40n)",
             "Rs in a 50", "T1 a 0 b 0 Z0=50 TD=2n"]
    prev = "b"
    for i in range(60):
        cards += [f"R{i} {prev} n{i} 10", f"C{i} n{i} 0 0.1p"]
        prev = f"n{i}"
    return "\n".join(cards + [f"RL {prev} 0 50", ".tran 0.05n 100n",
                              f".print tran v(b) v({prev})", ".end"]) + "\n"


def cascade() -> str:
    cards = ["ten T lines in cascade", "V1 in 0 DC 0 PULSE(0 1 1n 0.5n 0.5n 3n 40n)",
             "Rs in j0 25"]
    for i in range(10):
        cards.append(f"T{i} j{i} 0 j{i + 1} 0 Z0={50 if i % 2 == 0 else 75} TD=0.5n")
        if 0 < i:
            cards.append(f"C{i} j{i} 0 0.5p")
    return "\n".join(cards + ["RL j10 0 100", ".tran 0.05n 100n", ".print tran v(j5) v(j10)",
                              ".end"]) + "\n"


def wall(cmd: list[str], cwd: str) -> tuple[float, float]:
    """Median wall and CPU (user + system) times [s] of ``cmd`` as a fresh process (one
    warm-up run first); the CPU time is the steadier one on a shared machine."""
    def once() -> tuple[float, float]:
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                       check=True)
        t = time.perf_counter() - t0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        return t, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    once()
    runs = [once() for _ in range(REPEAT)]
    return statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)


def main() -> int:
    ng = ngspice_or_say()
    if ng is None:
        return 1
    from analog.transient import tran
    from circuits import parse_string

    print(environment())
    py = sys.executable
    with tempfile.TemporaryDirectory() as tmp:
        floor, floor_cpu = wall([py, "-m", "analog", str(NETLISTS / "rc_lowpass.net")], tmp)
        print(f"process floor (python -m analog rc_lowpass.net): {floor:.3f} s wall, "
              f"{floor_cpu:.3f} s CPU")
        print(f"{'deck':<9s} {'ngspice':>8s} {'analog':>8s} {'ratio':>6s} {'CPU ratio':>9s} "
              f"{'tran() after parsing':>21s} {'ratio':>6s}")
        for name, text in (("ladder", ladder()), ("cascade", cascade())):
            path = Path(tmp) / f"{name}.cir"
            path.write_text(text)
            t_ng, c_ng = wall([ng, "-b", str(path)], tmp)
            t_us, c_us = wall([py, "-m", "analog", str(path)], tmp)
            net = parse_string(text)
            t_in = median_time(lambda: tran(net), REPEAT)
            print(f"{name:<9s} {t_ng:7.3f}s {t_us:7.3f}s {t_us / t_ng:6.1f} {c_us / c_ng:9.1f} "
                  f"{t_in:20.3f}s {t_in / t_ng:6.2f}")
    print("target: whole process <= 3 x ngspice")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
