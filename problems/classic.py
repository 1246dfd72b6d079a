"""Optimal control problems with known optima, shared by the tests and the suite (:mod:`problems`).

Each factory returns ``(ocp, info)``: the :class:`methods.OCP` and a
:class:`Known` holding the optimum derived by hand (Pontryagin / Riccati), so the
tests compare every method against mathematics, not against an earlier run.

Costate convention, the one the methods use: ``H = L + lam^T f`` and
``lam' = -dH/dx``, so ``L_u + lam^T f_u = 0`` at an unconstrained optimum.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from methods import OCP

__all__ = [
    "trapezoid_double_integrator_cost",
    "trapezoid_double_integrator_control",
    "multiple_shooting_double_integrator_cost",
    "mayer_discrete_cost",
    "Known",
    "double_integrator",
    "bounded_double_integrator",
    "lq_scalar",
    "min_time_double_integrator",
    "min_time_asymmetric",
    "smooth_free_time",
    "smooth_problem",
    "mayer_problem",
    "infeasible_problem",
    "DIRECT_FAMILIES",
    "PSEUDOSPECTRAL",
]

#: Methods that transcribe to one NLP over a mesh (free final time, bounds, Mayer terms
#: are all handled the same way); the others ("indirect", "python-control") are
#: checked where the tests say so.
PSEUDOSPECTRAL = ("lgl", "lg", "lgr", "cgl")
DIRECT_FAMILIES = PSEUDOSPECTRAL + ("trapezoid", "hermite-simpson", "multiple-shooting")


@dataclasses.dataclass(frozen=True)
class Known:
    """The analytic optimum of a test problem.

    Attributes
    ----------
    cost : float
        J*.
    t_final : float
        The (fixed or optimal free) final time in s.
    x, u, lam : callable or None
        ``f(t) -> (len(t), n)`` for an array ``t``: optimal state, control, costate.
    """

    cost: float
    t_final: float
    x: Callable | None = None
    u: Callable | None = None
    lam: Callable | None = None


def _cols(*fns):
    """``t -> (len(t), len(fns))`` from scalar-vectorised functions of t."""
    return lambda t: np.column_stack([np.broadcast_to(f(np.asarray(t, dtype=float)), np.shape(t)) for f in fns])


# -- the double integrator, fixed time ------------------------------------------------


def _di_dynamics(t, x, u):
    return ca.vertcat(x[1], u[0])


def _u_squared(t, x, u):
    return u[0] ** 2


def double_integrator(T: float = 1.0):
    """``x'' = u`` from rest at 0 to rest at 1, ``J = int_0^T u^2 dt``.

    Notes
    -----
    ``H = u^2 + lam1 x2 + lam2 u``; ``dH/du = 0`` gives ``u = -lam2/2``;
    ``lam1' = -dH/dx1 = 0`` and ``lam2' = -dH/dx2 = -lam1``, so ``u`` is linear in t.
    The boundary values fix it: for T = 1, ``u* = 6 - 12 t``, ``x* = 3t^2 - 2t^3``,
    ``v* = 6t - 6t^2`` and ``J* = int (6 - 12t)^2 = 12``. Then ``lam2 = -2u =
    -12 + 24 t`` and ``lam1 = -lam2' = -24``. For a general T (time scaling),
    ``u* = 6/T^2 - 12 t/T^3`` and ``J* = 12 / T^3``.

    The OCP's callables are module-level functions, so every instance shares one
    :attr:`OCP.structure_key` (a second solve reuses the built NLP).
    """
    ocp = OCP(
        n_x=2,
        n_u=1,
        dynamics=_di_dynamics,
        running_cost=_u_squared,
        t_final=T,
        x_initial=[0.0, 0.0],
        x_final=[1.0, 0.0],
        state_names=["pos", "vel"],
        control_names=["acc"],
        name="double integrator",
    )
    known = Known(
        cost=12.0 / T**3,
        t_final=T,
        x=_cols(lambda t: 3 * (t / T) ** 2 - 2 * (t / T) ** 3, lambda t: (6 * t / T - 6 * (t / T) ** 2) / T),
        u=_cols(lambda t: 6 / T**2 - 12 * t / T**3),
        lam=_cols(lambda t: -24.0 / T**3 + 0 * t, lambda t: -12 / T**2 + 24 * t / T**3),
    )
    return ocp, known


def bounded_double_integrator(u_max: float = 5.0):
    """:func:`double_integrator` (T = 1) with ``|u| <= u_max``, ``4 < u_max < 6``: two
    bound arcs.

    Notes
    -----
    ``H = u^2 + lam1 x2 + lam2 u`` still makes ``lam2`` linear, so ``u = sat(-lam2 / 2)``:
    ``u_max`` on ``[0, a]``, linear through zero at ``t = 1/2``, ``-u_max`` on
    ``[1 - a, 1]`` (odd about ``t = 1/2``, so ``v(1) = 0``). With ``c = 1/2 - a``,
    ``x(1) = int_0^1 (1 - t) u dt = u_max (1/4 - c^2 / 3) = 1`` gives
    ``c = sqrt(3/4 - 3/u_max)``, and ``J* = u_max^2 (2a + 2c/3)``. For ``u_max = 5``:
    ``a = 0.11270``, ``J* = 25 (1 - 4c/3) = 12.090056``. The switches at ``a`` and
    ``1 - a`` are not on any equal mesh.
    """
    if not 4.0 < u_max < 6.0:
        raise ValueError("u_max must lie in (4, 6): at 6 the bound is inactive, at 4 infeasible")
    c = math.sqrt(0.75 - 3.0 / u_max)
    a = 0.5 - c
    ocp = OCP(
        n_x=2,
        n_u=1,
        dynamics=_di_dynamics,
        running_cost=_u_squared,
        t_final=1.0,
        x_initial=[0.0, 0.0],
        x_final=[1.0, 0.0],
        u_bounds=([-u_max], [u_max]),
        name="bounded double integrator",
    )
    known = Known(
        cost=u_max**2 * (2 * a + 2 * c / 3),
        t_final=1.0,
        u=_cols(lambda t: np.clip(u_max * (1 - 2 * t) / (1 - 2 * a), -u_max, u_max)),
    )
    return ocp, known, (a, 1.0 - a)


def min_time_asymmetric():
    """Minimum time, ``x'' = u``, ``|u| <= 1``, from rest at 0 to ``x = 1`` with
    speed 1/2.

    Notes
    -----
    Bang-bang, ``+1`` until ``t1`` then ``-1``: ``v(tf) = 2 t1 - tf = 1/2`` and
    ``x(tf) = t1^2 - 1/8 = 1``, so ``t1 = sqrt(9/8)`` and ``tf* = 2 t1 - 1/2 =
    1.62132``; the switch at ``t1 / tf = 0.6542`` is on no equal mesh.
    """
    t1 = math.sqrt(9.0 / 8.0)
    ocp = OCP(
        n_x=2,
        n_u=1,
        dynamics=_di_dynamics,
        terminal_cost=lambda tf, xf: tf,
        t_final=None,
        t_final_bounds=(0.1, 10.0),
        x_initial=[0.0, 0.0],
        x_final=[1.0, 0.5],
        u_bounds=([-1.0], [1.0]),
        name="asymmetric min-time double integrator",
    )
    known = Known(cost=2 * t1 - 0.5, t_final=2 * t1 - 0.5, u=_cols(lambda t: np.where(t < t1, 1.0, -1.0)))
    return ocp, known, t1


# -- scalar LQ with a terminal cost: Riccati ------------------------------------------


def lq_scalar(a=1.0, b=1.0, q=1.0, r=1.0, s=2.0, T=1.0, x0=1.0):
    """``x' = a x + b u``, ``J = int_0^T (q x^2 + r u^2) dt + s x(T)^2``, ``x(T)`` free.

    Notes
    -----
    With ``V(t, x) = P(t) x^2`` the HJB equation gives the Riccati equation
    ``P' = -2 a P - q + (b^2 / r) P^2``, ``P(T) = s``, integrated backward here by
    ``solve_ivp`` (rtol = atol = 1e-12). Then ``J* = P(0) x0^2``,
    ``u* = -(b / r) P x``, ``x' = (a - b^2 P / r) x`` and ``lam = dV/dx = 2 P x``
    (indeed ``H_u = 2 r u + b lam = 0`` with ``u = -(b/r) P x``).
    """
    ric = solve_ivp(
        lambda t, P: -2 * a * P - q + (b * b / r) * P * P, (T, 0.0), [s], rtol=1e-12, atol=1e-12, dense_output=True
    )
    P = lambda t: ric.sol(np.asarray(t, dtype=float))[0]  # noqa: E731
    cl = solve_ivp(lambda t, x: (a - b * b * P(t) / r) * x, (0.0, T), [x0], rtol=1e-12, atol=1e-12, dense_output=True)
    X = lambda t: cl.sol(np.asarray(t, dtype=float))[0]  # noqa: E731
    ocp = OCP(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: a * x[0] + b * u[0],
        running_cost=lambda t, x, u: q * x[0] ** 2 + r * u[0] ** 2,
        terminal_cost=lambda tf, xf: s * xf[0] ** 2,
        t_final=T,
        x_initial=[x0],
        x_final=[None],
        name="scalar LQ",
    )
    known = Known(
        cost=float(P(0.0)) * x0**2,
        t_final=T,
        x=_cols(X),
        u=_cols(lambda t: -(b / r) * P(t) * X(t)),
        lam=_cols(lambda t: 2 * P(t) * X(t)),
    )
    return ocp, known


# -- free final time --------------------------------------------------------------------


def min_time_double_integrator():
    """Minimum time, ``x'' = u``, ``|u| <= 1``, rest to rest from 0 to 1.

    Notes
    -----
    Bang-bang: ``u = +1`` then ``-1``, switching at half time; ``x(tf/2) = tf^2/8 =
    1/2`` gives ``tf* = 2`` and ``J* = 2``.
    """
    ocp = OCP(
        n_x=2,
        n_u=1,
        dynamics=_di_dynamics,
        terminal_cost=lambda tf, xf: tf,
        t_final=None,
        t_final_bounds=(0.1, 10.0),
        x_initial=[0.0, 0.0],
        x_final=[1.0, 0.0],
        u_bounds=([-1.0], [1.0]),
        name="min-time double integrator",
    )
    known = Known(cost=2.0, t_final=2.0, u=_cols(lambda t: np.where(t < 1.0, 1.0, -1.0)))
    return ocp, known


def smooth_free_time():
    """``min int_0^tf (1 + u^2) dt``, ``x' = u``, ``x(0) = 0``, ``x(tf) = 1``, tf free.

    Notes
    -----
    ``H = 1 + u^2 + lam u``: ``lam' = 0``, ``u = -lam/2`` is constant, so ``u = 1/tf``.
    The free final time adds ``H = 0``: ``1 + u^2 - 2 u^2 = 0``, ``u = 1``, ``tf* = 1``
    (equivalently ``J(tf) = tf + 1/tf`` is least at 1), ``J* = 2``, ``lam = -2``.
    Smooth, unlike the minimum-time problem, so every direct method should get it
    to solver tolerance.
    """
    ocp = OCP(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: u[0],
        running_cost=lambda t, x, u: 1 + u[0] ** 2,
        t_final=None,
        t_final_bounds=(0.2, 5.0),
        t_final_guess=2.0,
        x_initial=[0.0],
        x_final=[1.0],
        name="smooth free time",
    )
    known = Known(
        cost=2.0, t_final=1.0, x=_cols(lambda t: t), u=_cols(lambda t: 1.0 + 0 * t), lam=_cols(lambda t: -2.0 + 0 * t)
    )
    return ocp, known


# -- a non-polynomial solution, for convergence orders ----------------------------------


def smooth_problem():
    """``x' = u``, ``J = int_0^1 (x^2 + u^2) dt``, ``x(0) = 1``, ``x(1)`` free.

    Notes
    -----
    The scalar LQ with a = 0, b = q = r = 1, s = 0: ``P' = P^2 - 1``, ``P(1) = 0`` so
    ``P = tanh(1 - t)``; ``x' = -P x`` gives ``x* = cosh(1 - t) / cosh(1)``,
    ``u* = -sinh(1 - t) / cosh(1)``, ``J* = P(0) = tanh(1)`` and
    ``lam = 2 P x = 2 sinh(1 - t) / cosh(1)``. No polynomial is exact, so the
    discretisation error is visible at every node count.
    """
    ocp = OCP(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: u[0],
        running_cost=lambda t, x, u: x[0] ** 2 + u[0] ** 2,
        t_final=1.0,
        x_initial=[1.0],
        x_final=[None],
        name="smooth",
    )
    c = math.cosh(1.0)
    known = Known(
        cost=math.tanh(1.0),
        t_final=1.0,
        x=_cols(lambda t: np.cosh(1 - t) / c),
        u=_cols(lambda t: -np.sinh(1 - t) / c),
        lam=_cols(lambda t: 2 * np.sinh(1 - t) / c),
    )
    return ocp, known


# -- Mayer only ---------------------------------------------------------------------------


def mayer_problem():
    """``min x(1)`` for ``x' = -x + u``, ``|u| <= 1``, ``x(0) = 1``: no running cost.

    Notes
    -----
    ``H = lam (-x + u)`` with ``lam(1) = dM/dx = 1`` and ``lam' = lam``, so
    ``lam = e^{t-1} > 0`` and ``u = -1`` throughout. Then ``x* = -1 + 2 e^{-t}`` and
    ``J* = x*(1) = 2/e - 1``. The state is not a polynomial, so methods are exact
    only to their discretisation error.
    """
    ocp = OCP(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: -x[0] + u[0],
        terminal_cost=lambda tf, xf: xf[0],
        t_final=1.0,
        x_initial=[1.0],
        x_final=[None],
        u_bounds=([-1.0], [1.0]),
        name="mayer",
    )
    known = Known(
        cost=2 / math.e - 1, t_final=1.0, x=_cols(lambda t: -1 + 2 * np.exp(-t)), u=_cols(lambda t: -1.0 + 0 * t)
    )
    return ocp, known


def infeasible_problem():
    """``x' = u``, ``|u| <= 1``, ``x(0) = 0``, ``x(1) = 5``: no admissible control reaches 5."""
    return OCP(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: u[0],
        running_cost=lambda t, x, u: u[0] ** 2,
        t_final=1.0,
        x_initial=[0.0],
        x_final=[5.0],
        u_bounds=([-1.0], [1.0]),
        name="infeasible",
    )


# -- exact optima of the discretised problems -------------------------------------------
#
# Local schemes (trapezoid, Hermite-Simpson, multiple shooting) are not exact on these
# problems; their NLPs still have optima in closed form, derived from the schemes'
# documented equations. A method must hit its own discrete optimum to solver tolerance,
# and that optimum must tend to J* at the scheme's order.


def _trapezoid_double_integrator(N: int):
    """Optimum ``(J_N, u)`` of the trapezoidal NLP of :func:`double_integrator` (T = 1), N intervals.

    Notes
    -----
    The defects ``v_{k+1} = v_k + h/2 (u_k + u_{k+1})``, ``x_{k+1} = x_k + h/2 (v_k +
    v_{k+1})`` make ``(x_N, v_N)`` linear in ``u = (u_0 .. u_N)``: ``A u = b`` with
    ``b = (1, 0)``; the objective is ``u^T W u`` with the trapezoid weights
    ``W = h diag(1/2, 1, ..., 1, 1/2)``. The equality-constrained QP has the optimum
    ``J_N = b^T (A W^-1 A^T)^-1 b`` (and the control, see
    :func:`trapezoid_double_integrator_control`), computed here with numpy (independently of the
    library). It equals ``12 N^3 / (N^3 - 4 N + 3)`` (checked in test_analytic), so
    ``J_N = 12 + 48/N^2 + O(N^-4)``: second order, as the scheme.
    """
    h = 1.0 / N
    w = np.full(N + 1, h)
    w[[0, -1]] = h / 2
    V = np.zeros((N + 1, N + 1))  # row k: v_k as a linear function of u
    for k in range(N):
        V[k + 1] = V[k]
        V[k + 1, [k, k + 1]] += h / 2
    xN = sum(h / 2 * (V[k] + V[k + 1]) for k in range(N))
    A = np.vstack([xN, V[N]])
    b = np.array([1.0, 0.0])
    mult = np.linalg.solve(A @ (A.T / w[:, None]), b)
    return float(b @ mult), A.T @ mult / w


def trapezoid_double_integrator_cost(N: int) -> float:
    """``J_N`` of :func:`_trapezoid_double_integrator` (see there)."""
    return _trapezoid_double_integrator(N)[0]


def trapezoid_double_integrator_control(N: int) -> np.ndarray:
    """The optimal ``u_0 .. u_N`` of the trapezoidal NLP: stationarity of
    ``u^T W u - 2 mu^T (A u - b)`` gives ``u = W^-1 A^T mu`` with ``A W^-1 A^T mu = b``."""
    return _trapezoid_double_integrator(N)[1]


def multiple_shooting_double_integrator_cost(N: int) -> float:
    """Optimum of :func:`double_integrator` (T = 1) over piecewise-constant controls.

    Notes
    -----
    RK4 integrates ``x'' = u_k`` (a quadratic x on each interval) and ``int u_k^2``
    exactly, so the NLP is exactly the continuous problem restricted to N constant
    pieces: ``v(1) = h sum u_k = 0``, ``x(1) = h^2 sum u_k c_k = 1`` with
    ``c_k = N - k - 1/2``, minimise ``h sum u_k^2``. Stationarity gives ``u_k = alpha +
    beta c_k``; with ``sum c_k = N^2/2`` and ``sum c_k^2 = N^3/3 - N/12`` the constraints
    give ``alpha = -beta N/2``, ``beta = 12 N / (N^2 - 1)``, and
    ``J_N = beta^2 (N^2 - 1) / 12 = 12 N^2 / (N^2 - 1)``.
    """
    return 12.0 * N**2 / (N**2 - 1)


def mayer_discrete_cost(method: str, N: int, substeps: int = 4) -> float:
    """Optimum of the NLP of :func:`mayer_problem` for a local scheme with N intervals.

    Notes
    -----
    Every scheme's ``x_N`` increases with each control value (positive coefficients for
    ``h < 2``), so the discrete optimum is still ``u = -1``, and ``y = x + 1`` obeys the
    linear recursion ``y_{k+1} = R(-h) y_k`` with the scheme's stability function:
    trapezoid ``R(z) = (1 + z/2)/(1 - z/2)``; Hermite-Simpson (Lobatto IIIA, eliminate
    ``x_m`` from the two constraints) the (2,2) Pade approximant
    ``(1 + z/2 + z^2/12)/(1 - z/2 + z^2/12)``; multiple shooting with ``M`` RK4 steps
    per interval ``R(z/M)^M`` with ``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24``.
    So ``J_N = 2 R(-h)^N - 1``.
    """
    z = -1.0 / N
    if method == "trapezoid":
        R = (1 + z / 2) / (1 - z / 2)
    elif method == "hermite-simpson":
        R = (1 + z / 2 + z * z / 12) / (1 - z / 2 + z * z / 12)
    elif method == "multiple-shooting":
        zz = z / substeps
        R = (1 + zz + zz**2 / 2 + zz**3 / 6 + zz**4 / 24) ** substeps
    else:
        raise KeyError(method)
    return 2 * R**N - 1
