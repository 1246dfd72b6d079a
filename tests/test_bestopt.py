"""The best-optimum pass (studies.bestopt): the time-scaling partners of a sweep agree after
it, and every case keeps the lowest verified optimum of all the starts it was given."""

import math
import textwrap

import numpy as np
import pytest

from hopmodel import flight_ocp, paper_scenario
from methods import solve
from studies import bestopt, run
from studies.runner import BRANCH_REL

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
    # J(0.5, 2q) = 2 J(1, q), to the pass's tie (BRANCH_REL): two starts may end on adaptive
    # meshes refined differently, whose discrete optima differ by ~1e-8 (measured 2e-8).
    for q in (-0.02, 0.0):
        assert J[(0.5, round(2 * q, 6))] == pytest.approx(2 * J[(1.0, q)], rel=BRANCH_REL)
    for r in t.itertuples():
        kept_lowest = min(c for c, v in zip(r.start_costs, r.start_verified) if v)
        assert r.cost <= kept_lowest * (1 + 1e-6)
        assert {"seed-left", "seed-right"} & set(r.start_labels)


def test_a_rerun_does_not_repeat_the_pass(scaled_run):
    again = run(scaled_run.study.path, workers=1, quiet=True, store=scaled_run.store.root)
    assert again.ran == 0
