"""The feasibility analyses of the hopper: the two searches applied to a :class:`hopmodel.Scenario`.

:func:`min_control_bound` and :func:`flight_time_window` build the scenario's
energy-optimal flight (:func:`hopmodel.flight_ocp`) and hand it to the generic
:func:`.bound.control_bound` and :func:`.window.time_window`.
"""

from __future__ import annotations

from typing import Any

from hopmodel import Scenario, flight_ocp

from .bound import DEFAULT_MARGIN, MinControlBound, control_bound
from .search import _positive_finite
from .window import DEFAULT_T_CAP, DEFAULT_T_LO, EXACT_METHOD, FlightTimeWindow, time_window

__all__ = ["min_control_bound", "flight_time_window"]


def _check_scenario(scenario):
    if not isinstance(scenario, Scenario):
        raise ValueError(f"`scenario` must be a hopmodel.Scenario, got {type(scenario).__name__}")


def min_control_bound(
    scenario: Scenario,
    method: str = "lgl",
    nodes: int | None = None,
    margin: float = DEFAULT_MARGIN,
    formulation: str = "scaled",
    global_search: bool | int = True,
    multistart: int = 0,
    seed: int = 0,
    **options: Any,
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
        methods with ``segments``, else :data:`OTHER_DEFAULTS` (:mod:`studies.feasibility` Notes).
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
    the perturbed starts reach (an energy optimum within :data:`studies.optima.DISTINCT_REL`
    of an earlier one is skipped); the lowest verified bound is kept. Measured on the seed:
    the perturbed starts reach 17.40 rad/s or do not converge, so the bound stays
    13.456 rad/s. Its optimal controls are bang-bang on the seed (both joints
    saturated, with switches); ``s*`` is what is reported. The evidence then solves
    the energy-optimal problem at ``s* (1 +- margin)``, each started from the min-max
    trajectory: feasible just above (solved first on :data:`EXACT_METHOD`'s adaptive
    mesh, then on ``method``'s own where that does not verify), infeasible just below
    (on ``method``'s own; with ``multistart``, the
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
    T_cap: float = DEFAULT_T_CAP,
    T_lo: float = DEFAULT_T_LO,
    global_search: bool | int = True,
    multistart: int = 0,
    seed: int = 0,
    exact_method: str | None = EXACT_METHOD,
    **options: Any,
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
        ``"lgr"``; see Notes), a direct method with an adaptive mesh; None skips it and the solves on arcs.
    **options
        Further method options, passed to every solve of ``method`` unchanged (the
        exact solve takes ``tol``, ``verify_tol``, ``ipopt`` and ``symbolic`` from
        them; ``symbolic`` defaults to :data:`.window.WINDOW_SYMBOLIC`, ``"mx"``, for
        every solve of the window, so that its result does not depend on the solves
        before it in the process).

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
    the switches in s). Where it does not verify, the minimum time on the arcs that the
    shortest converged flight shows (:func:`.arcs.solve_on_arcs`: one phase of free
    duration per arc, each control fixed on its bound or free between them, on LG) is
    tried next; verified, it is ``T_min`` (``statuses["min"]["arcs"]`` gives the arcs,
    ``switch_times`` the junctions). Where that does not verify either, a converged minimum-time solution
    that is shorter than every verified one (its switches fall between fixed nodes;
    measured at P0 = -0.01: 2.796 s, terminal error 2.4e-5 rad on 10 x 16 nodes) is no
    figure; the energy-optimal problem at a fixed ``T`` just above it is solved from
    it, at the relative steps :data:`.confirm.CONFIRM_MARGINS` (1e-6 to 1e-2) on
    ``exact_method``'s adaptive mesh and, where none verifies, at
    :data:`.confirm.FALLBACK_MARGINS` on ``method``'s own; the first verified solution proves that
    ``T`` feasible: it is then ``T_min`` (``statuses["min"]["source"] == "energy"``),
    an upper bound on the true shortest time, within the step that verified of the
    unverified optimum (1e-6 on fig5 at P0 = -0.01). The maximum-time problem
    starts from the shortest converged flight and, unless that reached ``T_cap``, from
    the straight line at ``T_cap``; the longest verified time is kept. The longest
    converged one below the cap is then solved on its arcs, as the minimum time
    (:func:`.arcs.solve_on_arcs`, with an adaptive attempt of
    :data:`.arcs.ARC_ADAPTIVE_MAX_OPTIONS`); verified and longer, it is ``T_max``
    (``statuses["max"]["arcs"]``, ``switch_times``). A converged, unverified maximum time
    longer than every verified one (measured at P0 = 0.14, u_max = 6: 0.3229 s, control
    overshoot 0.41 rad/s between nodes, terminal error 2.9e-3 rad) is confirmed the same
    way as the minimum, by an energy solve just below it (``source`` "energy", a lower
    bound on the longest time); where nothing verifies, ``statuses["max"]["reason"]``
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
