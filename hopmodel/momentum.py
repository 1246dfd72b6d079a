"""Angular momentum about the centre of mass and the flight dynamics (paper Eq. 2-4).

Nothing here is typed in by hand: the momentum is assembled from the positions of
:mod:`hopmodel.kinematics` with CasADi's symbolic Jacobians, and the coefficients
``Delta`` are its derivative with respect to the joint rates.
"""

from __future__ import annotations

import functools

import casadi as ca

from .kinematics import _evaluate, _link_angle_expressions, _params, _point_expressions
from .params import HopperParams

__all__ = ["Delta", "angular_momentum", "dynamics"]


def _cross(a, b):
    """Planar cross product ``a_x b_y - a_y b_x``."""
    return a[0] * b[1] - a[1] * b[0]


def _momentum_expression(x, xdot, params: HopperParams):
    """``mu = sum_i m_i (p_i - G) x d/dt(p_i - G) + I_i d th_i/dt`` from link velocities."""
    pts = _point_expressions(x, params)
    angles = _link_angle_expressions(x)
    vG = ca.jtimes(pts["G"], x, xdot)
    mu = 0
    for p, m, I, th in zip((pts["p1"], pts["p2"], pts["p3"]), params.m, params.I, angles):
        v = ca.jtimes(p, x, xdot)
        mu += m * _cross(p - pts["G"], v - vG) + I * ca.jtimes(th, x, xdot)
    return mu


@functools.lru_cache(maxsize=None)
def _functions(params: HopperParams) -> dict:
    x = ca.SX.sym("x", 3)
    xdot = ca.SX.sym("xdot", 3)
    u = ca.SX.sym("u", 2)
    P0 = ca.SX.sym("P0")
    mu = _momentum_expression(x, xdot, params)
    # mu is linear in xdot, so its gradient is free of xdot; Function() refuses free
    # symbols, which checks that.
    D = ca.jacobian(mu, xdot).T
    th1dot = (P0 - D[1] * u[0] - D[2] * u[1]) / D[0]
    return {
        "mu": ca.Function("angular_momentum", [x, xdot], [mu], ["x", "xdot"], ["mu"]),
        "Delta": ca.Function("Delta", [x], [D[0], D[1], D[2]], ["x"], ["D1", "D2", "D3"]),
        "f": ca.Function("flight_dynamics", [x, u, P0], [ca.vertcat(th1dot, u[0], u[1])], ["x", "u", "P0"], ["xdot"]),
    }


def Delta(x, params: HopperParams | None = None) -> tuple:
    """Coefficients of the momentum equation ``mu = D1 dth1/dt + D2 dth12/dt + D3 dth23/dt``.

    Parameters
    ----------
    x : array_like, shape (3,) or (N, 3), or CasADi SX/MX 3-vector
        ``[th1, th12, th23]`` in rad.
    params : HopperParams, optional
        Default: the paper's Table 1.

    Returns
    -------
    (D1, D2, D3)
        In kg m^2; floats, (N,) arrays or CasADi scalars.

    Notes
    -----
    ``D_j = d mu / d xdot_j`` of the symbolic angular momentum about G (paper
    Eq. 3). ``D1`` is the moment of inertia of the whole robot about G (> 0).
    All three depend on ``th12`` and ``th23`` only: ``th1`` is cyclic.
    """
    return _evaluate(_functions(_params(params))["Delta"], x)


def angular_momentum(x, xdot, params: HopperParams | None = None):
    """Angular momentum about the centre of mass, in kg m^2/s.

    Parameters
    ----------
    x : array_like, shape (3,) or (N, 3), or CasADi 3-vector
        ``[th1, th12, th23]`` in rad.
    xdot : array_like, shape (3,) or (N, 3), or CasADi 3-vector
        ``[dth1/dt, dth12/dt, dth23/dt]`` in rad/s.
    params : HopperParams, optional
        Default: the paper's Table 1.

    Returns
    -------
    float, (N,) array or CasADi scalar

    Notes
    -----
    Paper Eq. (2), from the absolute link velocities (the positions' Jacobians
    times ``xdot``), not through :func:`Delta`::

        mu = sum_i m_i (p_i - G) x d/dt(p_i - G) + I_i dth_i/dt
    """
    return _evaluate(_functions(_params(params))["mu"], x, xdot)[0]


def dynamics(x, u, P0, params: HopperParams | None = None):
    """Flight-phase state equation with the angular momentum held at ``P0``.

    Parameters
    ----------
    x : array_like, shape (3,) or (N, 3), or CasADi 3-vector
        ``[th1, th12, th23]`` in rad.
    u : array_like, shape (2,) or (N, 2), or CasADi 2-vector
        Joint rates ``[dth12/dt, dth23/dt]`` in rad/s.
    P0 : float or CasADi scalar
        Angular momentum about G in kg m^2/s (conserved in flight).
    params : HopperParams, optional
        Default: the paper's Table 1.

    Returns
    -------
    ndarray, shape (3,) or (N, 3), or CasADi 3-vector
        ``dx/dt`` in rad/s.

    Notes
    -----
    ::

        dth1/dt  = (P0 - D2 u1 - D3 u2) / D1
        dth12/dt = u1
        dth23/dt = u2

    The paper's Eq. (4) prints the drift as ``-P0/D1``; solving its Eq. (3) for
    ``dth1/dt`` gives ``+P0/D1`` (model.md).
    """
    return _evaluate(_functions(_params(params))["f"], x, u, P0)[0]
