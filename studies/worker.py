"""A pool worker's side of a run: the parent it outlives, the queue it reports to, no run of its own.

A worker process ends itself when its parent is gone (:class:`_WorkerState`), sends
its events and, without a store, its cases to the parent (:class:`_EventSink`), and
refuses to start a study while it starts (:func:`_refuse_in_a_starting_worker`).
"""

from __future__ import annotations

import os
import sys
import threading
import time

__all__ = ["UNGUARDED_EXIT", "UNGUARDED_MESSAGE"]


class _WorkerState:
    """What a pool worker process knows of its run: the parent to outlive and the
    progress queue.

    A watchdog thread ends the process (``os._exit``) when its parent is gone, so a
    killed CLI leaves no worker computing and writing; and a worker looks again before
    it starts or writes a case (:meth:`exit_if_orphaned`), since the watchdog waits up
    to 0.2 s and cannot run while a solver holds the interpreter (measured: a worker
    wrote 3 more cases of a small sweep after its CLI was killed). (The hard time limit
    is the parent's: see :func:`studies.pool._run_pool`.)
    """

    def __init__(self):
        self.events = None
        self.parent_pid: int | None = None

    def start(self, parent_pid: int, events) -> None:
        self.events, self.parent_pid = events, parent_pid
        threading.Thread(target=self._watch_parent, args=(parent_pid,), daemon=True).start()

    def exit_if_orphaned(self) -> None:
        """End this worker at once when its parent is gone (nothing in a plain process)."""
        if self.parent_pid is not None and os.getppid() != self.parent_pid:
            os._exit(3)

    @staticmethod
    def _watch_parent(parent_pid: int) -> None:
        while os.getppid() == parent_pid:
            time.sleep(0.2)
        os._exit(3)


#: This process's worker state (inactive outside pool workers: no watchdog runs).
_WORKER = _WorkerState()


def _worker_init(parent_pid: int, events) -> None:
    _WORKER.start(parent_pid, events)


#: Exit status of a worker process that found itself asked to run a study while it
#: started (:func:`_refuse_in_a_starting_worker`); its parent then stops with
#: :data:`UNGUARDED_MESSAGE` instead of starting more workers.
UNGUARDED_EXIT = 86
UNGUARDED_MESSAGE = (
    "studies.run was called again in a worker process as it started: the script {main} calls it "
    "at its top level, and every worker process imports that script. Put the call under "
    '`if __name__ == "__main__":` (as examples/sweep_study.py does)'
)


def _main_file() -> str:
    main = sys.modules.get("__mp_main__") or sys.modules.get("__main__")  # a starting worker's, or ours
    return repr(getattr(main, "__file__", None) or "(the main script)")


def _refuse_in_a_starting_worker() -> None:
    """End a worker process whose start (spawn re-imports the main script) calls
    :func:`studies.run`: without the script's ``__main__`` guard every worker would start a
    pool of its own. One line, and :data:`UNGUARDED_EXIT`."""
    import multiprocessing as mp

    if getattr(mp.current_process(), "_inheriting", False):
        print(f"hopstudy: {UNGUARDED_MESSAGE.format(main=_main_file())}", file=sys.stderr, flush=True)
        os._exit(UNGUARDED_EXIT)


class _EventSink:
    """Sends each finished case from a pool worker to its parent (the events queue)."""

    def __call__(self, key, row, traj):
        _WORKER.events.put(("case", key, row, traj))
