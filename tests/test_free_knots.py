"""Free knots (Ross and Fahroo's soft knots) and the adaptive loop that places them.

Every optimum here is known in closed form; the derivations are in the docstrings.
"""

import math

import casadi as ca
import numpy as np
import pytest

from hopmodel import flight_ocp, paper_scenario
from methods import OCP, solve
from methods.refinement import MESSAGES, MeshOutcome

PSEUDOSPECTRAL = ["lgl", "lg", "lgr", "cgl"]


def min_time():
    """``x'' = u``, ``|u| <= 1``, rest at 0 to rest at 1 in minimum time: ``u = +1`` then
    ``-1``, switching at ``t = 1``, ``t_f = 2`` (each half covers 1/2 = t^2 / 2)."""
    return OCP(n_x=2, n_u=1, dynamics=lambda t, x, u: ca.vertcat(x[1], u[0]), terminal_cost=lambda tf, xf: tf,
               t_final=None, t_final_bounds=(0.5, 5.0), t_final_guess=1.5, x_initial=[0.0, 0.0],
               x_final=[1.0, 0.0], u_bounds=([-1.0], [1.0]))


def moon_lander(h0=10.0, v0=-2.0, g=1.5, u_max=3.0):
    """Soft landing with least thrust: ``h' = v``, ``v' = -g + u``, ``0 <= u <= u_max``,
    ``J = int u dt``, ``h(t_f) = v(t_f) = 0``, ``t_f`` free (Meditch 1964, without the
    mass). The optimum coasts, then brakes at full thrust (deceleration ``a = u_max - g``)
    from the switch ``t_s`` to rest on the ground: ``h(t_s) = v(t_s)^2 / (2a)`` with
    ``h(t_s) = h0 + v0 t_s - g t_s^2 / 2`` and ``v(t_s) = v0 - g t_s``, a quadratic in
    ``t_s``; the burn lasts ``tau = -v(t_s) / a`` and costs ``J = u_max tau``."""
    a = u_max - g
    ts = max(np.roots([-g / 2 - g ** 2 / (2 * a), v0 + v0 * g / a, h0 - v0 ** 2 / (2 * a)]).real)
    tau = -(v0 - g * ts) / a
    ocp = OCP(n_x=2, n_u=1, dynamics=lambda t, x, u: ca.vertcat(x[1], -g + u[0]), running_cost=lambda t, x, u: u[0],
              t_final=None, t_final_bounds=(0.5, 20.0), t_final_guess=4.0, x_initial=[h0, v0], x_final=[0.0, 0.0],
              u_bounds=([0.0], [u_max]))
    return ocp, u_max * tau, ts, ts + tau


def bryson_denham(l=1.0 / 9.0):
    """Bryson and Denham's problem: ``x'' = u``, ``x(0) = x(1) = 0``, ``x'(0) = -x'(1) = 1``,
    ``x <= l``, ``J = 1/2 int_0^1 u^2 dt``. For ``l <= 1/6`` the state rides its bound on
    ``[3l, 1 - 3l]``, with ``J = 4 / (9 l)`` (Bryson & Ho, Applied Optimal Control, 1975,
    Sec. 3.11)."""
    ocp = OCP(n_x=2, n_u=1, dynamics=lambda t, x, u: ca.vertcat(x[1], u[0]), running_cost=lambda t, x, u: 0.5 * u[0] ** 2,
              t_final=1.0, x_initial=[0.0, 1.0], x_final=[0.0, -1.0], x_bounds=([-math.inf, -math.inf], [l, math.inf]))
    return ocp, 4.0 / (9.0 * l), (3 * l, 1 - 3 * l)


@pytest.mark.parametrize("method", PSEUDOSPECTRAL)
def test_a_free_knot_finds_the_switch_by_hand(method):
    """``knots="free"``: a break misplaced at 0.4 of the horizon moves to the switch (half
    of it), and the two arcs are exact, so t_f = 2 to the solver's precision; the same
    fixed break is 2e-3 off or worse."""
    sol = solve(min_time(), method=method, nodes=8, segments=[0.0, 0.4, 1.0], knots="free",
                control_bounds_between=True, tol=1e-10)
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
    sol = solve(min_time(), method=method, nodes=10, mesh="adaptive", mesh_tol=1e-9)
    assert sol.verified and sol.stats["mesh_outcome"] == "converged", sol.stats["mesh_status"]
    assert abs(sol.t_final - 2.0) < 1e-8
    assert len(sol.stats["mesh_history"]) <= 3
    assert sol.stats["mesh_history"][-1]["knots"] == pytest.approx([0.5], abs=1e-8)


@pytest.mark.parametrize("method", PSEUDOSPECTRAL)
def test_adaptive_moon_lander(method):
    ocp, J, ts, tf = moon_lander()
    sol = solve(ocp, method=method, nodes=10, mesh="adaptive", mesh_tol=1e-9)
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


@pytest.mark.parametrize("method", ["lg", "lgr"])
def test_hopper_default_adaptive_reaches_the_indirect_optimum(method, seed_umax15):
    """Default options: a free knot at each of the six switches, the saturated arcs
    fixed to the bound, within 1e-9 of the indirect cost in at most 3 NLP solves."""
    ocp, J = seed_umax15
    sol = solve(ocp, method=method, mesh="adaptive")
    assert sol.verified and sol.stats["mesh_outcome"] == "converged", sol.stats["mesh_status"]
    assert abs(sol.cost - J) / J < 1e-9
    assert len(sol.stats["mesh_history"]) <= 3
    assert len(sol.stats["mesh_history"][-1]["knots"]) == 6


@pytest.mark.parametrize("method", ["lgl", "cgl"])
def test_hopper_default_adaptive_lobatto_schemes(method, seed_umax15):
    """LGL and CGL reach the same switches in 3 solves, verified, but their cost
    converges more slowly with the degree than LG's and LGR's: within 1e-7."""
    ocp, J = seed_umax15
    sol = solve(ocp, method=method, mesh="adaptive")
    assert sol.verified and sol.stats["mesh_outcome"] == "converged", sol.stats["mesh_status"]
    assert abs(sol.cost - J) / J < 1e-7
    assert len(sol.stats["mesh_history"]) <= 3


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
