"""Multi-phase problems (methods.MultiPhaseOCP): each test has an optimum derived by hand."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from methods import OCP, MultiPhaseOCP, MultiPhaseSolution, solve

DIRECT = ["lgl", "lg", "lgr", "cgl", "trapezoid", "hermite-simpson", "multiple-shooting"]


def _double_integrator(**kw):
    return OCP(n_x=2, n_u=1, dynamics=_di, running_cost=_energy, **kw)


def _di(t, x, u):
    return ca.vertcat(x[1], u[0])


def _energy(t, x, u):
    return u[0] ** 2


def _split(at=0.4, horizon=1.0):
    return MultiPhaseOCP(
        [_double_integrator(t_final=at, x_initial=[0, 0]), _double_integrator(t_final=horizon - at, x_final=[1, 0])]
    )


@pytest.mark.parametrize("method", ["lgl", "lgr", "hermite-simpson"])
def test_a_split_at_a_fixed_time_is_the_one_phase_optimum(method):
    """Min integral u^2, x'' = u, x(0) = (0, 0), x(1) = (1, 0): u* = 6 - 12 t, J* = 12
    (the Euler-Lagrange equation u'' = 0 with the four boundary values). Splitting
    [0, 1] at t = 0.4 with the state continuous changes nothing: the two phases
    together are the same problem. The optimal state is cubic and the control
    linear, so LGL and LGR on 6 points and Hermite-Simpson (exact for cubic states
    and linear controls) reproduce J* to rounding, split or not."""
    one = solve(_double_integrator(t_final=1.0, x_initial=[0, 0], x_final=[1, 0]), method=method, nodes=6, tol=1e-12)
    two = solve(_split(), method=method, nodes=6, tol=1e-12)
    assert isinstance(two, MultiPhaseSolution) and two.verified, two.verification.message
    assert abs(one.cost - 12) < 1e-10 and abs(two.cost - 12) < 1e-10
    assert abs(two.cost - one.cost) < 1e-10
    np.testing.assert_allclose(two.phase_times, [0.0, 0.4, 1.0], atol=1e-15)
    t = np.linspace(0.0, 1.0, 21)
    np.testing.assert_allclose(two.control_at(t)[:, 0], 6 - 12 * t, atol=1e-8)
    np.testing.assert_allclose(two.state_at(t)[:, 0], 3 * t**2 - 2 * t**3, atol=1e-9)
    assert sum(ph.cost for ph in two.phases) == pytest.approx(two.cost, abs=1e-12)
    # Phase costs: integral of (6 - 12 t)^2 over [0, 0.4] is 36 t - 72 t^2 + 48 t^3 there.
    assert two.phases[0].cost == pytest.approx(36 * 0.4 - 72 * 0.4**2 + 48 * 0.4**3, abs=1e-9)
    # Concatenated nodes: the boundary appears once per phase.
    assert two.t.size == sum(ph.t.size for ph in two.phases) and np.all(np.diff(two.t) >= 0)


def test_trapezoid_split_on_the_same_grid_with_a_continuous_control_is_the_same_nlp():
    """Trapezoid is not exact here, but 4 + 6 equal intervals over [0, 0.4] and
    [0.4, 1] are the grid of 10 equal intervals over [0, 1]. Each phase has its own
    control at t = 0.4, so the default link (the state continuous) is a relaxation of
    the one-phase NLP, at most as costly; with the control linked as well (a link
    that uses the controls) the two NLPs are the same and so are their optima."""
    one = solve(
        _double_integrator(t_final=1.0, x_initial=[0, 0], x_final=[1, 0]),
        method="trapezoid",
        nodes=10,
        tol=1e-12,
        verify=False,
    )
    grid = {"phase_options": [{"nodes": 4}, {"nodes": 6}], "tol": 1e-12, "verify": False}
    relaxed = solve(_split(), method="trapezoid", **grid)
    same = solve(
        MultiPhaseOCP(_split().phases, links=[(0, lambda end, start, p: ca.vertcat(start.x - end.x, start.u - end.u))]),
        method="trapezoid",
        **grid,
    )
    assert one.cost > 12 and abs(same.cost - one.cost) < 1e-10
    assert 12 < relaxed.cost < one.cost - 1e-3


def _jump_problem():
    """Phase 1 on [0, 1]: x' = u; phase 2 on [1, 2]: x' = t u (absolute time); the
    state jumps by +1 at t = 1; min integral u^2 over both, x(0) = 0, x(2) = 3."""
    first = OCP(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: u[0],
        running_cost=lambda t, x, u: u[0] ** 2,
        t_final=1.0,
        x_initial=[0.0],
    )
    second = OCP(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: t * u[0],
        running_cost=lambda t, x, u: u[0] ** 2,
        t_final=1.0,
        x_final=[3.0],
    )
    return MultiPhaseOCP([first, second], links=[(0, lambda end, start, p: start.x - end.x - 1.0)])


@pytest.mark.parametrize("method", ["lgl", "lg", "lgr", "hermite-simpson"])
def test_two_phases_with_different_dynamics_and_a_jump(method):
    """Let a = x(1-). Phase 1 moves x by a at least cost with u constant: a^2. Phase 2
    must move x by D = 3 - (a + 1) = 2 - a with x' = t u on [1, 2]: the minimiser of
    integral u^2 subject to integral t u dt = D is u = c t (Cauchy-Schwarz), with
    c integral_1^2 t^2 dt = 7c/3 = D, costing c^2 7/3 = 3 D^2 / 7. Then
    J(a) = a^2 + 3 (2 - a)^2 / 7 is least at 2a = 6 (2 - a)/7, a = 3/5, and
    J* = 9/25 + 3 (7/5)^2 / 7 = 6/5, with x(1+) = 8/5 and u = 3 t / 5 on phase 2.
    (Were phase 2's time local, t - 1, it would be J = 9/25 + 3 (7/5)^2 = 6.24...)."""
    sol = solve(_jump_problem(), method=method, nodes=8, tol=1e-12)
    assert sol.verified, sol.verification.message
    assert abs(sol.cost - 1.2) < 1e-10
    first, second = sol.phases
    assert first.x[-1, 0] == pytest.approx(0.6, abs=1e-10)
    assert second.x[0, 0] == pytest.approx(1.6, abs=1e-10)
    t = np.linspace(1.0, 2.0, 11)
    np.testing.assert_allclose(second.control_at(t)[:, 0], 0.6 * t, atol=1e-9)
    np.testing.assert_allclose(sol.state_at([0.5, 1.0, 2.0])[:, 0], [0.3, 1.6, 3.0], atol=1e-10)
    assert sol.link_errors[0] < 1e-12 and second.t_initial == 1.0 and second.t_final == 2.0


def _bang_bang(**second):
    """Minimum time x'' = u, |u| <= 1, rest at 0 to rest at 1, as two phases of free
    duration: u = +1 on the first, u = -1 on the second."""
    accelerate = OCP(
        n_x=2,
        n_u=1,
        dynamics=_di,
        running_cost=lambda t, x, u: 0,
        t_final=None,
        t_final_bounds=(0.1, 3.0),
        x_initial=[0, 0],
        u_bounds=([1.0], [1.0]),
    )
    brake = OCP(
        n_x=2,
        n_u=1,
        dynamics=_di,
        terminal_cost=lambda tf, xf: tf,
        t_final=None,
        t_final_bounds=(0.1, 3.0),
        x_final=[1, 0],
        u_bounds=([-1.0], [-1.0]),
        **second,
    )
    return MultiPhaseOCP([accelerate, brake])


@pytest.mark.parametrize(
    "method,options",
    [("lg", {"nodes": 5}), ("lgr", {"nodes": 5}), ("hermite-simpson", {"nodes": 4}), ("trapezoid", {"nodes": 4})],
)
def test_minimum_time_as_phases_of_free_duration(method, options):
    """Accelerating at u = 1 for T1 then braking at u = -1 for T2: rest at the end needs
    T1 = T2, and the distance T1^2 = 1, so t_f = 2 with the switch at 1 (the known
    bang-bang optimum). The state is quadratic on each arc, which every scheme here
    integrates exactly, and the NLP places the switch itself: the terminal cost
    gets the absolute final time, so J = t_f."""
    sol = solve(_bang_bang(), method=method, tol=1e-12, **options)
    assert sol.verified, sol.verification.message
    assert abs(sol.cost - 2.0) < 1e-8
    np.testing.assert_allclose(sol.phase_times, [0.0, 1.0, 2.0], atol=1e-8)
    assert sol.state_at(1.0) == pytest.approx([0.5, 1.0], abs=1e-8)


def test_an_adaptive_mesh_refines_every_phase():
    """The jump problem (J* = 6/5) with trapezoid: each phase's mesh is refined until
    its error estimate is within mesh_tol, and the result verifies, closer to J*
    than the starting meshes."""
    coarse = solve(_jump_problem(), method="trapezoid", nodes=4)
    sol = solve(
        _jump_problem(), method="trapezoid", nodes=4, mesh="adaptive", mesh_tol=1e-6, tol=1e-12, max_mesh_iterations=6
    )
    assert sol.verified and sol.stats["mesh_converged"], sol.stats["mesh_status"]
    assert len(sol.stats["mesh_history"]) > 1
    first, second = sol.stats["mesh"]
    assert sum(first["nodes"]) == 4  # phase 1 is linear, which trapezoid integrates exactly
    assert sum(second["nodes"]) > 4 * 16  # phase 2 (x' = t u) is not
    assert abs(sol.cost - 1.2) < 1e-6 < abs(coarse.cost - 1.2)


def test_a_link_can_use_the_controls():
    """Phase 1 on [0, 1]: x' = u with u held at 2 by its bounds, so x(1-) = 2 and its
    cost is 4. The link makes the state jump by the control at the end of phase 1
    (to 4) and asks the control at the start of phase 2 to be half of it (1). Phase
    2 on [1, 2] (x' = u, x(2) = 5) then needs u = 1 throughout, which satisfies the
    second condition: J* = 4 + 1 = 5. A link that missed the control would leave
    x(1+) = 2, u = 3 and J = 13."""
    first = OCP(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: u[0],
        running_cost=lambda t, x, u: u[0] ** 2,
        t_final=1.0,
        x_initial=[0.0],
        u_bounds=([2.0], [2.0]),
    )
    second = OCP(
        n_x=1, n_u=1, dynamics=lambda t, x, u: u[0], running_cost=lambda t, x, u: u[0] ** 2, t_final=1.0, x_final=[5.0]
    )
    mp = MultiPhaseOCP(
        [first, second], links=[(0, lambda end, start, p: ca.vertcat(start.x - end.x - end.u, start.u - end.u / 2))]
    )
    for method in ("lgl", "lg", "trapezoid", "multiple-shooting"):
        sol = solve(mp, method=method, nodes=5, tol=1e-12)
        assert sol.verified, (method, sol.verification.message)
        assert abs(sol.cost - 5.0) < 1e-10, method
        assert sol.phases[1].x[0, 0] == pytest.approx(4.0, abs=1e-10)


def test_shared_parameters_reach_every_phase_and_re_solve_without_a_rebuild():
    """x'' = a u split at 0.4, a a shared parameter: u = (6 - 12 t)/a gives the same
    state as for a = 1, so J* = 12 / a^2: 12, then 3 for a = 2 with the NLP reused."""
    dyn = lambda t, x, u, p: ca.vertcat(x[1], p["a"] * u[0])  # noqa: E731
    cost = lambda t, x, u, p: u[0] ** 2  # noqa: E731
    mp = MultiPhaseOCP(
        [
            OCP(n_x=2, n_u=1, dynamics=dyn, running_cost=cost, t_final=0.4, x_initial=[0, 0]),
            OCP(n_x=2, n_u=1, dynamics=dyn, running_cost=cost, t_final=0.6, x_final=[1, 0]),
        ],
        parameters={"a": 1.0},
    )
    first = solve(mp, method="lgl", nodes=6, tol=1e-12)
    second = solve(mp.replace(parameters={"a": 2.0}), method="lgl", nodes=6, tol=1e-12)
    assert first.verified and second.verified
    assert abs(first.cost - 12) < 1e-10 and abs(second.cost - 3) < 1e-10
    # The callables are this test's own, so the first solve built the NLP.
    assert first.stats["build_time_s"] > 0.0 and second.stats["build_time_s"] == 0.0


def test_each_direct_method_solves_a_multi_phase_problem():
    """The split double integrator (J* = 12) by every direct method: each converges,
    and those exact for a cubic state and a linear control hit J* (multiple
    shooting's piecewise-constant control and trapezoid are above it)."""
    for method in DIRECT:
        sol = solve(_split(), method=method, nodes=8, tol=1e-12)
        assert sol.success and sol.cost >= 12 - 1e-9, method
        if method in ("lgl", "lg", "lgr", "cgl", "hermite-simpson"):
            assert sol.verified and abs(sol.cost - 12) < 1e-9, method
            assert (sol.costate is not None) == (method in ("lgl", "lg", "lgr")), method


def test_a_costate_per_phase_matches_the_analytic_one():
    """For J = integral u^2 with x'' = u: H = u^2 + l1 x2 + l2 u, so H_u = 0 gives
    l2 = -2 u* = 24 t - 12, and l2' = -H_x2 = -l1 gives l1 = -24, in both phases
    (the split changes neither)."""
    sol = solve(_split(), method="lgr", nodes=8, tol=1e-12)
    for ph in sol.phases:
        np.testing.assert_allclose(ph.costate[:, 0], -24.0, rtol=1e-6)
        np.testing.assert_allclose(ph.costate[:, 1], 24 * ph.t - 12, atol=1e-6)


def test_verified_needs_every_phase():
    """Trapezoid on 3 intervals integrates the jump problem's first phase (x' = u, u
    constant) exactly but misses the second (x' = t u) by far more than verify_tol:
    one phase failing is enough for the whole solution not to verify."""
    sol = solve(_jump_problem(), method="trapezoid", nodes=3)
    assert sol.success and not sol.verified
    assert sol.phases[0].verification.passed and not sol.phases[1].verification.passed
    assert sol.verification.message.startswith("failed: phase 1: ")


def test_bad_input_is_a_value_error_naming_the_field():
    p = _double_integrator(t_final=0.5, x_initial=[0, 0])
    q = _double_integrator(t_final=0.5, x_final=[1, 0])
    with pytest.raises(ValueError, match="`phases` must be a non-empty list"):
        MultiPhaseOCP([])
    with pytest.raises(ValueError, match=r"`phases\[1\]` must be a methods.OCP"):
        MultiPhaseOCP([p, "q"])
    with pytest.raises(ValueError, match=r"`phases\[1\]` has n_x=1"):
        MultiPhaseOCP([p, OCP(n_x=1, n_u=1, dynamics=lambda t, x, u: u[0], running_cost=_energy)])
    with pytest.raises(ValueError, match=r"`links\[0\]`: the phase index"):
        MultiPhaseOCP([p, q], links=[(1, lambda e, s, par: s.x - e.x)])
    with pytest.raises(ValueError, match=r"`links\[0\]`: the link function must be callable"):
        MultiPhaseOCP([p, q], links=[(0, 3)])
    with pytest.raises(ValueError, match=r"`links\[0\]` must be a pair"):
        MultiPhaseOCP([p, q], links=[0])
    with pytest.raises(ValueError, match=r"`links\[0\]` failed on CasADi symbols"):
        MultiPhaseOCP([p, q], links=[(0, lambda e, s, par: s.x[3])])
    with pytest.raises(ValueError, match=r"`links\[0\]` must return a non-empty column vector"):
        MultiPhaseOCP([p, q], links=[(0, lambda e, s, par: ca.horzcat(s.x, e.x))])
    with pytest.raises(ValueError, match="`links` must be a list"):
        MultiPhaseOCP([p, q], links=lambda e, s, par: s.x - e.x)
    with pytest.raises(ValueError, match=r"`parameters\['a'\]` must be finite"):
        MultiPhaseOCP([p, q], parameters={"a": float("nan")})
    with pytest.raises(ValueError, match=r"`phases\[0\].parameters`"):
        MultiPhaseOCP(
            [
                OCP(
                    n_x=2,
                    n_u=1,
                    dynamics=lambda t, x, u, par: ca.vertcat(x[1], u[0]),
                    running_cost=lambda t, x, u, par: 0,
                    parameters={"b": 1.0},
                ),
                q,
            ],
            parameters={"a": 1.0},
        )
    with pytest.raises(ValueError, match="`name` must be a string"):
        MultiPhaseOCP([p, q], name=3)
    mp = MultiPhaseOCP([p, q])
    with pytest.raises(ValueError, match="`phase_options` must be a list of one dict per phase"):
        solve(mp, method="lgl", phase_options=[{}])
    with pytest.raises(ValueError, match=r"unknown option\(s\) \['nodez'\]"):
        solve(mp, method="lgl", phase_options=[{"nodez": 3}, {}])
    with pytest.raises(ValueError, match="option `nodes` must be"):
        solve(mp, method="lgl", phase_options=[{}, {"nodes": 1}])
    with pytest.raises(ValueError, match="`guess` of a MultiPhaseOCP"):
        solve(mp, method="lgl", guess=object())
    with pytest.raises(ValueError, match=r"unknown MultiPhaseOCP field\(s\) \['t_final'\]"):
        mp.replace(t_final=2.0)
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['a'\]"):
        mp.replace(parameters={"a": 2.0})


@pytest.mark.parametrize("method", ["indirect", "python-control"])
def test_methods_that_are_not_direct_refuse_a_multi_phase_problem(method):
    with pytest.raises(ValueError, match=f"method '{method}' does not solve multi-phase problems"):
        solve(_split(), method=method)
