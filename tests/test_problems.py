"""The benchmark problems: every optimum checked independently, to its stated tolerance.

Three kinds of check, none of them the code's own earlier output:

- a closed-form optimum: its optimal control (``known.u``, piecewise between the
  problem's ``switches``) re-integrated by ``solve_ivp`` at rtol 1e-12 reaches the
  fixed end values at the stated final time within the bounds, at the cost ``optimum``;
  where the optimum is a formula (Gramian, cycloid) it is recomputed another way;
- a direct method on an adaptive mesh, verified, lands within its measured gap of J*
  (a verified answer cannot beat J* by more than its discretisation error);
- no closed form (Goddard, cart-pole, the hopper): two independent methods agree with
  ``optimum`` to ``tolerance``.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.linalg import expm

import problems
from methods import OCP, MultiPhaseOCP, solve
from problems.suite import brachistochrone_time, moon_lander_switch, unstable_gramian_cost

CLOSED_FORM = [
    n
    for n in problems.available()
    if isinstance(problems.get(n).ocp, OCP)
    and problems.get(n).known is not None
    and problems.get(n).known.u is not None
]


def test_the_registry_has_at_least_twelve_problems_each_valid():
    names = problems.available()
    assert len(names) >= 12
    covered = set()
    for name in names:
        p = problems.get(name)
        assert p.name == name and p.reference and p.tolerance > 0
        assert p.optimum is not None, name
        covered.update(p.features)
    for tag in (
        "lq",
        "smooth",
        "bang-bang",
        "state-constraint",
        "singular-arc",
        "free-final-time",
        "nonlinear",
        "unstable",
        "hopper",
        "multi-phase",
    ):
        assert tag in covered, tag


def test_bad_fields_raise_value_errors_naming_them():
    ocp = problems.get("smooth").ocp
    with pytest.raises(ValueError, match="features"):
        problems.Problem("x", ocp, 1.0, "ref", 1e-9, ("wobbly",))
    with pytest.raises(ValueError, match="tolerance"):
        problems.Problem("x", ocp, 1.0, "ref", 0.0, ("smooth",))
    with pytest.raises(ValueError, match="optimum"):
        problems.Problem("x", ocp, math.nan, "ref", 1e-9, ("smooth",))
    with pytest.raises(ValueError, match="ocp"):
        problems.Problem("x", None, 1.0, "ref", 1e-9, ("smooth",))
    with pytest.raises(ValueError, match="unknown problem"):
        problems.get("no-such-problem")
    with pytest.raises(ValueError, match="module:function"):
        problems.load("no_colon")
    with pytest.raises(ValueError, match="cannot import"):
        problems.load("no_such_module_xyz:f")


def test_a_user_problem_loads_from_module_function(tmp_path, monkeypatch):
    (tmp_path / "my_suite_problem.py").write_text(
        "import problems\n"
        "from problems.classic import double_integrator\n"
        "def make():\n"
        "    ocp, known = double_integrator(2.0)\n"
        "    return problems.Problem('di-T2', ocp, known.cost, 'J* = 12/T^3', 1e-12, ('lq',))\n"
        "def wrong():\n"
        "    return 3\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    p = problems.get("my_suite_problem:make")
    assert p.name == "di-T2" and p.optimum == pytest.approx(1.5, rel=1e-15)
    with pytest.raises(ValueError, match="not a problems.Problem"):
        problems.load("my_suite_problem:wrong")
    sys.modules.pop("my_suite_problem", None)


# ---------------------------------------------------------------- closed forms, re-integrated


def _replay(p):
    """Integrate ``[x; running cost]`` under ``known.u`` piecewise between the switches;
    returns ``(x(tf), J)``."""
    ocp, known = p.ocp, p.known
    fns, par = ocp.functions(), ocp.parameter_vector
    tf = known.t_final
    knots = sorted({0.0, tf, *(v for k, v in p.switches.items() if k != "t_final" and 0 < v < tf)})
    z = np.array([*(float(v) for v in ocp.x_initial), 0.0])
    for a, b in zip(knots[:-1], knots[1:]):
        eps = 1e-12 * (b - a)

        def rhs(t, y, a=a, b=b, eps=eps):
            # The control's branch on this piece: a jump at a knot must not leak into it
            # when the integrator samples the end points.
            u = known.u(np.array([min(max(t, a + eps), b - eps)]))[0]
            return np.asarray(fns.fL(t, y[:-1], u, par)).ravel()

        z = solve_ivp(rhs, (a, b), z, method="DOP853", rtol=1e-12, atol=1e-13).y[:, -1]
    xf = z[:-1]
    J = z[-1] + float(fns.M(tf, xf, par))
    return xf, J


@pytest.mark.parametrize("name", CLOSED_FORM)
def test_the_closed_form_control_reaches_the_target_at_the_stated_cost(name):
    p = problems.get(name)
    xf, J = _replay(p)
    for i, target in enumerate(p.ocp.x_final):
        if target is not None:
            assert xf[i] == pytest.approx(target, abs=1e-8), (name, i)
    assert J == pytest.approx(p.optimum, abs=max(p.tolerance, 1e-9) * max(1.0, abs(p.optimum)))
    # The control respects its bounds on a fine grid.
    t = np.linspace(0.0, p.known.t_final, 2001)
    u = p.known.u(t)
    lo, hi = (np.asarray(v, dtype=float) for v in p.ocp.u_bounds)
    assert np.all(u >= lo - 1e-12) and np.all(u <= hi + 1e-12)
    if p.known.x is not None:  # and, where given, the state respects the state bounds
        x = p.known.x(t)
        xlo, xhi = (np.asarray(v, dtype=float) for v in p.ocp.x_bounds)
        assert np.all(x >= xlo - 1e-12) and np.all(x <= xhi + 1e-12)


def test_bryson_denham_junctions_and_cost_from_the_arcs():
    # Bryson & Ho's J* = 4/(9 l) is the entry and exit arcs' energy: quadrature of u*^2/2.
    p = problems.get("bryson-denham")
    ell = p.ocp.x_bounds[1][0]
    t1, t2 = p.switches["entry"], p.switches["exit"]
    assert (t1, t2) == pytest.approx((3 * ell, 1 - 3 * ell), abs=1e-15)
    u = lambda t: p.known.u(np.array([t]))[0, 0]  # noqa: E731
    J = sum(quad(lambda t: 0.5 * u(t) ** 2, a, b, epsabs=1e-14)[0] for a, b in ((0, t1), (t1, t2), (t2, 1)))
    assert J == pytest.approx(4 / (9 * ell), rel=1e-12)
    # The boundary arc is reached with zero speed (the second-order constraint's tangency).
    assert p.known.x(np.array([t1]))[0, 0] == pytest.approx(ell, abs=1e-15)


def test_moon_lander_switch_solves_the_landing_condition():
    s, tf, J = moon_lander_switch(h0=10.0, v0=-2.0, g=1.5, u_max=3.0)
    assert s == pytest.approx((math.sqrt(68) - 4) / 3, rel=1e-14)
    assert J == pytest.approx(2 * math.sqrt(17), rel=1e-14)
    assert J == pytest.approx(1.5 * tf + 2.0, rel=1e-14)  # fuel = g tf - v0


def test_unstable_gramian_matches_the_matrix_exponential():
    # Van Loan: expm([[-A, B B^T], [0, A^T]] T) gives the Gramian without the hyperbolic closed form.
    w, T = 3.0, 2.0
    A = np.array([[0.0, 1.0], [w * w, 0.0]])
    B = np.array([[0.0], [1.0]])
    E = expm(np.block([[-A, B @ B.T], [np.zeros((2, 2)), A.T]]) * T)
    Phi = E[2:, 2:].T
    G = Phi @ E[:2, 2:]
    d = -Phi @ np.array([1.0, 0.0])
    assert unstable_gramian_cost(w, T) == pytest.approx(float(d @ np.linalg.solve(G, d)), rel=1e-10)
    assert problems.get("unstable").optimum == unstable_gramian_cost(w, T)


def test_brachistochrone_time_is_the_cycloids():
    tf, R, phi = brachistochrone_time(2.0, 1.0, 9.81)
    assert R * (phi - math.sin(phi)) == pytest.approx(2.0, rel=1e-13)
    assert R * (1 - math.cos(phi)) == pytest.approx(1.0, rel=1e-13)
    # The descent time by quadrature of ds / v along the cycloid, v = sqrt(2 g y).
    ds_over_v = lambda p: R * math.sqrt(2 * (1 - math.cos(p))) / math.sqrt(2 * 9.81 * R * (1 - math.cos(p)))  # noqa: E731
    assert quad(ds_over_v, 0, phi)[0] == pytest.approx(tf, rel=1e-12)


def test_the_two_phase_optimum_is_the_one_phase_bang_bang():
    # The closed form through the phases: u = +1 on phase 1 (duration 1, within its bounds
    # [0, 1]), u = -1 on phase 2 (duration 1, bounds [-1, 0]), each re-integrated with its
    # own phase's dynamics; the state is continuous across the boundary, rest at 1 at the
    # end, and J = t_f = 2, the one-phase problem's optimum (a lower bound: the phases only
    # restrict its control).
    p = problems.get("min-time-two-phase")
    assert isinstance(p.ocp, MultiPhaseOCP) and "multi-phase" in p.features
    one = problems.get("min-time-double-integrator")
    assert p.optimum == one.optimum == one.known.t_final
    x = np.array(p.ocp.phases[0].x_initial, dtype=float)
    for ph, (a, b) in zip(p.ocp.phases, ((0.0, p.switches["switch"]), (p.switches["switch"], p.switches["t_final"]))):
        u = float(p.known.u(np.array([0.5 * (a + b)]))[0, 0])
        lo, hi = (float(np.asarray(v)[0]) for v in ph.u_bounds)
        assert lo <= u <= hi and ph.t_final_bounds[0] <= b - a <= ph.t_final_bounds[1]
        fns, par = ph.functions(), ph.parameter_vector
        x = solve_ivp(
            lambda t, y: np.asarray(fns.f(t, y, [u], par)).ravel(), (a, b), x, method="DOP853", rtol=1e-12, atol=1e-13
        ).y[:, -1]
    np.testing.assert_allclose(x, p.ocp.phases[-1].x_final, atol=1e-10)
    brake = p.ocp.phases[-1]
    assert float(brake.functions().M(p.switches["t_final"], x, brake.parameter_vector)) == pytest.approx(
        p.optimum, abs=1e-12
    )
    # A direct method places the phase boundary at the switch itself, verified: trapezoid
    # integrates the quadratic arcs exactly. IPOPT relaxes bounds by 1e-8 relative
    # (bound_relax_factor), so |u| = 1 + 1e-8 and t_f = 2 / sqrt(1 + 1e-8) = 2 - 1e-8.
    sol = solve(p.ocp, method="trapezoid", nodes=4, tol=1e-12)
    assert sol.verified, sol.verification.message
    assert p.gap(sol.cost) <= 2e-8
    np.testing.assert_allclose(sol.phase_times, [0.0, 1.0, 2.0], atol=2e-8)
    # Methods that are not direct refuse it before any work (the suite's "not expressible").
    for method in ("indirect", "python-control"):
        with pytest.raises(ValueError, match="does not solve multi-phase problems"):
            solve(p.ocp, method=method)


# ---------------------------------------------------------------- a direct method, adaptive mesh

#: Problems an adaptive lgr mesh solves to a verified answer, with the gap to J* it reached
#: (measured on the loaded 2-core machine, 2026-12-18; bounds about 4x that, and never
#: below 1e-9): a verified answer within this of J* confirms J* from the other side.
ADAPTIVE_GAP = {
    "double-integrator": 1e-9,
    "lq-scalar": 1e-9,
    "smooth": 1e-9,
    "smooth-free-time": 1e-9,
    "bounded-double-integrator": 2e-8,
    "min-time-asymmetric": 2e-6,
    "mayer": 1e-6,
    "bryson-denham": 1e-5,
    "singular-tracking": 1e-6,
    "unstable": 1e-9,
}


@pytest.mark.parametrize("name", sorted(ADAPTIVE_GAP))
def test_an_adaptive_lgr_solution_verifies_near_the_optimum(name):
    p = problems.get(name)
    sol = solve(p.ocp, method="lgr", nodes=10, segments=4, mesh="adaptive", guess=p.guess)
    assert sol.verified, sol.verification
    assert p.gap(sol.cost) <= ADAPTIVE_GAP[name]


# ---------------------------------------------------------------- two methods, no closed form


@pytest.mark.parametrize("name", ["goddard", "cart-pole"])
def test_two_methods_agree_with_the_stated_optimum(name):
    p = problems.get(name)
    a = solve(p.ocp, method="lgr", nodes=10, segments=8, mesh="adaptive", mesh_tol=1e-8, guess=p.guess)
    b = solve(p.ocp, method="hermite-simpson", nodes=400, guess=p.guess)
    assert a.success and b.success
    # lgr's answer verifies; the re-integrated cost of its applied control is an admissible
    # value, so it bounds J* from one side to within the verification's terminal error.
    assert a.verified, a.verification
    for sol in (a, b):
        assert p.gap(sol.cost) <= p.tolerance, (sol.stats["method"], sol.cost)


@pytest.mark.parametrize("name", ["seed-umax15", "seed-T1"])
def test_the_hopper_optima_from_indirect_and_adaptive_lgr(name):
    p = problems.get(name)
    ind = solve(p.ocp, method="indirect")
    lgr = solve(p.ocp, method="lgr", nodes=10, segments=4, mesh="adaptive", mesh_tol=1e-8)
    assert ind.verified and lgr.verified
    assert p.gap(ind.cost) <= p.tolerance and p.gap(lgr.cost) <= p.tolerance
