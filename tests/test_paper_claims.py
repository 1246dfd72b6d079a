"""The paper report's claim rules on synthetic rows: each rule gives "reproduced", "not
reproduced" and (where the rule has it) "not comparable" on rows built to have that
property; one rule read under two readings gives each reading's verdict; scoped verdicts
name where they hold."""

import types

import numpy as np
import pandas as pd
import pytest

import hopmodel
from reports.paper import claims as C
from reports.paper import claims_cost, claims_flight, claims_seed, claims_window
from reports.paper.data import turning_points
from reports.paper.judging import scope_runs
from reports.paper.readings import Reading, full_readings, readings
from reports.paper.study import Study
from studies.tables import Tables

SEED = hopmodel.paper_scenario("seed")
DECLARED = {
    "p0-as-printed": {"P0_sign": -1.0, "stand_in": {}},
    "absolute-angles": {"angles": "absolute"},
    "unbounded": {"u_max": float("inf")},
}
MODEL = Reading(frozenset())
PRINTED = Reading(frozenset({"p0"}), P0_sign=-1.0)
ABSOLUTE = Reading(frozenset({"angles"}), absolute=True)
UNBOUNDED = Reading(frozenset({"bound"}), u_max=float("inf"))


def _study(groups: dict, trajs: dict | None = None, readings_=None):
    """A stand-in for studies.StudyResult: ``groups`` maps a group id to row dicts (each
    with at least ``case``; scenario fields default to the seed's)."""
    rows, gobjs = [], []
    for gid, rs in groups.items():
        cases = []
        for r in rs:
            sc = SEED.replace(**{k: r[k] for k in ("T", "P0", "u_max", "vx0") if k in r})
            row = {
                "group": gid,
                "kind": "solve",
                "T": sc.T,
                "P0": sc.P0,
                "u_max": sc.u_max,
                "status": "ok",
                "success": r.get("verified", True),
                **r,
            }
            rows.append(row)
            cases.append(types.SimpleNamespace(case_id=r["case"], scenario=sc.as_dict()))
        gobjs.append(types.SimpleNamespace(id=gid, cases=cases))
    trajs = trajs or {}
    study = types.SimpleNamespace(groups=gobjs, readings=readings_ or {}, name="synthetic")
    tables = Tables(rows)  # rows as the store holds them, read as studies.StudyResult reads them
    result = types.SimpleNamespace(
        table=tables.table,
        solves=tables.solves,
        bounds=tables.bounds,
        windows=tables.windows,
        robustness=tables.robustness,
        study=study,
        arrays=lambda cid: trajs[cid] if cid in trajs else None,
    )
    return Study(result)


def _verdict(judge, st, rd=MODEL):
    return judge(st, rd)[1]


# --------------------------------------------------------------------------- readings


def test_reading_keys_are_the_documented_combinations():
    keys = [r.key for r in full_readings(DECLARED)]
    assert keys == [
        "model",
        "p0-as-printed",
        "absolute-angles",
        "unbounded",
        "p0-as-printed+absolute-angles",
        "p0-as-printed+unbounded",
        "absolute-angles+unbounded",
        "p0-as-printed+absolute-angles+unbounded",
    ]
    # A claim is judged under the readings of what affects it only.
    assert [r.key for r in readings(DECLARED, ("bound",))] == ["model", "unbounded"]
    assert [r.key for r in readings({}, ("p0", "bound"))] == ["model"]


# --------------------------------------------------------------------------- Fig. 5 (claims 7, 8)


def _fig5(P0s, Tmax, capped=None):
    capped = capped or [False] * len(P0s)
    return {
        "fig5": [
            {
                "case": f"w{i}",
                "kind": "flight_time_window",
                "P0": p,
                "verified": True,
                "feasible": True,
                "T_min": 0.3,
                "T_max": t,
                "T_max_capped": c,
                "window_T_cap": 10.0,
            }
            for i, (p, t, c) in enumerate(zip(P0s, Tmax, capped))
        ]
    }


def test_fig5_falls():
    p = [-0.02, -0.01, 0.0, 0.01, 0.02]
    falling = _study(_fig5(p, [9.0, 7.0, 5.0, 3.0, 1.0]))
    assert _verdict(claims_window._judge_fig5_falls, falling) == C.REPRODUCED
    # The same rows read with the printed sign: the paper's P0 >= 0 is the rising side.
    assert _verdict(claims_window._judge_fig5_falls, falling, PRINTED) == C.NOT_REPRODUCED
    assert _verdict(claims_window._judge_fig5_falls, _study({"seed": [{"case": "s"}]})) == C.NOT_EVALUATED


def test_fig5_exponential():
    p = [0.0, 0.0025, 0.005, 0.0075, 0.01]
    assert (
        _verdict(claims_window._judge_fig5_exp, _study(_fig5(p, list(5 * np.exp(-60 * np.array(p)))))) == C.REPRODUCED
    )
    assert _verdict(claims_window._judge_fig5_exp, _study(_fig5(p, [1.0, 2.0, 3.0, 4.0, 5.0]))) == C.NOT_REPRODUCED
    capped = _study(_fig5(p, [10.0, 10.0, 4.0, 3.0, 2.0], [True, True, False, False, False]))
    assert _verdict(claims_window._judge_fig5_exp, capped) == C.NOT_COMPARABLE


def test_fig5_claims_judge_only_usable_points():
    nan = float("nan")
    p = [0.0, 0.01, 0.02, 0.03, 0.04]
    # Missing T_max values are not a rise: judged on the two usable points, scoped to them.
    holes = _study(_fig5(p, [5.0, nan, 3.0, nan, nan]))
    value, verdict, scope = claims_window._judge_fig5_falls(holes, MODEL)
    assert verdict == C.REPRODUCED and "2 usable point(s) of 5" in value and "3 without" in value and scope
    # Only missing values: nothing to judge (claim 7), and no fit text with NaN (claim 8).
    gone = _study(_fig5(p, [5.0] + [nan] * 4))
    assert _verdict(claims_window._judge_fig5_falls, gone) == C.NOT_EVALUATED
    value, verdict, _ = claims_window._judge_fig5_exp(gone, MODEL)
    assert verdict == C.NOT_EVALUATED and "nan" not in value.lower()
    # Only capped values (claim 8's rule): a lower bound is no value to compare.
    caps = _study(_fig5(p[:2], [10.0, 10.0], [True, True]))
    value, verdict, _ = claims_window._judge_fig5_falls(caps, MODEL)
    assert verdict == C.NOT_COMPARABLE and "0 usable point(s) of 2" in value
    # A capped value after a shorter uncapped one is a rise all the same.
    rise = _study(_fig5(p[:3], [3.0, 2.0, 10.0], [False, False, True]))
    assert _verdict(claims_window._judge_fig5_falls, rise) == C.NOT_REPRODUCED
    # Claim 8's reference fit skips the missing values (no "exp(nan P0)").
    mixed = _study(_fig5(p + [0.05, 0.06], [10.0, 4.0, nan, 3.0, 2.5, 2.0, 1.5], [True] + [False] * 6))
    value, verdict, _ = claims_window._judge_fig5_exp(mixed, MODEL)
    assert verdict == C.NOT_COMPARABLE and "nan" not in value.lower() and "on the 5 uncapped points" in value


# --------------------------------------------------------------------------- Fig. 6 (claims 10, 11)


def _fig6(P0s, J, T=0.5, u_max=float("inf")):
    return [
        {"case": f"f6-{T}-{u_max}-{i}", "P0": p, "T": T, "u_max": u_max, "verified": True, "cost": j}
        for i, (p, j) in enumerate(zip(P0s, J))
    ]


def test_fig6_line_and_minimum_under_both_signs():
    p = np.linspace(-0.04, 0.04, 9)
    v_shape = _study({"fig6": _fig6(p, 100 + 1000 * np.abs(p))})
    for judge in (claims_cost._judge_fig6_line, claims_cost._judge_fig6_zero):
        assert _verdict(judge, v_shape, UNBOUNDED) == C.REPRODUCED
    # Rising to one side only: reproduced with the model's sign, not with the printed one.
    rising = _study({"fig6": _fig6(p, 100 + 1000 * p)})
    assert _verdict(claims_cost._judge_fig6_line, rising, UNBOUNDED) == C.REPRODUCED
    both = Reading(frozenset({"p0", "bound"}), P0_sign=-1.0, u_max=float("inf"))
    assert _verdict(claims_cost._judge_fig6_line, rising, both) == C.NOT_REPRODUCED
    assert _verdict(claims_cost._judge_fig6_zero, rising, both) == C.NOT_REPRODUCED
    # The model reading reads the bounded series, which this study does not have.
    assert _verdict(claims_cost._judge_fig6_line, rising, MODEL) == C.NOT_EVALUATED


def test_fig6_scoped_to_the_series_where_it_holds():
    p = np.linspace(0.0, 0.04, 5)
    st = _study({"fig6": _fig6(p, 100 + 1000 * p, T=0.5) + _fig6(p, 100 - 1000 * p, T=1.0)})
    value, verdict, scope = claims_cost._judge_fig6_line(st, UNBOUNDED)
    assert verdict == C.REPRODUCED and scope == "on T = 0.5 s; not on T = 1 s"


# --------------------------------------------------------------------------- Fig. 7 and P0 = 0 (claims 9, 12)


def _fig7(Ts, J, u_max, verified=None):
    verified = verified or [True] * len(Ts)
    return [
        {
            "case": f"f7-{u_max}-{t}",
            "P0": 0.0,
            "T": t,
            "u_max": u_max,
            "verified": v,
            "cost": j,
            "status": "ok" if v else "Infeasible_Problem_Detected",
        }
        for t, j, v in zip(Ts, J, verified)
    ]


def test_fig7_falls_sharply():
    T = np.array([0.1, 0.2, 0.5, 1.0, 2.0])
    assert (
        _verdict(claims_cost._judge_fig7, _study({"fig7": _fig7(T, 120 / T, float("inf"))}), UNBOUNDED) == C.REPRODUCED
    )
    assert (
        _verdict(claims_cost._judge_fig7, _study({"fig7": _fig7(T, 10 * T, float("inf"))}), UNBOUNDED)
        == C.NOT_REPRODUCED
    )
    # Falling, but evenly: not sharply below 0.5 s.
    assert (
        _verdict(claims_cost._judge_fig7, _study({"fig7": _fig7(T, 100 - 10 * T, float("inf"))}), UNBOUNDED)
        == C.NOT_REPRODUCED
    )
    # Only long flights verify at the bound: reproduced, scoped to them.
    st = _study({"fig7": _fig7(T, 120 / T, 6.0, [False, False, False, True, True])})
    value, verdict, scope = claims_cost._judge_fig7(st, MODEL)
    assert verdict == C.REPRODUCED and scope.startswith("for T >= 1 s")


def test_arbitrary_flight_time():
    T = [0.1, 0.5, 2.0]
    st = _study({"fig7": _fig7(T, [1, 1, 1], float("inf")) + _fig7(T, [1, 1, 1], 6.0, [False, True, True])})
    assert _verdict(claims_cost._judge_arbitrary, st, UNBOUNDED) == C.REPRODUCED
    assert _verdict(claims_cost._judge_arbitrary, st, MODEL) == C.NOT_REPRODUCED


# --------------------------------------------------------------------------- Figs. 8-9, ballistics (13-15)


def _toe_traj(h):
    t = np.linspace(0.0, 0.1, len(h))
    return {"t_dense": t, "toe_dense": np.asarray(h)}


def test_toe_strike():
    row = {
        "case": "f8",
        "T": 0.1,
        "P0": 0.0,
        "u_max": float("inf"),
        "verified": True,
        "toe_clearance": False,
        "toe_min_m": -0.001,
    }
    t = np.linspace(0.0, 0.1, 201)
    dips = _study({"fig8": [row]}, {"f8": _toe_traj(-0.01 * np.sin(np.pi * t / 0.02) * (t < 0.02) + 5 * t * (0.1 - t))})
    assert _verdict(claims_flight._strike, dips, UNBOUNDED) == C.REPRODUCED
    clear = _study({"fig8": [row]}, {"f8": _toe_traj(5 * t * (0.1 - t))})
    assert _verdict(claims_flight._strike, clear, UNBOUNDED) == C.NOT_REPRODUCED
    infeasible = _study({"fig7": _fig7([0.1], [1.0], 6.0, [False])})
    assert _verdict(claims_flight._strike, infeasible, MODEL) == C.NOT_REPRODUCED
    assert _verdict(claims_flight._strike, infeasible, UNBOUNDED) == C.NOT_EVALUATED


def test_vy0_scoped_at_its_minimum():
    """vy0 = lift / T + g T / 2 falls, then rises: reproduced for T >= sqrt(2 lift / g) only."""
    st = _study({"fig8": [{"case": f"f8-{T}", "T": T, "P0": 0.0, "verified": True} for T in (0.1, 0.2, 1.0)]})
    value, verdict, scope = claims_flight._judge_vy0(st, MODEL)
    lift = claims_flight._lift(SEED)
    T_star = np.sqrt(2 * lift / SEED.params.g)
    assert verdict == C.REPRODUCED and scope.startswith("for T >= ")
    assert float(scope.split(">= ")[1].split()[0]) == pytest.approx(T_star, abs=2e-3)
    # Above the minimum only: reproduced without a scope.
    st = _study({"fig8": [{"case": f"f8-{T}", "T": T, "P0": 0.0, "verified": True} for T in (0.2, 1.0)]})
    assert claims_flight._judge_vy0(st, MODEL)[1:] == (C.REPRODUCED, "")
    st = _study({"fig8": [{"case": f"f8-{T}", "T": T, "P0": 0.0, "verified": True} for T in (0.05, 0.12)]})
    assert claims_flight._judge_vy0(st, MODEL)[1] == C.NOT_REPRODUCED


def test_height_and_distance():
    fig8 = [{"case": f"f8-{T}", "T": T, "P0": 0.0, "verified": True} for T in (0.1, 1.0)]
    assert claims_flight._judge_height(_study({"seed": [{"case": "s"}], "fig8": fig8}), MODEL)[1:] == (C.REPRODUCED, "")
    # Flying backwards, the horizontal distance shrinks as the flight lengthens.
    backwards = _study({"seed": [{"case": "s", "vx0": -1.0}], "fig8": fig8})
    assert claims_flight._judge_height(backwards, MODEL)[1] == C.NOT_REPRODUCED


def test_ballistics_match_the_model():
    T = np.array([0.1, 0.5, 2.0])
    vy, rise, dist = claims_flight._ballistics(SEED, T)
    assert vy == pytest.approx([hopmodel.vy0(SEED, t) for t in T], rel=1e-12)
    for t, r, d in zip(T, rise, dist):
        G = hopmodel.com_trajectory(SEED, np.linspace(0.0, t, 20001), t)
        assert r == pytest.approx(G[:, 1].max() - G[0, 1], abs=1e-8)
        assert d == pytest.approx(G[-1, 0] - G[0, 0], rel=1e-12)


def test_scope_runs():
    x = np.arange(6.0)
    assert scope_runs(x, [True] * 5) == (C.REPRODUCED, "")
    assert scope_runs(x, [False] * 5) == (C.NOT_REPRODUCED, "")
    assert scope_runs(x, [False, False, True, True, True]) == (C.REPRODUCED, "for T >= 2 s")
    assert scope_runs(x, [True, True, False, False, False]) == (C.REPRODUCED, "for T <= 2 s")


# --------------------------------------------------------------------------- Figs. 2-4 on the variants (2-6)


def _variant_traj(th12, th23, th1=None, u=None):
    n = len(th12)
    th1 = np.full(n, np.radians(-5.0)) if th1 is None else th1
    x = np.column_stack([th1, th12, th23])
    return {
        "t_dense": np.linspace(0.0, 0.5, n),
        "x_dense": x,
        "t": np.linspace(0.0, 0.5, 5),
        "u": np.zeros((5, 2)) if u is None else u,
    }


def _variants(traj, u_max=15.0):
    return _study(
        {
            "seed": [{"case": "s", "verified": False}],
            "variants": [
                {"case": "v", "u_max": u_max, "verified": True, "method": "lgl", "options": '{"nodes": 5}', "cost": 1.0}
            ],
        },
        {"v": traj},
    )


def test_turning_points():
    s = np.sin(np.linspace(0.0, np.pi, 101)) * 50
    assert [k for _, k in turning_points(s)] == ["max"]
    assert [k for _, k in turning_points(-s)] == ["min"]
    assert turning_points(np.linspace(0, 10, 50)) == []
    assert [k for _, k in turning_points(np.sin(np.linspace(0, 3 * np.pi, 301)) * 50)] == ["max", "min", "max"]


def test_rise_fall_and_ranges_under_both_angle_readings():
    s = np.sin(np.linspace(0.0, np.pi, 101))
    # th23 falls to a minimum; with th12 constant, th3 = th1 - th12 - th23 then rises to a maximum.
    traj = _variant_traj(np.full(101, np.radians(-25.0)), np.radians(-18.0 - 150.0 * s))
    st = _variants(traj)
    assert _verdict(claims_seed._judge_rise_fall, st, MODEL) == C.NOT_REPRODUCED
    assert _verdict(claims_seed._judge_rise_fall, st, ABSOLUTE) == C.REPRODUCED
    # Ankle 150 deg wide, hip 0, body 0: the largest range, and within 10 % of 157 deg.
    assert _verdict(claims_seed._judge_largest, st, MODEL) == C.REPRODUCED
    assert _verdict(claims_seed._judge_width, st, MODEL) == C.REPRODUCED
    wide_hip = _variants(_variant_traj(np.radians(-25.0 - 200.0 * s), np.radians(-18.0 - 30.0 * s)))
    assert _verdict(claims_seed._judge_largest, wide_hip, MODEL) == C.NOT_REPRODUCED
    assert _verdict(claims_seed._judge_width, wide_hip, MODEL) == C.NOT_REPRODUCED


def test_body_range_and_saturation():
    s = np.sin(np.linspace(0.0, np.pi, 101))
    body = np.radians(5.0 - 21.0 * s)  # from 5 down to -16 deg
    at_bound = np.array([[15.0, 0.0], [15.0, 1.0], [3.0, 2.0], [0.0, 0.0], [1.0, 0.0]])
    st = _variants(_variant_traj(np.zeros(101), np.zeros(101), th1=body, u=at_bound))
    assert _verdict(claims_seed._judge_body, st) == C.REPRODUCED
    assert _verdict(claims_seed._judge_saturation, st) == C.REPRODUCED
    st = _variants(_variant_traj(np.zeros(101), np.zeros(101), th1=body / 3, u=at_bound / 2))
    assert _verdict(claims_seed._judge_body, st) == C.NOT_REPRODUCED
    assert _verdict(claims_seed._judge_saturation, st) == C.NOT_REPRODUCED


# --------------------------------------------------------------------------- the seed (1)


def test_seed_claim():
    assert _verdict(claims_seed._judge_seed, _study({"seed": [{"case": "s", "verified": True}]})) == C.REPRODUCED
    infeasible = {"seed": [{"case": "s", "verified": False, "status": "Infeasible_Problem_Detected"}]}
    assert _verdict(claims_seed._judge_seed, _study(infeasible)) == C.NOT_REPRODUCED
    # Under the printed sign the model-P0 seed is not the paper's seed, and no stand-in solves it.
    assert _verdict(claims_seed._judge_seed, _study(infeasible), PRINTED) == C.NOT_EVALUATED


def test_branch_changes_counted_where_known():
    from reports.paper.text import branch_text

    rows = pd.DataFrame(
        {
            "branch_changed": pd.array([True, False, None, True], dtype="boolean"),
            "distinct_optima": pd.array([2, 1, None, 3], dtype="Int64"),
        }
    )
    # A point without the flag was not solved (screened or failed): counted so, never "unknown";
    # more than one optimum is said only where a point has it.
    assert branch_text(rows, "Figure 6") == (
        "Figure 6: 2 of 3 solved points changed branch (1 not solved); 2 "
        "points with more than one verified optimum (up to 3)."
    )
    one = rows.assign(distinct_optima=pd.array([1, 1, None, 1], dtype="Int64"))
    assert "optim" not in branch_text(one, "Figure 6")
    # Rows with no branch at all (a window's, a bound's): nothing to say.
    assert branch_text(pd.DataFrame({"cost": [1.0]}), "Figure 7") == ""
    # The best-optimum pass's seeds, counted per kind (a point may be lowered by two).
    seeded = rows.assign(
        seed_checked=pd.array([True] * 4, dtype="boolean"),
        seed_improvements=[["seed-left", "seed-scaled"], [], ["seed-left"], []],
    )
    assert branch_text(seeded, "Figure 6").endswith(
        "2 of 4 points were lowered (2 by the left neighbour's optimum, 0 by the right neighbour's optimum, "
        "1 by the time-scaled partner's optimum; a point can be lowered by more than one)."
    )


def test_no_claim_text_prints_nan():
    # Missing T_max values and a fig6 series with an unverified point: every claim's text
    # says what is missing instead of formatting a NaN.
    nan = float("nan")
    groups = {
        **_fig5([0.0, 0.005, 0.01, 0.02], [nan, 4.0, nan, 2.0]),
        "fig6": _fig6([0.0, 0.01, 0.02], [100.0, nan, 140.0]),
    }
    groups["fig6"][1]["verified"] = False
    rows = C.evaluate(_study(groups))
    for r in rows:
        for k in ("claim", "rule", "value", "scope"):
            assert "nan" not in r[k].lower().replace("nanometre", ""), (r["id"], k, r[k])


def test_the_kinematic_bound_of_the_seed_and_the_rows_that_sit_on_it():
    """No flight is shorter than the furthest-turning joint at full rate: the seed's th12
    turns from -25 to -125 deg (docs/model.md), so at u_max = 6 rad/s the bound is
    100 deg / 6 rad/s = 0.2908882 s. The fig5 text names exactly the P0 whose T_min is it."""
    import math

    from reports.paper.figures_window import _kinematic_text, kinematic_min_time

    sc = hopmodel.paper_scenario("seed")
    row = {
        f"{end}_{j}_deg": math.degrees(v)
        for end, x in (("x0", sc.x0), ("xT", sc.xT))
        for j, v in zip(("th1", "th12", "th23"), x)
    }
    bound = math.radians(100.0) / 6.0
    assert kinematic_min_time(pd.Series({**row, "u_max": sc.u_max})) == pytest.approx(bound, rel=1e-12)
    rows = pd.DataFrame(
        [
            {**row, "u_max": 6.0, "_P0": p, "T_min": t}
            for p, t in ((0.13, 0.2985), (0.14, bound), (0.15, bound * (1 + 1e-9)))
        ]
    )
    text = _kinematic_text(rows, pd.Series([True, True, True]))
    assert "P0 = 0.14, 0.15 T_min is the kinematic bound 0.2908882 s" in text
    assert _kinematic_text(rows.iloc[:1], pd.Series([True])) == ""


def test_fig5_text_says_how_each_longest_flight_was_found():
    """Issue 25: a T_max solved on its arcs is named with its arcs; one confirmed by an
    energy flight below an unverified maximum time is called a lower bound, with its
    largest gap to that maximum."""
    import math

    from reports.paper.figures_window import _max_text

    rows = pd.DataFrame(
        {
            "_P0": [0.03, 0.04, 0.05],
            "T_max": [4.2999957, 1.7566857, 1.0359230],
            "window_max_source": ["energy", "maximum time", "maximum time"],
            "window_max_candidate_t_final": [4.3, math.nan, math.nan],
            "window_max_arcs": ["", "-+ | -0 | --", "-- | 0- | --"],
        }
    )
    text = _max_text(rows, pd.Series([True, True, True]))
    assert "below the cap at 3 P0 values, and is a verified maximum-time flight at 2 of them" in text
    assert "P0 = 0.04: -+ | -0 | --; P0 = 0.05: -- | 0- | --" in text
    assert "At P0 = 0.03 no maximum-time solve verified" in text and "lower bound" in text
    assert "at most 1e-06 (relative) below it" in text
    only = _max_text(rows.iloc[1:], pd.Series([True, True], index=rows.index[1:]))
    assert "lower bound" not in only and "nan" not in only
