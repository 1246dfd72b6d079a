"""The cost error estimate of :mod:`methods.optimality`, against known optima.

The bounded double integrator (``x'' = u``, ``|u| <= 5``, problems.classic) has the
closed-form optimum ``J* = 25 (2a + 2c/3) = 12.0900555`` with ``u = 5`` on ``[0, a]``,
``a = 0.11270``, linear to ``-5`` at ``1 - a``, and ``-5`` after. Held on its bound on
``[0, a + d]`` (a saturated arc fixed one segment too far), a transcription whose
polynomials are exact for the arcs (degree 7 for a linear control) still solves
consistently and verifies, at a cost above ``J*`` by an amount that only the optimality
residual shows: ``1/2 int H_u^2 / H_uu`` over where the control could move.
"""

import pytest

import problems
from methods import solve
from methods.optimality import cost_shortfall
from problems import classic


def held_too_long(method, d):
    ocp, known, (a, b) = classic.bounded_double_integrator(5.0)
    breaks = [0.0, a + d, b, 1.0]
    sol = solve(ocp, method=method, mesh="fixed", nodes=[8, 8, 8], segments=breaks, bound_arcs=[[1], [0], [-1]])
    return sol, breaks, known.cost


@pytest.mark.parametrize("method", ["lgl", "lgr"])
@pytest.mark.parametrize("d", [0.01, 0.03])
def test_the_cost_of_a_control_held_on_its_bound_too_long_is_estimated(method, d):
    """The excess over the closed-form optimum (5.8e-5 at d = 0.01, 1.7e-3 at 0.03) is
    estimated within 20 % (the estimate is second order in the control's error), and
    at least 99 % of it lies on the arc held too long, in the part on a bound the
    control should leave (``split``: what moving the junction removes)."""
    sol, breaks, J = held_too_long(method, d)
    assert sol.verified, sol.verification.message
    excess = sol.cost - J
    assert excess > 1e-5
    lost = cost_shortfall(sol, breaks)
    assert lost.shape == (3,)
    assert lost.sum() == pytest.approx(excess, rel=0.2)
    parts = cost_shortfall(sol, breaks, split=True)
    assert parts.shape == (3, 2)
    assert parts.sum(axis=1) == pytest.approx(lost, rel=1e-12, abs=1e-15)
    assert parts[0, 1] >= 0.99 * lost.sum()


def test_at_the_junctions_nothing_is_lost():
    """Breaks at the closed-form junctions: each arc is one polynomial the scheme
    integrates exactly, and LGR's cost is J* to the solver's precision; so is the
    estimate (below 1e-8, as the excess is)."""
    sol, breaks, J = held_too_long("lgr", 0.0)
    assert sol.verified
    assert abs(sol.cost - J) < 1e-8
    assert 0.0 <= cost_shortfall(sol, breaks).sum() < 1e-8


def test_no_estimate_where_a_state_bound_is_active():
    """Bryson and Denham's arc holds x on its bound: the bound's multiplier enters the
    adjoint equation, which the estimate leaves out, so it declines (None) rather than
    report the costate's jump as lost cost."""
    p = problems.get("bryson-denham")
    breaks = [0.0, p.switches["entry"], p.switches["exit"], 1.0]
    sol = solve(p.ocp, method="lgr", mesh="fixed", nodes=8, segments=breaks, state_arcs=[[0, 0], [1, 0], [0, 0]])
    assert sol.verified and abs(sol.cost - p.optimum) < 1e-8
    assert cost_shortfall(sol, breaks) is None


def test_the_adaptive_loop_records_the_estimate_and_the_option_is_checked():
    """With free knots, LGL's rule judges the cost too (mesh_history's cost_error, the
    sum over segments), to mesh_cost_tol; LGR's does not (its cost converges like the
    square of its state error), and None turns it off. Bad values are errors naming
    the option."""
    ocp, known, _ = classic.bounded_double_integrator(5.0)
    sol = solve(ocp, method="lgl", mesh="adaptive", knots="free", mesh_tol=1e-9)
    last = sol.stats["mesh_history"][-1]
    assert sol.verified and sol.stats["mesh_outcome"] == "converged", sol.stats["mesh_status"]
    assert 0.0 <= last["cost_error"] <= 1e-9
    assert abs(sol.cost - known.cost) / known.cost < 1e-9
    off = solve(ocp, method="lgl", mesh="adaptive", knots="free", mesh_tol=1e-9, mesh_cost_tol=None)
    assert all("cost_error" not in row for row in off.stats["mesh_history"])
    lgr = solve(ocp, method="lgr", mesh="adaptive", mesh_tol=1e-9)
    assert all("cost_error" not in row for row in lgr.stats["mesh_history"])
    for bad in (0, 1.5, -1e-9, "tight"):
        with pytest.raises((ValueError, TypeError), match="mesh_cost_tol"):
            solve(ocp, method="lgl", mesh="adaptive", mesh_cost_tol=bad)


@pytest.mark.parametrize("method", ["lgl", "cgl"])
@pytest.mark.parametrize("name", ["bounded-double-integrator", "cart-pole"])
def test_lobatto_free_knots_reach_the_optimum_at_the_default_mesh_tol(name, method):
    """LGL and CGL, knots="free", default mesh_tol (1e-7): the bounded double integrator
    (closed form) and Kelly's cart-pole swing-up (two transcriptions agreeing) within
    1e-8 of J*, verified, in at most 4 solves. On the state errors alone the cart-pole
    stops 9.5e-5 above its optimum, and with the cost judged but the NLP solved to
    mesh_tol / 10 only, the bounded double integrator ends 1.8e-8 above J* after 7 (its
    knots 4e-4 off the junctions, where the cost is flat to them); each NLP is now
    solved to mesh_cost_tol / 10."""
    p = problems.get(name)
    sol = solve(p.ocp, method=method, mesh="adaptive", knots="free")
    assert sol.verified and sol.stats["mesh_outcome"] == "converged", sol.stats["mesh_status"]
    assert abs(sol.cost - p.optimum) / abs(p.optimum) < 1e-8
    assert len(sol.stats["mesh_history"]) <= 4
