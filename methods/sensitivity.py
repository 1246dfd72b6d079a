"""Sensitivities of an optimal cost to the problem's parameters and fixed final time.

For a direct method the optimum ``J*(p)`` of the NLP ``min_w F(w, p)`` subject to
``G(w, p)`` in bounds has, by the envelope theorem, the derivative of the NLP's
Lagrangian with respect to ``p`` at the optimal primal-dual point::

    dJ*/dp = dF/dp + lam_g^T dG/dp.

CasADi's ``nlpsol`` returns it, negated, as ``lam_p``: it writes ``p`` as the
constraint ``p == P`` of the NLP, and ``lam_p`` is that constraint's multiplier,
so the stationarity in ``p`` reads ``dF/dp + lam_g^T dG/dp + lam_p = 0`` (checked
on ``min x^2 + p x, x >= p``: ``J* = 2 p^2``, ``lam_p = -4`` at ``p = 1``). Every
direct method here passes the OCP's parameters and a fixed final time as the NLP's
parameters (:class:`methods.nlp.NLPBuilder`), and its solutions keep ``lam_p`` in
``extras["nlp_point"]``.

For the indirect method (``H = L + lam^T f``, ``lam = dJ*/dx``) the same derivatives
come from the costate: with fixed boundary values and no path constraints,

    dJ*/dp = dM/dp + integral_0^T dH/dp dt,        dJ*/dT = H(T) + dM/dT,

the second being the value function's ``dV/dT = -dV/dt = min_u H`` at the final
time. (The issue's ``-H(T)`` is the sign for Pontryagin's maximised ``H = lam^T f - L``;
the finite-difference tests in tests/test_sensitivity.py decide it for this one.)
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
from scipy.interpolate import CubicSpline

if TYPE_CHECKING:
    from collections.abc import Sequence

    from .ocp import OCP
    from .solution import Solution

__all__ = ["sensitivity", "T_FINAL"]

#: The name under which :func:`sensitivity` reports ``dJ*/dt_final`` (fixed final time only).
T_FINAL = "t_final"

#: Gauss-Legendre points per mesh interval of the indirect method's quadrature of dH/dp.
_GAUSS_POINTS = 6


def sensitivity(sol: Solution, ocp: OCP | None = None, names: Sequence[str] | None = None) -> dict[str, float]:
    """Derivatives of the optimal cost with respect to the problem's parameters.

    Parameters
    ----------
    sol : methods.Solution
        A solution of a direct method (with ``extras["nlp_point"]``) or of
        ``indirect``.
    ocp : methods.OCP, optional
        The problem ``sol`` solves (default ``sol.ocp``); its parameter names and
        whether its final time is fixed.
    names : sequence of str, optional
        Which derivatives: entries of ``ocp.parameters`` and ``"t_final"`` (when the
        final time is fixed). Default: all of them.

    Returns
    -------
    dict of str to float
        ``dJ*/dp`` in the cost's unit per the parameter's unit (per s for
        ``"t_final"``); NaN for every entry when ``sol.success`` is False.

    Raises
    ------
    ValueError
        An unknown name, ``"t_final"`` for a free final time, or a solution that
        carries neither NLP multipliers nor a costate (python-control's solver, a
        solution read back from a file).

    Notes
    -----
    These are partial derivatives of the transcribed problem with everything else
    held: the mesh of a direct method (its last one for ``mesh="adaptive"``), the
    boundary values, and the other parameters. A hopper scenario's ``vy0`` depends on
    ``T``; with ``toe_clearance`` the total derivative along the scenario is
    ``dJ/dT + dJ/dvy0 * dvy0/dT``.
    """
    ocp = sol.ocp if ocp is None else ocp
    available = list(ocp.parameters) + ([] if ocp.free_final_time else [T_FINAL])
    if names is None:
        names = available
    else:
        names = [names] if isinstance(names, str) else list(names)
        for n in names:
            if n == T_FINAL and ocp.free_final_time:
                raise ValueError(
                    "`names`: 't_final' has no sensitivity for a free final time (dJ*/dT = 0 at a free optimum)"
                )
            if n not in available:
                raise ValueError(f"`names`: unknown name {n!r}; this OCP has {available}")
    point = sol.extras.get("nlp_point") if sol.extras else None
    if point is None and sol.method != "indirect":
        raise ValueError(
            f"`sol` ({sol.method}) carries no NLP multipliers (extras['nlp_point']) and no "
            "indirect costate: solve it with a direct method or 'indirect' in this session"
        )
    if not sol.success:
        return {n: math.nan for n in names}
    if point is not None:
        grad = -np.asarray(point["lam_p"], dtype=float)
        return {n: float(grad[available.index(n)]) for n in names}
    return _indirect(sol, ocp, names)


def _indirect(sol, ocp, names) -> dict:
    """``dJ*/dp`` by quadrature of ``dH/dp`` along the BVP solution, ``dJ*/dT = H(T) + dM/dT``."""
    fns = ocp.functions()
    t, x, u, lam, p = (
        ca.SX.sym(k, n)
        for k, n in (("t", 1), ("x", ocp.n_x), ("u", ocp.n_u), ("lam", ocp.n_x), ("p", len(ocp.parameters)))
    )
    H = fns.L(t, x, u, p) + ca.dot(lam, fns.f(t, x, u, p))
    H_fn = ca.Function("H", [t, x, u, lam, p], [H])
    Hp = ca.Function("H_p", [t, x, u, lam, p], [ca.gradient(H, p)])
    tf = ca.SX.sym("tf")
    M = fns.M(tf, x, p)
    Mp = ca.Function("M_p", [tf, x, p], [ca.gradient(M, p), ca.gradient(M, tf)])
    pv, T = ocp.parameter_vector, float(sol.t_final)
    # The costate is known at solve_bvp's nodes: a cubic spline keeps the quadrature's
    # error at the BVP's own order, where linear interpolation would not.
    nodes, keep = np.unique(np.asarray(sol.t, dtype=float), return_index=True)
    costate = CubicSpline(nodes, np.asarray(sol.costate)[keep], axis=0)
    out = {}
    xT = sol.state_at(np.array([T]))[0]
    dMdp, dMdT = (np.asarray(v, dtype=float).ravel() for v in Mp(T, xT, pv))
    if any(n != T_FINAL for n in names):
        # Quadrature interval by interval between the nodes, which include every
        # switching time (the integrand is smooth on each).
        gx, gw = np.polynomial.legendre.leggauss(_GAUSS_POINTS)
        a, b = nodes[:-1, None], nodes[1:, None]
        tq = (a + (b - a) * (gx + 1) / 2).ravel()
        wq = ((b - a) / 2 * gw).ravel()
        vals = np.asarray(Hp.map(tq.size)(tq, sol.state_at(tq).T, sol.control_at(tq).T, costate(tq).T, pv))
        grad = vals @ wq + dMdp
        out.update({n: float(grad[list(ocp.parameters).index(n)]) for n in names if n != T_FINAL})
    if T_FINAL in names:
        uT = sol.control_at(np.array([T]))[0]
        out[T_FINAL] = float(H_fn(T, xT, uT, costate(T), pv)) + float(dMdT[0])
    return {n: out[n] for n in names}
