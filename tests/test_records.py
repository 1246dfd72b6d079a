"""The record schema (studies.records): the tidy table of a study and its views have the
documented dtypes (Int64 counts and integer options, boolean flags, float postures and
flight-time bounds, text as str), one row a case, each kind's results in its own view;
the runner stores no field the schema does not declare; the stored parquet files keep
the dtypes."""

import json
import textwrap

import pandas as pd
import pytest

from studies import records, run
from studies.records import BOUND, COMMON, OUTCOMES, SOLVE, WINDOW
from studies.tables import Tables

STUDY = """
[study]
name = "rec"
case_timeout_s = 120

[scenarios.s15]
base = "seed-umax15"
x0_deg = [-4, -21, -16]
T_bounds = [0.02, 5.0]

[scenarios.seed]
base = "seed"

[[group]]
id = "g"
scenario = "s15"
methods = [{ method = "lgl", nodes = 12, mesh = "fixed", mesh_tol = 1e-6 },
           { method = "trapezoid", nodes = 20, segments = 2 }]

[[group]]
id = "seed"
scenario = "seed"
methods = [{ method = "lgl", nodes = 12 }]
"""


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    d = tmp_path_factory.mktemp("records")
    p = d / "rec.toml"
    p.write_text(textwrap.dedent(STUDY))
    return run(p, workers=1, quiet=True)


def _dtypes(df, names):
    return {n: str(df[n].dtype) for n in names}


def test_table_is_one_row_a_case_with_the_documented_dtypes(result):
    t = result.table
    assert len(t) == 3 and t["case"].is_unique
    assert _dtypes(t, COMMON) == dict(COMMON)  # every common column, with its documented dtype
    # Method options as typed columns: the value the case gives, <NA> where it gives none.
    assert _dtypes(t, ["nodes", "segments", "mesh", "mesh_tol"]) == {
        "nodes": "Int64",
        "segments": "Int64",
        "mesh": "str",
        "mesh_tol": "float64",
    }
    by = t.set_index("case")
    assert by.loc["g/trapezoid[nodes=20][segments=2]", "segments"] == 2
    assert by["segments"].isna().sum() == 2
    assert by.loc["g/lgl[nodes=12][mesh=fixed][mesh_tol=1e-06]", "mesh_tol"] == 1e-6
    # The options' JSON text is the stored record's (the case's identity), not a column.
    assert "options" not in t
    stored = {r["case"]: r for r in result.tables.rows}
    assert json.loads(stored["g/trapezoid[nodes=20][segments=2]"]["options"]) == {"nodes": 20, "segments": 2}
    # The postures (deg) and flight-time bounds (s) as floats, one column a component.
    g = by.loc["g/trapezoid[nodes=20][segments=2]"]
    assert [g["x0_th1_deg"], g["x0_th12_deg"], g["x0_th23_deg"]] == [-4.0, -21.0, -16.0]
    assert [g["T_bounds_lo"], g["T_bounds_hi"]] == [0.02, 5.0]
    assert all(str(t[c].dtype) == "float64" for c in t if c.startswith("param_"))
    # No flag or count is left as object or float: object only for lists, and the table has none.
    assert "object" not in {str(d) for d in t.dtypes}
    assert set(t["outcome"]) <= set(OUTCOMES)
    # The seed at u_max = 6 rad/s is infeasible: a verdict, not an error.
    assert by.loc["seed/lgl[nodes=12]", "outcome"] == "infeasible"
    assert not by.loc["seed/lgl[nodes=12]", "verified"] and by.loc["seed/lgl[nodes=12]", "error"] == ""
    # Kind-specific results are not in the common table.
    for name in ("iterations", "u_max_min", "T_min", "window_T_cap", "min_cost"):
        assert name not in t


def test_views_hold_each_kind_with_its_own_columns(result):
    t, solves = result.table, result.solves
    assert list(solves["case"]) == list(t["case"])  # every case of this study is a solve
    assert list(solves.columns[: len(t.columns)]) == list(t.columns)
    assert _dtypes(solves, SOLVE) == dict(SOLVE)
    assert str(solves["iterations"].dtype) == "Int64" and solves["iterations"].notna().all()
    assert str(solves["branch_changed"].dtype) == "boolean"
    assert (solves["n_variables"] > 0).all() and (solves["repeats"] == 1).all()
    # The runner stores no field the schema does not declare.
    assert set(solves.columns) == set(t.columns) | set(SOLVE)
    for view, schema in ((result.bounds, BOUND), (result.windows, WINDOW)):
        assert view.empty and _dtypes(view, schema) == dict(schema)
    assert result.row("seed/lgl[nodes=12]")["iterations"] == solves["iterations"].iloc[2]


def test_stored_parquet_files_keep_the_dtypes(result):
    path = result.store.path
    table = pd.read_parquet(path / "table.parquet")
    solves = pd.read_parquet(path / "solves.parquet")
    assert _dtypes(table, ["nodes", "verified", "x0_th1_deg", "outcome"]) == {
        "nodes": "Int64",
        "verified": "boolean",
        "x0_th1_deg": "float64",
        "outcome": "str",
    }
    assert str(solves["iterations"].dtype) == "Int64" and len(solves) == 3
    assert (path / "bounds.parquet").is_file() and (path / "windows.parquet").is_file()


def _stored(kind, case, **fields):
    """A row as the store holds it (the encodings of studies.records)."""
    return {
        "case": case,
        "group": case.split("/")[0],
        "kind": kind,
        "method": "lgl",
        "key": case,
        "options": json.dumps({"nodes": 10}),
        "x0_deg": "-5,-25,-18",
        "xT_deg": "-5,-125,-35",
        "T_bounds": "0.01,10",
        "T": 0.5,
        "P0": 0.02,
        "u_max": 6.0,
        "status": "Solve_Succeeded",
        "success": True,
        "verified": True,
        "cost": 1.0,
        **fields,
    }


def test_views_split_stored_rows_by_kind_and_fill_missing_fields():
    rows = [
        _stored("solve", "s/a", iterations=12, branch_changed=False),
        _stored("min_control_bound", "b/a", u_max_min=13.46, bound_bracketed=True, iterations=30),
        _stored(
            "flight_time_window",
            "w/a",
            T_min=0.88,
            T_max=10.0,
            T_max_capped=True,
            feasible=True,
            cost=float("nan"),
            window_T_cap=10.0,
            min_iterations=200,
        ),
        _stored(
            "flight_time_window",
            "w/b",
            success=False,
            verified=False,
            status=records.NO_FLIGHT_TIME,
            T_min=None,
            T_max=None,
            T_max_capped=False,
            feasible=False,
        ),
    ]
    t = Tables(rows)
    assert list(t.table["case"]) == ["s/a", "b/a", "w/a", "w/b"]
    assert list(t.solves["case"]) == ["s/a"] and list(t.bounds["case"]) == ["b/a"]
    assert list(t.windows["case"]) == ["w/a", "w/b"]
    assert t.bounds["u_max_min"].iloc[0] == 13.46 and t.bounds["bound_bracketed"].iloc[0]
    assert t.windows["T_max_capped"].tolist() == [True, False]
    assert str(t.windows["min_iterations"].dtype) == "Int64" and t.windows["min_iterations"].tolist()[0] == 200
    # A declared field a row lacks is there, missing, with its dtype.
    assert t.bounds["bound_below_verified"].isna().all() and str(t.bounds["bound_below_verified"].dtype) == "boolean"
    assert t.windows["T_min"].isna().tolist() == [False, True]
    assert list(t.table["outcome"]) == ["verified", "verified", "verified", "infeasible"]


def test_a_record_writes_numpy_options_as_json_booleans_and_numbers(result):
    """The stored options go through the one JSON default of records
    (methods.solution_file.json_default): np.bool_ is true, not the text "True"."""
    import dataclasses

    import numpy as np

    from studies.record_fields import head, identity

    case = dataclasses.replace(result.study.cases[0], options={"flag": np.bool_(True), "n": np.int64(3)})
    for row in (identity(case), head(case, 60.0)):
        assert json.loads(row["options"]) == {"flag": True, "n": 3}


def test_list_options_stay_in_the_stored_row_and_declared_floats_stay_floats():
    rows = [
        _stored("solve", "s/a", options=json.dumps({"nodes": [4, 6], "segments": [0.0, 0.4, 1.0]})),
        _stored("solve", "s/b", options=json.dumps({"nodes": 8, "verify_tol": 1})),
    ]
    tables = Tables(rows)
    t = tables.table
    assert str(t["nodes"].dtype) == "Int64" and t["nodes"].isna().tolist() == [True, False]
    assert json.loads(tables.rows[0]["options"])["nodes"] == [4, 6] and "options" not in t
    assert "segments" not in t  # no case gives a count: the breakpoints are in the stored `options`
    assert str(t["verify_tol"].dtype) == "float64"  # a tolerance, though written as 1


@pytest.mark.parametrize(
    "status, verified, expected",
    [
        ("Solve_Succeeded", True, "verified"),
        ("Infeasible_Problem_Detected", False, "infeasible"),
        (records.NO_FLIGHT_TIME, False, "infeasible"),
        ("Solve_Succeeded", False, "not verified"),
        ("Maximum_Iterations_Exceeded", False, "not verified"),
        ("timeout", False, "timeout"),
        ("Maximum_WallTime_Exceeded", False, "timeout"),
        ("Maximum_CpuTime_Exceeded", False, "timeout"),  # the solver's limit, read as its Outcome
        ("error", False, "error"),
    ],
)
def test_outcomes_count_verdicts_apart_from_errors(status, verified, expected):
    assert records.outcome({"status": status, "verified": verified}) == expected
