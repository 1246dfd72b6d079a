"""Running chains on a pool of child processes, each case under a hard time limit.

Every chain runs in a child process (a pool of one with ``workers=1``; on Dask, a
child of the Dask worker), so that its parent can kill a case that runs past its
hard time limit, whatever the case is doing, and a worker that dies breaks only the
pool, which is started again for the chains not finished (:func:`_run_pool`).
"""

from __future__ import annotations

import contextlib
import os
import signal
import time

from . import record_fields
from .arrays import StoredStart
from .chain import STORED, run_chain
from .store import Store
from .worker import UNGUARDED_EXIT, UNGUARDED_MESSAGE, _EventSink, _main_file, _worker_init

__all__ = ["MAX_WORKER_DEATHS", "HARD_LIMIT_GRACE_S"]

#: Pool breaks a case may be in progress during before it is recorded as failed
#: (a case that kills its worker, by memory say, must not stop the study).
MAX_WORKER_DEATHS = 2

#: Seconds past ``case_timeout_s`` (plus a tenth of it) before the worker computing
#: a case is killed: IPOPT's own ``max_wall_time`` and the alarm get this long to
#: stop it cleanly first.
HARD_LIMIT_GRACE_S = 2.0


def _stored_start(st: Store, chain: list, version: str):
    """A warm start from the last verified stored case of ``chain`` (or None)."""
    for c in reversed(chain):
        row = st.load(c.key(version), record_fields.identity(c))
        if row is not None and row["verified"]:
            found = StoredStart.of(st.trajectory(c.key(version)))
            if found is not None:
                return found
    return None


def _run_pool(jobs, workers, name, version, timeout_s, progress, reuse, st=None, sink=None):
    """Run the chains on child processes, starting a new pool when a worker dies.

    Every chain runs in a worker process, even with one worker, so that the hard
    time limit holds whatever a case is made of: a case still running
    :data:`HARD_LIMIT_GRACE_S` (plus a tenth of the limit) past ``timeout_s``
    (``case_timeout_s``) has its worker killed (SIGKILL, so compiled code that never
    returns to Python is stopped too) and is recorded as timed out; the rest of its
    chain goes on in a new pool.

    A dead worker breaks the whole pool (``BrokenProcessPool``): the chains that did
    not finish are submitted again, from their first case without a record of this
    run, warm-started from the stored neighbour; a case in progress during
    :data:`MAX_WORKER_DEATHS` breaks is recorded as failed instead.

    With a store ``st`` the workers write their cases; without one (on a Dask worker,
    which may not see the client's disk) they send them here, to ``sink(key, row, traj)``,
    as do the rows of timed-out and failed cases.
    """
    import multiprocessing as mp
    import queue as queue_mod
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    # spawn, not fork: a parent that has solved anything holds OpenMP threads (MUMPS).
    ctx = mp.get_context("spawn")
    record = st.write_case if st is not None else sink
    by_id = {c.case_id: c for todo, _ in jobs for c in todo}
    hard_limit = timeout_s * 1.1 + HARD_LIMIT_GRACE_S
    deaths: dict[str, int] = {}
    done: set[str] = set()  # case ids finished in this run
    stored: set[str] = set()  # of these, those another run finished meanwhile
    pending, fruitless = list(jobs), 0
    while pending:
        events = ctx.Queue()  # a fresh queue: a worker killed mid-put may leave the old one locked
        running: dict[str, tuple] = {}  # chain -> (case id in progress, worker pid, start time)

        def drain():
            while True:
                try:
                    ev = events.get_nowait()
                except (queue_mod.Empty, OSError, EOFError, ValueError):
                    return
                if ev[0] == "start":
                    running[ev[2]] = (ev[1], ev[3], time.monotonic())
                elif ev[0] == "case":  # a case sent back (no store): before its "done"
                    if ev[2]["case"] not in done:
                        sink(*ev[1:])
                elif ev[1] not in done:
                    done.add(ev[1])
                    if ev[3:] == (STORED,):
                        stored.add(ev[1])
                    progress.update(ev[1], ev[2])

        n_done_before = len(done)
        broken = []
        with ProcessPoolExecutor(
            max_workers=min(workers, len(pending)),
            mp_context=ctx,
            initializer=_worker_init,
            initargs=(os.getpid(), events),
        ) as ex:
            futures = {
                ex.submit(
                    run_chain,
                    todo,
                    st.root if st is not None else None,
                    name,
                    version,
                    timeout_s,
                    start,
                    None,
                    reuse,
                    None if st is not None else _EventSink(),
                ): (todo, start)
                for todo, start in pending
            }
            live = set(futures)
            procs = {}  # pid -> worker Process, kept past a break (the pool forgets its workers)
            try:
                while live:
                    procs.update(getattr(ex, "_processes", None) or {})
                    drain()
                    _stop_overdue(running, done, by_id, hard_limit, record, timeout_s, version, progress)
                    for f in [f for f in live if f.done()]:
                        live.discard(f)
                        exc = f.exception()
                        if isinstance(exc, BrokenProcessPool):
                            broken.append(futures[f])
                        elif exc is not None:
                            raise exc
                    if live:
                        time.sleep(0.05)
                # A worker exits only once its queue's feeder thread has written what it
                # holds (a Dask chain's last case, trajectories and all, can exceed a
                # pipe's buffer): read on until the workers are gone, or the pool's exit
                # would wait for them forever.
                procs.update(getattr(ex, "_processes", None) or {})
                ex.shutdown(wait=False)
                while any(p.is_alive() for p in procs.values()):
                    drain()
                    time.sleep(0.05)
            except BaseException:
                # Ctrl-C, SIGTERM or an error: stop the workers now rather than wait
                # (the pool's exit would let every running chain finish first).
                for proc in list(getattr(ex, "_processes", {}).values()):
                    with contextlib.suppress(Exception):
                        proc.kill()
                ex.shutdown(wait=False, cancel_futures=True)
                raise
        time.sleep(0.1)
        drain()
        events.close()
        fruitless = 0 if len(done) > n_done_before else fruitless + 1
        if broken and any(p.exitcode == UNGUARDED_EXIT for p in procs.values()):
            raise RuntimeError(UNGUARDED_MESSAGE.format(main=_main_file()))
        if broken and fruitless >= 3:
            raise RuntimeError("the process pool lost its workers 3 times in a row without finishing a case")
        pending = []
        for todo, start in broken:
            left = [c for c in todo if c.case_id not in done]
            if not left:
                continue
            chain = left[0].chain
            if running.get(chain, ("",))[0] == left[0].case_id:
                deaths[left[0].case_id] = deaths.get(left[0].case_id, 0) + 1
                if deaths[left[0].case_id] >= MAX_WORKER_DEATHS:
                    c = left.pop(0)
                    record(
                        c.key(version),
                        record_fields.failed(
                            c,
                            c.key(version),
                            timeout_s,
                            "error",
                            f"the worker process died while computing this case ({MAX_WORKER_DEATHS} times)",
                        ),
                        None,
                    )
                    done.add(c.case_id)
                    progress.update(c.case_id, "error")
            if left:
                # The chain's own order (not position): a chain may run a sweep from either end.
                before = todo[: todo.index(left[0])]
                pending.append((left, (_stored_start(st, before, version) if st is not None else None) or start))
    return len(stored)


def _stop_overdue(running, done, by_id, hard_limit, record, timeout_s, version, progress) -> None:
    """Kill the workers of cases past the hard limit, and record those cases as timed
    out (``record(key, row, traj)``)."""
    now = time.monotonic()
    for case_id, pid, t0 in list(running.values()):
        if case_id in done or now - t0 < hard_limit:
            continue
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
        c = by_id[case_id]
        key = c.key(version)
        row = record_fields.failed(
            c,
            key,
            timeout_s,
            "timeout",
            f"timed out after {timeout_s:g} s (case_timeout_s): its worker was killed after {now - t0:.3g} s",
            wall_time_s=now - t0,
        )
        record(key, row, None)  # a store's lock is released as the worker dies
        done.add(case_id)
        progress.update(case_id, "timeout")
