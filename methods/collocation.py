"""Local direct collocation: trapezoidal and Hermite-Simpson.

``[0, t_f]`` is split into intervals ``[t_k, t_{k+1}]`` of length ``h_k``: ``N`` equal
ones by default, or each mesh segment (option ``segments``) cut into its ``nodes``
equal intervals. States and controls are decision variables at the grid points
(and, for Hermite-Simpson, at the interval midpoints); the dynamics are imposed by
one implicit Runge-Kutta step per interval. With a free final time ``h`` is
symbolic, so the grid stretches with ``t_f``.

References
----------
.. [1] J. T. Betts, "Practical Methods for Optimal Control and Estimation Using
   Nonlinear Programming", 2nd ed., SIAM, 2010, Sec. 4.6.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
from scipy.interpolate import CubicHermiteSpline, PPoly

from .direct import DirectMethod
from .nlp import NLPBuilder
from .options import mesh_options

__all__ = ["Trapezoid", "HermiteSimpson"]


def _at_points(b: NLPBuilder, s, X, U):
    """Dynamics, running cost and path constraints at the rows of ``X``, ``U``.

    Returns column-per-point matrices ``F`` (n_x, n), ``L`` (1, n), ``G`` (n_g, n);
    ``map`` evaluates each function at all points in one vectorised call.
    """
    n = len(s)
    args = (b.times(ca.DM(s).T), X.T, U.T, ca.repmat(b.pvec, 1, n))
    return [fn.map(n)(*args) for fn in (b.fns.f, b.fns.L, b.fns.g)]


class _LocalCollocation(DirectMethod):
    """What the two schemes share: the mesh options and ``f`` at the nodes.

    ``mesh="adaptive"`` refines interval by interval (the h rule of
    :func:`methods.mesh.refine` with the scheme's order), with grid points at the
    control switches.
    """

    options = {**DirectMethod.options, **mesh_options(1, 40, "mesh intervals N")}
    adaptive_mesh = True

    @staticmethod
    def _f_numeric(b, t, X, U, p):
        """``f`` at the nodes as an array (len(t), n_x), with this solve's parameters ``p``."""
        n = len(t)
        return np.asarray(b.fns.f.map(n)(t, X.T, U.T, np.repeat(p[:, None], n, axis=1))).T


class Trapezoid(_LocalCollocation):
    """Trapezoidal direct collocation (Betts 2010, Sec. 4.6).

    Options
    -------
    nodes : int or list of int
        Mesh intervals ``N`` (default 40, at least 1), or intervals per segment; the
        NLP has ``N + 1`` points.
    segments, mesh, mesh_tol, max_mesh_iterations : see :func:`methods.options.mesh_options`

    Plus the common options (``tol``, ``max_iter``, ``verify_tol``, ``verify``,
    ``verbose``, ``ipopt``).

    Notes
    -----
    With ``h = t_f / N``, ``t_k = k h`` and ``f_k = f(t_k, x_k, u_k)``, the defects
    and the objective are

        x_{k+1} - x_k - h/2 (f_k + f_{k+1}) = 0,            k = 0 .. N-1,

        J = M(t_f, x_N) + sum_k h/2 (L_k + L_{k+1}),

    and the path constraints hold at the ``N + 1`` grid points. Both are second-order
    accurate in ``h``.

    Interpolants: the control is piecewise linear; the state is the collocation
    spline, quadratic on each interval with the collocated slopes at both ends,

        x(t) = x_k + f_k tau + (f_{k+1} - f_k) tau^2 / (2h),   tau = t - t_k,

    which passes through ``x_{k+1}`` by the defect. No costate estimate.

    References
    ----------
    .. [1] J. T. Betts, "Practical Methods for Optimal Control and Estimation Using
       Nonlinear Programming", 2nd ed., SIAM, 2010, Sec. 4.6.
    """

    name = "trapezoid"
    rank = 2
    mesh_order = 2

    def _transcribe(self, b):
        ocp = b.ocp
        s = self.mesh.interval_grid()
        X = b.variable("X", s.size, ocp.n_x, "x", s=s, initial=True, final=True)
        U = b.variable("U", s.size, ocp.n_u, "u", s=s)
        F, L, G = _at_points(b, s, X, U)
        h = b.tf * ca.DM(np.diff(s)).T  # (1, N): interval lengths
        b.constrain(X[1:, :] - X[:-1, :] - (ca.repmat(h, ocp.n_x, 1) / 2 * (F[:, :-1] + F[:, 1:])).T, name="defect")
        b.add_cost(ca.sum2(h / 2 * (L[:, :-1] + L[:, 1:])))
        if b.fns.n_g:
            b.constrain(G, 0.0, math.inf, name="path")
        b.mayer(X[-1, :].T)
        return s

    def _unpack(self, b, s, w, lam_g, tf, p, t0=0.0):
        X, U = b.value("X", w), b.value("U", w)
        t = t0 + s * tf
        F = self._f_numeric(b, t, X, U, p)
        h = np.diff(t)[:, None]
        # PPoly coefficients run from the highest power down, in powers of t - t_k.
        state = PPoly(np.stack([np.diff(F, axis=0) / (2 * h), F[:-1], X[:-1]]), t)
        control = PPoly(np.stack([np.diff(U, axis=0) / h, U[:-1]]), t)
        return {"t": t, "x": X, "u": U, "state_interpolant": state, "control_interpolant": control, "breakpoints": t}


class HermiteSimpson(_LocalCollocation):
    """Hermite-Simpson direct collocation, separated form (Betts 2010, Sec. 4.6.7).

    Options
    -------
    nodes : int or list of int
        Mesh intervals ``N`` (default 40, at least 1), or intervals per segment;
        states and controls are variables at the ``N + 1`` grid points and the ``N``
        midpoints.
    segments, mesh, mesh_tol, max_mesh_iterations : see :func:`methods.options.mesh_options`

    Plus the common options (``tol``, ``max_iter``, ``verify_tol``, ``verify``,
    ``verbose``, ``ipopt``).

    Notes
    -----
    With ``h = t_f / N``, midpoint values ``x_m``, ``u_m`` at ``t_k + h/2`` and
    ``f_m = f(t_k + h/2, x_m, u_m)``, each interval adds the Hermite interpolation
    and Simpson quadrature constraints

        x_m - (x_k + x_{k+1})/2 - h/8 (f_k - f_{k+1}) = 0,

        x_{k+1} - x_k - h/6 (f_k + 4 f_m + f_{k+1}) = 0,

    the objective is ``M(t_f, x_N) + sum_k h/6 (L_k + 4 L_m + L_{k+1})`` (Simpson), and
    the path constraints hold at the grid points and the midpoints. The states at the
    nodes converge at fourth order in ``h``; the controls typically at second order
    only, so the interpolated state between the nodes at third.

    Interpolants: the control is piecewise quadratic through ``u_k, u_m, u_{k+1}``;
    the state is the cubic Hermite spline through ``(x_k, f_k)`` and
    ``(x_{k+1}, f_{k+1})``, which passes through ``x_m`` with slope ``f_m`` by the
    two constraints. ``t``, ``x``, ``u`` hold the grid points and midpoints
    interleaved (``2N + 1`` rows). No costate estimate.

    References
    ----------
    .. [1] J. T. Betts, "Practical Methods for Optimal Control and Estimation Using
       Nonlinear Programming", 2nd ed., SIAM, 2010, Sec. 4.6.7.
    """

    name = "hermite-simpson"
    rank = 3
    mesh_order = 3

    def _transcribe(self, b):
        ocp = b.ocp
        grid = self.mesh.interval_grid()
        N = grid.size - 1
        # Grid points and midpoints interleaved: even rows are t_k, odd rows t_k + h/2.
        s = np.empty(2 * N + 1)
        s[::2], s[1::2] = grid, 0.5 * (grid[:-1] + grid[1:])
        X = b.variable("X", 2 * N + 1, ocp.n_x, "x", s=s, initial=True, final=True)
        U = b.variable("U", 2 * N + 1, ocp.n_u, "u", s=s)
        F, L, G = _at_points(b, s, X, U)
        k, m, k1 = list(range(0, 2 * N, 2)), list(range(1, 2 * N, 2)), list(range(2, 2 * N + 1, 2))
        XT = X.T
        h = b.tf * ca.DM(np.diff(grid)).T  # (1, N): interval lengths
        hx = ca.repmat(h, ocp.n_x, 1)
        b.constrain(XT[:, m] - (XT[:, k] + XT[:, k1]) / 2 - hx / 8 * (F[:, k] - F[:, k1]), name="hermite")
        b.constrain(XT[:, k1] - XT[:, k] - hx / 6 * (F[:, k] + 4 * F[:, m] + F[:, k1]), name="simpson")
        b.add_cost(ca.sum2(h / 6 * (L[:, k] + 4 * L[:, m] + L[:, k1])))
        if b.fns.n_g:
            b.constrain(G, 0.0, math.inf, name="path")
        b.mayer(X[-1, :].T)
        return s

    def _unpack(self, b, s, w, lam_g, tf, p, t0=0.0):
        X, U = b.value("X", w), b.value("U", w)
        t = t0 + s * tf
        tg, Xg = t[::2], X[::2]
        state = CubicHermiteSpline(tg, Xg, self._f_numeric(b, tg, Xg, U[::2], p), axis=0)
        uk, um, uk1 = U[:-1:2], U[1::2], U[2::2]
        h = np.diff(tg)[:, None]
        control = PPoly(np.stack([2 * (uk1 - 2 * um + uk) / h**2, (4 * um - 3 * uk - uk1) / h, uk]), tg)
        return {"t": t, "x": X, "u": U, "state_interpolant": state, "control_interpolant": control, "breakpoints": tg}
