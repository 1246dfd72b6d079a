"""Solution for people: plot, table, repr, save and load, and a study's solutions.

The problem is the double integrator of the README (move from rest at 0 to rest at 1
in 1 s, minimising the integral of u^2), whose optimum is known: u*(t) = 6 - 12 t,
J* = 12. Its velocity bound (1.6, above the optimum's peak 1.5) and control bounds
(+-10, above |u*| <= 6) are inactive, so every method finds J*.
"""

from __future__ import annotations

import json
import textwrap

import casadi as ca
import numpy as np
import pandas as pd
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from methods import OCP, MultiPhaseSolution, Solution, solve, verify
from methods.solution_file import PiecewiseChebyshev
from studies import run
from tests.test_phases import _bang_bang, _jump_problem

U_MAX, V_MAX = 10.0, 1.6
OCP_DI = OCP(
    n_x=2,
    n_u=1,
    dynamics=lambda t, x, u: ca.vertcat(x[1], u[0]),
    running_cost=lambda t, x, u: u[0] ** 2,
    t_final=1.0,
    x_initial=[0.0, 0.0],
    x_final=[1.0, 0.0],
    u_bounds=([-U_MAX], [U_MAX]),
    x_bounds=([-np.inf, -np.inf], [np.inf, V_MAX]),
    state_names=["position", "velocity"],
    control_names=["force"],
    name="double integrator",
)


@pytest.fixture(scope="module")
def lgl():
    return solve(OCP_DI, method="lgl", nodes=12)


@pytest.fixture(scope="module")
def trapezoid():
    return solve(OCP_DI, method="trapezoid", nodes=20)


def test_the_fixtures_find_the_known_optimum(lgl, trapezoid):
    assert lgl.verified and lgl.cost == pytest.approx(12.0, rel=1e-8)
    assert np.allclose(lgl.control_at(np.array([0.0, 0.25, 1.0])).ravel(), [6.0, 3.0, -6.0], atol=1e-6)
    # The trapezoid's cost converges like h^2 to J*.
    assert trapezoid.success and trapezoid.cost == pytest.approx(12.0, rel=1e-2)


# -- plot -------------------------------------------------------------------------


def _legend_labels(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def _dashed_levels(ax):
    return sorted(float(ln.get_ydata()[0]) for ln in ax.get_lines() if ln.get_linestyle() == "--")


def test_plot_names_every_curve_draws_the_bounds_and_the_interpolants(lgl):
    fig = lgl.plot()
    assert isinstance(fig, Figure)
    ax_x, ax_u, ax_lam = fig.axes
    assert _legend_labels(ax_x) == ["position", "velocity"]
    assert _legend_labels(ax_u) == ["force"]
    assert _legend_labels(ax_lam) == ["lambda_position", "lambda_velocity"]
    # Finite bounds only: the velocity's upper bound, and both control bounds.
    assert _dashed_levels(ax_x) == [V_MAX]
    assert _dashed_levels(ax_u) == [-U_MAX, U_MAX]
    # Each named curve is the solution's own interpolant, and its markers its nodes.
    for ax, fn, names, nodes in (
        (ax_x, lgl.state_at, lgl.state_names, lgl.x),
        (ax_u, lgl.control_at, lgl.control_names, lgl.u),
    ):
        lines = {ln.get_label(): ln for ln in ax.get_lines()}
        for i, name in enumerate(names):
            t = lines[name].get_xdata()
            assert t[0] == 0.0 and t[-1] == lgl.t_final and len(t) > 100
            assert np.allclose(lines[name].get_ydata(), fn(t)[:, i], atol=1e-12)
            assert np.array_equal(lines[f"_nodes {name}"].get_ydata(), nodes[:, i])
    fig.savefig(__import__("io").BytesIO(), format="png")  # renders without pyplot or a display


def test_plot_leaves_out_a_costate_the_method_lacks_unless_asked(trapezoid, lgl):
    assert trapezoid.costate is None
    assert len(trapezoid.plot().axes) == 2
    with pytest.raises(ValueError, match="'trapezoid' yields no costate"):
        trapezoid.plot(which=("costate",))
    with pytest.raises(ValueError, match=r"among \['x', 'u', 'costate'\]"):
        lgl.plot(which=("x", "speed"))
    assert len(lgl.plot(which="u").axes) == 1


def test_plot_draws_on_given_axes(lgl):
    fig = Figure()
    axes = fig.subplots(1, 2)
    assert lgl.plot(ax=axes, which=("costate", "x")) is fig
    assert _legend_labels(axes[0]) == ["lambda_position", "lambda_velocity"]
    single = Figure().add_subplot()
    assert isinstance(single, Axes) and lgl.plot(ax=single, which="u") is single.figure
    with pytest.raises(ValueError, match="`ax` must hold 3 matplotlib Axes"):
        lgl.plot(ax=axes)


# -- to_dataframe, repr ------------------------------------------------------------


def test_dataframe_at_the_nodes_is_the_solution(lgl):
    df = lgl.to_dataframe()
    assert list(df.columns) == ["t", "position", "velocity", "force", "lambda_position", "lambda_velocity"]
    assert all(df[c].dtype == np.float64 for c in df.columns)
    assert np.array_equal(df["t"], lgl.t)
    assert np.allclose(df[["position", "velocity"]], lgl.state_at(lgl.t), atol=1e-12)
    assert np.allclose(df["force"], lgl.control_at(lgl.t)[:, 0], atol=1e-10)
    assert np.array_equal(df[["lambda_position", "lambda_velocity"]], lgl.costate)
    # Pontryagin: u = -lambda_velocity / 2 on the unconstrained optimum, lambda_position constant.
    assert np.allclose(df["force"], -df["lambda_velocity"] / 2, atol=1e-6)
    assert np.ptp(df["lambda_position"]) < 1e-6


def test_dense_dataframe_samples_the_interpolants(lgl, trapezoid):
    df = lgl.to_dataframe(dense=True)
    assert len(df) == 201 and np.allclose(np.diff(df["t"]), lgl.t_final / 200)
    assert np.allclose(df[["position", "velocity"]], lgl.state_at(df["t"].to_numpy()), atol=1e-12)
    assert np.allclose(df["force"], 6 - 12 * df["t"], atol=1e-6)  # the analytic optimum between nodes too
    assert list(trapezoid.to_dataframe(dense=50).columns) == ["t", "position", "velocity", "force"]
    assert len(trapezoid.to_dataframe(dense=50)) == 50
    with pytest.raises(ValueError, match="`dense`"):
        lgl.to_dataframe(dense=1)


def test_repr_is_short_and_says_what_matters(lgl):
    text = repr(lgl)
    assert len(text) < 300 and "\n" not in text
    assert f"cost={lgl.cost:.10g}" in text and "method='lgl'" in text and "verified=True" in text
    assert f"nodes={len(lgl.t)}" in text
    html = lgl._repr_html_()
    assert html.startswith("<table") and "position, velocity" in html and f"{lgl.cost:.10g}" in html


def test_repr_of_a_failure_carries_the_status():
    infeasible = OCP_DI.replace(u_bounds=([-1.0], [1.0]))  # |u| <= 1 cannot move 1 in 1 s and stop
    sol = solve(infeasible, method="lgl", nodes=8, max_iter=200)
    assert not sol.success
    assert "success=False" in repr(sol) and "status=" in repr(sol) and len(repr(sol)) < 300


def test_repr_names_the_success_field_by_its_name(lgl):
    # The field is `success`, so the repr prints `success=`, not another word for it.
    assert f"success={lgl.success}" in repr(lgl) and "converged=" not in repr(lgl)
    assert ">success<" in lgl._repr_html_() and ">converged<" not in lgl._repr_html_()


# -- save and load -----------------------------------------------------------------


@pytest.mark.parametrize(
    "method, options",
    [
        ("lgl", {"nodes": 12}),
        ("trapezoid", {"nodes": 20}),
        ("multiple-shooting", {"nodes": 10}),
        ("lgr", {"nodes": 6, "segments": 3}),
    ],
)
def test_save_and_load_round_trip(tmp_path, method, options):
    sol = solve(OCP_DI, method=method, **options)
    back = Solution.load(sol.save(tmp_path / "sol.npz"))
    for field in ("success", "status", "cost", "t_final", "method", "stats", "verification", "verified"):
        assert getattr(back, field) == getattr(sol, field), field
    for field in ("t", "x", "u", "costate", "breakpoints"):
        a, b = getattr(sol, field), getattr(back, field)
        assert (a is None and b is None) or np.array_equal(a, b), field
    assert back.ocp is None and back.state_names == ("position", "velocity") and back.problem == sol.problem
    with pytest.raises(ValueError, match="cannot be re-integrated"):
        verify(back)
    # Exactly at the nodes and breakpoints, to rounding anywhere else.
    knots = np.unique(np.concatenate([sol.t, sol.breakpoints if sol.breakpoints is not None else []]))
    assert np.array_equal(back.state_at(knots), sol.state_at(knots))
    assert np.array_equal(back.control_at(knots), sol.control_at(knots))
    t = np.random.default_rng(1).uniform(0.0, sol.t_final, 500)
    assert np.allclose(back.state_at(t), sol.state_at(t), rtol=0, atol=1e-12)
    assert np.allclose(back.control_at(t), sol.control_at(t), rtol=0, atol=1e-11)
    assert "nlp_point" not in back.extras  # tied to an NLP built in this process
    assert {k: v for k, v in sol.extras.items() if k != "nlp_point"}.keys() == back.extras.keys()
    # A loaded solution is a table, a plot and a guess like any other.
    pd.testing.assert_frame_equal(back.to_dataframe(), sol.to_dataframe())
    assert len(back.plot().axes) == len(sol.plot().axes)
    again = solve(OCP_DI, method=method, guess=back, **options)
    assert again.cost == pytest.approx(sol.cost, rel=1e-9)


def test_resampling_is_exact_for_polynomials_and_keeps_jumps():
    # A cubic on [0, 0.5), a constant after: a jump at the breakpoint 0.5, whose value
    # there is the right side's, as a piecewise control's would be.
    def fn(t):
        t = np.asarray(t, dtype=float)
        return np.where(t < 0.5, 1 + t - 4 * t**3, -2.0)[:, None]

    knots = np.linspace(0.0, 1.0, 9)
    fit, error = PiecewiseChebyshev.fit(fn, np.array([0.0, 0.5, 1.0]), knots, 1)
    assert error < 1e-14 and list(fit.sizes) == [4, 4]  # the fewest points of DEGREES
    t = np.random.default_rng(2).uniform(0.0, 1.0, 1000)
    assert np.allclose(fit(t), fn(t), rtol=0, atol=1e-14)
    assert np.array_equal(fit(knots), fn(knots)) and fit(np.array([0.5]))[0, 0] == -2.0


def test_saved_extras_keep_their_types(tmp_path, lgl):
    back = Solution.load(lgl.save(tmp_path / "lgl.npz"))
    before, after = lgl.extras["defect_multipliers"], back.extras["defect_multipliers"]
    assert isinstance(after, list) and all(isinstance(a, np.ndarray) for a in after)
    assert all(np.array_equal(a, b) and a.dtype == b.dtype for a, b in zip(before, after))


def test_save_and_load_bad_paths(tmp_path, lgl):
    with pytest.raises(FileNotFoundError, match="folder .*nowhere does not exist"):
        lgl.save(tmp_path / "nowhere" / "sol.npz")
    with pytest.raises(IsADirectoryError, match="it is a folder"):
        lgl.save(tmp_path)
    with pytest.raises(FileNotFoundError, match="no saved solution at .*missing.npz"):
        Solution.load(tmp_path / "missing.npz")
    (tmp_path / "text.npz").write_text("not an archive")
    with pytest.raises(ValueError, match="text.npz is not a saved Solution"):
        Solution.load(tmp_path / "text.npz")
    np.savez(tmp_path / "other.npz", a=np.arange(3))
    with pytest.raises(ValueError, match="no `meta` member"):
        Solution.load(tmp_path / "other.npz")


def _version(path) -> int:
    with np.load(path, allow_pickle=False) as z:
        return json.loads(str(z["meta"][()]))["format_version"]


@pytest.mark.parametrize(
    "problem, method, options",
    [
        (_jump_problem, "lgl", {"nodes": 8}),  # the state jumps by +1 at t = 1
        (_jump_problem, "hermite-simpson", {"nodes": 6}),
        (_bang_bang, "lgr", {"nodes": 5}),  # free durations: t_f = 2, the switch at 1
    ],
)
def test_a_multi_phase_solution_saves_and_loads_as_one(tmp_path, problem, method, options):
    """Issue 21: one file holds every phase and the whole's fields; loading it gives a
    MultiPhaseSolution whose phases are what each phase's own file gives, whose
    state_at/control_at are theirs (a boundary time the later phase's, so a jump
    survives), and which serves as a guess for the same problem."""
    mp = problem()
    sol = solve(mp, method=method, tol=1e-12, **options)
    assert sol.verified, sol.verification.message
    path = sol.save(tmp_path / "phases.npz")
    back = Solution.load(path)
    assert isinstance(back, MultiPhaseSolution) and back.ocp is None and len(back.phases) == mp.n_phases
    for field in ("success", "status", "cost", "t_final", "method", "stats", "verification", "verified", "outcome"):
        assert getattr(back, field) == getattr(sol, field), field
    assert back.link_errors == sol.link_errors and np.array_equal(back.phase_times, sol.phase_times)
    for field in ("t", "x", "u", "costate", "breakpoints"):
        a, b = getattr(sol, field), getattr(back, field)
        assert (a is None and b is None) or np.array_equal(a, b), field
    assert MultiPhaseSolution.load(path).cost == sol.cost
    # Each phase is what loading that phase's own file gives, in absolute time.
    for i, (ph, got) in enumerate(zip(sol.phases, back.phases)):
        alone = Solution.load(ph.save(tmp_path / f"phase{i}.npz"))
        assert type(got) is Solution and got.ocp is None
        for field in ("cost", "t_initial", "t_final", "status", "stats", "verification", "problem"):
            assert getattr(got, field) == getattr(alone, field) == getattr(ph, field), (i, field)
        assert got.extras.keys() == alone.extras.keys() == ph.extras.keys() - {"nlp_point"}
        for field in ("t", "x", "u", "costate", "breakpoints"):
            a, b = getattr(got, field), getattr(alone, field)
            assert (a is None and b is None) or np.array_equal(a, b), (i, field)
        tt = np.linspace(ph.t_initial, ph.t_final, 101)
        assert np.array_equal(got.state_at(tt), alone.state_at(tt))
        assert np.array_equal(got.control_at(tt), alone.control_at(tt))
        # Exactly the phase's own values at its nodes and breakpoints.
        own = [ph.t, [ph.t_initial, ph.t_final], [] if ph.breakpoints is None else ph.breakpoints]
        knots = np.unique(np.concatenate(own))
        assert np.array_equal(got.state_at(knots), ph.state_at(knots))
        assert np.array_equal(got.control_at(knots), ph.control_at(knots))
    # The whole on a dense grid with the boundaries, and just before each boundary.
    tb = sol.phase_times[1:-1]
    t = np.unique(np.concatenate([np.linspace(0.0, sol.t_final, 2001), sol.phase_times, np.nextafter(tb, 0.0)]))
    for name in ("state_at", "control_at"):
        a, b = getattr(back, name)(t), getattr(sol, name)(t)
        assert np.all(np.abs(a - b) <= 1e-12 * np.maximum(1.0, np.abs(b))), name
    for i, ti in enumerate(tb):  # a boundary time is the later phase's, as in the solve's
        jump = sol.phases[i + 1].x[0] - sol.phases[i].x[-1]
        assert np.array_equal(back.state_at(ti), back.phases[i + 1].state_at(ti))
        np.testing.assert_allclose(back.state_at(ti) - back.state_at(np.nextafter(ti, 0.0)), jump, atol=1e-12)
    if problem is _jump_problem:
        np.testing.assert_allclose(back.state_at([np.nextafter(1.0, 0.0), 1.0])[:, 0], [0.6, 1.6], atol=1e-9)
    # Versioned: the multi-phase file and a later phase's file are version 2; a plain
    # solution's stays version 1, and MultiPhaseSolution.load refuses it.
    assert _version(path) == _version(tmp_path / "phase1.npz") == 2 and _version(tmp_path / "phase0.npz") == 1
    with pytest.raises(ValueError, match="one phase, not a MultiPhaseSolution"):
        MultiPhaseSolution.load(tmp_path / "phase0.npz")
    # A guess for the same problem (each phase's trajectory), which gives the same optimum.
    again = solve(mp, method=method, tol=1e-12, guess=back, **options)
    assert again.verified and again.cost == pytest.approx(sol.cost, rel=1e-10, abs=1e-12)
    np.testing.assert_allclose(again.phase_times, sol.phase_times, atol=1e-9)


# -- a study's solutions -----------------------------------------------------------

STUDY = """
[study]
name = "usability"
case_timeout_s = 120

[scenarios.t1]
base = "seed-T1"

[[group]]
id = "p0"
scenario = "t1"
sweep = { P0 = [0.015, 0.02] }
methods = [{ method = "lgl", nodes = 16 }]
"""


def test_study_result_solution_is_the_stored_case(tmp_path):
    p = tmp_path / "study.toml"
    p.write_text(textwrap.dedent(STUDY))
    res = run(p, workers=1, quiet=True)
    for _, row in res.table.iterrows():
        sol = res.solution(row["case"])
        assert isinstance(sol, Solution) and sol.method == "lgl"
        assert sol.cost == row["cost"] and sol.verified == bool(row["verified"])
        assert sol.state_names == ("th1", "th12", "th23") and sol.control_names == ("u1", "u2")
        traj = res.arrays(row["case"])
        # The dense sample the runner stored came from the original's interpolants.
        assert np.allclose(sol.state_at(traj["t_dense"]), traj["x_dense"], rtol=0, atol=1e-12)
        assert np.allclose(sol.control_at(traj["t_dense"]), traj["u_dense"], rtol=0, atol=1e-10)
        assert np.array_equal(sol.costate, traj["costate"])
    with pytest.raises(KeyError, match="no case 'p0/nothing'"):
        res.solution("p0/nothing")
    with pytest.raises(ValueError, match="flight-time windows only"):
        res.solution(res.table["case"].iloc[0], which="min")
    # Notebook manners: a short repr, a summary of counts by group and outcome that add
    # up to the table, the old name of arrays() warning, and sol.plot() in degrees.
    assert len(repr(res)) < 300 and "cases=2" in repr(res) and "\n" not in repr(res)
    summary = res.summary()
    assert list(summary.index) == ["p0"] and summary.loc["p0", "cases"] == len(res.table) == 2
    outcomes = res.table["outcome"].value_counts()
    assert all(summary.loc["p0", k] == n for k, n in outcomes.items())
    assert "<table" in res._repr_html_() and len(res._repr_html_()) < 2000
    with pytest.warns(FutureWarning, match="arrays"):
        assert res.trajectory(row["case"]).keys() == res.arrays(row["case"]).keys()
    ax = sol.plot(which=("x",)).axes[0]
    assert ax.get_ylabel() == "states (deg)"
    th1 = next(line for line in ax.get_lines() if line.get_label() == "th1")
    assert np.isclose(th1.get_ydata()[0], np.degrees(sol.x[0, 0]))
    assert sol.to_pandas().equals(sol.to_dataframe())
