"""Invalid input raises ValueError naming the field; non-convergence is a status.

Every message is matched on the field it names (in backticks where the message
has them), so a message that stops saying *what* is wrong fails here. A solve
that cannot converge must come back as ``success=False`` with IPOPT's own status,
never as an exception (studies keep going).
"""

import re

import casadi as ca
import pytest

import methods
from methods import OCP, solve
from problems.classic import DIRECT_FAMILIES, double_integrator, infeasible_problem

ALL = methods.available_methods()


def di(**changes):
    """Keyword arguments of a valid double-integrator OCP, with ``changes`` applied."""
    kw = dict(
        n_x=2,
        n_u=1,
        dynamics=lambda t, x, u: ca.vertcat(x[1], u[0]),
        running_cost=lambda t, x, u: u[0] ** 2,
        t_final=1.0,
        x_initial=[0.0, 0.0],
        x_final=[1.0, 0.0],
    )
    kw.update(changes)
    return kw


# -- OCP construction ------------------------------------------------------------------


@pytest.mark.parametrize(
    "changes, field",
    [
        (dict(x_initial=[0.0]), r"`x_initial` must have length 2, got 1"),
        (dict(x_initial=[0.0, 0.0, 0.0]), r"`x_initial` must have length 2, got 3"),
        (dict(x_initial=0.0), r"`x_initial` must be a sequence"),
        (dict(x_final=[float("nan"), 0.0]), r"`x_final\[0\]` must be finite"),
        (dict(x_final=[1.0, float("inf")]), r"`x_final\[1\]` must be finite"),
        (dict(x_initial=[0.0, "a"]), r"`x_initial\[1\]` must be a number"),
        (dict(t_final=0.0), r"`t_final` must be a positive"),
        (dict(t_final=-1.0), r"`t_final` must be a positive"),
        (dict(t_final=float("nan")), r"`t_final` must be a positive"),
        (dict(t_final=None), r"`t_final_bounds` is required"),
        (dict(t_final=None, t_final_bounds=(2.0, 1.0)), r"`t_final_bounds`: lower bound 2.0 > upper bound 1.0"),
        (dict(t_final=None, t_final_bounds=(0.0, 1.0)), r"`t_final_bounds\[0\]` must be a positive"),
        (dict(t_final=None, t_final_bounds=(1.0, 2.0), t_final_guess=3.0), r"`t_final_guess`"),
        (dict(u_bounds=([1.0], [-1.0])), r"`u_bounds`: lower bound 1.0 > upper bound -1.0 at index 0"),
        (dict(u_bounds=([-1.0, 0.0], [1.0, 1.0])), r"`u_bounds\[0\]` must have length 1"),
        (dict(u_bounds=[-1.0]), r"`u_bounds` must be a pair"),
        (dict(x_bounds=([0.0, 0.0], [0.5, 1.0])), r"`x_final\[0\]` = 1.0 lies outside `x_bounds`"),
        (dict(dynamics="not a function"), r"`dynamics` must be callable"),
        (dict(dynamics=None), r"`dynamics` must be callable"),
        (dict(running_cost=3.0), r"`running_cost` must be callable"),
        (dict(terminal_cost="tf"), r"`terminal_cost` must be callable"),
        (dict(path_constraints=1), r"`path_constraints` must be callable"),
        (dict(running_cost=None), r"`running_cost` and `terminal_cost` are both None"),
        (dict(n_x=0), r"`n_x` must be an integer >= 1"),
        (dict(n_u=-1), r"`n_u` must be an integer >= 0"),
        (dict(n_x=2.0), r"`n_x` must be an integer"),
        (dict(state_names=["a"]), r"`state_names` must have length 2"),
        (dict(parameters={"c": float("nan")}), r"`parameters\['c'\]` must be finite"),
        (dict(invariants={"h": 1.0}), r"`invariants\['h'\]` must be callable"),
    ],
)
def test_ocp_validation_names_the_field(changes, field):
    with pytest.raises(ValueError, match=field):
        OCP(**di(**changes))


def test_replace_unknown_field_is_named():
    ocp = OCP(**di())
    with pytest.raises(ValueError, match=r"unknown OCP field\(s\) \['t_fnial'\]"):
        ocp.replace(t_fnial=2.0)


def test_replace_unknown_parameter_is_named():
    ocp = OCP(
        **di(
            dynamics=lambda t, x, u, p: ca.vertcat(x[1], u[0]),
            running_cost=lambda t, x, u, p: p["c"] * u[0] ** 2,
            parameters={"c": 1.0},
        )
    )
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['d'\]; this OCP has \['c'\]"):
        ocp.replace(parameters={"d": 2.0})


def test_replace_validates_like_construction():
    ocp = OCP(**di())
    with pytest.raises(ValueError, match=r"`t_final` must be a positive"):
        ocp.replace(t_final=-2.0)
    with pytest.raises(ValueError, match=r"`x_final` must have length 2"):
        ocp.replace(x_final=[1.0])


# -- method and option names ---------------------------------------------------------------


def test_unknown_method_lists_the_available_ones():
    ocp, _ = double_integrator()
    with pytest.raises(ValueError, match=r"unknown method 'lgll'") as info:
        solve(ocp, method="lgll")
    # Every registered name is offered, so the user can pick the right one.
    for name in ALL:
        assert repr(name) in str(info.value)


@pytest.mark.parametrize("method", ALL)
def test_unknown_option_lists_the_valid_ones(method):
    ocp, _ = double_integrator()
    with pytest.raises(ValueError, match=r"unknown option\(s\) \['nodez'\]") as info:
        solve(ocp, method=method, nodez=10)
    valid = re.search(r"valid options: (\[.*\])", str(info.value))
    assert valid is not None
    # The listed options are exactly the ones the method accepts.
    assert sorted(eval(valid.group(1))) == sorted(methods.get_method(method).options)  # noqa: S307


@pytest.mark.parametrize("method", ALL)
@pytest.mark.parametrize(
    "option, value",
    [("tol", 0.0), ("tol", 2.0), ("max_iter", 0), ("verify_tol", -1e-6), ("deviation_tol", 0.0), ("verify", "yes")],
)
def test_common_option_values_are_checked(method, option, value):
    if method == "indirect" and option == "max_iter":
        option = "warm_start_max_iter"  # solve_bvp has no iteration limit; the warm start's is renamed
    assert option in methods.get_method(method).options, f"{method!r} lacks the common option `{option}`"
    ocp, _ = double_integrator()
    with pytest.raises(ValueError, match=rf"option `{option}` must be"):
        solve(ocp, method=method, **{option: value})


@pytest.mark.parametrize("method", ["lgl", "lg", "lgr", "cgl"])
def test_pseudospectral_nodes_and_segments_are_checked(method):
    ocp, _ = double_integrator()
    with pytest.raises(ValueError, match=r"option `nodes` must be an integer >= 2.*, got 1"):
        solve(ocp, method=method, nodes=1)
    with pytest.raises(ValueError, match=r"option `nodes` must be an integer >= 2.*, got 10.0"):
        solve(ocp, method=method, nodes=10.0)
    with pytest.raises(ValueError, match=r"option `segments` must be an integer >= 1.*, got 0"):
        solve(ocp, method=method, segments=0)


@pytest.mark.parametrize("method", ["trapezoid", "hermite-simpson", "multiple-shooting"])
def test_mesh_intervals_are_checked(method):
    if method not in ALL:
        pytest.skip(f"{method!r} is not registered yet")
    ocp, _ = double_integrator()
    with pytest.raises(ValueError, match=r"option `nodes` must be"):
        solve(ocp, method=method, nodes=0)


def test_multiple_shooting_substeps_are_checked():
    if "multiple-shooting" not in ALL:
        pytest.skip("'multiple-shooting' is not registered yet")
    ocp, _ = double_integrator()
    with pytest.raises(ValueError, match=r"option `substeps` must be"):
        solve(ocp, method="multiple-shooting", substeps=0)


def test_solve_rejects_a_non_ocp():
    with pytest.raises(ValueError, match=r"`ocp` must be a methods.OCP"):
        solve({"n_x": 2}, method="lgl")


# -- the user's callables, seen at solve time ------------------------------------------------


@pytest.mark.parametrize("method", ALL)
def test_dynamics_of_the_wrong_length_is_named(method):
    ocp = OCP(**di(dynamics=lambda t, x, u: ca.vertcat(x[1], u[0], 0.0)))
    with pytest.raises(ValueError, match=r"`dynamics` must return a vector of length 2, got shape \(3, 1\)"):
        solve(ocp, method=method)


def test_dynamics_that_branches_on_a_symbol_is_named():
    # Python `if` on a CasADi symbol fails (no truth value); the error must say which
    # callable failed and why, not surface CasADi's RuntimeError.
    ocp = OCP(**di(dynamics=lambda t, x, u: ca.vertcat(x[1], u[0] if x[0] > 0 else -u[0])))
    with pytest.raises(ValueError, match=r"`dynamics` failed on CasADi symbols \(RuntimeError"):
        solve(ocp, method="lgl", nodes=5)


def test_running_cost_that_is_not_scalar_is_named():
    ocp = OCP(**di(running_cost=lambda t, x, u: ca.vertcat(u[0], u[0])))
    with pytest.raises(ValueError, match=r"`running_cost` must return a vector of length 1"):
        solve(ocp, method="lgl", nodes=5)


# -- guesses -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "guess, message",
    [
        (42, r"`guess` must be a Solution, a pair of callables"),
        ("lgl", r"`guess` must be a Solution, a pair of callables"),
        ((lambda t: t,), r"`guess` must be a Solution, a pair of callables"),
        ({"x": None, "v": None}, r"`guess` has unknown key\(s\) \['v'\]"),
        ((1.0, None), r"`guess` x must be callable"),
        ((None, "u"), r"`guess` u must be callable"),
        ((lambda t: [0.0, 0.0, 0.0], None), r"`guess` x\(t\) must return 2 values per time"),
        ((None, lambda t: [0.0, 0.0]), r"`guess` u\(t\) must return 1 values per time"),
    ],
)
def test_malformed_guess_is_named(guess, message):
    ocp, _ = double_integrator()
    with pytest.raises(ValueError, match=message):
        solve(ocp, method="lgl", nodes=6, guess=guess)


def test_interpolant_outside_the_horizon_is_named():
    ocp, _ = double_integrator()
    sol = solve(ocp, method="lgl", nodes=6)
    with pytest.raises(ValueError, match=r"`t` must lie in \[0, t_final\]"):
        sol.state_at(1.5)
    with pytest.raises(ValueError, match=r"`t` must lie in \[0, t_final\]"):
        sol.control_at([-0.1, 0.5])


# -- non-convergence is a status, not an exception -------------------------------------------


@pytest.mark.parametrize("method", [m for m in DIRECT_FAMILIES if m in ALL])
def test_infeasible_problem_returns_a_failed_status(method):
    # |x(1) - x(0)| <= int |u| <= 1 < 5: no admissible control exists.
    sol = solve(infeasible_problem(), method=method, nodes=8, max_iter=200)
    assert sol.success is False
    assert sol.status != "Solve_Succeeded"
    assert sol.status in {
        "Infeasible_Problem_Detected",
        "Maximum_Iterations_Exceeded",
        "Restoration_Failed",
        "Search_Direction_Becomes_Too_Small",
        "Error_In_Step_Computation",
    }
    assert sol.verified is False
    # The result is still a full Solution that reports how far off it is.
    assert sol.x.shape[1] == 1 and sol.verification is not None
    assert sol.verification.boundary_error > 1.0


def test_iteration_limit_returns_the_ipopt_status():
    ocp, _ = double_integrator()
    # A nonlinear problem that needs several iterations, cut at one.
    ocp = ocp.replace(u_bounds=([-7.0], [7.0]))
    sol = solve(ocp.replace(t_final=1.0), method="lgl", nodes=8, max_iter=1, guess=(None, lambda t: 7.0 + 0 * t))
    assert sol.success is False
    assert sol.status == "Maximum_Iterations_Exceeded"
    assert sol.stats["iterations"] == 1
    assert sol.verified is False


@pytest.mark.parametrize("method", ["indirect", "python-control"])
def test_infeasible_problem_in_other_methods_is_not_an_exception(method):
    if method not in ALL:
        pytest.skip(f"{method!r} is not registered yet")
    # An iteration limit and a small mesh keep a solver that wanders short (SLSQP with
    # finite differences: 48 s at the defaults).
    declared = methods.get_method(method).options
    limit = {
        k: v
        for k, v in (("max_iter", 10), ("nodes", 4), ("warm_start_max_iter", 10), ("warm_start_nodes", 4))
        if k in declared
    }
    try:
        sol = solve(infeasible_problem(), method=method, **limit)
    except ValueError as exc:
        # A method may refuse control bounds up front; then it must say so.
        assert re.search(r"`u_bounds`|bound", str(exc))
        return
    assert sol.success is False, sol.status
    assert sol.verified is False
    assert sol.verification.boundary_error > 1.0


def test_compile_without_the_c_compiler_is_refused_before_any_solve(monkeypatch):
    import methods.direct

    monkeypatch.setattr(methods.direct, "JIT_COMPILER", "no-such-c-compiler")
    with pytest.raises(ValueError, match=r"option `compile` needs the C compiler 'no-such-c-compiler'"):
        solve(OCP(**di()), method="lgl", compile=True)
