"""python-control's optimal-control solver behind the same interface, a peer to compare with.

:class:`PythonControl` wraps ``control.optimal.solve_ocp`` (python-control) with its
trapezoidal collocation, so benchmarks compare our transcriptions with a widely
used peer on exactly the same problem and the same verification.

References
----------
.. [1] S. Fuller, B. Greiner, J. Moore, R. Murray, R. van Paassen, R. Yorke, "The
   Python Control Systems Library (python-control)", IEEE CDC 2021.
.. [2] M. Kelly, "An introduction to trajectory optimization: how to do your own
   direct collocation", SIAM Review 59(4), 2017 (the trapezoidal collocation
   python-control implements, Eq. (3.2), and its interpolants, Sec. 3.4).
"""

from __future__ import annotations

import time
import warnings

import casadi as ca
import numpy as np
import scipy.optimize

from .base import Method
from .guess import Guess
from .options import COMMON_OPTIONS, Option
from .ocp import OCP, NumericFunction
from .solution import Solution

__all__ = ["PythonControl"]


class PythonControl(Method):
    """python-control's ``solve_ocp`` with ``trajectory_method="collocation"``.

    The system is a ``control.NonlinearIOSystem`` whose update function evaluates
    the OCP's CasADi dynamics numerically (parameters closed over at their values);
    the integral cost is ``L``, the terminal cost ``M(t_f, x)``; ``u_bounds`` and
    ``x_bounds`` become ``input_range_constraint`` / ``state_range_constraint``
    trajectory constraints, time-invariant path constraints a ``NonlinearConstraint``
    ``g(x, u) >= 0``, the fixed entries of ``x_final`` a linear terminal equality
    constraint. scipy's SLSQP (python-control's default with constraints) solves the
    NLP with finite-difference gradients.

    Options
    -------
    nodes : int
        Collocation intervals: ``timepts = linspace(0, t_f, nodes + 1)`` (default 40).
    tol : float
        SLSQP's ``ftol`` (default 1e-8).
    max_iter : int
        SLSQP's ``maxiter`` (default 3000).
    verify_tol, verify, verbose
        As for every method (``verbose`` prints SLSQP's and python-control's summary).

    Raises
    ------
    ValueError
        For what ``solve_ocp`` cannot express: a free final time (it optimises over
        fixed time points), free entries of ``x_initial`` (it fixes the whole initial
        state), a running cost or path constraints that depend on ``t`` (its costs and
        constraints are functions of ``(x, u)`` only), or ``n_u = 0``.

    Notes
    -----
    python-control's collocation is trapezoidal [2]: with ``h_k = t_{k+1} - t_k``,

        x_{k+1} - x_k = h_k (f_k + f_{k+1}) / 2,
        J = sum_k h_k (L_k + L_{k+1}) / 2 + M(t_f, x_N),

    with the inputs as decision values at the time points (no basis). Consistently,
    ``control_at`` interpolates the inputs linearly and ``state_at`` is the
    trapezoid's own quadratic ``x_k + f_k tau + (f_{k+1} - f_k) tau^2 / (2 h_k)``,
    ``tau = t - t_k`` [2, Sec. 3.4], which passes through every node once the
    defects vanish; ``breakpoints`` are the time points (where ``u`` has kinks).
    No costate (SLSQP's multipliers are not exposed). ``cost`` is python-control's
    own (trapezoidal) objective.

    Stats: ``iterations`` (SLSQP's ``nit``), ``function_evaluations`` (``nfev``).
    """

    name = "python-control"
    rank = 2  # trapezoidal
    options = {
        **COMMON_OPTIONS,
        "tol": Option.number(1e-8, "SLSQP's ftol", min=0, max=1, open=True),
        "nodes": Option.integer(40, "collocation intervals", min=1),
    }

    @staticmethod
    def _check_expressible(ocp: OCP):
        if ocp.n_u == 0:
            raise ValueError("`n_u` = 0: python-control's solve_ocp needs at least one input")
        if ocp.free_final_time:
            raise ValueError(
                "`t_final` = None (free final time) cannot be expressed in python-control's "
                "solve_ocp: it optimises over fixed time points"
            )
        free = [i for i, v in enumerate(ocp.x_initial) if v is None]
        if free:
            raise ValueError(
                f"`x_initial` entries {free} are free: python-control's solve_ocp fixes the whole initial state"
            )
        fns = ocp.functions()
        t, x, u = ca.SX.sym("t"), ca.SX.sym("x", ocp.n_x), ca.SX.sym("u", ocp.n_u)
        p = ca.SX.sym("p", len(ocp.parameters))
        if ca.depends_on(fns.L(t, x, u, p), t):
            raise ValueError("`running_cost` depends on t: python-control's integral cost is a function of (x, u) only")
        if fns.n_g and ca.depends_on(fns.g(t, x, u, p), t):
            raise ValueError(
                "`path_constraints` depend on t: python-control's trajectory constraints are functions of (x, u) only"
            )

    def _solve(self, ocp: OCP, guess: Guess) -> Solution:
        self._check_expressible(ocp)
        import control  # lazily: only this peer needs python-control
        import control.optimal as opt

        t_build = time.perf_counter()
        fns = ocp.functions()
        pvec, tf, n_x, n_u = ocp.parameter_vector, ocp.t_final, ocp.n_x, ocp.n_u
        timepts = np.linspace(0.0, tf, self.opts["nodes"] + 1)

        f, L, M, g = (NumericFunction(fn) for fn in (fns.f, fns.L, fns.M, fns.g))

        def updfcn(t, x, u, params):
            return f(t, x, u, pvec)

        sys = control.NonlinearIOSystem(updfcn, None, states=n_x, inputs=n_u, outputs=n_x)
        # L is independent of t (checked above), so t = 0 stands for every time.
        integral_cost = lambda x, u: float(L(0.0, x, u, pvec)[0])  # noqa: E731
        terminal_cost = lambda x, u: float(M(tf, x, pvec)[0])  # noqa: E731
        trajectory, n_rows = [], 0
        for bounds, make in ((ocp.u_bounds, opt.input_range_constraint), (ocp.x_bounds, opt.state_range_constraint)):
            lo, hi = (np.asarray(b, dtype=float) for b in bounds)
            finite = int(np.isfinite(lo).sum() + np.isfinite(hi).sum())
            if finite:
                trajectory.append(make(sys, lo, hi))
                n_rows += finite
        if fns.n_g:
            trajectory.append(scipy.optimize.NonlinearConstraint(lambda x, u: g(0.0, x, u, pvec), 0.0, np.inf))
            n_rows += fns.n_g
        fixed = [i for i, v in enumerate(ocp.x_final) if v is not None]
        terminal = []
        if fixed:
            A = np.zeros((len(fixed), n_x + n_u))
            A[np.arange(len(fixed)), fixed] = 1.0
            xf = np.array([ocp.x_final[i] for i in fixed])
            terminal.append(scipy.optimize.LinearConstraint(A, xf, xf))
        initial_guess = (guess.x(timepts).T, guess.u(timepts).T)
        build_time = time.perf_counter() - t_build

        t0 = time.perf_counter()
        with warnings.catch_warnings():
            # A failed solve is reported as success=False with SLSQP's message.
            warnings.filterwarnings("ignore", message="unable to solve optimal control problem")
            res = opt.solve_ocp(
                sys,
                timepts,
                np.array(ocp.x_initial, dtype=float),
                integral_cost,
                trajectory_constraints=trajectory or None,
                terminal_cost=terminal_cost,
                terminal_constraints=terminal or None,
                initial_guess=initial_guess,
                trajectory_method="collocation",
                squeeze=False,
                print_summary=self.opts["verbose"],
                minimize_method="SLSQP",
                minimize_options={
                    "ftol": self.opts["tol"],
                    "maxiter": self.opts["max_iter"],
                    "disp": self.opts["verbose"],
                },
            )
        solve_time = time.perf_counter() - t0

        X = np.asarray(res.states, dtype=float).reshape(n_x, -1).T
        U = np.asarray(res.inputs, dtype=float).reshape(n_u, -1).T
        F = fns.f.map(timepts.size)(timepts[None, :], X.T, U.T, np.repeat(pvec[:, None], timepts.size, 1)).full().T
        N = timepts.size
        stats = {
            "method": self.name,
            "build_time_s": build_time,
            "solve_time_s": solve_time,
            "iterations": int(getattr(res, "nit", -1)),
            "function_evaluations": int(getattr(res, "nfev", -1)),
            "n_variables": (n_x + n_u) * N,
            # Collocation defects (the first row is the initial condition), bounds and
            # path constraints at every point, the fixed terminal entries.
            "n_constraints": n_x * N + n_rows * N + len(fixed),
        }
        return Solution(
            success=bool(res.success),
            status=str(res.message),
            cost=float(res.cost),
            t=timepts,
            x=X,
            u=U,
            t_final=tf,
            costate=None,
            stats=stats,
            method=self.name,
            ocp=ocp,
            state_interpolant=_TrapezoidState(timepts, X, F),
            control_interpolant=lambda t: np.column_stack([np.interp(t, timepts, U[:, i]) for i in range(n_u)]),
            breakpoints=timepts.copy(),
        )


class _TrapezoidState:
    """The trapezoidal collocation's quadratic state between nodes [2, Sec. 3.4].

    ``x(t) = x_k + f_k tau + (f_{k+1} - f_k) tau^2 / (2 h_k)`` on ``[t_k, t_{k+1}]``.
    """

    def __init__(self, t, x, f):
        self.t, self.x, self.f = t, x, f

    def __call__(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 2)
        h = (self.t[k + 1] - self.t[k])[:, None]
        tau = (t - self.t[k])[:, None]
        fk, fk1 = self.f[k], self.f[k + 1]
        return self.x[k] + fk * tau + (fk1 - fk) * tau**2 / (2 * h)
