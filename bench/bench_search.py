"""Benchmark of the network search (`python -m isd.search`): per-task cost, 1 vs 2 Dask
workers, and the projected time of the full search on a cluster.

Run:  python bench/bench_search.py [--max-elements 3] [--particles 40] [--iterations 100]

Each configuration runs the same tasks from scratch into a temporary directory (whole
`run_search` call: cluster start-up included), so the ratio 1 worker / 2 workers is the
speed-up a user sees.  Per-task seconds come from the stored rows (`seconds` column).
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import environment  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--max-elements", type=int, default=3)
    ap.add_argument("--particles", type=int, default=40)
    ap.add_argument("--iterations", type=int, default=100)
    args = ap.parse_args()

    from isd.search.enumerate import count
    from isd.search.run import run_search
    from isd.search.scenarios import Scenario
    from isd.search.store import Store

    scenario = [Scenario("C36", "C", 36.0)]
    networks = sum(count(n) for n in range(1, args.max_elements + 1))
    print(environment())
    print(f"{networks} networks of 1..{args.max_elements} elements x 1 scenario (C, 36 km/h); "
          f"PSO {args.particles} x {args.iterations} + SLSQP polish per task")
    walls, per_task = {}, {}
    for workers in (0, 1, 2):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            run_search(args.max_elements, d, scenario, particles=args.particles,
                       iterations=args.iterations, workers=workers, progress=False)
            walls[workers] = time.perf_counter() - t0
            with Store(d) as store:
                per_task[workers] = [r["seconds"] for r in store.rows()]
        label = {0: "serial (no Dask)", 1: "Dask, 1 worker", 2: "Dask, 2 workers"}[workers]
        print(f"  {label:<18} wall {walls[workers]:7.1f} s; per task median "
              f"{statistics.median(per_task[workers]):.3f} s, mean {statistics.mean(per_task[workers]):.3f} s")
    print(f"speed-up 1 -> 2 workers: {walls[1] / walls[2]:.2f}x "
          f"(Dask overhead vs serial: {walls[1] / walls[0]:.2f}x)")
    mean = statistics.mean(per_task[0])
    tasks = sum(count(n) for n in range(1, 7)) * 9
    print(f"projection, 6 elements x 9 scenarios = {tasks} tasks at {mean:.2f} s/task on one core: "
          f"{tasks * mean / 64 / 60:.1f} min on 64 dedicated workers, {tasks * mean / 3600:.1f} h on one")


if __name__ == "__main__":
    main()
