"""Benchmark of one network-search task (`isd.search.task.evaluate`): CPU per task by the
network's element count, this tree against the path before (a git revision) in the same run,
and the full search's projected wall time.

Run:  python bench/bench_search_task.py [--networks 4] [--before f333ff5] [--seven 2]

Each path runs in a fresh process of its own (``PYTHONPATH`` = its tree): for 2, 4 and 6
elements, ``--networks`` networks spread evenly over the enumeration, each on the nine
default scenarios in the order a search runs them (network by network), PSO 40 × 100 +
SLSQP polish + every certificate of the row.  A task's time is the CPU time of its process
(``time.process_time``, one BLAS thread), so the other processes of a shared machine count
less than in wall time; the per-scenario context (road filter, passive reference) is built
before timing, once per process as a worker does, and a network's family regularity is paid
by its first task, as on a worker that sees all nine scenarios of it.

The projection: the mean task time of each element count (3 and 5 interpolated
geometrically between the measured counts, 1 as 2) times its tasks, over 2 workers, for all
2 753 networks of ≤ 6 elements × 9 scenarios; for 7 elements (11 700 networks × 9) on 64
workers, the 7-element mean measured on ``--seven`` networks (0: the 6-element mean).

Measured (python 3.11.7, 2 cores shared with other jobs, load 3-10; before = f333ff5;
``--networks 4 --seven 2``; s of CPU per task):

    n  path    median   mean    max
    2  before   0.400  0.358  0.723
    2  now      0.122  0.124  0.179   ratio median 0.30, mean 0.35
    4  before   0.325  0.393  0.798
    4  now      0.155  0.294  0.878   ratio median 0.48, mean 0.75
    6  before   0.364  0.481  1.795
    6  now      0.293  0.397  1.252   ratio median 0.80, mean 0.83
    7  now      0.395  0.406  0.701
    same status in all 108 pairs; objectives equal (0 for 6 elements, ≤ 1e-11 elsewhere:
    the networks with a loop of springs or a cutset of inerters, now on the polynomials)
    projection: ≤ 6 elements × 9 on 2 workers 97 min before, 79 min now;
                7 elements × 9 on 64 workers 13 min before, 11 min now

The full search that was then run (``docs/search-results.md``, every certificate, the exact
H2 integral where the float paths refuse or disagree): 51.8 min wall on the two workers,
0.242 s of core per row (CPU of the whole process over its 24 777 rows).

The 6-element mean misses the 0.3 s target: its tail is the SLSQP polish of networks that
stay infeasible (no damper), up to ~800 gradient evaluations in its 100 iterations.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, USER_ENV, environment  # noqa: E402

SIZES = (2, 4, 6)
#: Networks of n elements (isd.search.enumerate.count), for the projection.
COUNTS = {1: 3, 2: 6, 3: 20, 4: 90, 5: 432, 6: 2202, 7: 11700}


def worker(elements: int, networks: int) -> None:
    """Time ``networks`` networks × 9 scenarios in this process; one JSON line per row.

    A tree whose search shares one optimisation among proportional scenarios
    (``make_task(..., also=...)``) runs one task per group, as its search does, and each
    row of the group is charged an equal share of the task's CPU time."""
    import inspect
    import time

    import numpy as np

    from isd.search.enumerate import expression
    from isd.search.enumerate import networks as enumerate_networks
    from isd.search.scenarios import default_scenarios
    from isd.search.task import evaluate, inline, make_task, seat_template
    from isd.seat.models import NETLISTS

    texts = (seat_template(), inline(NETLISTS / "quarter_car.net"),
             inline(NETLISTS / "seat_passive.net"))
    scenarios = default_scenarios()
    if "also" in inspect.signature(make_task).parameters:
        from isd.search.scenarios import equivalent_groups
        groups = equivalent_groups(scenarios, texts[1], texts[2])
    else:
        groups = [[sc] for sc in scenarios]
    for sc in scenarios:  # the per-scenario context, once per process (as on a worker)
        evaluate(make_task("c", sc.to_dict(), *texts, {}, 1))
    nets = enumerate_networks(elements)
    # a seeded sample of the enumeration (its order clusters similar networks)
    pick = np.random.default_rng(elements).choice(len(nets), size=min(networks, len(nets)),
                                                  replace=False)
    for i in sorted(pick):
        net = expression(nets[int(i)])
        for g in groups:
            extra = {"also": [sc.to_dict() for sc in g[1:]]} if len(g) > 1 else {}
            task = make_task(net, g[0].to_dict(), *texts, {}, 1, **extra)
            t0 = time.process_time()
            result = evaluate(task)
            cpu = (time.process_time() - t0) / len(g)
            rows = result.get("rows") or [result.get("row", {})] * len(g)
            for sc, row in zip(g, rows):
                print(json.dumps({"network": net, "scenario": sc.name, "cpu": cpu,
                                  "ok": result["ok"], "status": row.get("status"),
                                  "objective": row.get("objective")}), flush=True)


def measure(tree: Path, elements: int, networks: int) -> list[dict]:
    """The worker's rows, run on the code of ``tree``."""
    env = {**USER_ENV, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1",
           "OMP_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, __file__, "--worker", str(elements), str(networks)],
                         cwd=tree, env=env, check=True, capture_output=True, text=True).stdout
    rows = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    return sorted(rows, key=lambda r: (r["network"], r["scenario"]))


def projection(means: dict[int, float], seven: float | None) -> tuple[float, float]:
    """(hours for ≤ 6 elements on 2 workers, hours for 7 elements on 64 workers)."""
    per = dict(means)
    per[1] = per[2]
    per[3] = math.sqrt(per[2] * per[4])
    per[5] = math.sqrt(per[4] * per[6])
    six = sum(COUNTS[n] * 9 * per[n] for n in range(1, 7)) / 2 / 3600
    seven = COUNTS[7] * 9 * (per[6] if seven is None else seven) / 64 / 3600
    return six, seven


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--networks", type=int, default=6, help="networks per element count")
    ap.add_argument("--before", default="f333ff5", help="git revision of the path before")
    ap.add_argument("--seven", type=int, default=0, help="7-element networks (this tree only)")
    ap.add_argument("--worker", nargs=2, type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        worker(*args.worker)
        return
    print(environment())
    print(f"{args.networks} networks per element count x 9 scenarios; PSO 40 x 100 + polish + "
          f"certificates; CPU per task; before = {args.before}")
    with tempfile.TemporaryDirectory() as tmp:
        before = Path(tmp) / "before"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(before),
                        args.before], check=True, capture_output=True)
        try:
            rows = {}
            for n in SIZES:  # the two paths one after the other per count: the same load
                rows[("before", n)] = measure(before, n, args.networks)
                rows[("now", n)] = measure(ROOT, n, args.networks)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(before)], check=False, capture_output=True)
    means = {"before": {}, "now": {}}
    print(f"{'n':>2} {'path':<7} {'median':>7} {'mean':>7} {'max':>7}  (s of CPU per task)")
    for n in SIZES:
        for path in ("before", "now"):
            cpu = [r["cpu"] for r in rows[(path, n)]]
            means[path][n] = statistics.mean(cpu)
            print(f"{n:>2} {path:<7} {statistics.median(cpu):7.3f} {statistics.mean(cpu):7.3f} "
                  f"{max(cpu):7.3f}")
        med = [statistics.median([r["cpu"] for r in rows[(p, n)]]) for p in ("now", "before")]
        print(f"   ratio now/before: median {med[0] / med[1]:.2f}, mean "
              f"{means['now'][n] / means['before'][n]:.2f}")
        diff = [abs(a["objective"] - b["objective"]) / abs(b["objective"])
                for a, b in zip(rows[("now", n)], rows[("before", n)])
                if a["objective"] is not None and b["objective"] is not None]
        same = sum(a["status"] == b["status"] for a, b in zip(rows[("now", n)],
                                                              rows[("before", n)]))
        print(f"   same status {same}/{len(rows[('now', n)])}, objective relative difference "
              f"max {max(diff, default=0.0):.1e}")
    seven = None
    if args.seven:
        cpu7 = [r["cpu"] for r in measure(ROOT, 7, args.seven)]
        seven = statistics.mean(cpu7)
        print(f" 7 now     {statistics.median(cpu7):7.3f} {seven:7.3f} {max(cpu7):7.3f}")
    for path in ("before", "now"):
        six, sev = projection(means[path], seven if path == "now" else None)
        print(f"projection ({path}): 2 753 networks x 9 on 2 workers {six * 60:.0f} min; "
              f"11 700 seven-element networks x 9 on 64 workers {sev * 60:.0f} min")
    print(f"(cores here: {os.cpu_count()}; a worker per core)")


if __name__ == "__main__":
    main()
