"""Building a case's stored row, in the schema of :mod:`studies.records`.

Its identity and head, and the fields of its solution or analysis."""

from __future__ import annotations

import json
import math
import platform
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from methods.solution_file import json_default

from .records import NO_FLIGHT_TIME

if TYPE_CHECKING:
    from methods import Solution

    from .feasibility import FlightTimeWindow, MinControlBound
    from .study import Case

__all__ = [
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


def head(case: Case, timeout_s: float) -> dict:
    """The fields of a case's row known before it runs: identity, method options (JSON
    text), scenario (postures and ``T_bounds`` as text, ``param_*``), sweep values,
    versions and the time limit."""
    return {
        "study": case.study,
        "group": case.group,
        "case": case.case_id,
        "kind": case.kind,
        "method": case.method,
        "options": json.dumps(case.options, sort_keys=True, default=json_default),
        **_scenario_fields(case.scenario),
        **{f"sweep_{k}": v for k, v in case.sweep.items()},
        **versions(),
        "error": "",
        "case_timeout_s": float(timeout_s),
    }


def identity(case: Case) -> dict:
    """The fields of a case's row that say which problem it is (its kind, method,
    options and scenario, as :func:`head` writes them): what a stored record must
    match to be taken for this case (:meth:`studies.store.Store.load`)."""
    return {
        "kind": case.kind,
        "method": case.method,
        "options": json.dumps(case.options, sort_keys=True, default=json_default),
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


def failed(case: Case, key: str, timeout_s: float, status: str, error: str, **extra: object) -> dict:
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


def solution_fields(sol: Solution, prefix: str = "") -> dict:
    """A :class:`methods.Solution`'s fields (:data:`~studies.records.SOLUTION`, with ``success``,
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
        last = history[-1]
        # A multi-phase solve's row holds one row per adaptive phase: the worst error,
        # and the nodes and segments of them all.
        rows = [r for r in last["phases"] if r is not None] if "phases" in last else [last]
        d.update(
            mesh_status=s.get("mesh_status"),
            mesh_iterations=len(history),
            mesh_max_error=max(r["max_error"] for r in rows),
            mesh_total_nodes=sum(r["total_nodes"] for r in rows),
            mesh_segments=sum(r["segments"] for r in rows),
        )
    return {prefix + k: val for k, val in d.items()}


def sensitivity_fields(sol: Solution) -> dict:
    """``dJ_dP0`` and ``dJ_dT`` of a solve's kept solution (:data:`~studies.records.SOLVE`): the partial
    derivatives of its optimum (:func:`methods.sensitivity`); NaN where the solution carries
    no multipliers or costate, or the final time is free."""
    from methods.sensitivity import T_FINAL, sensitivity

    try:
        d = sensitivity(sol)
    except ValueError:  # a method without multipliers (python-control): no sensitivities
        d = {}
    return {"dJ_dP0": d.get("P0", math.nan), "dJ_dT": d.get(T_FINAL, math.nan)}


def search_fields(searches: list[dict], value: str, distinct: Callable[[list], int]) -> dict:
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


def bound_fields(res: MinControlBound, distinct: Callable[[list], int]) -> dict:
    """The row of a ``min_control_bound`` case (:data:`~studies.records.BOUND`) from its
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


def window_fields(res: FlightTimeWindow, distinct: Callable[[list], int]) -> dict:
    """The row of a ``flight_time_window`` case (:data:`~studies.records.WINDOW`) from its
    :class:`studies.feasibility.FlightTimeWindow`."""
    d = res.as_dict()
    row = {k: d.pop(k) for k in ("T_min", "T_max", "T_max_capped", "feasible")}
    row.update({f"window_{k}": v for k, v in d.items() if k not in ("method", "u_max")})
    for which in ("min", "max"):
        sol = (res.solutions or {}).get(which)
        if sol is not None:
            row.update(solution_fields(sol, prefix=f"{which}_"))
            last = sol.ocp.phases[-1] if hasattr(sol.ocp, "phases") else sol.ocp  # a solve on arcs: phases
            if last is not None and last.running_cost is None:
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
