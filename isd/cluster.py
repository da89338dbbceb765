"""A local Dask cluster started the project's way (the network search, the study's runs).

``distributed`` is an optional dependency (the ``search`` extra); :func:`local_client`
says which extra to install when it is missing.  The cluster's worker processes are
single-threaded (each task is one NumPy-bound job) and inherit an ignored SIGINT, so
Ctrl-C stops the calling process only (which then closes the cluster); the dashboard gets
a free port (``None`` does not disable it: dask/distributed issue 8136, and a fixed port
collides with any other running cluster); the cluster's own logging is silenced below
CRITICAL: a task that raises reaches the caller as its exception (the command's one
``error:`` line, or the search's failed row), and a worker's "Compute Failed" log with the
task's traceback would print a traceback besides it.
"""
from __future__ import annotations

import logging
import signal
from contextlib import contextmanager
from typing import Iterator

__all__ = ["local_client", "have_distributed"]


def have_distributed() -> bool:
    """Whether Dask's ``distributed`` can be imported (without importing it)."""
    from importlib.util import find_spec

    return find_spec("distributed") is not None


@contextmanager
def local_client(workers: int, purpose: str) -> Iterator["object"]:
    """A ``distributed.Client`` on a new local cluster of ``workers`` processes, closed
    (client, then cluster) on leaving.

    Parameters
    ----------
    workers : int
        Worker processes (at least 1), one thread each.
    purpose : str
        What needs Dask, for the message when it is not installed.

    Raises
    ------
    circuits.errors.MissingExtra
        ``distributed`` is not installed (the message names the ``search`` extra).
    """
    from circuits.lazy import require

    require("distributed", "search", purpose)
    from distributed import Client, LocalCluster

    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        cluster = LocalCluster(n_workers=max(1, int(workers)), threads_per_worker=1,
                               processes=True, dashboard_address=":0",
                               silence_logs=logging.CRITICAL)
    finally:
        signal.signal(signal.SIGINT, previous)
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()
