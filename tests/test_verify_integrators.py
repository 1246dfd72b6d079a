"""Verification's two re-integrators, CasADi's CVODES (the default) and scipy's DOP853,
against closed-form trajectories and against each other on the hopper."""

import casadi as ca
import numpy as np
import pytest

import methods.reintegrate as mreint
import methods.verification as mverify
from hopmodel import flight_ocp, paper_scenario
from methods import OCP, Solution, solve, verify

#: Both integrators run at rtol = atol = 1e-10; over the hopper's half-second flights
#: their global errors stay within this (an agreement, not an accuracy claim).
AGREE = 1e-8


def _clipped_double_integrator(u_max=4.0):
    """``x1' = x2``, ``x2' = u``, ``J = int_0^1 u^2 dt`` with the hand-made control
    ``u(t) = 6 - 12 t`` (the unbounded optimum) and ``|u| <= u_max``: the applied
    control is clipped on ``[0, t1]`` and ``[1 - t1, 1]``, ``t1 = (6 - u_max) / 12``.

    Returns the OCP and ``(x(t), J)`` in closed form for the clipped control."""
    ocp = OCP(
        n_x=2,
        n_u=1,
        dynamics=lambda t, x, u: ca.vertcat(x[1], u[0]),
        running_cost=lambda t, x, u: u[0] ** 2,
        t_final=1.0,
        x_initial=[0.0, 0.0],
        x_final=[None, None],
        u_bounds=([-u_max], [u_max]),
    )
    t1 = (6.0 - u_max) / 12.0
    P = np.polynomial.Polynomial
    free = P([6.0, -12.0])
    # The applied control on its three arcs, integrated exactly arc by arc.
    arcs = [(0.0, t1, P([u_max])), (t1, 1.0 - t1, free), (1.0 - t1, 1.0, P([-u_max]))]

    def state(tq):
        tq = np.atleast_1d(np.asarray(tq, dtype=float))
        out = np.empty((tq.size, 2))
        x1 = x2 = 0.0
        for a, b, u in arcs:
            v = u.integ(lbnd=a)  # x2 - x2(a)
            q = v.integ(lbnd=a)  # x1 - x1(a) - x2(a) (t - a)
            sel = (tq >= a) & (tq <= b)
            out[sel, 1] = x2 + v(tq[sel])
            out[sel, 0] = x1 + x2 * (tq[sel] - a) + q(tq[sel])
            x1, x2 = x1 + x2 * (b - a) + q(b), x2 + v(b)
        return out

    J = sum(float((u**2).integ(lbnd=a)(b)) for a, b, u in arcs)
    return ocp, state, J, free


def _hand_made(ocp, state, J, control, t):
    return Solution(
        success=True,
        status="by hand",
        cost=J,
        t=t,
        x=state(t),
        u=control(t)[:, None],
        t_final=1.0,
        costate=None,
        stats={},
        method="by hand",
        ocp=ocp,
        state_interpolant=state,
        control_interpolant=lambda tq: np.asarray(control(np.atleast_1d(tq)), float).reshape(-1, 1),
        breakpoints=np.array([0.0, 1.0]),
    )


@pytest.mark.parametrize("integrator", ["cvodes", "scipy"])
def test_clipped_control_against_the_closed_form(integrator):
    ocp, state, J, free = _clipped_double_integrator()
    sol = _hand_made(ocp, state, J, free, np.linspace(0.0, 1.0, 2))  # a line: degree 1 on one piece
    v = verify(sol, integrator=integrator)
    assert v.reintegration == integrator
    assert v.passed, v.message
    # The exact trajectory and cost of the clipped control: both integrators reproduce them.
    assert v.terminal_error < AGREE and v.max_state_deviation < AGREE
    assert v.cost_reintegrated == pytest.approx(J, rel=AGREE)
    assert v.control_overshoot == pytest.approx((6.0 - 4.0) / 4.0)


def test_a_control_that_is_not_a_polynomial_goes_to_scipy():
    # sin on one piece with two nodes: no line reproduces it, so CVODES is not fed an
    # approximation of it; scipy integrates that piece. x' = u, J = int u^2.
    ocp = OCP(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: u[0],
        running_cost=lambda t, x, u: u[0] ** 2,
        t_final=1.0,
        x_initial=[0.0],
        x_final=[None],
    )
    t = np.array([0.0, 1.0])
    sol = Solution(
        success=True,
        status="by hand",
        cost=0.5 - np.sin(2.0) / 4,
        t=t,
        x=(1 - np.cos(t))[:, None],
        u=np.sin(t)[:, None],
        t_final=1.0,
        costate=None,
        stats={},
        method="by hand",
        ocp=ocp,
        state_interpolant=lambda tq: (1 - np.cos(np.atleast_1d(tq)))[:, None],
        control_interpolant=lambda tq: np.sin(np.atleast_1d(tq))[:, None],
    )
    v = verify(sol)
    assert v.reintegration == "scipy"
    assert v.passed and v.terminal_error < AGREE and v.cost_error < AGREE


def _solved(name, **options):
    return solve(flight_ocp(paper_scenario(name)), method="lgl", tol=1e-10, verify=False, **options)


def test_integrators_agree_on_the_hopper_where_no_bound_is_reached():
    # seed-T1 with the bounds far away: the control is smooth on each segment.
    sc = paper_scenario("seed-T1")
    ocp = flight_ocp(sc).replace(u_bounds=([-100.0, -100.0], [100.0, 100.0]))
    sol = solve(ocp, method="lgl", nodes=10, segments=2, tol=1e-10, verify=False)
    assert sol.success
    fast, ref = verify(sol, integrator="cvodes"), verify(sol, integrator="scipy")
    assert fast.reintegration == "cvodes" and ref.reintegration == "scipy"
    for name in ("terminal_error", "boundary_error", "max_state_deviation"):
        assert getattr(fast, name) == pytest.approx(getattr(ref, name), abs=AGREE), name
    assert fast.cost_reintegrated == pytest.approx(ref.cost_reintegrated, rel=AGREE)  # J = 35
    assert fast.invariant_drift["angular_momentum"] == pytest.approx(ref.invariant_drift["angular_momentum"], abs=AGREE)
    assert fast.passed == ref.passed


def test_integrators_agree_on_the_saturated_hopper():
    # lgl 2 x 20 on seed-umax15 overshoots u_max between nodes: the clipped control has
    # kinks inside the segments. CVODES at 1e-10 against DOP853 at 1e-12 (at 1e-10
    # DOP853 steps over the kinks less accurately; measured 2.6e-6 rad off on one
    # 40-node polynomial), both from the same start over the same pieces. Across the
    # kinks CVODES's global error grows to about 1e-8 (measured 1.1e-8 rad): the
    # agreement asked here is a tenth of verify_tol.
    sol = _solved("seed-umax15", nodes=20, segments=2)
    assert sol.success
    grid = mverify._comparison_grid
    pieces = [(a, b, grid(a, b, sol.t, 40)) for a, b in zip(sol.breakpoints[:-1], sol.breakpoints[1:])]
    z0 = np.concatenate([sol.x[0], [0.0]])
    _, z_fast, used_fast = mreint.reintegrate(sol, z0, pieces, "cvodes")
    _, z_ref, used_ref = mreint.reintegrate(sol, z0, pieces, "scipy", tol=1e-12)
    assert used_fast == {"cvodes"} and used_ref == {"scipy"}
    for zf, zr in zip(z_fast, z_ref):
        np.testing.assert_allclose(zf[:, :3], zr[:, :3], rtol=0, atol=0.1 * 1e-6)
        np.testing.assert_allclose(zf[:, 3], zr[:, 3], rtol=0.1 * 1e-6, atol=0)  # the cost, ~130
    # And the verdict: the clipped control misses the landing posture either way.
    assert not verify(sol).passed and not verify(sol, integrator="scipy").passed


def test_compiled_integrators_are_reused_across_solves_of_one_structure():
    sc = paper_scenario("seed-T1")
    ocp = flight_ocp(sc)
    solve(ocp, method="lgl", nodes=10, segments=2)
    built = len(mreint._INTEGRATOR_CACHE)
    # Other numbers (bounds, parameters), the same structure: nothing is compiled again.
    other = ocp.replace(u_bounds=([-7.0, -7.0], [7.0, 7.0]))
    sol = solve(other, method="lgl", nodes=10, segments=2)
    assert sol.verification.reintegration == "cvodes"
    assert len(mreint._INTEGRATOR_CACHE) == built


def test_bad_integrator_names_the_option():
    ocp = flight_ocp(paper_scenario("seed-T1"))
    with pytest.raises(ValueError, match="verify_integrator"):
        solve(ocp, method="lgl", nodes=6, verify_integrator="rk45")
    sol = solve(ocp, method="lgl", nodes=6, verify=False)
    with pytest.raises(ValueError, match="integrator"):
        verify(sol, integrator="rk45")
