"""The generic transformations of an OCP that the feasibility analyses solve, and their solves.

:func:`min_max_control_ocp` turns any :class:`methods.OCP` into the problem of its
smallest common control bound, :func:`time_extremal_ocp` into its shortest or longest
final time; :func:`solve_min_max` and :func:`solve_time_extremal` solve them from a
start. Nothing here knows the hopper (:mod:`studies.feasibility`).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import casadi as ca
import numpy as np

import methods
from methods import OCP, Solution
from methods.guess import rescale_time

__all__ = [
    "min_max_control_ocp",
    "time_extremal_ocp",
    "solve_min_max",
    "solve_time_extremal",
    "FORMULATIONS",
]

#: Ways of writing ``|u_i| <= s`` (see :func:`min_max_control_ocp`).
FORMULATIONS = ("scaled", "path")

_INF = math.inf


@functools.lru_cache(maxsize=128)
def _min_max_callables(f, g, invariants: tuple, n_x: int, n_u: int, formulation: str) -> dict:
    """The min-max problem's callables, one set per original set of callables.

    The cache is keyed on the original callables' identity; for the hopper they come
    from ``hopmodel.scenarios._flight_callables``, cached per ``HopperParams``, so every
    scenario with the same parameters maps to the same min-max callables and a method
    reuses its built NLP (a sweep over ``P0`` or ``T`` builds once). Holding the
    originals here also keeps their ids from being reused.
    """
    n = n_x

    if formulation == "scaled":

        def control(x, v):
            return x[n] * v

        def path(t, x, v, *p):
            return g(t, x[:n], control(x, v), *p)
    else:

        def control(x, u):
            return u

        def path(t, x, u, *p):
            s = x[n]
            parts = [s - u, s + u]
            if g is not None:
                parts.append(g(t, x[:n], u, *p))
            return ca.vertcat(*parts)

    def dynamics(t, x, w, *p):
        return ca.vertcat(f(t, x[:n], control(x, w), *p), 0)

    def bound(tf, xf, *p):
        return xf[n]

    def wrap(fn):
        return lambda t, x, w, *p: fn(t, x[:n], control(x, w), *p)

    return {
        "dynamics": dynamics,
        "terminal_cost": bound,
        "path_constraints": path if (formulation == "path" or g is not None) else None,
        "invariants": {k: wrap(fn) for k, fn in invariants},
    }


def min_max_control_ocp(ocp: OCP, formulation: str = "scaled", name: str | None = None) -> OCP:
    """The problem of the smallest common control bound: minimise ``s`` with ``|u_i| <= s``.

    Parameters
    ----------
    ocp : OCP
        Any problem with at least one control. Its dynamics, boundary values, state
        bounds, times, path constraints, parameters and invariants are kept; its costs
        and control bounds are dropped (the bound is what is sought).
    formulation : {"scaled", "path"}
        How ``|u_i| <= s`` is written (see Notes). Default ``"scaled"``.
    name : str, optional
        Label; default ``"min-max <ocp.name>"``.

    Returns
    -------
    OCP
        States ``[x, s]`` (``s`` in the controls' unit, ``ds/dt = 0``, ``s(0)`` and
        ``s(t_f)`` free, ``s >= 0``), terminal cost ``s(t_f)``. Controls: ``"scaled"``:
        ``v = u / s`` (dimensionless) in ``[-1, 1]``; ``"path"``: ``u`` unbounded with the
        path constraints ``s - u_i >= 0`` and ``s + u_i >= 0`` (first ``2 n_u`` rows,
        before the original path constraints).

    Raises
    ------
    ValueError
        ``ocp`` not an OCP, no controls, or an unknown ``formulation``.

    Notes
    -----
    Both formulations have the same optimum ``s* = min over feasible u of max_i,t |u_i(t)|``:
    ``u = s v`` maps one feasible set onto the other for ``s > 0``. They differ in how
    verification sees the control between nodes. A polynomial control interpolant
    overshoots the bound between the nodes where the optimal control switches (measured
    on the seed at ``lgl``: by 0.6-1.5 rad/s at ``s* = 13.5`` rad/s). ``"path"`` gates that
    overshoot as a path violation, so its solutions never verify; ``"scaled"`` makes the
    bound a control box, whose between-node overshoot :class:`methods.Verification`
    reports as ``control_overshoot`` without gating, exactly as for the
    energy-optimal problem at ``u_max = s*``. With ``"scaled"`` the solution's controls
    are ``v``; :meth:`MinControlBound.control_at` returns ``u = s v`` in the controls'
    unit. The original cost is irrelevant here and dropped; no regularisation is added
    (it would move ``s``).
    """
    if not isinstance(ocp, OCP):
        raise ValueError(f"`ocp` must be a methods.OCP, got {type(ocp).__name__}")
    if ocp.n_u < 1:
        raise ValueError("`ocp` has no controls: there is no control bound to minimise")
    if formulation not in FORMULATIONS:
        raise ValueError(f"`formulation` must be one of {list(FORMULATIONS)}, got {formulation!r}")
    c = _min_max_callables(
        ocp.dynamics, ocp.path_constraints, tuple(ocp.invariants.items()), ocp.n_x, ocp.n_u, formulation
    )
    xlo, xhi = ocp.x_bounds
    scaled = formulation == "scaled"
    return OCP(
        n_x=ocp.n_x + 1,
        n_u=ocp.n_u,
        dynamics=c["dynamics"],
        terminal_cost=c["terminal_cost"],
        path_constraints=c["path_constraints"],
        t_final=ocp.t_final,
        t_final_bounds=ocp.t_final_bounds,
        t_final_guess=ocp.t_final_guess,
        x_initial=[*ocp.x_initial, None],
        x_final=[*ocp.x_final, None],
        x_bounds=((*xlo, 0.0), (*xhi, _INF)),
        u_bounds=(([-1.0] * ocp.n_u, [1.0] * ocp.n_u) if scaled else None),
        state_names=[*ocp.state_names, "u_bound"],
        control_names=[f"{k}/u_bound" for k in ocp.control_names] if scaled else list(ocp.control_names),
        parameters=ocp.parameters,
        invariants=c["invariants"],
        name=name or f"min-max {ocp.name or 'ocp'}",
    )


def _final_time(tf, xf, *p):
    return tf


def _negative_final_time(tf, xf, *p):
    return -tf


def time_extremal_ocp(ocp: OCP, sense: str, t_final_bounds: tuple, t_final_guess: float | None = None) -> OCP:
    """The same constraints with a free final time, minimising (``"min"``) or
    maximising (``"max"``) it.

    Parameters
    ----------
    ocp : OCP
        Any problem; dynamics, boundary values, bounds, path constraints, parameters and
        invariants are kept, its costs replaced.
    sense : {"min", "max"}
    t_final_bounds : (float, float)
        ``(T_lo, T_hi)`` in s, ``0 < T_lo <= T_hi``.
    t_final_guess : float, optional
        Initial guess in s (default: the midpoint).

    Returns
    -------
    OCP
        Terminal cost ``t_f`` (``"min"``) or ``-t_f`` (``"max"``), no running cost. The
        cost callables are module-level functions, so the NLP is built once per
        structure and sense.

    Raises
    ------
    ValueError
        Unknown ``sense``, invalid bounds or guess.
    """
    if not isinstance(ocp, OCP):
        raise ValueError(f"`ocp` must be a methods.OCP, got {type(ocp).__name__}")
    if sense not in ("min", "max"):
        raise ValueError(f"`sense` must be 'min' or 'max', got {sense!r}")
    return ocp.replace(
        running_cost=None,
        terminal_cost=_final_time if sense == "min" else _negative_final_time,
        t_final=None,
        t_final_bounds=tuple(t_final_bounds),
        t_final_guess=t_final_guess,
    )


def solve_min_max(
    ocp: OCP, method: str = "lgl", formulation: str = "scaled", start: Solution | None = None, **options: Any
) -> Solution:
    """Solve :func:`min_max_control_ocp` of ``ocp``.

    Parameters
    ----------
    ocp : OCP
        The original problem (with its own cost and bounds).
    method : str
        A registered direct method.
    formulation : {"scaled", "path"}
    start : Solution, optional
        A solution of ``ocp``'s dynamics to start from: ``s`` starts at its largest
        ``|u_i|`` over the nodes and the controls at its own, so the start satisfies
        the bound at the nodes. Default: ``ocp`` solved with its control bounds
        removed (same method and options), which for an energy-optimal problem is a
        smooth problem IPOPT solves in a few iterations.
    **options
        The method's options.

    Returns
    -------
    Solution
        Of the min-max problem; ``cost`` is ``s*``, ``extras["start"]`` the start.

    Notes
    -----
    The start matters for the ``"scaled"`` formulation: at ``s = 0`` the dynamics do not
    depend on ``v`` and the straight-line guess (``s = 0``) is a degenerate point.
    """
    if start is None:
        start = methods.solve(ocp.replace(u_bounds=None), method=method, **options)
    mm = min_max_control_ocp(ocp, formulation)
    s0 = max(float(np.max(np.abs(start.u))), 1e-6) if ocp.n_u else 1.0
    xs, us = _vectorised(start.state_at, ocp.n_x), _vectorised(start.control_at, ocp.n_u)
    if formulation == "scaled":
        u_guess = lambda t: np.clip(us(t) / s0, -1.0, 1.0)  # noqa: E731
    else:
        u_guess = us
    guess = {"x": lambda t: np.hstack([xs(t), np.full((np.size(t), 1), s0)]), "u": u_guess}
    if mm.free_final_time:
        lo, hi = mm.t_final_bounds
        guess["t_final"] = min(max(start.t_final, lo), hi)
    sol = methods.solve(mm, method=method, guess=_stretch(guess, start.t_final), **options)
    sol.extras["start"] = start
    return sol


def _vectorised(fn, n):
    """``fn(t)`` of a Solution as ``(len(t), n)`` for scalar or array ``t``."""
    return lambda t: np.asarray(fn(np.atleast_1d(np.asarray(t, dtype=float))), dtype=float).reshape(-1, n)


def _stretch(guess: dict, t_from: float) -> dict:
    """Rescale a guess on ``[0, t_from]`` to the guess's own final time (if it has one)."""
    t_to = guess.get("t_final")
    if t_to is None:
        return guess
    return {**guess, "x": rescale_time(guess["x"], t_from, t_to), "u": rescale_time(guess["u"], t_from, t_to)}


def solve_time_extremal(
    ocp: OCP, sense: str, t_final_bounds: tuple, method: str = "lgl", start: Solution | None = None, **options: Any
) -> Solution:
    """Solve :func:`time_extremal_ocp` of ``ocp`` (``sense`` ``"min"`` or ``"max"``).

    ``start`` (a solution of the same dynamics, any horizon) is the initial guess, its
    time axis stretched onto its own final time clipped into the bounds; default: the
    straight lines of :class:`methods.guess.Guess` with the final time at ``ocp``'s own
    (fixed) final time if it lies in the bounds, else their midpoint.
    """
    lo, hi = t_final_bounds
    if start is not None:
        t0 = min(max(start.t_final, lo), hi)
    elif ocp.t_final is not None and lo <= ocp.t_final <= hi:
        t0 = ocp.t_final
    else:
        t0 = None
    prob = time_extremal_ocp(ocp, sense, t_final_bounds, t_final_guess=t0)
    return methods.solve(prob, method=method, guess=start, **options)
