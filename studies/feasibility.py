"""Feasibility analysis: the smallest feasible control bound and the feasible flight times.

The paper's seed scenario (T = 0.5 s, P0 = 0.02 kg m^2/s, u_max = 6 rad/s) has no
solution under the model of ``model.md``. The model, bounds and tolerances are never
relaxed to make it pass (model.md); instead this module measures how far it is from
feasible, with two generic optimal control problems solved by any registered direct
method through :func:`methods.solve`:

- :func:`min_control_bound`: the smallest ``u_max`` for which the fixed-time flight is
  feasible, as a min-max problem (:func:`min_max_control_ocp`), confirmed by the
  energy-optimal problem just above (feasible) and just below (infeasible) it;
- :func:`flight_time_window`: the shortest and the longest feasible flight time at the
  scenario's ``u_max`` (free-final-time problems, :func:`time_extremal_ocp`).

Both transformations take any :class:`methods.OCP`, so they are tested on problems
with closed-form answers (``tests/test_feasibility.py``) before the hopper.

Notes
-----
Default discretisation. The solutions these analyses produce are bang-bang (the
smallest bound saturates both joints with several switches; minimum time is
bang-bang by Pontryagin), and a global polynomial does not re-integrate to the
verification tolerance across a jump: measured on the seed at ``lgl``, 40 nodes on
one segment, terminal error 1.1e-5 rad (min-max) and 2.2e-6 rad (minimum time),
against the gate 1e-6. Piecewise polynomials do: a switch then spoils one short
segment only. So for methods with a ``segments`` option the defaults are
``nodes=10, segments=16`` (:data:`SEGMENTED_DEFAULTS`; measured on the seed with
``lgl`` and ``lg``: the min-max, minimum-time, evidence and cap solutions all verify,
see the tests), and ``nodes=40`` for the others. Given options are passed through
unchanged, and the verification tolerances are never changed here: a figure whose
solution does not verify is reported with its status and message, not hidden.

Global search. Every figure is a local optimum or a local infeasibility verdict of
IPOPT from some start, and the hopper has several local optima (different joint
windings reach the same landing posture), so one start can report a local extreme:
at P0 = -0.01 kg m^2/s the minimum-time solve started at T = 0.5 s verifies 2.98 s,
started at 1 s or longer it converges to 2.796 s. So both analyses search from
several starts by default (``global_search=True``) and keep the best verified
extreme, and take ``multistart`` seeded perturbed starts on top
(:func:`studies.starts.perturbed_guess`); ``global_search=False`` is the local
search. It is a search, not a proof of global optimality.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import time
from typing import Any

import casadi as ca
import numpy as np

import methods
from hopmodel import Scenario, flight_ocp
from methods import OCP, Solution
from methods.guess import rescale_time
from methods.refinement import switch_times_of

from .starts import perturbed_guess

__all__ = [
    "MinControlBound",
    "FlightTimeWindow",
    "min_control_bound",
    "flight_time_window",
    "control_bound",
    "time_window",
    "min_max_control_ocp",
    "time_extremal_ocp",
    "solve_min_max",
    "solve_time_extremal",
    "FORMULATIONS",
    "SEGMENTED_DEFAULTS",
    "OTHER_DEFAULTS",
    "DEFAULT_MARGIN",
    "DEFAULT_T_LO",
    "GLOBAL_TIME_STARTS",
    "GLOBAL_BOUND_STARTS",
    "CONFIRM_MARGINS",
    "MAX_DESCENTS",
    "DISTINCT_REL",
    "start_times",
    "EXACT_METHOD",
    "EXACT_OPTIONS",
    "exact_options",
]

#: Ways of writing ``|u_i| <= s`` (see :func:`min_max_control_ocp`).
FORMULATIONS = ("scaled", "path")
#: Discretisation defaults for methods with a ``segments`` option (module Notes).
SEGMENTED_DEFAULTS = {"nodes": 10, "segments": 16}
#: Discretisation defaults for the other methods.
OTHER_DEFAULTS = {"nodes": 40}
#: Relative distance of the energy-problem checks from the bound (1 %).
DEFAULT_MARGIN = 1e-2
#: Lower bound of a free flight time in s (see :func:`flight_time_window`).
DEFAULT_T_LO = 1e-3
#: Start flight times of the window's global search (``global_search=True``, :func:`start_times`).
GLOBAL_TIME_STARTS = 2
#: Perturbed starts of the bound's global search (``global_search=True``).
GLOBAL_BOUND_STARTS = 2
#: Relative steps above a converged, unverified minimum time at which an energy-optimal
#: solve is tried as the proof of a feasible flight time (first verified one kept).
CONFIRM_MARGINS = (1e-3, 1e-2)
#: The method of the exact minimum-time solve (:func:`time_window`): LGR on an adaptive
#: mesh with free knots at the switches. Measured on fig5 (2026-12-24): it verifies at
#: every P0 from 0.02 to 0.15 (14 of 14), 0.3-5 s a solve, where LGL's minimum time on
#: the fixed 16 x 10 mesh verifies at 3 of them (its switches fall between nodes) and
#: LGL's own adaptive minimum time did not verify at P0 = 0.04 in 270 s (issue 21).
EXACT_METHOD = "lgr"
#: Options of the exact solve: its mesh, and caps on its work, after which the energy
#: confirmation stands in as before. Where it verifies on fig5, each NLP took at most
#: 101 IPOPT iterations and each mesh at most 22 segments; where it does not (P0 = -0.01
#: to 0.01: flights of 1.1-2.8 s whose ankle rate stays off its bound for long stretches,
#: possibly a singular arc, with 12 to 146 switches estimated),
#: the meshes grew to 3,600 nodes and one window took 229 s without the caps.
EXACT_OPTIONS = {"mesh": "adaptive", "max_mesh_iterations": 10, "max_iter": 150, "mesh_max_total_nodes": 400}
#: Times a bound is lowered, at most, because a flight verifies just below it (the
#: min-max problem re-solved from that flight, :func:`control_bound`).
MAX_DESCENTS = 3
#: Two optima are the same when their costs agree to this (relative; with an absolute
#: floor of the same size below a cost of 1).
DISTINCT_REL = 1e-5

_INF = math.inf


# ---------------------------------------------------------------------------------
# Generic transformations of an OCP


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


# ---------------------------------------------------------------------------------
# Solving them


def _resolve_options(method, nodes, options: dict) -> tuple[str, dict]:
    """Validate the method and its options before any work; fill in the defaults."""
    cls = methods.get_method(method)  # ValueError listing the methods for an unknown name
    if not issubclass(cls, methods.DirectMethod):
        raise ValueError(f"`method` must be a direct method (one NLP per problem), got {cls.name!r}")
    if nodes is not None and (isinstance(nodes, bool) or not isinstance(nodes, numbers.Integral) or nodes < 2):
        raise ValueError(f"`nodes` must be an integer >= 2, got {nodes!r}")
    if "guess" in options:
        raise ValueError("`guess` is not an option here: the analyses build their own initial guesses")
    segmented = "segments" in cls.options
    defaults = SEGMENTED_DEFAULTS if segmented else OTHER_DEFAULTS
    opts = {**{k: v for k, v in defaults.items() if k != "nodes"}, **options}
    opts["nodes"] = int(nodes) if nodes is not None else defaults["nodes"]
    cls(**opts)  # unknown or invalid option -> ValueError now, not after a first solve
    return cls.name, opts


def _energy_options(name: str, opts: dict) -> dict:
    """The options of the energy-optimal solves that confirm an extreme: an adaptive
    mesh, from the analysis's own, where the method has one and the caller chose no
    mesh. Their controls saturate, and on a fixed mesh the polynomial overshoots the
    bound between nodes, so the clipped control misses the end state (methods.mesh);
    the extremal solves themselves keep the given mesh. (A coarser start fails: at
    P0 = -0.01 the 2.8 s flight on 4 x 10 nodes is declared infeasible.)"""
    cls = methods.get_method(name)
    if "mesh" not in cls.options or "mesh" in opts:
        return opts
    # Breaks placed at the switches, not free knots: these flights lie next to a
    # feasibility limit, where the arcs come and go between solves and free knots settle
    # late (the seed at 1 % above its bound, lgl from 16 x 10: 68 s against 10 s).
    return {
        **opts,
        "mesh": "adaptive",
        **({"knots": "fixed"} if "knots" in cls.options and "knots" not in opts else {}),
    }


def solve_min_max(
    ocp: OCP, method: str = "lgl", formulation: str = "scaled", start: Solution | None = None, **options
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
    ocp: OCP, sense: str, t_final_bounds: tuple, method: str = "lgl", start: Solution | None = None, **options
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


# ---------------------------------------------------------------------------------
# Results


def _check(sol: Solution | None) -> dict:
    """The scalar record of one solve (for evidence and statuses)."""
    if sol is None:
        return {
            "success": False,
            "verified": False,
            "status": "not solved",
            "message": "not solved",
            "cost": None,
            "t_final": None,
        }
    v = sol.verification
    return {
        "success": bool(sol.success),
        "verified": bool(sol.verified),
        "status": str(sol.status),
        "message": v.message if v is not None else "not verified",
        "cost": _num(sol.cost),
        "t_final": _num(sol.t_final),
    }


def _num(v) -> float | None:
    return float(v) if v is not None and math.isfinite(float(v)) else None


def _flat(prefix: str, d: dict) -> dict:
    return {f"{prefix}_{k}": v for k, v in d.items() if isinstance(v, (bool, int, float, str, type(None)))}


@dataclasses.dataclass(frozen=True, eq=False)
class MinControlBound:
    """The smallest control bound at which a fixed-time flight is feasible.

    Attributes
    ----------
    u_max : float or None
        ``s*`` in rad/s: the optimum of the min-max problem, or None when the solve did
        not converge.
    success : bool
        The min-max solve converged and its solution verified, or the bound is
        bracketed: the energy problem verifies just above it and fails just below
        (:attr:`bracketed`; the energy solves run on adaptive meshes).
    solution : methods.Solution or None
        The min-max solution (states ``[th1, th12, th23, s]``; with ``formulation``
        ``"scaled"`` its controls are ``v = u / s``, see :meth:`control_at`).
    evidence : dict
        ``"margin"`` (relative), and ``"above"`` / ``"below"``: the energy-optimal problem
        (``hopmodel.flight_ocp``) at ``u_max * (1 + margin)`` (expected feasible) and
        ``u_max * (1 - margin)`` (expected infeasible), each a dict with ``u_max``
        (rad/s), ``success``, ``verified``, ``status``, ``message``, ``cost``
        (rad^2/s) and ``solution``. Both None when ``u_max`` is None.
    status : str
        The min-max solve's solver status.
    message : str
        Its verification message (``"ok"`` or what failed), and whether the bracket
        stands in for it.
    method : str
    options : dict
        The method options used (defaults filled in).
    formulation : str
        ``"scaled"`` or ``"path"`` (:func:`min_max_control_ocp`).
    control_overshoot : float or None
        Largest excursion of the control interpolant beyond ``u_max`` between nodes,
        rad/s (reported, not gated, as for any control bound).
    time_s : float
        Wall time of the whole analysis, s.
    searches : list of dict
        One a start of the min-max problem, in order: ``start`` (its label), and
        ``success``, ``verified``, ``status``, ``message``, ``cost`` (the bound, rad/s),
        ``t_final`` of its solve, or ``skipped`` with the reason (an energy optimum
        that did not converge or was reached by an earlier start).
    """

    u_max: float | None
    success: bool
    solution: Solution | None
    evidence: dict
    status: str
    message: str
    method: str
    options: dict
    formulation: str
    control_overshoot: float | None
    time_s: float
    searches: list = dataclasses.field(default_factory=list)

    @property
    def bracketed(self) -> bool:
        """The energy problem verifies just above the bound and fails just below it."""
        above, below = self.evidence.get("above"), self.evidence.get("below")
        return bool(above and below and above["verified"] and not below["success"])

    def control_at(self, t):
        """The min-max control ``u(t)`` in rad/s (``s v(t)`` for ``"scaled"``)."""
        if self.solution is None:
            raise ValueError("no solution: the min-max solve failed")
        u = self.solution.control_at(t)
        return u * self.solution.x[0, -1] if self.formulation == "scaled" else u

    def as_dict(self) -> dict:
        """One row of a results table: floats, None, bools and strings only."""
        d = {
            "u_max": self.u_max,
            "success": self.success,
            "bracketed": self.bracketed,
            "status": self.status,
            "message": self.message,
            "method": self.method,
            "nodes": self.options.get("nodes"),
            "segments": self.options.get("segments"),
            "formulation": self.formulation,
            "control_overshoot": self.control_overshoot,
            "margin": self.evidence.get("margin"),
            "time_s": self.time_s,
        }
        if self.solution is not None:
            st = self.solution.stats
            d.update(
                iterations=st.get("iterations"),
                solve_time_s=st.get("solve_time_s"),
                build_time_s=st.get("build_time_s"),
            )
        for side in ("above", "below"):
            e = self.evidence.get(side)
            d.update(_flat(f"{side}", e) if e else {f"{side}_u_max": None, f"{side}_verified": None})
        return d


@dataclasses.dataclass(frozen=True, eq=False)
class FlightTimeWindow:
    """The shortest and longest feasible flight times at a scenario's control bound.

    Attributes
    ----------
    T_min : float or None
        Shortest flight time in s: the verified minimum-time solution's final time;
        None when none verified.
    T_max : float or None
        Longest flight time in s found, at most ``T_cap``; None when none verified.
    T_max_capped : bool
        The longest feasible flight time reached ``T_cap``: "at least ``T_cap``".
    feasible : bool
        Some flight time is feasible (``T_min`` or ``T_max`` is not None).
    solutions : dict
        ``"min"``, ``"max"``: the :class:`methods.Solution` behind ``T_min`` and ``T_max``
        (for a capped ``T_max``, the energy-optimal solution at ``T = T_cap`` when the
        maximum-time solution itself did not verify, see :func:`flight_time_window`);
        ``"max_time"``: the maximum-time solution itself.
    statuses : dict
        ``"min"``, ``"max"`` (and ``"cap"`` when the cap check ran): ``success``,
        ``verified``, ``status``, ``message``, ``t_final`` of the solve behind each
        figure, and ``attempts`` (starts tried); ``"min"`` also ``source``:
        ``"minimum time"`` (the minimum-time solution verified), ``"energy"`` (the
        shortest converged minimum-time solution did not verify, an energy-optimal
        solve at ``T_min`` just above it did; ``candidate_t_final`` is its time) or
        ``"none"``; ``exact``: how the exact minimum-time solve ended (``"ok"`` when it
        verified, else its verification message or solver status; absent when it did
        not run), and ``switch_times``: the switches of a minimum-time ``T_min``, s
        (text, comma-separated).
    u_max : float
        The control bound, rad/s.
    T_cap, T_lo : float
        The bounds of the free flight time, s.
    method : str
    options : dict
    time_s : float
        Wall time of the whole analysis, s.
    searches : dict
        ``"min"``, ``"max"``: one dict a solve of the search, in order: ``start`` (its
        label: the start flight time, a perturbed start, or the energy-optimal proof)
        and ``success``, ``verified``, ``status``, ``message``, ``cost``, ``t_final``.
    """

    T_min: float | None
    T_max: float | None
    T_max_capped: bool
    feasible: bool
    solutions: dict
    statuses: dict
    u_max: float
    T_cap: float
    T_lo: float
    method: str
    options: dict
    time_s: float
    searches: dict = dataclasses.field(default_factory=dict)

    def as_dict(self) -> dict:
        """One row of a results table: floats, None, bools and strings only."""
        d = {
            "T_min": self.T_min,
            "T_max": self.T_max,
            "T_max_capped": self.T_max_capped,
            "feasible": self.feasible,
            "u_max": self.u_max,
            "T_cap": self.T_cap,
            "T_lo": self.T_lo,
            "method": self.method,
            "nodes": self.options.get("nodes"),
            "segments": self.options.get("segments"),
            "time_s": self.time_s,
        }
        for k, rec in self.statuses.items():
            d.update(_flat(k, rec))
        return d


# ---------------------------------------------------------------------------------
# The analyses


def _check_scenario(scenario):
    if not isinstance(scenario, Scenario):
        raise ValueError(f"`scenario` must be a hopmodel.Scenario, got {type(scenario).__name__}")


def _positive_finite(name, value) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"`{name}` must be a positive finite number, got {value!r}")
    return float(value)


def control_bound(
    ocp: OCP,
    method: str = "lgl",
    nodes: int | None = None,
    margin: float = DEFAULT_MARGIN,
    formulation: str = "scaled",
    global_search: bool | int = True,
    multistart: int = 0,
    seed: int = 0,
    **options,
) -> MinControlBound:
    """The smallest common bound ``|u_i| <= s`` for which ``ocp``'s constraints are feasible.

    The generic analysis behind :func:`min_control_bound` (which documents the
    parameters and the search); ``ocp`` is any :class:`methods.OCP` with a running
    cost, whose own control bounds are ignored. The evidence solves ``ocp`` with
    ``|u_i| <= s* (1 +- margin)``.

    Raises
    ------
    ValueError
        Before any solve: ``ocp`` not an OCP, ``nodes`` not an integer >= 2, ``margin``
        outside (0, 0.5), ``global_search``, ``multistart`` or ``seed`` not as
        documented, an unknown method, formulation or option.
    """
    t_start = time.perf_counter()
    if not isinstance(ocp, OCP):
        raise ValueError(f"`ocp` must be a methods.OCP, got {type(ocp).__name__}")
    if isinstance(margin, bool) or not isinstance(margin, numbers.Real) or not 0 < margin < 0.5:
        raise ValueError(f"`margin` must be a number in (0, 0.5), got {margin!r}")
    if formulation not in FORMULATIONS:
        raise ValueError(f"`formulation` must be one of {list(FORMULATIONS)}, got {formulation!r}")
    n_random = _search_count(global_search, GLOBAL_BOUND_STARTS) + _multistart_count(multistart)
    rng = np.random.default_rng(_seed(seed))
    name, opts = _resolve_options(method, nodes, options)

    # The local search starts the min-max problem from the energy optimum without
    # control bounds; the global search also from the energy optima reached from
    # perturbed starts (other windings of the joints), each distinct one once.
    free = ocp.replace(u_bounds=None)
    starts = [methods.solve(free, method=name, **opts)]
    for _ in range(n_random):
        starts.append(methods.solve(free, method=name, guess=perturbed_guess(free, rng), **opts))
    seen, candidates, searches = [], [], []
    for k, start in enumerate(starts):
        label = "energy optimum" if k == 0 else f"random-{k}"
        if k and (not start.success or any(abs(start.cost - c) <= DISTINCT_REL * max(1.0, abs(c)) for c in seen)):
            searches.append(
                {
                    "start": label,
                    "skipped": "start did not converge"
                    if not start.success
                    else "same energy optimum as an earlier start",
                }
            )
            continue
        seen.append(float(start.cost))
        mm = solve_min_max(ocp, name, formulation, start=start, **opts)
        candidates.append(mm)
        searches.append({"start": label, **_check(mm)})
    sol = _best(candidates, key=lambda s: s.cost) or candidates[0]
    u_max = _num(sol.cost) if sol.success else None
    evidence: dict[str, Any] = {"margin": float(margin), "above": None, "below": None}
    descents = 0
    while u_max is not None:
        # With multistart, the infeasible side is also started from the search's other
        # min-max solutions and perturbed starts (each a slow solve near the limit).
        others = [c for c in candidates if c is not sol and c.success] if multistart else []
        evidence = _bracket(
            ocp, name, opts, sol, u_max, margin, formulation, others, rng, _multistart_count(multistart)
        )
        below = evidence["below"]
        if not below["verified"] or descents >= MAX_DESCENTS:
            break
        # A flight verifies below the bound: the min-max problem from it is lower.
        lower = solve_min_max(ocp, name, formulation, start=below["solution"], **opts)
        searches.append({"start": f"verified flight at {below['u_max']:.6g}", **_check(lower)})
        descents += 1
        if not (lower.success and lower.cost < u_max):
            break  # the bound stays above a verified flight: not bracketed, and said so below
        candidates.append(lower)
        sol, u_max = lower, _num(lower.cost)
    v = sol.verification
    overshoot = None
    if v is not None and u_max is not None:
        overshoot = float(v.control_overshoot * u_max if formulation == "scaled" else v.path_violation)
    message = v.message if v is not None else "not verified"
    above, below = evidence["above"], evidence["below"]
    bracketed = bool(above and below and above["verified"] and not below["success"])
    lower_flight = bool(below and below["verified"])
    if lower_flight:
        message = (
            f"a flight verifies at {below['u_max']:.6g} rad/s, below the bound ({below['start']}); "
            f"the min-max search from it did not lower the bound"
        )
    elif bracketed and not sol.verified:
        # The min-max control is bang-bang with singular arcs, which a fixed mesh
        # does not re-integrate to the tolerance; the verified energy solve just above
        # and the failure just below are the evidence then.
        message = f"bracketed by the energy solves (the min-max solution itself {message})"
    return MinControlBound(
        u_max=u_max,
        success=bool((sol.verified or bracketed) and not lower_flight),
        solution=sol,
        evidence=evidence,
        status=str(sol.status),
        message=message,
        method=name,
        options=opts,
        formulation=formulation,
        control_overshoot=overshoot,
        time_s=time.perf_counter() - t_start,
        searches=searches,
    )


def _bracket(ocp, name, opts, sol, u_max, margin, formulation, others, rng, n_random) -> dict:
    """The energy solves that bracket the bound ``u_max`` of the min-max solution ``sol``.

    Above, at ``u_max (1 + margin)``, from the min-max trajectory (expected feasible);
    below, at ``u_max (1 - margin)``, from the min-max trajectory, then from each other
    converged min-max solution ``others`` (other windings) and ``n_random`` perturbed
    starts, until one converges (expected: none does; IPOPT's infeasibility is local,
    so each start that fails is evidence, none a proof). Each side is a dict with
    ``u_max`` (rad/s), ``start`` (the label of the start that decided it: the first that
    converged, else the last), ``starts`` (how many were tried), the :func:`_check`
    record and ``solution``.
    """
    n = ocp.n_u
    bounded = {}

    def from_min_max(mm, b):
        xs, us = _vectorised(mm.state_at, ocp.n_x + 1), _vectorised(mm.control_at, n)
        s = mm.x[0, -1]
        phys = (lambda t: us(t) * s) if formulation == "scaled" else us
        guess = {"x": lambda t: xs(t)[:, :-1], "u": lambda t: np.clip(phys(t), -b, b)}
        if ocp.free_final_time:
            guess["t_final"] = mm.t_final
        return guess

    evidence: dict[str, Any] = {"margin": float(margin)}
    for side, factor in (("above", 1 + margin), ("below", 1 - margin)):
        b = u_max * factor
        bounded[side] = ocp.replace(u_bounds=([-b] * n, [b] * n))
        starts = [("min-max solution", lambda b=b: from_min_max(sol, b))]
        if side == "below":
            starts += [
                (f"min-max solution {k + 1} of the search", lambda m=m, b=b: from_min_max(m, b))
                for k, m in enumerate(others)
            ]
            starts += [(f"random-{k + 1}", lambda: perturbed_guess(bounded["below"], rng)) for k in range(n_random)]
        for k, (label, make) in enumerate(starts):
            e_sol = methods.solve(bounded[side], method=name, guess=make(), **_energy_options(name, opts))
            evidence[side] = {"u_max": b, "start": label, "starts": k + 1, **_check(e_sol), "solution": e_sol}
            if e_sol.success:
                break
    return evidence


def _search_count(value, default: int) -> int:
    """``global_search`` as a number of starts (True: ``default``, False: none)."""
    if isinstance(value, bool):
        return default if value else 0
    if not isinstance(value, numbers.Integral) or value < 0:
        raise ValueError(f"`global_search` must be true, false or an integer >= 0, got {value!r}")
    return int(value)


def _multistart_count(value) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
        raise ValueError(f"`multistart` must be an integer >= 0, got {value!r}")
    return int(value)


def _seed(value) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
        raise ValueError(f"`seed` must be an integer >= 0, got {value!r}")
    return int(value)


def start_times(T_lo: float, T_cap: float, n: int) -> list[float]:
    """The ``n`` start flight times of the global search, s: spaced geometrically
    from ``max(T_lo, T_cap / 10)`` to ``T_cap`` (``n = 1``: the lower end only)."""
    lo = max(T_lo, T_cap / 10.0)
    if n <= 0:
        return []
    if n == 1:
        return [lo]
    return [float(v) for v in np.geomspace(lo, T_cap, n)]


def exact_options(exact_method: str | None, opts: dict) -> dict | None:
    """The options of the exact minimum-time solve: :data:`EXACT_OPTIONS` and the
    analysis's own tolerances (``tol``, ``verify_tol``, ``ipopt``); None for none."""
    if exact_method is None:
        return None
    cls = methods.get_method(exact_method)  # ValueError listing the methods for an unknown name
    if not issubclass(cls, methods.DirectMethod) or "mesh" not in cls.options:
        raise ValueError(f"`exact_method` must be a direct method with an adaptive mesh, got {cls.name!r}")
    return {**EXACT_OPTIONS, **{k: opts[k] for k in ("tol", "verify_tol", "ipopt") if k in opts}}


def _record(label, sol) -> dict:
    """One start's outcome, for ``FlightTimeWindow.searches``."""
    return {"start": label, **_check(sol)}


def _best(sols, key):
    """The verified solution with the smallest ``key``, or None."""
    good = [s for s in sols if s.verified]
    return min(good, key=key) if good else None


def _better(a: float, b: float | None, rel: float = 1e-6) -> bool:
    """``a`` is smaller than ``b`` by more than ``rel`` (relative); any number beats None."""
    return b is None or a < b - rel * abs(b)


def time_window(
    ocp: OCP,
    method: str = "lgl",
    nodes: int | None = None,
    T_cap: float = 10.0,
    T_lo: float = DEFAULT_T_LO,
    global_search: bool | int = True,
    multistart: int = 0,
    seed: int = 0,
    exact_method: str | None = EXACT_METHOD,
    **options,
) -> FlightTimeWindow:
    """The shortest and longest final time for which ``ocp``'s constraints are feasible.

    The generic analysis behind :func:`flight_time_window` (which documents the
    parameters and the search); ``ocp`` is any :class:`methods.OCP` with a running cost.

    Raises
    ------
    ValueError
        Before any solve: ``ocp`` not an OCP, ``nodes`` not an integer >= 2, ``T_cap``
        or ``T_lo`` not positive and finite, ``T_lo >= T_cap``, ``global_search``,
        ``multistart`` or ``seed`` not as documented, an unknown method or option, an
        ``exact_method`` that is not a direct method with an adaptive mesh.
    """
    t_start = time.perf_counter()
    if not isinstance(ocp, OCP):
        raise ValueError(f"`ocp` must be a methods.OCP, got {type(ocp).__name__}")
    T_cap = _positive_finite("T_cap", T_cap)
    T_lo = _positive_finite("T_lo", T_lo)
    if not T_lo < T_cap:
        raise ValueError(f"`T_lo` must be < `T_cap`, got T_lo={T_lo}, T_cap={T_cap}")
    n_spread, n_random = _search_count(global_search, GLOBAL_TIME_STARTS), _multistart_count(multistart)
    rng = np.random.default_rng(_seed(seed))
    name, opts = _resolve_options(method, nodes, options)
    exact_opts = exact_options(exact_method, opts)
    bounds = (T_lo, T_cap)
    searches: dict[str, list] = {"min": [], "max": []}

    # Minimum time. The local search: from ocp's own final time, and once more from
    # the middle of the bounds if that does not verify (a local solver's
    # "infeasible" depends on its start). The global search: from every start time
    # of the spread and every perturbed start, keeping the shortest verified one.
    own = [ocp.t_final] if ocp.t_final is not None and T_lo <= ocp.t_final <= T_cap else []
    spread = start_times(T_lo, T_cap, n_spread) if n_spread else [0.5 * (T_lo + T_cap)]
    spread = [T for T in spread if not any(math.isclose(T, o, rel_tol=1e-9) for o in own)]
    mins = []
    for T0 in own + spread:
        sol = solve_time_extremal(ocp.replace(t_final=T0), "min", bounds, name, **opts)
        mins.append(sol)
        searches["min"].append(_record(f"T={T0:.6g}", sol))
        if not n_spread and sol.verified:
            break
    for k in range(n_random):
        T0 = (spread + own)[k % len(spread + own)]
        guess = perturbed_guess(ocp.replace(t_final=T0), rng)
        prob = time_extremal_ocp(ocp, "min", bounds, t_final_guess=T0)
        sol = methods.solve(prob, method=name, guess=guess, **opts)
        mins.append(sol)
        searches["min"].append(_record(f"random-{k + 1} T={T0:.6g}", sol))
    sol_min = _best(mins, key=lambda s: s.t_final)
    T_min = float(sol_min.t_final) if sol_min is not None else None
    statuses = {
        "min": {
            **_check(sol_min if sol_min is not None else mins[0]),
            "attempts": len(mins),
            "source": "minimum time" if sol_min is not None else "none",
        }
    }
    # The exact minimum time: from the shortest converged flight, a minimum-time solve
    # whose mesh puts a free knot at each switch, so the NLP places the junctions and
    # the verified final time is the minimum to the mesh tolerance, not a margin above
    # an unverified one. Kept unless a verified flight of the search is shorter.
    shortest = min((s for s in mins if s.success), key=lambda s: s.t_final, default=None)
    if exact_opts is not None and shortest is not None:
        prob = time_extremal_ocp(ocp, "min", bounds, t_final_guess=float(shortest.t_final))
        ex = methods.solve(prob, method=exact_method, guess=shortest, **exact_opts)
        searches["min"].append(_record(f"{exact_method} adaptive from T={shortest.t_final:.6g}", ex))
        statuses["min"]["exact"] = _check(ex)["message"] if ex.success else f"not converged: {ex.status}"
        if ex.verified and (T_min is None or ex.t_final <= T_min * (1 + 1e-9)):
            sol_min, T_min = ex, float(ex.t_final)
            statuses["min"].update(_check(ex), source="minimum time", attempts=len(mins) + 1)
    if sol_min is not None and sol_min.ocp is not None and sol_min.ocp.running_cost is None:
        statuses["min"]["switch_times"] = ", ".join(f"{v:.9g}" for v in switch_times_of(sol_min))
    # A converged but unverified minimum-time solution shorter than every verified one
    # (bang-bang controls between fixed nodes): a verified energy-optimal solve just
    # above its time proves that flight time feasible.
    conv = [s for s in mins if s.success and not s.verified]
    if conv:
        cand = min(conv, key=lambda s: s.t_final)
        if _better(cand.t_final, T_min):
            for m in CONFIRM_MARGINS:
                T = min(cand.t_final * (1 + m), T_cap)
                if not _better(T, T_min):
                    break
                e = methods.solve(ocp.replace(t_final=T), method=name, guess=cand, **_energy_options(name, opts))
                searches["min"].append(_record(f"energy at T={T:.6g}", e))
                if e.verified:
                    sol_min, T_min = e, float(T)
                    statuses["min"].update(_check(e), source="energy", candidate_t_final=float(cand.t_final))
                    break

    # Maximum time: from the shortest converged flight (verified or not), then, in the
    # global search and when the minimum-time search converged at all, from the
    # straight line at T_cap, unless the first start reached the cap already. (A
    # converged flight at the cap is proved or disproved by the cap check below.)
    first = min((s for s in mins if s.success), key=lambda s: s.t_final, default=None)
    maxs = [solve_time_extremal(ocp, "max", bounds, name, start=first, **opts)]
    searches["max"].append(_record("shortest flight", maxs[0]))
    if n_spread and first is not None and not (maxs[0].success and maxs[0].t_final >= T_cap * (1 - 1e-6)):
        maxs.append(solve_time_extremal(ocp.replace(t_final=T_cap), "max", bounds, name, **opts))
        searches["max"].append(_record(f"T={T_cap:.6g}", maxs[-1]))
    sol_max = _best(maxs, key=lambda s: -s.t_final)
    T_max, capped = None, False
    solutions = {"min": sol_min if sol_min is not None else mins[0]}
    if sol_max is not None:
        # IPOPT may end a variable up to its bound_relax_factor (1e-8) beyond a bound.
        at_cap = sol_max.t_final >= T_cap * (1 - 1e-6)
        T_max, capped = (T_cap, True) if at_cap else (float(sol_max.t_final), False)
    statuses["max"] = {
        **_check(sol_max if sol_max is not None else maxs[0]),
        "attempts": len(maxs),
        "source": "maximum time" if sol_max is not None else "none",
    }
    solutions["max"] = solutions["max_time"] = sol_max if sol_max is not None else maxs[0]
    # As for the minimum: a converged, unverified maximum-time solution longer than every
    # verified one (its bang-bang controls overshoot the bound between fixed nodes, so
    # the re-integration misses the landing posture) is confirmed by a verified
    # energy-optimal solve just below its time, a lower bound on the longest flight.
    conv = [s for s in maxs if s.success and not s.verified and s.t_final < T_cap * (1 - 1e-6)]
    cand = max(conv, key=lambda s: s.t_final, default=None)
    tried = []
    if cand is not None and (T_max is None or cand.t_final > T_max):
        for m in CONFIRM_MARGINS:
            T = cand.t_final * (1 - m)
            if (T_max is not None and not T > T_max) or (T_min is not None and T < T_min):
                break
            e = methods.solve(ocp.replace(t_final=T), method=name, guess=cand, **_energy_options(name, opts))
            searches["max"].append(_record(f"energy at T={T:.6g}", e))
            tried.append(f"the energy solve at T = {T:.6g} s: {_check(e)['message']}")
            if e.verified:
                T_max, capped, solutions["max"] = float(T), False, e
                statuses["max"].update(_check(e), source="energy", candidate_t_final=float(cand.t_final))
                break
    if statuses["max"]["source"] == "none" and cand is not None:
        v = cand.verification
        why = (
            f"the maximum-time solve converged at T = {cand.t_final:.6g} s but does not verify ("
            + (v.message if v is not None else "not verified")
            + (
                f"; its controls overshoot the bound by {v.control_overshoot:.3g} rad/s between nodes"
                if v is not None and v.control_overshoot > 0
                else ""
            )
            + ")"
        )
        statuses["max"]["reason"] = why + (
            ("; " + "; ".join(tried)) if tried else "; no energy solve below it lies inside the window"
        )
    elif statuses["max"]["source"] == "none":
        statuses["max"]["reason"] = "no maximum-time start converged: " + "; ".join(
            f"{r['start']}: {r.get('status')}" for r in searches["max"]
        )
    # When the maximum time reaches the cap, T sits at its bound and the controls are
    # not determined; an energy-optimal solve at the cap from that solution proves it.
    conv = [s for s in maxs if s.success and not s.verified]
    cand = max(conv, key=lambda s: s.t_final, default=None)
    if cand is not None and not capped and cand.t_final >= T_cap * (1 - 1e-6):
        cap = methods.solve(ocp.replace(t_final=T_cap), method=name, guess=cand, **_energy_options(name, opts))
        statuses["cap"] = {"T": T_cap, **_check(cap)}
        searches["max"].append(_record(f"energy at T={T_cap:.6g}", cap))
        if cap.verified:
            T_max, capped = T_cap, True
            solutions["max"] = cap
    u_hi = ocp.u_bounds[1]
    return FlightTimeWindow(
        T_min=T_min,
        T_max=T_max,
        T_max_capped=capped,
        feasible=T_min is not None or T_max is not None,
        solutions=solutions,
        statuses=statuses,
        u_max=float(max(u_hi)) if u_hi else math.nan,
        T_cap=T_cap,
        T_lo=T_lo,
        method=name,
        options=opts,
        time_s=time.perf_counter() - t_start,
        searches=searches,
    )


def min_control_bound(
    scenario: Scenario,
    method: str = "lgl",
    nodes: int | None = None,
    margin: float = DEFAULT_MARGIN,
    formulation: str = "scaled",
    global_search: bool | int = True,
    multistart: int = 0,
    seed: int = 0,
    **options,
) -> MinControlBound:
    """The smallest ``u_max`` for which the scenario's fixed-time flight is feasible.

    Parameters
    ----------
    scenario : hopmodel.Scenario
        Its postures, ``T``, ``P0``, ``params`` and ``toe_clearance`` are used; its
        ``u_max`` is not (it is what is sought). A free ``T`` gives the smallest bound
        over ``T`` in ``T_bounds``.
    method : str
        A registered direct method (default ``"lgl"``).
    nodes : int, optional
        ``nodes`` option of the method (>= 2). Default: :data:`SEGMENTED_DEFAULTS` for
        methods with ``segments``, else :data:`OTHER_DEFAULTS` (module Notes).
    margin : float
        Relative distance of the two energy-problem checks from the bound, in (0, 0.5);
        default 1e-2.
    formulation : {"scaled", "path"}
        See :func:`min_max_control_ocp`; default ``"scaled"``.
    global_search : bool or int
        True (default): the min-max problem is also started from the energy optima
        reached from :data:`GLOBAL_BOUND_STARTS` perturbed starts; an integer: that
        many perturbed starts; False: from the unbounded energy optimum only.
    multistart : int
        Further perturbed starts (default 0): as many more for the min-max search, and
        as many for the energy problem just below the bound (the infeasible side),
        which is then also started from the search's other min-max solutions.
    seed : int
        Seed of the perturbed starts (default 0): the same seed draws the same starts.
    **options
        Further method options (``segments``, ``tol``, ``verify_tol``, ...), passed to
        every solve unchanged.

    Returns
    -------
    MinControlBound
        ``u_max`` in rad/s; ``searches`` lists every start.

    Raises
    ------
    ValueError
        Before any solve: not a Scenario, ``nodes`` not an integer >= 2, ``margin``
        outside (0, 0.5), ``global_search``, ``multistart`` or ``seed`` invalid, an
        unknown method, formulation or option.

    Notes
    -----
    The min-max problem (:func:`min_max_control_ocp` of ``flight_ocp(scenario)``)::

        minimise s   subject to   x' = f(x, u; P0),  s' = 0,  |u_i(t)| <= s,
                                  x(0) = x0, x(T) = xT,  s(0), s(T) free,

    so ``s*`` is the smallest bound on both joint rates that still reaches the landing
    posture, with the angular-momentum invariant checked as for ``flight_ocp``. It
    starts from the energy-optimal solution without control bounds (``s`` at its
    largest ``|u_i|``) and, in the global search, from every distinct energy optimum
    the perturbed starts reach (an energy optimum within :data:`DISTINCT_REL` of an
    earlier one is skipped); the lowest verified bound is kept. Measured on the seed:
    the perturbed starts reach 17.40 rad/s or do not converge, so the bound stays
    13.456 rad/s. Its optimal controls are bang-bang on the seed (both joints
    saturated, with switches); ``s*`` is what is reported. The evidence then solves
    the energy-optimal problem at ``s* (1 +- margin)``, each started from the min-max
    trajectory: feasible just above, infeasible just below (with ``multistart``, the
    one below is also started from every other min-max solution of the search and
    from ``multistart`` perturbed starts). A flight that verifies below the bound
    lowers it: the min-max problem is solved again from that flight and bracketed
    again (at most :data:`MAX_DESCENTS` times), so the bound never stands above a
    flight the analysis verified; one it cannot lower is reported unsuccessful, with
    that flight's bound in the message. IPOPT's infeasibility is local: it is
    evidence, not a proof; the min-max optimum is the primary figure and
    the spread across methods and meshes is what a report should quote.

    The NLP is cached: all scenarios with the same ``params`` and ``toe_clearance`` share
    the min-max callables (``_min_max_callables`` on the cached flight callables), so a
    second call re-solves the NLP built by the first (``build_time_s == 0``).
    """
    _check_scenario(scenario)
    return control_bound(
        flight_ocp(scenario), method, nodes, margin, formulation, global_search, multistart, seed, **options
    )


def flight_time_window(
    scenario: Scenario,
    method: str = "lgl",
    nodes: int | None = None,
    T_cap: float = 10.0,
    T_lo: float = DEFAULT_T_LO,
    global_search: bool | int = True,
    multistart: int = 0,
    seed: int = 0,
    exact_method: str | None = EXACT_METHOD,
    **options,
) -> FlightTimeWindow:
    """The shortest and the longest feasible flight time at the scenario's ``u_max``.

    Parameters
    ----------
    scenario : hopmodel.Scenario
        Postures, ``P0``, ``u_max`` and ``params`` are used; ``T`` only as the initial
        guess of the minimum-time solve. ``toe_clearance`` is not supported (the
        take-off velocity it needs depends on ``T``).
    method : str
        A registered direct method (default ``"lgl"``).
    nodes : int, optional
        As for :func:`min_control_bound`.
    T_cap : float
        Upper bound of the flight time in s (default 10): a longest time at the cap
        means "at least ``T_cap``".
    T_lo : float
        Lower bound of the flight time in s, in (0, ``T_cap``); default 1e-3 (see Notes).
    global_search : bool or int
        True (default): the search of the Notes, from :data:`GLOBAL_TIME_STARTS` start
        flight times; an integer: from that many; False: the local search (see Notes).
    multistart : int
        Further perturbed starts of the minimum-time problem (default 0), at the start
        flight times in turn.
    seed : int
        Seed of the perturbed starts (default 0).
    exact_method : str or None
        The method of the exact minimum-time solve (default :data:`EXACT_METHOD`,
        ``"lgr"``; see Notes), a direct method with an adaptive mesh; None skips it.
    **options
        Further method options, passed to every solve of ``method`` unchanged (the
        exact solve takes ``tol``, ``verify_tol`` and ``ipopt`` from them).

    Returns
    -------
    FlightTimeWindow
        Times in s; ``searches`` lists every solve of the search.

    Raises
    ------
    ValueError
        Before any solve: not a Scenario, ``toe_clearance`` set, ``nodes`` not an
        integer >= 2, ``T_cap`` or ``T_lo`` not positive and finite, ``T_lo >= T_cap``,
        ``global_search``, ``multistart`` or ``seed`` invalid, an unknown method or
        option, an ``exact_method`` without an adaptive mesh.

    Notes
    -----
    Two free-final-time problems with the energy problem's constraints
    (:func:`time_extremal_ocp` of ``flight_ocp(scenario)``), ``T`` in ``[T_lo, T_cap]``:
    minimise ``T`` (bang-bang, by Pontryagin) and maximise ``T``.

    The global search (default) starts the minimum-time problem at the scenario's
    ``T`` and at each of :func:`start_times` (geometric over ``[T_cap / 10, T_cap]``)
    and keeps the shortest verified time. Then the exact solve: from the shortest
    converged flight (verified or not), the minimum-time problem on an adaptive mesh of
    ``exact_method`` (:data:`EXACT_OPTIONS`), which puts a free knot at each switch, so
    that the NLP locates the junctions; a verified result is ``T_min`` to the mesh
    tolerance (``statuses["min"]["exact"]`` says how it ended, ``switch_times`` lists
    the switches in s). Where it does not verify, a converged minimum-time solution
    that is shorter than every verified one (its switches fall between fixed nodes;
    measured at P0 = -0.01: 2.796 s, terminal error 2.4e-5 rad on 10 x 16 nodes) is no
    figure; the energy-optimal problem at a fixed ``T`` just above it
    (:data:`CONFIRM_MARGINS`) is solved from it, and a verified solution proves that
    ``T`` feasible: it is then ``T_min`` (``statuses["min"]["source"] == "energy"``),
    an upper bound on the true shortest time within 0.1-1 % of the unverified
    optimum. The maximum-time problem
    starts from the shortest converged flight and, unless that reached ``T_cap``, from
    the straight line at ``T_cap``; the longest verified time is kept. A converged,
    unverified maximum time longer than that (measured at P0 = 0.14, u_max = 6:
    0.3229 s, control overshoot 0.41 rad/s between nodes, terminal error 2.9e-3 rad) is
    confirmed the same way, by an energy solve just below it (``source`` "energy", a
    lower bound on the longest time); where nothing verifies, ``statuses["max"]["reason"]``
    says why. The local
    search (``global_search=False``) starts the minimum time at the scenario's ``T``
    and, if that does not verify, at the middle of the bounds, and the maximum time
    from the minimum-time solution only. When no minimum-time start converges, the
    maximum time is started once (no second search of an empty window).

    ``T_lo`` only keeps the transcription's
    time scaling away from ``T = 0``, where every defect is trivially satisfied and the
    NLP degenerates
    (``OCP`` also requires a positive bound); it lies far below any feasible time when
    the postures differ, since ``T >= max_j |xT_j - x0_j| / u_max`` over the joints
    (0.29 s for the seed at 6 rad/s). A minimum time at ``T_lo`` is reported as it is.

    When the maximum time reaches the cap, ``T`` sits at its bound and the objective no
    longer determines the controls, so IPOPT may return any feasible, possibly poorly
    resolved, control. If that solution does not verify, the energy-optimal problem at
    ``T = T_cap`` is solved from it (``statuses["cap"]``); a verified solution of either
    proves feasibility at the cap.

    The model has no joint-angle limits, so a long flight can be made feasible by
    winding the joints (full turns of the hip), whose geometric phase cancels the
    drift ``P0 / D1`` of the body angle; the energy-optimal solution at ``T = 10`` s of
    the seed does exactly that (about three and a half hip turns). Measured at
    ``u_max = 6``: P0 = 0 and 0.02 reach the 10 s cap, P0 = 0.05 stops at a local
    maximum of 1.04 s. The flight times between ``T_min`` and ``T_max`` are not proven
    feasible here (the feasible set need not be an interval); the tests sample it.
    """
    _check_scenario(scenario)
    if scenario.toe_clearance:
        raise ValueError(
            "`scenario.toe_clearance` is not supported by flight_time_window: the "
            "take-off velocity vy0 of the toe-clearance constraint depends on T"
        )
    T_cap = _positive_finite("T_cap", T_cap)
    T_lo = _positive_finite("T_lo", T_lo)
    if not T_lo < T_cap:
        raise ValueError(f"`T_lo` must be < `T_cap`, got T_lo={T_lo}, T_cap={T_cap}")
    ocp = flight_ocp(scenario.replace(T=scenario.T if scenario.T is not None else 0.5 * (T_lo + T_cap)))
    if not T_lo <= ocp.t_final <= T_cap:
        ocp = ocp.replace(t_final=0.5 * (T_lo + T_cap))
    return time_window(ocp, method, nodes, T_cap, T_lo, global_search, multistart, seed, exact_method, **options)
