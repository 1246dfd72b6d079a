"""The search for the shortest and the longest final time at which an OCP is feasible.

:func:`time_window` solves the time-extremal problems (:func:`.transforms.time_extremal_ocp`)
from several start times, then the exact minimum time on an adaptive mesh and both
extremes on their arcs (:mod:`.arcs`), and confirms unverified extremes by energy-optimal
solves (:mod:`.confirm`); :class:`FlightTimeWindow` is its result.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

import methods
from methods import OCP
from methods.refinement import switch_times_of

from ..optima import lower_optimum
from ..starts import perturbed_guess
from .search import (
    _best,
    _check,
    _energy_options,
    _flat,
    _multistart_count,
    _positive_finite,
    _resolve_options,
    _search_count,
    _seed,
)
from .arcs import ARC_ADAPTIVE_MAX_OPTIONS, ARC_ADAPTIVE_OPTIONS, ARC_METHOD, solve_on_arcs
from .confirm import confirm_extreme, search_record
from .transforms import solve_time_extremal, time_extremal_ocp

__all__ = [
    "FlightTimeWindow",
    "time_window",
    "DEFAULT_T_LO",
    "DEFAULT_T_CAP",
    "GLOBAL_TIME_STARTS",
    "start_times",
    "EXACT_METHOD",
    "EXACT_OPTIONS",
    "exact_options",
    "WINDOW_SYMBOLIC",
]

#: Lower bound of a free flight time in s (see :func:`flight_time_window`).
DEFAULT_T_LO = 1e-3
#: Longest flight time a window searches, s, unless a study or call sets ``T_cap``.
DEFAULT_T_CAP = 10.0
#: Start flight times of the window's global search (``global_search=True``, :func:`start_times`).
GLOBAL_TIME_STARTS = 2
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
#: The NLP graph of every solve of a window unless the caller sets ``symbolic``: one
#: type, so that a window's result does not depend on the solves before it in the
#: process. ``"auto"`` rebuilds a structure as SX on its third solve, and the rounding
#: of the two graphs differs enough to change fig5's window at P0 = -0.01 (2026-12-25):
#: in a fresh process the minimum time verified on its arcs (2.787259 s), after three
#: other windows the search converged to another flight and only the energy
#: confirmation verified (2.792983 s). With MX throughout both runs give 2.787259 s (at
#: P0 = -0.01 exactly; fig5's linspace point -0.009999999999999981 gives 2.792983 s); with
#: SX throughout both give 2.792983 s. MX costs fig5's 31 windows 136 s against 108 s.
WINDOW_SYMBOLIC = "mx"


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
        ``"minimum time"`` (the minimum-time solution verified; ``arcs``, when it was
        solved on its arcs, :mod:`.arcs`, gives their structure), ``"energy"`` (the
        shortest converged minimum-time solution did not verify, an energy-optimal
        solve at ``T_min`` just above it did; ``candidate_t_final`` is its time) or
        ``"none"``; ``exact``: how the exact minimum-time solve ended (``"ok"`` when it
        verified, else its verification message or solver status; absent when it did
        not run), and ``switch_times``: the control switches of the verified solution
        behind ``T_min``, s (text, comma-separated; empty on a fixed mesh). ``"max"``
        likewise has ``source`` (``"maximum time"``, with ``arcs`` and ``switch_times``
        when solved on its arcs; ``"energy"`` with ``candidate_t_final`` and
        ``switch_times``; or ``"none"`` with ``reason``).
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
    analysis's own tolerances (``tol``, ``verify_tol``, ``ipopt``) and NLP graph
    (``symbolic``); None for none."""
    if exact_method is None:
        return None
    cls = methods.get_method(exact_method)  # ValueError listing the methods for an unknown name
    if not issubclass(cls, methods.DirectMethod) or "mesh" not in cls.options:
        raise ValueError(f"`exact_method` must be a direct method with an adaptive mesh, got {cls.name!r}")
    return {**EXACT_OPTIONS, **{k: opts[k] for k in ("tol", "verify_tol", "ipopt", "symbolic") if k in opts}}


def _better(a: float, b: float | None) -> bool:
    """``a`` is a shorter flight than ``b`` (:func:`studies.optima.lower_optimum`); any number beats None."""
    return b is None or lower_optimum(a, b)


def _switches(sol) -> str:
    """The control switches of ``sol``, s, as comma-separated text: where a rate reaches or
    leaves its bound (:func:`methods.refinement.switch_times_of`), or on arcs the
    junctions the NLP placed (the phase boundaries, a phase shorter than 1e-6 of the
    flight dropped: it collapsed onto its duration's lower bound)."""
    times = getattr(sol, "phase_times", None)
    if times is not None:
        inner = [float(v) for v in times[1:-1]]
        tf = float(sol.t_final)
        keep = [v for k, v in enumerate(inner) if k == 0 or v - inner[k - 1] > 1e-6 * tf]
        values = [v for v in keep if 1e-6 * tf < v < tf * (1 - 1e-6)]
    else:
        values = switch_times_of(sol)
    return ", ".join(f"{v:.9g}" for v in values)


def time_window(
    ocp: OCP,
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
    name, opts = _resolve_options(method, nodes, {"symbolic": WINDOW_SYMBOLIC, **options})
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
        searches["min"].append(search_record(f"T={T0:.6g}", sol))
        if not n_spread and sol.verified:
            break
    for k in range(n_random):
        T0 = (spread + own)[k % len(spread + own)]
        guess = perturbed_guess(ocp.replace(t_final=T0), rng)
        prob = time_extremal_ocp(ocp, "min", bounds, t_final_guess=T0)
        sol = methods.solve(prob, method=name, guess=guess, **opts)
        mins.append(sol)
        searches["min"].append(search_record(f"random-{k + 1} T={T0:.6g}", sol))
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
        searches["min"].append(search_record(f"{exact_method} adaptive from T={shortest.t_final:.6g}", ex))
        statuses["min"]["exact"] = _check(ex)["message"] if ex.success else f"not converged: {ex.status}"
        if ex.verified and (T_min is None or ex.t_final <= T_min * (1 + 1e-9)):
            sol_min, T_min = ex, float(ex.t_final)
            statuses["min"].update(_check(ex), source="minimum time", attempts=len(mins) + 1)
        # Where free knots do not verify (an arc off both bounds: its control chatters
        # between nodes), the minimum time on the arcs the converged flights show, one
        # phase of free duration per arc (:mod:`.arcs`): from the shortest flight of the
        # search (its arcs clean on 16 segments), adaptive meshes included where fixed ones
        # do not verify; then from the exact solve's (its chattering arcs), fixed only.
        if not ex.verified:
            for src, adaptive in [(shortest, ARC_ADAPTIVE_OPTIONS)] + ([(ex, None)] if ex.success else []):
                found = solve_on_arcs(ocp, "min", src, T_cap, adaptive=adaptive, symbolic=opts["symbolic"])
                if found is None:
                    continue
                arc_sol, structure = found
                searches["min"].append(search_record(f"{ARC_METHOD} on arcs {structure.text()}", arc_sol))
                if arc_sol.verified:
                    if T_min is None or arc_sol.t_final <= T_min * (1 + 1e-9):
                        sol_min, T_min = arc_sol, float(arc_sol.t_final)
                        statuses["min"].update(
                            _check(arc_sol), source="minimum time", arcs=structure.text(), attempts=len(mins) + 2
                        )
                    break
    # A converged but unverified minimum-time solution shorter than every verified one
    # (bang-bang controls between fixed nodes): a verified energy-optimal solve just
    # above its time proves that flight time feasible.
    conv = [s for s in mins if s.success and not s.verified]
    if conv:
        cand = min(conv, key=lambda s: s.t_final)
        if _better(cand.t_final, T_min):
            found = confirm_extreme(
                ocp,
                cand,
                "min",
                lambda T: T <= T_cap and _better(T, T_min),
                name,
                opts,
                exact_method,
                exact_opts,
                searches["min"],
            )
            if found is not None:
                T_min, sol_min = found
                statuses["min"].update(_check(sol_min), source="energy", candidate_t_final=float(cand.t_final))
    if sol_min is not None and sol_min.verified:
        statuses["min"]["switch_times"] = _switches(sol_min)

    # Maximum time: from the shortest converged flight (verified or not), then, in the
    # global search and when the minimum-time search converged at all, from the
    # straight line at T_cap, unless the first start reached the cap already. (A
    # converged flight at the cap is proved or disproved by the cap check below.)
    first = min((s for s in mins if s.success), key=lambda s: s.t_final, default=None)
    maxs = [solve_time_extremal(ocp, "max", bounds, name, start=first, **opts)]
    searches["max"].append(search_record("shortest flight", maxs[0]))
    if n_spread and first is not None and not (maxs[0].success and maxs[0].t_final >= T_cap * (1 - 1e-6)):
        maxs.append(solve_time_extremal(ocp.replace(t_final=T_cap), "max", bounds, name, **opts))
        searches["max"].append(search_record(f"T={T_cap:.6g}", maxs[-1]))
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
    # The exact maximum time, on the arcs of the longest converged flight below the cap
    # (:mod:`.arcs`; on the fixed mesh its bang-bang controls overshoot the bound between
    # nodes, and a single mesh with free knots misses the landing where an arc lies off
    # both bounds): verified, longer than every verified flight and within the cap (the
    # phases' durations are bounded one by one), it is T_max.
    below = [s for s in maxs if s.success and s.t_final < T_cap * (1 - 1e-6)]
    longest = max(below, key=lambda s: s.t_final, default=None)
    if exact_opts is not None and longest is not None and not capped:
        found = solve_on_arcs(
            ocp, "max", longest, T_cap, adaptive=ARC_ADAPTIVE_MAX_OPTIONS, prefer="fewer", symbolic=opts["symbolic"]
        )
        if found is not None:
            arc_sol, structure = found
            searches["max"].append(search_record(f"{ARC_METHOD} on arcs {structure.text()}", arc_sol))
            if arc_sol.verified and (T_max is None or arc_sol.t_final > T_max) and arc_sol.t_final <= T_cap:
                T_max, solutions["max"] = float(arc_sol.t_final), arc_sol
                statuses["max"].update(
                    _check(arc_sol),
                    source="maximum time",
                    arcs=structure.text(),
                    switch_times=_switches(arc_sol),
                    attempts=len(maxs) + 1,
                )
    # As for the minimum: a converged, unverified maximum-time solution longer than every
    # verified one (its bang-bang controls overshoot the bound between fixed nodes, so
    # the re-integration misses the landing posture) is confirmed by a verified
    # energy-optimal solve just below its time, a lower bound on the longest flight.
    conv = [s for s in maxs if s.success and not s.verified and s.t_final < T_cap * (1 - 1e-6)]
    cand = max(conv, key=lambda s: s.t_final, default=None)
    tried = []
    if cand is not None and (T_max is None or cand.t_final > T_max):
        found = confirm_extreme(
            ocp,
            cand,
            "max",
            lambda T: (T_max is None or T > T_max) and (T_min is None or T >= T_min),
            name,
            opts,
            exact_method,
            exact_opts,
            searches["max"],
            tried,
        )
        if found is not None:
            T_max, solutions["max"] = found
            capped = False
            statuses["max"].update(
                _check(solutions["max"]),
                source="energy",
                candidate_t_final=float(cand.t_final),
                switch_times=_switches(solutions["max"]),
            )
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
        searches["max"].append(search_record(f"energy at T={T_cap:.6g}", cap))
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
