"""Study files, the runner and the store: validation before any work, equal results
serially, on a process pool and on Dask, kill-and-resume, continuation, failures as
results."""

import os
import re
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from studies import StudyFileError, load_study, run

SMALL = """
[study]
name = "small"
case_timeout_s = 120

[scenarios.s15]
base = "seed-umax15"

[[group]]
id = "p0"
scenario = "s15"
sweep = {{ P0 = [0.015, 0.02, 0.025] }}
methods = [{{ method = "lgl", nodes = 16 }}, {{ method = "lgr", nodes = 16 }}]
continuation = {continuation}
"""

COMPARED = ["case", "success", "status", "verified", "cost", "t_final", "iterations"]


def write(tmp_path, text, name="study.toml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    d = tmp_path_factory.mktemp("serial")
    p = write(d, SMALL.format(continuation="true"))
    return run(p, workers=1, quiet=True)


def test_serial_run_table_and_trajectories(serial):
    t = serial.solves  # the solve cases with their solutions' figures
    assert len(t) == 6 and t["case"].is_unique
    assert serial.ran == 6 and serial.skipped == 0
    for col in (
        "study",
        "case",
        "method",
        "nodes",  # the method options, as typed columns
        "P0",
        "T",
        "u_max",
        "success",
        "status",
        "verified",
        "cost",
        "terminal_error",
        "max_state_deviation",
        "cost_error",
        "drift_angular_momentum",
        "t_final",
        "solve_time_s",
        "build_time_s",
        "iterations",
        "n_variables",
        "n_constraints",
        "hopstudy",
        "casadi",
        "numpy",
        "scipy",
        "python",
    ):
        assert col in t.columns, col
    # Every case of this sweep is feasible at u_max = 15 and solved to the same
    # optimum by both methods; the saturated controls have kinks, so at 16 nodes
    # the two transcriptions agree to about 4e-3 only (measured).
    assert t["success"].all()
    for P0 in (0.015, 0.02, 0.025):
        c = t[t["P0"] == P0]["cost"].to_numpy()
        assert abs(c[0] - c[1]) / c[0] < 1e-2
    # Continuation from both ends: a case is re-solved from its right neighbour exactly
    # when that one verified (at 16 nodes none does: the saturated kinks); the kept
    # optimum is the best verified start.
    for _, chain in t.groupby("method"):
        rows = chain.sort_values("P0").to_dict("records")
        for r, right in zip(rows, rows[1:] + [None]):
            back = right is not None and right["verified"]
            assert list(r["start_labels"]) == (["forward", "backward"] if back else ["forward"])
            ok = [c for c, v in zip(r["start_costs"], r["start_verified"]) if v]
            assert r["cost"] == (min(ok) if ok else r["start_costs"][0])
            assert r["distinct_optima"] == len(ok[:1]) and not r["branch_changed"]
    tr = serial.arrays("p0/lgl[nodes=16]/P0=0.02")
    assert tr["x"].shape == (16, 3) and tr["x_dense"].shape[1] == 3
    assert abs(tr["toe_dense"][0]) < 1e-9  # toe on the ground at take-off
    assert (serial.store.path / "table.parquet").is_file()


def test_rerun_skips_finished_cases_and_force_redoes_them(serial):
    again = run(serial.study.path, workers=1, quiet=True)
    assert again.ran == 0 and again.skipped == 6
    assert np.allclose(again.table["cost"], serial.table["cost"])
    only = run(serial.study.path, workers=1, quiet=True, force=True, only="p0/lgr*/P0=0.02")
    assert only.ran == 1 and list(only.table["case"]) == ["p0/lgr[nodes=16]/P0=0.02"]


def test_continuation_reaches_the_cold_optimum(serial, tmp_path):
    cold = run(write(tmp_path, SMALL.format(continuation="false")), workers=1, quiet=True)
    a = serial.table.set_index("case")["cost"]
    b = cold.table.set_index("case")["cost"]
    assert np.allclose(a.loc[b.index], b, rtol=1e-6)
    # Continuation saved work somewhere along the chain.
    it_warm = serial.solves["iterations"].sum()
    it_cold = cold.solves["iterations"].sum()
    assert it_warm <= it_cold


def _same(t1, t2):
    a = t1.set_index("case").sort_index()[COMPARED[1:]]
    b = t2.set_index("case").sort_index()[COMPARED[1:]]
    assert list(a.index) == list(b.index)
    assert (a[["success", "status", "verified"]] == b[["success", "status", "verified"]]).all().all()
    assert np.allclose(a["cost"], b["cost"], rtol=1e-9)


def test_process_pool_equals_serial(serial, tmp_path):
    pooled = run(write(tmp_path, SMALL.format(continuation="true")), workers=2, quiet=True)
    _same(serial.solves, pooled.solves)


def test_dask_local_cluster_equals_serial(serial, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        res = run(write(tmp_path, SMALL.format(continuation="true")), scheduler=cluster.scheduler_address, quiet=True)
    _same(serial.solves, res.solves)


def test_infeasible_seed_is_a_result_not_an_error(tmp_path):
    p = write(
        tmp_path,
        """
        [study]
        name = "seed"
        [scenarios.seed]
        base = "seed"
        [[group]]
        id = "seed"
        scenario = "seed"
        methods = [{ method = "lgl", nodes = 20 }]
    """,
    )
    res = run(p, workers=1, quiet=True)
    row = res.table.iloc[0]
    assert not row["success"] and not row["verified"]
    assert row["status"] not in ("Solve_Succeeded", "error", "timeout")
    assert row["error"] == ""


def test_a_failing_case_does_not_stop_the_study(tmp_path):
    # max_iter = 1 cannot converge: that case fails, its neighbour still solves.
    p = write(
        tmp_path,
        """
        [study]
        name = "mixed"
        [scenarios.s15]
        base = "seed-umax15"
        [[group]]
        id = "g"
        scenario = "s15"
        sweep = { max_iter = [1, 500] }
        methods = [{ method = "lgl", nodes = 16 }]
        continuation = false
    """,
    )
    res = run(p, workers=1, quiet=True)
    t = res.table.set_index("case")
    assert t.loc["g/lgl[nodes=16]/max_iter=1", "status"] == "Maximum_Iterations_Exceeded"
    assert not t.loc["g/lgl[nodes=16]/max_iter=1", "verified"]
    assert t.loc["g/lgl[nodes=16]/max_iter=500", "success"]


def test_kill_and_resume_leaves_every_case_once(tmp_path):
    text = SMALL.format(continuation="true").replace('name = "small"', 'name = "killed"')
    p = write(tmp_path, text)
    store = tmp_path / "store"
    cmd = [sys.executable, "-m", "hopstudy", "run", str(p), "--workers", "1", "--store", str(store), "--quiet"]
    env = {**os.environ, "PYTHONPATH": os.getcwd()}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    cases = store / "killed" / "cases"
    deadline = time.time() + 240
    while time.time() < deadline and (not cases.is_dir() or len(list(cases.glob("*.json"))) < 2):
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    n_before = len(list(cases.glob("*.json")))
    assert 2 <= n_before < 6, "the run should have been killed mid-way"
    res = run(p, workers=1, quiet=True, store=store)
    assert res.skipped == n_before and res.ran == 6 - n_before
    assert len(res.table) == 6 and res.table["case"].is_unique
    assert len(list(cases.glob("*.json"))) == 6
    assert res.table["success"].all()
    assert not list(cases.glob(".*.tmp"))  # a killed write leaves no temporary behind the next run


BAD = [
    ("[study]\nname = 'x'\n[bogus]\n", "bogus"),
    ("[study]\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nmethods=[{method='lgl'}]\n", "study.name"),
    ("[study]\nname='x'\nfoo=1\n[scenarios.s]\n", "study.foo"),
    (
        "[study]\nname='x'\n[scenarios.s]\nbase='nope'\n[[group]]\nid='g'\nscenario='s'\nmethods=[{method='lgl'}]\n",
        "scenarios.s.base",
    ),
    (
        "[study]\nname='x'\n[scenarios.s]\nu_max='fast'\n[[group]]\nid='g'\nscenario='s'\nmethods=[{method='lgl'}]\n",
        "scenarios.s.u_max",
    ),
    (
        "[study]\nname='x'\n[scenarios.s]\nu_max=-1.0\n[[group]]\nid='g'\nscenario='s'\nmethods=[{method='lgl'}]\n",
        "u_max",
    ),
    ("[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nmethods=[{method='nope'}]\n", "nope"),
    (
        "[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nmethods=[{method='lgl', nodes='many'}]\n",
        "nodes",
    ),
    ("[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nmethods=[{method='lgl', bogus=1}]\n", "bogus"),
    (
        "[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nmethods=[{method='lgl'}]\nsweep={P0=[]}\n",
        "empty grid",
    ),
    (
        "[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nmethods=[{method='lgl'}]\n"
        "sweep={P0={start=0, stop=1, num=0}}\n",
        "num",
    ),
    (
        "[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nmethods=[{method='lgl'}]\nsweep={zz=[1]}\n",
        "sweep.zz",
    ),
    ("[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='t'\nmethods=[{method='lgl'}]\n", "scenario"),
    ("[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nmethods=[]\n", "methods"),
    (
        "[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nmethods=[{method='lgl'}]\nwhat=1\n",
        "group\\[0\\].what",
    ),
    (
        "[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nkind='fly'\nmethods=[{method='lgl'}]\n",
        "kind",
    ),
    (
        "[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nT_cap=3.0\nmethods=[{method='lgl'}]\n",
        "T_cap",
    ),
    (
        "[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nmultistart=-1\nmethods=[{method='lgl'}]\n",
        "multistart",
    ),
    ("[study\nname='x'\n", "not valid TOML"),
    (
        "[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nglobal_search=true\n"
        "methods=[{method='lgl'}]\n",
        "global_search",
    ),
    (
        "[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nkind='flight_time_window'\nscenario='s'\n"
        "global_search=-2\nmethods=[{method='lgl'}]\n",
        "global_search",
    ),
    (
        "[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nkind='min_control_bound'\nscenario='s'\n"
        "global_search='all'\nmethods=[{method='lgl'}]\n",
        "global_search",
    ),
    (
        "[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nkind='flight_time_window'\nscenario='s'\n"
        "exact_method='indirect'\nmethods=[{method='lgl'}]\n",
        "g\\].exact_method",
    ),
    (
        "[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nkind='flight_time_window'\nscenario='s'\n"
        "exact_method=3\nmethods=[{method='lgl'}]\n",
        "exact_method",
    ),
    (
        "[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nexact_method='lgr'\n"
        "methods=[{method='lgl'}]\n",
        "exact_method",
    ),
]


def test_a_window_group_names_its_exact_method_in_the_case_key(tmp_path):
    """``exact_method`` reaches the analysis and the store key: a window case computed
    with the exact solve is not reused for one without it."""
    from studies import load_study

    text = (
        "[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nkind='flight_time_window'\nscenario='s'\n"
        "methods=[{method='lgl'}]\n"
    )
    default = load_study(write(tmp_path, text)).cases[0]
    none = load_study(write(tmp_path, text.replace("methods=", "exact_method=false\nmethods="))).cases[0]
    assert default.kind_args["exact_method"] == "lgr" and none.kind_args["exact_method"] is None
    assert default.key("v") != none.key("v")


@pytest.mark.parametrize("text, key", BAD)
def test_malformed_study_files_are_rejected_before_any_case(tmp_path, text, key):
    p = write(tmp_path, text)
    with pytest.raises(StudyFileError, match=key) as e:
        run(p, workers=1, quiet=True)
    assert str(p) in str(e.value)
    assert not (tmp_path / "results").exists()


def test_missing_study_and_bad_arguments(tmp_path):
    with pytest.raises(StudyFileError, match="no such study"):
        load_study(tmp_path / "absent.toml")
    p = write(tmp_path, SMALL.format(continuation="true"))
    with pytest.raises(ValueError, match="`workers`"):
        run(p, workers=0)
    with pytest.raises(ValueError, match="`only`"):
        run(p, workers=1, only="nothing/*")
    with pytest.raises(ValueError, match="`scheduler`"):
        run(p, scheduler="localhost")


def test_builtin_studies_load_and_cover_the_paper():
    paper = load_study("paper")
    groups = {g.id: g for g in paper.groups}
    assert {"seed", "seed-bound", "seed-window", "variants", "variants-T1", "fig5", "fig6", "fig7", "fig8"} <= set(
        groups
    )
    assert len(groups["fig5"].cases) >= 31
    p0 = sorted({c.scenario["P0"] for c in groups["fig6"].cases})
    # Both signs of P0 alike, so that either reading of Eq. (4)'s sign has the paper's P0 >= 0.
    assert len(p0) >= 31 and p0[0] == pytest.approx(-0.2) and p0[-1] == pytest.approx(0.2)
    assert {c.scenario["u_max"] for c in groups["fig6"].cases} == {6.0, float("inf")}
    assert set(paper.readings) == {"p0-as-printed", "absolute-angles", "unbounded"}
    stand_in = paper.readings["p0-as-printed"]["stand_in"]
    seed_P0 = groups["seed"].cases[0].scenario["P0"]
    for gid, sub in stand_in.items():
        # A stand-in solves its group's problem at the model's -P0.
        assert {c.scenario["P0"] for c in groups[sub].cases} == {-seed_P0}, (gid, sub)
    methods = load_study("methods")
    from methods import available_methods

    assert {c.method for c in methods.cases} >= set(available_methods())
    # The mesh axis: every pseudospectral method on one polynomial, 2, 4 and 8 equal
    # segments and its adaptive mesh; the local schemes uniform and adaptive.
    for m in ("lgl", "lg", "lgr", "cgl"):
        meshes = {
            (c.options.get("segments", 1), c.options.get("mesh", "fixed")) for c in methods.cases if c.method == m
        }
        assert {(1, "fixed"), (2, "fixed"), (4, "fixed"), (8, "fixed")} <= meshes and any(
            kind == "adaptive" for _, kind in meshes
        ), m
    for m in ("trapezoid", "hermite-simpson"):
        assert {c.options.get("mesh", "fixed") for c in methods.cases if c.method == m} == {"fixed", "adaptive"}
    assert {c.options.get("integrator", "rk4") for c in methods.cases if c.method == "multiple-shooting"} == {
        "rk4",
        "cvodes",
    }
    # Timed cases repeat at least 5 times; every method is also run from perturbed starts.
    assert all(c.repeats >= 5 for c in methods.cases if c.multistart == 0)
    assert {c.method for c in methods.cases if c.multistart > 0} == {c.method for c in methods.cases}


@pytest.mark.parametrize(
    "readings, key",
    [
        ('[readings.sideways]\nangles = "absolute"', "readings.sideways"),
        ('[readings.absolute-angles]\nangles = "relative"', "readings.absolute-angles.angles"),
        ("[readings.unbounded]\nu_max = -1.0", "readings.unbounded.u_max"),
        ("[readings.p0-as-printed]\nP0_sign = 2.0", "readings.p0-as-printed.P0_sign"),
        ('[readings.p0-as-printed]\nstand_in = { g = "nowhere" }', "readings.p0-as-printed.stand_in.g"),
        ("[readings.p0-as-printed]\nsign = -1.0", "readings.p0-as-printed.sign"),
    ],
)
def test_bad_readings_are_rejected_naming_the_key(tmp_path, readings, key):
    p = tmp_path / "r.toml"
    p.write_text(
        "[study]\nname='r'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nmethods=[{method='lgl'}]\n"
        + readings
        + "\n"
    )
    with pytest.raises(ValueError, match=re.escape(f"`{key}`")):
        load_study(p)


def test_cli_run_reports_bad_study_with_exit_2(tmp_path, capsys):
    from hopstudy.cli import main

    p = write(tmp_path, BAD[0][0])
    assert main(["run", str(p), "--quiet"]) == 2
    assert "bogus" in capsys.readouterr().err


def test_the_same_problem_in_two_groups_is_solved_once(tmp_path):
    p = write(
        tmp_path,
        """
        [study]
        name = "dup"
        [scenarios.s15]
        base = "seed-umax15"
        [[group]]
        id = "a"
        scenario = "s15"
        methods = [{ method = "lgl", nodes = 16 }]
        [[group]]
        id = "b"
        scenario = "s15"
        sweep = { u_max = [15.0] }
        methods = [{ method = "lgl", nodes = 16 }]
    """,
    )
    res = run(p, workers=1, quiet=True)
    assert res.ran == 1
    assert list(res.table["case"]) == ["a/lgl[nodes=16]", "b/lgl[nodes=16]/u_max=15"]
    assert list(res.table["group"]) == ["a", "b"]
    assert res.table["cost"].iloc[0] == res.table["cost"].iloc[1]


def test_backward_pass_keeps_the_lower_optimum_the_forward_pass_missed(tmp_path):
    # Issue 11: continuation from one neighbour settles on higher local optima. Measured
    # at T = 1.5 s, unbounded rates, lgl on 2 x 20: continuing from P0 = 0 (J = 80.4)
    # reaches J = 29.3 at P0 = 0.02; P0 = 0.04 lands on another branch (J = 66.2), and
    # continuing back from it finds J = 10.47 at P0 = 0.02, verified. P0 = 0.06 does not
    # verify, so P0 = 0.04 is not re-solved from it.
    p = write(
        tmp_path,
        """
        [study]
        name = "branches"
        [scenarios.seed]
        base = "seed"
        [[group]]
        id = "b"
        scenario = "seed"
        set = { u_max = inf, T = 1.5 }
        sweep = { P0 = [0.0, 0.02, 0.04, 0.06] }
        methods = [{ method = "lgl", nodes = 20, segments = 2 }]
    """,
    )
    t = run(p, workers=1, quiet=True).solves.set_index("P0")
    row = t.loc[0.02]
    assert row["verified"] and row["branch_changed"] and row["kept_start"] == "backward"
    forward, backward = row["start_costs"]
    assert all(row["start_verified"]) and row["distinct_optima"] == 2
    assert row["cost"] == backward < 0.5 * forward
    assert not t.loc[0.06, "verified"]
    assert list(t.loc[0.04, "start_labels"]) == ["forward"]  # no second verdict after an unverified neighbour
    assert t["branch_changed"].sum() >= 1


def test_multistart_is_seeded_and_keeps_the_best_verified(tmp_path):
    p = write(
        tmp_path,
        """
        [study]
        name = "ms"
        [scenarios.s15]
        base = "seed-umax15"
        [[group]]
        id = "m"
        scenario = "s15"
        methods = [{ method = "lgl", nodes = 10, segments = 4, mesh = "adaptive", mesh_tol = 1e-7 }]
        multistart = 2
    """,
    )
    first = run(p, workers=1, quiet=True).solves.iloc[0]
    again = run(p, workers=1, quiet=True, force=True).solves.iloc[0]
    costs = list(first["start_costs"])
    assert len(costs) == 3 and list(again["start_costs"]) == costs  # reproducible starts
    assert list(first["start_labels"]) == ["forward", "random-1", "random-2"]
    assert first["distinct_optima"] >= 1
    assert first["verified"]
    verified_costs = [c for c, ok in zip(costs, first["start_verified"]) if ok]
    # The best verified, the forward start on a tie (within 1e-6, relative).
    assert first["cost"] in verified_costs and first["cost"] <= min(verified_costs) * (1 + 1e-6)


def test_a_case_past_its_time_limit_is_recorded_as_failed(tmp_path):
    p = write(
        tmp_path,
        """
        [study]
        name = "slow"
        case_timeout_s = 0.02
        [scenarios.s15]
        base = "seed-umax15"
        [[group]]
        id = "g"
        scenario = "s15"
        methods = [{ method = "lgl", nodes = 30 }]
    """,
    )
    row = run(p, workers=1, quiet=True).table.iloc[0]
    assert not row["verified"]
    # Whichever limit fires first: IPOPT's max_wall_time or the case's own alarm.
    assert row["status"] in ("timeout", "Maximum_WallTime_Exceeded"), row["status"]
