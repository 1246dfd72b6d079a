"""``Solution.outcome``: how a solve ended, as data, mapped once from each solver's status.

Each outcome is produced by a real solve whose ending is known: the double integrator
converges (J* = 12), the paper's seed at 6 rad/s is infeasible under the model
(docs/model.md), one IPOPT iteration on the hopper is an iteration limit, and ``solve_bvp`` with too
few nodes allowed runs out of mesh nodes.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_bvp

from hopmodel import flight_ocp, paper_scenario
from methods import OCP, Outcome, solve
from methods.outcome import IPOPT_OUTCOMES, outcome_of
from studies.records import outcome
from studies.screen import SCREENED_STATUS

DI = OCP(
    n_x=2,
    n_u=1,
    dynamics=lambda t, x, u: ca.vertcat(x[1], u[0]),
    running_cost=lambda t, x, u: u[0] ** 2,
    t_final=1.0,
    x_initial=[0.0, 0.0],
    x_final=[1.0, 0.0],
)


def test_a_converged_solve_is_converged():
    sol = solve(DI, method="lgl", nodes=20)
    assert sol.cost == pytest.approx(12.0, rel=1e-9)
    assert sol.outcome is Outcome.CONVERGED and sol.outcome == "converged"


def test_the_seed_at_its_stated_bound_is_infeasible():
    sol = solve(flight_ocp(paper_scenario("seed")), method="lgl", nodes=12)
    assert sol.status == "Infeasible_Problem_Detected" and sol.outcome is Outcome.INFEASIBLE
    assert outcome({"status": sol.status, "verified": False}) == "infeasible"


def test_one_iteration_is_an_iteration_limit():
    # (The double integrator is a QP that IPOPT solves in one iteration; the hopper is not.)
    sol = solve(flight_ocp(paper_scenario("seed-umax15")), method="lgl", nodes=16, max_iter=1)
    assert sol.outcome is Outcome.ITERATION_LIMIT and not sol.success
    assert outcome({"status": sol.status, "verified": False}) == "not verified"


def test_solve_bvp_out_of_mesh_nodes_is_an_iteration_limit():
    # y'' = -exp(y) on [0, 1], y = 0 at both ends (the Bratu problem), with room for
    # no more nodes than it starts from at a tolerance it cannot reach there.
    x = np.linspace(0.0, 1.0, 5)
    res = solve_bvp(
        lambda x, y: np.vstack([y[1], -np.exp(y[0])]),
        lambda a, b: np.array([a[0], b[0]]),
        x,
        np.zeros((2, x.size)),
        tol=1e-12,
        max_nodes=6,
    )
    assert res.status == 1
    assert outcome_of(res.message, res.success) is Outcome.ITERATION_LIMIT
    done = solve_bvp(
        lambda x, y: np.vstack([y[1], -np.exp(y[0])]), lambda a, b: np.array([a[0], b[0]]), x, np.zeros((2, x.size))
    )
    assert done.status == 0 and outcome_of(done.message, done.success) is Outcome.CONVERGED


@pytest.mark.parametrize(
    "status",
    [
        "Restoration_Failed",
        "Error_In_Step_Computation",
        "Invalid_Number_Detected",
        "Diverging_Iterates",
        "not solved",
        "",
    ],
)
def test_every_other_status_is_a_failure(status):
    assert outcome_of(status) is Outcome.FAILED
    assert outcome_of(status, success=False) is Outcome.FAILED


def test_the_mapping_reads_the_solver_text_only():
    # hopstudy's own additions after ";" do not change what the solver said; a converged
    # message that hopstudy then rejects (success False) is no convergence.
    assert outcome_of("Infeasible_Problem_Detected; t_final outside its bounds") is Outcome.INFEASIBLE
    assert outcome_of("The algorithm converged to the desired accuracy.; t_final lies outside", False) is Outcome.FAILED
    assert set(IPOPT_OUTCOMES.values()) == set(Outcome) - {Outcome.FAILED}
    assert outcome({"status": SCREENED_STATUS, "verified": False}) == "infeasible"
