"""The case record: what a study stores for each case, and the tidy tables read back from it.

This module is the one owner of the record's schema. The runner builds every stored row
with the writers here (:func:`head`, :func:`solution_fields`, :func:`search_fields`,
:func:`bound_fields`, :func:`window_fields`, :func:`failed`); the reports and
:class:`studies.StudyResult` read rows only through :class:`Tables`.

A stored row (``cases/KEY.json``) is one flat JSON object. Its encodings:

- ``options``: the method options as JSON text (sorted keys), exactly as the case gives
  them (lists, ``ipopt`` tables and all);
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

import json
import math
import platform
from numbers import Integral, Real

import numpy as np
import pandas as pd

from methods.outcome import Outcome, outcome_of

from .screen import SCREENED_STATUS

__all__ = [
    "Tables",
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
    "versions",
    "head",
    "identity",
    "failed",
    "solution_fields",
    "search_fields",
    "bound_fields",
    "window_fields",
    "sensitivity_fields",
]

FLOAT, INT, BOOL, TEXT, LIST = "float64", "Int64", "boolean", "str", "object"

#: The names of the hopper's state components (model.md), for the posture columns.
STATE_NAMES = ("th1", "th12", "th23")

#: Statuses that mean "ran out of time" (the case's own limit, or IPOPT's wall-time limit).
TIMEOUT_STATUSES = ("timeout", "Maximum_WallTime_Exceeded")

#: Status of a flight-time window without any feasible flight time.
NO_FLIGHT_TIME = "no feasible flight time"

#: What became of a case (:func:`outcome`), in the order the progress lines count them.
#: An infeasible or unverified case is a verdict about the problem; an error or a
#: timeout is a case that did not reach one.
OUTCOMES = ("verified", "infeasible", "not verified", "timeout", "error")

# ------------------------------------------------------------------------- the schema

#: Columns of every case, in :attr:`Tables.table` and at the head of every view. Beside
#: these: ``param_NAME`` (float64, the model parameters), ``sweep_NAME`` (the case's
#: sweep values, dtype from the values) and one column per method option the study's
#: cases set (:meth:`Tables.table`).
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
    "options": TEXT,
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
#: The per-start record of a search (:func:`search_fields`): labels, values (costs, or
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
        for k, t in {"u_max": FLOAT, "start": TEXT, "starts": INT, **_CHECK}.items()
    },
    **SOLUTION,
    **_SEARCH,
    "start_costs": LIST,
}

#: A ``flight_time_window`` case's columns (:attr:`studies.StudyResult.windows`): the window
#: (s), the analysis's record (``window_*``, :class:`studies.feasibility.FlightTimeWindow`;
#: ``window_min_*``, ``window_max_*``, ``window_cap_*`` the solves behind each figure;
#: ``window_max_reason`` says why a missing ``T_max`` is missing; ``window_min_exact`` how
#: the exact minimum-time solve ended, ``window_min_switch_times`` the switches of a
#: minimum-time ``T_min`` in s, comma-separated), and the minimum- and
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
    "window_max_source": TEXT,
    "window_max_candidate_t_final": FLOAT,
    "window_max_reason": TEXT,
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

#: Families of columns with a name per member: prefix -> dtype.
_FAMILIES = {"param_": FLOAT, "drift_": FLOAT, "min_drift_": FLOAT, "max_drift_": FLOAT}

#: Encoded fields of the stored row, decoded into the common columns above.
_ENCODED = ("x0_deg", "xT_deg", "T_bounds")


# ------------------------------------------------------------------------- writing


def versions() -> dict:
    """Software versions recorded with every row."""
    import casadi
    import scipy

    import methods

    return {
        "hopstudy": methods.__version__,
        "casadi": casadi.__version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "python": platform.python_version(),
    }


def head(case, timeout_s: float) -> dict:
    """The fields of a case's row known before it runs: identity, method options (JSON
    text), scenario (postures and ``T_bounds`` as text, ``param_*``), sweep values,
    versions and the time limit."""
    return {
        "study": case.study,
        "group": case.group,
        "case": case.case_id,
        "kind": case.kind,
        "method": case.method,
        "options": json.dumps(case.options, sort_keys=True, default=str),
        **_scenario_fields(case.scenario),
        **{f"sweep_{k}": v for k, v in case.sweep.items()},
        **versions(),
        "error": "",
        "case_timeout_s": float(timeout_s),
    }


def identity(case) -> dict:
    """The fields of a case's row that say which problem it is (its kind, method,
    options and scenario, as :func:`head` writes them): what a stored record must
    match to be taken for this case (:meth:`studies.store.Store.load`)."""
    return {
        "kind": case.kind,
        "method": case.method,
        "options": json.dumps(case.options, sort_keys=True, default=str),
        **_scenario_fields(case.scenario),
    }


def _scenario_fields(d: dict) -> dict:
    out = {}
    for k, v in d.items():
        if k == "params":
            out.update({f"param_{pk}": pv for pk, pv in v.items()})
        elif isinstance(v, (list, tuple)):
            out[k] = ",".join(f"{x:g}" for x in v)
        else:
            out[k] = v
    return out


def failed(case, key: str, timeout_s: float, status: str, error: str, **extra) -> dict:
    """The row of a case that ended without a result (``status`` ``"error"`` or ``"timeout"``)."""
    return {
        **head(case, timeout_s),
        "key": key,
        "success": False,
        "verified": False,
        "status": status,
        "cost": math.nan,
        "error": error,
        **extra,
    }


def solution_fields(sol, prefix: str = "") -> dict:
    """A :class:`methods.Solution`'s fields (:data:`SOLUTION`, with ``success``,
    ``status``, ``verified`` and ``cost``), each name prefixed with ``prefix``."""
    v, s = sol.verification, sol.stats
    d = {
        "success": bool(sol.success),
        "status": sol.status,
        "verified": bool(sol.verified),
        "cost": float(sol.cost),
        "t_final": float(sol.t_final),
        "solve_time_s": s.get("solve_time_s"),
        "build_time_s": s.get("build_time_s"),
        "verify_time_s": s.get("verify_time_s"),
        "solver_time_s": s.get("solver_time_s"),
        "iterations": s.get("iterations"),
        "n_variables": s.get("n_variables"),
        "n_constraints": s.get("n_constraints"),
    }
    if v is not None:
        d.update({k: v2 for k, v2 in v.as_dict().items() if k not in ("tol", "deviation_tol", "passed")})
        d["verification_message"] = d.pop("message")
    history = s.get("mesh_history")
    if history:  # an adaptive mesh: where it ended and why
        d.update(
            mesh_status=s.get("mesh_status"),
            mesh_iterations=len(history),
            mesh_max_error=history[-1]["max_error"],
            mesh_total_nodes=history[-1]["total_nodes"],
            mesh_segments=history[-1]["segments"],
        )
    return {prefix + k: val for k, val in d.items()}


def sensitivity_fields(sol) -> dict:
    """``dJ_dP0`` and ``dJ_dT`` of a solve's kept solution (:data:`SOLVE`): the partial
    derivatives of its optimum (:func:`methods.sensitivity`); NaN where the solution carries
    no multipliers or costate, or the final time is free."""
    from methods.sensitivity import T_FINAL, sensitivity

    try:
        d = sensitivity(sol)
    except ValueError:  # a method without multipliers (python-control): no sensitivities
        d = {}
    return {"dJ_dP0": d.get("P0", math.nan), "dJ_dT": d.get(T_FINAL, math.nan)}


def search_fields(searches, value: str, distinct) -> dict:
    """Per start of an analysis's search: its label, its ``value`` (``"cost"``: the bound
    in rad/s, or ``"t_final"``: the flight time in s; NaN for a skipped start) and
    whether it verified; and ``distinct(values)``, the number of distinct verified values."""
    vals = [r.get(value) if r.get(value) is not None else math.nan for r in searches]
    ok = [bool(r.get("verified")) for r in searches]
    return {
        "start_labels": [r["start"] for r in searches],
        "start_costs" if value == "cost" else "start_t_finals": vals,
        "start_verified": ok,
        "distinct_optima": distinct([v for v, g in zip(vals, ok) if g]),
    }


def bound_fields(res, distinct) -> dict:
    """The row of a ``min_control_bound`` case (:data:`BOUND`) from its
    :class:`studies.feasibility.MinControlBound`."""
    d = res.as_dict()
    # The scenario's own u_max is a column already; the analysis's result is the bound.
    row = {"u_max_min": d.pop("u_max"), **{f"bound_{k}": v for k, v in d.items() if k != "method"}}
    if res.solution is not None:
        row.update(solution_fields(res.solution))
    row.update(
        success=bool(res.success),
        verified=bool(res.success),
        status=res.status,
        **search_fields(res.searches, "cost", distinct),
    )
    return row


def window_fields(res, distinct) -> dict:
    """The row of a ``flight_time_window`` case (:data:`WINDOW`) from its
    :class:`studies.feasibility.FlightTimeWindow`."""
    d = res.as_dict()
    row = {k: d.pop(k) for k in ("T_min", "T_max", "T_max_capped", "feasible")}
    row.update({f"window_{k}": v for k, v in d.items() if k not in ("method", "u_max")})
    for which in ("min", "max"):
        sol = (res.solutions or {}).get(which)
        if sol is not None:
            row.update(solution_fields(sol, prefix=f"{which}_"))
            if sol.ocp is not None and sol.ocp.running_cost is None:
                # A minimum- or maximum-time solve: its objective is the flight time (+-T,
                # in t_final), not an energy; the cost columns hold energies (rad^2/s) only.
                row.update({f"{which}_{k}": math.nan for k in ("cost", "cost_reintegrated", "cost_error")})
                if row.get(f"window_{which}_source") != "energy":
                    row[f"window_{which}_cost"] = math.nan
        row.update({f"{which}_{k}": v for k, v in search_fields(res.searches[which], "t_final", distinct).items()})
    row.update(
        success=bool(res.feasible), verified=bool(res.feasible), status="feasible" if res.feasible else NO_FLIGHT_TIME
    )
    return row


def outcome(row) -> str:
    """What became of a case (one of :data:`OUTCOMES`): ``verified``; ``infeasible``
    (the solver's verdict, :attr:`methods.Outcome.INFEASIBLE` of its status, a case the
    min-max screen decided, or a window without a feasible flight time); ``not verified``
    (another verdict: not converged, or converged but failing the verification);
    ``timeout``; ``error`` (an exception, a dead worker: the code failed, not the problem)."""
    status = str(row.get("status") or "")
    if is_true(row.get("verified")):
        return "verified"
    if status == "error":
        return "error"
    if status in TIMEOUT_STATUSES:
        return "timeout"
    if status in (NO_FLIGHT_TIME, SCREENED_STATUS) or outcome_of(status) is Outcome.INFEASIBLE:
        return "infeasible"
    return "not verified"


# ------------------------------------------------------------------------- reading


def is_missing(v) -> bool:
    """None, NaN or pandas' NA."""
    return v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v))


def is_true(v) -> bool:
    """A stored flag: a missing one (None, NaN, NA) is False; bool(nan) alone would be True."""
    return not is_missing(v) and bool(v)


def flag(column: pd.Series) -> pd.Series:
    """A ``boolean`` column as plain bools, missing as False (a mask to index with)."""
    return column.fillna(False).astype(bool)


def _infer(values) -> str:
    """The dtype of a column outside the schema, from its values."""
    present = [v for v in values if not is_missing(v)]
    if present and all(isinstance(v, (bool, np.bool_)) for v in present):
        return BOOL
    if present and all(isinstance(v, (Integral, np.integer)) and not isinstance(v, (bool, np.bool_)) for v in present):
        return INT
    if all(isinstance(v, (Real, np.floating, np.integer)) and not isinstance(v, (bool, np.bool_)) for v in present):
        return FLOAT
    if all(isinstance(v, str) for v in present):
        return TEXT
    return LIST


def _column(values, dtype: str, index) -> pd.Series:
    values = list(values)
    if dtype == FLOAT:
        return pd.Series([math.nan if is_missing(v) else _float(v) for v in values], index=index, dtype=FLOAT)
    if dtype == INT:
        return pd.Series(
            pd.array([None if is_missing(v) or not _integral(v) else int(v) for v in values], dtype=INT), index=index
        )
    if dtype == BOOL:
        return pd.Series(pd.array([None if is_missing(v) else bool(v) for v in values], dtype=BOOL), index=index)
    if dtype == TEXT:
        return pd.Series([None if is_missing(v) else str(v) for v in values], index=index, dtype=TEXT)
    return pd.Series([None if is_missing(v) else v for v in values], index=index, dtype=LIST)


def _float(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _integral(v) -> bool:
    return isinstance(v, (Integral, np.integer)) or (isinstance(v, (float, np.floating)) and float(v).is_integer())


def _split(text, n: int) -> list[float]:
    """``"a,b,c"`` (or a list) as ``n`` floats; NaN for a missing or malformed value."""
    if isinstance(text, str):
        parts = text.split(",")
    elif isinstance(text, (list, tuple)):
        parts = list(text)
    else:
        parts = []
    out = [_float(p) for p in parts]
    return out if len(out) == n else [math.nan] * n


def _decoded(row: dict) -> dict:
    """The stored row with its encoded fields as the common columns (:data:`COMMON`) and its outcome."""
    d = {**row, "outcome": outcome(row)}
    for p in ("x0", "xT"):
        d.update(zip((f"{p}_{s}_deg" for s in STATE_NAMES), _split(row.get(f"{p}_deg"), 3)))
    d["T_bounds_lo"], d["T_bounds_hi"] = _split(row.get("T_bounds"), 2)
    return d


def parse_options(text) -> dict:
    try:
        value = json.loads(text) if isinstance(text, str) else {}
    except ValueError:
        return {}
    return value if isinstance(value, dict) else {}


def _option_dtype(name: str, methods_used, values) -> str:
    """An option column's dtype: from its values, a float where a method declares a float
    (``mesh_tol = 1`` in a study file is still a tolerance)."""
    dtype = _infer(values)
    if dtype == INT:
        import methods

        for m in methods_used:
            try:
                spec = methods.get_method(m).options.get(name)
            except ValueError:  # an unknown method: its values decide
                continue
            if spec is None:
                continue
            kinds = spec.kind if isinstance(spec.kind, tuple) else (spec.kind,)
            if float in kinds and int not in kinds:
                return FLOAT
    return dtype


def _scalar(v) -> bool:
    return isinstance(v, (str, bool, Integral, Real))


class Tables:
    """The tidy tables of a list of stored rows (one a case, in study order).

    Parameters
    ----------
    rows : list of dict
        Stored rows (:mod:`studies.store`), as the runner wrote them.

    Attributes
    ----------
    table : pandas.DataFrame
        One row a case, the columns every case has: :data:`COMMON`, ``param_*``,
        ``sweep_*``, and a typed column for each method option some case sets (``nodes``
        ``Int64``, ``segments`` ``Int64``, ``mesh`` ``str``, ``mesh_tol`` ``float64``, ...:
        the value the case gives, ``<NA>`` where it gives none, so the method's default,
        or gives a list; ``options`` keeps the exact JSON).
    solves, bounds, windows, robustness : pandas.DataFrame
        The cases of each kind: the columns of :attr:`table` followed by the kind's own
        (:data:`SOLVE`, :data:`BOUND`, :data:`WINDOW`, :data:`ROBUST`).
    """

    def __init__(self, rows):
        self.rows = [dict(r) for r in rows]
        self.table = self._common()
        self.solves = self.view("solve")
        self.bounds = self.view("min_control_bound")
        self.windows = self.view("flight_time_window")
        self.robustness = self.view("robustness")

    def _common(self) -> pd.DataFrame:
        rows = self.rows
        index = pd.RangeIndex(len(rows))
        decoded = [_decoded(r) for r in rows]
        cols = {name: _column([d.get(name) for d in decoded], dtype, index) for name, dtype in COMMON.items()}
        for name in self._names(lambda n: n.startswith(("param_", "sweep_"))):
            values = [r.get(name) for r in rows]
            cols[name] = _column(values, FLOAT if name.startswith("param_") else _infer(values), index)
        options = self._option_columns(index)
        cols.update(options)
        # The typed options beside their JSON, the parameters and sweep values after the scenario.
        order = list(COMMON)
        at = order.index("options") + 1
        order[at:at] = list(options)
        at = order.index("T_bounds_hi") + 1
        order[at:at] = [n for n in cols if n.startswith(("param_", "sweep_"))]
        return pd.DataFrame({name: cols[name] for name in order}, index=index)

    def _names(self, keep) -> list[str]:
        """The row fields that pass ``keep``, in order of first appearance."""
        return [n for n in dict.fromkeys(k for r in self.rows for k in r) if keep(n)]

    def _option_columns(self, index) -> dict:
        opts = [parse_options(r.get("options")) for r in self.rows]
        names = [n for n in dict.fromkeys(k for o in opts for k, v in o.items() if _scalar(v)) if n not in COMMON]
        used = list(dict.fromkeys(str(r.get("method")) for r in self.rows))
        out = {}
        for name in names:
            values = [o.get(name) if _scalar(o.get(name)) else None for o in opts]
            out[name] = _column(values, _option_dtype(name, used, values), index)
        return out

    def view(self, kind: str) -> pd.DataFrame:
        """The cases of ``kind``: :attr:`table`'s columns, then the kind's own (its
        schema's, then any others its rows carry, dtype from their values)."""
        if kind not in KIND_COLUMNS:
            raise ValueError(f"`kind` must be one of {sorted(KIND_COLUMNS)}, got {kind!r}")
        schema = KIND_COLUMNS[kind]
        mine = [i for i, r in enumerate(self.rows) if r.get("kind", "solve") == kind]
        common = self.table.iloc[mine].reset_index(drop=True)
        rows = [self.rows[i] for i in mine]
        index = common.index
        own = {name: _column([r.get(name) for r in rows], dtype, index) for name, dtype in schema.items()}
        taken = set(common.columns) | set(schema) | set(_ENCODED) | {"traj_sha256", "record_sha256"}
        for name in dict.fromkeys(k for r in rows for k in r):
            if name not in taken and not name.startswith(("param_", "sweep_")):
                values = [r.get(name) for r in rows]
                own[name] = _column(values, self._family(name) or _infer(values), index)
        return pd.concat([common, pd.DataFrame(own, index=index)], axis=1)

    @staticmethod
    def _family(name: str) -> str | None:
        return next((t for p, t in _FAMILIES.items() if name.startswith(p)), None)
