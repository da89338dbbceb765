"""Benchmark of the network search on a real Dask cluster and under its faults.

Run:  python bench/bench_cluster.py [--max-elements 3] [--particles 16] [--iterations 40]

A ``dask scheduler`` and two ``dask worker tcp://127.0.0.1:PORT --nworkers 1 --nthreads 1``
are started as separate processes (tests/dask_processes.py; 127.0.0.1 only, every process
killed at the end), and ``python -m isd.search`` runs the same search (networks of 1 … N
elements × class C at 36 km/h, one seed) six ways, each from scratch, whole command timed:

1. in one process (``--workers 0``): the reference rows;
2. on a local cluster of two workers (``--workers 2``, a ``LocalCluster``);
3. on the cluster (``--scheduler tcp://…``);
4. on the cluster, one worker SIGKILLed (nanny and worker) once a third of the rows are
   stored and it holds tasks; the run ends on the other;
5. the driver SIGKILLed once a third of the rows are stored, then the same command again
   (the resumed run's time);
6. ``--scheduler`` at a port nothing listens on: its exit code, time, and what it wrote.

Each line says whether the rows equal the reference (every column but the wall time), how
many tasks the run computed and found stored (a task stored twice would count twice), and
the sum of the tasks' own wall times (column ``seconds``): on a machine shared with other
work the command's wall time also counts their turns.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import search_rows as sr  # noqa: E402
from _common import ROOT, USER_ENV, environment  # noqa: E402
from dask_processes import ProcessCluster  # noqa: E402


def _search(directory: Path, args: argparse.Namespace, *where: str) -> list[str]:
    scenarios = directory / "scenarios.json"
    scenarios.write_text(json.dumps([{"name": "C36", "road_class": "C", "speed_kmh": 36}]))
    return [sys.executable, "-m", "isd.search", "--max-elements", str(args.max_elements),
            "-o", str(directory / "run"), *where, "--scenarios", str(scenarios), "--seed", "1",
            "--particles", str(args.particles), "--iterations", str(args.iterations)]


def _run(cmd: list[str]) -> tuple[float, subprocess.CompletedProcess]:
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=USER_ENV)
    return time.perf_counter() - t0, done


def _start(cmd: list[str]) -> subprocess.Popen:
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=ROOT, env=USER_ENV, start_new_session=True)


def _kill_group(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait()


def _verdict(directory: Path, reference: dict) -> str:
    got = sr.rows(directory / "run")
    equal = set(got) == set(reference) and all(sr.same(got[k], reference[k]) for k in reference)
    return (f"tasks' own wall time {sum(r['seconds'] for r in got.values()):.1f} s; rows "
            f"{'equal' if equal else 'DIFFER from'} the one-process run's ({len(got)} rows)")


def _line(label: str, seconds: float, done: subprocess.CompletedProcess, verdict: str) -> None:
    if done.returncode != 0:
        print(f"  {label:<34} exit {done.returncode}: {done.stderr.strip()[-300:]}")
        return
    computed, before, failed = sr.counts(done.stdout)
    print(f"  {label:<34} {seconds:7.1f} s  computed {computed:3d}, stored before {before:3d}, "
          f"failed {failed}; {verdict}")


def _wait_for(condition, proc: subprocess.Popen) -> bool:
    while not condition():
        if proc.poll() is not None:
            return False
        time.sleep(0.02)
    return True


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--max-elements", type=int, default=3)
    ap.add_argument("--particles", type=int, default=16)
    ap.add_argument("--iterations", type=int, default=40)
    args = ap.parse_args()

    from isd.search.enumerate import count

    tasks = sum(count(n) for n in range(1, args.max_elements + 1))
    print(environment())
    print(f"{tasks} networks of 1..{args.max_elements} elements x 1 scenario (C, 36 km/h); PSO "
          f"{args.particles} x {args.iterations} + SLSQP polish per task; 2 workers of 1 thread")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        one = tmp / "one"
        one.mkdir()
        seconds, done = _run(_search(one, args, "--workers", "0"))
        if done.returncode != 0:
            raise SystemExit(f"the one-process run failed: {done.stderr}")
        reference = sr.rows(one / "run")
        _line("1. one process (--workers 0)", seconds, done,
              f"tasks' own wall time {sum(r['seconds'] for r in reference.values()):.1f} s; "
              "the reference")

        local = tmp / "local"
        local.mkdir()
        seconds, done = _run(_search(local, args, "--workers", "2"))
        _line("2. local cluster (--workers 2)", seconds, done, _verdict(local, reference))

        t0 = time.perf_counter()
        with ProcessCluster(tmp / "cluster", workers=2) as cluster:
            print(f"  (scheduler and 2 workers up in {time.perf_counter() - t0:.1f} s at "
                  f"{cluster.address})")
            where = ("--scheduler", cluster.address)
            plain = tmp / "plain"
            plain.mkdir()
            seconds, done = _run(_search(plain, args, *where))
            _line("3. cluster (--scheduler)", seconds, done, _verdict(plain, reference))

            fault = tmp / "fault"
            fault.mkdir()
            t0 = time.perf_counter()
            proc = _start(_search(fault, args, *where))
            try:
                held = _wait_for(lambda: sr.stored(fault / "run") >= tasks // 3
                                 and cluster.processing("w0"), proc)
                tasks_held = len(cluster.processing("w0"))
                cluster.kill("w0")
                at_kill = sr.stored(fault / "run")
                stdout, stderr = proc.communicate()
            finally:
                _kill_group(proc)
            done = subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)
            note = (f"; w0 killed holding {tasks_held} task(s) at {at_kill}/{tasks} rows"
                    if held else "; the run ended before w0 could be killed")
            _line("4. cluster, worker w0 SIGKILLed", time.perf_counter() - t0, done,
                  _verdict(fault, reference) + note)

            driver = tmp / "driver"
            driver.mkdir()
            cmd = _search(driver, args, *where)
            proc = _start(cmd)
            try:
                _wait_for(lambda: sr.stored(driver / "run") >= tasks // 3, proc)
                proc.send_signal(signal.SIGKILL)
                proc.wait()
            finally:
                _kill_group(proc)
            kept = sr.stored(driver / "run")
            seconds, done = _run(cmd)
            _line("5. driver SIGKILLed, rerun", seconds, done,
                  _verdict(driver, reference) + f"; {kept} rows kept from the killed run")

        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        gone = tmp / "gone"
        gone.mkdir()
        seconds, done = _run(_search(gone, args, "--scheduler", f"tcp://127.0.0.1:{port}"))
        wrote = sorted(p.name for p in (gone / "run").iterdir()) if (gone / "run").exists() \
            else "nothing"
        print(f"  {'6. --scheduler unreachable':<34} {seconds:7.1f} s  exit {done.returncode}, "
              f"wrote {wrote}: {done.stderr.strip()}")


if __name__ == "__main__":
    main()
