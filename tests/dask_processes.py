"""A Dask cluster of separate processes on 127.0.0.1 (not a ``LocalCluster``): one
``dask scheduler`` and ``dask worker … --nworkers 1 --nthreads 1`` commands, as a user
starts them, for the search's cluster and fault tests and ``bench/bench_cluster.py``.

Every command runs in a process group of its own, so that killing a worker kills its
nanny and its worker process together, and :meth:`ProcessCluster.close` (called on
exit from the ``with`` block, and by the tests' finalizers) kills every group that is
left, whatever happened before.  Each process's output goes to a log file in the
cluster's directory (named in the errors).
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HOST = "127.0.0.1"


class ProcessCluster:
    """A scheduler and ``workers`` single-threaded workers, each its own process group.

    Parameters
    ----------
    directory : path
        Scheduler file, workers' local directories, logs.
    workers : int
        ``dask worker`` commands started (each ``--nworkers 1 --nthreads 1``).
    timeout : float
        Seconds allowed for the scheduler and each worker to come up [s].
    """

    def __init__(self, directory, workers: int = 2, timeout: float = 120.0):
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.timeout = timeout
        self.procs: dict[str, subprocess.Popen] = {}
        self.address = ""
        self.client = None
        try:
            self._start_scheduler()
            for i in range(workers):
                self.add_worker(f"w{i}")
            self._wait_for_workers(workers)
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ processes
    def _env(self) -> dict[str, str]:
        """This interpreter's environment, with the repository importable."""
        path = os.environ.get("PYTHONPATH", "")
        return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (str(ROOT), path) if p)}

    def _spawn(self, name: str, args: list[str]) -> subprocess.Popen:
        log = open(self.directory / f"{name}.log", "wb")
        try:
            proc = subprocess.Popen([sys.executable, "-m", "dask", *args], stdout=log,
                                    stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                    cwd=self.directory, env=self._env(),
                                    start_new_session=True)
        finally:
            log.close()
        self.procs[name] = proc
        return proc

    def _start_scheduler(self) -> None:
        info = self.directory / "scheduler.json"
        proc = self._spawn("scheduler", ["scheduler", "--host", HOST, "--port", "0",
                                         "--no-dashboard", "--scheduler-file", str(info)])
        # the per-test timeout (pytest-timeout) bounds this wait, not a wall clock here
        while not self.address:
            if proc.poll() is not None:
                raise RuntimeError(f"dask scheduler exited ({proc.returncode}): "
                                   f"{self.log('scheduler')}")
            try:
                self.address = json.loads(info.read_text())["address"]
            except (OSError, ValueError, KeyError):
                time.sleep(0.05)
        if not self.address.startswith(f"tcp://{HOST}:"):
            raise RuntimeError(f"the scheduler listens on {self.address}, not on {HOST}")
        from distributed import Client
        self.client = Client(self.address, timeout=f"{self.timeout}s", set_as_default=False)

    def add_worker(self, name: str) -> None:
        """Start ``dask worker ADDRESS --nworkers 1 --nthreads 1`` named ``name``."""
        self._spawn(name, ["worker", self.address, "--nworkers", "1", "--nthreads", "1",
                           "--host", HOST, "--no-dashboard", "--name", name,
                           "--memory-limit", "0", "--death-timeout", "60",
                           "--local-directory", str(self.directory / name)])

    def _wait_for_workers(self, n: int) -> None:
        try:
            self.client.wait_for_workers(n, timeout=self.timeout)
        except TimeoutError:
            logs = "; ".join(f"{k}: {self.log(k)}" for k in self.procs if k != "scheduler")
            raise TimeoutError(f"{n} dask workers did not join in {self.timeout:g} s: {logs}") \
                from None

    def log(self, name: str, tail: int = 2000) -> str:
        """The end of a process's output."""
        try:
            return (self.directory / f"{name}.log").read_text(errors="replace")[-tail:]
        except OSError:
            return "(no log)"

    # ------------------------------------------------------------------ state
    def workers(self) -> dict[str, str]:
        """Worker name → address, of the workers the scheduler knows now."""
        info = self.client.scheduler_info(n_workers=-1)["workers"]
        return {w["name"]: addr for addr, w in info.items()}

    def processing(self, name: str) -> list:
        """Keys of the tasks the scheduler has assigned to worker ``name`` now."""
        address = self.workers().get(name)
        return list(self.client.processing().get(address, ())) if address else []

    # ------------------------------------------------------------------ faults
    def kill(self, name: str) -> None:
        """SIGKILL process group ``name`` (a worker: its nanny and worker process)."""
        proc = self.procs[name]
        try:  # the group, even when its leader has exited: a child may outlive it
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()

    def close(self) -> None:
        """Kill every process group left (workers first), and wait for each."""
        if self.client is not None:
            try:
                self.client.close(timeout=10)
            except Exception:  # the scheduler may be gone already: the kill below is the point
                pass
            self.client = None
        for name in sorted(self.procs, key=lambda k: k == "scheduler"):
            self.kill(name)

    def __enter__(self) -> "ProcessCluster":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
