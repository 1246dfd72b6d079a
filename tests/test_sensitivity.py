"""methods.sensitivity: dJ*/dp and dJ*/dT against closed forms and re-solved optima."""

from __future__ import annotations

import casadi as ca
import pytest

import hopmodel
from methods import OCP, solve
from methods.sensitivity import sensitivity

from problems.classic import DIRECT_FAMILIES

K, C, T = 2.0, 3.0, 1.5


def _dyn(t, x, u, p):
    return ca.vertcat(x[1], p["k"] * u[0])


def _cost(t, x, u, p):
    return p["c"] * u[0] ** 2


def _lq(k=K, c=C, t_final=T):
    """x1' = x2, x2' = k u, J = integral c u^2 dt, from rest at 0 to rest at 1 in t_final.

    With v = k u the problem is the double integrator of cost (c / k^2) v^2, whose
    optimum is 12 / t_final^3: J* = 12 c / (k^2 t_final^3).
    """
    return OCP(
        n_x=2,
        n_u=1,
        dynamics=_dyn,
        running_cost=_cost,
        t_final=t_final,
        x_initial=[0, 0],
        x_final=[1, 0],
        parameters={"k": k, "c": c},
    )


ANALYTIC = {"k": -24 * C / (K**3 * T**3), "c": 12 / (K**2 * T**3), "t_final": -36 * C / (K**2 * T**4)}
OPTIONS = {
    "lgl": {"nodes": 12},
    "lg": {"nodes": 12},
    "lgr": {"nodes": 12},
    "cgl": {"nodes": 12},
    "trapezoid": {"nodes": 30},
    "hermite-simpson": {"nodes": 20},
    "multiple-shooting": {},
    "indirect": {},
}
#: The methods whose discrete optimum is the continuous one on this problem (cubic states,
#: linear control), so their sensitivities are the closed form's.
EXACT = ("lgl", "lg", "lgr", "cgl", "hermite-simpson", "indirect")


@pytest.mark.parametrize("method", EXACT)
def test_lq_sensitivities_match_closed_form(method):
    sol = solve(_lq(), method, **OPTIONS[method])
    assert sol.success
    d = sensitivity(sol)
    assert set(d) == set(ANALYTIC)
    for name, exact in ANALYTIC.items():
        assert d[name] == pytest.approx(exact, rel=1e-5), name


def _central(ocp, method, sol, change, h, **options):
    """Central finite difference of the re-solved optimum, ``change(ocp, delta) -> OCP``."""
    up = solve(change(ocp, h), method, guess=sol, **options).cost
    down = solve(change(ocp, -h), method, guess=sol, **options).cost
    return (up - down) / (2 * h)


CHANGES = {
    "k": lambda o, d: o.replace(parameters={"k": K + d}),
    "c": lambda o, d: o.replace(parameters={"c": C + d}),
    "t_final": lambda o, d: o.replace(t_final=T + d),
}


@pytest.mark.parametrize("method", DIRECT_FAMILIES)
def test_lq_sensitivities_match_finite_differences(method):
    """Each transcription's own optimum (trapezoid's differs from the continuous one)."""
    ocp = _lq()
    opts = {**OPTIONS[method], "tol": 1e-12}
    sol = solve(ocp, method, **opts)
    d = sensitivity(sol, ocp)
    for name, change in CHANGES.items():
        assert d[name] == pytest.approx(_central(ocp, method, sol, change, 1e-4, **opts), rel=1e-5), name


@pytest.mark.parametrize("scenario", ["seed-umax15", "seed-T1"])
def test_hopper_sensitivities_match_finite_differences(scenario):
    """On the paper's scenarios with the rate bound active: P0 is the OCP parameter,
    T the fixed final time (hopmodel.flight_ocp). The derivative is the fixed mesh's
    (its solution need not verify: the bound switches between its nodes)."""
    sc = hopmodel.paper_scenario(scenario)
    ocp = hopmodel.flight_ocp(sc)
    opts = {"nodes": 10, "segments": 4, "tol": 1e-12}
    sol = solve(ocp, "lgl", **opts)
    assert sol.success and abs(sol.u).max() == pytest.approx(sc.u_max, rel=1e-6)
    d = sensitivity(sol, ocp)
    assert set(d) == {"P0", "t_final"}
    fd_p0 = _central(ocp, "lgl", sol, lambda o, h: o.replace(parameters={"P0": sc.P0 + h}), 1e-5, **opts)
    fd_t = _central(ocp, "lgl", sol, lambda o, h: o.replace(t_final=sc.T + h), 1e-4, **opts)
    assert d["P0"] == pytest.approx(fd_p0, rel=1e-5)
    assert d["t_final"] == pytest.approx(fd_t, rel=1e-5)


def test_names_select_and_are_checked():
    sol = solve(_lq(), "lgl", nodes=8)
    assert list(sensitivity(sol, names=["c"])) == ["c"]
    with pytest.raises(ValueError, match="`names`: unknown name 'P0'"):
        sensitivity(sol, names=["P0"])
    free = OCP(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: u,
        running_cost=lambda t, x, u: 1 + u[0] ** 2,
        t_final=None,
        t_final_bounds=(0.1, 5),
        x_initial=[0],
        x_final=[1],
    )
    with pytest.raises(ValueError, match="free final time"):
        sensitivity(solve(free, "lgl", nodes=8), names=["t_final"])


def test_solution_without_multipliers_is_refused():
    sol = solve(_lq(), "lgl", nodes=8)
    sol.extras.pop("nlp_point")
    with pytest.raises(ValueError, match="carries no NLP multipliers"):
        sensitivity(sol)
