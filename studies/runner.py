"""Running a study: its cases grouped in chains, scheduled on a process pool or a Dask cluster.

:func:`run` loads the study, finds the cases the store lacks, groups them in chains
(:mod:`studies.chain`), each warm-started from its stored neighbour, and runs the
chains, longest first, on a process pool (:mod:`studies.pool`) or on a Dask cluster
(:mod:`studies.dask_backend`); it returns the :class:`~studies.result.StudyResult`
of the tables read back from the store.

Each case is written to the store (atomically) as soon as it is final, so a run
that is killed resumes with the missing cases; a case that fails, diverges or runs
past ``case_timeout_s`` is stored as failed with its reason and the study goes on.
"""

from __future__ import annotations

import fnmatch
import hashlib
import json
import os
from pathlib import Path
from typing import Iterable

from . import record_fields, records
from .arrays import StoredStart
from .capture import summary_lines
from .chain import Reuse
from .dask_backend import _run_dask
from .pool import _run_pool
from .progress import CASE_SECONDS, LOGGER as progress_logger, Progress
from .record_fields import versions
from .result import StudyResult
from .spec import load_study
from .store import Store
from .study import Case, Study
from .tables import Tables
from .worker import _refuse_in_a_starting_worker

__all__ = ["run", "records_digest"]


def _default_store(study: Study, given) -> Path:
    if given is not None:
        return Path(given)
    if study.path.parent == Path(__file__).parent:  # a study shipped inside the package
        return Path.cwd() / "results"
    return study.path.parent / "results"


def run(
    name_or_path: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    store: str | Path | None = None,
    force: bool = False,
    only: str | None = None,
    quiet: bool = False,
    retry_failed: bool = False,
    max_cases: int | None = None,
    max_memory_bytes: float | None = None,
    cluster_timeout_s: float = 30.0,
) -> StudyResult:
    """Run a study (a built-in name ``paper``/``methods`` or a TOML file).

    Parameters
    ----------
    name_or_path : str or Path
    workers : int, optional
        Local worker processes (default: the number of cores). Each chain runs in
        one, also with 1, so that a case past its hard time limit can be killed.
    scheduler : str, optional
        Address of a running Dask distributed scheduler (``tcp://HOST:PORT``);
        needs the ``dask`` extra. Overrides ``workers``.
    store : str or Path, optional
        Results folder (default ``results/`` beside the study file, or in the
        current folder for the built-in studies).
    force : bool
        Solve again cases that are already stored.
    retry_failed : bool
        Solve again the stored cases that did not verify (failed, infeasible,
        timed out, errors); without it they are solved again only when the
        study's ``case_timeout_s`` grew past the one they ran under.
    only : str, optional
        A glob on case ids (``"fig6/*"``); only matching cases run and are returned.
    quiet : bool
        No progress output (:mod:`studies.progress`: a bar on a terminal or in a
        notebook, log lines of the logger ``hopstudy.studies`` elsewhere).
    max_cases : int, optional
        The most cases a study may have (default :data:`studies.limits.MAX_CASES`).
    max_memory_bytes : float, optional
        The most memory one case's NLP may need (default: this machine's RAM).
    cluster_timeout_s : float
        How long (s) a Dask cluster may go without a worker before the run stops
        with :class:`ClusterError`; a scheduler that does not answer within this
        or :data:`DASK_CONNECT_TIMEOUT_S`, whichever is shorter, is one too.

    Returns
    -------
    StudyResult

    Raises
    ------
    ValueError
        A malformed study file (:class:`~studies.spec_checks.StudyFileError`), a bad
        argument, an ``only`` pattern matching no case, or a store that is a file
        or is not writable while cases are missing (:class:`~studies.store.StoreError`);
        nothing has run then.
    RuntimeError
        A Dask cluster that lost every worker, or a pool that kept losing workers.
    """
    _refuse_in_a_starting_worker()
    study = load_study(name_or_path, max_cases=max_cases, max_memory_bytes=max_memory_bytes)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"`workers` must be an integer >= 1, got {workers!r}")
    if scheduler is not None and not (isinstance(scheduler, str) and "://" in scheduler):
        raise ValueError(f"`scheduler` must be an address like tcp://HOST:PORT, got {scheduler!r}")
    if (
        isinstance(cluster_timeout_s, bool)
        or not isinstance(cluster_timeout_s, (int, float))
        or not cluster_timeout_s > 0
    ):
        raise ValueError(f"`cluster_timeout_s` must be a number of seconds > 0, got {cluster_timeout_s!r}")
    cases = study.cases
    if only:
        cases = [c for c in cases if fnmatch.fnmatchcase(c.case_id, only)]
        if not cases:
            raise ValueError(f"`only` = {only!r} matches no case of study {study.name!r}")
    version = versions()["hopstudy"]
    st = Store(_default_store(study, store), study.name)
    st.check(write=False)
    keys = {c.case_id: c.key(version) for c in cases}
    reuse = Reuse(study.case_timeout_s, force=force, retry_failed=retry_failed)
    # Each record is checked against the case it is loaded for (record_fields.identity).
    done = {keys[c.case_id] for c in cases if reuse.keeps(st.load(keys[c.case_id], record_fields.identity(c)))}
    chains: dict[str, list[Case]] = {}
    for c in cases:
        chains.setdefault(c.chain, []).append(c)
    jobs = []  # (cases to run, warm start from the stored neighbour)
    scheduled = set(done)  # cases of different groups may be the same problem: solve it once
    for chain in chains.values():
        chain.sort(key=lambda c: c.position)
        todo = []
        for c in chain:
            if keys[c.case_id] not in scheduled:
                scheduled.add(keys[c.case_id])
                todo.append(c)
        if not todo:
            continue
        before = [c for c in chain if c.position < todo[0].position and keys[c.case_id] in done]
        start = None
        for c in reversed(before):
            r = st.row(keys[c.case_id], record_fields.identity(c))
            traj = st.trajectory(keys[c.case_id])
            if r.get("verified") and StoredStart.of(traj) is not None:
                start = StoredStart.of(traj)
                break
        jobs.append((todo, start))
    # Longest first, so no long chain starts last while the other workers idle: the
    # analyses (several NLPs a case) before plain solves, then by length.
    jobs.sort(key=lambda j: (j[0][0].kind == "solve", -len(j[0])))
    n_todo = sum(len(j[0]) for j in jobs)
    n_skipped = sum(1 for c in cases if keys[c.case_id] in done)
    if n_todo:  # a complete store is only read (it may be read-only)
        st.check(write=True)
        st.clean_temporaries()
        st.clean_stale_locks()
        st.make_folder()
        st.write_study_file(study.text)
    progress = Progress(
        study.name,
        n_todo,
        {c.case_id: c.group for todo, _ in jobs for c in todo},
        quiet,
        weights={c.case_id: CASE_SECONDS.get(c.kind, CASE_SECONDS["solve"]) for todo, _ in jobs for c in todo},
    )
    taken = 0
    try:
        if n_todo:
            if scheduler is not None:
                _run_dask(jobs, scheduler, st, study, version, progress, reuse, cluster_timeout_s)
            else:
                taken = _run_pool(
                    jobs,
                    workers or os.cpu_count() or 1,
                    study.name,
                    version,
                    study.case_timeout_s,
                    progress,
                    reuse,
                    st=st,
                )
    finally:
        progress.close()
    reseeded = _best_optimum_pass(study, cases, st, version, quiet, workers or os.cpu_count() or 1)
    tables = _tables(st, cases, keys)
    # The derived tables follow the records on every run, one with nothing to compute
    # included: rewritten when their records changed or a file is missing or altered.
    whole = tables if not only else _tables(st, study.cases, {c.case_id: c.key(version) for c in study.cases})
    digest = records_digest(whole.rows)
    if not st.tables_current(digest):
        try:
            st.write_tables(
                {"table": whole.table, **{view: getattr(whole, view) for view in records.VIEWS.values()}}, digest
            )
        except OSError:
            if n_todo or reseeded:
                raise  # else a complete, read-only store: its cases are the result
    if n_todo and not quiet:
        ran_now = {c.case_id for todo, _ in jobs for c in todo}
        for line in summary_lines(r for r in tables.rows if r.get("case") in ran_now):
            progress_logger.info(f"[{study.name}] solver messages: {line} (in the cases' solver_output)")
    # A case a concurrent run finished while this one waited for its lock is "from the store".
    return StudyResult(study, tables, st, keys, ran=n_todo - taken, skipped=n_skipped + taken)


def records_digest(rows: Iterable[dict]) -> str:
    """SHA-256 of the records the derived tables are built from: each row's case id and
    content digest (``record_sha256``), in order."""
    ids = [[r["case"], r.get("record_sha256"), r.get("group")] for r in rows]
    return hashlib.sha256(json.dumps(ids).encode()).hexdigest()


def _best_optimum_pass(study: Study, cases, st: Store, version: str, quiet: bool, workers: int = 1) -> int:
    """Run :func:`studies.bestopt.improve` on every ``best_optimum`` group among ``cases``
    that has a stored case the pass has not seen, its random starts on ``workers``
    processes; returns the number of groups it ran on (so that the tables are written
    again)."""
    import logging

    from . import bestopt

    log = None if quiet else logging.getLogger("hopstudy.studies").warning
    ran = 0
    for gid in dict.fromkeys(c.group for c in cases if c.best_optimum):
        group = [c for c in study.cases if c.group == gid]
        stored = [st.load(c.key(version)) for c in group]
        starts = group[0].best_optimum_starts
        hosts = bestopt.random_hosts(group) if starts else {}
        # A host of random starts has seen the pass once it drew as many as the group asks.
        if all(
            r is None
            or r.get("seed_checked")
            and (c.case_id not in hosts or (r.get("best_optimum_starts") or 0) >= starts)
            for c, r in zip(group, stored)
        ):
            continue
        summary = bestopt.improve(
            group, st, version, study.case_timeout_s, log=log, random_starts=starts, workers=workers
        )
        if log is not None:
            log(f"{gid}: {summary}")
        ran += 1
    return ran


def _tables(st: Store, cases, keys) -> Tables:
    """The tidy tables of ``cases`` (in study order) from the store; a stored problem
    shared by several cases appears under each case's own id, group and sweep values."""
    rows = []
    for c in cases:
        row = st.load(keys[c.case_id], record_fields.identity(c))
        if row is not None:
            rows.append({**row, "case": c.case_id, "group": c.group, **{f"sweep_{k}": v for k, v in c.sweep.items()}})
    return Tables(rows)
