"""Time-varying LQR along a solution, and closed-loop simulation of the plan it tracks.

Linearised about the solution ``(x_ref(t), u_ref(t))``, the deviation ``dx = x - x_ref``
obeys ``d(dx)/dt = A(t) dx + B(t) du`` with ``A = df/dx``, ``B = df/du`` (CasADi
Jacobians of the OCP's dynamics along the solution). Minimising
``dx(T)^T Qf dx(T) + integral dx^T Q dx + du^T R du dt`` gives the feedback
``u = u_ref - K(t) (x - x_ref)``, ``K = R^-1 B^T P``, with the Riccati equation

    -dP/dt = A^T P + P A - P B R^-1 B^T P + Q,     P(T) = Qf,

integrated backwards in time by :func:`scipy.integrate.solve_ivp`. python-control
(``control.lqr``, ``control.care``) solves only the time-invariant, infinite-horizon
equation; it has no time-varying or finite-horizon Riccati solver, so the backward
sweep is done here. ``control.lqr`` supplies the default ``Qf``: the infinite-horizon
cost matrix of the pair ``(A(T), B(T))`` where that pair is stabilisable.

Closed-loop runs integrate compiled: the classical Runge-Kutta scheme on a fixed grid,
one step a CasADi function, accumulated over the grid (``Function.mapaccum``) and
mapped over samples (:meth:`Tracker.rollout`), so a Monte Carlo of a thousand flights
never calls Python per step.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from .ocp import NumericFunction

if TYPE_CHECKING:
    import control
    from numpy.typing import ArrayLike

    from .ocp import OCP
    from .solution import Solution

__all__ = ["tvlqr", "Tracker", "TrackingResult", "QF_IDENTITY_SCALE", "ROLLOUT_STEPS"]

#: ``Qf = QF_IDENTITY_SCALE * max(eig Q) * I`` where the final pair is not stabilisable.
QF_IDENTITY_SCALE = 1e4
#: Runge-Kutta steps of a closed-loop run over the whole flight (default of
#: :meth:`Tracker.simulate` and :meth:`Tracker.rollout`).
ROLLOUT_STEPS = 400
#: Tolerances of the backward Riccati sweep (relative, absolute).
RICCATI_RTOL, RICCATI_ATOL = 1e-10, 1e-12
#: Points of the grid on which the plan is sampled once for ``A(t)``, ``B(t)`` (a cubic
#: spline through them, plus the plan's breakpoints): calling the solution's interpolants
#: at each of the sweep's thousands of right-hand sides cost 10 s on the hopper, and linear
#: interpolation puts a kink at every grid point that the adaptive steps then resolve
#: (34,000 right-hand sides instead of a few thousand).
REFERENCE_POINTS = 2001


def _matrix(value, n: int, field: str) -> np.ndarray:
    """A symmetric positive (semi)definite ``n x n`` weight from a matrix, a vector (its
    diagonal) or a scalar (times the identity)."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"`{field}` must be a number, a vector of {n} or an {n} x {n} matrix") from None
    if a.ndim == 0:
        a = a * np.eye(n)
    elif a.ndim == 1 and a.size == n:
        a = np.diag(a)
    if a.shape != (n, n) or not np.all(np.isfinite(a)):
        raise ValueError(
            f"`{field}` must be a finite number, a vector of {n} or an {n} x {n} matrix, got shape {a.shape}"
        )
    if not np.allclose(a, a.T, rtol=0, atol=1e-12 * max(1.0, np.abs(a).max())):
        raise ValueError(f"`{field}` must be symmetric")
    return a


def _stabilisable(A: np.ndarray, B: np.ndarray) -> bool:
    """The PBH test: ``rank [A - s I, B] = n`` at every eigenvalue ``s`` with ``Re s >= 0``."""
    n = A.shape[0]
    for s in np.linalg.eigvals(A):
        if s.real >= -1e-12 and np.linalg.matrix_rank(np.hstack([A - s * np.eye(n), B]), tol=1e-9) < n:
            return False
    return True


@dataclasses.dataclass
class TrackingResult:
    """One closed-loop (or open-loop) run.

    Attributes
    ----------
    t : ndarray, shape (N + 1,)
        Grid times in s.
    x : ndarray, shape (N + 1, n_x)
        States on the grid.
    u : ndarray, shape (N + 1, n_u)
        Applied controls on the grid (clipped when ``clip``).
    cost : float
        The OCP's cost of the run: the integral of ``L`` plus ``M`` at the end.
    terminal_error : ndarray, shape (n_x,)
        ``x(T) - x_final`` (NaN for free final entries), in state units.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    cost: float
    terminal_error: np.ndarray

    @property
    def response(self) -> control.TimeResponseData:
        """The run as python-control's ``TimeResponseData`` (outputs are the states)."""
        import control

        return control.TimeResponseData(self.t, self.x.T, states=self.x.T, inputs=self.u.T)


class Tracker:
    """Time-varying LQR about a solution: gains, references and closed-loop runs.

    Made by :func:`tvlqr`. Attributes ``Q``, ``R``, ``Qf`` (the weights used),
    ``qf_source`` (how ``Qf`` was chosen: ``"given"``, ``"control.lqr"`` or
    ``"identity"``), ``t_final`` (s), ``riccati`` (solve_ivp's result, dense in time).
    """

    def __init__(self, sol, ocp, Q, R, Qf, qf_source, riccati, reference):
        self.solution, self.ocp = sol, ocp
        self.Q, self.R, self.Qf, self.qf_source = Q, R, Qf, qf_source
        self.t_final = float(sol.t_final)
        self.riccati = riccati
        self._reference = reference
        self._R_inv = np.linalg.inv(R)

    def x_ref(self, t: ArrayLike) -> np.ndarray:
        """The plan's states at times ``t`` (s), shape (len(t), n_x)."""
        return np.asarray(self.solution.state_at(np.atleast_1d(np.asarray(t, dtype=float))), dtype=float)

    def u_ref(self, t: ArrayLike) -> np.ndarray:
        """The plan's controls at times ``t`` (s), shape (len(t), n_u)."""
        return np.asarray(self.solution.control_at(np.atleast_1d(np.asarray(t, dtype=float))), dtype=float)

    def P(self, t: float) -> np.ndarray:
        """The Riccati solution at a time ``t`` (s), shape (n_x, n_x)."""
        n = self.ocp.n_x
        return self.riccati.sol(float(t)).reshape(n, n)

    def K(self, t: float) -> np.ndarray:
        """The gain ``R^-1 B(t)^T P(t)`` at a time ``t`` (s), shape (n_u, n_x)."""
        return self.gains(np.array([float(t)]))[0]

    def gains(self, t: ArrayLike) -> np.ndarray:
        """:meth:`K` at an array of times (s), shape (len(t), n_u, n_x)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        n = self.ocp.n_x
        P = self.riccati.sol(t).T.reshape(t.size, n, n)
        _, B = self._reference.AB(t)
        return np.einsum("ij,tkj,tkl->til", self._R_inv, B, P)

    # -- closed-loop runs --------------------------------------------------------------

    def _grid_data(self, steps: int, feedback: bool) -> np.ndarray:
        """Per step, the references and gains at its three Runge-Kutta times (start,
        middle, end) stacked in one column: shape (3 (n_x + n_u + n_u n_x), steps)."""
        ts = np.linspace(0.0, self.t_final, 2 * steps + 1)
        xr, ur = self.x_ref(ts), self.u_ref(ts)
        n_x, n_u = self.ocp.n_x, self.ocp.n_u
        K = (
            self.gains(ts).transpose(0, 2, 1).reshape(ts.size, n_u * n_x)
            if feedback  # column-major, as ca.reshape
            else np.zeros((ts.size, n_u * n_x))
        )
        point = np.hstack([xr, ur, K])  # one row a time
        return np.vstack([point[0:-1:2].T, point[1::2].T, point[2::2].T])

    def rollout(
        self,
        dynamics: ca.Function,
        running_cost: ca.Function | None = None,
        *,
        steps: int = ROLLOUT_STEPS,
        feedback: bool = True,
        clip: bool = True,
        u_bounds: tuple[ArrayLike, ArrayLike] | None = None,
        samples: int = 1,
    ) -> ca.Function:
        """A compiled run of the plan under other dynamics, mapped over ``samples``.

        Parameters
        ----------
        dynamics : casadi.Function
            ``f(t, x, u, theta) -> dx/dt``; ``theta`` is whatever differs from the plan
            (parameters, link inertias), one column per sample.
        running_cost : casadi.Function, optional
            ``L(t, x, u, theta)``; default the plan's OCP's running cost with its own
            parameters.
        steps : int
            Runge-Kutta steps over ``[0, t_final]``. The feedback makes the closed loop
            stiff where the gain is high (near ``T`` for a heavy ``Qf``): with
            ``|B K| h`` beyond the scheme's stability interval (about 2.8) the run
            oscillates, so heavy weights need more steps.
        feedback : bool
            True: ``u = u_ref - K(t) (x - x_ref)``; False: the plan's ``u_ref`` (open loop).
        clip : bool
            Clip the control to ``u_bounds`` (default the OCP's).
        samples : int
            Columns of the mapped function.

        Returns
        -------
        casadi.Function
            ``(x0 (n_x, samples), theta (n_theta, samples)) -> (x (n_x, (steps + 1)
            samples), u (n_u, (3 steps) samples), cost (1, samples))``: the states on the
            grid, the controls at every Runge-Kutta stage (start, middle, end of each
            step), the integral of the running cost; sample ``j`` occupies columns
            ``j (steps + 1) ...`` of ``x`` and ``j 3 steps ...`` of ``u``.
        """
        ocp = self.ocp
        n_x, n_u = ocp.n_x, ocp.n_u
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise ValueError(f"`steps` must be an integer >= 1, got {steps!r}")
        if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
            raise ValueError(f"`samples` must be an integer >= 1, got {samples!r}")
        lo, hi = (np.asarray(b, dtype=float) for b in (u_bounds or ocp.u_bounds))
        n_theta = dynamics.size1_in(3)
        if running_cost is None:
            fns, p = ocp.functions(), ocp.parameter_vector
            t_, x_, u_, th_ = ca.SX.sym("t"), ca.SX.sym("x", n_x), ca.SX.sym("u", n_u), ca.SX.sym("th", n_theta)
            running_cost = ca.Function("L", [t_, x_, u_, th_], [fns.L(t_, x_, u_, p)])
        h = self.t_final / steps
        n_pt = n_x + n_u + n_u * n_x
        z, k, d, th = ca.SX.sym("z", n_x + 1), ca.SX.sym("k"), ca.SX.sym("d", 3 * n_pt), ca.SX.sym("th", n_theta)

        def law(x, j):
            xr, ur = d[j * n_pt : j * n_pt + n_x], d[j * n_pt + n_x : j * n_pt + n_x + n_u]
            K = ca.reshape(d[j * n_pt + n_x + n_u : (j + 1) * n_pt], n_u, n_x)
            u = ur - ca.mtimes(K, x - xr)
            return ca.fmin(ca.fmax(u, lo), hi) if clip else u

        def rhs(t, zz, j):
            x = zz[:n_x]
            u = law(x, j)
            return ca.vertcat(dynamics(t, x, u, th), running_cost(t, x, u, th)), u

        t0 = k * h
        k1, u1 = rhs(t0, z, 0)
        k2, u2 = rhs(t0 + h / 2, z + h / 2 * k1, 1)
        k3, _ = rhs(t0 + h / 2, z + h / 2 * k2, 1)
        k4, u4 = rhs(t0 + h, z + h * k3, 2)
        z_next = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        step = ca.Function("rk4_step", [z, k, d, th], [z_next, ca.horzcat(u1, u2, u4)])
        roll = step.mapaccum("rollout", steps)
        data = ca.DM(self._grid_data(steps, feedback))
        x0, th_in = ca.MX.sym("x0", n_x), ca.MX.sym("theta", n_theta)
        Z, U = roll(ca.vertcat(x0, 0), ca.DM(np.arange(steps)).T, data, ca.repmat(th_in, 1, steps))
        X = ca.horzcat(x0, Z[:n_x, :])
        one = ca.Function(
            "flight", [x0, th_in], [X, ca.reshape(U, n_u, 3 * steps), Z[n_x, -1]], ["x0", "theta"], ["x", "u", "cost"]
        )
        return one if samples == 1 else one.map(samples)

    def simulate(
        self,
        ocp: OCP | None = None,
        x0: ArrayLike | None = None,
        clip: bool = True,
        steps: int = ROLLOUT_STEPS,
        feedback: bool = True,
    ) -> TrackingResult:
        """Run the plan with this feedback on ``ocp`` (default the plan's own).

        Parameters
        ----------
        ocp : methods.OCP, optional
            The problem whose dynamics, parameters and costs the run obeys: the plan's
            with other parameter values (another P0), or another model (other link
            inertias) with the same states and controls. The flight lasts the plan's
            ``t_final``.
        x0 : sequence of float, optional
            Initial state (default ``ocp.x_initial``, the plan's where it is free).
        clip : bool
            Clip the control to ``ocp.u_bounds``.
        steps : int
            Runge-Kutta steps over the flight.
        feedback : bool
            False runs the plan's controls open loop.

        Returns
        -------
        TrackingResult
        """
        ocp = self.ocp if ocp is None else ocp
        if (ocp.n_x, ocp.n_u) != (self.ocp.n_x, self.ocp.n_u):
            raise ValueError(
                f"`ocp` must have {self.ocp.n_x} states and {self.ocp.n_u} controls like the plan, "
                f"got {ocp.n_x} and {ocp.n_u}"
            )
        plan_x0 = self.x_ref(0.0)[0]
        if x0 is None:
            x0 = [plan_x0[i] if v is None else v for i, v in enumerate(ocp.x_initial)]
        x0 = np.asarray(x0, dtype=float).ravel()
        if x0.shape != (ocp.n_x,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"`x0` must be {ocp.n_x} finite numbers, got {x0!r}")
        fns, p = ocp.functions(), ocp.parameter_vector
        t_, x_, u_ = ca.SX.sym("t"), ca.SX.sym("x", ocp.n_x), ca.SX.sym("u", ocp.n_u)
        th_ = ca.SX.sym("th", max(1, p.size))
        pp = th_[: p.size]
        f = ca.Function("f", [t_, x_, u_, th_], [fns.f(t_, x_, u_, pp)])
        L = ca.Function("L", [t_, x_, u_, th_], [fns.L(t_, x_, u_, pp)])
        run = self.rollout(f, L, steps=steps, feedback=feedback, clip=clip, u_bounds=ocp.u_bounds)
        theta = p if p.size else np.zeros(1)
        X, U, c = (np.asarray(v) for v in run(x0, theta))
        U = U.reshape(ocp.n_u, steps, 3)
        u_grid = np.hstack([U[:, :, 0], U[:, -1:, 2]]).T  # each step's start, and the last end
        xT = X[:, -1]
        cost = float(c.ravel()[0]) + float(fns.M(self.t_final, xT, p))
        target = np.array([math.nan if v is None else v for v in ocp.x_final])
        return TrackingResult(np.linspace(0.0, self.t_final, steps + 1), X.T.copy(), u_grid, cost, xT - target)


class _Reference:
    """The plan sampled on a fixed grid, and ``A(t)``, ``B(t)`` along it."""

    def __init__(self, sol, ocp):
        T = float(sol.t_final)
        grid = np.linspace(0.0, T, REFERENCE_POINTS)
        if sol.breakpoints is not None:  # where the controls may switch
            grid = np.unique(np.concatenate([grid, np.clip(np.asarray(sol.breakpoints, dtype=float), 0.0, T)]))
        self.spline = CubicSpline(grid, np.hstack([sol.state_at(grid), sol.control_at(grid)]), axis=0)
        self.n_x, self.n_u = ocp.n_x, ocp.n_u
        fns = ocp.functions()
        t, x, u = ca.SX.sym("t"), ca.SX.sym("x", ocp.n_x), ca.SX.sym("u", ocp.n_u)
        p = ca.SX.sym("p", len(ocp.parameters))
        f = fns.f(t, x, u, p)
        jac = ca.Function("AB", [t, x, u, p], [ca.densify(ca.jacobian(f, x)), ca.densify(ca.jacobian(f, u))])
        self._jac, self._p = jac, ocp.parameter_vector
        self._one = NumericFunction(
            ca.Function("AB_flat", [t, x, u, p], [ca.vertcat(ca.vec(ca.jacobian(f, x)), ca.vec(ca.jacobian(f, u)))])
        )

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` at one time (s), by one buffered call (the Riccati sweep's inner loop)."""
        xu = self.spline(t)
        flat = self._one(t, xu[: self.n_x], xu[self.n_x :], self._p)
        n_x = self.n_x
        return flat[: n_x * n_x].reshape(n_x, n_x, order="F"), flat[n_x * n_x :].reshape(n_x, self.n_u, order="F")

    def AB(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``A``, ``B`` at an array of times: shapes (len(t), n_x, n_x), (len(t), n_x, n_u)."""
        xu = self.spline(t)
        A, B = self._jac.map(t.size)(t, xu[:, : self.n_x].T, xu[:, self.n_x :].T, self._p)
        n_x, n_u = self.n_x, self.n_u
        # A mapped output puts the evaluations side by side: [A(t0) | A(t1) | ...].
        A = np.asarray(A).reshape(n_x, t.size, n_x).transpose(1, 0, 2)
        B = np.asarray(B).reshape(n_x, t.size, n_u).transpose(1, 0, 2)
        return A, B


def tvlqr(
    sol: Solution, ocp: OCP | None = None, Q: ArrayLike = 1.0, R: ArrayLike = 1.0, Qf: ArrayLike | None = None
) -> Tracker:
    """A time-varying LQR tracker of a solution.

    Parameters
    ----------
    sol : methods.Solution
        The plan: ``state_at``, ``control_at`` and ``t_final`` are used.
    ocp : methods.OCP, optional
        The problem it solves (default ``sol.ocp``): its dynamics give ``A(t)``, ``B(t)``.
    Q, R : float, sequence or ndarray
        State and control weights: a scalar (times the identity), a diagonal, or a
        symmetric matrix; ``R`` positive definite.
    Qf : float, sequence or ndarray, optional
        Final weight. Default: the infinite-horizon LQR cost ``S`` of ``control.lqr``
        for ``(A(T), B(T), Q, R)`` where that pair is stabilisable (PBH test), else
        ``QF_IDENTITY_SCALE * max(eig Q) * I``; :attr:`Tracker.qf_source` says which.

    Returns
    -------
    Tracker

    Raises
    ------
    ValueError
        A plan without controls, weights of the wrong shape, not symmetric, ``Q`` or
        ``Qf`` not positive semidefinite, ``R`` not positive definite, or a Riccati
        sweep that fails (its message).
    """
    ocp = sol.ocp if ocp is None else ocp
    n_x, n_u = ocp.n_x, ocp.n_u
    if n_u == 0:
        raise ValueError("`ocp` has no controls: there is nothing to feed back")
    Q, R = _matrix(Q, n_x, "Q"), _matrix(R, n_u, "R")
    if np.linalg.eigvalsh(Q).min() < -1e-12:
        raise ValueError("`Q` must be positive semidefinite")
    if np.linalg.eigvalsh(R).min() <= 0:
        raise ValueError("`R` must be positive definite")
    reference, T = _Reference(sol, ocp), float(sol.t_final)
    AB = reference.at

    if Qf is not None:
        Qf, source = _matrix(Qf, n_x, "Qf"), "given"
        if np.linalg.eigvalsh(Qf).min() < -1e-12:
            raise ValueError("`Qf` must be positive semidefinite")
    else:
        import control  # here only: importing python-control takes seconds

        A_T, B_T = AB(T)
        Qf = None
        if _stabilisable(A_T, B_T):
            try:
                _, S, _ = control.lqr(A_T, B_T, Q, R)
                Qf, source = np.asarray(S, dtype=float), "control.lqr"
            except Exception:  # python-control refuses a pair its own test finds unstabilisable
                Qf = None
        if Qf is None:
            Qf, source = QF_IDENTITY_SCALE * max(np.linalg.eigvalsh(Q).max(), 1.0) * np.eye(n_x), "identity"
    R_inv = np.linalg.inv(R)

    def riccati(t, y):
        P = y.reshape(n_x, n_x)
        A, B = AB(t)
        dP = -(A.T @ P + P @ A - P @ B @ R_inv @ B.T @ P + Q)
        return ((dP + dP.T) / 2).ravel()

    # Backwards from T to 0; the plan's breakpoints (control switches) are where A, B
    # jump, so the adaptive steps land on them.
    res = solve_ivp(
        riccati, (T, 0.0), Qf.ravel(), method="DOP853", rtol=RICCATI_RTOL, atol=RICCATI_ATOL, dense_output=True
    )
    if not res.success:
        raise ValueError(f"the Riccati sweep failed: {res.message}")
    return Tracker(sol, ocp, Q, R, Qf, source, res, reference)
