"""Direct multiple shooting with a piecewise-constant control.

References
----------
.. [1] H. G. Bock, K. J. Plitt, "A multiple shooting algorithm for direct solution
   of optimal control problems", Proc. 9th IFAC World Congress, Budapest, 1984.
.. [2] J. T. Betts, "Practical Methods for Optimal Control and Estimation Using
   Nonlinear Programming", 2nd ed., SIAM, 2010, Sec. 3.3.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from .direct import DirectMethod
from .options import Option
from .reintegrate import REINTEGRATION_TOL

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["MultipleShooting"]

_INTEGRATORS = ("rk4", "cvodes")

#: Relative and absolute tolerance of CVODES inside the NLP: as tight as the
#: verification's re-integration, so the integrator is not the weak link. Looser is
#: not faster: at 1e-8 the inexact sensitivities cost IPOPT 112 iterations and
#: convergence on the hopper (1e-10: 29 iterations).
CVODES_TOL = 1e-10


class MultipleShooting(DirectMethod):
    """Direct multiple shooting (Bock & Plitt 1984), piecewise-constant control.

    Options
    -------
    nodes : int
        Shooting intervals ``N`` (default 40, at least 1).
    integrator : {"rk4", "cvodes"}
        ``"rk4"`` (default): fixed-step classical Runge-Kutta, ``substeps`` steps per
        interval, written out symbolically. ``"cvodes"``: CasADi's CVODES (adaptive
        BDF, rtol = atol = ``CVODES_TOL``) on the time-scaled interval; ``substeps``
        is ignored. Much slower: the exact Hessian needs second-order sensitivities.
    substeps : int
        RK4 steps per interval (default 4, at least 1).

    Plus the common options (``tol``, ``max_iter``, ``verify_tol``, ``verify``,
    ``verbose``, ``ipopt``).

    Notes
    -----
    With ``h = t_f / N`` and ``t_k = k h``, the decision variables are the states
    ``x_k`` at the ``N + 1`` boundaries and one control ``u_k`` per interval. The
    augmented system

        d/dt [x, q] = [f(t, x, u_k), L(t, x, u_k)],   x(t_k) = x_k,  q(t_k) = 0,

    integrated over ``[t_k, t_k + h]`` gives ``(F_k, Q_k)``; the NLP imposes continuity
    ``x_{k+1} = F_k`` and minimises ``M(t_f, x_N) + sum_k Q_k``. CVODES integrates in
    ``tau = (t - t_k) / h in [0, 1]`` with ``d/dtau = h d/dt``, so ``t_f`` (hence
    ``h``), ``t_k`` and the OCP's parameters enter as integrator parameters and a
    free final time works. Path constraints hold at the boundaries, with the control
    of the interval that starts there (the last control at ``t_f``).

    Interpolants: the control is piecewise constant and right-continuous (the last
    value at ``t_f``). ``state_at(t)`` integrates from the interval's start state
    ``x_k`` with ``u_k`` by ``scipy.integrate.solve_ivp`` (DOP853, tolerance 1e-10, the
    verification's), whichever integrator the NLP used: it is the exact trajectory
    the NLP's boundary states and controls imply, so the NLP integrator's truncation
    error shows where it belongs, as the mismatch with ``x_{k+1}`` at the next
    boundary, and not as an interpolation artefact. Times are grouped by interval
    (one integration per interval). ``t``, ``x``, ``u`` are at the ``N + 1``
    boundaries (``u`` the control of the interval starting there, the last one
    repeated at ``t_f``). No costate estimate.

    References
    ----------
    .. [1] H. G. Bock, K. J. Plitt, "A multiple shooting algorithm for direct
       solution of optimal control problems", Proc. 9th IFAC World Congress, 1984.
    .. [2] J. T. Betts, "Practical Methods for Optimal Control and Estimation Using
       Nonlinear Programming", 2nd ed., SIAM, 2010, Sec. 3.3.
    """

    name = "multiple-shooting"
    rank = 2  # a piecewise-constant control
    options = {
        **DirectMethod.options,
        "nodes": Option.integer(40, "shooting intervals N", min=1),
        "integrator": Option.choice(_INTEGRATORS, "rk4", "integrator of one shooting interval"),
        "substeps": Option.integer(4, "RK4 steps per shooting interval (ignored by cvodes)", min=1),
    }

    def _interval(self, fns, n_x, n_u, n_p) -> ca.Function:
        """``(x_k, u_k, t_k, h, p) -> (F_k, Q_k)``: one shooting interval."""
        x, u, p = ca.SX.sym("x", n_x), ca.SX.sym("u", n_u), ca.SX.sym("p", n_p)
        t0, h = ca.SX.sym("t0"), ca.SX.sym("h")

        def rhs(t, z):
            return fns.fL(t, z[:n_x], u, p)

        if self.opts["integrator"] == "rk4":
            M = self.opts["substeps"]
            dt = h / M
            z = ca.vertcat(x, 0)
            for i in range(M):
                t = t0 + i * dt
                k1 = rhs(t, z)
                k2 = rhs(t + dt / 2, z + dt / 2 * k1)
                k3 = rhs(t + dt / 2, z + dt / 2 * k2)
                k4 = rhs(t + dt, z + dt * k3)
                z = z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        else:
            tau, zs = ca.SX.sym("tau"), ca.SX.sym("z", n_x + 1)
            theta = ca.vertcat(u, t0, h, p)
            ode = h * rhs(t0 + h * tau, zs)
            intg = ca.integrator(
                "cvodes",
                "cvodes",
                {"x": zs, "p": theta, "t": tau, "ode": ode},
                0.0,
                1.0,
                {"abstol": CVODES_TOL, "reltol": CVODES_TOL},
            )
            # CasADi (>= 3.7) embeds the integrator call in the SX graph, derivatives included.
            z = intg(x0=ca.vertcat(x, 0), p=theta)["xf"]
        return ca.Function("interval", [x, u, t0, h, p], [z[:n_x], z[n_x]], ["x", "u", "t0", "h", "p"], ["F", "Q"])

    def _transcribe(self, b):
        ocp, N = b.ocp, self.opts["nodes"]
        s = np.linspace(0.0, 1.0, N + 1)
        X = b.variable("X", N + 1, ocp.n_x, "x", s=s, initial=True, final=True)
        # The guess of an interval's control is taken at its middle.
        U = b.variable("U", N, ocp.n_u, "u", s=(np.arange(N) + 0.5) / N)
        h = b.tf / N
        interval = self._interval(b.fns, ocp.n_x, ocp.n_u, b.pvec.shape[0]).map(N)
        F, Q = interval(X[:-1, :].T, U.T, b.times(ca.DM(s[:-1]).T), ca.repmat(h, 1, N), ca.repmat(b.pvec, 1, N))
        b.constrain(X[1:, :] - F.T, name="continuity")
        b.add_cost(ca.sum2(Q))
        if b.fns.n_g:
            U_nodes = ca.horzcat(U.T, U[-1, :].T)
            b.constrain(
                b.fns.g.map(N + 1)(b.times(ca.DM(s).T), X.T, U_nodes, ca.repmat(b.pvec, 1, N + 1)),
                0.0,
                math.inf,
                name="path",
            )
        b.mayer(X[-1, :].T)
        return s

    def _unpack(self, b, s, w, lam_g, tf, p, t0=0.0):
        X, U = b.value("X", w), b.value("U", w)
        N = U.shape[0]
        t = t0 + s * tf

        def interval_of(tq, last):
            # Comparing with the boundaries themselves (not floor(t N / t_f)) puts each
            # node t_k in interval k exactly, so the nodes are reproduced.
            return np.clip(np.searchsorted(t, tq, side="right") - 1, 0, last)

        def control(tq: ArrayLike) -> np.ndarray:
            return U[interval_of(np.asarray(tq, dtype=float), N - 1)]

        f = b.fns.f

        def state(tq: ArrayLike) -> np.ndarray:
            tq = np.atleast_1d(np.asarray(tq, dtype=float))
            out = np.empty((tq.size, X.shape[1]))
            k = interval_of(tq, N)
            for j in np.unique(k):
                sel = k == j
                times = np.maximum(tq[sel], t[j])  # times before the start belong to interval 0
                if j == N or times.max() <= t[j]:
                    out[sel] = X[j]
                    continue
                te = np.unique(times)
                r = solve_ivp(
                    lambda ti, xi: np.asarray(f(ti, xi, U[j], p)).ravel(),
                    (t[j], te[-1]),
                    X[j],
                    method="DOP853",
                    t_eval=te,
                    rtol=REINTEGRATION_TOL,
                    atol=REINTEGRATION_TOL,
                )
                y = np.full((te.size, X.shape[1]), np.nan)  # NaN where the integration failed
                y[: r.y.shape[1]] = r.y.T
                out[sel] = y[np.searchsorted(te, times)]
            return out

        return {
            "t": t,
            "x": X,
            "u": np.vstack([U, U[-1:]]),
            "state_interpolant": state,
            "control_interpolant": control,
            "breakpoints": t,
        }
