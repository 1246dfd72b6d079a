"""The invariances of docs/symmetries.md, each checked by solving both problems of a pair.

The time scaling J(T, P0) = J(1, T P0) / T (unbounded rates) is exact, so two independent
solves of a related pair agree to the solver's tolerance (measured <= 3e-12 relative on an
adaptive LGL mesh); the reversal and mirror maps likewise (measured 1e-15).
"""

import math

import pytest

from hopmodel import flight_ocp, paper_scenario
from methods import solve

UNBOUNDED = paper_scenario("seed").replace(u_max=math.inf)
MESH = dict(nodes=10, segments=4, mesh="adaptive")
REL = 1e-8


def _cost(sc):
    sol = solve(flight_ocp(sc), "lgl", **MESH)
    assert sol.verified, sol.status
    return sol.cost


@pytest.mark.parametrize("q", [-0.02, 0.0, 0.03, 0.05])
def test_fig6_series_are_one_problem_scaled(q):
    # J(0.5, 2q) = J(1, q) / 0.5: fig6's T = 0.5 s point at P0 = 2q and its T = 1 s point at q.
    short = _cost(UNBOUNDED.replace(T=0.5, P0=2 * q))
    long_ = _cost(UNBOUNDED.replace(T=1.0, P0=q))
    assert short == pytest.approx(long_ / 0.5, rel=REL)


def test_zero_momentum_cost_is_inverse_in_the_flight_time():
    # At P0 = 0 the scaled momentum stays 0: T J(T, 0) is one number (fig7, unbounded).
    costs = {T: _cost(UNBOUNDED.replace(T=T, P0=0.0)) for T in (0.25, 1.0, 2.0)}
    for T, J in costs.items():
        assert T * J == pytest.approx(costs[1.0], rel=REL)


def test_bounded_scaling_scales_the_bound_too():
    # J(T, P0, u_max) = J(1, T P0, T u_max) / T; the active bound makes the optimum bang-bang
    # in places, which the adaptive mesh resolves to ~1e-8 (measured 9.9e-9).
    a = _cost(UNBOUNDED.replace(T=0.5, P0=0.02, u_max=15.0))
    b = _cost(UNBOUNDED.replace(T=1.0, P0=0.01, u_max=7.5))
    assert a == pytest.approx(b / 0.5, rel=1e-7)


def _neg(v):
    return tuple(-a for a in v)


def test_time_reversal_and_mirror_negate_the_momentum():
    sc = UNBOUNDED
    J = _cost(sc)
    reversed_ = _cost(sc.replace(P0=-sc.P0, x0_deg=sc.xT_deg, xT_deg=sc.x0_deg))
    mirrored = _cost(sc.replace(P0=-sc.P0, x0_deg=_neg(sc.x0_deg), xT_deg=_neg(sc.xT_deg)))
    assert reversed_ == pytest.approx(J, rel=REL)
    assert mirrored == pytest.approx(J, rel=REL)


def test_no_momentum_mirror_at_the_paper_postures():
    # The paper's postures are no mirror pair, so J(P0) != J(-P0): the study has no such check.
    assert abs(_cost(UNBOUNDED.replace(P0=0.05)) - _cost(UNBOUNDED.replace(P0=-0.05))) > 1.0
