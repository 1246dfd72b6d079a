"""The indirect method (Pontryagin + solve_bvp) and the python-control peer.

Convention throughout (methods/indirect/): ``H = L + lam^T f``, ``lam' = -dH/dx``,
``u* = argmin_u H``. The expected values are derived by hand in the docstrings or in
``problems/classic.py``; tolerances state what was measured.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from methods import OCP, clear_build_cache, get_method, solve
from problems.classic import (
    double_integrator,
    lq_scalar,
    smooth_free_time,
    trapezoid_double_integrator_control,
    trapezoid_double_integrator_cost,
)


def _di(**changes):
    """``x'' = u``, rest at 0 to rest at 1 in 1 s, ``J = int u^2``."""
    fields = dict(
        n_x=2,
        n_u=1,
        dynamics=lambda t, x, u: ca.vertcat(x[1], u[0]),
        running_cost=lambda t, x, u: u[0] ** 2,
        t_final=1.0,
        x_initial=[0.0, 0.0],
        x_final=[1.0, 0.0],
    )
    return OCP(**{**fields, **changes})


# -- against closed forms -----------------------------------------------------------------


def test_double_integrator_costate_is_pontryagins():
    # H = u^2 + lam1 v + lam2 u: lam1' = 0, lam2' = -lam1, u = -lam2/2 = 6 - 12 t, so
    # lam2 = -12 + 24 t and lam1 = -24; J* = 12. Measured errors ~1e-15.
    ocp, known = double_integrator()
    sol = solve(ocp, method="indirect")
    assert sol.success and sol.verified, sol.status
    assert sol.cost == pytest.approx(12.0, abs=1e-10)
    np.testing.assert_allclose(sol.costate, known.lam(sol.t), atol=1e-9)
    np.testing.assert_allclose(sol.costate[:, 0], -24.0, atol=1e-9)
    np.testing.assert_allclose(sol.u[:, 0], 6 - 12 * sol.t, atol=1e-9)
    t = np.linspace(0.0, 1.0, 23)
    np.testing.assert_allclose(sol.control_at(t), known.u(t), atol=1e-9)
    np.testing.assert_allclose(sol.state_at(t), known.x(t), atol=1e-9)


def test_lq_cost_costate_and_feedback_match_riccati():
    # P' = -2aP - q + (b^2/r) P^2, P(T) = s; J* = P(0) x0^2, lam = 2 P x, u = -(b/r) P x.
    # The final state is free, so the BVP's condition there is lam(T) = dM/dx = 2 s x(T).
    # Measured: J 2e-11, lam 3e-12, u 1.4e-12.
    ocp, known = lq_scalar()
    sol = solve(ocp, method="indirect")
    assert sol.success and sol.verified, sol.status
    assert sol.cost == pytest.approx(known.cost, abs=1e-9)
    np.testing.assert_allclose(sol.costate, known.lam(sol.t), atol=1e-9)
    np.testing.assert_allclose(sol.u, known.u(sol.t), atol=1e-9)
    assert sol.costate[-1, 0] == pytest.approx(2 * 2.0 * sol.x[-1, 0], abs=1e-10)


def test_bounded_control_is_solved_exactly_on_its_arcs():
    """``|u| <= 5`` on the double integrator (the free optimum 6 - 12 t would exceed it).

    By symmetry ``u = clip(k (1/2 - t), -5, 5)``. With ``w = 1/2 - t`` and the
    saturation starting at ``|w| = a = 5/k``, ``x(1) = int w u dw = 5/4 - 5 a^2 / 3 = 1``
    gives ``a = sqrt(3/20)``, the switches at ``t = 1/2 -+ a`` and
    ``J* = 25 - (100/3) a = 12.0900555126...``.
    """
    sol = solve(_di(u_bounds=([-5.0], [5.0])), method="indirect")
    a = math.sqrt(3 / 20)
    assert sol.success and sol.verified, sol.status
    assert sol.cost == pytest.approx(25 - 100 / 3 * a, abs=1e-10)  # measured 1e-14
    np.testing.assert_allclose(sol.extras["switching_times"], [0.5 - a, 0.5 + a], atol=1e-10)
    assert sol.extras["arc_modes"] == [("upper",), ("free",), ("lower",)]
    np.testing.assert_allclose(sol.breakpoints, [0.0, 0.5 - a, 0.5 + a, 1.0], atol=1e-10)
    t = np.linspace(0.0, 1.0, 41)
    np.testing.assert_allclose(sol.control_at(t)[:, 0], np.clip(5 / a * (0.5 - t), -5, 5), atol=1e-9)
    assert sol.extras["saturated_stage"]["bvp_message"].startswith("The algorithm converged")


def test_free_final_time_lagrange_and_mayer_forms():
    # Lagrange: J = int (1 + u^2), x' = u: H(tf) = 0 gives u = 1, tf = 1, J = 2, lam = -2.
    ocp, known = smooth_free_time()
    sol = solve(ocp, method="indirect")
    assert sol.success and sol.verified, sol.status
    assert sol.t_final == pytest.approx(1.0, abs=1e-10)
    assert sol.cost == pytest.approx(2.0, abs=1e-10)
    np.testing.assert_allclose(sol.costate, -2.0, atol=1e-9)
    # Mayer: J = tf + int u^2, so H(tf) = -dM/dtf = -1: the same optimum.
    mayer = ocp.replace(running_cost=lambda t, x, u: u[0] ** 2, terminal_cost=lambda tf, xf: tf)
    sol = solve(mayer, method="indirect")
    assert sol.success, sol.status
    assert (sol.t_final, sol.cost) == (pytest.approx(1.0, abs=1e-10), pytest.approx(2.0, abs=1e-10))


def test_free_final_time_double_integrator():
    # Rest to rest over 1 in time T costs int u^2 = 12/T^3 at best, so J = int (1 + u^2)
    # is J(T) = T + 12/T^3: dJ/dT = 1 - 36/T^4 = 0 at T* = sqrt(6), J* = 8/sqrt(6).
    ocp = _di(t_final=None, t_final_bounds=(0.5, 5.0), running_cost=lambda t, x, u: 1 + u[0] ** 2)
    sol = solve(ocp, method="indirect")
    assert sol.success and sol.verified, sol.status
    assert sol.t_final == pytest.approx(math.sqrt(6), abs=1e-9)
    assert sol.cost == pytest.approx(8 / math.sqrt(6), abs=1e-10)


def test_free_final_time_with_bounds_agrees_with_lgr():
    # No closed form; LGR with 8 segments of 20 nodes has an error ~1e-7 here (kinks at
    # the switches); measured |J_indirect - J_lgr| = 7.5e-8, |tf difference| = 8e-6.
    ocp = _di(
        t_final=None, t_final_bounds=(0.5, 10.0), running_cost=lambda t, x, u: 1 + u[0] ** 2, u_bounds=([-0.8], [0.8])
    )
    sol = solve(ocp, method="indirect")
    ref = solve(ocp, method="lgr", nodes=20, segments=8)
    assert sol.success and sol.verified, sol.status
    assert sol.cost == pytest.approx(ref.cost, abs=1e-6)
    assert sol.t_final == pytest.approx(ref.t_final, abs=1e-4)
    assert [m[0] for m in sol.extras["arc_modes"]] == ["upper", "free", "lower"]


# -- warm starts and failures -------------------------------------------------------------


def test_a_solution_with_a_costate_replaces_the_warm_start():
    ocp, _ = double_integrator()
    first = solve(ocp, method="lgr", nodes=10)
    sol = solve(ocp, method="indirect", guess=first)
    assert sol.extras["warm_start"] == {"method": "lgr", "cost": first.cost, "from_guess": True}
    assert sol.success and sol.cost == pytest.approx(12.0, abs=1e-10)
    other = solve(ocp, method="indirect", warm_start="lg", warm_start_options={"nodes": 6})
    assert other.extras["warm_start"]["method"] == "lg" and other.success


def test_non_convergence_returns_the_bvp_iterate_not_the_warm_start():
    # The bounded problem needs mesh refinement beyond 45 nodes (it ends with 66).
    sol = solve(_di(u_bounds=([-5.0], [5.0])), method="indirect", max_nodes=45)
    assert sol.success is False and sol.verified is False
    assert sol.status == sol.extras["bvp_message"] and "nodes is exceeded" in sol.status
    assert sol.extras["bvp_status"] == 1
    warm = solve(_di(u_bounds=([-5.0], [5.0])), method="lgr", nodes=40)
    assert sol.cost != warm.cost


def test_infeasible_bounds_are_a_status():
    # |u| <= 1 cannot move x' = u from 0 to 5 in 1 s.
    ocp = OCP(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: u[0],
        running_cost=lambda t, x, u: u[0] ** 2,
        t_final=1.0,
        x_initial=[0.0],
        x_final=[5.0],
        u_bounds=([-1.0], [1.0]),
    )
    sol = solve(ocp, method="indirect")
    assert sol.success is False and sol.verified is False


# -- what the indirect method refuses, before any work ----------------------------------


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"running_cost": lambda t, x, u: ca.fabs(u[0])}, r"`running_cost` uses non-smooth operations \['fabs'\]"),
        ({"running_cost": lambda t, x, u: ca.fmax(u[0], 0) ** 2}, r"non-smooth or unsupported cost"),
        ({"running_cost": lambda t, x, u: u[0] ** 4}, r"`running_cost` must be quadratic in the controls"),
        ({"running_cost": lambda t, x, u: -(u[0] ** 2)}, r"`running_cost` is not strictly convex"),
        ({"running_cost": None, "terminal_cost": lambda tf, xf: xf[0]}, r"`running_cost` is not strictly convex"),
        ({"dynamics": lambda t, x, u: ca.vertcat(x[1], ca.sin(u[0]))}, r"`dynamics` must be affine in the controls"),
        ({"path_constraints": lambda t, x, u: 2 - x[1]}, r"`path_constraints` are not supported"),
        ({"x_bounds": ([-10, -2], [10, 2])}, r"`x_bounds`"),
    ],
)
def test_unsupported_problems_raise(changes, match):
    with pytest.raises(ValueError, match=match):
        solve(_di(**changes), method="indirect")


def test_coupled_controls_with_bounds_raise():
    ocp = OCP(
        n_x=2,
        n_u=2,
        dynamics=lambda t, x, u: ca.vertcat(u[0], u[1]),
        running_cost=lambda t, x, u: u[0] ** 2 + u[0] * u[1] + u[1] ** 2,
        t_final=1.0,
        x_initial=[0, 0],
        x_final=[1, 1],
        u_bounds=([-1, -1], [1, 1]),
    )
    with pytest.raises(ValueError, match=r"`u_bounds` need a running cost whose Hessian d2H/du2 is diagonal"):
        solve(ocp, method="indirect")
    # Unbounded, the coupled quadratic is fine: u = (1, 1), J = 3.
    sol = solve(ocp.replace(u_bounds=None), method="indirect")
    assert sol.success and sol.cost == pytest.approx(3.0, abs=1e-10)


def test_no_controls_raise():
    ocp = OCP(
        n_x=1,
        n_u=0,
        dynamics=lambda t, x, u: -x[0],
        running_cost=lambda t, x, u: x[0] ** 2,
        t_final=1.0,
        x_initial=[1.0],
    )
    with pytest.raises(ValueError, match=r"`n_u` = 0"):
        solve(ocp, method="indirect")


@pytest.mark.parametrize(
    "options, match",
    [
        ({"warm_start": "cgl"}, r"option `warm_start`: method 'cgl' yields no costate"),
        ({"warm_start": "indirect"}, r"option `warm_start` must name a direct method"),
        ({"warm_start": "nope"}, r"option `warm_start`: unknown method 'nope'"),
        ({"warm_start_options": {"bogus": 3}}, r"option `warm_start_options`: unknown option\(s\) \['bogus'\]"),
        ({"warm_start_max_iter": 0}, r"option `warm_start_max_iter`"),
        ({"warm_start_nodes": 1}, r"option `warm_start_nodes`"),
        ({"tol": 0.0}, r"option `tol`"),
        ({"max_nodes": 2}, r"option `max_nodes`"),
    ],
)
def test_invalid_options_raise(options, match):
    ocp, _ = double_integrator()
    with pytest.raises(ValueError, match=match):
        solve(ocp, method="indirect", **options)


def test_a_warm_start_without_costate_raises():
    # Refused when the method is made, before any solve: trapezoid declares has_costate False.
    with pytest.raises(ValueError, match=r"option `warm_start`: method 'trapezoid' yields no costate"):
        get_method("indirect")(warm_start="trapezoid", warm_start_options={"nodes": 10})


# -- the warm start's options, renamed ------------------------------------------------------

RENAMED = [("nodes", "warm_start_nodes", 6), ("max_iter", "warm_start_max_iter", 50)]


@pytest.mark.parametrize("old, new, value", RENAMED)
def test_a_former_option_name_warns_and_solves_as_its_new_name(old, new, value):
    # `nodes` and `max_iter` set the warm start's; they still work, mapped before any solve.
    ocp, _ = double_integrator()
    clear_build_cache()  # both solves build the warm start's NLP afresh, so they are the same solve
    with pytest.warns(FutureWarning, match=rf"option `{old}` of method 'indirect' is renamed `{new}`"):
        before = solve(ocp, method="indirect", **{old: value})
    clear_build_cache()
    after = solve(ocp, method="indirect", **{new: value})
    assert before.stats["options"] == after.stats["options"] and after.stats["options"][new] == value
    assert old not in after.stats["options"]
    assert before.extras["warm_start"]["cost"] == after.extras["warm_start"]["cost"]
    assert before.success and before.cost == after.cost
    np.testing.assert_array_equal(before.x, after.x)
    np.testing.assert_array_equal(before.costate, after.costate)


@pytest.mark.parametrize("old, new, value", RENAMED)
def test_a_former_option_name_with_its_new_name_is_an_error(old, new, value):
    ocp, _ = double_integrator()
    with pytest.raises(ValueError, match=rf"options `{old}` and `{new}` are both given"):
        solve(ocp, method="indirect", **{old: value, new: value})


# -- python-control ---------------------------------------------------------------------------


def test_python_control_finds_the_trapezoid_optimum():
    # Its collocation is the trapezoid, so the optimum is the trapezoidal NLP's closed
    # form J_N (problems/classic.py); SLSQP with finite differences: measured 4e-9 in J.
    N = 10
    ocp, _ = double_integrator()
    sol = solve(ocp, method="python-control", nodes=N, verify=False)
    assert sol.success, sol.status
    assert sol.cost == pytest.approx(trapezoid_double_integrator_cost(N), abs=1e-6)
    np.testing.assert_allclose(sol.u[:, 0], trapezoid_double_integrator_control(N), atol=1e-3)
    np.testing.assert_allclose(sol.t, np.linspace(0, 1, N + 1))
    assert sol.costate is None
    # The trapezoid's quadratic state interpolant passes through the nodes, the
    # control interpolant is linear between them.
    np.testing.assert_allclose(sol.state_at(sol.t), sol.x, atol=1e-6)
    mid = 0.5 * (sol.t[:-1] + sol.t[1:])
    np.testing.assert_allclose(sol.control_at(mid), 0.5 * (sol.u[:-1] + sol.u[1:]), atol=1e-12)
    assert sol.stats["n_variables"] == 3 * (N + 1) and sol.stats["iterations"] > 0


def test_python_control_respects_bounds():
    sol = solve(_di(u_bounds=([-5.0], [5.0])), method="python-control", nodes=10, verify=False)
    assert sol.success, sol.status
    assert sol.u.min() >= -5.0 - 1e-8 and sol.u.max() <= 5.0 + 1e-8
    assert sol.u[0, 0] == pytest.approx(5.0, abs=1e-6)


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"t_final": None, "t_final_bounds": (0.5, 2.0)}, r"`t_final` = None \(free final time\) cannot be expressed"),
        ({"x_initial": [0.0, None]}, r"`x_initial` entries \[1\] are free"),
        ({"running_cost": lambda t, x, u: t * u[0] ** 2}, r"`running_cost` depends on t"),
        ({"path_constraints": lambda t, x, u: 2 - t - x[1]}, r"`path_constraints` depend on t"),
    ],
)
def test_python_control_says_what_it_cannot_express(changes, match):
    with pytest.raises(ValueError, match=match):
        solve(_di(**changes), method="python-control")
