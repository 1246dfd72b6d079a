"""Feasibility analyses: the min-max and time-extremal transformations against closed
forms, then the paper's seed (infeasible at u_max = 6 rad/s) through two methods and a
node refinement.

Measured on the seed (T = 0.5 s, P0 = 0.02 kg m^2/s), defaults nodes=10, segments=16:
smallest bound 13.456127 rad/s (lgl), 13.454832 (lg), 13.462427 (lgl, 8 segments),
13.454829 (lgl, 32 segments); so methods agree to 1e-4 and the 8 -> 16 segment
refinement moves the bound by 4.7e-4 (bang-bang controls converge algebraically, not
spectrally). Shortest flight at 6 rad/s: 0.877884 s (lgl), 0.877726 s (lg), 1.8e-4
apart; the longest reaches the 10 s cap.
"""

import math

import casadi as ca
import numpy as np
import pytest

import methods
from hopmodel import dynamics, flight_ocp, paper_scenario
from methods import OCP, solve
from studies import feasibility
from studies.feasibility import (
    control_bound,
    flight_time_window,
    min_control_bound,
    min_max_control_ocp,
    solve_min_max,
    time_window,
)

#: Slow: solves, subprocesses or studies (CI runs them; `pytest -m "not slow"` skips them).
pytestmark = pytest.mark.slow

SEED = paper_scenario("seed")
BOUND_AGREEMENT = 1e-3  # relative, between methods and under refinement (measured <= 4.7e-4)
WINDOW_AGREEMENT = 1e-3  # relative, T_min between methods (measured 1.8e-4)


# -- closed forms: x'' = u, rest to rest over a distance d ---------------------------


def _di_dynamics(t, x, u):
    return ca.vertcat(x[1], u[0])


def _energy(t, x, u):
    return u[0] ** 2


def _di_moving():
    """x'' = u, |u| <= 1, from (0, 0.5) to rest at 1 in 1 s (energy-optimal): its minimum
    time sqrt(4.5) - 0.5 has one switch, at (sqrt(4.5) - 1) / 2."""
    return OCP(
        n_x=2,
        n_u=1,
        dynamics=_di_dynamics,
        running_cost=_energy,
        t_final=1.0,
        x_initial=[0.0, 0.5],
        x_final=[1.0, 0.0],
        u_bounds=([-1.0], [1.0]),
        name="di-moving",
    )


def _double_integrator(T=1.0, d=1.0, u_max=math.inf):
    return OCP(
        n_x=2,
        n_u=1,
        dynamics=_di_dynamics,
        running_cost=_energy,
        t_final=T,
        x_initial=[0.0, 0.0],
        x_final=[d, 0.0],
        u_bounds=([-u_max], [u_max]),
        name="di",
    )


def test_min_max_ocp_structure():
    ocp = _double_integrator()
    mm = min_max_control_ocp(ocp)
    assert (mm.n_x, mm.n_u) == (3, 1)
    assert mm.x_initial == (0.0, 0.0, None) and mm.x_final == (1.0, 0.0, None)
    assert mm.x_bounds[0][-1] == 0.0 and mm.u_bounds == ((-1.0,), (1.0,))
    assert mm.running_cost is None
    # Same callables for every horizon: a sweep re-solves one NLP.
    assert mm.structure_key == min_max_control_ocp(ocp.replace(t_final=2.0)).structure_key
    path = min_max_control_ocp(ocp, "path")
    assert path.u_bounds == ((-math.inf,), (math.inf,))
    g = path.functions().g(0.0, [0.0, 0.0, 3.0], [1.0], [])
    np.testing.assert_allclose(np.asarray(g).ravel(), [2.0, 4.0])  # s - u, s + u


@pytest.mark.parametrize("method", ["lgl", "lg"])
@pytest.mark.parametrize("T", [1.0, 2.0])
def test_min_max_double_integrator_is_4_over_T_squared(method, T):
    # Bang-bang +a, -a switching at T/2: d = a T^2 / 4, so a* = 4 d / T^2. The default
    # 16 segments put the switch on a segment boundary, hence the tight tolerance.
    r = control_bound(_double_integrator(T), method)
    assert r.success, r.message
    assert r.u_max == pytest.approx(4.0 / T**2, rel=1e-6)
    assert r.bracketed
    assert r.evidence["above"]["verified"] and not r.evidence["below"]["success"]
    np.testing.assert_allclose(np.abs(r.control_at(np.array([0.1, 0.4]) * T)), 4.0 / T**2, rtol=1e-5)


def test_min_max_formulations_agree_on_double_integrator():
    scaled = control_bound(_double_integrator(), "lgl", formulation="scaled")
    path = control_bound(_double_integrator(), "lgl", formulation="path")
    assert path.success and scaled.success
    assert path.u_max == pytest.approx(scaled.u_max, rel=1e-6)


def test_min_max_unreachable_target_is_infeasible_not_an_error():
    # x' = 1 reaches 1 at t = 1, never 2, whatever the control.
    ocp = OCP(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: 1 + 0 * u[0],
        running_cost=_energy,
        t_final=1.0,
        x_initial=[0.0],
        x_final=[2.0],
    )
    r = control_bound(ocp, "lgl", nodes=5, segments=2)
    assert r.success is False and r.u_max is None
    assert r.status and r.status != "Solve_Succeeded"
    assert r.evidence["above"] is None and r.evidence["below"] is None
    assert r.as_dict()["u_max"] is None


@pytest.mark.parametrize("d", [1.0, 0.25])
def test_time_window_double_integrator(d):
    # |u| <= 1: T_min = 2 sqrt(d) (bang-bang); any longer time is feasible (coast).
    w = time_window(_double_integrator(d=d, u_max=1.0), "lgl", T_cap=10.0)
    assert w.T_min == pytest.approx(2 * math.sqrt(d), rel=1e-6)
    assert w.T_max == 10.0 and w.T_max_capped and w.feasible
    assert w.solutions["min"].verified and w.solutions["max"].verified


def test_time_window_minimum_time_is_exact_where_the_switch_falls_between_breaks():
    # x'' = u, |u| <= 1, from (0, 0.5) to rest at 1: u = +1 until t1, then -1, with
    # t2 = t1 + 0.5 and t1^2 + t1 - 7/8 = 0, so t1 = (sqrt(4.5) - 1) / 2 and
    # T_min = sqrt(4.5) - 0.5 = 1.62132 s. The switch (at 0.346 T) falls between the
    # 16 segments' breaks, so LGL's minimum time does not verify; the exact solve (LGR,
    # free knots) places it.
    ocp = _di_moving()
    T_star, t1 = math.sqrt(4.5) - 0.5, (math.sqrt(4.5) - 1.0) / 2.0
    w = time_window(ocp, "lgl", T_cap=10.0)
    m = w.statuses["min"]
    assert m["source"] == "minimum time" and m["exact"] == "ok" and w.solutions["min"].verified
    assert w.T_min == pytest.approx(T_star, rel=1e-7)
    # The switch is where the NLP put the free knot (measured 1.3e-6 relative from t1;
    # the switch the controls show between nodes is 3e-3 off).
    assert [float(v) for v in m["switch_times"].split(",")] == pytest.approx([t1], rel=1e-5)
    assert w.searches["min"][-1]["start"].startswith("lgr adaptive")
    # Without it, the figure is the energy confirmation a margin above the candidate.
    margin = time_window(ocp, "lgl", T_cap=10.0, exact_method=None)
    assert margin.statuses["min"]["source"] == "energy" and "exact" not in margin.statuses["min"]
    assert T_star * (1 + 1e-4) < margin.T_min < T_star * (1 + 1.1e-3)


def test_time_window_below_the_shortest_time_is_empty():
    w = time_window(_double_integrator(d=1.0, u_max=1.0), "lgl", T_cap=1.5)  # T_min = 2 > 1.5
    assert w.T_min is None and w.T_max is None
    assert not w.feasible and not w.T_max_capped
    assert w.statuses["min"]["status"] != "Solve_Succeeded" or not w.statuses["min"]["verified"]
    # The global search: the problem's own T, then the spread of start times.
    assert w.statuses["min"]["attempts"] == 1 + feasibility.GLOBAL_TIME_STARTS
    assert [r["start"] for r in w.searches["min"]][0] == "T=1"
    local = time_window(_double_integrator(d=1.0, u_max=1.0), "lgl", T_cap=1.5, global_search=False)
    assert local.T_min is None and local.statuses["min"]["attempts"] == 2  # own T, then the midpoint


def test_perturbed_guess_keeps_the_boundary_values_and_matches_its_controls():
    from studies.starts import perturbed_guess

    ocp = _double_integrator(T=2.0, d=1.0)
    g = perturbed_guess(ocp, np.random.default_rng(3))
    t = np.linspace(0.0, 2.0, 2001)
    x = g["x"](t)
    np.testing.assert_allclose(x[[0, -1]], [[0.0, 0.0], [1.0, 0.0]], atol=1e-12)  # the bumps vanish there
    assert np.ptp(x[:, 1]) > 1e-3  # and are there in between
    # x'' = u: the control is the slope of the perturbed velocity (exact for control-affine dynamics).
    np.testing.assert_allclose(g["u"](t)[1:-1, 0], np.gradient(x[:, 1], t)[1:-1], atol=1e-3)
    again = perturbed_guess(ocp, np.random.default_rng(3))
    np.testing.assert_array_equal(again["x"](t), x)


def test_time_window_multistart_is_seeded():
    ocp = _double_integrator(d=1.0, u_max=1.0)
    a = time_window(ocp, "lgl", nodes=8, segments=4, T_cap=5.0, global_search=1, multistart=2, seed=7)
    b = time_window(ocp, "lgl", nodes=8, segments=4, T_cap=5.0, global_search=1, multistart=2, seed=7)
    labels = [r["start"] for r in a.searches["min"]]
    assert labels[:2] == ["T=1", "T=0.5"] and labels[2].startswith("random-1") and labels[3].startswith("random-2")
    assert len(labels) == 5 and labels[4].startswith("lgr adaptive")  # the exact solve, from the shortest
    assert [r["t_final"] for r in a.searches["min"]] == [r["t_final"] for r in b.searches["min"]]
    assert a.T_min == pytest.approx(2.0, rel=1e-6)  # 2 sqrt(d), every start


def test_bound_global_search_starts_from_distinct_energy_optima():
    r = control_bound(_double_integrator(2.0), "lgl")
    assert r.u_max == pytest.approx(1.0, rel=1e-6)  # 4 d / T^2
    # The energy problem of the double integrator is convex: every perturbed start
    # reaches the same optimum, so the min-max problem is solved once.
    assert len(r.searches) == 1 + feasibility.GLOBAL_BOUND_STARTS
    assert [("skipped" in e) for e in r.searches] == [False] + [True] * feasibility.GLOBAL_BOUND_STARTS


# -- the seed: smallest feasible control bound ---------------------------------------


@pytest.fixture(scope="module")
def seed_bound():
    return {"lgl": min_control_bound(SEED, "lgl"), "lg": min_control_bound(SEED, "lg")}


def test_seed_is_infeasible_at_its_bound():
    sol = solve(flight_ocp(SEED), "lgl", nodes=10, segments=16)
    assert sol.success is False and not sol.verified
    assert sol.status == "Infeasible_Problem_Detected"


def test_seed_bound_above_6_and_bracketed(seed_bound):
    for key, r in seed_bound.items():
        assert r.success, r.message
        assert r.u_max > 6.0
        above, below = r.evidence["above"], r.evidence["below"]
        assert above["verified"], above["message"]  # feasible 1 % above
        assert not below["success"]  # infeasible 1 % below
        assert r.bracketed
        # No flight the analysis solved verifies below the bound it reports.
        assert not below["verified"] and below["starts"] == 1 and r.u_max < above["u_max"]
        assert above["u_max"] == pytest.approx(r.u_max * 1.01) and below["u_max"] == pytest.approx(r.u_max * 0.99)
        sol = r.solution
        assert sol.verification.invariant_drift["angular_momentum"] < 1e-9  # kg m^2/s
        if key.startswith("lgl"):
            # Every LGL node is collocated (LG's segment ends are not: their controls
            # are extrapolations). The bound holds there and is active for both joints.
            u = r.control_at(sol.t)
            assert np.max(np.abs(u)) <= r.u_max * (1 + 1e-7)
            assert np.all(np.max(np.abs(u), axis=0) > r.u_max * (1 - 1e-6))


def test_seed_bound_agrees_between_methods_and_under_refinement(seed_bound):
    lgl, lg = seed_bound["lgl"].u_max, seed_bound["lg"].u_max
    assert abs(lgl - lg) / lgl < BOUND_AGREEMENT
    # Half the segments (the min-max solve alone; its evidence is tested above). Its
    # bang-bang control jumps inside segments, so with the clipped control it does not
    # re-integrate to 1e-6: the bound stands on the verified evidence, not on it.
    coarse = solve_min_max(flight_ocp(SEED), "lgl", nodes=10, segments=8)
    assert coarse.success and not coarse.verified
    assert abs(lgl - coarse.cost) / lgl < BOUND_AGREEMENT
    assert seed_bound["lgl"].success and seed_bound["lgl"].bracketed


def test_seed_bound_formulations_agree(seed_bound):
    path = solve_min_max(flight_ocp(SEED), "lgl", "path", **seed_bound["lgl"].options)
    assert path.success
    # The path form converges to the same s*, but its interpolant's overshoot between
    # nodes is gated as a path violation, so it never verifies (min_max_control_ocp).
    assert path.cost == pytest.approx(seed_bound["lgl"].u_max, rel=1e-6)
    assert not path.verified and "path violation" in path.verification.message


def test_second_call_reuses_the_nlp(seed_bound):
    # The min-max NLP is reused: built as MX, rebuilt once as SX for its third solve
    # (symbolic="auto"), then solved as it is. The evidence runs on adaptive meshes,
    # which follow the switches of each problem, so its later meshes are new NLPs.
    r = min_control_bound(SEED.replace(P0=0.03), "lgl")
    again = min_control_bound(SEED.replace(P0=0.04), "lgl")
    assert again.solution.stats["build_time_s"] == 0.0 and again.solution.stats["graph"] == "sx"
    assert r.success and r.u_max != pytest.approx(seed_bound["lgl"].u_max, rel=1e-3)


def test_bound_as_dict_is_plain(seed_bound):
    d = seed_bound["lgl"].as_dict()
    assert d["u_max"] == seed_bound["lgl"].u_max and d["bracketed"] is True
    assert {"above_verified", "below_status", "control_overshoot", "nodes", "segments"} <= set(d)
    assert all(v is None or isinstance(v, (bool, int, float, str)) for v in d.values())


# -- the seed: flight-time window at u_max = 6 ---------------------------------------


@pytest.fixture(scope="module")
def seed_window():
    return {"lgl": flight_time_window(SEED, "lgl"), "lg": flight_time_window(SEED, "lg")}


def test_seed_window(seed_window):
    for w in seed_window.values():
        assert w.feasible and w.T_min is not None
        assert 0.5 < w.T_min < 1.0  # the seed's T = 0.5 s is too short at 6 rad/s
        # The model has no joint limits: winding the hip cancels the drift P0/D1, and
        # the 10 s cap is reached (energy-optimal solution at T_cap, verified).
        assert w.T_max_capped and w.T_max == 10.0
        assert w.solutions["min"].verified and w.solutions["max"].verified
        assert w.solutions["max"].t_final == pytest.approx(10.0)
    u = seed_window["lgl"].solutions["min"].u  # every LGL node is collocated
    assert np.max(np.abs(u)) <= 6.0 + 1e-6 and np.all(np.max(np.abs(u), axis=0) > 6.0 - 1e-4)
    lgl, lg = seed_window["lgl"].T_min, seed_window["lg"].T_min
    assert abs(lgl - lg) / lgl < WINDOW_AGREEMENT


def test_seed_window_is_consistent_with_fixed_time_solves(seed_window):
    w = seed_window["lgl"]
    opts = {**w.options, "mesh": "adaptive"}  # saturated rates: a fixed mesh overshoots
    inside = [w.T_min * 1.01, 2.0]
    for T in inside:
        sol = solve(flight_ocp(SEED.replace(T=T)), "lgl", **opts)
        assert sol.verified, (T, sol.verification.message)
    outside = solve(flight_ocp(SEED.replace(T=w.T_min * 0.99)), "lgl", **w.options)
    assert not outside.success


def test_window_global_search_finds_the_shorter_flight_at_negative_momentum():
    # Issue 11: at P0 = -0.01 the local search (from the scenario's T = 0.5 s) verifies
    # a local minimum of 2.98 s. Started from longer flights IPOPT converges to about
    # 2.796 s, which does not verify on 10 x 16 nodes (bang-bang switches inside
    # segments); on its arcs (one phase per arc, the ankle rate off its bounds on some)
    # the minimum time verifies, shorter (issue 25: 2.78726 s, measured 2026-12-25).
    # Issue 25: which flight IPOPT reached depended on what the process had solved
    # before (symbolic="auto" switches a graph from MX to SX on its third solve); the
    # window builds MX throughout, so a window after the local search and one after
    # the cache is cleared give the same answer.
    sc = SEED.replace(P0=-0.01)
    local = flight_time_window(sc, "lgl", global_search=False)
    assert local.T_min is not None
    w = flight_time_window(sc, "lgl")
    assert w.T_min <= local.T_min * (1 + 1e-6)
    assert 2.75 < w.T_min < 2.86
    sol = w.solutions["min"]
    assert sol.verified and sol.t_final == pytest.approx(w.T_min, rel=1e-12)
    m = w.statuses["min"]
    shortest = min(r["t_final"] for r in w.searches["min"] if r["start"].startswith("T=") and r["success"])
    assert m["source"] == "minimum time" and m["arcs"] and w.T_min < shortest
    switches = [float(v) for v in m["switch_times"].split(",")]
    assert switches == sorted(switches) and all(0.0 < v < w.T_min for v in switches)
    assert w.T_max_capped and w.T_max == 10.0
    methods.clear_build_cache()
    again = flight_time_window(sc, "lgl")
    assert again.T_min == pytest.approx(w.T_min, rel=1e-9) and again.statuses["min"]["arcs"] == m["arcs"]


def test_window_longest_flight_is_a_verified_maximum_time_on_its_arcs():
    # Issue 25: at P0 = 0.14 the maximum-time solve converges at 0.3229 s, but its
    # bang-bang controls overshoot the bound between nodes (0.41 rad/s) and the
    # re-integration misses the landing (2.9e-3 rad). On the arcs it shows, one phase of
    # free duration each, the maximum time verifies, and it is longer (measured
    # 2026-12-25: 0.32294204 s against 0.32293954 s).
    w = flight_time_window(SEED.replace(P0=0.14), "lgl")
    st = w.statuses["max"]
    fixed = w.solutions["max_time"]
    assert fixed.success and not fixed.verified
    assert st["source"] == "maximum time" and st["arcs"] and not w.T_max_capped
    assert w.T_min < fixed.t_final < w.T_max
    sol = w.solutions["max"]
    assert sol.verified and sol.t_final == pytest.approx(w.T_max, rel=1e-12)
    switches = [float(v) for v in st["switch_times"].split(",")]
    assert len(switches) >= 3 and all(0.0 < v < w.T_max for v in switches)
    # A second method proves a flight 1e-5 shorter feasible: the energy-optimal problem
    # on Gauss-Radau's adaptive mesh from the window's 16 x 10 nodes, from the arcs' flight
    # (measured 2026-12-25: 0.5 s; 1e-6 shorter it verifies too, in 26 s).
    near = flight_ocp(SEED.replace(P0=0.14, T=w.T_max * (1 - 1e-5)))
    assert solve(near, "lgr", mesh="adaptive", nodes=10, segments=16, guess=sol).verified
    from studies.case import distinct_optima
    from studies.record_fields import window_fields

    row = window_fields(w, distinct_optima)  # a time-extremal objective is no energy
    assert math.isnan(row["min_cost"]) and math.isnan(row["max_cost"])
    assert row["window_max_arcs"] == st["arcs"] and row["T_max"] == w.T_max


def test_window_minimum_time_is_a_verified_minimum_time_flight_that_a_second_method_confirms():
    # Issue 25: fig5's T_min is the exact solve's verified minimum time, not an energy
    # confirmation 0.1 % above an unverified one. LGL's and LG's own adaptive minimum
    # times from it (free knots) verify no shorter flight, and agree to 1e-5 (measured
    # 2.0e-6 and 4.1e-6 above: their junctions converge more slowly, issue 21).
    sc = SEED.replace(P0=0.12)
    w = flight_time_window(sc, "lgl", global_search=False)
    m = w.statuses["min"]
    assert m["source"] == "minimum time" and m["exact"] == "ok" and w.solutions["min"].verified
    switches = [float(v) for v in m["switch_times"].split(",")]
    assert len(switches) >= 1 and all(0.0 < v < w.T_min for v in switches)
    prob = feasibility.time_extremal_ocp(flight_ocp(sc), "min", (1e-3, 10.0), t_final_guess=w.T_min)
    others = {m: solve(prob, m, mesh="adaptive", knots="free", guess=w.solutions["min"]) for m in ("lgl", "lg")}
    verified = {m: s.t_final for m, s in others.items() if s.verified}
    # Which of the two verifies depends on the rounding of their refinement paths (both
    # did in one process, LGL alone did not after the rest of this file); one must.
    assert verified, {m: s.stats["mesh_status"] for m, s in others.items()}
    for t in verified.values():
        assert w.T_min <= t * (1 + 1e-9)
        assert abs(t - w.T_min) / w.T_min < 1e-5


def test_zero_momentum_flight_time_is_free():
    # With P0 = 0 a resting robot (u = 0) does not rotate (dth1/dt = P0 / D1 = 0), so
    # any flight longer than the shortest one is feasible: reach xT, then wait.
    assert np.allclose(np.asarray(dynamics(SEED.xT, [0.0, 0.0], 0.0)), 0.0, atol=1e-15)
    assert abs(float(np.asarray(dynamics(SEED.xT, [0.0, 0.0], 0.02))[0])) > 0.1  # rad/s drift otherwise
    w = flight_time_window(SEED.replace(P0=0.0), "lgl")
    assert w.T_max_capped and w.T_max == 10.0
    assert w.T_min is not None and w.solutions["min"].verified
    d = w.as_dict()
    assert all(v is None or isinstance(v, (bool, int, float, str)) for v in d.values())


# -- validation before any work ------------------------------------------------------


@pytest.fixture
def no_solve(monkeypatch):
    def boom(*a, **k):
        raise AssertionError("a solve ran before validation")

    monkeypatch.setattr(methods, "solve", boom)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"scenario": "seed"}, "`scenario` must be a hopmodel.Scenario"),
        ({"nodes": 1}, "`nodes` must be an integer >= 2"),
        ({"nodes": 2.5}, "`nodes` must be an integer >= 2"),
        ({"nodes": True}, "`nodes` must be an integer >= 2"),
        ({"margin": 0.0}, "`margin` must be a number in \\(0, 0.5\\)"),
        ({"margin": 0.5}, "`margin`"),
        ({"margin": float("nan")}, "`margin`"),
        ({"method": "nope"}, "unknown method 'nope'"),
        ({"method": "indirect"}, "direct method"),
        ({"bogus": 1}, "unknown option"),
        ({"tol": -1.0}, "option `tol`"),
        ({"formulation": "box"}, "`formulation`"),
        ({"guess": None}, "`guess`"),
        ({"global_search": "yes"}, "`global_search`"),
        ({"multistart": 0.5}, "`multistart`"),
    ],
)
def test_min_control_bound_validation(no_solve, kwargs, match):
    kwargs = {"scenario": SEED, **kwargs}
    with pytest.raises(ValueError, match=match):
        min_control_bound(**kwargs)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"scenario": 3}, "`scenario` must be a hopmodel.Scenario"),
        ({"scenario": SEED.replace(toe_clearance=True)}, "toe_clearance"),
        ({"nodes": 0}, "`nodes`"),
        ({"T_cap": 0.0}, "`T_cap` must be a positive finite number"),
        ({"T_cap": -1.0}, "`T_cap`"),
        ({"T_cap": float("inf")}, "`T_cap`"),
        ({"T_cap": float("nan")}, "`T_cap`"),
        ({"T_lo": 0.0}, "`T_lo`"),
        ({"T_lo": 20.0}, "`T_lo` must be < `T_cap`"),
        ({"method": "nope"}, "unknown method"),
        ({"segments": 0}, "option `segments`"),
        ({"global_search": -1}, "`global_search`"),
        ({"global_search": 1.5}, "`global_search`"),
        ({"multistart": -1}, "`multistart`"),
        ({"seed": True}, "`seed`"),
        ({"exact_method": "indirect"}, "`exact_method` must be a direct method with an adaptive mesh"),
        ({"exact_method": "nope"}, "unknown method"),
    ],
)
def test_flight_time_window_validation(no_solve, kwargs, match):
    kwargs = {"scenario": SEED, **kwargs}
    with pytest.raises(ValueError, match=match):
        flight_time_window(**kwargs)


def test_generic_validation(no_solve):
    with pytest.raises(ValueError, match="`ocp` must be a methods.OCP"):
        control_bound("di")
    with pytest.raises(ValueError, match="no controls"):
        min_max_control_ocp(
            OCP(n_x=1, n_u=0, dynamics=lambda t, x, u: -x[0], terminal_cost=lambda tf, xf: xf[0], x_initial=[1.0])
        )
    with pytest.raises(ValueError, match="`sense`"):
        feasibility.time_extremal_ocp(_double_integrator(), "longest", (0.1, 1.0))


@pytest.mark.slow
def test_window_confirms_the_longest_flight_within_1e_6_of_the_converged_maximum_time(monkeypatch):
    # Issues 21 and 25: where no maximum time verifies, on the fixed mesh or on its arcs
    # (the arcs are switched off here to reach that path), the longest flight is proved
    # by an energy-optimal flight just below the longest converged maximum time. At
    # P0 = 0.04 it converges at 1.754134 s on LGL's 16 x 10 nodes but does not verify
    # (its bang-bang rates overshoot between nodes); the energy flight 1e-6 below it, on
    # LGR's adaptive mesh, verifies (measured 2026-12-25: 1.7541323 s in 1.4 s; LGL's
    # placed breaks verified 0.1 % below, in 13 s).
    from studies.feasibility import window

    monkeypatch.setattr(window, "solve_on_arcs", lambda *a, **k: None)
    w = flight_time_window(SEED.replace(P0=0.04), "lgl")
    m = w.statuses["max"]
    assert m["source"] == "energy" and not w.T_max_capped
    assert m["candidate_t_final"] * (1 - 1.0001e-6) <= w.T_max < m["candidate_t_final"]
    sol = w.solutions["max"]
    assert sol.verified and sol.t_final == pytest.approx(w.T_max, rel=1e-12)
    confirmed = [r for r in w.searches["max"] if r["verified"] and r["start"].startswith("lgr energy")]
    assert confirmed and confirmed[-1]["t_final"] == pytest.approx(w.T_max, rel=1e-12)
    # The rates reach and leave their bounds several times (each a switch, in (0, T_max)).
    switches = [float(v) for v in m["switch_times"].split(",")]
    assert len(switches) >= 4 and all(0.0 < v < w.T_max for v in switches)
    # A second method, from the same start mesh, confirms the flight and its energy.
    lg = solve(flight_ocp(SEED.replace(P0=0.04, T=w.T_max)), "lg", mesh="adaptive", nodes=10, segments=16, guess=sol)
    assert lg.verified and lg.cost == pytest.approx(sol.cost, rel=1e-6)
