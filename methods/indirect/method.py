"""The indirect method as a :class:`~methods.base.Method`: options, checks, warm start and the two solve stages.

:class:`Indirect` checks that a problem is of the supported class, derives its
conditions once per structure (:mod:`.pmp`), starts from a direct method's states and
costate, and solves the boundary-value problem (:mod:`.bvp`): with the saturated control
law first and, for bounded controls, then exactly on the arc structure that reveals.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..base import Method
from ..guess import Guess
from ..options import COMMON_OPTIONS, Option
from ..cache import LRUCache
from ..ocp import OCP
from ..solution import Solution
from .bvp import _SATURATED_STAGE_TOL, _Arcs, _arc_structure, _modes, _Problem, _structure_violation, _Trajectory
from .pmp import _BVPFunctions, _derive

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["Indirect"]


class Indirect(Method):
    """Pontryagin's minimum principle solved as a boundary-value problem by ``solve_bvp``.

    Sign convention: ``H = L + lam^T f``, ``lam' = -dH/dx``, ``u* = argmin_u H`` (the
    costate is the gradient of the optimal cost-to-go, ``lam = dJ*/dx``; the LGR
    costate estimate uses the same convention).

    Options
    -------
    tol : float
        ``solve_bvp``'s ``tol``: bound on the relative collocation residual
        (default 1e-8); the boundary conditions are held to the same ``bc_tol``.
    max_nodes : int
        Largest number of mesh nodes along the trajectory (default 20000), per
        stage; in the multi-arc stage every arc carries the common mesh, so
        solve_bvp's limit there is ``max_nodes // arcs``.
    warm_start : str
        Registered direct method whose states and costate estimate start the BVP
        (default ``"lgr"``); it must yield a costate.
    warm_start_nodes : int
        ``nodes`` of the warm-start solve (default 40); solve_bvp refines its own
        mesh from there.
    warm_start_max_iter : int
        ``max_iter``, the iteration limit of the warm-start solve (default 3000):
        solve_bvp has no iteration limit of its own, only ``max_nodes``.
    warm_start_options : dict
        Further options of the warm-start method (default none; they override
        ``warm_start_nodes`` and ``warm_start_max_iter``). ``verify`` defaults to
        False there.
    verify_tol, verify, verbose
        As for every method.

    The former names of ``warm_start_nodes`` and ``warm_start_max_iter``, ``nodes``
    and ``max_iter``, still work with a ``FutureWarning`` (:attr:`renamed_options`);
    giving a former name together with its new one is a ``ValueError``.

    Supported problems
    ------------------
    ``n_u >= 1``; ``L``, ``f``, ``M`` smooth (no ``fabs``, ``fmax``, ``if_else``, ...);
    ``f`` affine in ``u``; ``dH/du`` linear in ``u`` with ``d2H/du2`` positive
    definite (a running cost quadratic and strictly convex in ``u``); box bounds on
    ``u`` only when ``d2H/du2`` is diagonal; no path constraints and no state bounds.
    Anything else raises ``ValueError`` before any work. A free final time is
    allowed; ``t_final_bounds`` are not constraints of the BVP: a solution outside
    them is reported as ``success=False``.

    Notes
    -----
    With ``dH/du = H_u0(t, x, lam) + H_uu(t, x) u``, the unconstrained minimiser is
    ``u_free = -H_uu^{-1} H_u0`` and the constrained one ``u* = clip(u_free, u_lo,
    u_hi)`` (componentwise saturation, exact for a diagonal ``H_uu``). Time is
    normalised, ``t = s t_f`` with ``s in [0, 1]``, and ``y = [x; lam]`` solves

        dy/ds = t_f [ f(t, x, u*);  -dH/dx(t, x, u*, lam) ]

    with ``n_x`` conditions at each end: ``x_i(0) = x0_i`` for fixed entries,
    ``lam_i(0) = 0`` for free ones; ``x_i(t_f) = xf_i`` for fixed entries,
    ``lam_i(t_f) = dM/dx_i`` for free ones. A free ``t_f`` is an unknown parameter of
    ``solve_bvp`` with the extra condition ``H(t_f) = -dM/dt_f`` (``H(t_f) = 0``
    without a Mayer time term). All Jacobians (``fun_jac``, ``bc_jac``) come from
    CasADi; the functions are derived once per :attr:`OCP.structure_key`, the OCP's
    parameter values and bounds enter as numeric arguments.

    *Bounded controls.* The saturation makes the right-hand side only piecewise
    smooth. At a kink the collocation residual falls only like ``O(h)`` while
    solve_bvp's residual estimate carries round-off ``~ eps |y| / h``, so tight
    tolerances are unreachable (on the hopper, ``tol = 1e-8`` exhausts any mesh).
    Hence two stages, no smoothing:

    1. the saturated law ``u*`` above, at ``tol = max(tol, 1e-6)``;
    2. the exact multi-arc problem on the arc structure stage 1 reveals: arcs
       ``[tau_{k-1}, tau_k]`` on which each control component is either free
       (``u_free``) or pinned at a bound, each mapped to ``sigma in [0, 1]`` and
       stacked into one solve_bvp system, the interior switching times ``tau_k``
       unknown parameters with the conditions ``u_free_i(tau_k) = bound`` (the
       component that switches there) and continuity ``y_{k+1}(0) = y_k(1)``. Every
       arc is smooth, so the requested ``tol`` is reached on a modest mesh. The
       result is checked against its own structure (free components within their
       bounds, pinned ones beyond them); a violation is ``success=False``.

    Without finite control bounds stage 1 alone runs, at ``tol``.

    The cost is ``J = sum_k (tau_k - tau_{k-1}) sum_i w_i L(sigma_i) + M(t_f,
    x(t_f))``: an 8-point Gauss-Legendre rule on every interval of the final mesh,
    evaluated on solve_bvp's C1 cubic spline and the arc's control law.

    ``state_at`` is that spline (arc by arc); ``control_at`` applies the control law
    to the spline's state and costate. ``costate`` is the BVP's ``lam`` at the mesh
    nodes. ``breakpoints`` are the switching times (where the control's derivative
    jumps), None without bounds.

    Extras: ``warm_start`` (dict: ``method``, ``cost``, ``success``, ``time_s`` of the
    warm start, or ``from_guess=True`` when a given Solution's costate was used),
    ``bvp_message``, ``bvp_status`` (solve_bvp's status code), ``mesh_nodes`` (of
    the common ``sigma`` mesh), ``max_rms_residual`` (largest relative collocation
    residual on the final mesh); with bounds ``saturated_stage`` (solve_bvp's
    message, iterations, mesh nodes and time of stage 1) and, once stage 1 has
    converged, ``switching_times`` (s) and ``arc_modes`` (per arc, each component's
    ``"free"``, ``"lower"`` or ``"upper"``). A failed stage 1 is returned as the
    result (its own iterate, ``success=False``).

    Stats: ``solve_time_s`` is the time inside solve_bvp (both stages, not the warm
    start), ``iterations`` solve_bvp's mesh iterations summed over the stages,
    ``n_variables`` = ``n_constraints`` = the size of the final Newton system
    (mesh nodes x 2 n_x x arcs, plus the switching times and a free final time).
    """

    name = "indirect"
    rank = 5
    has_costate = True
    own_mesh = True
    options = {
        # No `max_iter`: solve_bvp has no iteration limit, the warm start's is `warm_start_max_iter`.
        **{key: spec for key, spec in COMMON_OPTIONS.items() if key != "max_iter"},
        "warm_start_nodes": Option.integer(
            40, "nodes of the warm-start direct solve (solve_bvp refines its own mesh)", min=2
        ),
        "warm_start_max_iter": dataclasses.replace(
            COMMON_OPTIONS["max_iter"], doc="iteration limit of the warm-start direct solve (solve_bvp has none)"
        ),
        "tol": Option.number(1e-8, "solve_bvp's tol (relative collocation residual)", min=0, max=1, open=True),
        "max_nodes": Option.integer(20000, "mesh-node limit of solve_bvp", min=3),
        "warm_start": Option(
            "lgr", str, None, "a registered method name", "direct method giving the initial states and costates"
        ),
        "warm_start_options": Option({}, dict, None, "a dict of options", "further options of the warm-start method"),
    }

    #: Former option names -> their names now (issue 24): the old ones set the warm
    #: start's ``nodes`` and ``max_iter`` but read as if they were the BVP's.
    renamed_options: ClassVar[dict[str, str]] = {"nodes": "warm_start_nodes", "max_iter": "warm_start_max_iter"}

    # Derived BVP functions by OCP structure, shared across instances.
    _cache: ClassVar[LRUCache] = LRUCache(32)

    def __init__(self, **options: Any) -> None:
        super().__init__(**options)
        from .. import get_method  # lazily: methods/__init__ imports this module

        name = self.opts["warm_start"]
        if name == self.name:
            raise ValueError("option `warm_start` must name a direct method, not 'indirect' itself")
        try:
            cls = get_method(name)
        except ValueError as exc:
            raise ValueError(f"option `warm_start`: {exc}") from None
        if not cls.has_costate:
            raise ValueError(f"option `warm_start`: method {name!r} yields no costate estimate")
        try:
            self._warm = cls(
                **{
                    "verify": False,
                    "nodes": self.opts["warm_start_nodes"],
                    "max_iter": self.opts["warm_start_max_iter"],
                    **self.opts["warm_start_options"],
                }
            )
        except ValueError as exc:
            raise ValueError(f"option `warm_start_options`: {exc}") from None

    def functions(self, ocp: OCP) -> _BVPFunctions:
        """The BVP's CasADi functions for this structure, derived on first use."""
        key = ocp.structure_key
        bf = self._cache.get(key)
        if bf is None:
            bf = _derive(ocp)
            self._cache.put(key, bf)
        return bf

    @staticmethod
    def _check_class(ocp: OCP):
        if ocp.n_u == 0:
            raise ValueError("`n_u` = 0: the indirect method needs a control to minimise H over")
        if ocp.path_constraints is not None:
            raise ValueError("`path_constraints` are not supported by the indirect method")
        if np.isfinite(np.concatenate(ocp.x_bounds)).any():
            raise ValueError("`x_bounds` (state constraints) are not supported by the indirect method")

    @staticmethod
    def _check_values(ocp: OCP, bf: _BVPFunctions, guess: Guess):
        """Convexity along the guess and the bounded case's diagonal ``d2H/du2``."""
        if not bf.huu_diagonal and np.isfinite(np.concatenate(ocp.u_bounds)).any():
            raise ValueError(
                "`u_bounds` need a running cost whose Hessian d2H/du2 is diagonal "
                "(controls not coupled in L), so that saturating each component "
                "minimises H; this one couples them"
            )
        # H_uu depends on (t, x) at most; test it where the solution is expected to be.
        ts = np.linspace(0.0, guess.t_final, 5)
        for ti, xi in zip(ts, guess.x(ts)):
            Huu = bf.huu(ti, xi, ocp.parameter_vector).full()
            if not np.all(np.isfinite(Huu)) or np.any(np.linalg.eigvalsh(0.5 * (Huu + Huu.T)) <= 0):
                raise ValueError(
                    f"`running_cost` is not strictly convex in the controls: d2H/du2 = "
                    f"{Huu.tolist()} at t = {ti:.4g} s is not positive definite, so "
                    "dH/du = 0 has no unique minimiser (non-smooth or unsupported cost)"
                )

    def _initial_mesh(self, ocp: OCP, guess: Guess):
        """Mesh ``s``, ``y = [x; lam]`` and ``t_f`` guesses from a direct solve or a given Solution."""
        prev = guess.solution
        if prev is not None and prev.costate is not None:
            start, info = prev, {"method": prev.method, "cost": prev.cost, "from_guess": True}
        else:
            t0 = time.perf_counter()
            start = self._warm.solve(ocp, guess=guess)
            info = {
                "method": start.method,
                "cost": start.cost,
                "success": start.success,
                "time_s": time.perf_counter() - t0,
            }
            if start.costate is None:
                raise ValueError(f"option `warm_start`: method {start.method!r} returned no costate estimate")
        tf_start = start.t_final
        # solve_bvp needs strictly increasing nodes spanning [0, 1].
        node_s, keep = np.unique(np.asarray(start.t) / tf_start, return_index=True)
        s = np.unique(np.concatenate([[0.0], node_s, [1.0]]))
        s = s[(s >= 0.0) & (s <= 1.0)]
        lam = np.column_stack([np.interp(s, node_s, start.costate[keep, i]) for i in range(ocp.n_x)])
        y = np.vstack([start.state_at(s * tf_start).T, lam.T])
        if not np.all(np.isfinite(y)):
            raise ValueError(f"the warm start ({start.method}) has non-finite states or costates")
        if ocp.free_final_time:
            lo, hi = ocp.t_final_bounds
            tf = float(np.clip(tf_start, lo, hi))
        else:
            tf = ocp.t_final
        return s, y, tf, info

    def _solve(self, ocp: OCP, guess: Guess) -> Solution:
        self._check_class(ocp)
        fresh = ocp.structure_key not in self._cache
        bf = self.functions(ocp)
        self._check_values(ocp, bf, guess)
        s0, y0, tf0, warm_info = self._initial_mesh(ocp, guess)

        n_u, tol, max_nodes, verbose = ocp.n_u, self.opts["tol"], self.opts["max_nodes"], self.opts["verbose"]
        lo, hi = (np.asarray(b, dtype=float) for b in ocp.u_bounds)
        bounded = bool(np.isfinite(np.concatenate([lo, hi])).any())
        zeros = np.zeros((1, n_u))
        saturated = _Problem(ocp, bf, _Arcs(zeros, zeros, lo, hi, []))
        q0 = [tf0] if ocp.free_final_time else ()
        t0 = time.perf_counter()
        res = saturated.solve(s0, y0, q0, max(tol, _SATURATED_STAGE_TOL) if bounded else tol, max_nodes, verbose)
        solve_time = time.perf_counter() - t0
        traj, iterations, extras = _Trajectory(saturated, res), int(res.niter), {}
        success, status = bool(res.success), str(res.message)

        if bounded:
            extras["saturated_stage"] = {
                "bvp_message": res.message,
                "iterations": int(res.niter),
                "mesh_nodes": int(res.x.size),
                "solve_time_s": solve_time,
            }
        if bounded and res.success:
            arcs, tau = _arc_structure(ocp, bf, traj)
            prob = _Problem(ocp, bf, arcs)
            # A common sigma mesh for all arcs: as fine as stage 1's mesh per arc on average.
            sig = np.linspace(0.0, 1.0, int(np.clip(res.x.size // arcs.K, 20, 500)))
            Y0 = np.vstack([traj.y(tau[k] + sig * (tau[k + 1] - tau[k])) for k in range(arcs.K)])
            q0 = np.concatenate([tau[1:-1], [tau[-1]] if ocp.free_final_time else []])
            t0 = time.perf_counter()
            try:
                # `max_nodes` counts nodes along the whole trajectory; every arc has the common mesh.
                multi = prob.solve(sig, Y0, q0, tol, max(3, max_nodes // arcs.K), verbose)
            except MemoryError:
                # SuperLU refuses to factorise the Newton system of a runaway mesh (a tol
                # below what round-off allows); stage 1's solution is then the last iterate.
                multi = None
            solve_time += time.perf_counter() - t0
            if multi is None:
                success, status = (
                    False,
                    (
                        "multi-arc stage: solve_bvp ran out of memory factorising the Newton "
                        "system (tol too tight?); returning the saturated stage's solution"
                    ),
                )
            else:
                res, traj, iterations = multi, _Trajectory(prob, multi), iterations + int(multi.niter)
                success, status = bool(res.success), str(res.message)
                if success:
                    broken = _structure_violation(ocp, bf, traj, lo, hi, tol)
                    if broken:
                        success, status = False, f"{status}; the arc structure is inconsistent: {broken}"
            extras.update(switching_times=traj.tau[1:-1].copy() if multi else tau[1:-1], arc_modes=_modes(arcs, lo))

        tf = float(traj.tau[-1])
        if ocp.free_final_time and not ocp.t_final_bounds[0] <= tf <= ocp.t_final_bounds[1]:
            success = False
            status += f"; t_final = {tf:.6g} s lies outside `t_final_bounds` = {ocp.t_final_bounds}"
        t, Y = traj.nodes()
        n = ocp.n_x

        def state_interpolant(tq: ArrayLike) -> np.ndarray:
            return traj.y(tq)[:n].T

        prob = traj.prob
        n_var = res.x.size * prob.N * prob.arcs.K + prob.n_q
        stats = {
            "method": self.name,
            "build_time_s": bf.build_time_s if fresh else 0.0,
            "solve_time_s": solve_time,
            "iterations": iterations,
            # Newton solves a square system: collocation residuals plus boundary conditions.
            "n_variables": n_var,
            "n_constraints": n_var,
        }
        return Solution(
            success=success,
            status=status,
            cost=traj.cost(),
            t=t,
            x=Y[:n].T.copy(),
            u=traj.u(t),
            t_final=tf,
            costate=Y[n:].T.copy(),
            stats=stats,
            method=self.name,
            ocp=ocp,
            state_interpolant=state_interpolant,
            control_interpolant=traj.u,
            breakpoints=traj.tau.copy() if prob.arcs.K > 1 else None,
            extras={
                "warm_start": warm_info,
                "bvp_message": res.message,
                "bvp_status": int(res.status),
                "mesh_nodes": int(res.x.size),
                "max_rms_residual": float(np.max(res.rms_residuals)) if res.rms_residuals.size else 0.0,
                **extras,
            },
        )
