"""Every method on the hopper's seed-umax15: the same local optimum, and the indirect
solve, warm-started from LGR, converging to it and verifying."""

import numpy as np
import pytest

from hopmodel import flight_ocp, paper_scenario
from methods import available_methods, solve

#: Slow: solves, subprocesses or studies (CI runs them; `pytest -m "not slow"` skips them).
pytestmark = pytest.mark.slow

# The finest setting each direct method gets here, chosen so that its discretisation
# error on this problem (saturated controls: kinks, so algebraic convergence) is well
# inside the 1e-3 agreement asked for: measured relative cost errors against the
# indirect solution are lgl 2e-5, lg 3e-6, lgr 8e-6, cgl 4e-5, hermite-simpson 1e-6,
# trapezoid 2e-4, multiple-shooting 4e-4.
FINEST = {
    "lgl": {"nodes": 40},
    "lg": {"nodes": 40},
    "lgr": {"nodes": 40},
    "cgl": {"nodes": 40},
    "hermite-simpson": {"nodes": 40},
    "trapezoid": {"nodes": 80},
    "multiple-shooting": {"nodes": 80, "symbolic": "mx"},
}
DIRECT = [m for m in available_methods() if m not in ("indirect", "python-control")]


@pytest.fixture(scope="module")
def ocp():
    return flight_ocp(paper_scenario("seed").replace(u_max=15))


@pytest.fixture(scope="module")
def reference(ocp):
    return solve(ocp, method="indirect")


def test_every_direct_method_has_a_setting_here():
    assert set(DIRECT) <= set(FINEST), f"add the new method(s) {set(DIRECT) - set(FINEST)} to FINEST"


def test_indirect_from_lgr_converges_and_verifies(reference):
    assert reference.success and reference.verified, reference.verification.message
    assert reference.extras["warm_start"]["method"] == "lgr"
    assert reference.costate is not None
    assert reference.verification.terminal_error < 1e-8


@pytest.mark.parametrize("method", DIRECT)
def test_direct_methods_agree_with_the_indirect_optimum(ocp, reference, method):
    sol = solve(ocp, method=method, **FINEST[method])
    assert sol.success, sol.status
    assert abs(sol.cost - reference.cost) / reference.cost < 1e-3, (method, sol.cost, reference.cost)
    # The same local optimum, not only the same cost: the trajectories coincide.
    t = np.linspace(0, ocp.t_final, 101)
    assert np.max(np.abs(sol.state_at(t) - reference.state_at(t))) < 2e-2  # rad
