"""Shared helpers of the benchmark scripts (timing with medians, environment line)."""
from __future__ import annotations

import os
import platform
import statistics
import time
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parents[1]
NETLISTS = ROOT / "netlists"
#: The environment of the timed processes: as a user's, whose installed package has its
#: bytecode (PYTHONDONTWRITEBYTECODE would recompile every module at each start, ≈ 0.2 s).
USER_ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def timed(cmd: list[str], cwd: str) -> tuple[float, float]:
    """Wall time [s] and CPU time (user + system) [s] of one fresh process of ``cmd``.

    The CPU time is printed beside the wall time because on a shared machine the wall
    time also counts the other processes' turns; the targets are wall-time ratios.
    """
    import resource
    import subprocess

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True,
                   env=USER_ENV)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def median_time(fn: Callable[[], object], repeat: int = 7) -> float:
    """Median wall time [s] of ``repeat`` calls (after one warm-up call)."""
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def ngspice_or_say() -> str | None:
    """ngspice's path, or ``None`` after saying on stderr how to install it."""
    import sys

    from analog.ngspice import find_ngspice
    path = find_ngspice()
    if path is None:
        print("ngspice not found: install Debian's ngspice to run the comparison", file=sys.stderr)
    return path


def environment() -> str:
    threads = {k: os.environ.get(k, "unset") for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    return (f"python {platform.python_version()}, {os.cpu_count()} cores, "
            + ", ".join(f"{k}={v}" for k, v in threads.items()))


def seat_chain(n_seats: int, analysis: str) -> str:
    """Netlist text of ``n_seats`` independent passive seats with occupants."""
    lines = [f"{n_seats} independent seats", f".include {NETLISTS / 'lib' / 'paper_params.lib'}",
             f".include {NETLISTS / 'lib' / 'human.lib'}"]
    for i in range(n_seats):
        lines += [f"V{i} b{i} 0 ac 1 sin(0 0.1 2)", f"Lk1_{i} b{i} s{i} {{1/k1}}",
                  f"Rc1_{i} b{i} s{i} {{1/c1}}", f"Cb0_{i} b{i} s{i} {{b0}}", f"Xh{i} s{i} seat_human"]
    lines += [analysis, ".end"]
    return "\n".join(lines)
