"""Running one case: its solves under the time limit, the start it keeps, its row and arrays.

A ``solve`` case is solved from its warm start (timed ``repeats`` times) and from its
seeded perturbed starts (``multistart``), and once more from its right neighbour in a
sweep's backward pass; the best verified start is kept (:func:`run_case`). The
analyses (``min_control_bound``, ``flight_time_window``, ``robustness``) run their own
solves. A case that fails, diverges or runs past ``case_timeout_s`` is a row with its
reason, never an exception.
"""

from __future__ import annotations

import contextlib
import math
import signal
import statistics
import threading
import time
import traceback
from typing import TYPE_CHECKING, Iterable, Literal

import numpy as np

from . import record_fields
from .arrays import DENSE_POINTS, StoredStart, _as_guess, _solution_arrays, _toe, _trajectory
from .capture import captured
from .machine import cpu_times, steal_fraction
from .optima import lower_optimum
from .starts import perturbed_guess
from .study import Case

if TYPE_CHECKING:
    from methods import Solution

    from .screen import BoundScreen

__all__ = ["run_case", "distinct_optima", "CaseTimeout", "FORWARD", "BACKWARD"]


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
    the hard limit of :func:`studies.pool._run_pool` stops what this cannot."""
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


#: Labels of the starts of a sweep case (``start_labels``): the forward pass's
#: continuation (or the cold start of a chain's first case), the backward pass's
#: re-solve from the right neighbour, and the seeded perturbed starts.
FORWARD, BACKWARD = "forward", "backward"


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


def distinct_optima(costs: Iterable[float], rel: float | None = None) -> int:
    """The number of different values among ``costs`` (equal within ``rel``, relative,
    with an absolute floor of ``rel`` below 1; default :data:`studies.optima.DISTINCT_REL`)."""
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
    # The forward solution stays unless another start is lower (studies.optima): a tie is
    # the same optimum, and its neighbours continue from the forward one.
    if fwd.verified and not lower_optimum(sol.cost, fwd.cost):
        label, sol = starts[0]
    changed = bool(label != FORWARD and fwd.verified)
    row = {
        **record_fields.solution_fields(sol),
        **extra,
        "start_labels": [lb for lb, _ in starts],
        "start_costs": [float(s.cost) if s is not None else math.nan for _, s in starts],
        "start_verified": [bool(s is not None and s.verified) for _, s in starts],
        "start_success": [bool(s is not None and s.success) for _, s in starts],
        "distinct_optima": distinct_optima([s.cost for _, s in good]),
        "kept_start": label,
        "branch_changed": changed,
        **_toe_metrics(sc, sol),
        **record_fields.sensitivity_fields(sol),
    }
    return row, _trajectory(sc, sol), sol


def _bound_case(case: Case, sc, runtime):
    from .feasibility import min_control_bound

    res = min_control_bound(
        sc, method=case.method, **runtime, **case.kind_args, multistart=case.multistart, seed=case.seed
    )
    row = record_fields.bound_fields(res, distinct_optima)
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
    row = record_fields.window_fields(res, distinct_optima)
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


def run_case(
    case: Case,
    prev: Solution | StoredStart | dict | None = None,
    timeout_s: float = 600.0,
    earlier: tuple[dict, list] | None = None,
    screen: BoundScreen | Literal[False] | None = None,
) -> tuple[dict, dict | None, Solution | None, list]:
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
    row = record_fields.head(case, timeout_s)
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
