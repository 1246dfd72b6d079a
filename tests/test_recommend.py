"""The recommendation logic, the case tables' schema and the CPU-steal reading, on
synthetic data: the fastest verified case within each target is chosen, an
unverified case never is, ties are broken the documented way."""

import math

import numpy as np
import pandas as pd
import pytest

from reports.cases import METHODS_CASES, cases_frame
from reports.recommend import TARGETS, call_time, rates, recommend
from studies.machine import cpu_times, steal_fraction


def _rows(*cases):
    cols = ["label", "err", "verified", "t_med", "verify_time_s", "is_reference", "verified_rate", "success_rate"]
    return pd.DataFrame([dict(zip(cols, c)) for c in cases])


def _pick(choice, which="fastest"):
    r = getattr(choice, which)
    return None if r is None else r["label"]


def test_fastest_verified_within_each_target():
    rows = _rows(
        # label, err, verified, t_med, verify, ref, verified_rate, success_rate
        ("coarse", 5e-5, True, 0.01, 0.01, False, np.nan, np.nan),
        ("medium", 5e-7, True, 0.05, 0.01, False, np.nan, np.nan),
        ("fine", 5e-9, True, 0.50, 0.01, False, np.nan, np.nan),
        ("too-loose", 1e-3, True, 0.001, 0.0, False, np.nan, np.nan),
    )
    got = recommend(rows, TARGETS)
    assert [c.target for c in got] == list(TARGETS)
    assert [_pick(c) for c in got] == ["coarse", "medium", "fine"]
    assert [c.candidates for c in got] == [3, 2, 1]


def test_unverified_and_reference_are_never_recommended():
    rows = _rows(
        ("fast-but-unverified", 1e-10, False, 0.001, 0.001, False, 1.0, 1.0),
        ("the-reference", 0.0, True, 0.0001, 0.0, True, 1.0, 1.0),
        ("slow-verified", 1e-7, True, 1.0, 0.1, False, np.nan, np.nan),
    )
    got = recommend(rows, (1e-6, 1e-8))
    assert _pick(got[0]) == "slow-verified"
    assert got[1].fastest is None and got[1].robust is None and got[1].candidates == 0
    # The only verified candidate has no robustness data: no robust choice.
    assert got[0].robust is None


def test_time_includes_verification_and_ties_go_to_accuracy_then_label():
    rows = _rows(
        ("b-solver-fast", 1e-7, True, 0.01, 0.10, False, np.nan, np.nan),  # 0.11 s in all
        ("c-tie-less-accurate", 5e-7, True, 0.05, 0.01, False, np.nan, np.nan),  # 0.06 s
        ("z-tie-more-accurate", 2e-7, True, 0.05, 0.01, False, np.nan, np.nan),  # 0.06 s
        ("a-tie-same", 2e-7, True, 0.05, 0.01, False, np.nan, np.nan),  # 0.06 s
    )
    assert call_time(rows).round(9).tolist() == [0.11, 0.06, 0.06, 0.06]
    assert _pick(recommend(rows, (1e-6,))[0]) == "a-tie-same"
    # Reordering the rows does not change the choice.
    assert _pick(recommend(rows.iloc[::-1], (1e-6,))[0]) == "a-tie-same"


def test_most_robust_is_the_highest_verified_share_then_the_fastest():
    rows = _rows(
        ("fast-fragile", 1e-7, True, 0.01, 0.0, False, 0.4, 1.0),
        ("slow-robust", 1e-7, True, 0.50, 0.0, False, 1.0, 1.0),
        ("faster-robust", 1e-7, True, 0.20, 0.0, False, 1.0, 1.0),
        ("converges-less", 1e-7, True, 0.10, 0.0, False, 1.0, 0.8),
        ("robust-unverified", 1e-9, False, 0.01, 0.0, False, 1.0, 1.0),
    )
    (c,) = recommend(rows, (1e-6,))
    assert _pick(c) == "fast-fragile"
    assert _pick(c, "robust") == "faster-robust"


def test_start_rates_count_the_perturbed_starts_only():
    labels = ["forward", "random-1", "random-2", "random-3", "random-4"]
    assert rates(labels, [True, True, False, True, True], [True, True, False, False, True]) == (0.75, 0.5, 4)
    assert rates(labels + ["backward"], [False] * 6, [True] * 6) == (0.0, 1.0, 4)
    s, v, n = rates(["forward"], [True], [True])
    assert n == 0 and math.isnan(s) and math.isnan(v)
    # A store written before start_success existed: the verified share only.
    s, v, n = rates(labels, None, [True, True, True, False, False])
    assert math.isnan(s) and v == 0.5 and n == 4


def test_cases_frame_has_the_schema_columns_and_dtypes():
    df = pd.DataFrame(
        {
            "method": ["lgl", "trapezoid"],
            "nodes": [10.0, np.nan],
            "verified": [True, None],
            "cost": ["132.5", None],
            "status": ["Solve_Succeeded\nmore", np.nan],
        }
    )
    out = cases_frame(df, METHODS_CASES)
    assert list(out.columns) == list(METHODS_CASES)
    assert len(out) == 2
    assert str(out["nodes"].dtype) == "Int64" and out["nodes"].isna().tolist() == [False, True]
    assert out["verified"].dtype == bool and out["verified"].tolist() == [True, False]
    assert out["cost"].dtype == float and out["cost"].iloc[0] == 132.5 and np.isnan(out["cost"].iloc[1])
    assert out["status"].tolist() == ["Solve_Succeeded", ""]
    assert out["build_time_s"].isna().all() and (out["label"] == "").all()


def test_steal_fraction_from_proc_stat(tmp_path):
    p = tmp_path / "stat"
    # user nice system idle iowait irq softirq steal guest guest_nice
    p.write_text("cpu  100 0 50 800 10 0 0 40 7 0\ncpu0 1 2 3\n")
    before = cpu_times(p)
    assert before == (40, 1000)
    p.write_text("cpu  150 0 60 860 10 0 0 60 9 0\n")
    after = cpu_times(p)
    assert after == (60, 1140)
    assert steal_fraction(before, after) == pytest.approx(20 / 140)
    assert cpu_times(tmp_path / "missing") is None
    assert math.isnan(steal_fraction(None, after)) and math.isnan(steal_fraction(after, after))


def test_timing_section_warns_on_steal_and_few_repeats(tmp_path):
    from reports import engineering
    from reports.comparison_data import ScenarioCases

    rows = pd.DataFrame(
        {
            "method": ["lgl", "lgr"],
            "kind": ["lgl", "lgr"],
            "label": ["lgl p", "lgr h4"],
            "mesh": ["fixed", "fixed"],
            "nodes": [40.0, 10.0],
            "segments": [1.0, 4.0],
            "total_nodes": [40.0, 40.0],
            "build_time_s": [0.2, 0.3],
            "t_med": [0.05, 0.04],
            "repeats": [5, 3],
            "cpu_steal": [engineering.STEAL_WARN / 2, 2 * engineering.STEAL_WARN],
        }
    )
    sc = ScenarioCases("T=0.5 s", "s", rows, None, "none")
    sec = engineering.timing_section([sc], {"lgl": "C0", "lgr": "C1"}, {"lgl": "o", "lgr": "s"}, tmp_path)
    (steal,) = [w for w in sec.warnings if "CPU steal above" in w]
    assert "lgr h4 at 10 nodes x 4 segments (10.0 %)" in steal and "lgl p" not in steal
    assert any("fewer than 5 repeats" in w for w in sec.warnings)
    # Build longer than the solve in both cases; the figure is drawn.
    assert any("in 2 of 2 built cases" in p for p in sec.paragraphs)
    assert sec.figures and sec.figures[0].path.is_file()
