"""Machine-readable tables beside the reports: one CSV row per case, with declared columns.

Each report writes ``DIR/NAME_cases.csv`` (``methods_cases.csv`` for the method
comparison, ``paper_cases.csv`` for the paper study), so that its numbers can be read
by a program instead of from the PDF. The columns and their dtypes are declared here,
once; a column the study never produced is written empty (NaN), never left out.

Dtypes: ``str`` text, ``float`` (NaN where unknown), ``Int64`` (an integer or empty),
``bool`` (``True``/``False``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from studies.records import is_missing

__all__ = ["METHODS_CASES", "PAPER_CASES", "cases_frame", "write_cases"]

#: ``methods_cases.csv``: the comparison's cases, timing and robustness cases alike.
METHODS_CASES = {
    "scenario": "str",  # the scenario's label (T, P0, u_max)
    "group": "str",
    "case": "str",
    "method": "str",  # registry name
    "label": "str",  # method and mesh as the report names them
    "mesh": "str",  # "fixed" or "adaptive"
    "integrator": "str",  # multiple shooting's integrator, else empty
    "nodes": "Int64",  # per segment (fixed meshes); the final mesh's total (adaptive)
    "segments": "Int64",  # mesh segments (adaptive: of the final mesh)
    "total_nodes": "Int64",  # nodes over all segments (the final mesh's, adaptive)
    "cost": "float",  # J, rad^2/s
    "cost_error": "float",  # |J - J_ref| / max(1, |J_ref|) against the scenario's reference
    "is_reference": "bool",
    "success": "bool",  # the solver converged
    "verified": "bool",  # independent re-integration within tolerance
    "status": "str",
    "iterations": "Int64",  # solver iterations (adaptive: over all mesh iterations)
    "build_time_s": "float",  # s; 0 where a built NLP was reused
    "solve_time_median_s": "float",
    "solve_time_min_s": "float",
    "verify_time_s": "float",  # s, the re-integration check
    "repeats": "Int64",  # timed solves
    "cpu_steal": "float",  # share of CPU time stolen by the hypervisor during the repeats
    "multistart": "Int64",  # perturbed starts (robustness cases; 0 for timing cases)
    "starts_success_rate": "float",  # of the perturbed starts: share converged
    "starts_verified_rate": "float",  # of the perturbed starts: share verified
}

#: ``paper_cases.csv``: every case of the paper study with its key fields.
PAPER_CASES = {
    "group": "str",
    "case": "str",
    "kind": "str",  # solve, min_control_bound or flight_time_window
    "method": "str",
    "T": "float",  # s (NaN: free)
    "P0": "float",  # kg m^2/s
    "u_max": "float",  # rad/s (inf: unbounded)
    "success": "bool",
    "verified": "bool",
    "status": "str",
    "cost": "float",  # J, rad^2/s (solve cases)
    "t_final": "float",  # s
    "u_max_min": "float",  # rad/s, the smallest feasible bound (min_control_bound cases)
    "T_min": "float",  # s, the shortest feasible flight (flight_time_window cases)
    "T_max": "float",  # s, the longest feasible flight, up to T_cap
    "distinct_optima": "Int64",
    "branch_changed": "bool",
    "iterations": "Int64",
    "build_time_s": "float",
    "solve_time_s": "float",
    "verify_time_s": "float",
    "wall_time_s": "float",  # s, the whole case
    "error": "str",  # the first line of an exception, else empty
}

_EMPTY = {"str": "", "float": np.nan, "Int64": pd.NA, "bool": False}


def _as(values: pd.Series, dtype: str) -> pd.Series:
    if dtype == "str":
        return values.map(lambda v: "" if is_missing(v) else str(v).strip().splitlines()[0] if str(v).strip() else "")
    if dtype == "bool":
        return values.map(lambda v: False if is_missing(v) else bool(v)).astype(bool)
    numbers = pd.to_numeric(values, errors="coerce")
    if dtype == "Int64":
        return numbers.round().astype("Int64")
    return numbers.astype(float)


def cases_frame(df: pd.DataFrame, schema: dict) -> pd.DataFrame:
    """``df``'s rows with exactly the ``schema``'s columns, in its order and dtypes
    (a missing column filled as empty)."""
    out = pd.DataFrame(index=df.index)
    for name, dtype in schema.items():
        col = df[name] if name in df else pd.Series(_EMPTY[dtype], index=df.index, dtype=object)
        out[name] = _as(col, dtype)
    return out.reset_index(drop=True)


def write_cases(df: pd.DataFrame, schema: dict, path: Path) -> Path:
    """Write :func:`cases_frame` of ``df`` to ``path`` as CSV (no index)."""
    cases_frame(df, schema).to_csv(path, index=False)
    return Path(path)
