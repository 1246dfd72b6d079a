"""What `verified` guarantees: the control an actuator would apply, every bound between
nodes, and adaptive meshes that reach verified answers fixed meshes do not.

The defects these tests pin down (issue 11, measured before the fix):
- lgl at 40 nodes on seed-umax15 was verified while ``control_at`` reached 15.197 rad/s
  against u_max = 15; clipped to the bound, the plan misses xT by about 8e-4 rad;
- a state bound in ``x_bounds`` was not checked between nodes, while the same bound as a
  path constraint was.
"""

import casadi as ca
import numpy as np
import pytest

from hopmodel import flight_ocp, paper_scenario
from methods import OCP, Solution, solve, verify
from problems.classic import bounded_double_integrator, double_integrator, min_time_asymmetric, smooth_problem


@pytest.fixture(scope="module")
def indirect_costs():
    return {name: solve(flight_ocp(paper_scenario(name)), method="indirect") for name in ("seed-umax15", "seed-T1")}


@pytest.mark.parametrize("name", ["seed-umax15", "seed-T1"])
def test_a_polynomial_that_overshoots_its_bound_is_not_verified(name):
    sc = paper_scenario(name)
    sol = solve(flight_ocp(sc), method="lgl", nodes=40)
    assert sol.success
    t = np.linspace(0.0, sol.t_final, 4001)
    peak = np.max(np.abs(sol.control_at(t)))
    assert peak > sc.u_max * (1 + 1e-3)  # the interpolant leaves the bound between nodes
    v = sol.verification
    # Measured on verification's grid (three points between nodes): close to the peak.
    assert 0.8 * (peak - sc.u_max) / sc.u_max <= v.control_overshoot <= (peak - sc.u_max) / sc.u_max
    # The clipped control misses the landing posture: the plan needed the overshoot.
    assert v.boundary_error > 1e-4
    assert not sol.verified and "boundary error" in v.message


def test_reintegration_applies_the_clipped_control():
    # A hand-made solution of x' = u, |u| <= 1: its control interpolant says 2, its
    # states follow u = 1. Only the clipped control reproduces them.
    ocp = OCP(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: u[0],
        running_cost=lambda t, x, u: u[0] ** 2,
        t_final=1.0,
        x_initial=[0.0],
        x_final=[1.0],
        u_bounds=([-1.0], [1.0]),
    )
    t = np.linspace(0.0, 1.0, 11)
    sol = Solution(
        success=True,
        status="by hand",
        cost=1.0,
        t=t,
        x=t[:, None],
        u=np.ones((11, 1)),
        t_final=1.0,
        costate=None,
        stats={},
        method="by hand",
        ocp=ocp,
        state_interpolant=lambda tq: np.asarray(tq, dtype=float).reshape(-1, 1),
        control_interpolant=lambda tq: np.full((np.size(tq), 1), 2.0),
    )
    v = verify(sol)
    assert v.passed, v.message
    assert v.terminal_error < 1e-9 and v.cost_error < 1e-9  # J = int 1^2 dt = 1, not 4
    assert v.control_overshoot == pytest.approx(1.0)  # (2 - 1) / max(1, |1|)


def _double_integrator_with_speed_limit(as_path: bool):
    base, _ = double_integrator()
    if as_path:
        return base.replace(path_constraints=lambda t, x, u: 1.2 - x[1])
    return base.replace(x_bounds=([-10.0, -10.0], [10.0, 1.2]))


@pytest.mark.parametrize("as_path", [False, True])
def test_a_state_bound_is_judged_between_nodes(as_path):
    # The unconstrained optimum peaks at v = 1.5; with v <= 1.2 the state polynomial of
    # 20 LGL nodes exceeds the bound between them, whichever way the bound is given.
    sol = solve(_double_integrator_with_speed_limit(as_path), method="lgl", nodes=20)
    assert sol.success
    v = sol.verification
    assert not sol.verified
    figure = v.path_violation if as_path else v.state_bound_violation
    assert figure > 1e-4
    assert ("path violation" if as_path else "state bound violation") in v.message


@pytest.mark.parametrize("name", ["seed-umax15", "seed-T1"])
@pytest.mark.parametrize("method", ["lgl", "lgr"])
def test_adaptive_mesh_reaches_the_indirect_optimum(name, method, indirect_costs):
    ref = indirect_costs[name]
    assert ref.verified
    sol = solve(flight_ocp(paper_scenario(name)), method=method, nodes=10, segments=4, mesh="adaptive", mesh_tol=1e-8)
    assert sol.verified, sol.verification.message
    assert abs(sol.cost - ref.cost) / ref.cost < 1e-8
    st = sol.stats
    assert st["mesh_converged"], st["mesh_status"]
    history = st["mesh_history"]
    assert history[0]["mesh"]["breaks"] == [0.0, 0.25, 0.5, 0.75, 1.0]
    # The final mesh is the last one solved, its free knots where the NLP put them.
    assert history[-1]["mesh"]["nodes"] == st["mesh"]["nodes"]
    free = [j + 1 for j, k in enumerate(st["mesh"].get("knots", [])) if k is not None]
    np.testing.assert_allclose([st["mesh"]["breaks"][j] for j in free], history[-1]["knots"], rtol=0, atol=1e-15)
    assert history[-1]["max_error"] <= 1e-8
    for h in history:
        assert set(h) >= {"iteration", "mesh", "max_error", "ipopt_iterations", "time_s", "total_nodes"}
        assert h["total_nodes"] == sum(h["mesh"]["nodes"])


def test_adaptive_mesh_puts_breaks_at_the_switches():
    ocp, known, (a, b) = bounded_double_integrator(5.0)
    sol = solve(ocp, method="lgr", nodes=10, mesh="adaptive", mesh_tol=1e-8)
    assert sol.verified, sol.verification.message
    breaks = np.asarray(sol.stats["mesh"]["breaks"])
    for switch in (a, b):
        assert np.min(np.abs(breaks - switch)) < 1e-3
    assert abs(sol.cost - known.cost) / known.cost < 1e-7


def test_adaptive_mesh_converges_where_no_uniform_mesh_of_its_size_verifies():
    """Cost error against total nodes: the adaptive mesh's answer is verified and within
    1e-7 of J*; every uniform LGR mesh with at most as many nodes is either unverified
    (its polynomial overshoots the bound, so the clipped control misses the end state)
    or further from J*."""
    ocp, known, _ = bounded_double_integrator(5.0)
    adaptive = solve(ocp, method="lgr", nodes=10, mesh="adaptive", mesh_tol=1e-8)
    n_adaptive = sum(adaptive.stats["mesh"]["nodes"])
    err_adaptive = abs(adaptive.cost - known.cost) / known.cost
    assert adaptive.verified and err_adaptive < 1e-7
    for segments in (1, 2, 4, 8):
        for nodes in (5, 10, 20):
            if segments * nodes > n_adaptive:
                continue
            fixed = solve(ocp, method="lgr", nodes=nodes, segments=segments)
            err = abs(fixed.cost - known.cost) / known.cost
            assert not (fixed.verified and err <= err_adaptive), (segments, nodes, err)


def test_adaptive_mesh_on_a_bang_bang_arc():
    """Minimum time with one jump at 0.654 tf, on no equal mesh: the adaptive answer
    verifies within 1e-6 s of tf*, which no uniform LGR mesh of its size reaches."""
    ocp, known, t1 = min_time_asymmetric()
    sol = solve(ocp, method="lgr", nodes=10, segments=2, mesh="adaptive", mesh_tol=1e-9)
    assert sol.verified, sol.verification.message
    err = abs(sol.t_final - known.t_final)
    assert err < 1e-6
    assert np.min(np.abs(np.asarray(sol.stats["mesh"]["breaks"]) * sol.t_final - t1)) < 1e-3
    n_adaptive = sum(sol.stats["mesh"]["nodes"])
    for segments in (1, 2, 4, 8):
        for nodes in (5, 10, 20):
            if segments * nodes <= n_adaptive:
                fixed = solve(ocp, method="lgr", nodes=nodes, segments=segments)
                assert not (fixed.verified and abs(fixed.t_final - known.t_final) <= err), (segments, nodes)


def test_adaptive_mesh_refines_on_when_its_converged_solution_fails_verification():
    """A mesh that meets mesh_tol is verified before the loop stops. On 2 x 3 LGL nodes
    the smooth problem's state estimates are 5e-12 (far within a loose mesh_tol of
    1e-2) while its cost error is 7.5e-5 (above verify_tol, 1e-6): with breaks placed
    by hand (knots="fixed", the state errors alone decide) the loop refines on, every
    segment at once since the estimates do not show what failed, and stops verified
    within 1e-6 of J* = tanh(1). With free knots the cost error estimate (1.8e-5, above
    mesh_cost_tol) refines on before any verification."""
    ocp, known = smooth_problem()
    free = solve(ocp, method="lgl", nodes=3, segments=2, mesh="adaptive", mesh_tol=1e-2, mesh_min_nodes=3)
    first = free.stats["mesh_history"][0]
    assert first["max_error"] < 1e-2 and first["cost_error"] > 1e-9 and "verification" not in first
    assert free.verified and abs(free.cost - known.cost) / known.cost < 1e-6
    sol = solve(ocp, method="lgl", nodes=3, segments=2, mesh="adaptive", mesh_tol=1e-2, mesh_min_nodes=3, knots="fixed")
    history = sol.stats["mesh_history"]
    assert history[0]["max_error"] < 1e-2 and history[0]["verification"].startswith("failed: cost error")
    assert history[-1]["verification"] == "ok" and history[-1]["total_nodes"] > history[0]["total_nodes"]
    assert "tightened to 1e-03" in sol.stats["mesh_status"]
    assert sol.verified and abs(sol.cost - known.cost) / known.cost < 1e-6
    # Without verification the loop stops at the first mesh that meets mesh_tol.
    unchecked = solve(
        ocp,
        method="lgl",
        nodes=3,
        segments=2,
        mesh="adaptive",
        mesh_tol=1e-2,
        mesh_min_nodes=3,
        knots="fixed",
        verify=False,
    )
    assert len(unchecked.stats["mesh_history"]) == 1 and unchecked.verification is None


def test_adaptive_mesh_starts_from_a_neighbours_mesh():
    """A sweep's neighbour: started from a converged adaptive solution, the next case
    solves first on that solution's final mesh (its free knots re-bracketed around
    where they were, so the NLP moves them to the new switches), and ends within the
    tolerance of the new J* in one solve; with ``mesh_from_guess=False`` it refines from
    ``nodes`` and ``segments`` step by step."""
    ocp, _, _ = bounded_double_integrator(5.0)
    first = solve(ocp, method="lgr", nodes=10, mesh="adaptive", mesh_tol=1e-8)
    assert first.stats["mesh_converged"]
    ocp2, known2, _ = bounded_double_integrator(5.1)
    nxt = solve(ocp2, method="lgr", nodes=10, mesh="adaptive", mesh_tol=1e-8, guess=first)
    history = nxt.stats["mesh_history"]
    assert history[0]["mesh"] == first.stats["mesh"] and len(history) == 1
    assert nxt.verified and abs(nxt.cost - known2.cost) / known2.cost < 1e-7
    fresh = solve(ocp2, method="lgr", nodes=10, mesh="adaptive", mesh_tol=1e-8, guess=first, mesh_from_guess=False)
    assert fresh.stats["mesh_history"][0]["mesh"] == {"breaks": [0.0, 1.0], "nodes": [10]}
    assert fresh.verified and abs(fresh.cost - known2.cost) / known2.cost < 1e-7


@pytest.mark.parametrize("method", ["trapezoid", "hermite-simpson"])
def test_local_schemes_refine_by_intervals(method):
    ocp, known, _ = bounded_double_integrator(5.0)
    fixed = solve(ocp, method=method, nodes=20)
    sol = solve(ocp, method=method, nodes=20, mesh="adaptive", mesh_tol=1e-6)
    assert sol.stats["mesh_history"][-1]["total_nodes"] > 20
    assert abs(sol.cost - known.cost) < abs(fixed.cost - known.cost)


def test_non_uniform_mesh_by_hand():
    ocp, known = double_integrator()
    sol = solve(ocp, method="lgr", nodes=[4, 6, 8], segments=[0.0, 0.2, 0.7, 1.0])
    assert sol.verified
    assert sol.cost == pytest.approx(known.cost, rel=1e-10)  # cubic state: exact on any mesh
    np.testing.assert_allclose(sol.breakpoints, [0.0, 0.2, 0.7, 1.0])
    assert len(sol.t) == 4 + 6 + 8 + 1
    np.testing.assert_allclose(sol.control_at(np.linspace(0, 1, 7)), known.u(np.linspace(0, 1, 7)), atol=1e-8)


@pytest.mark.parametrize(
    "options, field",
    [
        ({"segments": [0.0, 0.5]}, "segments"),  # does not end at 1
        ({"segments": [0.0, 0.6, 0.4, 1.0]}, "segments"),
        ({"nodes": [4, 4], "segments": 3}, "nodes"),
        ({"nodes": [4, 1]}, "nodes"),
        ({"mesh": "sometimes"}, "mesh"),
        ({"mesh_tol": 0.0}, "mesh_tol"),
        ({"max_mesh_iterations": -1}, "max_mesh_iterations"),
    ],
)
def test_bad_mesh_options_name_the_option(options, field):
    ocp, _ = double_integrator()
    with pytest.raises(ValueError, match=field):
        solve(ocp, method="lgl", **options)


def test_structural_zero_in_the_dynamics_is_not_shifted():
    # x1' = x2, x2' = u, x3' = 0 (a structural zero): re-integration must keep x3.
    ocp = OCP(
        n_x=3,
        n_u=1,
        dynamics=lambda t, x, u: ca.vertcat(x[1], u[0], ca.SX(1, 1)),
        running_cost=lambda t, x, u: u[0] ** 2,
        t_final=1.0,
        x_initial=[0, 0, 2.0],
        x_final=[1, 0, None],
    )
    sol = solve(ocp, method="lgr", nodes=8)
    assert sol.verified, sol.verification.message
    assert sol.x[-1, 2] == pytest.approx(2.0)
