"""The registered benchmark problems, each with its optimum derived or cited.

Every factory's docstring holds the derivation (or the citation) of J*; the
``reference`` field summarises it. Costate convention as in :mod:`problems.classic`:
``H = L + lam^T f``, ``lam' = -dH/dx``. Nondimensional unless units are given.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from hopmodel import flight_ocp, paper_scenario
from methods import OCP, MultiPhaseOCP

from . import Problem, register
from . import classic

__all__ = [
    "GODDARD",
    "CART_POLE",
    "HOPPER_OPTIMA",
    "bryson_denham_cost",
    "moon_lander_switch",
    "unstable_gramian_cost",
    "brachistochrone_time",
]

INF = math.inf


# ------------------------------------------------------------------ the classic ones


@register("double-integrator")
def _double_integrator() -> Problem:
    ocp, known = classic.double_integrator()
    return Problem(
        "double-integrator",
        ocp,
        known.cost,
        "minimum energy rest to rest, u* = 6 - 12 t, J* = 12 (problems.classic.double_integrator)",
        1e-12,
        ("lq", "smooth"),
        known=known,
    )


@register("lq-scalar")
def _lq_scalar() -> Problem:
    ocp, known = classic.lq_scalar()
    return Problem(
        "lq-scalar",
        ocp,
        known.cost,
        "Riccati equation integrated backward at rtol = atol = 1e-12, J* = P(0) x0^2 (problems.classic.lq_scalar)",
        1e-10,
        ("lq", "smooth"),
        known=known,
    )


@register("smooth")
def _smooth() -> Problem:
    ocp, known = classic.smooth_problem()
    return Problem(
        "smooth",
        ocp,
        known.cost,
        "LQ with P = tanh(1 - t), J* = tanh(1) (problems.classic.smooth_problem)",
        1e-12,
        ("lq", "smooth"),
        known=known,
    )


@register("smooth-free-time")
def _smooth_free_time() -> Problem:
    ocp, known = classic.smooth_free_time()
    return Problem(
        "smooth-free-time",
        ocp,
        known.cost,
        "J(tf) = tf + 1/tf is least at tf* = 1, J* = 2 (problems.classic.smooth_free_time)",
        1e-12,
        ("smooth", "free-final-time"),
        switches={"t_final": 1.0},
        known=known,
    )


@register("bounded-double-integrator")
def _bounded_double_integrator() -> Problem:
    ocp, known, (a, b) = classic.bounded_double_integrator(5.0)
    return Problem(
        "bounded-double-integrator",
        ocp,
        known.cost,
        "|u| <= 5: u = sat(-lam2/2), bound arcs to a = 1/2 - sqrt(3/4 - 3/5) and from 1 - a, "
        "J* = 25 (2a + 2c/3) (problems.classic.bounded_double_integrator)",
        1e-12,
        ("lq", "control-constraint"),
        switches={"leave_bound": a, "reach_bound": b},
        known=known,
    )


@register("min-time-double-integrator")
def _min_time_double_integrator() -> Problem:
    ocp, known = classic.min_time_double_integrator()
    return Problem(
        "min-time-double-integrator",
        ocp,
        known.cost,
        "bang-bang +1 then -1, switch at tf/2 = 1, tf* = J* = 2 (problems.classic.min_time_double_integrator)",
        1e-12,
        ("bang-bang", "free-final-time"),
        switches={"switch": 1.0, "t_final": 2.0},
        known=known,
    )


@register("min-time-asymmetric")
def _min_time_asymmetric() -> Problem:
    ocp, known, t1 = classic.min_time_asymmetric()
    return Problem(
        "min-time-asymmetric",
        ocp,
        known.cost,
        "bang-bang to x = 1 at speed 1/2: switch at t1 = sqrt(9/8), tf* = 2 t1 - 1/2 "
        "(problems.classic.min_time_asymmetric)",
        1e-12,
        ("bang-bang", "free-final-time"),
        switches={"switch": t1, "t_final": 2 * t1 - 0.5},
        known=known,
    )


def _di_dynamics(t, x, u):
    return ca.vertcat(x[1], u[0])


def _no_running_cost(t, x, u):
    return 0


def _final_time(tf, xf):
    return tf


@register("min-time-two-phase")
def min_time_two_phase() -> Problem:
    """The minimum-time double integrator as two phases of free duration:
    ``x'' = u``, rest at 0 to rest at 1, ``0 <= u <= 1`` on the first phase and
    ``-1 <= u <= 0`` on the second, ``J = t_f`` (the second phase's terminal cost sees
    the absolute final time).

    Notes
    -----
    Phase 1 (duration ``T1``) may only accelerate, phase 2 (``T2``) only brake, so a
    feasible control also satisfies ``|u| <= 1`` and ``t_f >= 2``, the one-phase optimum
    (``min-time-double-integrator``: ``u = +1`` then ``-1``, switch at 1, ``tf* = 2``).
    That optimum is feasible here (``u = +1`` for ``T1 = 1``, ``u = -1`` for ``T2 = 1``:
    ``x(1) = (1/2, 1)``, ``x(2) = (1, 0)``), so ``J* = tf* = 2``, with the phase boundary
    at the switch, ``t = 1``. The one-phase optimum is unique, so the durations are too.
    The phases hold the control's sign, not its value: the NLP still chooses ``u`` and
    places the switch itself (what a phase per arc gives the local schemes). Only direct
    methods solve multi-phase problems; indirect and python-control refuse before any work.
    """
    accelerate = OCP(
        n_x=2,
        n_u=1,
        dynamics=_di_dynamics,
        running_cost=_no_running_cost,
        t_final=None,
        t_final_bounds=(0.1, 3.0),
        x_initial=[0.0, 0.0],
        u_bounds=([0.0], [1.0]),
        name="accelerate",
    )
    brake = OCP(
        n_x=2,
        n_u=1,
        dynamics=_di_dynamics,
        terminal_cost=_final_time,
        t_final=None,
        t_final_bounds=(0.1, 3.0),
        x_final=[1.0, 0.0],
        u_bounds=([-1.0], [0.0]),
        name="brake",
    )
    _, known = classic.min_time_double_integrator()  # the same optimal control and cost
    return Problem(
        "min-time-two-phase",
        MultiPhaseOCP([accelerate, brake], name="min-time two phases"),
        known.cost,
        "the one-phase minimum-time double integrator's optimum (bang-bang, tf* = 2) is feasible "
        "with the phase boundary at its switch, t = 1, and the phases only restrict it: J* = 2",
        1e-12,
        ("multi-phase", "bang-bang", "free-final-time"),
        switches={"switch": 1.0, "t_final": 2.0},
        known=known,
    )


@register("mayer")
def _mayer() -> Problem:
    ocp, known = classic.mayer_problem()
    return Problem(
        "mayer",
        ocp,
        known.cost,
        "min x(1) of x' = -x + u, |u| <= 1: u = -1 throughout, J* = 2/e - 1 (problems.classic.mayer_problem)",
        1e-12,
        ("mayer", "control-constraint"),
        known=known,
    )


# ------------------------------------------------------------------ state constraint


def _bd_dynamics(t, x, u):
    return ca.vertcat(x[1], u[0])


def _half_u_squared(t, x, u):
    return 0.5 * u[0] ** 2


def bryson_denham_cost(ell: float) -> tuple[float, float, float]:
    """``(J*, t1, t2)`` of the Bryson-Denham problem for ``ell <= 1/6``: ``4/(9 ell)``,
    and the junctions ``3 ell`` and ``1 - 3 ell`` (see :func:`bryson_denham`)."""
    if not 0 < ell <= 1.0 / 6.0:
        raise ValueError(f"`ell` must lie in (0, 1/6] (a boundary arc), got {ell}")
    return 4.0 / (9.0 * ell), 3.0 * ell, 1.0 - 3.0 * ell


@register("bryson-denham")
def bryson_denham(ell: float = 1.0 / 9.0) -> Problem:
    """Bryson-Denham: ``x'' = u``, ``x(0) = x(1) = 0``, ``v(0) = 1``, ``v(1) = -1``,
    ``x <= ell``, ``J = 1/2 int_0^1 u^2 dt``.

    Notes
    -----
    Bryson and Ho, *Applied Optimal Control* (1975), sec. 3.11, example 1. For
    ``ell <= 1/6`` the second-order state constraint is active on ``[3 ell, 1 - 3 ell]``
    with ``u = 0`` there; on the entry arc ``x = ell (1 - (1 - t/(3 ell))^3)``,
    ``v = (1 - t/(3 ell))^2``, ``u = -(2/(3 ell)) (1 - t/(3 ell))``, and the exit arc
    mirrors it. Each arc contributes ``1/2 (4/(9 ell^2)) ell = 2/(9 ell)``, so
    ``J* = 4/(9 ell)``. The default ``ell = 1/9`` gives ``J* = 4`` with junctions
    ``t1 = 1/3`` and ``t2 = 2/3`` (``switches``). ``u`` is continuous, ``u'`` jumps at
    the junctions.
    """
    J, t1, t2 = bryson_denham_cost(ell)
    ocp = OCP(
        n_x=2,
        n_u=1,
        dynamics=_bd_dynamics,
        running_cost=_half_u_squared,
        t_final=1.0,
        x_initial=[0.0, 1.0],
        x_final=[0.0, -1.0],
        x_bounds=([-INF, -INF], [ell, INF]),
        state_names=["x", "v"],
        control_names=["u"],
        name="bryson-denham",
    )

    def u_star(t):
        t = np.asarray(t, dtype=float)
        entry = -(2 / (3 * ell)) * (1 - t / (3 * ell))
        exit_ = -(2 / (3 * ell)) * (1 - (1 - t) / (3 * ell))
        return np.where(t < t1, entry, np.where(t > t2, exit_, 0.0))

    def x_star(t):
        t = np.asarray(t, dtype=float)
        xe = ell * (1 - (1 - t / (3 * ell)) ** 3)
        xx = ell * (1 - (1 - (1 - t) / (3 * ell)) ** 3)
        return np.where(t < t1, xe, np.where(t > t2, xx, ell))

    known = classic.Known(cost=J, t_final=1.0, x=classic._cols(x_star), u=classic._cols(u_star))
    return Problem(
        "bryson-denham",
        ocp,
        J,
        f"Bryson & Ho (1975) sec. 3.11: J* = 4/(9 l) = {J:g} for l = {ell:.6g} <= 1/6, "
        "boundary arc u = 0 between the junctions 3l and 1 - 3l",
        1e-12,
        ("state-constraint", "lq"),
        switches={"entry": t1, "exit": t2},
        known=known,
    )


# ------------------------------------------------------------------ the moon lander

MOON = {"h0": 10.0, "v0": -2.0, "g": 1.5, "u_max": 3.0}


def moon_lander_switch(h0: float, v0: float, g: float, u_max: float) -> tuple[float, float, float]:
    """``(s, t_f, J*)`` of the moon lander (:func:`moon_lander`): the coast ends at ``s``,
    full thrust lands at ``t_f``, fuel ``J* = u_max (t_f - s)``."""
    a = u_max - g
    if a <= 0:
        raise ValueError(f"`u_max` must exceed `g` ({u_max} <= {g}): the lander cannot stop")
    # h(s) = v(s)^2 / (2a), with h(s) = h0 + v0 s - g s^2/2, v(s) = v0 - g s:
    # g (g + a)/(2a) s^2 - v0 (g + a)/a s + v0^2/(2a) - h0 = 0.
    A = g * g / (2 * a) + g / 2
    B = -v0 * (g + a) / a
    C = v0 * v0 / (2 * a) - h0
    s = (-B + math.sqrt(B * B - 4 * A * C)) / (2 * A)
    if s < 0:
        raise ValueError("the lander must thrust from the start: no coast arc")
    tau = -(v0 - g * s) / a
    return s, s + tau, u_max * tau


def _moon_dynamics(t, x, u):
    return ca.vertcat(x[1], -MOON["g"] + u[0])


def _thrust(t, x, u):
    return u[0]


@register("moon-lander")
def moon_lander() -> Problem:
    """The moon lander: ``h' = v``, ``v' = -g + u``, ``0 <= u <= u_max``, minimum fuel
    ``J = int_0^tf u dt`` to a soft landing ``h(tf) = v(tf) = 0``, ``tf`` free, ``h >= 0``.

    Notes
    -----
    Meditch, "On the problem of optimal thrust programming for a lunar soft landing",
    IEEE Trans. Automatic Control 9 (1964); here in the normalised form without the
    mass state (thrust acceleration as the control), ``h0 = 10``, ``v0 = -2``,
    ``g = 1.5``, ``u_max = 3``. Since ``v(tf) - v0 = int (u - g)``, the fuel is
    ``J = g tf - v0``: least fuel is least time, so the lander coasts (``u = 0``) until
    ``s`` and then brakes at full thrust (``a = u_max - g``) to land at rest:
    ``h(s) = v(s)^2 / (2a)``. With these numbers ``s = (sqrt(68) - 4)/3 = 1.41540``,
    ``v(s) = -sqrt(17)``, ``tf = s + sqrt(17)/1.5 = 4.16414`` and ``J* = 2 sqrt(17) =
    8.24621`` (:func:`moon_lander_switch`; ``switches``). The indirect method cannot
    express it (H is linear in u).
    """
    s, tf, J = moon_lander_switch(**MOON)
    ocp = OCP(
        n_x=2,
        n_u=1,
        dynamics=_moon_dynamics,
        running_cost=_thrust,
        t_final=None,
        t_final_bounds=(1.0, 10.0),
        t_final_guess=5.0,
        x_initial=[MOON["h0"], MOON["v0"]],
        x_final=[0.0, 0.0],
        x_bounds=([0.0, -INF], [INF, INF]),
        u_bounds=([0.0], [MOON["u_max"]]),
        state_names=["h", "v"],
        control_names=["u"],
        name="moon-lander",
    )
    known = classic.Known(cost=J, t_final=tf, u=classic._cols(lambda t: np.where(t < s, 0.0, MOON["u_max"])))
    return Problem(
        "moon-lander",
        ocp,
        J,
        "Meditch (1964), normalised without mass: fuel = g tf - v0, so coast then full thrust; "
        "switch s = (sqrt(68) - 4)/3, tf = s + sqrt(17)/1.5, J* = 2 sqrt(17)",
        1e-12,
        ("bang-bang", "free-final-time"),
        switches={"switch": s, "t_final": tf},
        known=known,
    )


# ------------------------------------------------------------------ Goddard's rocket

#: COPS 3.0's Goddard rocket constants (Dolan, More & Munson 2004, problem 10).
GODDARD = {"h0": 1.0, "v0": 0.0, "m0": 1.0, "g0": 1.0, "Tc": 3.5, "hc": 500.0, "vc": 620.0, "mc": 0.6}


def _goddard_dynamics(t, x, u):
    p = GODDARD
    h, v, m = x[0], x[1], x[2]
    c = 0.5 * math.sqrt(p["g0"] * p["h0"])
    Dc = 0.5 * p["vc"] * p["m0"] / p["g0"]
    drag = Dc * v**2 * ca.exp(-p["hc"] * (h - p["h0"]) / p["h0"])
    g = p["g0"] * (p["h0"] / h) ** 2
    return ca.vertcat(v, (u[0] - drag) / m - g, -u[0] / c)


def _minus_height(tf, xf):
    return -xf[0]


@register("goddard")
def goddard() -> Problem:
    """Goddard's rocket in the COPS 3.0 form: maximise the final height.

    ``h' = v``, ``v' = (T - D(h, v))/m - g(h)``, ``m' = -T/c`` with drag
    ``D = D_c v^2 exp(-h_c (h - h0)/h0)``, ``g = g0 (h0/h)^2``, ``c = 0.5 sqrt(g0 h0)``,
    ``D_c = 0.5 v_c m0 / g0``, ``0 <= T <= T_max = T_c g0 m0``, from rest at
    ``h0 = m0 = 1`` until the fuel is spent (``m(tf) = m_c m0 = 0.6``), ``tf`` free,
    ``h >= h0``, ``v >= 0``, ``m_f <= m <= m0``. The cost is ``-h(tf)``.

    Notes
    -----
    Dolan, More and Munson, "Benchmarking optimization software with COPS 3.0",
    Argonne ANL/MCS-TM-273 (2004), sec. 10: the final height 1.01283 for every mesh
    (50-400 points) they report. The control is full thrust, a singular arc, then
    a coast (T = 0). The optimum here is the two methods' agreement (lgr on an
    adaptive mesh and Hermite-Simpson at 400 intervals, both verified, see
    tests/test_problems.py). Measured: lgr adaptive at mesh_tol 1e-8 and 1e-9 gives
    ``h(tf)`` = 1.0128367 and 1.0128361 (the latter's control re-integrated by CVODES
    reaches 1.01283613 with terminal error 1.3e-8: an admissible lower bound), Hermite-
    Simpson at 400 and 800 intervals 1.0128359 and 1.0128349; so J* = -1.012836 to
    1e-6. COPS's 1.01283 is its own discretisation's value (our trapezoid at 2000
    intervals gives 1.0128300). The switches (``switches``) are those solutions' and are
    known only to about 1e-3: full thrust ends at 0.0207 +- 0.001, the singular arc at
    0.0757 +- 0.001 (then ``T = 0``), ``tf* = 0.19882 +- 3e-5``. A singular arc's ends
    are ill-conditioned, so do not use them as exact knots.
    """
    p = GODDARD
    Tmax = p["Tc"] * p["g0"] * p["m0"]
    mf = p["mc"] * p["m0"]
    ocp = OCP(
        n_x=3,
        n_u=1,
        dynamics=_goddard_dynamics,
        terminal_cost=_minus_height,
        t_final=None,
        t_final_bounds=(0.05, 1.0),
        t_final_guess=0.2,
        x_initial=[p["h0"], p["v0"], p["m0"]],
        x_final=[None, None, mf],
        x_bounds=([p["h0"], 0.0, mf], [INF, INF, p["m0"]]),
        u_bounds=([0.0], [Tmax]),
        state_names=["h", "v", "m"],
        control_names=["T"],
        name="goddard",
    )
    # COPS's start: h = 1, v = t(1 - t) on the scaled horizon, m linear, half thrust.
    tf0 = 0.2
    guess = {
        "t_final": tf0,
        "x": lambda t: np.column_stack(
            [np.ones_like(t), (t / tf0) * (1 - t / tf0), p["m0"] + (mf - p["m0"]) * t / tf0]
        ),
        "u": lambda t: np.full((np.size(t), 1), Tmax / 2),
    }
    return Problem(
        "goddard",
        ocp,
        GODDARD_OPTIMUM,
        "COPS 3.0 (Dolan, More & Munson 2004, sec. 10): h(tf) = 1.01283 on their meshes; "
        "h(tf) = 1.012836 +- 1e-6 from lgr adaptive and Hermite-Simpson 400/800 agreeing",
        GODDARD_TOLERANCE,
        ("nonlinear", "singular-arc", "free-final-time", "mayer"),
        guess=guess,
        switches=dict(GODDARD_SWITCHES),
    )


#: -h(tf) at the optimum, its relative tolerance, and the switch times in s (see goddard()).
GODDARD_OPTIMUM = -1.012836
GODDARD_TOLERANCE = 1e-6
GODDARD_SWITCHES = {"thrust_end": 0.0207, "coast_start": 0.0757, "t_final": 0.19882}


# ------------------------------------------------------------------ a singular arc


def _track_cost(t, x, u):
    return (x[0] - t / 2) ** 2


def _integrator(t, x, u):
    return u[0]


@register("singular-tracking")
def singular_tracking() -> Problem:
    """``x' = u``, ``|u| <= 1``, ``x(0) = 1``, ``J = int_0^2 (x - t/2)^2 dt``, ``x(2)`` free.

    Notes
    -----
    The gap ``e = x - t/2`` obeys ``e' = u - 1/2 >= -3/2``, so ``e(t) >= 1 - 3t/2``
    for every admissible control: ``u = -1`` closes it fastest, reaching ``e = 0`` at
    ``t1 = 2/3``, and then ``u = 1/2`` keeps it there. That control attains the
    pointwise lower bound ``e^2 >= max(0, 1 - 3t/2)^2``, so it is optimal and
    ``J* = int_0^{2/3} (1 - 3t/2)^2 dt = 2/9``. On ``[2/3, 2]`` the arc is singular:
    ``H = (x - t/2)^2 + lam u`` with ``lam = 0`` there, so H does not fix u; the
    singular control 1/2 lies inside the bounds.
    """
    ocp = OCP(
        n_x=1,
        n_u=1,
        dynamics=_integrator,
        running_cost=_track_cost,
        t_final=2.0,
        x_initial=[1.0],
        x_final=[None],
        u_bounds=([-1.0], [1.0]),
        state_names=["x"],
        control_names=["u"],
        name="singular-tracking",
    )
    known = classic.Known(
        cost=2.0 / 9.0,
        t_final=2.0,
        x=classic._cols(lambda t: np.where(t < 2 / 3, 1 - t, t / 2)),
        u=classic._cols(lambda t: np.where(t < 2 / 3, -1.0, 0.5)),
    )
    return Problem(
        "singular-tracking",
        ocp,
        2.0 / 9.0,
        "pointwise bound (x - t/2) >= 1 - 3t/2: u = -1 until 2/3, then the singular u = 1/2; J* = 2/9",
        1e-12,
        ("singular-arc", "bang-bang"),
        switches={"singular_entry": 2.0 / 3.0},
        known=known,
    )


# ------------------------------------------------------------------ max range, bang-bang


def _drag_dynamics(t, x, u):
    return ca.vertcat(x[1], u[0] - x[1])


def _minus_range(tf, xf):
    return -xf[0]


@register("max-range-drag")
def max_range_drag(T: float = 2.0) -> Problem:
    """Maximum range with linear drag: ``x' = v``, ``v' = u - v``, ``|u| <= 1``, from
    rest, stopped at ``T``: ``max x(T)`` (cost ``-x(T)``).

    Notes
    -----
    ``H = lam1 v + lam2 (u - v)``: ``lam1 = -1`` (``dM/dx = -1``), ``lam2' = 1 + lam2``,
    so ``lam2 = C e^t - 1`` is monotone and ``u = -sign(lam2)`` switches once, +1 to -1,
    at ``s``. Accelerating, ``v = 1 - e^{-t}``; braking, ``v = -1 + (v(s) + 1)
    e^{-(t - s)}``; ``v(T) = 0`` gives ``2 e^s - 1 = e^T``, ``s = ln((e^T + 1)/2)``, and
    integrating ``v``, ``x(T) = 2 s - T``. For ``T = 2``: ``s = 1.43378``,
    ``J* = T - 2 s = -0.867561``.
    """
    s = math.log((math.exp(T) + 1) / 2)
    ocp = OCP(
        n_x=2,
        n_u=1,
        dynamics=_drag_dynamics,
        terminal_cost=_minus_range,
        t_final=T,
        x_initial=[0.0, 0.0],
        x_final=[None, 0.0],
        u_bounds=([-1.0], [1.0]),
        state_names=["x", "v"],
        control_names=["u"],
        name="max-range-drag",
    )
    known = classic.Known(cost=T - 2 * s, t_final=T, u=classic._cols(lambda t: np.where(t < s, 1.0, -1.0)))
    return Problem(
        "max-range-drag",
        ocp,
        T - 2 * s,
        "Pontryagin: one switch at s = ln((e^T + 1)/2), x(T) = 2 s - T, J* = T - 2 s (T = 2)",
        1e-12,
        ("bang-bang", "mayer"),
        switches={"switch": s},
        known=known,
    )


# ------------------------------------------------------------------ unstable LQ

UNSTABLE = {"w": 3.0, "T": 2.0}


def unstable_gramian_cost(w: float, T: float) -> float:
    """Least ``int_0^T u^2 dt`` taking ``x'' = w^2 x + u`` from ``(1, 0)`` to rest at 0:
    ``d^T G^-1 d`` with ``d = -Phi(T) x0`` and the reachability Gramian ``G`` in closed form
    (see :func:`unstable`)."""
    sh2, ch2 = math.sinh(2 * w * T), math.cosh(2 * w * T)
    G = np.array(
        [
            [(sh2 / (2 * w) - T) / (2 * w * w), (ch2 - 1) / (4 * w * w)],
            [(ch2 - 1) / (4 * w * w), (sh2 / (2 * w) + T) / 2],
        ]
    )
    d = -np.array([math.cosh(w * T), w * math.sinh(w * T)])
    return float(d @ np.linalg.solve(G, d))


def _unstable_dynamics(t, x, u):
    return ca.vertcat(x[1], UNSTABLE["w"] ** 2 * x[0] + u[0])


def _u_squared(t, x, u):
    return u[0] ** 2


@register("unstable")
def unstable() -> Problem:
    """An inverted-pendulum-like unstable system: ``x'' = w^2 x + u`` (poles ``+-w``,
    ``w = 3``), from ``(1, 0)`` to rest at 0 in ``T = 2``, ``J = int u^2 dt``.

    Notes
    -----
    Minimum energy to a fixed state: ``J* = d^T G^-1 d`` with ``d = x_f - Phi(T) x0``,
    ``Phi(t) = [[cosh wt, sinh wt / w], [w sinh wt, cosh wt]]`` and
    ``G = int_0^T Phi(s) B B^T Phi(s)^T ds``, ``Phi(s) B = (sinh(ws)/w, cosh(ws))``,
    whose entries are ``(sinh(2wT)/(2w) - T)/(2 w^2)``, ``(cosh(2wT) - 1)/(4 w^2)`` and
    ``(sinh(2wT)/(2w) + T)/2`` (:func:`unstable_gramian_cost`). The free response grows
    like ``e^{wT} = e^6 = 403``: shooting is sensitive, the optimal control small.
    """
    w, T = UNSTABLE["w"], UNSTABLE["T"]
    J = unstable_gramian_cost(w, T)
    ocp = OCP(
        n_x=2,
        n_u=1,
        dynamics=_unstable_dynamics,
        running_cost=_u_squared,
        t_final=T,
        x_initial=[1.0, 0.0],
        x_final=[0.0, 0.0],
        state_names=["x", "v"],
        control_names=["u"],
        name="unstable",
    )
    return Problem(
        "unstable",
        ocp,
        J,
        "minimum energy via the reachability Gramian in closed form, J* = d^T G^-1 d (w = 3, T = 2)",
        1e-11,
        ("unstable", "lq", "smooth"),
    )


# ------------------------------------------------------------------ brachistochrone

BRACH = {"xf": 2.0, "yf": 1.0, "g": 9.81}


def brachistochrone_time(xf: float, yf: float, g: float) -> tuple[float, float, float]:
    """``(tf, R, phi_f)``: the cycloid ``x = R (phi - sin phi)``, ``y = R (1 - cos phi)``
    through ``(xf, yf)`` (``y`` down, m) and its descent time ``tf = phi_f sqrt(R/g)`` in s."""
    phi = brentq(
        lambda p: (p - math.sin(p)) - (xf / yf) * (1 - math.cos(p)),
        1e-3,
        2 * math.pi - 1e-9,
        xtol=1e-15,
        rtol=4 * np.finfo(float).eps,
    )
    R = yf / (1 - math.cos(phi))
    return phi * math.sqrt(R / g), R, phi


def _brach_dynamics(t, x, u):
    return ca.vertcat(x[2] * ca.sin(u[0]), x[2] * ca.cos(u[0]), BRACH["g"] * ca.cos(u[0]))


def _time(tf, xf):
    return tf


@register("brachistochrone")
def brachistochrone() -> Problem:
    """Brachistochrone: a bead from rest at the origin to ``(2, 1)`` m (``y`` down) in
    least time, ``x' = v sin th``, ``y' = v cos th``, ``v' = g cos th``, ``g = 9.81 m/s^2``,
    ``th`` the path's angle from the downward vertical.

    Notes
    -----
    Johann Bernoulli (1696); the minimiser is the cycloid through the end point,
    ``x = R (phi - sin phi)``, ``y = R (1 - cos phi)``, with ``phi_f`` solving
    ``(phi - sin phi)/(1 - cos phi) = xf/yf`` (Brent's method to machine precision) and
    ``tf* = phi_f sqrt(R/g)`` (:func:`brachistochrone_time`): 0.805564 s here. Along it
    ``tan th = dx/dy = tan(phi/2)``, so ``th = phi/2`` grows linearly in time
    (``phi = t sqrt(g/R)``) from straight down to past the horizontal
    (``phi_f/2 > pi/2``), since ``xf/yf = 2 > pi/2`` makes the cycloid dip below the
    end point.
    """
    tf, R, phi = brachistochrone_time(BRACH["xf"], BRACH["yf"], BRACH["g"])
    ocp = OCP(
        n_x=3,
        n_u=1,
        dynamics=_brach_dynamics,
        terminal_cost=_time,
        t_final=None,
        t_final_bounds=(0.1, 5.0),
        t_final_guess=1.0,
        x_initial=[0.0, 0.0, 0.0],
        x_final=[BRACH["xf"], BRACH["yf"], None],
        u_bounds=([-math.pi], [math.pi]),
        state_names=["x", "y", "v"],
        control_names=["th"],
        name="brachistochrone",
    )
    w = math.sqrt(BRACH["g"] / R)
    known = classic.Known(cost=tf, t_final=tf, u=classic._cols(lambda t: w * t / 2))
    # A start that is not the straight line's zero angle (straight down): the chord's angle.
    chord = math.atan2(BRACH["xf"], BRACH["yf"])
    guess = {"t_final": 1.0, "u": lambda t: np.full((np.size(t), 1), chord)}
    return Problem(
        "brachistochrone",
        ocp,
        tf,
        "Bernoulli (1696): the cycloid through (2, 1), tf* = phi_f sqrt(R/g), phi_f by Brent's method",
        1e-12,
        ("nonlinear", "free-final-time", "smooth"),
        guess=guess,
        switches={"t_final": tf},
        known=known,
    )


# ------------------------------------------------------------------ cart-pole swing-up

#: Kelly (2017), sec. 6: cart mass, pole mass (kg), pole length (m), g (m/s^2), horizon
#: (s), travel (m), track limit (m), force limit (N).
CART_POLE = {"m1": 1.0, "m2": 0.3, "l": 0.5, "g": 9.81, "T": 2.0, "d": 1.0, "d_max": 2.0, "u_max": 20.0}


def _cart_pole_dynamics(t, x, u):
    p = CART_POLE
    q2, dq2 = x[1], x[3]
    s, c = ca.sin(q2), ca.cos(q2)
    den = p["m1"] + p["m2"] * (1 - c**2)
    ddq1 = (p["l"] * p["m2"] * s * dq2**2 + u[0] + p["m2"] * p["g"] * c * s) / den
    ddq2 = -(p["l"] * p["m2"] * c * s * dq2**2 + u[0] * c + (p["m1"] + p["m2"]) * p["g"] * s) / (p["l"] * den)
    return ca.vertcat(x[2], x[3], ddq1, ddq2)


@register("cart-pole")
def cart_pole() -> Problem:
    """Cart-pole swing-up (Kelly 2017): move the cart 1 m and swing the pole from hanging
    to upright in 2 s, ``J = int_0^2 u^2 dt`` (N^2 s), ``|q1| <= 2 m``, ``|u| <= 20 N``.

    Notes
    -----
    Kelly, "An introduction to trajectory optimization: how to do your own direct
    collocation", SIAM Review 59 (2017), sec. 6 and appendix E (the equations of motion
    used here). No closed form; the optimum is two independent transcriptions agreeing
    (lgr on an adaptive mesh and Hermite-Simpson at 400 intervals, both verified; see
    tests/test_problems.py).
    """
    p = CART_POLE
    ocp = OCP(
        n_x=4,
        n_u=1,
        dynamics=_cart_pole_dynamics,
        running_cost=_u_squared,
        t_final=p["T"],
        x_initial=[0.0, 0.0, 0.0, 0.0],
        x_final=[p["d"], math.pi, 0.0, 0.0],
        x_bounds=([-p["d_max"], -INF, -INF, -INF], [p["d_max"], INF, INF, INF]),
        u_bounds=([-p["u_max"]], [p["u_max"]]),
        state_names=["q1", "q2", "dq1", "dq2"],
        control_names=["F"],
        name="cart-pole",
    )
    return Problem(
        "cart-pole",
        ocp,
        CART_POLE_OPTIMUM,
        "Kelly (2017) sec. 6; no closed form: lgr adaptive and Hermite-Simpson 400 agree",
        CART_POLE_TOLERANCE,
        ("nonlinear",),
    )


#: J* in N^2 s: lgr adaptive (mesh_tol 1e-8, verified) 58.8076674583, Hermite-Simpson at
#: 400 and 800 intervals 58.8076674541 and 58.8076674667: spread 2e-10 relative.
CART_POLE_OPTIMUM = 58.80766746
CART_POLE_TOLERANCE = 1e-9


# ------------------------------------------------------------------ the hopper

#: J* of the hopper's seed variants: the indirect method's cost (solve_bvp at tol 1e-8,
#: verified), which lgr on an adaptive mesh at mesh_tol = 1e-8 matches to 1.2e-9 and
#: 1.5e-9 relative (both verified; tests/test_problems.py checks it again).
HOPPER_OPTIMA = {"seed-umax15": 132.48038507382222, "seed-T1": 35.06837055668057}


def _hopper(name: str) -> Problem:
    feats = ("hopper", "nonlinear", "control-constraint") if name == "seed-umax15" else ("hopper", "nonlinear")
    return Problem(
        name,
        flight_ocp(paper_scenario(name)),
        HOPPER_OPTIMA[name],
        "the indirect method's cost (verified), matched by lgr adaptive at mesh_tol 1e-8 to 1.5e-9",
        1e-8,
        feats,
    )


register("seed-umax15")(lambda: _hopper("seed-umax15"))
register("seed-T1")(lambda: _hopper("seed-T1"))
