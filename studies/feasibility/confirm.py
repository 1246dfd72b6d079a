"""The confirmation of an unverified time extreme by a verified energy-optimal flight just inside it.

Where a minimum or maximum time converges but does not verify, :func:`confirm_extreme`
solves the energy-optimal problem at a fixed flight time a small step inside the extreme,
first on the exact method's adaptive mesh and then on the analysis's own method; the
first verified flight proves that flight time feasible (an upper bound on the shortest
flight, a lower bound on the longest). Used by :func:`.window.time_window` and, for its
options, by :func:`.bound.control_bound`.
"""

from __future__ import annotations

import methods

from .search import _check, _energy_options

__all__ = ["CONFIRM_MARGINS", "FALLBACK_MARGINS", "confirm_options", "confirm_extreme", "search_record"]

#: Relative steps above a converged, unverified minimum time (below a maximum time) at
#: which an energy-optimal solve on the exact method's adaptive mesh is tried as the proof
#: of a feasible flight time, smallest first (the first verified one is kept). From
#: 1e-6, so that a confirmed extreme lies within 1e-6 of the converged one where the
#: flight so close to it verifies (fig5, 2026-12-25, before the arcs of :mod:`.arcs`:
#: at P0 = 0.01, 0 and -0.01 on the first step, 0.75-2 s a solve on LGR, against 5-19 s
#: on LGL's placed breaks, benchmarks/confirm.py).
CONFIRM_MARGINS = (1e-6, 1e-5, 1e-4, 1e-3, 1e-2)
#: The steps of the fallback confirmation on the analysis's own method (adaptive mesh,
#: placed breaks: :func:`.search._energy_options`), tried only where no step of
#: :data:`CONFIRM_MARGINS` verified on the exact method, or without one.
FALLBACK_MARGINS = (1e-3, 1e-2)


def confirm_options(exact_opts: dict, opts: dict) -> dict:
    """The options of an energy-optimal solve on the exact method's adaptive mesh that
    confirms a flight (:func:`time_window`, :func:`.bound.control_bound`): ``exact_opts``
    from the analysis's start mesh where the analysis's method is segmented (from 16 x 10
    nodes LGR confirms fig5's flights in one to three solves)."""
    return {**exact_opts, **({k: opts[k] for k in ("nodes", "segments")} if "segments" in opts else {})}


def search_record(label, sol) -> dict:
    """One start's outcome, for ``FlightTimeWindow.searches``."""
    return {"start": label, **_check(sol)}


def confirm_extreme(ocp, cand, sense, beats, name, opts, exact_method, exact_opts, searches, tried=None):
    """A verified energy-optimal flight just inside the unverified extreme ``cand``.

    Tries ``T = t_f (1 + m)`` for ``sense == "min"`` (``1 - m`` for ``"max"``) over
    :data:`CONFIRM_MARGINS` on ``exact_method``'s adaptive mesh, then, where none
    verified, over :data:`FALLBACK_MARGINS` on the analysis's own method; in each list
    the steps grow, so the first ``T`` that ``beats(T)`` rejects ends it. Every solve is
    appended to ``searches`` (and its message to ``tried``).

    Returns
    -------
    (float, Solution) or None
        The confirmed flight time, s, and its verified solution.
    """
    sign = 1.0 if sense == "min" else -1.0
    plans = []
    if exact_opts is not None:
        plans.append((CONFIRM_MARGINS, exact_method, confirm_options(exact_opts, opts)))
    plans.append((FALLBACK_MARGINS, name, _energy_options(name, opts)))
    for margins, method, options in plans:
        for m in margins:
            T = cand.t_final * (1 + sign * m)
            if not beats(T):
                break
            e = methods.solve(ocp.replace(t_final=T), method=method, guess=cand, **options)
            searches.append(search_record(f"{method} energy at T={T:.9g}", e))
            if tried is not None:
                tried.append(f"the {method} energy solve at T = {T:.9g} s: {_check(e)['message']}")
            if e.verified:
                return float(T), e
    return None
