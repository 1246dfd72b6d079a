"""Ballistic flight of the centre of mass and the toe height above the ground (paper Eq. 1).

The world frame has the ground at ``y = 0`` and its origin at the toe at take-off
(t = 0). The toe touches the ground at take-off in posture ``x0`` and again at
landing, ``t = T``, in posture ``xT``; that fixes the vertical take-off velocity
of G. The horizontal one, ``vx0``, is a scenario parameter (not in the paper).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .kinematics import toe_rel_com
from .params import HopperParams

if TYPE_CHECKING:  # a type only; scenarios imports this module
    from .scenarios import Scenario

__all__ = [
    "yG0",
    "vy0",
    "com_trajectory",
    "toe_height",
    "toe_height_from_states",
    "toe_position_from_states",
    "toe_height_expression",
]


def _flight_time(sc: "Scenario", T) -> float:
    T = sc.T if T is None else float(T)
    if T is None:
        raise ValueError("`T` is required: the scenario has a free flight time, pass the solved one")
    if not np.isfinite(T) or T <= 0:
        raise ValueError(f"`T` must be a positive finite time in s, got {T}")
    return T


def yG0(sc: "Scenario") -> float:
    """Height of the centre of mass at take-off, in m: ``-(F - G)_y(x0)`` (toe on the ground)."""
    return -float(toe_rel_com(sc.x0, sc.params)[1])


def vy0(sc: "Scenario", T: float | None = None) -> float:
    """Vertical take-off velocity of the centre of mass, in m/s.

    Parameters
    ----------
    sc : Scenario
        Supplies ``x0``, ``xT`` and the parameters (``g``).
    T : float, optional
        Flight time in s; default ``sc.T`` (required for a free-time scenario).

    Returns
    -------
    float

    Notes
    -----
    The toe is on the ground at ``t = 0`` (posture ``x0``) and at ``t = T``
    (posture ``xT``)::

        vy0 = [(F - G)_y(x0) - (F - G)_y(xT)] / T + g T / 2
    """
    T = _flight_time(sc, T)
    d0 = float(toe_rel_com(sc.x0, sc.params)[1])
    dT = float(toe_rel_com(sc.xT, sc.params)[1])
    return (d0 - dT) / T + sc.params.g * T / 2


def com_trajectory(sc: "Scenario", t, T: float | None = None) -> np.ndarray:
    """World position of the centre of mass, in m (paper Eq. 1).

    Parameters
    ----------
    sc : Scenario
    t : float or array_like, shape (N,)
        Times in s.
    T : float, optional
        Flight time in s; default ``sc.T``.

    Returns
    -------
    ndarray, shape (2,) for scalar ``t``, else (N, 2)
        ``(x_G, y_G)`` with ``x_G(0) = -(F - G)_x(x0)`` (toe at the origin at
        take-off) and ``y_G = yG0 + vy0 t - g t^2 / 2``.
    """
    t_arr = np.asarray(t, dtype=float)
    d0 = toe_rel_com(sc.x0, sc.params)
    xG = -d0[0] + sc.vx0 * t_arr
    yG = -d0[1] + vy0(sc, T) * t_arr - 0.5 * sc.params.g * t_arr**2
    return np.stack([xG, yG], axis=-1)


def toe_height_expression(t, x, y_G0, v_y0, params: HopperParams):
    """Toe height ``h = y_G0 + v_y0 t - g t^2 / 2 + (F - G)_y(x)`` on CasADi symbols, in m.

    Used as the path constraint ``h >= 0``; ``y_G0`` (m) and ``v_y0`` (m/s) may be
    NLP parameters, so one NLP serves every take-off condition.
    """
    return y_G0 + v_y0 * t - 0.5 * params.g * t**2 + toe_rel_com(x, params)[1]


def toe_position_from_states(sc: "Scenario", t, x, T: float | None = None) -> np.ndarray:
    """World position of the toe along a state path, in m.

    Parameters
    ----------
    sc : Scenario
    t : array_like, shape (N,)
        Times in s.
    x : array_like, shape (N, 3)
        States ``[th1, th12, th23]`` in rad at those times.
    T : float, optional
        Flight time in s (sets ``vy0``); default ``sc.T``.

    Returns
    -------
    ndarray, shape (N, 2)
        ``G(t) + (F - G)(x(t))``.
    """
    t_arr = np.atleast_1d(np.asarray(t, dtype=float))
    x_arr = np.atleast_2d(np.asarray(x, dtype=float))
    if t_arr.ndim != 1 or x_arr.shape != (t_arr.size, 3):
        raise ValueError(f"`x` must have shape ({t_arr.size}, 3) to match `t`, got {x_arr.shape}")
    return com_trajectory(sc, t_arr, T) + toe_rel_com(x_arr, sc.params)


def toe_height_from_states(sc: "Scenario", t, x, T: float | None = None) -> np.ndarray:
    """Toe height above the ground along a state path, in m; shapes as :func:`toe_position_from_states`.

    ``h(t) = y_G(t) + (F - G)_y(x(t))``. ``h < 0`` inside the flight is the foot
    striking the ground (paper Fig. 8, 9).
    """
    return toe_position_from_states(sc, t, x, T)[:, 1]


def toe_height(sc: "Scenario", sol, t):
    """Toe height above the ground along a solution, in m.

    Parameters
    ----------
    sc : Scenario
        The scenario the solution solves.
    sol : methods.Solution
        Needs ``state_at(t)`` and ``t_final`` (which sets ``vy0``, so free-time
        solutions work too).
    t : float or array_like, shape (N,)
        Times in s.

    Returns
    -------
    float for scalar ``t``, else ndarray, shape (N,)
    """
    t_arr = np.asarray(t, dtype=float)
    x = np.asarray(sol.state_at(t_arr if t_arr.ndim else float(t_arr)), dtype=float)
    h = toe_height_from_states(sc, np.atleast_1d(t_arr), x.reshape(-1, 3), T=sol.t_final)
    return float(h[0]) if t_arr.ndim == 0 else h
