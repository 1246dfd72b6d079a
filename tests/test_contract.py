"""The Solution contract of api.md, held by every registered method.

One module-scoped fixture solves one problem per method in
``methods.available_methods()`` (collected at import, so a new method is checked
the moment it is registered). The problem has ``n_x = 2 != n_u = 1`` and a
non-polynomial solution, so transposed arrays and interpolants that only happen
to be exact on polynomials both show.
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

import methods
from methods import OCP, Solution, Verification, solve

ALL = methods.available_methods()

#: Small meshes: the contract does not depend on accuracy.
OPTIONS = {
    "lgl": {"nodes": 8},
    "lg": {"nodes": 8},
    "lgr": {"nodes": 8},
    "cgl": {"nodes": 8},
    "trapezoid": {"nodes": 10},
    "hermite-simpson": {"nodes": 6},
    "multiple-shooting": {"nodes": 5},
    "python-control": {"nodes": 10},
}

STATS_KEYS = {"solve_time_s", "build_time_s", "iterations", "n_variables", "n_constraints", "method", "options"}
VERIFICATION_FIELDS = {
    "terminal_error",
    "boundary_error",
    "max_state_deviation",
    "cost_reintegrated",
    "cost_error",
    "invariant_drift",
    "path_violation",
    "state_bound_violation",
    "control_overshoot",
    "tol",
    "passed",
    "message",
}


def oscillator():
    """``x1' = x2``, ``x2' = -x1 + u``, ``J = int_0^1 (x1^2 + x2^2 + u^2) dt``, ``x(0) = (1, 0)``,
    ``x(1)`` free: smooth, unconstrained, non-polynomial, so every method accepts it."""
    return OCP(
        n_x=2,
        n_u=1,
        dynamics=lambda t, x, u: ca.vertcat(x[1], -x[0] + u[0]),
        running_cost=lambda t, x, u: x[0] ** 2 + x[1] ** 2 + u[0] ** 2,
        t_final=1.0,
        x_initial=[1.0, 0.0],
        x_final=[None, None],
        name="oscillator",
    )


@pytest.fixture(scope="module", params=ALL)
def solved(request):
    method = request.param
    ocp = oscillator()
    options = OPTIONS.get(method, {})
    return method, options, ocp, solve(ocp, method=method, **options)


def test_fields_and_types(solved):
    method, _, ocp, sol = solved
    assert isinstance(sol, Solution)
    assert isinstance(sol.success, bool) and isinstance(sol.status, str) and sol.status
    assert isinstance(sol.cost, float) and math.isfinite(sol.cost)
    assert sol.method == method
    assert sol.ocp is ocp
    assert sol.t_final == ocp.t_final
    assert isinstance(sol.extras, dict)
    assert method in sol.summary() and sol.status in sol.summary()


def test_node_arrays_have_the_documented_shapes(solved):
    _, _, ocp, sol = solved
    K = sol.t.shape[0]
    assert K >= 2
    assert sol.t.shape == (K,)
    assert sol.x.shape == (K, ocp.n_x)
    assert sol.u.shape == (K, ocp.n_u)
    for a in (sol.t, sol.x, sol.u):
        assert a.dtype == float and np.all(np.isfinite(a))
    # The nodes span the horizon, in order, and start at the fixed initial state.
    assert sol.t[0] == 0.0
    assert sol.t[-1] == pytest.approx(sol.t_final, rel=1e-14)
    assert np.all(np.diff(sol.t) > 0)
    np.testing.assert_allclose(sol.x[0], [1.0, 0.0], atol=1e-12)


def test_costate_shape_and_content(solved):
    method, _, ocp, sol = solved
    if methods.get_method(method).has_costate:
        assert sol.costate is not None, f"{method} declares a costate estimate (has_costate)"
    else:
        assert sol.costate is None, f"{method} declares no costate estimate (has_costate False)"
    if sol.costate is None:
        return
    assert sol.costate.shape == (sol.t.size, ocp.n_x)
    assert np.all(np.isfinite(sol.costate))
    assert not np.all(sol.costate == 0.0)
    # x(1) free and no terminal cost: lam(1) = dM/dx = 0 (transversality), while
    # lam(0) = dJ*/dx0 is not zero for this problem. 1e-4: LGL's end costates are its
    # least accurate (the discrete transversality holds only approximately; measured
    # 1.4e-5 at 8 nodes, lg/lgr/indirect below 1e-9).
    np.testing.assert_allclose(sol.costate[-1], 0.0, atol=1e-4)
    assert np.max(np.abs(sol.costate[0])) > 0.1


def test_stats(solved):
    method, options, _, sol = solved
    assert STATS_KEYS <= set(sol.stats)
    s = sol.stats
    assert s["method"] == method
    assert isinstance(s["solve_time_s"], float) and s["solve_time_s"] > 0
    assert isinstance(s["build_time_s"], float) and s["build_time_s"] >= 0
    assert isinstance(s["iterations"], int) and s["iterations"] >= 0
    assert isinstance(s["n_variables"], int) and s["n_variables"] >= sol.x.size
    assert isinstance(s["n_constraints"], int) and s["n_constraints"] > 0
    assert isinstance(s["options"], dict)
    for k, v in options.items():  # the options given are reported as used
        assert s["options"][k] == v


def test_verification_fields(solved):
    _, _, _, sol = solved
    v = sol.verification
    assert isinstance(v, Verification)
    assert VERIFICATION_FIELDS <= {f.name for f in dataclasses.fields(v)}
    assert v.tol == 1e-6  # the default verify_tol
    assert isinstance(v.passed, bool) and isinstance(v.message, str)
    assert (v.message == "ok") == v.passed
    for name in VERIFICATION_FIELDS - {"invariant_drift", "passed", "message"}:
        assert math.isfinite(getattr(v, name)), name
    assert v.invariant_drift == {}  # the oscillator declares no invariants
    assert v.boundary_error == 0.0  # no fixed final state
    flat = v.as_dict()
    assert "invariant_drift" not in flat and flat["cost_error"] == v.cost_error


def test_verified_implies_success(solved):
    _, _, _, sol = solved
    if sol.verified:
        assert sol.success
        # ... and verified means the re-integrated cost is the reported one.
        assert abs(sol.verification.cost_reintegrated - sol.cost) <= sol.verification.tol * max(1, abs(sol.cost))
    assert sol.success, sol.status  # an easy problem: every method converges


def test_interpolants_accept_scalar_and_array_times(solved):
    _, _, ocp, sol = solved
    assert sol.state_at(0.3).shape == (ocp.n_x,)
    assert sol.control_at(0.3).shape == (ocp.n_u,)
    assert sol.state_at(np.float64(0.3)).shape == (ocp.n_x,)
    t = np.linspace(0.0, sol.t_final, 7)
    assert sol.state_at(t).shape == (7, ocp.n_x)
    assert sol.control_at(t).shape == (7, ocp.n_u)
    assert sol.state_at([0.1, 0.2]).shape == (2, ocp.n_x)
    # A scalar gives the same numbers as an array (scalars may take a faster path),
    # at the nodes and segment joins too.
    ts = np.concatenate([[0.3], sol.t, np.linspace(0.0, sol.t_final, 13)])
    for at in (sol.state_at, sol.control_at):
        np.testing.assert_allclose(np.vstack([at(float(ti)) for ti in ts]), at(ts), rtol=0, atol=1e-12)
        np.testing.assert_allclose(at(0.3), at(np.array([0.3]))[0], rtol=0, atol=1e-12)
    # Unsorted input is evaluated point by point, not sorted behind the caller's back.
    ts = np.array([0.9, 0.1, 0.5])
    np.testing.assert_allclose(sol.state_at(ts), np.vstack([sol.state_at(ti) for ti in ts]), atol=1e-12)


def test_state_interpolant_reproduces_the_nodes(solved):
    method, _, _, sol = solved
    at_nodes = sol.state_at(sol.t)
    if method == "lg":
        # Gauss: the end state is X_0 + h sum w_i f_i (quadrature), not a point of the
        # state polynomial (which is built on -1 and the interior Gauss points), so
        # state_at(t_f) is the polynomial's extrapolation and agrees with x(t_f) only
        # to the discretisation error; every other node is on the polynomial.
        np.testing.assert_allclose(at_nodes[:-1], sol.x[:-1], rtol=0, atol=1e-12)
        assert np.max(np.abs(at_nodes[-1] - sol.x[-1])) < 1e-6
    elif method == "hermite-simpson":
        # Grid points lie on the cubic Hermite spline by construction, midpoints by the
        # Hermite constraint (to solver tolerance).
        np.testing.assert_allclose(at_nodes[::2], sol.x[::2], rtol=0, atol=1e-12)
        np.testing.assert_allclose(at_nodes[1::2], sol.x[1::2], rtol=0, atol=1e-8)
    else:
        np.testing.assert_allclose(at_nodes, sol.x, rtol=0, atol=1e-10)


def test_control_interpolant_reproduces_the_nodes(solved):
    # For every method the node controls are values of its control interpolant (for
    # non-collocated ends of LG / LGR and the last shooting node that is the documented
    # definition; elsewhere the interpolant passes through the NLP's controls).
    _, _, _, sol = solved
    np.testing.assert_allclose(sol.control_at(sol.t), sol.u, rtol=0, atol=1e-10)


def test_interpolants_are_close_to_a_reference(solved):
    # Independent of the method's own mesh: compare with a fine LGL solution, whose
    # error is ~1e-13 at 30 nodes for this smooth problem; each method's own mesh
    # error bounds the agreement (trapezoid O(h^2) with h = 0.1 is the loosest).
    method, _, ocp, sol = solved
    ref = _reference(ocp)
    t = np.linspace(0.0, 1.0, 37)
    tol = {"trapezoid": 5e-3, "python-control": 5e-3, "multiple-shooting": 5e-2, "cgl": 1e-3}.get(method, 1e-4)
    assert np.max(np.abs(sol.state_at(t) - ref.state_at(t))) < tol
    assert abs(sol.cost - ref.cost) < tol


_REF = {}


def _reference(ocp):
    if "ref" not in _REF:
        _REF["ref"] = solve(ocp, method="lgl", nodes=30, verify=False)
    return _REF["ref"]


def test_initial_costate_is_the_cost_sensitivity(solved):
    # lam(0) = dJ*/dx(0) (the costate is the gradient of the optimal cost-to-go). The
    # oscillator is linear-quadratic, so J*(x0) is a quadratic form and a central
    # difference of the method's own optimal costs is exact up to solver tolerance.
    method, options, ocp, sol = solved
    if sol.costate is None:
        pytest.skip(f"{method} yields no costate")
    eps = 1e-2
    grad = []
    for i in range(ocp.n_x):
        J = []
        for sign in (1, -1):
            x0 = np.array(ocp.x_initial, dtype=float)
            x0[i] += sign * eps
            J.append(solve(ocp.replace(x_initial=list(x0)), method=method, verify=False, **options).cost)
        grad.append((J[0] - J[1]) / (2 * eps))
    # LGL's end costates carry the discrete transversality error (1.4e-5 at 8 nodes,
    # as at t_f above); measured lg 3e-14, lgr 4e-8, indirect 2e-11.
    np.testing.assert_allclose(sol.costate[0], grad, rtol=0, atol=1e-4 if method == "lgl" else 1e-6)


@pytest.mark.parametrize("method", ALL)
def test_capabilities_are_declared_and_agree_with_the_options(method):
    # A registered method is ranked by what it declares: a rank of 0 would put it
    # below every known method when the comparison report picks a reference.
    cls = methods.get_method(method)
    assert isinstance(cls.rank, int) and cls.rank >= 1, f"{method} declares no convergence `rank`"
    assert isinstance(cls.has_costate, bool) and isinstance(cls.own_mesh, bool)
    assert cls.adaptive_mesh == ("mesh" in cls.options), "`adaptive_mesh` disagrees with the `mesh` option"
    # A method sizing its own mesh has no adaptive-mesh option to steer.
    assert not (cls.own_mesh and cls.adaptive_mesh)


@pytest.mark.parametrize("method", ALL)
def test_the_old_name_order_warns_and_reads_rank(method):
    # Method.order was renamed Method.rank (issue 24): the old name still reads the
    # rank, on the class and on an instance, with a FutureWarning.
    cls = methods.get_method(method)
    with pytest.warns(FutureWarning, match=r"Method\.order is renamed Method\.rank"):
        assert cls.order == cls.rank
    with pytest.warns(FutureWarning, match=r"Method\.order is renamed Method\.rank"):
        assert cls().order == cls.rank


def test_a_subclass_declaring_the_old_name_order_is_ranked_by_it():
    with pytest.warns(FutureWarning, match=r"Old declares `order`, renamed `rank`"):

        class Old(methods.Method):
            name = "old"
            order = 3

    assert Old.rank == 3
    with pytest.warns(FutureWarning, match=r"Method\.order is renamed Method\.rank"):
        assert Old.order == 3
    with pytest.warns(FutureWarning, match=r"Method\.order is renamed Method\.rank"):
        assert Old().order == 3


def test_a_guess_from_another_horizon_is_stretched_onto_this_one():
    # rescale_time is the one time map of every warm start (Guess.from_user, the
    # feasibility analyses, a resumed study chain): the same fraction of each horizon.
    from methods.guess import Guess, rescale_time

    ocp = oscillator()
    sol = solve(ocp, method="lgl", nodes=8, verify=False)  # on [0, 1] s
    longer = ocp.replace(t_final=2.5)
    g = Guess.from_user(longer, sol)
    assert g.t_final == 2.5
    np.testing.assert_allclose(g.x([0.0, 1.25, 2.5]), sol.state_at(np.array([0.0, 0.5, 1.0])), atol=1e-14)
    np.testing.assert_allclose(g.u([2.5]), sol.control_at(np.array([1.0])), atol=1e-14)
    f = np.sin
    assert rescale_time(f, 2.0, 2.0) is f
    assert rescale_time(f, 2.0, 4.0)(3.0) == pytest.approx(np.sin(1.5))
