"""methods.tvlqr: the gains against the closed-form Riccati solution, and closed-loop
runs against the LQ optimum they must reproduce."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

import hopmodel
from methods import OCP, solve
from methods.tracking import tvlqr

A, B, QW, RW, QF, T, X0 = -0.5, 2.0, 3.0, 0.5, 4.0, 2.0, 1.0


def _scalar(x0=X0):
    """x' = a x + b u, J = qf x(T)^2 + integral q x^2 + r u^2 dt, x(T) free."""
    return OCP(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: A * x[0] + B * u[0],
        running_cost=lambda t, x, u: QW * x[0] ** 2 + RW * u[0] ** 2,
        terminal_cost=lambda tf, xf: QF * xf[0] ** 2,
        t_final=T,
        x_initial=[x0],
    )


def riccati_closed_form(t):
    """P(t) of -P' = 2 a P + q - (b^2 / r) P^2, P(T) = qf: with the roots s1 > 0 > s2 of
    the right side and beta = sqrt(a^2 + b^2 q / r), P relaxes from qf to s1 as
    exp(-2 beta (T - t))."""
    beta = math.sqrt(A**2 + B**2 * QW / RW)
    s1, s2 = RW * (A + beta) / B**2, RW * (A - beta) / B**2
    e = math.exp(-2 * beta * (T - t))
    return (s1 * (QF - s2) - s2 * (QF - s1) * e) / ((QF - s2) - (QF - s1) * e)


@pytest.fixture(scope="module")
def plan():
    ocp = _scalar()
    sol = solve(ocp, "lgl", nodes=30, tol=1e-12)
    assert sol.verified
    return ocp, sol


def test_gain_matches_closed_form_riccati(plan):
    ocp, sol = plan
    tr = tvlqr(sol, ocp, Q=QW, R=RW, Qf=QF)
    assert tr.qf_source == "given"
    for t in np.linspace(0.0, T, 11):
        K = tr.K(t)
        assert K.shape == (1, 1)
        assert K[0, 0] == pytest.approx(B * riccati_closed_form(t) / RW, rel=1e-6)
    # The plan's own cost is the value function at the start.
    assert sol.cost == pytest.approx(riccati_closed_form(0.0) * X0**2, rel=1e-6)


@pytest.mark.parametrize("delta", [0.3, -0.8])
def test_closed_loop_from_a_perturbed_start_is_the_lq_optimum(plan, delta):
    """With the problem's own weights, u = u_ref - K (x - x_ref) is the optimal feedback
    -K x (u_ref = -K x_ref on the plan), so a run from x0 + delta costs P(0) (x0 + delta)^2."""
    ocp, sol = plan
    tr = tvlqr(sol, ocp, Q=QW, R=RW, Qf=QF)
    run = tr.simulate(x0=[X0 + delta])
    assert run.cost == pytest.approx(riccati_closed_form(0.0) * (X0 + delta) ** 2, rel=1e-6)
    exact = solve(_scalar(X0 + delta), "lgl", nodes=30, tol=1e-12)
    assert run.x[-1, 0] == pytest.approx(exact.x[-1, 0], rel=1e-6)
    # Open loop from the same start only carries the plan's control: a worse cost.
    assert tr.simulate(x0=[X0 + delta], feedback=False).cost > run.cost * (1 + 1e-3)
    assert run.response.states.shape == (1, run.t.size)


def test_default_final_weight_is_the_infinite_horizon_cost(plan):
    """A scalar stabilisable pair: control.lqr's S is the positive root s1."""
    ocp, sol = plan
    tr = tvlqr(sol, ocp, Q=QW, R=RW)
    beta = math.sqrt(A**2 + B**2 * QW / RW)
    assert tr.qf_source == "control.lqr"
    assert tr.Qf[0, 0] == pytest.approx(RW * (A + beta) / B**2, rel=1e-9)
    # P then stays at the stationary solution all along the flight.
    assert tr.P(0.0)[0, 0] == pytest.approx(tr.Qf[0, 0], rel=1e-8)


def test_unstabilisable_final_pair_falls_back_to_identity():
    ocp = OCP(
        n_x=2,
        n_u=1,
        dynamics=lambda t, x, u: ca.vertcat(x[0], u[0]),
        running_cost=lambda t, x, u: u[0] ** 2 + x[1] ** 2,
        t_final=1.0,
        x_initial=[1, 0],
    )
    sol = solve(ocp, "lgl", nodes=10)
    tr = tvlqr(sol, ocp, Q=1.0, R=1.0)
    assert tr.qf_source == "identity" and np.allclose(tr.Qf, 1e4 * np.eye(2))


def test_hopper_tracker_recovers_a_p0_error():
    """seed-umax15 with P0 5 % off: the tracked run lands nearer the posture than open loop,
    and the clipped control stays within u_max (the plan rides the bound on long arcs,
    where feedback cannot act, so the final weight does the work; K(T) = 1e3 /s keeps
    the fixed Runge-Kutta grid, h = 1.25 ms, inside its stability interval)."""
    sc = hopmodel.paper_scenario("seed-umax15")
    ocp = hopmodel.flight_ocp(sc)
    sol = solve(ocp, "lgl", nodes=10, segments=4, mesh="adaptive")
    assert sol.verified
    tr = tvlqr(sol, ocp, Q=1.0, R=1.0, Qf=1e3)
    assert tr.K(0.2).shape == (2, 3)
    same = tr.simulate()
    assert np.abs(same.terminal_error).max() < 2e-5
    off = ocp.replace(parameters={"P0": 1.05 * sc.P0})
    closed, opened = tr.simulate(off), tr.simulate(off, feedback=False)
    assert np.abs(closed.terminal_error).max() < 0.6 * np.abs(opened.terminal_error).max()
    assert np.abs(closed.u).max() <= sc.u_max + 1e-12


def test_bad_weights_are_refused(plan):
    ocp, sol = plan
    with pytest.raises(ValueError, match="`R` must be positive definite"):
        tvlqr(sol, ocp, Q=1.0, R=0.0)
    with pytest.raises(ValueError, match="`Q` must be a finite number, a vector of 1"):
        tvlqr(sol, ocp, Q=[1.0, 2.0], R=1.0)
    with pytest.raises(ValueError, match="`x0` must be 1 finite numbers"):
        tvlqr(sol, ocp, Q=1.0, R=1.0).simulate(x0=[1.0, 2.0])
