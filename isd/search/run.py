"""The network search: every network of 1 … N elements × every scenario, each task
optimised (:func:`isd.search.task.evaluate`) on Dask workers or in this process,
each result stored as it arrives (:class:`isd.search.store.Store`).

A search directory is resumed: tasks whose (network, scenario) is stored are not
run again, so a killed search loses only the tasks in flight.  A resumed search
must use the settings it was started with (seed, particles, iterations, polish):
they are kept in the store and compared.

Dask: ``workers=K`` starts a ``distributed.LocalCluster`` of K single-threaded
worker processes on this machine, ``scheduler=ADDRESS`` connects to a running
cluster (whose workers have this package installed; reached before anything is
written, and a worker lost mid-run has its tasks run again by the scheduler, each
result stored once), ``workers=0`` runs the
tasks here without Dask.  At most a few tasks per worker are in flight, so the
client's memory does not grow with the number of networks.
"""
from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Sequence, TextIO

from isd.errors import InputError
from isd.search.enumerate import expression, networks
from isd.search.scenarios import Scenario, default_scenarios, equivalent_groups
from isd.search.store import Store
from isd.search.task import (
    B0_RANGE,
    RANGES,
    SETTINGS,
    evaluate,
    ill_conditioned,
    inline,
    make_task,
    recheck_passed,
    seat_template,
)

#: Tasks in flight per worker.
IN_FLIGHT = 4


class SearchError(InputError):
    """The search cannot run as asked (bad settings, a settings clash with the store)."""


@dataclass
class Summary:
    """What a run did.

    Attributes
    ----------
    path : Path
        The results file.
    total : int
        Tasks of the search (networks × scenarios).
    resumed : int
        Tasks found stored and skipped.
    computed : int
        Tasks run and stored by this run.
    failures : list of dict
        Tasks that raised (network, scenario, error): not stored.
    check_failures : list of dict
        Stored rows of this search whose one-design re-check failed.
    uncertified : list of dict
        Stored rows whose T(s) :func:`isd.synthesis.positive_real.certify` does not certify.
    ill_conditioned : list of dict
        Rows whose re-check exceeds a tolerance that is itself above
        :data:`isd.search.task.ILL_CONDITIONED` (an almost undamped mode): reported, not
        counted as failed checks.
    seconds : float
        Wall time [s].
    interrupted : bool
        Stopped early (``limit`` reached or interrupted): rerun to continue.
    """

    path: Path
    total: int
    resumed: int
    computed: int = 0
    failures: list[dict] = field(default_factory=list)
    check_failures: list[dict] = field(default_factory=list)
    uncertified: list[dict] = field(default_factory=list)
    ill_conditioned: list[dict] = field(default_factory=list)
    seconds: float = 0.0
    interrupted: bool = False


def plan(max_elements: int, scenarios: Sequence[Scenario]) -> list[tuple[str, Scenario]]:
    """Every (network expression, scenario) of the search, smallest networks first."""
    return [(expression(net), sc) for n in range(1, max_elements + 1) for net in networks(n)
            for sc in scenarios]


def run_search(max_elements: int, out: str | Path, scenarios: Sequence[Scenario] | None = None,
               *, particles: int = SETTINGS["particles"], iterations: int = SETTINGS["iterations"],
               polish: bool = SETTINGS["polish"], seed: int = 1, workers: int = 2,
               scheduler: str | None = None, force: bool = False, limit: int | None = None,
               progress: bool | None = None, err: TextIO | None = None) -> Summary:
    """Run (or resume) a search into ``out/results.sqlite``.

    Parameters
    ----------
    max_elements : int
        Networks of 1 … N elements.
    out : path
        The search directory.
    scenarios : sequence of Scenario, optional
        By default ISO classes B, C, D × 36, 72, 108 km/h.
    particles, iterations : int
        PSO swarm size and iterations per task.
    polish : bool
        Refine each PSO optimum with SLSQP (exact gradients).
    seed : int
        Search seed; each task's PSO seed derives from it, the network and the
        scenario, so any schedule gives the same rows.
    workers : int
        Local Dask worker processes (0: no Dask, run here).
    scheduler : str, optional
        Address of a running Dask scheduler (instead of local workers); connected
        (:func:`connect`) before the search directory is made, so an unreachable one
        leaves nothing written.
    force : bool
        Delete the stored results and start afresh.
    limit : int, optional
        Stop after this many new results (the rest is left for a rerun).
    progress : bool, optional
        Progress bar on ``err``; by default when ``err`` is a terminal.

    Raises
    ------
    SearchError
        Bad settings, settings that differ from the stored search's, or a scheduler that
        cannot be reached.
    StoreError
        The results cannot be written.
    """
    t0 = time.perf_counter()
    err = err or sys.stderr
    scenarios = list(scenarios or default_scenarios())
    if particles < 2 or iterations < 1:
        raise SearchError(f"need --particles >= 2 and --iterations >= 1, got {particles}, "
                          f"{iterations}")
    if workers < 0:
        raise SearchError(f"--workers must be >= 0, got {workers}")
    settings = {"particles": int(particles), "iterations": int(iterations), "polish": bool(polish)}
    meta = {"seed": int(seed), **settings, "ranges": {**RANGES, "b0": list(B0_RANGE)},
            "objective": "rms.seat / passive, subject to sws <= passive sws"}
    # the scheduler first: an unreachable one is refused before anything is written
    client = connect(scheduler) if scheduler is not None else None
    try:
        store = Store(out, fresh=force)
    except BaseException:
        if client is not None:
            client.close()
        raise
    try:
        _check_resume(store, meta, scenarios)
        store.set_meta(meta)
        done, everything = store.keys(), plan(max_elements, scenarios)
        missing = sum((n, sc.name) not in done for n, sc in everything)
        summary = Summary(store.path, len(everything), len(everything) - missing)
        from isd.seat.models import NETLISTS
        texts = (seat_template(), inline(NETLISTS / "quarter_car.net"),
                 inline(NETLISTS / "seat_passive.net"))
        # one optimisation per network and group of scenarios that share their optimum
        groups = equivalent_groups(scenarios, texts[1], texts[2]) if missing else []
        todo = [(n, g) for n in dict.fromkeys(n for n, _ in everything) for g in groups
                if any((n, sc.name) not in done for sc in g)]
        if limit is not None:
            summary.interrupted = len(todo) > limit
            todo = todo[:max(0, limit)]
        if todo:
            tasks = (make_task(n, g[0].to_dict(), *texts, settings, seed,
                               also=[sc.to_dict() for sc in g[1:]]) for n, g in todo)
            bar = _Bar(len(todo), err, err.isatty() if progress is None else progress)

            def record(result: dict) -> None:
                if result["ok"]:
                    for row in result.get("rows", [result["row"]]):
                        if (row["network"], row["scenario"]) not in done:
                            store.add(row)
                            summary.computed += 1
                else:
                    summary.failures.append(result)
                    store.add_failure(result["network"], result["scenario"], result["error"],
                                      result["seconds"])
                bar.step(len(summary.failures))

            try:
                if scheduler is None and workers == 0:
                    for task in tasks:
                        record(evaluate(task))
                else:
                    _distributed(tasks, record, workers, client)
            except KeyboardInterrupt:
                summary.interrupted = True
            finally:
                bar.close()
        keys = {(n, sc.name) for n, sc in everything}
        rows = [r for r in store.rows() if (r["network"], r["scenario"]) in keys]
        failed = [r for r in rows if not recheck_passed(r)]
        summary.check_failures = [r for r in failed if not ill_conditioned(r)]
        summary.ill_conditioned = [r for r in failed if ill_conditioned(r)]
        summary.uncertified = [r for r in rows if not r["pr_certified"]]
    finally:
        store.close()
        if client is not None:
            client.close()
    summary.seconds = time.perf_counter() - t0
    return summary


def _check_resume(store: Store, meta: dict, scenarios: Sequence[Scenario]) -> None:
    """Refuse to mix results of different settings or of redefined scenarios."""
    if not store.keys():
        return
    old, meta = store.meta(), json.loads(json.dumps(meta))  # compare as stored
    flags = {"seed": "--seed", "particles": "--particles", "iterations": "--iterations",
             "polish": "--no-polish"}
    for key, value in meta.items():
        if key in old and old[key] != value:
            raise SearchError(f"{store.path} holds a search with {key} = {old[key]!r} (this run: "
                              f"{value!r}{', ' + flags[key] if key in flags else ''}); rerun "
                              "with the same settings to resume it, or use --force to start afresh")
    stored = store.scenarios()
    for sc in scenarios:
        if sc.name in stored and (stored[sc.name][0], float(stored[sc.name][1])) != \
                (sc.road_class, sc.speed_kmh):
            c, v = stored[sc.name]
            raise SearchError(f"scenario {sc.name!r} is stored as class {c} at {v:g} km/h, "
                              f"now class {sc.road_class} at {sc.speed_kmh:g} km/h: rename it, "
                              "or use --force to start afresh")


def connect(address: str, timeout: float | None = None):
    """A Dask client of the running scheduler at ``address``.

    The address is first reached by a bare Dask connection (its handshake, no client),
    so that a failure leaves no half-made client behind (whose clean-up would wait and
    print a traceback at exit).

    Parameters
    ----------
    address : str
        E.g. ``tcp://127.0.0.1:8786``.
    timeout : float, optional
        Seconds to wait for an answer (default :data:`isd.defaults.SCHEDULER_TIMEOUT`).

    Raises
    ------
    SearchError
        The address is malformed, nothing answers there in time, or what answers is not
        a Dask scheduler.
    """
    import asyncio
    import concurrent.futures

    from circuits.lazy import require
    from isd.defaults import SCHEDULER_TIMEOUT

    require("distributed", "search", "the network search (Dask)")
    from distributed import Client
    from distributed.comm import connect as open_comm

    timeout = SCHEDULER_TIMEOUT if timeout is None else timeout

    async def probe() -> None:
        comm = await open_comm(address, timeout=timeout)
        await comm.close()

    def refuse(exc: BaseException) -> SearchError:
        why = str(exc) or type(exc).__name__
        return SearchError(f"cannot connect to the Dask scheduler at --scheduler {address}: "
                           f"{why}")

    # in a thread of its own: asyncio.run refuses to start inside a running event loop
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        try:
            pool.submit(asyncio.run, probe()).result()
        except Exception as exc:  # OSError (no answer), ValueError (address), a protocol error
            raise refuse(exc) from None
    try:
        return Client(address, timeout=f"{timeout}s")
    except Exception as exc:  # the scheduler went away between the probe and the client
        raise refuse(exc) from None


def _distributed(tasks: Iterable[dict], record: Callable[[dict], None], workers: int,
                 client=None) -> None:
    """Run the tasks on Dask, ``record`` each result as it completes: on ``client``'s
    cluster (closed by the caller), or a local cluster of ``workers`` processes
    (:func:`isd.cluster.local_client`)."""
    if client is None:
        from isd.cluster import local_client

        with local_client(workers, "the network search (Dask)") as own:
            _on(own, tasks, record)
    else:
        _on(client, tasks, record)


def _on(client, tasks: Iterable[dict], record: Callable[[dict], None]) -> None:
    """The tasks on ``client``, at most :data:`IN_FLIGHT` per worker thread at a time."""
    from distributed import as_completed

    slots = IN_FLIGHT * max(1, sum(client.nthreads().values()))
    pending, inflight = iter(tasks), {}

    def submit(task: dict):
        future = client.submit(evaluate, task, key=f"isd-search-{task['seed']:016x}",
                               pure=False)
        inflight[future.key] = (task["network"], task["scenario"]["name"])
        return future

    ac = as_completed([submit(t) for _, t in zip(range(slots), pending)])
    for future in ac:
        network, scenario = inflight.pop(future.key)
        try:
            result = future.result()
        except Exception as exc:  # a worker died or the task was lost
            result = {"ok": False, "network": network, "scenario": scenario,
                      "error": f"{type(exc).__name__}: {exc}", "seconds": 0.0}
        future.release()
        record(result)
        task = next(pending, None)
        if task is not None:
            ac.add(submit(task))


class _Bar:
    """Progress over tasks: done/total, failures, elapsed and ETA (:class:`isd.progress.Bar`)."""

    def __init__(self, total: int, stream: TextIO, show: bool):
        from isd.progress import Bar
        self.bar = Bar("search", total, show, stream)
        self.total, self.done, self.t0 = total, 0, time.perf_counter()
        self._draw(0)

    def step(self, failed: int) -> None:
        self.done += 1
        self._draw(failed)

    def _draw(self, failed: int) -> None:
        elapsed = time.perf_counter() - self.t0
        eta = f"{elapsed / self.done * (self.total - self.done):.0f} s" if self.done else "?"
        fail = f", {failed} failed" if failed else ""
        self.bar.draw(self.done, f"{elapsed:.0f} s, eta {eta}{fail} ")

    def close(self) -> None:
        self.bar.close()

