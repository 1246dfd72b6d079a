"""The flight model with the angular momentum, link masses and inertias as symbols.

A robustness study runs the plan on many robots that differ from the planned one
(``studies.robustness``); building one model per sample would trace CasADi functions a
thousand times. Here the masses and inertias are inputs of one function instead, with the
same expressions as :mod:`hopmodel.momentum` and :mod:`hopmodel.kinematics` (they take
any object with the fields of :class:`HopperParams`, numbers or symbols). The lengths and
``g`` stay the planned robot's.
"""

from __future__ import annotations

import functools
import types

import casadi as ca

from .kinematics import _params, _point_expressions
from .momentum import _momentum_expression
from .params import HopperParams

__all__ = ["THETA_NAMES", "uncertain_functions", "nominal_theta"]

#: The inputs ``theta`` of :func:`uncertain_functions`, in order: P0 (kg m^2/s), the link
#: masses (kg) and the centroidal inertias (kg m^2).
THETA_NAMES = ("P0", "m1", "m2", "m3", "I1", "I2", "I3")


def _symbolic_params(params: HopperParams, theta):
    """``params`` with masses and inertias replaced by the entries of ``theta``."""
    m, inertia = [theta[1 + i] for i in range(3)], [theta[4 + i] for i in range(3)]
    fields = {f: getattr(params, f) for f in HopperParams.fields()}
    fields.update(m1=m[0], m2=m[1], m3=m[2], I1=inertia[0], I2=inertia[1], I3=inertia[2])
    return types.SimpleNamespace(
        **fields, m=tuple(m), I=tuple(inertia), total_mass=m[0] + m[1] + m[2], l=params.l, lS=params.lS
    )


@functools.lru_cache(maxsize=None)
def uncertain_functions(params: HopperParams | None = None) -> dict:
    """CasADi functions of the flight with ``theta`` = :data:`THETA_NAMES` as an input.

    Parameters
    ----------
    params : HopperParams, optional
        The lengths and ``g`` (default: Table 1); its masses and inertias are ignored.

    Returns
    -------
    dict
        ``"f"``: ``f(t, x, u, theta) -> dx/dt`` (rad/s), the momentum-conserving dynamics
        of :func:`hopmodel.dynamics`; ``"toe_y"``: ``toe_y(x, theta) -> (F - G)_y`` (m),
        the toe's height above the centre of mass.
    """
    params = _params(params)
    t, x, u = ca.SX.sym("t"), ca.SX.sym("x", 3), ca.SX.sym("u", 2)
    theta = ca.SX.sym("theta", len(THETA_NAMES))
    sp = _symbolic_params(params, theta)
    xdot = ca.SX.sym("xdot", 3)
    D = ca.jacobian(_momentum_expression(x, xdot, sp), xdot).T
    th1dot = (theta[0] - D[1] * u[0] - D[2] * u[1]) / D[0]
    pts = _point_expressions(x, sp)
    return {
        "f": ca.Function(
            "flight_dynamics_theta",
            [t, x, u, theta],
            [ca.vertcat(th1dot, u[0], u[1])],
            ["t", "x", "u", "theta"],
            ["xdot"],
        ),
        "toe_y": ca.Function("toe_rel_com_y_theta", [x, theta], [pts["F"][1] - pts["G"][1]], ["x", "theta"], ["toe_y"]),
    }


def nominal_theta(P0: float, params: HopperParams | None = None) -> list[float]:
    """``theta`` of the planned robot: ``[P0, m1, m2, m3, I1, I2, I3]`` (SI)."""
    params = _params(params)
    return [float(P0), *params.m, *params.I]
