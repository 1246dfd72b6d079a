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
distributed, longest first. Every chain runs in a child process (a pool of one with
``workers=1``; on Dask, a child of the Dask worker), so that its parent can kill a
case that runs past its hard time limit, whatever the case is doing (:func:`_run_pool`).

Each case is written to the store (atomically) as soon as it is final, so a run
that is killed resumes with the missing cases; a case that fails, diverges or runs
past ``case_timeout_s`` is stored as failed with its reason and the study goes on.
"""

from __future__ import annotations

import contextlib
import dataclasses
import fnmatch
import hashlib
import json
import math
import os
import signal
import statistics
import sys
import threading
import time
import traceback
from pathlib import Path

import numpy as np
import pandas as pd

from . import records
from .records import TIMEOUT_STATUSES, versions
from .progress import CASE_SECONDS, LOGGER as progress_logger, Progress
from .capture import captured, summary_lines
from .machine import cpu_times, steal_fraction
from .spec import Case, Study, load_study
from .starts import perturbed_guess
from .store import Store

__all__ = [
    "run",
    "StudyResult",
    "run_case",
    "run_chain",
    "distinct_optima",
    "versions",
    "Reuse",
    "ClusterError",
    "TIMEOUT_STATUSES",
]

#: Points of the dense trajectory sample kept for reports.
DENSE_POINTS = 201
#: Prefix of the stored case's Solution (:meth:`methods.Solution.as_arrays`) among its
#: trajectory arrays (after ``min_``/``max_`` for a flight-time window).
SOLUTION_PREFIX = "solution_"


@dataclasses.dataclass
class StudyResult:
    """What :func:`run` returns.

    Attributes
    ----------
    study : Study
    tables : studies.records.Tables
        The tidy tables of this run's selection, from the store: :attr:`table`,
        :attr:`solves`, :attr:`bounds` and :attr:`windows` are its frames.
    store : Store
    keys : dict
        ``case_id -> store key``.
    ran, skipped : int
        Problems solved in this run (cases of different groups that are the same
        problem, by store key, are solved once), and cases found in the store.
    """

    study: Study
    tables: records.Tables
    store: Store
    keys: dict
    ran: int
    skipped: int

    @property
    def table(self) -> pd.DataFrame:
        """One row a case, the columns every case has (:data:`studies.records.COMMON`,
        the typed method options, ``param_*``, ``sweep_*``)."""
        return self.tables.table

    @property
    def solves(self) -> pd.DataFrame:
        """The ``solve`` cases with their solutions' figures (:data:`studies.records.SOLVE`)."""
        return self.tables.solves

    @property
    def bounds(self) -> pd.DataFrame:
        """The ``min_control_bound`` cases with their bounds (:data:`studies.records.BOUND`)."""
        return self.tables.bounds

    @property
    def windows(self) -> pd.DataFrame:
        """The ``flight_time_window`` cases with their windows (:data:`studies.records.WINDOW`)."""
        return self.tables.windows

    @property
    def robustness(self) -> pd.DataFrame:
        """The ``robustness`` cases, a block of samples each (:data:`studies.records.ROBUST`);
        the samples themselves: :func:`studies.robustness.samples`."""
        return self.tables.robustness

    def __repr__(self) -> str:
        counts = ", ".join(f"{n} {k}" for k, n in self.table["outcome"].value_counts().items())
        return (
            f"StudyResult(study={self.study.name!r}, cases={len(self.table)} ({counts or 'none stored'}), "
            f"groups={self.table['group'].nunique()}, ran={self.ran}, skipped={self.skipped}, "
            f"store={str(self.store.path)!r})"
        )

    def summary(self) -> pd.DataFrame:
        """Cases by group and outcome: one row a group (study order), one column an
        outcome (:data:`studies.records.OUTCOMES`, those that occur), and ``cases``."""
        t = self.table
        order = list(dict.fromkeys(t["group"]))
        counts = pd.crosstab(t["group"], t["outcome"]).reindex(index=order, fill_value=0)
        counts = counts[[k for k in records.OUTCOMES if k in counts.columns]]
        counts.columns.name = None
        counts.insert(0, "cases", counts.sum(axis=1))
        return counts

    def _repr_html_(self) -> str:
        import html

        head = html.escape(repr(self).split(", groups=")[0] + ")")
        return f"<p>{head}</p>{self.summary().to_html()}"

    def arrays(self, case_id: str) -> dict | None:
        """The stored arrays of a case: ``t``, ``x``, ``u`` (nodes), ``t_dense``,
        ``x_dense``, ``u_dense`` (interpolants), ``toe_dense`` (m), ``costate``
        where the method gives one, and the case's Solution as ``solution_*``
        arrays (:meth:`solution`); None for a case without a trajectory."""
        if case_id not in self.keys:
            raise KeyError(f"no case {case_id!r} in this study run")
        return self.store.trajectory(self.keys[case_id])

    def trajectory(self, case_id: str) -> dict | None:
        """Deprecated: :meth:`arrays` (the same dict); :meth:`solution` gives a Solution."""
        import warnings

        warnings.warn(
            "StudyResult.trajectory() is renamed arrays(); solution() gives the case's Solution",
            FutureWarning,
            stacklevel=2,
        )
        return self.arrays(case_id)

    def solution(self, case_id: str, which: str | None = None):
        """The stored Solution of a case (:meth:`methods.Solution.from_arrays`: no
        ``ocp``, interpolants resampled), the one its row describes.

        Parameters
        ----------
        case_id : str
        which : {"min", "max"}, optional
            For a ``flight_time_window`` case, which of its two solutions (the
            shortest or the longest flight); required there, refused elsewhere. A
            ``min_control_bound`` case gives its min-max solution (the bound as a
            fourth state).

        Raises
        ------
        KeyError
            No such case in this run.
        ValueError
            A case without a stored solution (a failed analysis, an error, or a
            record written before hopstudy stored solutions), or a wrong ``which``.
        """
        from methods import Solution

        traj = self.arrays(case_id)
        windows = next(c.kind for c in self.study.cases if c.case_id == case_id) == "flight_time_window"
        if windows and which not in ("min", "max"):
            raise ValueError(f"case {case_id!r} is a flight-time window: give `which` = 'min' or 'max'")
        if not windows and which is not None:
            raise ValueError(f"`which` applies to flight-time windows only, not to case {case_id!r}")
        prefix = (f"{which}_" if windows else "") + SOLUTION_PREFIX
        arrays = {k[len(prefix) :]: v for k, v in (traj or {}).items() if k.startswith(prefix)}
        if not arrays:
            raise ValueError(
                f"case {case_id!r} has no stored solution (failed, or stored before hopstudy "
                "kept solutions: rerun it with force=True)"
            )
        return Solution.from_arrays(arrays)

    def row(self, case_id: str) -> pd.Series:
        """A case's row in its kind's view: the common columns and its own results."""
        kind = self.table.set_index("case").loc[case_id, "kind"]
        return getattr(self.tables, records.VIEWS[kind]).set_index("case").loc[case_id]

    @property
    def failed(self) -> pd.DataFrame:
        """Rows that did not verify (infeasible, not converged, errors, timeouts)."""
        return self.table[~records.flag(self.table["verified"])]


class CaseTimeout(BaseException):
    """A case ran past ``case_timeout_s``.

    A BaseException, so that no ``except Exception`` inside a method or an analysis
    (a verification that records what went wrong, say) swallows it.
    """


@contextlib.contextmanager
def _time_limit(seconds: float, cpu: bool = False):
    """Raise CaseTimeout after ``seconds`` of wall time, or of this process's CPU time
    with ``cpu`` (``ITIMER_PROF``: on a shared machine a wall limit fails cases for the
    load others put on it), where signals work (a main thread, as in a chain's process);
    the hard limit of :func:`_run_pool` stops what this cannot."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "setitimer"):
        yield
        return

    def handler(signum, frame):
        raise CaseTimeout(f"timed out after {seconds:g} s{' of CPU time' if cpu else ''} (case_timeout_s)")

    sig, timer = (signal.SIGPROF, signal.ITIMER_PROF) if cpu else (signal.SIGALRM, signal.ITIMER_REAL)
    old = signal.signal(sig, handler)
    signal.setitimer(timer, seconds)
    try:
        yield
    finally:
        signal.setitimer(timer, 0)
        signal.signal(sig, old)


def _runtime_options(case: Case, timeout_s: float) -> dict:
    """The case's method options with those added at run time (IPOPT's wall-time
    limit, not part of the case's identity) merged in: one dict, so that an
    ``ipopt`` table of the study file and the run's own are never passed twice."""
    from methods import DirectMethod, get_method

    if issubclass(get_method(case.method), DirectMethod):
        return {**case.options, "ipopt": {**(case.options.get("ipopt") or {}), "max_wall_time": float(timeout_s)}}
    return dict(case.options)


@dataclasses.dataclass(frozen=True)
class StoredStart:
    """A chain's warm start from a stored case: plain arrays, so that it pickles to a
    pool worker or a Dask worker, and becomes a guess only there (:meth:`guess`).

    Attributes
    ----------
    arrays : dict of str to numpy.ndarray
        The stored case's Solution (:meth:`methods.Solution.as_arrays`: nodes, mesh,
        resampled interpolants) when its record has one, else its dense samples
        ``t_dense`` (s), ``x_dense``, ``u_dense`` (records of older versions).
    """

    arrays: dict

    @classmethod
    def of(cls, traj: dict | None) -> "StoredStart | None":
        """The start kept in a case's stored arrays (:meth:`Store.trajectory`), or None."""
        if not traj:
            return None
        sol = {k[len(SOLUTION_PREFIX) :]: v for k, v in traj.items() if k.startswith(SOLUTION_PREFIX)}
        if sol:
            return cls(sol)
        if "t_dense" in traj:
            return cls({k: traj[k] for k in ("t_dense", "x_dense", "u_dense")})
        return None

    def guess(self):
        """A :class:`methods.Solution` (ocp None) or, from dense samples, a dict
        ``{"x": x(t), "u": u(t), "T": horizon}`` for :func:`_as_guess`."""
        if "t_dense" not in self.arrays:
            from methods import Solution

            return Solution.from_arrays(self.arrays)
        t = self.arrays["t_dense"]

        def make(values):  # on [0, T]; np.interp holds the end values outside it
            return lambda tq: np.column_stack(
                [np.interp(np.asarray(tq, dtype=float), t, values[:, i]) for i in range(values.shape[1])]
            )

        return {"x": make(self.arrays["x_dense"]), "u": make(self.arrays["u_dense"]), "T": float(t[-1])}


def _as_guess(prev, ocp):
    """Turn the previous case's result (a Solution, or a :class:`StoredStart`) into a
    ``guess`` for ``ocp``."""
    if prev is None:
        return None
    if isinstance(prev, StoredStart):
        prev = prev.guess()
    if isinstance(prev, dict):  # from stored dense samples
        from methods.guess import rescale_time

        T_new = ocp.t_final if ocp.t_final is not None else prev["T"]
        return {
            "x": rescale_time(prev["x"], prev["T"], T_new),
            "u": rescale_time(prev["u"], prev["T"], T_new),
            **({"t_final": prev["T"]} if ocp.t_final is None else {}),
        }
    return prev


def _toe_metrics(sc, sol) -> dict:
    """Lowest toe height and ground penetration (depth, duration) inside the flight."""
    import hopmodel

    t = np.linspace(0.0, sol.t_final, 2001)
    h = hopmodel.toe_height_from_states(sc, t, sol.state_at(t), sol.t_final)
    inner = h[1:-1]  # the toe is on the ground at both ends by construction
    below = inner < -1e-9
    dt = t[1] - t[0]
    return {
        "toe_min_m": float(inner.min()),
        "penetration_depth_m": float(max(0.0, -inner.min())),
        "penetration_duration_s": float(below.sum() * dt),
    }


def _toe(sc, t, x, T):
    import hopmodel

    return hopmodel.toe_height_from_states(sc, t, x, T)


def _trajectory(sc, sol) -> dict:
    td = np.linspace(0.0, sol.t_final, DENSE_POINTS)
    xd = sol.state_at(td)
    out = {
        "t": sol.t,
        "x": sol.x,
        "u": sol.u,
        "t_dense": td,
        "x_dense": xd,
        "u_dense": sol.control_at(td),
        "toe_dense": _toe(sc, td, xd, sol.t_final),
    }
    if sol.costate is not None:
        out["costate"] = sol.costate
    return {**out, **_solution_arrays(sol)}


def _solution_arrays(sol) -> dict:
    return {SOLUTION_PREFIX + k: v for k, v in sol.as_arrays().items()}


#: Labels of the starts of a sweep case (``start_labels``): the forward pass's
#: continuation (or the cold start of a chain's first case), the backward pass's
#: re-solve from the right neighbour, and the seeded perturbed starts.
FORWARD, BACKWARD = "forward", "backward"
#: Flag of a progress event for a case another run finished meanwhile (found stored).
STORED = "stored"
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
    method = get_method(case.method)(**runtime)
    guess = _as_guess(prev, ocp)
    before = cpu_times()
    sols = [method.solve(ocp, guess=guess) for _ in range(case.repeats)]
    times = [s.stats["solve_time_s"] for s in sols]
    # Steal over the timed repeats: a report warns where neighbours distorted the times.
    extra = {
        "solve_time_median_s": statistics.median(times),
        "solve_time_min_s": min(times),
        "solve_time_max_s": max(times),
        "repeats": case.repeats,
        "multistart": case.multistart,
        "cpu_steal": steal_fraction(before, cpu_times()),
    }
    starts = [(FORWARD, sols[0])]
    rng = np.random.default_rng(case.seed)
    starts += [(f"random-{k + 1}", method.solve(ocp, guess=perturbed_guess(ocp, rng))) for k in range(case.multistart)]
    return starts, extra


def _backward_solve(case: Case, sc, neighbour, runtime):
    """The case solved once more, from its right neighbour's kept solution."""
    import hopmodel
    from methods import get_method

    ocp = hopmodel.flight_ocp(sc, name=case.group)
    return get_method(case.method)(**runtime).solve(ocp, guess=_as_guess(neighbour, ocp))


def distinct_optima(costs, rel: float | None = None) -> int:
    """The number of different values among ``costs`` (equal within ``rel``, relative,
    with an absolute floor of ``rel`` below 1; default :data:`studies.feasibility.DISTINCT_REL`)."""
    from .optima import DISTINCT_REL, same_optimum

    rel = DISTINCT_REL if rel is None else rel
    optima: list[float] = []
    for c in sorted(costs):
        if not any(same_optimum(c, o, rel) for o in optima):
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
    row = {
        **records.solution_fields(sol),
        **extra,
        "start_labels": [lb for lb, _ in starts],
        "start_costs": [float(s.cost) if s is not None else math.nan for _, s in starts],
        "start_verified": [bool(s is not None and s.verified) for _, s in starts],
        "start_success": [bool(s is not None and s.success) for _, s in starts],
        "distinct_optima": distinct_optima([s.cost for _, s in good]),
        "kept_start": label,
        "branch_changed": changed,
        **_toe_metrics(sc, sol),
        **records.sensitivity_fields(sol),
    }
    return row, _trajectory(sc, sol), sol


def _bound_case(case: Case, sc, runtime):
    from .feasibility import min_control_bound

    res = min_control_bound(
        sc, method=case.method, **runtime, **case.kind_args, multistart=case.multistart, seed=case.seed
    )
    row = records.bound_fields(res, distinct_optima)
    if res.solution is None:
        return row, None
    # The min-max problem carries the bound s as a fourth state; store the hopper's own.
    sol = res.solution
    td = np.linspace(0.0, sol.t_final, DENSE_POINTS)
    xd = sol.state_at(td)[:, :3]
    traj = {
        "t": sol.t,
        "x": sol.x[:, :3],
        "u": res.control_at(sol.t),
        "t_dense": td,
        "x_dense": xd,
        "u_dense": res.control_at(td),
        "toe_dense": _toe(sc, td, xd, sol.t_final),
        **_solution_arrays(sol),
    }
    return row, traj


def _window_case(case: Case, sc, runtime):
    from .feasibility import flight_time_window

    res = flight_time_window(
        sc, method=case.method, **runtime, **case.kind_args, multistart=case.multistart, seed=case.seed
    )
    row = records.window_fields(res, distinct_optima)
    traj = {}
    for which in ("min", "max"):
        sol = (res.solutions or {}).get(which)
        if sol is not None:
            traj.update({f"{which}_{k}": v for k, v in _trajectory(sc.replace(T=sol.t_final), sol).items()})
    return row, traj or None


def _screened_case(case: Case, sc, prev, runtime, screen):
    """A ``solve`` case decided by its min-max bound first (:mod:`studies.screen`): the
    screen's row when it says infeasible, else the energy solve's with the screen's columns."""
    import hopmodel

    verdict = screen.check(hopmodel.flight_ocp(sc, name=case.group), runtime)
    if verdict["screen_verdict"] == "infeasible":
        from .screen import SCREENED_STATUS

        return (
            {
                **verdict,
                "success": False,
                "verified": False,
                "status": SCREENED_STATUS,
                "cost": math.nan,
                "t_final": float(sc.T),
                "iterations": verdict["screen_iterations"],
            },
            None,
            None,
            [],
        )
    starts, extra = _solve_case(case, sc, prev, runtime)
    result, traj, sol = _kept(case, sc, starts, extra)
    return {**result, **verdict}, traj, sol, starts


def run_case(case: Case, prev=None, timeout_s: float = 600.0, earlier=None, screen=None):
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
    screen : studies.screen.BoundScreen or False, optional
        The chain's screen, for a case of a group with ``screen`` (its forward solve);
        default: a new one (no continuation of the screen's own start); False: solve
        without screening (a screened case next to a verified one, in the backward pass).

    Returns
    -------
    row : dict
        The table row (``error`` holds an exception's text or a timeout).
    trajectories : dict or None
    solution : methods.Solution or None
        The kept solution, for continuation (``solve`` cases only).
    starts : list of (str, Solution or None)
        The starts of a ``solve`` case (``start_labels``); empty otherwise.

    Notes
    -----
    What the solvers print (IPOPT, CasADi, CVODES, from compiled code) and Python's
    warnings go into the row (``solver_output``, ``solver_messages``), not to the screen
    (:mod:`studies.capture`).
    """
    row = records.head(case, timeout_s)
    with captured() as output:  # the solvers' own printing goes into the record
        row, traj, sol, starts = _run_case(case, row, prev, timeout_s, earlier, screen)
    row["solver_output"], row["solver_messages"] = output.text, output.messages
    return row, traj, sol, starts


def _run_case(case: Case, row: dict, prev, timeout_s: float, earlier, screen):
    """:func:`run_case` without the capture of the solvers' output."""
    import hopmodel

    t0 = time.perf_counter()
    traj = sol = None
    starts = []
    try:
        sc = hopmodel.Scenario.from_dict(case.scenario)
        runtime = _runtime_options(case, timeout_s)
        if case.kind == "solve" and earlier is not None:
            prev_row, starts = earlier
            extra = {k: prev_row[k] for k in _FORWARD_COLUMNS}
            extra.update({k: v for k, v in prev_row.items() if k.startswith("screen_")})  # studies.screen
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
                if case.kind == "solve" and case.kind_args.get("screen") and screen is not False:
                    from .screen import BoundScreen

                    result, traj, sol, starts = _screened_case(
                        case, sc, prev, runtime, screen or BoundScreen(case.method)
                    )
                elif case.kind == "solve":
                    starts, extra = _solve_case(case, sc, prev, runtime)
                    result, traj, sol = _kept(case, sc, starts, extra)
                elif case.kind == "min_control_bound":
                    result, traj = _bound_case(case, sc, runtime)
                elif case.kind == "robustness":
                    from .robustness import run_block

                    result, traj = run_block(case, sc, runtime)
                else:
                    result, traj = _window_case(case, sc, runtime)
        row.update(result)
    except CaseTimeout as exc:
        row.update(success=False, verified=False, status="timeout", error=str(exc))
    except Exception as exc:  # a case's failure is a result; the study goes on
        row.update(
            success=False,
            verified=False,
            status="error",
            error=f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=4)}",
        )
    row["wall_time_s"] = time.perf_counter() - t0
    if row["wall_time_s"] > timeout_s and row["status"] != "timeout":
        # The alarm cannot interrupt compiled code (IPOPT): a case whose last solve
        # ended past the limit is a timeout all the same, its result discarded.
        row.update(
            success=False,
            verified=False,
            status="timeout",
            cost=math.nan,
            error=f"timed out after {timeout_s:g} s (case_timeout_s): ran {row['wall_time_s']:.3g} s",
        )
        traj = sol = None
    row.setdefault("cost", math.nan)
    return row, traj, sol, starts


#: Columns of the forward solve that a backward re-solve keeps.
_FORWARD_COLUMNS = ("solve_time_median_s", "solve_time_min_s", "solve_time_max_s", "repeats", "multistart", "cpu_steal")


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
    cases,
    store_root,
    study_name,
    version,
    timeout_s,
    start_guess=None,
    events=None,
    reuse: Reuse | None = None,
    sink=None,
):
    """Run one chain: continuation from both ends, each case written once final.

    A forward pass solves the cases in order, each from the last verified solution
    before it (``start_guess`` for the first: a stored neighbour, or None). For a
    chain of ``solve`` cases a backward pass then re-solves each case, right to left,
    from its right neighbour's kept solution when that one verified (an infeasible
    stretch costs no second verdict), and keeps per case the best verified of its
    starts (:func:`_kept`). A case is written when it is final: at once for the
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
        stored = store.load(key, records.identity(case))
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
            if not reuse.keeps(store.load(key, records.identity(case))):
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


class _WorkerState:
    """What a pool worker process knows of its run: the parent to outlive and the
    progress queue.

    A watchdog thread ends the process (``os._exit``) when its parent is gone, so a
    killed CLI leaves no worker computing and writing; and a worker looks again before
    it starts or writes a case (:meth:`exit_if_orphaned`), since the watchdog waits up
    to 0.2 s and cannot run while a solver holds the interpreter (measured: a worker
    wrote 3 more cases of a small sweep after its CLI was killed). (The hard time limit
    is the parent's: see :func:`_run_pool`.)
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
    :func:`run`: without the script's ``__main__`` guard every worker would start a
    pool of its own. One line, and :data:`UNGUARDED_EXIT`."""
    import multiprocessing as mp

    if getattr(mp.current_process(), "_inheriting", False):
        print(f"hopstudy: {UNGUARDED_MESSAGE.format(main=_main_file())}", file=sys.stderr, flush=True)
        os._exit(UNGUARDED_EXIT)


def _default_store(study: Study, given) -> Path:
    if given is not None:
        return Path(given)
    if study.path.parent == Path(__file__).parent:  # a study shipped inside the package
        return Path.cwd() / "results"
    return study.path.parent / "results"


def run(
    name_or_path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    store=None,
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
        A malformed study file (:class:`~studies.spec.StudyFileError`), a bad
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
    # Each record is checked against the case it is loaded for (records.identity).
    done = {keys[c.case_id] for c in cases if reuse.keeps(st.load(keys[c.case_id], records.identity(c)))}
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
            r = st.row(keys[c.case_id], records.identity(c))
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


def records_digest(rows) -> str:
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


def _tables(st: Store, cases, keys) -> records.Tables:
    """The tidy tables of ``cases`` (in study order) from the store; a stored problem
    shared by several cases appears under each case's own id, group and sweep values."""
    rows = []
    for c in cases:
        row = st.load(keys[c.case_id], records.identity(c))
        if row is not None:
            rows.append({**row, "case": c.case_id, "group": c.group, **{f"sweep_{k}": v for k, v in c.sweep.items()}})
    return records.Tables(rows)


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
        row = st.load(c.key(version), records.identity(c))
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
                        records.failed(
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
        row = records.failed(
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


class _EventSink:
    """Sends each finished case from a pool worker to its parent (the events queue)."""

    def __call__(self, key, row, traj):
        _WORKER.events.put(("case", key, row, traj))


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
                                        records.failed(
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
