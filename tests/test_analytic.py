"""Every method against problems whose optimum is known in closed form.

The tests are parametrised over ``methods.available_methods()`` when the module
is collected, so a method registered later is held to the same problems the
moment it exists. The expected values come from Pontryagin / Riccati (see
``problems/classic.py``) or, for the local schemes, from the closed-form optimum of
the scheme's own NLP (a method must solve its discretisation to solver tolerance,
and that discretisation must approach J* at the scheme's order).

Tolerances (measured with these tests, then stated with margin):

=================  ==========  ===================================================
method             J on DI     why
=================  ==========  ===================================================
lgl, lg, lgr, cgl  1e-8        x* is cubic, u* linear: exact for nodes >= 4;
                               measured 1e-14
hermite-simpson    1e-8        cubic state, quadratic control per interval: exact;
                               measured 2e-15
trapezoid          1e-8 vs     J_N = 12 N^3/(N^3 - 4N + 3) (problems.py), 12.117 at
                   J_N         N = 20; its state spline is only O(h^2) consistent,
                               so verification needs ``verify_tol=1e-2`` and
                               ``deviation_tol=1e-2`` (measured terminal error and
                               state deviation 2.4e-3, cost error 4.7e-3)
multiple-shooting  1e-8 vs     J_N = 12 N^2/(N^2 - 1) for piecewise-constant u
                   J_N         (RK4 exact on x'' = const); 12.8 at N = 4
indirect           1e-6        solve_bvp tol 1e-8; measured 0
python-control     1e-6 vs     trapezoidal collocation (its docs): the trapezoid's
                   J_N         J_N, by SLSQP with finite differences (measured 4e-9
                               in J, 8.5e-5 in u); verify_tol as the trapezoid
other              1e-4        a method not in this table yet, at its defaults
=================  ==========  ===================================================

LQ (Riccati): cost to 1e-9 (measured 6e-13 lgl/lg/lgr, 2e-11 indirect), costate
``2 P x`` at the nodes to 1e-7 with 10 nodes (measured lgl 2.0e-9, lgr 2.2e-10,
lg 4e-12, indirect 2e-11).
"""

from __future__ import annotations

import dataclasses
import re

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import methods
from methods import OCP, DirectMethod, solve
from methods.direct import AUTO_MX_SOLVES
from problems.classic import (
    DIRECT_FAMILIES,
    PSEUDOSPECTRAL,
    double_integrator,
    lq_scalar,
    mayer_discrete_cost,
    mayer_problem,
    min_time_double_integrator,
    multiple_shooting_double_integrator_cost,
    smooth_free_time,
    trapezoid_double_integrator_control,
    trapezoid_double_integrator_cost,
)

ALL = methods.available_methods()


def is_direct(method: str) -> bool:
    return method in DIRECT_FAMILIES or issubclass(methods.get_method(method), DirectMethod)


@dataclasses.dataclass(frozen=True)
class Case:
    options: dict
    cost: float
    tol: float
    verify: dict = dataclasses.field(default_factory=dict)  # looser verify_tol / deviation_tol

    def solve_options(self):
        return {**self.options, **self.verify}


DI_CASES = {
    **{m: Case({"nodes": 10}, 12.0, 1e-8) for m in PSEUDOSPECTRAL},
    "hermite-simpson": Case({"nodes": 5}, 12.0, 1e-8),
    "trapezoid": Case(
        {"nodes": 20}, trapezoid_double_integrator_cost(20), 1e-8, verify={"verify_tol": 1e-2, "deviation_tol": 1e-2}
    ),
    "multiple-shooting": Case({"nodes": 4, "substeps": 4}, multiple_shooting_double_integrator_cost(4), 1e-8),
    "indirect": Case({}, 12.0, 1e-6),
    # python-control's collocation is the trapezoid too, so its optimum is the same J_N;
    # SLSQP with finite-difference gradients converges more loosely (measured 4e-9).
    "python-control": Case(
        {"nodes": 20}, trapezoid_double_integrator_cost(20), 1e-6, verify={"verify_tol": 1e-2, "deviation_tol": 1e-2}
    ),
}

#: Methods that discretise with another's scheme (the same NLP, another solver).
SAME_SCHEME = {"python-control": "trapezoid"}


def di_case(method):
    return DI_CASES.get(method, Case({}, 12.0, 1e-4))


# -- the contract: LGL on the double integrator --------------------------------------


@pytest.mark.parametrize("nodes", [10, 40])
def test_lgl_double_integrator_cost_and_control_everywhere(nodes):
    ocp, known = double_integrator()
    sol = solve(ocp, method="lgl", nodes=nodes)
    assert sol.success and sol.verified, sol.summary()
    assert sol.cost == pytest.approx(12.0, abs=1e-8)
    # At the nodes...
    np.testing.assert_allclose(sol.u[:, 0], 6 - 12 * sol.t, rtol=0, atol=1e-6)
    np.testing.assert_allclose(sol.x, known.x(sol.t), rtol=0, atol=1e-8)
    # ... and between them, on the method's own interpolants.
    t = np.linspace(0.0, 1.0, 501)
    np.testing.assert_allclose(sol.control_at(t)[:, 0], 6 - 12 * t, rtol=0, atol=1e-6)
    np.testing.assert_allclose(sol.state_at(t), known.x(t), rtol=0, atol=1e-8)
    # The re-integration agrees too (rtol 1e-10 in solve_ivp).
    assert sol.verification.cost_reintegrated == pytest.approx(12.0, abs=1e-7)
    assert sol.verification.boundary_error < 1e-7


def test_discrete_closed_forms_used_below():
    # The numpy KKT solve of the trapezoidal QP and the rational formula agree, and
    # both discrete optima approach J* = 12 at second order.
    for N in (2, 3, 5, 10, 20, 40):
        assert trapezoid_double_integrator_cost(N) == pytest.approx(12 * N**3 / (N**3 - 4 * N + 3), rel=1e-12)
    for costs in (
        [trapezoid_double_integrator_cost(N) for N in (20, 40, 80)],
        [multiple_shooting_double_integrator_cost(N) for N in (20, 40, 80)],
    ):
        e = np.array(costs) - 12.0
        assert np.all(e > 0)
        np.testing.assert_allclose(-np.log(e[1:] / e[:-1]) / np.log(2), 2.0, atol=0.05)


# -- every method on the double integrator ---------------------------------------------------


@pytest.fixture(scope="module", params=ALL)
def di_solution(request):
    method = request.param
    ocp, known = double_integrator()
    case = di_case(method)
    return method, case, known, solve(ocp, method=method, **case.solve_options())


def test_double_integrator_cost(di_solution):
    method, case, _, sol = di_solution
    assert sol.cost == pytest.approx(case.cost, abs=case.tol), f"{method}: J = {sol.cost!r}"
    # None undercuts J* = 12 here: the exact methods hit it, multiple shooting optimises
    # over a subset of the admissible controls (piecewise constant, integrated exactly),
    # and the trapezoid's closed form lies above.
    assert sol.cost >= 12.0 - case.tol


def test_double_integrator_success_and_verified(di_solution):
    method, case, _, sol = di_solution
    assert sol.success, sol.status
    assert sol.verified, sol.verification.message
    assert sol.t_final == 1.0
    np.testing.assert_allclose(sol.x[0], [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(sol.x[-1], [1.0, 0.0], atol=1e-8)


def test_double_integrator_control(di_solution):
    method, case, known, sol = di_solution
    if SAME_SCHEME.get(method, method) == "trapezoid":
        # The trapezoidal NLP's own optimal control (numpy KKT solve, problems.py).
        # SLSQP (python-control) stops earlier along the flat directions of J in u.
        np.testing.assert_allclose(
            sol.u[:, 0],
            trapezoid_double_integrator_control(case.options["nodes"]),
            rtol=0,
            atol=1e-6 if method == "trapezoid" else 1e-3,
        )
    elif method == "multiple-shooting":
        # From the closed form (problems.py): u_k = N^2/(N^2 - 1) u*(t_k + h/2).
        N = case.options["nodes"]
        mid = (np.arange(N) + 0.5) / N
        np.testing.assert_allclose(sol.control_at(mid), N**2 / (N**2 - 1) * known.u(mid), rtol=0, atol=1e-6)
    else:
        # Exact methods: u* = 6 - 12 t everywhere on the interpolant.
        t = np.linspace(0.0, 1.0, 101)
        np.testing.assert_allclose(sol.control_at(t), known.u(t), rtol=0, atol=1e-6 if method in DI_CASES else 1e-3)


@pytest.mark.parametrize("method", [m for m in ("lgl", "lgr", "hermite-simpson") if m in ALL])
@settings(max_examples=12, deadline=None)
@given(T=st.floats(0.2, 5.0), x0=st.floats(-2, 2), x1=st.floats(-2, 2), v0=st.floats(-2, 2), v1=st.floats(-2, 2))
def test_double_integrator_general_boundary_values(method, T, x0, x1, v0, v1):
    # min int_0^T u^2 with x'' = u between any (x0, v0) and (x1, v1): u* is linear.
    # Split u = (v1 - v0)/T + w with int w = 0: the constant part changes the velocity
    # and moves x by T (v0 + v1)/2; w moves the rest, D = x1 - x0 - T (v0 + v1)/2,
    # from rest to rest at the cost 12 D^2 / T^3; the two parts are orthogonal, so
    #     J* = 12 D^2 / T^3 + (v1 - v0)^2 / T.
    # One structure for all examples: the NLP is built once and re-solved.
    ocp, _ = double_integrator()
    ocp = ocp.replace(t_final=T, x_initial=[x0, v0], x_final=[x1, v1])
    sol = solve(ocp, method=method, nodes=6 if method != "hermite-simpson" else 3, verify=False)
    D = x1 - x0 - T * (v0 + v1) / 2
    expected = 12 * D**2 / T**3 + (v1 - v0) ** 2 / T
    assert sol.success
    assert sol.cost == pytest.approx(expected, rel=1e-8, abs=1e-9)


# -- LQ: cost and costate against the Riccati solution ----------------------------------------


@pytest.fixture(scope="module")
def lq():
    return lq_scalar()


@pytest.mark.parametrize("method", [m for m in ALL if methods.get_method(m).has_costate])
def test_lq_cost_and_costate_match_riccati(lq, method):
    ocp, known = lq
    # A method sizing its own mesh gets its defaults (it has no `nodes`: `warm_start_nodes` sizes its warm start).
    sol = solve(ocp, method=method, **({} if methods.get_method(method).own_mesh else {"nodes": 10}))
    assert sol.success and sol.verified, sol.summary()
    assert sol.cost == pytest.approx(known.cost, abs=1e-9)
    assert sol.costate is not None
    # lam = 2 P x at every node, including the ends (LG and LGR recover them from the
    # end-constraint multiplier and D^T nu respectively).
    np.testing.assert_allclose(sol.costate, known.lam(sol.t), rtol=0, atol=1e-7)
    np.testing.assert_allclose(sol.u, known.u(sol.t), rtol=0, atol=1e-7)


@pytest.mark.parametrize(
    "method", [m for m in ALL if methods.get_method(m).has_costate and "segments" in methods.get_method(m).options]
)
def test_lq_costate_with_segments(lq, method):
    # The costate map holds segment by segment, joins included (measured with 3 x 6
    # nodes: lgl 1.8e-6, lgr 1.2e-7, lg 7e-10; LGL's segment ends are its weak points).
    ocp, known = lq
    sol = solve(ocp, method=method, nodes=6, segments=3)
    assert sol.verified
    assert sol.cost == pytest.approx(known.cost, abs=1e-9)
    np.testing.assert_allclose(sol.costate, known.lam(sol.t), rtol=0, atol=1e-5)


@pytest.mark.parametrize("method", ALL)
def test_free_initial_state(method):
    # x' = u, J = int_0^1 (x^2 + u^2), x(1) = 1 fixed, x(0) free: smooth_problem in
    # reversed time (s = 1 - t), so x* = cosh(t)/cosh(1), J* = tanh(1), and the free
    # start gives lam(0) = 0 (transversality).
    ocp = OCP(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: u[0],
        running_cost=lambda t, x, u: x[0] ** 2 + u[0] ** 2,
        t_final=1.0,
        x_initial=[None],
        x_final=[1.0],
    )
    options = {"nodes": 10} if method in PSEUDOSPECTRAL else {"nodes": 20} if method in DIRECT_FAMILIES else {}
    try:
        sol = solve(ocp, method=method, **options)
    except ValueError as exc:
        assert not is_direct(method) and method != "indirect", exc
        assert "`x_initial`" in str(exc)
        return
    assert sol.success, sol.status
    # Local schemes to their O(h^2) (measured at h = 0.05: trapezoid 5.4e-4, multiple
    # shooting 1.2e-4 in J); the others 1e-6 (measured cgl 4e-8, hermite-simpson 9e-9).
    tol = 1e-3 if method in ("trapezoid", "multiple-shooting") else 1e-6
    assert sol.cost == pytest.approx(np.tanh(1.0), abs=tol)
    assert sol.x[0, 0] == pytest.approx(1 / np.cosh(1.0), abs=tol)
    if sol.costate is not None:
        assert abs(sol.costate[0, 0]) < 1e-5


def test_lq_riccati_reference_is_self_consistent(lq):
    # The reference itself: x(T) free gives lam(T) = dM/dx = 2 s x(T), and J* = P(0) x0^2
    # equals the quadrature of the optimal trajectory.
    ocp, known = lq
    T = np.array([1.0])
    assert known.lam(T)[0, 0] == pytest.approx(2 * 2.0 * known.x(T)[0, 0], rel=1e-9)
    t = np.linspace(0, 1, 20001)
    x, u = known.x(t)[:, 0], known.u(t)[:, 0]
    running = np.trapezoid(x**2 + u**2, t)
    assert running + 2.0 * x[-1] ** 2 == pytest.approx(known.cost, abs=1e-7)


# -- a smooth free-final-time problem ---------------------------------------------------------


@pytest.mark.parametrize("method", ALL)
def test_smooth_free_final_time(method):
    ocp, known = smooth_free_time()
    options = {"nodes": 8} if method in DIRECT_FAMILIES else {}
    try:
        sol = solve(ocp, method=method, **options)
    except ValueError as exc:
        # Only a method outside the direct families may refuse a free final time, and
        # it must say that this is why.
        assert not is_direct(method), f"{method} refused a free final time: {exc}"
        assert re.search(r"final time|`t_final`", str(exc)), str(exc)
        return
    assert sol.success and sol.verified, sol.summary()
    # J(tf) = tf + 1/tf is least at tf* = 1 with J* = 2, u* = 1, x* = t.
    assert sol.t_final == pytest.approx(1.0, abs=1e-6)
    assert sol.cost == pytest.approx(2.0, abs=1e-8)
    np.testing.assert_allclose(sol.u, 1.0, atol=1e-6)
    t = np.linspace(0.0, sol.t_final, 41)
    np.testing.assert_allclose(sol.state_at(t)[:, 0], t / sol.t_final, atol=1e-6)
    if sol.costate is not None:
        np.testing.assert_allclose(sol.costate, -2.0, atol=1e-6)


# -- minimum time, bang-bang ----------------------------------------------------------------


@pytest.mark.parametrize("method", ["lgl", "lgr"])
def test_min_time_bang_bang_global_polynomials(method):
    # The optimal control jumps from +1 to -1 at t = 1. A global polynomial cannot
    # represent the jump, so the optimum converges only algebraically in the nodes
    # (measured |tf - 2| = 1.1e-2 for lgl and 2.6e-3 for lgr at 20 nodes, ~1/N^2),
    # not spectrally; hence 2e-2 rather than 1e-8. For the same reason the polynomial
    # state does not match a re-integration with the polynomial control to 1e-6, so
    # only `success` is required, not `verified`.
    ocp, known = min_time_double_integrator()
    sol = solve(ocp, method=method, nodes=20)
    assert sol.success, sol.status
    assert sol.t_final == pytest.approx(2.0, abs=2e-2)
    assert sol.cost == pytest.approx(sol.t_final, abs=1e-9)  # J = tf
    # Bang-bang away from the switch, at the collocated nodes (LGR's last node is not
    # collocated: its control is the interpolant's extrapolation, not a decision).
    collocated = np.ones(sol.t.size, bool)
    if method == "lgr":
        collocated[-1] = False
    early, late = collocated & (sol.t < 0.8), collocated & (sol.t > 1.2)
    np.testing.assert_allclose(sol.u[early], 1.0, atol=1e-5)
    np.testing.assert_allclose(sol.u[late], -1.0, atol=1e-5)
    assert np.all(np.abs(sol.u[collocated]) <= 1.0 + 1e-7)


def test_min_time_multiple_shooting_is_exact_with_the_switch_on_the_grid():
    if "multiple-shooting" not in ALL:
        pytest.skip("'multiple-shooting' is not registered")
    # With an even number of intervals the switch tf/2 is a grid point, so the
    # piecewise-constant control represents the bang-bang optimum exactly.
    ocp, _ = min_time_double_integrator()
    sol = solve(ocp, method="multiple-shooting", nodes=4)
    assert sol.success and sol.verified, sol.summary()
    assert sol.t_final == pytest.approx(2.0, abs=1e-6)
    np.testing.assert_allclose(sol.u[:, 0], [1, 1, -1, -1, -1], atol=1e-6)


# -- a Mayer-only problem -------------------------------------------------------------------------


MAYER_NODES = {"trapezoid": 10, "hermite-simpson": 10, "multiple-shooting": 5, "python-control": 5}


@pytest.mark.parametrize("method", ALL)
def test_mayer_only_problem(method):
    ocp, known = mayer_problem()
    if method == "indirect":
        # The indirect method needs a running cost strictly convex in u to minimise H.
        with pytest.raises(ValueError, match=r"`running_cost`"):
            solve(ocp, method=method)
        return
    N = MAYER_NODES.get(method, 8)
    sol = solve(ocp, method=method, nodes=N)
    assert sol.success, sol.status
    scheme = SAME_SCHEME.get(method, method)
    # The control sits on its bound; IPOPT stops at distance O(tol) from it, so the
    # cost is good to ~1e-7 (measured 2e-8 .. 1.5e-7), not to machine precision.
    if scheme in PSEUDOSPECTRAL:
        # Spectral accuracy on x* = -1 + 2 e^{-t}: the discretisation error is far below 1e-6.
        expected, tol = known.cost, 1e-6
    elif scheme in ("trapezoid", "hermite-simpson", "multiple-shooting"):
        # The scheme's own optimum, 2 R(-h)^N - 1 (problems.mayer_discrete_cost).
        expected, tol = mayer_discrete_cost(scheme, N, substeps=4), 1e-6
    else:
        expected, tol = known.cost, 1e-4
    assert sol.cost == pytest.approx(expected, abs=tol)
    np.testing.assert_allclose(sol.u, -1.0, atol=1e-5)
    assert sol.x[-1, 0] == pytest.approx(sol.cost, abs=1e-12)  # J = x(1)
    # And the discrete optimum is close to the continuous one (trapezoid: 6e-4 at h = 0.1,
    # 2.5e-3 at h = 0.2).
    assert abs(sol.cost - known.cost) < (5e-3 if scheme == "trapezoid" else tol)


def test_python_control_solves_the_trapezoid_nlp():
    # Two solvers (IPOPT with exact derivatives, SLSQP with finite differences) on the
    # same discretisation must find the same optimum: measured 3e-9 in J, 2e-4 in u
    # (J is flat in u to second order, so u is determined only to ~sqrt(ftol)).
    if "python-control" not in ALL:
        pytest.skip("'python-control' is not registered")
    ocp, _ = lq_scalar()
    ours = solve(ocp, method="trapezoid", nodes=10, verify=False)
    peer = solve(ocp, method="python-control", nodes=10, verify=False)
    assert ours.success and peer.success
    assert peer.cost == pytest.approx(ours.cost, abs=1e-7)
    np.testing.assert_array_equal(peer.t, ours.t)
    np.testing.assert_allclose(peer.x, ours.x, atol=1e-4)
    np.testing.assert_allclose(peer.u, ours.u, atol=1e-3)


# -- segments -------------------------------------------------------------------------------------


@pytest.mark.parametrize("method", PSEUDOSPECTRAL)
def test_segments_give_the_same_optimum(method):
    ocp, known = double_integrator()
    one = solve(ocp, method=method, nodes=5, segments=1)
    four = solve(ocp, method=method, nodes=5, segments=4)
    assert one.verified and four.verified
    # Five points per segment hold the cubic x* exactly, one segment or four.
    assert four.cost == pytest.approx(one.cost, abs=1e-9)
    assert four.cost == pytest.approx(12.0, abs=1e-9)
    assert np.all(np.diff(four.t) > 0)  # joins are shared, not duplicated
    np.testing.assert_allclose(four.breakpoints, [0, 0.25, 0.5, 0.75, 1.0], atol=1e-15)
    t = np.linspace(0.0, 1.0, 201)
    np.testing.assert_allclose(four.control_at(t), known.u(t), atol=1e-6)
    np.testing.assert_allclose(four.state_at(t), known.x(t), atol=1e-8)


# -- warm start and build reuse -----------------------------------------------------------------


@pytest.mark.parametrize("method", [m for m in ALL if is_direct(m) or m == "python-control"])
def test_warm_start_from_a_solution(method):
    # The Mayer problem takes several iterations (IPOPT 6-10, SLSQP 11) from the
    # default guess; restarting from its own optimum must not take more.
    ocp, _ = mayer_problem()
    N = MAYER_NODES.get(method, 8)
    cold = solve(ocp, method=method, nodes=N, verify=False)
    warm = solve(ocp, method=method, nodes=N, verify=False, guess=cold)
    assert cold.success and warm.success
    assert warm.cost == pytest.approx(cold.cost, abs=1e-7)
    assert warm.stats["iterations"] <= cold.stats["iterations"]
    # A guess from another method (another transcription) also lands on this optimum.
    other = solve(ocp, method="lgl", nodes=12, verify=False)
    cross = solve(ocp, method=method, nodes=N, verify=False, guess=other)
    assert cross.success and cross.cost == pytest.approx(cold.cost, abs=1e-7)


def parametric_double_integrator():
    """Double integrator with a cost weight ``c``: J* = 12 c d^2 / T^3 (time and
    distance scaling of the T = 1, d = 1 optimum). Fresh callables, so a fresh NLP."""
    return OCP(
        n_x=2,
        n_u=1,
        dynamics=lambda t, x, u, p: ca.vertcat(x[1], u[0]),
        running_cost=lambda t, x, u, p: p["c"] * u[0] ** 2,
        t_final=1.0,
        x_initial=[0.0, 0.0],
        x_final=[1.0, 0.0],
        parameters={"c": 1.0},
    )


def discrete_di_cost(method, options):
    """The method's optimum on the T = 1 double integrator (its own discretisation)."""
    if method == "trapezoid":
        return trapezoid_double_integrator_cost(options["nodes"])
    if method == "multiple-shooting":
        return multiple_shooting_double_integrator_cost(options["nodes"])
    return 12.0


@pytest.mark.parametrize("method", [m for m in ALL if is_direct(m) or m == "indirect"])
def test_build_once_then_reuse_for_new_numbers(method):
    ocp = parametric_double_integrator()
    options = {**di_case(method).options, "verify": False}
    base = discrete_di_cost(method, options)
    first = solve(ocp, method=method, **options)
    assert first.stats["build_time_s"] > 0
    assert first.cost == pytest.approx(base, rel=1e-8)
    # symbolic="auto" (the default) builds the NLP as MX, and once more as SX for the
    # solve after AUTO_MX_SOLVES; both graphs give the same optimum.
    direct = is_direct(method)
    assert first.stats.get("graph") == ("mx" if direct else None)
    # Every discretisation here scales exactly like the continuous problem: time by T
    # (J ~ 1/T^3), distance by d (J ~ d^2), and linearly with the weight c.
    for k, (changes, factor) in enumerate(
        [
            (dict(t_final=2.0), 1 / 8),
            (dict(parameters={"c": 3.0}), 3.0),
            (dict(x_final=[2.0, 0.0]), 4.0),
            (dict(t_final=0.5, parameters={"c": 0.5}), 0.5 * 8),
        ],
        start=1,
    ):
        sol = solve(ocp.replace(**changes), method=method, **options)
        promoted = direct and k == AUTO_MX_SOLVES
        assert (sol.stats["build_time_s"] > 0) == promoted, changes
        if direct:
            assert sol.stats["graph"] == ("mx" if k < AUTO_MX_SOLVES else "sx"), changes
        assert sol.success, (changes, sol.status)
        assert sol.cost == pytest.approx(base * factor, rel=1e-8), changes
        assert sol.t_final == pytest.approx(changes.get("t_final", 1.0))


@pytest.mark.parametrize("method", [m for m in ALL if issubclass(methods.get_method(m), DirectMethod)])
def test_warm_start_from_a_neighbour_of_the_same_nlp(method):
    # |u| <= 5 is active (the unbounded optimum is u = 6 - 12 t): the bound
    # multipliers matter. The weight c scales the cost and every multiplier but not
    # the optimal trajectory, so a warm start from c = 1 for c = 1.5 is exact in the
    # primal and off by 50 % in the duals.
    ocp = parametric_double_integrator().replace(u_bounds=([-5.0], [5.0]))
    options = {**di_case(method).options, "verify": False}
    first = solve(ocp, method=method, **options)
    assert first.success, first.status
    assert first.stats["dual_warm_start"] is False
    nb = ocp.replace(parameters={"c": 1.5})
    warm = solve(nb, method=method, guess=first, **options)
    cold = solve(nb, method=method, guess=first, dual_warm_start=False, **options)
    assert warm.stats["dual_warm_start"] is True and cold.stats["dual_warm_start"] is False
    assert warm.success and cold.success, (warm.status, cold.status)
    assert warm.cost == pytest.approx(1.5 * first.cost, rel=1e-7)
    assert warm.cost == pytest.approx(cold.cost, rel=1e-7)
    assert warm.stats["iterations"] < cold.stats["iterations"]
    # Another structure (another mesh) is a primal guess only.
    other = solve(nb, method=method, guess=first, **{**options, "nodes": options.get("nodes", 40) + 2})
    assert other.stats["dual_warm_start"] is False and other.success


@pytest.mark.parametrize("method", ["lgl", "multiple-shooting"])
def test_compiled_nlp_gives_the_same_optimum(method):
    # compile=True evaluates the same NLP through C code compiled by gcc: the iterates,
    # and so the optimum, equal those of CasADi's virtual machine to rounding.
    ocp = parametric_double_integrator().replace(u_bounds=([-5.0], [5.0]))
    options = {**di_case(method).options, "verify": False}
    compiled = solve(ocp, method=method, compile=True, **options)
    plain = solve(ocp, method=method, **options)
    assert compiled.success and plain.success
    assert compiled.stats["iterations"] == plain.stats["iterations"]
    assert compiled.cost == pytest.approx(plain.cost, rel=1e-12)
    np.testing.assert_allclose(compiled.x, plain.x, rtol=0, atol=1e-10)
