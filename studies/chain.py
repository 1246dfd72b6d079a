"""Running one chain: a sweep's cases by continuation from both ends, each stored once final.

A chain is the cases of one solve group and method along the first sweep key (an
analysis case is a chain of one). Its cases run in one process by continuation from
both ends: a forward pass, each case warm-started from the last verified one before
it, then a backward pass, each case re-solved from its right neighbour's kept
solution when that one verified; per case the best verified of these starts and of
its seeded perturbed starts (``multistart``) is kept (:func:`run_chain`). The cases
of a chain share one built NLP per problem structure (the methods' build cache),
since a sweep changes only numbers; a process frees its built NLPs when it moves on
to another group or method.
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Callable

from . import record_fields, records
from .arrays import StoredStart
from .case import run_case
from .store import Store
from .study import Case
from .worker import _WORKER

if TYPE_CHECKING:
    from multiprocessing.queues import Queue

__all__ = ["run_chain", "Reuse", "STORED"]

#: Flag of a progress event for a case another run finished meanwhile (found stored).
STORED = "stored"


@dataclasses.dataclass(frozen=True)
class Reuse:
    """Which stored records a run keeps (the others are computed again).

    A verified record is kept; an unverified one (failed, infeasible, timed out,
    an error) is kept unless ``retry_failed``, or unless this run's
    ``case_timeout_s`` is larger than the one it ran under (a limit it may have
    died of). ``force`` keeps nothing. Every other limit (``max_iter``, ``tol``,
    ...) is a method option, so part of the store key already.
    """

    timeout_s: float
    force: bool = False
    retry_failed: bool = False

    def keeps(self, row: dict | None) -> bool:
        if row is None or self.force:
            return False
        if row["verified"]:
            return True
        if self.retry_failed:
            return False
        return not self.timeout_s > float(row.get("case_timeout_s", math.inf))


def run_chain(
    cases: list[Case],
    store_root: str | Path | None,
    study_name: str,
    version: str,
    timeout_s: float,
    start_guess: StoredStart | None = None,
    events: Queue | None = None,
    reuse: Reuse | None = None,
    sink: Callable[[str, dict, dict | None], None] | None = None,
) -> list[tuple[str, dict, dict | None]]:
    """Run one chain: continuation from both ends, each case written once final.

    A forward pass solves the cases in order, each from the last verified solution
    before it (``start_guess`` for the first: a stored neighbour, or None). For a
    chain of ``solve`` cases a backward pass then re-solves each case, right to left,
    from its right neighbour's kept solution when that one verified (an infeasible
    stretch costs no second verdict), and keeps per case the best verified of its
    starts (:func:`studies.case._kept`). A case is written when it is final: at once for the
    analyses, in the backward pass for a sweep.

    With a store, each case is computed under its lock: a case another run is
    computing is waited for, then taken from the store if ``reuse`` keeps it
    (two runs on one store share the work, and neither loses or doubles a record).
    ``store_root=None`` hands each case to ``sink(key, row, traj)`` instead (a Dask
    worker may not see the client's disk), or returns them all when there is no
    sink. ``events`` (a queue) receives one message a case, for the progress bar.
    """
    store = Store(store_root, study_name) if store_root is not None else None
    events = events if events is not None else _WORKER.events
    reuse = reuse or Reuse(timeout_s)
    _hold_nlps_of(cases)
    out = []
    backward = len(cases) > 1 and cases[0].kind == "solve"
    if cases[0].kind_args.get("screen"):
        from .screen import BoundScreen

        screen = BoundScreen(cases[0].method)  # one a chain: it continues its own start
    else:
        screen = None

    def stored_result(case):
        """A case a concurrent run finished meanwhile, as (row, traj, warm start); else
        None, and this process holds the case's lock until it has written it."""
        if store is None:
            return None
        key = case.key(version)
        store.claim(key)  # waits while another run computes the case
        stored = store.load(key, record_fields.identity(case))
        if not reuse.keeps(stored):
            return None
        store.release(key)
        traj = store.trajectory(key) if stored["verified"] else None
        return stored, traj, StoredStart.of(traj)

    def solve(case, prev, **kw):
        _WORKER.exit_if_orphaned()
        if events is not None:
            events.put(("start", case.case_id, case.chain, os.getpid()))
        return run_case(case, prev, timeout_s, **kw)

    def finish(case, row, traj):
        key = case.key(version)
        row["key"] = key
        _WORKER.exit_if_orphaned()  # a killed run's worker writes nothing more
        if store is not None:
            store.claim(key)  # held since the case started, unless it was a stored one
            # (else a run that ignored the lock wrote it)
            if not reuse.keeps(store.load(key, record_fields.identity(case))):
                store.write_case(key, row, traj)
            store.release(key)  # the record is final: its lock file goes
        elif sink is not None:
            sink(key, row, traj)
        else:
            out.append((key, row, traj))
        if events is not None:
            events.put(("done", case.case_id, records.outcome(row)))

    try:
        prev, results = start_guess, []
        for case in cases:
            found = stored_result(case)
            if found is not None:
                row, traj, warm = found
                prev = warm or prev
                if screen is not None:
                    screen.record(bool(row.get("verified")))
                result = (row, traj, None, [])  # final: no backward re-solve
                if not backward:
                    if events is not None:  # another run's case: not solved by this one
                        events.put(("done", case.case_id, records.outcome(row), STORED))
                    continue
            else:
                result = solve(case, prev, screen=screen)
                sol = result[2]
                if screen is not None:
                    screen.record(bool(result[0].get("verified")))
                if sol is not None and sol.verified:
                    prev = sol  # a failed case is no warm start for its neighbour
                if not backward:
                    finish(case, result[0], result[1])
                    continue
            results.append((result, found is not None))
        for i in reversed(range(len(results))):
            (row, traj, sol, starts), was_stored = results[i]
            if was_stored:
                if events is not None:
                    events.put(("done", cases[i].case_id, records.outcome(row), STORED))
                continue
            right = results[i + 1][0][2] if i + 1 < len(results) else None
            if starts and right is not None and right.verified:
                row, traj, sol, starts = solve(cases[i], right, earlier=(row, starts))
                results[i] = ((row, traj, sol, starts), False)
            elif (
                screen is not None
                and right is not None
                and right.verified
                and row.get("screen_verdict") == "infeasible"
            ):
                # The screen's s* is a local optimum: next to a feasible case the energy solve decides.
                bound = {k: v for k, v in row.items() if k.startswith("screen_")}
                row, traj, sol, starts = solve(cases[i], right, screen=False)
                row.update(
                    bound,
                    screen_verdict="solve",
                    screen_message=bound["screen_message"]
                    + "; next to a verified case, so solved from it (neighbour rule)",
                )
                results[i] = ((row, traj, sol, starts), False)
            finish(cases[i], row, traj)
    finally:  # an error or an interrupt: the cases not written are free for another run
        if store is not None:
            for case in cases:
                store.release(case.key(version))
    return out


#: The group and method entry (``"gid/mi"``) whose built NLPs this process holds.
_HELD: str | None = None


def _hold_nlps_of(cases) -> None:
    """Free the built NLPs when this process moves on to another group or method.

    The chains of one sweep share their NLP structures, so a worker keeps them while
    it runs that sweep's chains (each built once) and holds one sweep's graphs at a
    time: the paper study's peak memory falls by a third.
    """
    global _HELD
    from methods import clear_build_cache

    owner = "/".join(cases[0].chain.split("/", 2)[:2])
    if _HELD is not None and owner != _HELD:
        clear_build_cache()
    _HELD = owner
