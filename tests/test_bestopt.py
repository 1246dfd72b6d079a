"""The best-optimum pass (studies.bestopt): the time-scaling partners of a sweep agree after
it, and every case keeps the lowest verified optimum of all the starts it was given."""

import math
import textwrap

import numpy as np
import pytest

from hopmodel import flight_ocp, paper_scenario
from methods import solve
from studies import bestopt, run
from studies.optima import LOWER_REL

UNBOUNDED = paper_scenario("seed").replace(u_max=math.inf)
MESH = dict(nodes=10, segments=4, mesh="adaptive")

SCALED = """
[study]
name = "scaled"
case_timeout_s = 120

[scenarios.s]
base = "seed"
u_max = inf

[[group]]
id = "g"
scenario = "s"
sweep = { P0 = [-0.04, -0.02, 0.0], T = [0.5, 1.0] }
best_optimum = true
methods = [{ method = "lgl", nodes = 10, segments = 4, mesh = "adaptive" }]
"""


def test_scaling_class_only_for_unbounded_rates_without_toe_clearance():
    a = bestopt.scaling_class(UNBOUNDED.replace(T=0.5, P0=-0.04).as_dict())
    b = bestopt.scaling_class(UNBOUNDED.replace(T=1.0, P0=-0.02).as_dict())
    assert a is not None and a == b
    assert bestopt.scaling_class(UNBOUNDED.replace(u_max=6.0).as_dict()) is None
    assert bestopt.scaling_class(UNBOUNDED.replace(toe_clearance=True).as_dict()) is None


def test_scaled_guess_is_the_partner_optimum():
    # The T = 1 s optimum at P0 = -0.02, scaled to T = 0.5 s, is the optimum at P0 = -0.04:
    # its cost from the guess alone is 2 J(1, -0.02) (to the linear interpolation of the
    # 201 stored samples: measured 3e-4), and IPOPT converges from it to 1e-8.
    long_ = solve(flight_ocp(UNBOUNDED.replace(T=1.0, P0=-0.02)), "lgl", **MESH)
    td = np.linspace(0.0, 1.0, 201)
    guess = bestopt.scaled_guess({"t_dense": td, "x_dense": long_.state_at(td), "u_dense": long_.control_at(td)}, 0.5)
    t = np.linspace(0.0, 0.5, 2001)
    u = guess["u"](t)
    J_guess = float(np.sum((u[1:] ** 2 + u[:-1] ** 2).sum(axis=1)) * (t[1] - t[0]) / 2)
    assert J_guess == pytest.approx(2 * long_.cost, rel=1e-3)
    np.testing.assert_allclose(guess["x"](t[[0, -1]]), long_.state_at([0.0, 1.0]), atol=1e-12)
    short = solve(flight_ocp(UNBOUNDED.replace(T=0.5, P0=-0.04)), "lgl", guess=guess, **MESH)
    assert short.verified and short.cost == pytest.approx(2 * long_.cost, rel=1e-8)


@pytest.fixture(scope="module")
def scaled_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("scaled")
    p = d / "study.toml"
    p.write_text(textwrap.dedent(SCALED))
    return run(p, workers=1, quiet=True)


def test_partners_agree_and_the_lowest_start_is_kept(scaled_run):
    t = scaled_run.solves.set_index("case")
    assert t["verified"].all() and t["seed_checked"].all()
    J = {(r.T, round(r.P0, 6)): r.cost for r in t.itertuples()}
    # J(0.5, 2q) = 2 J(1, q), to the pass's tie (LOWER_REL): two starts may end on adaptive
    # meshes refined differently, whose discrete optima differ by ~1e-8 (measured 2e-8).
    for q in (-0.02, 0.0):
        assert J[(0.5, round(2 * q, 6))] == pytest.approx(2 * J[(1.0, q)], rel=LOWER_REL)
    for r in t.itertuples():
        kept_lowest = min(c for c, v in zip(r.start_costs, r.start_verified) if v)
        assert r.cost <= kept_lowest * (1 + 1e-6)
        assert {"seed-left", "seed-right"} & set(r.start_labels)


def test_a_rerun_does_not_repeat_the_pass(scaled_run):
    again = run(scaled_run.study.path, workers=1, quiet=True, store=scaled_run.store.root)
    assert again.ran == 0


AUDIT_POINT = """
[study]
name = "audit-point"
case_timeout_s = 120

[scenarios.s]
base = "seed"
u_max = inf

[[group]]
id = "a"
scenario = "s"
set = { T = 1.0, P0 = -0.08 }
methods = [{ method = "lgl", nodes = 10, segments = 4, mesh = "adaptive", knots = "fixed" }]

[[group]]
id = "b"
scenario = "s"
set = { T = 0.5, P0 = -0.16 }
methods = [{ method = "lgl", nodes = 10, segments = 4, mesh = "adaptive", knots = "fixed" }]
"""
#: The audit's (benchmarks/paper_audit.py) seed and start at fig6's T = 1 s, P0 = -0.08
#: (the 0.4.0 case's seed): LGR from it verifies J = 1019.19, below the continuation's
#: 1039.85 (measured; the audit listed this point).
AUDIT_SEED, AUDIT_DRAW = 1564404124, 6


def test_the_pass_reaches_a_lower_optimum_that_an_independent_random_start_verifies(tmp_path):
    from studies.arrays import _trajectory
    from studies.case import run_case
    from studies.record_fields import versions
    from studies.spec import load_study
    from studies.starts import perturbed_guess
    from studies.store import Store

    p = tmp_path / "study.toml"
    p.write_text(textwrap.dedent(AUDIT_POINT))
    a, b = load_study(p).cases
    version = versions()["hopstudy"]
    st = Store(tmp_path / "results", "audit-point")
    sc = UNBOUNDED.replace(T=1.0, P0=-0.08)
    assert a.scenario == sc.as_dict()
    ocp = flight_ocp(sc)
    rng = np.random.default_rng(AUDIT_SEED)
    guess = [perturbed_guess(ocp, rng) for _ in range(AUDIT_DRAW)][-1]
    independent = solve(ocp, "lgr", guess=guess, **MESH)  # another method, its own start
    assert independent.verified
    # The continuation's optimum at the point (from the straight line) is local, above it.
    row_a, traj_a, _, _ = run_case(a)
    assert row_a["verified"] and row_a["cost"] > independent.cost * (1 + 1e-3)
    st.write_case(a.key(version), row_a, traj_a)
    # The partner T = 0.5 s, P0 = -0.16 (the same problem) holds the lower optimum, scaled.
    ind = _trajectory(sc, independent)
    row_b, traj_b, _, _ = run_case(b, prev={**bestopt.scaled_guess(ind, 0.5), "T": 0.5})
    assert row_b["verified"] and row_b["cost"] == pytest.approx(2 * independent.cost, rel=1e-6)
    st.write_case(b.key(version), row_b, traj_b)

    summary = bestopt.improve([a, b], st, version, 120.0, random_starts=1)
    kept = st.load(a.key(version))
    assert summary["random_solves"] == 1 and "seed-scaled" in kept["seed_improvements"]
    # The best of the starts is at or below every verified start's cost, the independent
    # one included (two methods' adaptive meshes agree to 3e-7 here).
    assert kept["verified"] and kept["cost"] <= independent.cost * (1 + 1e-6)
    verified = [c for c, v in zip(kept["start_costs"], kept["start_verified"]) if v]
    assert kept["cost"] <= min(verified) * (1 + 1e-12)
    # The random start is drawn from the recorded seed: drawn again, it gives the recorded cost.
    assert kept["best_optimum_seed"] == a.seed and kept["best_optimum_starts"] == 1
    k = kept["start_labels"].index("seed-random")
    again = solve(
        ocp, "lgl", guess=perturbed_guess(ocp, np.random.default_rng(kept["best_optimum_seed"])), **MESH, knots="fixed"
    )
    assert again.cost == pytest.approx(kept["start_costs"][k], rel=1e-9)


def test_best_optimum_starts_needs_the_pass_and_a_count(tmp_path):
    from studies.spec import load_study

    for line, match in (
        ("best_optimum_starts = 2", "best_optimum_starts"),
        ("best_optimum = true\nbest_optimum_starts = -1", "best_optimum_starts"),
    ):
        p = tmp_path / "s.toml"
        p.write_text(textwrap.dedent(AUDIT_POINT).replace('id = "a"', f'id = "a"\n{line}'))
        with pytest.raises(ValueError, match=match):
            load_study(p)


TWO_HOSTS = """
[study]
name = "two-hosts"
case_timeout_s = 120

[scenarios.s]
base = "seed"
u_max = inf

[[group]]
id = "g"
scenario = "s"
sweep = { P0 = [-0.02, 0.02], T = [1.0] }
best_optimum = true
best_optimum_starts = 2
methods = [{ method = "lgl", nodes = 10, segments = 4, mesh = "adaptive", knots = "fixed" }]
"""


def test_random_starts_on_two_processes_draw_and_keep_what_one_process_does(tmp_path):
    # Two problems of the time scaling (T P0 = -0.02 and 0.02), so two hosts of random
    # starts: on two worker processes each draws its own seeded starts, and the pass
    # records the same starts, costs and optima as on this process alone.
    p = tmp_path / "study.toml"
    p.write_text(textwrap.dedent(TWO_HOSTS))
    kept = {}
    for workers in (1, 2):
        res = run(p, store=tmp_path / f"store-{workers}", workers=workers, quiet=True)
        rows = {r["case"]: r for r in res.tables.rows}
        assert len(rows) == 2
        kept[workers] = rows
    for case, one in kept[1].items():
        two = kept[2][case]
        assert one["start_labels"].count("seed-random") == 2 and one["best_optimum_starts"] == 2
        assert two["start_labels"] == one["start_labels"]
        assert two["start_verified"] == one["start_verified"]
        np.testing.assert_allclose(two["start_costs"], one["start_costs"], rtol=1e-9)
        assert two["verified"] and one["verified"]
        assert two["cost"] == pytest.approx(one["cost"], rel=1e-9)
        # A start replaces the optimum only when lower by more than LOWER_REL.
        verified = [c for c, v in zip(one["start_costs"], one["start_verified"]) if v]
        assert one["cost"] <= min(verified) * (1 + LOWER_REL)
