"""Free knots (Ross and Fahroo's soft knots) and the adaptive loop that places them.

Every optimum here is known in closed form (problems/, where each is derived): the
minimum-time double integrator (t_f = 2, switch at 1), the moon lander (Meditch,
without the mass: coast, then full thrust) and Bryson and Denham's state-constrained
arc (J = 4 / (9 l), junctions at 3l and 1 - 3l).
"""

import numpy as np
import pytest

from hopmodel import flight_ocp, paper_scenario
import problems
from methods import solve
from methods.mesh_outcome import MESSAGES, MeshOutcome

PSEUDOSPECTRAL = ["lgl", "lg", "lgr", "cgl"]


def min_time():
    return problems.get("min-time-double-integrator").ocp


def moon_lander():
    p = problems.get("moon-lander")
    return p.ocp, p.optimum, p.switches["switch"], p.switches["t_final"]


def bryson_denham():
    p = problems.get("bryson-denham")
    return p.ocp, p.optimum, (p.switches["entry"], p.switches["exit"])


@pytest.mark.parametrize("method", PSEUDOSPECTRAL)
def test_a_free_knot_finds_the_switch_by_hand(method):
    """``knots="free"``: a break misplaced at 0.4 of the horizon moves to the switch (half
    of it), and the two arcs are exact, so t_f = 2 to the solver's precision; the same
    fixed break is 2e-3 off or worse."""
    sol = solve(
        min_time(),
        method=method,
        nodes=8,
        segments=[0.0, 0.4, 1.0],
        knots="free",
        control_bounds_between=True,
        tol=1e-10,
    )
    assert sol.verified, sol.verification.message
    assert abs(sol.t_final - 2.0) < 1e-8
    assert sol.extras["knots"] == pytest.approx([0.5], abs=1e-8)
    fixed = solve(min_time(), method=method, nodes=8, segments=[0.0, 0.4, 1.0], control_bounds_between=True)
    assert abs(fixed.t_final - 2.0) > 1e-3


def test_knots_option_is_checked():
    with pytest.raises(ValueError, match="option `knots`"):
        solve(min_time(), method="lgr", segments=3, knots="loose")
    with pytest.raises(ValueError, match="option `knots`"):
        solve(min_time(), method="lgr", segments=3, knots=[[0.1, 0.2]])
    with pytest.raises(ValueError, match="bracket"):
        solve(min_time(), method="lgr", segments=2, knots=[[0.6, 0.7]])


@pytest.mark.parametrize("method", PSEUDOSPECTRAL)
def test_adaptive_minimum_time(method):
    sol = solve(min_time(), method=method, nodes=10, mesh="adaptive", mesh_tol=1e-9, knots="free")
    assert sol.verified and sol.stats["mesh_outcome"] == "converged", sol.stats["mesh_status"]
    assert abs(sol.t_final - 2.0) < 1e-8
    assert len(sol.stats["mesh_history"]) <= 3
    assert sol.stats["mesh_history"][-1]["knots"] == pytest.approx([0.5], abs=1e-8)


@pytest.mark.parametrize("method", PSEUDOSPECTRAL)
def test_adaptive_moon_lander(method):
    ocp, J, ts, tf = moon_lander()
    sol = solve(ocp, method=method, nodes=10, mesh="adaptive", mesh_tol=1e-9, knots="free")
    assert sol.verified and sol.stats["mesh_outcome"] == "converged", sol.stats["mesh_status"]
    assert abs(sol.cost - J) / J < 1e-8
    assert abs(sol.t_final - tf) < 1e-8
    assert sol.extras["knots"][0] * sol.t_final == pytest.approx(ts, abs=1e-7)


@pytest.mark.parametrize("method", ["lg", "lgr"])
def test_adaptive_state_constrained_arc(method):
    """The state is held on its bound over the arc between two free knots, which land
    on the junctions (the cubic contact there makes the cost flat to their place, so
    they are checked to 1e-3 while the cost is checked to 1e-8)."""
    ocp, J, junctions = bryson_denham()
    sol = solve(ocp, method=method, mesh="adaptive", mesh_tol=1e-9)
    assert sol.verified and sol.stats["mesh_outcome"] == "converged", sol.stats["mesh_status"]
    assert abs(sol.cost - J) / J < 1e-8
    assert sol.stats["mesh"]["state_arcs"]
    np.testing.assert_allclose(sol.extras["knots"], junctions, atol=1e-3)


@pytest.fixture(scope="module")
def seed_umax15():
    ocp = flight_ocp(paper_scenario("seed-umax15"))
    ref = solve(ocp, method="indirect")
    assert ref.verified
    return ocp, ref.cost


@pytest.mark.slow
@pytest.mark.parametrize("method", PSEUDOSPECTRAL)
def test_hopper_default_adaptive_reaches_the_indirect_optimum(method, seed_umax15):
    """Default options: a free knot at each of the six switches, the saturated arcs
    fixed to the bound, within 1e-9 of the indirect cost in at most 3 NLP solves (lgl
    and cgl judge their cost as well: mesh_cost_tol; with breaks placed by hand, their
    default until 2026-12-24, they stopped 2.6e-7 and 4.9e-8 above it)."""
    ocp, J = seed_umax15
    sol = solve(ocp, method=method, mesh="adaptive")
    assert sol.verified and sol.stats["mesh_outcome"] == "converged", sol.stats["mesh_status"]
    assert abs(sol.cost - J) / J < 1e-9
    assert len(sol.stats["mesh_history"]) <= 3
    assert len(sol.stats["mesh_history"][-1]["knots"]) == 6


@pytest.mark.slow
@pytest.mark.parametrize("method", ["lgl", "cgl"])
def test_hopper_free_knots_lobatto_schemes(method, seed_umax15):
    """LGL and CGL with free knots reach the same switches, verified. Their controls
    converge more slowly with the degree than their states, so the rule judges the cost
    as well (mesh_cost_tol, default 1e-9: methods.optimality), with each NLP solved to a
    tenth of that, and they end within 1e-9 of the indirect cost in 3 solves (4 in a
    process that had solved other problems first: the path follows the rounding), on
    the AMD VM of 2026-12-24. On the state
    errors alone (mesh_cost_tol=None) LGL stops 4.1e-8 above it after 3."""
    ocp, J = seed_umax15
    sol = solve(ocp, method=method, mesh="adaptive", knots="free")
    assert sol.verified and sol.stats["mesh_outcome"] == "converged", sol.stats["mesh_status"]
    assert abs(sol.cost - J) / J < 1e-9
    assert sol.stats["mesh_history"][-1]["cost_error"] <= 1e-9
    assert len(sol.stats["mesh_history"]) <= 4
    if method == "lgl":
        states_only = solve(ocp, method=method, mesh="adaptive", knots="free", mesh_cost_tol=None)
        assert states_only.verified and (states_only.cost - J) / J > 1e-8


def test_outcomes_have_one_message_each_and_unverified_meshes_are_not_handed_on():
    assert set(MESSAGES) == set(MeshOutcome)
    ocp, _, _, _ = moon_lander()
    # A verification tolerance no solution meets: the loop ends unverified, and the
    # solution says so; its mesh is not offered to a neighbour.
    sol = solve(ocp, method="lgr", nodes=10, mesh="adaptive", verify_tol=1e-15, max_mesh_iterations=2)
    assert not sol.verified
    assert sol.stats["mesh_outcome"] in ("converged-unverified", "iteration-limit")
    assert sol.stats["mesh_converged"] is False
    nxt = solve(ocp, method="lgr", nodes=10, mesh="adaptive", guess=sol)
    assert nxt.stats["mesh_history"][0]["mesh"]["nodes"] == [10]


@pytest.mark.parametrize("method", ["lg", "lgr"])
def test_two_switches_in_one_bracket_get_a_knot_each(method, seed_umax15):
    """From 4 x 10 nodes the first solve sees two switches (0.128 s and 0.155 s) that the
    next mesh's first bracket holds both; one knot between them pinned one junction
    where the optimum has an arc, and the answer verified 2.4e-4 above the optimum.
    Each switch gets its own knot, and the cost reaches the indirect optimum."""
    ocp, J = seed_umax15
    sol = solve(ocp, method=method, nodes=10, segments=4, mesh="adaptive", mesh_tol=1e-6)
    assert sol.verified and sol.stats["mesh_outcome"] == "converged", sol.stats["mesh_status"]
    assert abs(sol.cost - J) / J < 1e-9
    assert len(sol.stats["mesh_history"][-1]["knots"]) == 6


def test_a_knot_that_ends_just_past_its_bracket_stays_inside_it():
    """IPOPT may end a variable up to its bound_relax_factor (1e-8) past a bound. A knot
    whose bracket ends at the next break, solved 1e-9 past that end, must give a valid
    mesh with the knot at the bracket's end, not a ValueError from the next refinement
    (seen in the exact minimum time at fig5's P0 = 0)."""
    from types import SimpleNamespace

    from methods.mesh import Mesh
    from methods.refinement import solved_mesh

    mesh = Mesh((0.0, 0.4, 0.5, 1.0), (6, 6, 6), ((0.3, 0.5), None))
    out = solved_mesh(mesh, SimpleNamespace(extras={"knots": [0.5 + 1e-9]}))
    assert out.breaks == (0.0, 0.5, 0.5, 1.0)
    assert out.knots[0] == (0.3, 0.5)
    inside = solved_mesh(mesh, SimpleNamespace(extras={"knots": [0.45]}))
    assert inside.breaks == (0.0, 0.45, 0.5, 1.0)


def test_the_loop_stops_before_a_mesh_over_its_node_limit():
    """``mesh_max_total_nodes``: the loop keeps the last solve rather than solve a larger
    mesh, says so, and still verifies what it returns; without the limit the same
    problem reaches t_f = 2."""
    free = solve(min_time(), method="lgr", nodes=10, mesh="adaptive", mesh_tol=1e-9, knots="free")
    assert free.stats["mesh_outcome"] == "converged" and abs(free.t_final - 2.0) < 1e-8
    grown = free.stats["mesh_history"][-1]["total_nodes"]
    assert grown > 10
    capped = solve(
        min_time(), method="lgr", nodes=10, mesh="adaptive", mesh_tol=1e-9, knots="free", mesh_max_total_nodes=grown - 1
    )
    assert capped.stats["mesh_outcome"] == "node-limit", capped.stats["mesh_status"]
    assert all(step["total_nodes"] <= grown - 1 for step in capped.stats["mesh_history"])
    assert f"mesh_max_total_nodes {grown - 1}" in capped.stats["mesh_status"]
    assert capped.verification is not None  # verified (or not) as any final solve
    with pytest.raises(ValueError, match="mesh_max_total_nodes"):
        solve(min_time(), method="lgr", mesh="adaptive", mesh_max_total_nodes=0)
