"""The hopper model against model.md's test vectors and its physics.

Checks are properties (geometry, conservation, the landing condition, problem
structure), or numbers from model.md; none is a snapshot of hopmodel's own output.
"""

import math

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import hopmodel
from hopmodel import (
    Delta,
    HopperParams,
    Scenario,
    angular_momentum,
    com,
    dynamics,
    flight_ocp,
    link_angles,
    paper_scenario,
    paper_scenarios,
    positions,
    toe,
    toe_height,
    toe_height_from_states,
    toe_rel_com,
    vy0,
    yG0,
)

P = HopperParams()

# model.md, "Test vectors": x (deg), D1, D2, D3, G (m), F - G (m).
VECTORS = [
    ([-5, -25, -18], (0.06939919, -0.02814108, -0.00832734), (0.09357071, -0.01403637), (-0.47500467, -0.18201396)),
    ([-5, -125, -35], (0.05133480, -0.01872974, -0.00593305), (0.11179721, -0.01857666), (0.17590034, -0.28012552)),
]


def random_postures(n, seed):
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (n, 3))


# -- parameters ----------------------------------------------------------------------


def test_params_defaults_are_table_1():
    assert P.l == (0.11, 0.26, 0.174)
    assert P.lS == (0.11, 0.105, 0.082)
    assert P.m == (4.24, 0.06, 0.14)
    assert P.I == (0.034, 0.0033, 0.0038)
    assert P.g == 9.81


@pytest.mark.parametrize("field, value", [("m2", 0.0), ("l1", -0.1), ("I3", float("nan")), ("lS2", "0.1")])
def test_params_validation_names_the_field(field, value):
    with pytest.raises(ValueError, match=f"`{field}`"):
        HopperParams(**{field: value})


def test_params_hashable_and_replace():
    assert hash(P) == hash(HopperParams(m1=4.24)) and P == HopperParams(m1=4.24)
    assert P.replace(m1=5).m1 == 5.0 and isinstance(P.replace(m1=5).m1, float)
    with pytest.raises(ValueError, match="unknown HopperParams field.*valid fields"):
        P.replace(mass=1.0)


# -- kinematics and momentum ---------------------------------------------------------


@pytest.mark.parametrize("x_deg, D, G, FG", VECTORS)
def test_model_md_vectors(x_deg, D, G, FG):
    x = np.radians(x_deg)
    np.testing.assert_allclose(Delta(x, P), D, rtol=0, atol=1e-7)
    np.testing.assert_allclose(com(x, P), G, rtol=0, atol=1e-7)
    np.testing.assert_allclose(toe_rel_com(x, P), FG, rtol=0, atol=1e-7)
    np.testing.assert_allclose(toe(x, P) - com(x, P), FG, rtol=0, atol=1e-7)


def test_geometry_link_lengths_and_model_md_postures():
    x = random_postures(50, 1)
    pts = positions(x, P)
    th = link_angles(x)
    np.testing.assert_allclose(np.linalg.norm(pts["p1"], axis=1), P.lS1)
    np.testing.assert_allclose(np.linalg.norm(pts["K"], axis=1), P.l2)
    np.testing.assert_allclose(np.linalg.norm(pts["F"] - pts["K"], axis=1), P.l3)
    np.testing.assert_allclose(np.linalg.norm(pts["p3"] - pts["K"], axis=1), P.lS3)
    # The leg hangs from the hip: K = -l2 (cos th2, sin th2), th2 = th1 - th12.
    np.testing.assert_allclose(th[:, 1], x[:, 0] - x[:, 1])
    np.testing.assert_allclose(pts["K"][:, 0], -P.l2 * np.cos(x[:, 0] - x[:, 1]))
    # model.md: at take-off the ankle is behind and below the hip, at landing in front and below.
    K0, KT = positions(np.radians([-5, -25, -18]))["K"], positions(np.radians([-5, -125, -35]))["K"]
    assert K0[0] < 0 and K0[1] < 0 and KT[0] > 0 and KT[1] < 0


def test_numeric_and_symbolic_calls_agree():
    x_num = np.radians([10.0, -40.0, 25.0])
    xs = ca.SX.sym("x", 3)
    for fn in (com, toe, toe_rel_com):
        expr = fn(xs, P)
        assert isinstance(expr, ca.SX)
        np.testing.assert_allclose(
            np.array(ca.Function("f", [xs], [expr])(x_num)).ravel(), fn(x_num, P), rtol=1e-14, atol=1e-15
        )
    D_sym = ca.Function("D", [xs], list(Delta(xs, P)))(x_num)
    np.testing.assert_allclose([float(d) for d in D_sym], Delta(x_num, P), rtol=1e-14)
    xm = ca.MX.sym("x", 3)
    assert isinstance(com(xm, P), ca.MX)


def test_batched_calls_match_single_calls():
    x = random_postures(5, 2)
    u = np.random.default_rng(3).uniform(-6, 6, (5, 2))
    f_batch = dynamics(x, u, 0.02, P)
    assert f_batch.shape == (5, 3)
    for k in range(5):
        np.testing.assert_allclose(f_batch[k], dynamics(x[k], u[k], 0.02, P), rtol=1e-14)
    np.testing.assert_allclose(com(ca.DM(x[0]), P), com(x[0], P), rtol=1e-15)
    np.testing.assert_allclose(com(x[0].reshape(3, 1), P), com(x[0], P), rtol=1e-15)
    with pytest.raises(ValueError, match="`x` must have shape"):
        com([0.0, 0.0], P)


def test_D1_positive_and_is_inertia_about_G():
    x = random_postures(200, 4)
    D1, _, _ = Delta(x, P)
    assert np.all(D1 > 0)
    # A rigid rotation at 1 rad/s: mu = sum m_i |p_i - G|^2 + I_i, the moment of inertia about G.
    pts, G = positions(x, P), com(x, P)
    J = sum(m * np.sum((pts[k] - G) ** 2, axis=1) + I for k, m, I in zip(("p1", "p2", "p3"), P.m, P.I))
    np.testing.assert_allclose(D1, J, rtol=1e-12)
    rigid = np.tile([1.0, 0.0, 0.0], (len(x), 1))
    np.testing.assert_allclose(angular_momentum(x, rigid, P), J, rtol=1e-12)


def test_D_independent_of_th1():
    x = random_postures(30, 5)
    shifted = x.copy()
    shifted[:, 0] = np.random.default_rng(6).uniform(-10, 10, len(x))
    for a, b in zip(Delta(x, P), Delta(shifted, P)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15)


def test_angular_momentum_linear_in_rates():
    x = random_postures(20, 7)
    xdot = np.random.default_rng(8).normal(size=(20, 3))
    D = np.column_stack(Delta(x, P))
    np.testing.assert_allclose(angular_momentum(x, xdot, P), np.sum(D * xdot, axis=1), rtol=1e-12, atol=1e-15)


def _fd_momentum(traj, t, h):
    """mu about G from central differences of absolute positions and link angles."""
    xc, xp, xm = traj(t).T, traj(t + h).T, traj(t - h).T
    pc, pp, pm = positions(xc, P), positions(xp, P), positions(xm, P)
    Gc, Gp, Gm = com(xc, P), com(xp, P), com(xm, P)
    thp, thm = link_angles(xp), link_angles(xm)
    mu = np.zeros(len(t))
    for i, key in enumerate(("p1", "p2", "p3")):
        r = pc[key] - Gc
        rdot = ((pp[key] - Gp) - (pm[key] - Gm)) / (2 * h)
        mu += P.m[i] * (r[:, 0] * rdot[:, 1] - r[:, 1] * rdot[:, 0]) + P.I[i] * (thp[:, i] - thm[:, i]) / (2 * h)
    return mu


@pytest.mark.parametrize("seed, P0", [(0, 0.02), (1, -0.05), (2, 0.0)])
def test_flight_dynamics_conserve_finite_difference_momentum(seed, P0):
    rng = np.random.default_rng(seed)
    # Smooth controls bounded by 6 rad/s: three sinusoids per joint, amplitudes summing to <= 6.
    amp = rng.uniform(0, 1, (2, 3))
    amp *= 6.0 / amp.sum(axis=1, keepdims=True)
    freq, phase = rng.uniform(2, 15, (2, 3)), rng.uniform(0, 2 * np.pi, (2, 3))

    def u(t):
        return np.sum(amp * np.sin(freq * t + phase), axis=1)

    x0 = np.radians([-5.0, -25.0, -18.0]) + rng.uniform(-0.3, 0.3, 3)
    sol = solve_ivp(
        lambda t, x: dynamics(x, u(t), P0, P),
        (0.0, 0.5),
        x0,
        method="DOP853",
        rtol=1e-10,
        atol=1e-10,
        dense_output=True,
    )
    assert sol.success
    t = np.linspace(0.05, 0.45, 17)
    # A central difference errs by (h^2/6) times third time derivatives of the link
    # positions and angles. With rates up to ~6 rad/s that is 4e-6..2e-5 kg m^2/s at
    # h = 1e-2 for these draws, so 4e-8..2e-7 at h = 1e-3; rounding (eps/h ~ 1e-13)
    # and the rtol = 1e-10 integration error lie far below. The 1e-6 bound keeps a
    # factor 5 over that, while a model error (drift sign, a wrong D) shows as O(P0)
    # or O(D u) ~ 1e-2.
    err = np.abs(_fd_momentum(sol.sol, t, 1e-3) - P0).max()
    assert err < 1e-6
    # What is left is the difference quotient's own error: it shrinks as h^2.
    e1, e2 = (np.abs(_fd_momentum(sol.sol, t, h) - P0).max() for h in (1e-2, 5e-3))
    assert 3.5 < e1 / e2 < 4.5


# -- scenarios -----------------------------------------------------------------------


def test_paper_scenarios():
    seed = paper_scenario("seed")
    assert seed.x0_deg == (-5.0, -25.0, -18.0) and seed.xT_deg == (-5.0, -125.0, -35.0)
    assert (seed.T, seed.P0, seed.u_max, seed.vx0) == (0.5, 0.02, 6.0, 1.0)
    assert paper_scenario("seed-umax15") == seed.replace(u_max=15.0)
    assert paper_scenario("seed-T1") == seed.replace(T=1.0)
    assert set(paper_scenarios()) == {"seed", "seed-umax15", "seed-T1"}
    np.testing.assert_allclose(seed.x0, np.array([-5.0, -25.0, -18.0]) * math.pi / 180)


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"u_max": 0.0}, r"`u_max` must be > 0"),
        ({"u_max": -6.0}, r"`u_max` must be > 0"),
        ({"u_max": float("nan")}, r"`u_max` must be > 0"),
        ({"P0": float("nan")}, r"`P0` must be finite"),
        ({"T": 0.0}, r"`T` must be > 0"),
        ({"T": -0.5}, r"`T` must be > 0"),
        ({"vx0": float("inf")}, r"`vx0` must be finite"),
        ({"x0_deg": (1.0, 2.0)}, r"`x0_deg` must be 3 angles"),
        ({"xT_deg": (1.0, float("nan"), 2.0)}, r"`xT_deg\[1\]` must be finite"),
        ({"P0": "0.02"}, r"`P0` must be a real number"),
        ({"T_bounds": (1.0, 0.5)}, r"`T_bounds` must satisfy"),
        ({"params": {"m1": 1.0}}, r"`params` must be a HopperParams"),
        ({"T": None, "toe_clearance": True}, r"`toe_clearance` needs a fixed flight time"),
        ({"u_mx": 6.0}, r"unknown Scenario field\(s\) \['u_mx'\]; valid fields: .*'u_max'"),
    ],
)
def test_scenario_validation(changes, match):
    with pytest.raises(ValueError, match=match):
        paper_scenario("seed").replace(**changes)


def test_unknown_paper_scenario_lists_names():
    with pytest.raises(ValueError, match=r"unknown paper scenario 'seed2'; valid names: \['seed'"):
        paper_scenario("seed2")


def test_scenario_coercion_hash_and_roundtrip():
    sc = paper_scenario("seed").replace(T=1, x0_deg=[0, -30, -20], u_max=float("inf"))
    assert sc.T == 1.0 and isinstance(sc.T, float) and sc.x0_deg == (0.0, -30.0, -20.0)
    assert hash(sc) == hash(Scenario.from_dict(sc.as_dict()))
    assert Scenario.from_dict(sc.as_dict()) == sc
    assert "u_max" in Scenario.fields() and "toe_clearance" in Scenario.fields()
    assert paper_scenario("seed").replace(T=None).free_time


# -- ballistics ----------------------------------------------------------------------


def _path(sc, T):
    """Some state path from x0 (t = 0) to xT (t = T), not a solution of anything."""

    def x(t):
        s = np.asarray(t, dtype=float)[..., None] / T
        return sc.x0 + (sc.xT - sc.x0) * s**2 + 0.4 * np.sin(np.pi * s) * np.array([1.0, -1.0, 0.5])

    return x


@pytest.mark.parametrize("T", [0.1, 0.5, 1.0])
def test_vy0_puts_toe_on_ground_at_take_off_and_landing(T):
    sc = paper_scenario("seed").replace(T=T)
    x = _path(sc, T)
    t = np.array([0.0, T])
    np.testing.assert_allclose(toe_height_from_states(sc, t, x(t)), [0.0, 0.0], atol=1e-14)
    free = sc.replace(T=None)
    np.testing.assert_allclose(toe_height_from_states(free, t, x(t), T=T), [0.0, 0.0], atol=1e-14)
    assert yG0(sc) == pytest.approx(-toe_rel_com(sc.x0, sc.params)[1])
    # The centre of mass rises and falls: vy0 - g T / 2 is only the posture change.
    assert vy0(sc) - sc.params.g * T / 2 == pytest.approx((toe_rel_com(sc.x0)[1] - toe_rel_com(sc.xT)[1]) / T)


def test_toe_height_from_a_solution_like_object():
    sc = paper_scenario("seed")
    x = _path(sc, sc.T)

    class Sol:
        t_final = sc.T

        @staticmethod
        def state_at(t):
            return x(t)

    t = np.linspace(0, sc.T, 11)
    np.testing.assert_allclose(toe_height(sc, Sol, t), toe_height_from_states(sc, t, x(t)), rtol=1e-15)
    h0 = toe_height(sc, Sol, 0.0)
    assert isinstance(h0, float) and abs(h0) < 1e-14
    with pytest.raises(ValueError, match="`T` is required"):
        vy0(sc.replace(T=None))


# -- the optimal control problem -----------------------------------------------------


def test_flight_ocp_values():
    sc = paper_scenario("seed")
    ocp = flight_ocp(sc)
    assert (ocp.n_x, ocp.n_u) == (3, 2)
    assert ocp.state_names == ("th1", "th12", "th23") and ocp.control_names == ("u1", "u2")
    np.testing.assert_allclose(ocp.x_initial, np.radians(sc.x0_deg))
    np.testing.assert_allclose(ocp.x_final, np.radians(sc.xT_deg))
    assert ocp.t_final == 0.5 and ocp.u_bounds == ((-6.0, -6.0), (6.0, 6.0))
    assert ocp.parameters == {"P0": 0.02} and ocp.path_constraints is None

    fns = ocp.functions()
    rng = np.random.default_rng(9)
    for _ in range(5):
        x, u, P0 = rng.uniform(-2, 2, 3), rng.uniform(-6, 6, 2), rng.uniform(-0.1, 0.1)
        np.testing.assert_allclose(np.array(fns.f(0.0, x, u, P0)).ravel(), dynamics(x, u, P0, P), rtol=1e-14)
        assert float(fns.L(0.0, x, u, P0)) == pytest.approx(u @ u)
        assert abs(float(fns.invariants["angular_momentum"](0.0, x, u, P0))) < 1e-14

    free = flight_ocp(sc.replace(T=None, T_bounds=(0.05, 2.0)))
    assert free.t_final is None and free.t_final_bounds == (0.05, 2.0)
    unbounded = flight_ocp(sc.replace(u_max=float("inf")))
    assert unbounded.u_bounds == ((-math.inf, -math.inf), (math.inf, math.inf))


def test_flight_ocp_callables_shared_across_number_changes():
    a = flight_ocp(paper_scenario("seed"))
    b = flight_ocp(paper_scenario("seed").replace(P0=0.0, T=1.0, u_max=15.0, x0_deg=(0, -20, -10)))
    for field in ("dynamics", "running_cost", "terminal_cost", "path_constraints"):
        assert getattr(a, field) is getattr(b, field)
    assert a.invariants["angular_momentum"] is b.invariants["angular_momentum"]
    assert a.structure_key == b.structure_key
    assert (a.parameters["P0"], b.parameters["P0"]) == (0.02, 0.0)

    other_params = flight_ocp(paper_scenario("seed").replace(params=P.replace(m1=4.0)))
    assert other_params.dynamics is not a.dynamics
    clear = flight_ocp(paper_scenario("seed").replace(toe_clearance=True))
    assert clear.path_constraints is not None and clear.structure_key != a.structure_key
    clear_T1 = flight_ocp(paper_scenario("seed-T1").replace(toe_clearance=True, P0=0.0))
    assert clear_T1.path_constraints is clear.path_constraints
    assert clear_T1.structure_key == clear.structure_key


@pytest.mark.parametrize("name", ["seed", "seed-T1"])
def test_toe_clearance_constraint_is_the_toe_height(name):
    sc = paper_scenario(name).replace(toe_clearance=True)
    ocp = flight_ocp(sc)
    assert ocp.parameters == {"P0": sc.P0, "yG0": yG0(sc), "vy0": vy0(sc)}
    g = ocp.functions().g
    p = list(ocp.parameters.values())
    x = _path(sc, sc.T)
    t = np.linspace(0, sc.T, 7)
    h = [float(g(tk, x(tk), [0.0, 0.0], p)) for tk in t]
    np.testing.assert_allclose(h, toe_height_from_states(sc, t, x(t)), atol=1e-14)
    assert abs(h[0]) < 1e-14 and abs(h[-1]) < 1e-14


def test_public_names():
    for name in (
        "HopperParams",
        "Scenario",
        "flight_ocp",
        "paper_scenario",
        "positions",
        "com",
        "toe",
        "Delta",
        "angular_momentum",
        "toe_height",
    ):
        assert name in hopmodel.__all__ and hasattr(hopmodel, name)
