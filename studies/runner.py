"""Running a study: cases in chains, serially, on a process pool or on a Dask cluster.

A chain is the cases of one solve group and method along the first sweep key (an
analysis case is a chain of one). Its cases run in one process by continuation from
both ends: a forward pass, each case warm-started from the last verified one before
it, then a backward pass, each case re-solved from its right neighbour's kept
solution when that one verified; per case the best verified of these starts and of
its seeded perturbed starts (``multistart``) is kept (:func:`run_chain`). The cases
of a chain share one built NLP per problem structure (the methods' build cache),
since a sweep changes only numbers; a process frees its built NLPs when it moves on
to another group or method. Chains are independent, so they are what is
distributed, longest first.

Each case is written to the store (atomically) as soon as it is final, so a run
that is killed resumes with the missing cases; a case that fails, diverges or runs
past ``case_timeout_s`` is stored as failed with its reason and the study goes on.
"""

from __future__ import annotations

import contextlib
import dataclasses
import fnmatch
import math
import os
import platform
import signal
import statistics
import sys
import threading
import time
import traceback
from pathlib import Path

import numpy as np
import pandas as pd

from .spec import Case, Study, load_study
from .starts import perturbed_guess
from .store import Store

__all__ = ["run", "StudyResult", "run_case", "run_chain", "distinct_optima", "versions"]

#: Points of the dense trajectory sample kept for reports.
DENSE_POINTS = 201


def versions() -> dict:
    """Software versions recorded with every row."""
    import casadi
    import scipy

    import methods

    return {"hopstudy": methods.__version__, "casadi": casadi.__version__, "numpy": np.__version__,
            "scipy": scipy.__version__, "python": platform.python_version()}


@dataclasses.dataclass
class StudyResult:
    """What :func:`run` returns.

    Attributes
    ----------
    study : Study
    table : pandas.DataFrame
        One row a case of this run's selection, from the store.
    store : Store
    keys : dict
        ``case_id -> store key``.
    ran, skipped : int
        Problems solved in this run (cases of different groups that are the same
        problem, by store key, are solved once), and cases found in the store.
    """

    study: Study
    table: pd.DataFrame
    store: Store
    keys: dict
    ran: int
    skipped: int

    def trajectory(self, case_id: str) -> dict | None:
        """The stored arrays of a case: ``t``, ``x``, ``u`` (nodes), ``t_dense``,
        ``x_dense``, ``u_dense`` (interpolants), ``toe_dense`` (m), and ``costate``
        where the method gives one; None for a case without a trajectory."""
        if case_id not in self.keys:
            raise KeyError(f"no case {case_id!r} in this study run")
        return self.store.trajectory(self.keys[case_id])

    def row(self, case_id: str) -> pd.Series:
        return self.table.set_index("case").loc[case_id]

    @property
    def failed(self) -> pd.DataFrame:
        """Rows that did not verify (infeasible, not converged, errors, timeouts)."""
        return self.table[~self.table["verified"].astype(bool)]


class CaseTimeout(Exception):
    """A case ran past ``case_timeout_s``."""


@contextlib.contextmanager
def _time_limit(seconds: float):
    """Raise CaseTimeout after ``seconds`` (where signals work: a main thread);
    elsewhere IPOPT's own ``max_wall_time`` is the limit."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "setitimer"):
        yield
        return

    def handler(signum, frame):
        raise CaseTimeout(f"timed out after {seconds:g} s (case_timeout_s)")

    old = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _runtime_options(case: Case, timeout_s: float) -> dict:
    """Options added at run time (not part of the case's identity)."""
    from methods import DirectMethod, get_method

    if issubclass(get_method(case.method), DirectMethod):
        return {"ipopt": {**(case.options.get("ipopt") or {}), "max_wall_time": float(timeout_s)}}
    return {}


def _guess_from_arrays(traj: dict):
    """A warm start from stored arrays (a resumed chain's last solved neighbour)."""
    t = traj["t_dense"]
    T = float(t[-1])

    def make(values):
        def fn(tq, T_new):
            s = np.clip(np.asarray(tq, dtype=float) / T_new * T, 0, T)
            return np.column_stack([np.interp(s, t, values[:, i]) for i in range(values.shape[1])])
        return fn

    return {"x": make(traj["x_dense"]), "u": make(traj["u_dense"]), "T": T}


def _as_guess(prev, ocp):
    """Turn the previous case's result into a ``guess`` for ``ocp``."""
    if prev is None:
        return None
    if isinstance(prev, dict):  # from stored arrays
        T_new = ocp.t_final if ocp.t_final is not None else prev["T"]
        return {"x": lambda t: prev["x"](t, T_new), "u": lambda t: prev["u"](t, T_new),
                **({"t_final": prev["T"]} if ocp.t_final is None else {})}
    return prev


def _toe_metrics(sc, sol) -> dict:
    """Lowest toe height and ground penetration (depth, duration) inside the flight."""
    import hopmodel

    t = np.linspace(0.0, sol.t_final, 2001)
    h = hopmodel.toe_height_from_states(sc, t, sol.state_at(t), sol.t_final)
    inner = h[1:-1]  # the toe is on the ground at both ends by construction
    below = inner < -1e-9
    dt = t[1] - t[0]
    return {"toe_min_m": float(inner.min()), "penetration_depth_m": float(max(0.0, -inner.min())),
            "penetration_duration_s": float(below.sum() * dt)}


def _solution_fields(sol, prefix="") -> dict:
    v = sol.verification
    s = sol.stats
    d = {
        "success": bool(sol.success), "status": sol.status, "verified": bool(sol.verified),
        "cost": float(sol.cost), "t_final": float(sol.t_final),
        "solve_time_s": s.get("solve_time_s"), "build_time_s": s.get("build_time_s"),
        "verify_time_s": s.get("verify_time_s"), "solver_time_s": s.get("solver_time_s"),
        "iterations": s.get("iterations"), "n_variables": s.get("n_variables"),
        "n_constraints": s.get("n_constraints"),
    }
    if v is not None:
        d.update({k: v2 for k, v2 in v.as_dict().items() if k not in ("tol", "deviation_tol", "passed")})
        d["verification_message"] = d.pop("message")
    return {prefix + k: val for k, val in d.items()}


def _toe(sc, t, x, T):
    import hopmodel

    return hopmodel.toe_height_from_states(sc, t, x, T)


def _trajectory(sc, sol) -> dict:
    td = np.linspace(0.0, sol.t_final, DENSE_POINTS)
    xd = sol.state_at(td)
    out = {"t": sol.t, "x": sol.x, "u": sol.u, "t_dense": td, "x_dense": xd, "u_dense": sol.control_at(td),
           "toe_dense": _toe(sc, td, xd, sol.t_final)}
    if sol.costate is not None:
        out["costate"] = sol.costate
    return out


#: Labels of the starts of a sweep case (``start_labels``): the forward pass's
#: continuation (or the cold start of a chain's first case), the backward pass's
#: re-solve from the right neighbour, and the seeded perturbed starts.
FORWARD, BACKWARD = "forward", "backward"
#: The kept optimum changed branch when its cost is below the forward one's by more
#: than this (relative).
BRANCH_REL = 1e-6


def _solve_case(case: Case, sc, prev, runtime):
    """The forward solve of a case (timed ``repeats`` times) and its perturbed starts.

    Returns the starts as ``[(label, Solution)]``, forward first, and the timing
    columns of the forward solve.
    """
    import hopmodel
    from methods import get_method

    ocp = hopmodel.flight_ocp(sc, name=case.group)
    method = get_method(case.method)(**case.options, **runtime)
    guess = _as_guess(prev, ocp)
    sols = [method.solve(ocp, guess=guess) for _ in range(case.repeats)]
    times = [s.stats["solve_time_s"] for s in sols]
    extra = {"solve_time_median_s": statistics.median(times),
             "solve_time_min_s": min(times), "solve_time_max_s": max(times), "repeats": case.repeats,
             "multistart": case.multistart}
    starts = [(FORWARD, sols[0])]
    rng = np.random.default_rng(case.seed)
    starts += [(f"random-{k + 1}", method.solve(ocp, guess=perturbed_guess(ocp, rng)))
               for k in range(case.multistart)]
    return starts, extra


def _backward_solve(case: Case, sc, neighbour, runtime):
    """The case solved once more, from its right neighbour's kept solution."""
    import hopmodel
    from methods import get_method

    ocp = hopmodel.flight_ocp(sc, name=case.group)
    return get_method(case.method)(**case.options, **runtime).solve(ocp, guess=_as_guess(neighbour, ocp))


def distinct_optima(costs, rel: float | None = None) -> int:
    """The number of different values among ``costs`` (equal within ``rel``, relative,
    with an absolute floor of ``rel`` below 1; default :data:`studies.feasibility.DISTINCT_REL`)."""
    from .feasibility import DISTINCT_REL

    rel = DISTINCT_REL if rel is None else rel
    optima: list[float] = []
    for c in sorted(costs):
        if not any(abs(c - o) <= rel * max(1.0, abs(o)) for o in optima):
            optima.append(c)
    return len(optima)


def _kept(case: Case, sc, starts, extra):
    """The row, trajectory and solution of the best verified start (the forward one when
    none verified), with what every start found."""
    good = [(label, s) for label, s in starts if s is not None and s.verified]
    label, sol = min(good, key=lambda ls: ls[1].cost) if good else starts[0]
    fwd = starts[0][1]
    # The forward solution stays unless another start is lower by more than BRANCH_REL:
    # a tie is the same optimum, and its neighbours continue from the forward one.
    if fwd.verified and not sol.cost < fwd.cost - BRANCH_REL * abs(fwd.cost):
        label, sol = starts[0]
    changed = bool(label != FORWARD and fwd.verified)
    row = {**_solution_fields(sol), **extra,
           "start_labels": [lb for lb, _ in starts],
           "start_costs": [float(s.cost) if s is not None else math.nan for _, s in starts],
           "start_verified": [bool(s is not None and s.verified) for _, s in starts],
           "distinct_optima": distinct_optima([s.cost for _, s in good]),
           "kept_start": label, "branch_changed": changed,
           **_toe_metrics(sc, sol)}
    return row, _trajectory(sc, sol), sol


def _search_columns(searches, value: str) -> dict:
    """Per start of an analysis's search: its label, its ``value`` (the bound in rad/s
    or the flight time in s; NaN for a skipped start) and whether it verified; and the
    number of distinct verified values."""
    vals = [r.get(value) if r.get(value) is not None else math.nan for r in searches]
    ok = [bool(r.get("verified")) for r in searches]
    return {"start_labels": [r["start"] for r in searches],
            "start_costs" if value == "cost" else "start_t_finals": vals, "start_verified": ok,
            "distinct_optima": distinct_optima([v for v, g in zip(vals, ok) if g])}


def _bound_case(case: Case, sc, runtime):
    from .feasibility import min_control_bound

    res = min_control_bound(sc, method=case.method, **case.options, **runtime, **case.kind_args,
                            multistart=case.multistart, seed=case.seed)
    d = res.as_dict()
    # The scenario's own u_max is a column already; the analysis's result is the bound.
    row = {"u_max_min": d.pop("u_max"), **{f"bound_{k}": v for k, v in d.items() if k != "method"}}
    if res.solution is not None:
        row.update(_solution_fields(res.solution))
    row.update(success=bool(res.success), verified=bool(res.success), status=res.status,
               **_search_columns(res.searches, "cost"))
    if res.solution is None:
        return row, None
    # The min-max problem carries the bound s as a fourth state; store the hopper's own.
    sol = res.solution
    td = np.linspace(0.0, sol.t_final, DENSE_POINTS)
    xd = sol.state_at(td)[:, :3]
    traj = {"t": sol.t, "x": sol.x[:, :3], "u": res.control_at(sol.t), "t_dense": td, "x_dense": xd,
            "u_dense": res.control_at(td), "toe_dense": _toe(sc, td, xd, sol.t_final)}
    return row, traj


def _window_case(case: Case, sc, runtime):
    from .feasibility import flight_time_window

    res = flight_time_window(sc, method=case.method, **case.options, **runtime, **case.kind_args,
                             multistart=case.multistart, seed=case.seed)
    d = res.as_dict()
    row = {k: d.pop(k) for k in ("T_min", "T_max", "T_max_capped", "feasible")}
    row.update({f"window_{k}": v for k, v in d.items() if k not in ("method", "u_max")})
    traj = {}
    for which in ("min", "max"):
        sol = (res.solutions or {}).get(which)
        if sol is not None:
            row.update(_solution_fields(sol, prefix=f"{which}_"))
            traj.update({f"{which}_{k}": v for k, v in _trajectory(sc.replace(T=sol.t_final), sol).items()})
    for which in ("min", "max"):
        row.update({f"{which}_{k}": v for k, v in _search_columns(res.searches[which], "t_final").items()})
    row.update(success=bool(res.feasible), verified=bool(res.feasible),
               status="feasible" if res.feasible else "no feasible flight time")
    return row, traj or None


def run_case(case: Case, prev=None, timeout_s: float = 600.0, earlier=None):
    """Solve one case; never raises for a failure of the case itself.

    Parameters
    ----------
    case : Case
    prev : methods.Solution or dict, optional
        The warm start: the chain's last verified neighbour (or its stored arrays).
    timeout_s : float
        Limit of each solve call, s (``case_timeout_s``).
    earlier : (dict, list), optional
        For the backward pass of a sweep (``solve`` cases): the case's row and starts
        from the forward pass. The case is then solved once more from ``prev`` (its
        right neighbour) and the best verified start is kept; a failure of that solve
        is recorded (``backward_error``), the forward result stands.

    Returns
    -------
    row : dict
        The table row (``error`` holds an exception's text or a timeout).
    trajectories : dict or None
    solution : methods.Solution or None
        The kept solution, for continuation (``solve`` cases only).
    starts : list of (str, Solution or None)
        The starts of a ``solve`` case (``start_labels``); empty otherwise.
    """
    import hopmodel

    row = {"study": case.study, "group": case.group, "case": case.case_id, "kind": case.kind,
           "method": case.method, "options": _options_text(case.options), **_scenario_columns(case.scenario),
           **{f"sweep_{k}": v for k, v in case.sweep.items()}, **versions(), "error": ""}
    t0 = time.perf_counter()
    traj = sol = None
    starts = []
    try:
        sc = hopmodel.Scenario.from_dict(case.scenario)
        runtime = _runtime_options(case, timeout_s)
        if case.kind == "solve" and earlier is not None:
            prev_row, starts = earlier
            extra = {k: prev_row[k] for k in _FORWARD_COLUMNS}
            t0 -= prev_row["wall_time_s"]
            try:
                with _time_limit(timeout_s):
                    new = _backward_solve(case, sc, prev, runtime)
            except Exception as exc:  # CaseTimeout included: the forward result stands
                new, extra["backward_error"] = None, f"{type(exc).__name__}: {exc}"
            starts = [*starts, (BACKWARD, new)]
            result, traj, sol = _kept(case, sc, starts, extra)
        else:
            with _time_limit(timeout_s):
                if case.kind == "solve":
                    starts, extra = _solve_case(case, sc, prev, runtime)
                    result, traj, sol = _kept(case, sc, starts, extra)
                elif case.kind == "min_control_bound":
                    result, traj = _bound_case(case, sc, runtime)
                else:
                    result, traj = _window_case(case, sc, runtime)
        row.update(result)
    except CaseTimeout as exc:
        row.update(success=False, verified=False, status="timeout", error=str(exc))
    except Exception as exc:  # a case's failure is a result; the study goes on
        row.update(success=False, verified=False, status="error",
                   error=f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=4)}")
    row["wall_time_s"] = time.perf_counter() - t0
    row.setdefault("cost", math.nan)
    return row, traj, sol, starts


#: Columns of the forward solve that a backward re-solve keeps.
_FORWARD_COLUMNS = ("solve_time_median_s", "solve_time_min_s", "solve_time_max_s", "repeats", "multistart")


def _options_text(options: dict) -> str:
    import json

    return json.dumps(options, sort_keys=True, default=str)


def _scenario_columns(d: dict) -> dict:
    out = {}
    for k, v in d.items():
        if k == "params":
            out.update({f"param_{pk}": pv for pk, pv in v.items()})
        elif isinstance(v, (list, tuple)):
            out[k] = ",".join(f"{x:g}" for x in v)
        else:
            out[k] = v
    return out


def run_chain(cases, store_root, study_name, version, timeout_s, start_guess=None, events=None):
    """Run one chain: continuation from both ends, each case written once final.

    A forward pass solves the cases in order, each from the last verified solution
    before it (``start_guess`` for the first: a stored neighbour, or None). For a
    chain of ``solve`` cases a backward pass then re-solves each case, right to left,
    from its right neighbour's kept solution when that one verified (an infeasible
    stretch costs no second verdict), and keeps per case the best verified of its
    starts (:func:`_kept`). A case is written when it is final: at once for the
    analyses, in the backward pass for a sweep.

    ``store_root=None`` returns the rows instead of writing them (a Dask worker
    may not see the client's disk). ``events`` (a queue) receives one message a
    case, for the progress bar.
    """
    store = Store(store_root, study_name) if store_root is not None else None
    _hold_nlps_of(cases)
    out = []
    backward = len(cases) > 1 and cases[0].kind == "solve"

    def finish(case, row, traj):
        key = case.key(version)
        row["key"] = key
        if store is not None:
            store.write_case(key, row, traj)
        else:
            out.append((key, row, traj))
        if events is not None:
            events.put((case.case_id, bool(row.get("verified"))))

    prev, results = start_guess, []
    for case in cases:
        result = run_case(case, prev, timeout_s)
        sol = result[2]
        if sol is not None and sol.verified:
            prev = sol  # a failed case is no warm start for its neighbour
        if backward:
            results.append(result)
        else:
            finish(case, result[0], result[1])
    for i in reversed(range(len(results))):
        row, traj, sol, starts = results[i]
        right = results[i + 1][2] if i + 1 < len(results) else None
        if starts and right is not None and right.verified:
            row, traj, sol, starts = results[i] = run_case(cases[i], right, timeout_s, earlier=(row, starts))
        finish(cases[i], row, traj)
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


class _Progress:
    """A progress bar with counts, failures so far and an ETA (tqdm), quiet when
    asked or when stderr is not a terminal."""

    def __init__(self, total, quiet):
        from tqdm import tqdm

        self.failures = 0
        self.bar = tqdm(total=total, unit="case", disable=quiet or not sys.stderr.isatty(), file=sys.stderr,
                        dynamic_ncols=True)

    def update(self, n=1, failed=0):
        self.failures += failed
        self.bar.set_postfix_str(f"failed {self.failures}", refresh=False)
        self.bar.update(n)

    def close(self):
        self.bar.close()


def _default_store(study: Study, given) -> Path:
    if given is not None:
        return Path(given)
    if study.path.parent == Path(__file__).parent:  # a study shipped inside the package
        return Path.cwd() / "results"
    return study.path.parent / "results"


def run(name_or_path, *, workers: int | None = None, scheduler: str | None = None, store=None,
        force: bool = False, only: str | None = None, quiet: bool = False) -> StudyResult:
    """Run a study (a built-in name ``paper``/``methods`` or a TOML file).

    Parameters
    ----------
    name_or_path : str or Path
    workers : int, optional
        Local worker processes (default: the number of cores); 1 runs in this process.
    scheduler : str, optional
        Address of a running Dask distributed scheduler (``tcp://HOST:PORT``);
        needs the ``dask`` extra. Overrides ``workers``.
    store : str or Path, optional
        Results folder (default ``results/`` beside the study file, or in the
        current folder for the built-in studies).
    force : bool
        Solve again cases that are already stored.
    only : str, optional
        A glob on case ids (``"fig6/*"``); only matching cases run and are returned.
    quiet : bool
        No progress bar.

    Returns
    -------
    StudyResult

    Raises
    ------
    ValueError
        A malformed study file (:class:`~studies.spec.StudyFileError`), a bad
        argument, or an ``only`` pattern matching no case; nothing has run then.
    """
    study = load_study(name_or_path)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"`workers` must be an integer >= 1, got {workers!r}")
    if scheduler is not None and not (isinstance(scheduler, str) and "://" in scheduler):
        raise ValueError(f"`scheduler` must be an address like tcp://HOST:PORT, got {scheduler!r}")
    cases = study.cases
    if only:
        cases = [c for c in cases if fnmatch.fnmatchcase(c.case_id, only)]
        if not cases:
            raise ValueError(f"`only` = {only!r} matches no case of study {study.name!r}")
    version = versions()["hopstudy"]
    st = Store(_default_store(study, store), study.name)
    st.clean_temporaries()
    keys = {c.case_id: c.key(version) for c in cases}
    done = set() if force else st.keys()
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
            r = st.row(keys[c.case_id])
            traj = st.trajectory(keys[c.case_id])
            if r.get("verified") and traj is not None and "t_dense" in traj:
                start = _guess_from_arrays(traj)
                break
        jobs.append((todo, start))
    # Longest first, so no long chain starts last while the other workers idle: the
    # analyses (several NLPs a case) before plain solves, then by length.
    jobs.sort(key=lambda j: (j[0][0].kind == "solve", -len(j[0])))
    n_todo = sum(len(j[0]) for j in jobs)
    n_skipped = sum(1 for c in cases if keys[c.case_id] in done)
    st.path.mkdir(parents=True, exist_ok=True)
    st.write_study_file(study.text)
    progress = _Progress(n_todo, quiet)
    try:
        if n_todo:
            if scheduler is not None:
                _run_dask(jobs, scheduler, st, study, version, progress)
            elif (workers or os.cpu_count() or 1) == 1 or len(jobs) == 1:
                for todo, start in jobs:
                    run_chain(todo, st.root, study.name, version, study.case_timeout_s, start,
                              events=_DirectEvents(progress))
            else:
                _run_pool(jobs, workers or os.cpu_count() or 1, st, study, version, progress)
    finally:
        progress.close()
    table = _case_table(st, cases, keys)
    st.write_table(table if not only else _case_table(st, study.cases, {c.case_id: c.key(version)
                                                                       for c in study.cases}))
    return StudyResult(study, table, st, keys, ran=n_todo, skipped=n_skipped)


def _case_table(st: Store, cases, keys) -> pd.DataFrame:
    """One row per case (in study order) from the store; a stored problem shared by
    several cases appears under each case's own id, group and sweep values."""
    rows = []
    for c in cases:
        key = keys[c.case_id]
        if st.has(key):
            rows.append({**st.row(key), "case": c.case_id, "group": c.group,
                         **{f"sweep_{k}": v for k, v in c.sweep.items()}})
    return pd.DataFrame(rows)


class _DirectEvents:
    def __init__(self, progress):
        self.progress = progress

    def put(self, event):
        self.progress.update(1, failed=0 if event[1] else 1)


def _run_pool(jobs, workers, st, study, version, progress):
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    # spawn, not fork: a parent that has solved anything holds OpenMP threads (MUMPS).
    ctx = mp.get_context("spawn")
    with ctx.Manager() as manager, ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=ctx) as ex:
        events = manager.Queue()
        futures = [ex.submit(run_chain, todo, st.root, study.name, version, study.case_timeout_s, start, events)
                   for todo, start in jobs]
        pending = set(futures)
        while pending:
            while not events.empty():
                _, ok = events.get()
                progress.update(1, failed=0 if ok else 1)
            finished = {f for f in pending if f.done()}
            for f in finished:
                f.result()  # a crash of the worker itself surfaces here
            pending -= finished
            if pending:
                time.sleep(0.05)
        while not events.empty():
            _, ok = events.get()
            progress.update(1, failed=0 if ok else 1)


def _run_dask(jobs, scheduler, st, study, version, progress):
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ValueError("`scheduler` needs Dask: pip install 'hopstudy[dask]'") from None
    with Client(scheduler) as client:
        futures = [client.submit(run_chain, todo, None, study.name, version, study.case_timeout_s, start,
                                 pure=False) for todo, start in jobs]
        for fut in as_completed(futures):
            for key, row, traj in fut.result():
                st.write_case(key, row, traj)
                progress.update(1, failed=0 if row.get("verified") else 1)
