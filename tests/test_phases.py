"""Multi-phase problems (methods.MultiPhaseOCP): each test has an optimum derived by hand, here or in problems/."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import problems
from methods import OCP, MultiPhaseOCP, MultiPhaseSolution, solve
from methods.mesh_outcome import MESSAGES, MeshOutcome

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


def _split_problem(name):
    """The problem ``name`` of problems/ as two phases that meet at half its horizon,
    the state continuous there: the same problem, so the same (known) optimum."""
    p = problems.get(name)
    ocp, n = p.ocp, p.ocp.n_x
    at = ocp.t_final / 2
    first = ocp.replace(t_final=at, x_final=[None] * n)
    second = ocp.replace(t_final=ocp.t_final - at, x_initial=[None] * n)
    return p, MultiPhaseOCP([first, second])


def _bounded_switches():
    """The bounded double integrator's switches, where u leaves +5 and reaches -5 (s)."""
    p = problems.get("bounded-double-integrator")
    return p.switches["leave_bound"], p.switches["reach_bound"]


@pytest.mark.parametrize(
    "name,method,options,within",
    [
        ("unstable", "lgr", {"nodes": 4}, 1e-8),
        ("unstable", "hermite-simpson", {"nodes": 4}, 1e-8),
        ("bounded-double-integrator", "lgr", {}, 1e-8),
        # The h rule puts a grid point at each switch it estimates (from the adjoint
        # costate); the estimates move by ~1e-3 of the phase from solve to solve, so the
        # kink of u lies between grid points and the cost converges like that of one
        # phase (8.7e-8 there at this mesh_tol; at mesh_tol 1e-8 neither reaches 1e-8
        # in ten refinements).
        ("bounded-double-integrator", "hermite-simpson", {}, 2e-7),
    ],
)
def test_an_adaptive_split_converges_to_the_one_phase_optimum(name, method, options, within):
    """A problem of problems/ split at half its horizon: each phase refined by its own
    rule (lgr: the ph rule with free knots; Hermite-Simpson: the h rule) until every phase
    meets mesh_tol and the whole verifies. unstable (x'' = 9 x + u, J* from the
    reachability Gramian) needs refining from 4 nodes per phase; the bounded double
    integrator (J* = 12.09005551) has a switch in each phase, the second's at t = 0.887,
    0.387 after its phase's start."""
    p, mp = _split_problem(name)
    sol = solve(mp, method=method, mesh="adaptive", **options)
    st = sol.stats
    assert MeshOutcome(st["mesh_outcome"]) is MeshOutcome.CONVERGED and st["mesh_converged"], st["mesh_status"]
    assert sol.verified, sol.verification.message
    assert st["mesh_status"].startswith("converged: ") and "verified" in st["mesh_status"]
    assert abs(sol.cost - p.optimum) < within
    history = st["mesh_history"]
    assert 1 < len(history) <= 11 and [row["iteration"] for row in history] == list(range(len(history)))
    for row in history:
        assert row["success"] and len(row["phases"]) == 2
        for step in row["phases"]:
            assert step["iteration"] == row["iteration"] and step["total_nodes"] == sum(step["mesh"]["nodes"])
    last = history[-1]
    assert last["verified"] and last["verification"] == "ok"
    assert all(step["verified"] and step["max_error"] <= 1e-7 for step in last["phases"])
    assert [m["nodes"] for m in st["mesh"]] == [step["mesh"]["nodes"] for step in last["phases"]]


@pytest.mark.parametrize("method,options", [("lgr", {}), ("lgl", {"knots": "free"})])
def test_a_free_knot_in_a_phase_finds_the_switch_of_its_saturated_arc(method, options):
    """The bounded double integrator split at t = 1/2: u = 5 on [0, a], linear, -5 on
    [1 - a, 1] (a = 0.1127), so each phase holds one switch. The rule puts a free knot
    at each, holds the control on the saturated side (bound_arcs), and every arc is one
    polynomial that the scheme integrates exactly: J* = 12.09005551 to the solver's
    precision once the knots sit at the switches. lgr locates the switches with its own
    costate; lgl with the adjoint costate, which, at a phase end that meets a link, must
    not take the end for a free one (lambda = 0 there): so estimated, it finds no switch
    and the loop ends in an NLP failure after 8 solves, 9.4e-7 above J*. The switches
    are measured from each phase's start; the knots are fractions of its duration."""
    p, mp = _split_problem("bounded-double-integrator")
    a, b = _bounded_switches()
    sol = solve(mp, method=method, mesh="adaptive", mesh_tol=1e-9, **options)
    st = sol.stats
    assert MeshOutcome(st["mesh_outcome"]) is MeshOutcome.CONVERGED and sol.verified, st["mesh_status"]
    assert abs(sol.cost - p.optimum) < 1e-9
    assert len(st["mesh_history"]) <= 3
    first, second = st["mesh_history"][-1]["phases"]
    assert first["switch_residual"] == 0.0 and second["switch_residual"] == 0.0
    assert first["switches"] == pytest.approx([a], abs=1e-3)
    assert second["switches"] == pytest.approx([b - 0.5], abs=1e-3)
    assert first["knots"] == pytest.approx([a / 0.5], abs=1e-3)
    assert second["knots"] == pytest.approx([(b - 0.5) / 0.5], abs=1e-3)
    # The final meshes: one free knot each, its bracket around the switch, the control
    # held at +5 before the first and at -5 after the second.
    for mesh, s, side in ((st["mesh"][0], a / 0.5, [1]), (st["mesh"][1], (b - 0.5) / 0.5, [-1])):
        ((lo, hi),) = [k for k in mesh["knots"] if k is not None]
        assert lo < s < hi
        assert side in mesh["bound_arcs"]


def test_an_adaptive_mesh_holds_a_phase_saturated_throughout():
    """min-time-two-phase (J* = t_f* = 2): u = 1 on the whole first phase and -1 on the
    whole second, of free durations. Each phase's rule sees its control saturated on
    every segment and holds it there (bound_arcs), and the NLP places the boundary at
    the switch, t = 1."""
    p = problems.get("min-time-two-phase")
    sol = solve(p.ocp, method="lgr", mesh="adaptive", mesh_tol=1e-9)
    st = sol.stats
    assert MeshOutcome(st["mesh_outcome"]) is MeshOutcome.CONVERGED and sol.verified, st["mesh_status"]
    assert abs(sol.cost - p.optimum) < 1e-9
    np.testing.assert_allclose(sol.phase_times, [0.0, 1.0, 2.0], atol=1e-9)
    assert all(row == [1] for row in st["mesh"][0]["bound_arcs"])
    assert all(row == [-1] for row in st["mesh"][1]["bound_arcs"])


def test_the_iteration_and_node_limits_end_an_adaptive_multi_phase_solve():
    """unstable split at t = 1 with Hermite-Simpson from 4 intervals per phase needs 64
    and more (test above): one refinement allowed ends at the iteration limit after two
    solves; a limit of 40 nodes, on every phase or on the second only, ends before the
    solve of 64. Each message is its outcome's, formatted from the phase it names."""
    _, mp = _split_problem("unstable")
    hs = {"method": "hermite-simpson", "nodes": 4, "mesh": "adaptive"}
    once = solve(mp, max_mesh_iterations=1, **hs)
    st = once.stats
    assert MeshOutcome(st["mesh_outcome"]) is MeshOutcome.ITERATION_LIMIT and not st["mesh_converged"]
    assert len(st["mesh_history"]) == 2
    head = MESSAGES[MeshOutcome.ITERATION_LIMIT].split("{")[0]
    assert st["mesh_status"].startswith(head + "1 refinements (max_mesh_iterations)"), st["mesh_status"]
    assert "; phase 0, the worst of the adaptive phases [0, 1]" in st["mesh_status"]
    for phase_options, phase in (([{}, {}], 0), ([{}, {"mesh_max_total_nodes": 40}], 1)):
        options = {**hs, "mesh_max_total_nodes": 40} if phase == 0 else hs
        capped = solve(mp, phase_options=phase_options, **options)
        st = capped.stats
        assert MeshOutcome(st["mesh_outcome"]) is MeshOutcome.NODE_LIMIT and not st["mesh_converged"]
        assert all(step["total_nodes"] <= 40 for row in st["mesh_history"] for step in row["phases"])
        assert "more than mesh_max_total_nodes 40" in st["mesh_status"], st["mesh_status"]
        assert f"; phase {phase}, the worst" in st["mesh_status"]
        assert capped.verification is not None  # the last solution is still checked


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
