"""The suite study (studies/suite.toml) and its report, in the quick mode CI runs.

Checks properties, not snapshots: a problem a method cannot express gets a row saying
so in the method's own words; a solved row is verified and within 1e-6 of the known
optimum; the CSV has one typed row per case; the performance profile follows Dolan and
More's definition on a table whose ratios are known.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from studies import StudyFileError
from studies.suite import load_suite
from studies.suite_runner import COLUMNS, OUTCOMES, run_suite

#: Slow: solves, subprocesses or studies (CI runs them; `pytest -m "not slow"` skips them).
pytestmark = pytest.mark.slow


def _write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


_MINIMAL = """
[study]
name = "mini"
[suite]
problems = [{problems}]
[methods.lgr]
coarse = {{ {options} }}
"""


def test_a_bad_suite_file_is_refused_naming_the_key(tmp_path):
    with pytest.raises(StudyFileError, match="suite.problems"):
        load_suite(_write(tmp_path, _MINIMAL.format(problems='"no-such-problem"', options="nodes = 10")))
    with pytest.raises(StudyFileError, match="methods.lgr.coarse"):
        load_suite(_write(tmp_path, _MINIMAL.format(problems='"smooth"', options="wobble = 1")))
    with pytest.raises(StudyFileError, match="suite.quick.problems"):
        load_suite(
            _write(
                tmp_path,
                _MINIMAL.format(problems='"smooth"', options="nodes = 10") + '[suite.quick]\nproblems = ["unstable"]\n',
            )
        )


def test_the_shipped_suite_covers_every_problem_and_method():
    import methods
    import problems

    s = load_suite("suite")
    assert set(s.problems) == set(problems.available())
    assert set(s.methods) == set(methods.available_methods())
    assert all(s.methods[m] for m in s.methods)


def test_a_user_problem_runs_from_module_function(tmp_path, monkeypatch):
    (tmp_path / "user_problem_mod.py").write_text(
        "import problems\nfrom problems.classic import double_integrator\n"
        "def make():\n    ocp, k = double_integrator(2.0)\n"
        "    return problems.Problem('di-T2', ocp, k.cost, 'J* = 12/T^3', 1e-12, ('lq',))\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    study = _write(tmp_path, _MINIMAL.format(problems='"user_problem_mod:make"', options="nodes = 10"))
    res = run_suite(study, store=tmp_path / "store", workers=1, quiet=True)
    (row,) = res.table.itertuples()
    assert row.outcome == "solved" and row.verified and row.gap < 1e-9
    assert row.optimum == pytest.approx(1.5, rel=1e-15)  # 12 / T^3


def test_the_performance_profile_follows_its_definition():
    from reports.suite import performance_ratios, profile

    # Two problems, two solvers: A solves p1 in 1 s and p2 in 4 s, B solves p1 in 2 s and
    # fails p2. Ratios: p1 (1, 2), p2 (1, inf); rho_A = 1 at tau = 1; rho_B = 0 until 2, then 1/2.
    rows = [
        ("p1", "a", 1.0, "solved"),
        ("p2", "a", 4.0, "solved"),
        ("p1", "b", 2.0, "solved"),
        ("p2", "b", 0.5, "failed"),
    ]
    t = pd.DataFrame(
        [{"problem": p, "method": m, "mesh": "fine", "guess": 0, "call_time_s": c, "outcome": o} for p, m, c, o in rows]
    )
    R = performance_ratios(t)
    assert R.loc["p1", "a fine"] == 1.0 and R.loc["p1", "b fine"] == 2.0 and math.isinf(R.loc["p2", "b fine"])
    assert list(profile(R["a fine"], [1.0], 2)) == [1.0]
    assert list(profile(R["b fine"], [1.5, 2.0, 1e9], 2)) == [0.0, 0.5, 0.5]


def test_a_recommendation_says_what_mesh_each_method_needs():
    from reports.suite import _needs

    # a solves p1 on its coarse mesh (20 nodes; fine, 80, is more than it needs) and p2 only
    # on the adaptive one (50): it needs 50, on p2. b solves nothing up to 100 nodes; c
    # cannot express the problems; d solves p1 (30 nodes) and not p2; e expresses only p1 and
    # solves it (40 nodes).
    rows = [
        ("p1", "a", "coarse", 20, "solved"),
        ("p1", "a", "fine", 80, "solved"),
        ("p2", "a", "coarse", 20, "not verified"),
        ("p2", "a", "adaptive", 50, "solved"),
        ("p1", "b", "fine", 100, "not verified"),
        ("p2", "b", "fine", 100, "failed"),
        ("p1", "c", "fine", None, "not expressible"),
        ("p2", "c", "fine", None, "not expressible"),
        ("p1", "d", "fine", 30, "solved"),
        ("p2", "d", "fine", 30, "verified, not optimal"),
        ("p1", "e", "fine", 40, "solved"),
        ("p2", "e", "fine", None, "not expressible"),
    ]
    own = pd.DataFrame(
        [{"problem": p, "method": m, "mesh": k, "guess": 0, "total_nodes": n, "outcome": o} for p, m, k, n, o in rows]
    ).astype({"total_nodes": "Int64"})
    text = _needs(own, ["p1", "p2"], 1e-6)
    assert "for 1e-06" in text
    assert "a needs 50 total nodes (adaptive, on p2);" in text
    assert "b solves none (up to 100 nodes tried)" in text
    assert "c cannot express them" in text
    assert "d needs 30 total nodes (fine) and solves 1 of 2;" in text
    assert "e needs 40 total nodes (fine) (expresses 1 of 2)." in text


def test_the_quick_suite_runs_and_its_report_renders(tmp_path, capfd):
    import json

    from hopstudy.report import build

    paths = build("suite", out=tmp_path / "out", store=tmp_path / "store", workers=2, quiet=True, quick=True)
    t = paths["result"].table
    # The solvers' own output (IPOPT banners, SciPy's OptimizeWarning from python-control's
    # SLSQP) goes into each row's counts by kind, not onto the terminal.
    printed = capfd.readouterr()
    assert "Warning" not in printed.out + printed.err and "Ipopt" not in printed.out + printed.err
    assert all(isinstance(json.loads(m), dict) for m in t["solver_messages"])
    assert len(t) == len(load_suite("suite").cases(quick=True))
    assert set(t["outcome"]) <= set(OUTCOMES)
    # The methods' own refusals, as rows.
    refused = t[t["outcome"] == "not expressible"]
    pairs = set(zip(refused["problem"], refused["method"]))
    assert {
        ("smooth-free-time", "python-control"),
        ("bryson-denham", "indirect"),
        ("min-time-two-phase", "indirect"),
        ("min-time-two-phase", "python-control"),
    } <= pairs
    assert refused[refused["problem"] == "min-time-two-phase"]["reason"].str.contains("multi-phase").all()
    assert refused["reason"].str.len().gt(0).all()
    # Solved means verified and within 1e-6 of the known optimum.
    solved = t[t["outcome"] == "solved"]
    assert len(solved) and solved["verified"].all() and (solved["gap"] <= 1e-6).all()
    # lgr solves the double integrator to rounding on every mesh (it is exact for a cubic).
    di = t[(t["problem"] == "double-integrator") & (t["method"] == "lgr")]
    assert (di["outcome"] == "solved").all() and (di["gap"] < 1e-12).all()
    # The CSV beside the report: one row a case, typed columns.
    csv = pd.read_csv(tmp_path / "out" / "suite_cases.csv")
    assert len(csv) == len(t) and list(csv.columns) == list(COLUMNS)
    for col in ("cost", "gap", "call_time_s", "optimum"):
        assert np.issubdtype(csv[col].dtype, np.floating), col
    assert csv["verified"].dtype == bool and csv["guess"].dtype == np.int64
    html = paths["html"].read_text()
    assert "performance_profile.png" in html and "quality_profile.png" in html
    assert paths["pdf"].stat().st_size > 10_000
