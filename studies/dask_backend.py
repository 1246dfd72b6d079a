"""Running chains on a Dask cluster, each in a pool of one on its worker, the cases streamed back.

Needs the ``dask`` extra (``pip install 'hopstudy[dask]'``); :func:`studies.run` uses
it when given a ``scheduler``.
"""

from __future__ import annotations

import time

from . import record_fields, records
from .pool import _run_pool

__all__ = ["ClusterError", "DASK_CONNECT_TIMEOUT_S"]


class _DaskSink:
    """Sends each finished case from a Dask worker to the client (a distributed Queue)."""

    def __init__(self, name):
        self.name = name

    def __call__(self, key, row, traj):
        from distributed import Queue

        Queue(self.name).put((key, row, traj))


class _NoProgress:
    def update(self, n=1, failed=0):
        pass


def _dask_chain(todo, name, version, timeout_s, start, reuse, queue_name) -> None:
    """Run a chain on a Dask worker, in a child process of it (a pool of one), so the
    hard time limit holds there too; each case goes to the client's Queue.

    A Dask worker under its nanny is a daemonic process, which multiprocessing forbids
    to start children, lest they outlive it; the chain's child watches its parent and
    exits with it (:class:`_WorkerState`), so the flag is lifted.
    """
    import multiprocessing as mp

    if mp.current_process().daemon:
        mp.current_process()._config["daemon"] = False
    _run_pool([(todo, start)], 1, name, version, timeout_s, _NoProgress(), reuse, sink=_DaskSink(queue_name))


#: Seconds a Dask scheduler may take to answer the client's first call.
DASK_CONNECT_TIMEOUT_S = 10.0


class ClusterError(RuntimeError):
    """The Dask scheduler cannot be reached, or the cluster lost every worker."""


def _run_dask(jobs, scheduler, st, study, version, progress, reuse, timeout_s=30.0):
    """Run the chains on a Dask cluster; each case is stored as it arrives.

    A chain streams its cases back through a distributed Queue, so a client that
    dies keeps every case it received. A chain whose task fails (a worker killed
    more often than the scheduler retries) has its missing cases recorded as
    failed; a cluster without workers for ``timeout_s`` is a :class:`ClusterError`.
    """
    try:
        from distributed import Client, Queue
    except ImportError:
        raise ValueError("`scheduler` needs Dask: pip install 'hopstudy[dask]'") from None
    import uuid

    connect_s = min(timeout_s, DASK_CONNECT_TIMEOUT_S)
    try:
        client = Client(scheduler, timeout=connect_s)
    except (OSError, TimeoutError) as exc:
        raise ClusterError(
            f"cannot reach the Dask scheduler at {scheduler} within {connect_s:g} s ({type(exc).__name__})"
        ) from None
    with client:
        name = f"hopstudy-{uuid.uuid4().hex}"
        q = Queue(name, client=client)
        futures = {
            client.submit(
                _dask_chain, todo, study.name, version, study.case_timeout_s, start, reuse, name, pure=False
            ): todo
            for todo, start in jobs
        }
        received: set[str] = set()
        live, alone_since = set(futures), None

        def take(items):
            for key, row, traj in items:
                st.write_case(key, row, traj)
                if row["case"] not in received:
                    received.add(row["case"])
                    progress.update(row["case"], records.outcome(row))

        while live:
            take(q.get(batch=True))
            for f in [f for f in live if f.done()]:
                live.discard(f)
                if f.status == "error":  # KilledWorker and the like: what did not arrive failed
                    take(q.get(batch=True))
                    exc = f.exception()
                    for c in futures[f]:
                        if c.case_id not in received:
                            key = c.key(version)
                            take(
                                [
                                    (
                                        key,
                                        record_fields.failed(
                                            c,
                                            key,
                                            study.case_timeout_s,
                                            "error",
                                            f"the Dask task failed: {type(exc).__name__}: {exc}",
                                        ),
                                        None,
                                    )
                                ]
                            )
            if not client.scheduler_info().get("workers"):
                alone_since = alone_since or time.monotonic()
                if time.monotonic() - alone_since > timeout_s:
                    raise ClusterError(
                        f"the Dask cluster at {scheduler} has had no worker for {timeout_s:g} s; "
                        f"{len(received)} cases were stored, rerun to resume"
                    )
            else:
                alone_since = None
            if live:
                time.sleep(0.2)
        time.sleep(0.2)
        take(q.get(batch=True))
