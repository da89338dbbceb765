"""The network search on a real Dask cluster: a ``dask scheduler`` and ``dask worker``
commands started as separate processes on 127.0.0.1 (tests/dask_processes.py), the search
run as ``python -m isd.search --scheduler tcp://…``, and the faults a cluster has.

- its rows equal those of the same search run in one process (``--workers 0``);
- a worker killed (SIGKILL) while it holds tasks loses none of them, and none is stored
  twice: every task is recorded once and the rows still equal the one-process run's;
- a driver killed (SIGKILL) mid-run, on the cluster and on a local cluster, resumes to the
  same database: the rows stored before the kill are kept as they were, the rest computed;
- an unreachable or malformed ``--scheduler`` is exit 2, with nothing written.

Every process a test starts is killed by a finalizer, whether the test passes or not.
"""
from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest
import search_rows as sr
from dask_processes import ProcessCluster

from isd.search.run import run_search
from isd.search.scenarios import Scenario

SCENARIO = Scenario("C36", "C", 36.0)
#: 2 elements (9 networks); a swarm long enough (≈ 0.5 s a task) that a run can be
#: interrupted between its first and its last result.
SETTINGS = {"particles": 8, "iterations": 60, "polish": True}
SEED = 7
TASKS = 9
def _command(out, tmp_path, *where: str) -> list[str]:
    scenarios = tmp_path / "scenarios.json"
    scenarios.write_text(json.dumps([SCENARIO.to_dict()]), encoding="utf-8")
    return [sys.executable, "-m", "isd.search", "--max-elements", "2", "-o", str(out), *where,
            "--scenarios", str(scenarios), "--seed", str(SEED),
            "--particles", str(SETTINGS["particles"]),
            "--iterations", str(SETTINGS["iterations"])]


@pytest.fixture
def spawn(request):
    """Start a command in a process group of its own; the group is killed at teardown."""
    started = []

    def start(args, **kwargs) -> subprocess.Popen:
        proc = subprocess.Popen(args, start_new_session=True, **kwargs)
        started.append(proc)
        return proc

    def kill_all():
        for proc in started:
            try:  # the whole group: a local cluster's workers outlive a killed driver
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait()

    request.addfinalizer(kill_all)
    return start


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The same search in this process, no Dask: the rows every cluster run must give."""
    out = tmp_path_factory.mktemp("one_process")
    summary = run_search(2, out, [SCENARIO], workers=0, seed=SEED, progress=False, **SETTINGS)
    assert (summary.total, summary.computed, len(summary.failures)) == (TASKS, TASKS, 0)
    return sr.rows(out)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory, request):
    """A scheduler and two workers, separate processes, shared by the tests that kill
    no worker."""
    c = ProcessCluster(tmp_path_factory.mktemp("cluster"), workers=2)
    request.addfinalizer(c.close)
    return c


@pytest.fixture
def own_cluster(tmp_path, request):
    """A cluster of its own, for a test that kills one of its workers."""
    c = ProcessCluster(tmp_path / "cluster", workers=2)
    request.addfinalizer(c.close)
    return c


def _until(condition, proc, what: str) -> None:
    """Poll ``condition`` while ``proc`` runs (pytest-timeout bounds a hang: a deadline
    here fails on a loaded machine)."""
    while not condition():
        assert proc.poll() is None, f"the search ended before {what}"
        time.sleep(0.02)


@pytest.mark.slow
def test_scheduler_results_equal_the_one_process_run(reference, cluster, tmp_path):
    out = tmp_path / "run"
    done = subprocess.run(_command(out, tmp_path, "--scheduler", cluster.address),
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert sr.counts(done.stdout) == (TASKS, 0, 0)
    rows = sr.rows(out)
    assert set(rows) == set(reference)
    for key, want in reference.items():
        assert sr.same(rows[key], want), key
    assert set(cluster.workers()) == {"w0", "w1"}  # both still there: nothing was lost


@pytest.mark.slow
def test_a_killed_worker_loses_no_task_and_stores_none_twice(reference, own_cluster, tmp_path,
                                                            spawn):
    out = tmp_path / "run"
    proc = spawn(_command(out, tmp_path, "--scheduler", own_cluster.address),
                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # mid-run: results are arriving and w0 holds tasks (running or queued on it)
    _until(lambda: sr.stored(out) >= 1 and own_cluster.processing("w0"), proc,
           "worker w0 held a task")
    held = own_cluster.processing("w0")
    own_cluster.kill("w0")
    stored_at_kill = sr.stored(out)
    stdout, stderr = proc.communicate()
    assert proc.returncode == 0, stderr
    assert stored_at_kill < TASKS, "the search ended before the worker was killed"
    assert held
    # every task recorded exactly once (a task recorded twice would count twice here)
    assert sr.counts(stdout) == (TASKS, 0, 0)
    assert sr.failures(out) == []
    rows = sr.rows(out)
    assert set(rows) == set(reference)
    for key, want in reference.items():
        assert sr.same(rows[key], want), key
    assert set(own_cluster.workers()) == {"w1"}  # the rest ran on the surviving worker


@pytest.mark.slow
@pytest.mark.parametrize("where", ["one process", "local cluster", "scheduler"])
def test_a_killed_driver_resumes_to_the_same_database(reference, where, tmp_path, spawn,
                                                     request):
    if where == "scheduler":
        flags = ["--scheduler", request.getfixturevalue("cluster").address]
    else:
        flags = ["--workers", "0" if where == "one process" else "2"]
    out = tmp_path / "run"
    args = _command(out, tmp_path, *flags)
    proc = spawn(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _until(lambda: sr.stored(out) >= 2, proc, "two results were stored")
    proc.send_signal(signal.SIGKILL)   # the driver only: a local cluster's workers are orphaned
    proc.wait()
    before = sr.rows(out)
    assert 2 <= len(before) < TASKS, "the search ended before it could be killed"
    done = subprocess.run(args, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert sr.counts(done.stdout) == (TASKS - len(before), len(before), 0)
    after = sr.rows(out)
    assert set(after) == set(reference)
    for key, row in before.items():
        assert after[key] == row, key                  # kept as stored, not recomputed
    for key, want in reference.items():
        assert sr.same(after[key], want), key


def _free_port() -> int:
    """A port of 127.0.0.1 nothing listens on (bound, then released)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_an_unreachable_scheduler_is_exit_2_with_nothing_written(tmp_path):
    """Nothing answers at the address: after the connection timeout
    (isd.defaults.SCHEDULER_TIMEOUT; pytest-timeout bounds a hang), exit 2 with one error
    line, no traceback (not even from a half-made client at exit), no directory."""
    out = tmp_path / "run"
    done = subprocess.run(_command(out, tmp_path, "--scheduler",
                                   f"tcp://127.0.0.1:{_free_port()}"),
                          capture_output=True, text=True)
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith("error: cannot connect to the Dask scheduler at --scheduler "
                                  "tcp://127.0.0.1:")
    assert len(done.stderr.splitlines()) == 1 and "Traceback" not in done.stderr
    assert not done.stdout and not out.exists()


@pytest.mark.parametrize("address", ["nonsense", "foo://127.0.0.1:1", "tcp://127.0.0.1:port"])
def test_a_malformed_scheduler_address_is_exit_2_and_leaves_a_search_as_it_was(
        address, tmp_path):
    """Refused before the search directory is opened: a stored search is untouched."""
    import io

    from isd.search.cli import main

    out = tmp_path / "run"
    run_search(2, out, [SCENARIO], workers=0, seed=SEED, progress=False, limit=1, **SETTINGS)
    before = (out / "results.sqlite").read_bytes(), sorted(p.name for p in out.iterdir())
    err = io.StringIO()
    rc = main(["--max-elements", "2", "-o", str(out), "--scheduler", address],
              io.StringIO(), err)
    assert rc == 2 and err.getvalue().startswith(
        f"error: cannot connect to the Dask scheduler at --scheduler {address}: ")
    assert ((out / "results.sqlite").read_bytes(), sorted(p.name for p in out.iterdir())) \
        == before
    fresh = tmp_path / "fresh"
    assert main(["--max-elements", "2", "-o", str(fresh), "--scheduler", address],
                io.StringIO(), io.StringIO()) == 2
    assert not fresh.exists()
