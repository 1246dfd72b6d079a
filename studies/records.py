"""The case record's schema: its fields, their typed columns, and a case's outcome.

The fields a study stores for each case, the typed columns they are read into, and what
became of a case.

This module is the one owner of the record's schema. The runner builds every stored row
with the writers of :mod:`studies.record_fields` (:func:`~studies.record_fields.head`,
:func:`~studies.record_fields.solution_fields`, :func:`~studies.record_fields.search_fields`,
:func:`~studies.record_fields.bound_fields`, :func:`~studies.record_fields.window_fields`,
:func:`~studies.record_fields.failed`); the reports and :class:`studies.StudyResult` read
rows only through :class:`studies.tables.Tables`.

A stored row (``cases/KEY.json``) is one flat JSON object. Its encodings:

- ``options``: the method options as JSON text (sorted keys), exactly as the case gives
  them (lists, ``ipopt`` tables and all): part of the case's identity
  (:func:`studies.record_fields.identity`), read into typed option columns, never a
  column itself;
- ``x0_deg``, ``xT_deg``: the postures as ``"th1,th12,th23"`` text, in degrees;
  ``T_bounds``: ``"lo,hi"`` text, in s; ``param_NAME``: the model parameters (SI);
- lists (``start_labels`` and the like) as JSON arrays; a missing number as NaN or null.

Reading gives one tidy frame of the columns every case has (:data:`COMMON`) and one
view per kind with that kind's own results (:data:`SOLVE`, :data:`BOUND`,
:data:`WINDOW`), each column with a documented dtype: ``Int64`` for counts,
``boolean`` for flags (both nullable: ``<NA>`` where a case did not produce it),
``float64`` for measurements (NaN where missing), ``str`` for text and ``object`` for
the per-start lists. A column of the schema is always there, missing values and all,
so a reader never needs a default for a column a study happened not to produce.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import pandas as pd

from methods.outcome import IPOPT_OUTCOMES, Outcome, outcome_of

from .screen import SCREENED_STATUS

__all__ = [
    "COMMON",
    "SCENARIO",
    "STATE_NAMES",
    "SOLVE",
    "BOUND",
    "WINDOW",
    "VIEWS",
    "OUTCOMES",
    "TIMEOUT_STATUSES",
    "NO_FLIGHT_TIME",
    "outcome",
    "flag",
]


FLOAT, INT, BOOL, TEXT, LIST = "float64", "Int64", "boolean", "str", "object"

#: The names of the hopper's state components (model.md), for the posture columns.
STATE_NAMES = ("th1", "th12", "th23")

#: Statuses that mean "ran out of time": the case's own limit (``"timeout"``), or the
#: solver's (:attr:`methods.Outcome.TIME_LIMIT`: IPOPT's wall- or CPU-time limit).
TIMEOUT_STATUSES = ("timeout", *(s for s, o in IPOPT_OUTCOMES.items() if o is Outcome.TIME_LIMIT))

#: Status of a flight-time window without any feasible flight time.
NO_FLIGHT_TIME = "no feasible flight time"

#: What became of a case (:func:`outcome`), in the order the progress lines count them.
#: An infeasible or unverified case is a verdict about the problem; an error or a
#: timeout is a case that did not reach one.
OUTCOMES = ("verified", "infeasible", "not verified", "timeout", "error")

# ------------------------------------------------------------------------- the schema

#: Columns of every case, in :attr:`studies.tables.Tables.table` and at the head of every view. Beside
#: these: ``param_NAME`` (float64, the model parameters), ``sweep_NAME`` (the case's
#: sweep values, dtype from the values) and one column per method option the study's
#: cases set (:attr:`studies.tables.Tables.table`).
#: The scenario's columns (with ``param_NAME``, :class:`hopmodel.Scenario`): the flight time
#: ``T`` (s, NaN when free) and its bounds ``T_bounds_lo``, ``T_bounds_hi`` (s), ``P0``
#: (kg m^2/s), ``u_max`` (rad/s), ``vx0`` (m/s), ``toe_clearance``, and the postures
#: ``x0_th1_deg`` ... ``xT_th23_deg`` (deg), one column a state component.
SCENARIO = {
    "T": FLOAT,
    "P0": FLOAT,
    "u_max": FLOAT,
    "vx0": FLOAT,
    "toe_clearance": BOOL,
    **{f"{p}_{s}_deg": FLOAT for p in ("x0", "xT") for s in STATE_NAMES},
    "T_bounds_lo": FLOAT,
    "T_bounds_hi": FLOAT,
}

#: ``solver_output`` is what the solvers printed during the case (IPOPT, CasADi, CVODES,
#: Python's warnings; its head and tail when long) and ``solver_messages`` its messages
#: counted by kind, JSON text of ``{kind: count}`` (:mod:`studies.capture`).
COMMON = {
    "case": TEXT,
    "study": TEXT,
    "group": TEXT,
    "kind": TEXT,
    "method": TEXT,
    "key": TEXT,
    **SCENARIO,
    "outcome": TEXT,
    "success": BOOL,
    "verified": BOOL,
    "status": TEXT,
    "cost": FLOAT,
    "error": TEXT,
    "wall_time_s": FLOAT,
    "case_timeout_s": FLOAT,
    "solver_output": TEXT,
    "solver_messages": TEXT,
    "hopstudy": TEXT,
    "casadi": TEXT,
    "numpy": TEXT,
    "scipy": TEXT,
    "python": TEXT,
}

#: One solve's figures: a ``solve`` case's own, the bound's min-max solve, and the window's
#: minimum- and maximum-time solves (prefixed ``min_``, ``max_``). Times in s; the
#: verification figures as :class:`methods.Verification` documents them; ``mesh_*`` only
#: for an adaptive mesh (its last iteration).
SOLUTION = {
    "t_final": FLOAT,
    "solve_time_s": FLOAT,
    "build_time_s": FLOAT,
    "verify_time_s": FLOAT,
    "solver_time_s": FLOAT,
    "iterations": INT,
    "n_variables": INT,
    "n_constraints": INT,
    "terminal_error": FLOAT,
    "boundary_error": FLOAT,
    "max_state_deviation": FLOAT,
    "cost_reintegrated": FLOAT,
    "cost_error": FLOAT,
    "drift_angular_momentum": FLOAT,
    "path_violation": FLOAT,
    "state_bound_violation": FLOAT,
    "control_overshoot": FLOAT,
    "verification_message": TEXT,
    "reintegration": TEXT,
    "mesh_status": TEXT,
    "mesh_iterations": INT,
    "mesh_max_error": FLOAT,
    "mesh_total_nodes": INT,
    "mesh_segments": INT,
}
#: The per-start record of a search (:func:`studies.record_fields.search_fields`): labels, values (costs, or
#: final times in s for a window) and verdicts, one list entry a start.
_SEARCH = {"start_labels": LIST, "start_verified": LIST, "distinct_optima": INT}

#: A ``solve`` case's own columns (:attr:`studies.StudyResult.solves`): its solution,
#: the timing of its ``repeats`` (``cpu_steal``: the share of CPU time the hypervisor
#: took meanwhile), the min-max screen's verdict (``screen_*``, :mod:`studies.screen`;
#: ``screen_bound`` s* in rad/s), its starts (``start_success``: each converged) (``start_*``,
#: ``kept_start``: which one was kept, ``branch_changed``: another than the forward continuation), its toe's lowest
#: height and ground penetration (m, s), the error of a failed backward re-solve, the
#: kept optimum's sensitivities (:func:`methods.sensitivity`): ``dJ_dP0`` in rad^2/s per
#: kg m^2/s and ``dJ_dT`` in rad^2/s^2 (NaN where the method gives none), and for a
#: ``best_optimum`` group (:mod:`studies.bestopt`) the seeds that lowered the case
#: (``seed_improvements``), whether the pass has seen it (``seed_checked``) and, where it
#: drew random starts, their number and generator seed (``best_optimum_starts``, ``best_optimum_seed``).
SOLVE = {
    **SOLUTION,
    "dJ_dP0": FLOAT,
    "dJ_dT": FLOAT,
    "solve_time_median_s": FLOAT,
    "solve_time_min_s": FLOAT,
    "solve_time_max_s": FLOAT,
    "repeats": INT,
    "multistart": INT,
    **_SEARCH,
    "start_costs": LIST,
    "kept_start": TEXT,
    "branch_changed": BOOL,
    "toe_min_m": FLOAT,
    "penetration_depth_m": FLOAT,
    "penetration_duration_s": FLOAT,
    "backward_error": TEXT,
    "cpu_steal": FLOAT,
    "start_success": LIST,
    "seed_improvements": LIST,
    "seed_checked": BOOL,
    "best_optimum_seed": INT,
    "best_optimum_starts": INT,
    **{
        f"screen_{k}": t
        for k, t in {
            "verdict": TEXT,
            "bound": FLOAT,
            "margin": FLOAT,
            "message": TEXT,
            "time_s": FLOAT,
            "iterations": INT,
        }.items()
    },
}

_CHECK = {"success": BOOL, "verified": BOOL, "status": TEXT, "message": TEXT, "cost": FLOAT, "t_final": FLOAT}

#: A ``min_control_bound`` case's columns (:attr:`studies.StudyResult.bounds`): the bound
#: ``u_max_min`` (rad/s), the analysis's record (``bound_*``, :class:`studies.feasibility.MinControlBound`;
#: ``bound_above_*`` and ``bound_below_*`` the energy solves at ``u_max_min (1 +- margin)``),
#: the min-max solution's figures and its starts.
BOUND = {
    "u_max_min": FLOAT,
    **{
        f"bound_{k}": t
        for k, t in {
            "success": BOOL,
            "bracketed": BOOL,
            "status": TEXT,
            "message": TEXT,
            "nodes": INT,
            "segments": INT,
            "formulation": TEXT,
            "control_overshoot": FLOAT,
            "margin": FLOAT,
            "time_s": FLOAT,
            "iterations": INT,
            "solve_time_s": FLOAT,
            "build_time_s": FLOAT,
        }.items()
    },
    **{
        f"bound_{side}_{k}": t
        for side in ("above", "below")
        for k, t in {"u_max": FLOAT, "start": TEXT, "starts": INT, "method": TEXT, **_CHECK}.items()
    },
    **SOLUTION,
    **_SEARCH,
    "start_costs": LIST,
}

#: A ``flight_time_window`` case's columns (:attr:`studies.StudyResult.windows`): the window
#: (s), the analysis's record (``window_*``, :class:`studies.feasibility.FlightTimeWindow`;
#: ``window_min_*``, ``window_max_*``, ``window_cap_*`` the solves behind each figure;
#: ``window_max_reason`` says why a missing ``T_max`` is missing; ``window_min_exact`` how
#: the exact minimum-time solve ended, ``window_min_arcs`` and ``window_max_arcs`` the arcs
#: of a minimum or maximum time solved on its arcs (:mod:`studies.feasibility.arcs`),
#: ``window_min_switch_times`` and ``window_max_switch_times`` the control switches of the
#: verified solutions behind ``T_min`` and ``T_max`` in s, comma-separated), and the minimum- and
#: maximum-time solutions' figures and searches (``min_*``, ``max_*``; their
#: ``start_t_finals`` in s). The ``*_cost`` columns are energies J (rad^2/s) of the
#: energy solves that confirm an extreme, NaN for a time-extremal solve (its flight
#: time is ``*_t_final``).
WINDOW = {
    "T_min": FLOAT,
    "T_max": FLOAT,
    "T_max_capped": BOOL,
    "feasible": BOOL,
    "window_T_cap": FLOAT,
    "window_T_lo": FLOAT,
    "window_nodes": INT,
    "window_segments": INT,
    "window_time_s": FLOAT,
    **{f"window_{w}_{k}": t for w in ("min", "max") for k, t in {**_CHECK, "attempts": INT}.items()},
    "window_min_source": TEXT,
    "window_min_candidate_t_final": FLOAT,
    "window_min_exact": TEXT,
    "window_min_switch_times": TEXT,
    "window_min_arcs": TEXT,
    "window_max_source": TEXT,
    "window_max_candidate_t_final": FLOAT,
    "window_max_reason": TEXT,
    "window_max_switch_times": TEXT,
    "window_max_arcs": TEXT,
    **{f"window_cap_{k}": t for k, t in {"T": FLOAT, **_CHECK}.items()},
    **{
        f"{w}_{k}": t
        for w in ("min", "max")
        for k, t in {**_CHECK, **SOLUTION, **_SEARCH, "start_t_finals": LIST}.items()
        if k != "message"
    },
}

#: A ``robustness`` case's columns (one block of samples, :mod:`studies.robustness`): the
#: plan's solution, the block (``samples`` of them from ``sample_start``), the controllers'
#: labels and how each chose its final weight (``qf_sources``), and the times (s) of the
#: plan, the trackers and the compiled runs (wall, and the runs' CPU time: on a shared
#: machine the one that says what an idle one would take). The samples themselves are the case's arrays
#: (:func:`studies.robustness.samples`).
ROBUST = {
    **SOLUTION,
    "samples": INT,
    "sample_start": INT,
    "block": INT,
    "controllers": LIST,
    "qf_sources": LIST,
    "plan_solve_time_s": FLOAT,
    "tracker_time_s": FLOAT,
    "rollout_time_s": FLOAT,
    "rollout_cpu_s": FLOAT,
}

#: Each kind's own columns, and the :class:`studies.StudyResult` attribute of its view.
KIND_COLUMNS = {"solve": SOLVE, "min_control_bound": BOUND, "flight_time_window": WINDOW, "robustness": ROBUST}
VIEWS = {"solve": "solves", "min_control_bound": "bounds", "flight_time_window": "windows", "robustness": "robustness"}


def outcome(row: Mapping) -> str:
    """What became of a case (one of :data:`OUTCOMES`): ``verified``; ``infeasible``
    (the solver's verdict, :attr:`methods.Outcome.INFEASIBLE` of its status, a case the
    min-max screen decided, or a window without a feasible flight time); ``not verified``
    (another verdict: not converged, or converged but failing the verification);
    ``timeout`` (the case's limit, or the solver's: :attr:`methods.Outcome.TIME_LIMIT`);
    ``error`` (an exception, a dead worker: the code failed, not the problem)."""
    status = str(row.get("status") or "")
    if is_true(row.get("verified")):
        return "verified"
    if status == "error":
        return "error"
    if status == "timeout" or outcome_of(status) is Outcome.TIME_LIMIT:
        return "timeout"
    if status in (NO_FLIGHT_TIME, SCREENED_STATUS) or outcome_of(status) is Outcome.INFEASIBLE:
        return "infeasible"
    return "not verified"


def is_missing(v: object) -> bool:
    """None, NaN or pandas' NA."""
    return v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v))


def is_true(v: object) -> bool:
    """A stored flag: a missing one (None, NaN, NA) is False; bool(nan) alone would be True."""
    return not is_missing(v) and bool(v)


def flag(column: pd.Series) -> pd.Series:
    """A ``boolean`` column as plain bools, missing as False (a mask to index with)."""
    return column.fillna(False).astype(bool)
