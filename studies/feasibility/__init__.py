"""Feasibility analysis: the smallest feasible control bound and the feasible flight times.

The paper's seed scenario (T = 0.5 s, P0 = 0.02 kg m^2/s, u_max = 6 rad/s) has no
solution under the model of ``model.md``. The model, bounds and tolerances are never
relaxed to make it pass (model.md); instead this package measures how far it is from
feasible, with two generic optimal control problems solved by any registered direct
method through :func:`methods.solve`:

- :func:`min_control_bound`: the smallest ``u_max`` for which the fixed-time flight is
  feasible, as a min-max problem (:func:`min_max_control_ocp`), confirmed by the
  energy-optimal problem just above (feasible) and just below (infeasible) it;
- :func:`flight_time_window`: the shortest and the longest feasible flight time at the
  scenario's ``u_max`` (free-final-time problems, :func:`time_extremal_ocp`).

Both transformations take any :class:`methods.OCP`, so they are tested on problems
with closed-form answers (``tests/test_feasibility.py``) before the hopper.

Its modules, bottom to top: :mod:`.transforms` (the generic transformations of an OCP
and their solves), :mod:`.search` (what the searches share: options, checks, records),
:mod:`.bound` and :mod:`.window` (the two searches on any OCP), :mod:`.hopper` (the two
analyses of a :class:`hopmodel.Scenario`); whether two optima are the same is
:func:`studies.optima.same_optimum`.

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

from ..optima import DISTINCT_REL
from .bound import DEFAULT_MARGIN, GLOBAL_BOUND_STARTS, MAX_DESCENTS, MinControlBound, control_bound
from .hopper import flight_time_window, min_control_bound
from .search import OTHER_DEFAULTS, SEGMENTED_DEFAULTS
from .transforms import FORMULATIONS, min_max_control_ocp, solve_min_max, solve_time_extremal, time_extremal_ocp
from .confirm import CONFIRM_MARGINS, FALLBACK_MARGINS
from .window import (
    DEFAULT_T_CAP,
    DEFAULT_T_LO,
    EXACT_METHOD,
    EXACT_OPTIONS,
    GLOBAL_TIME_STARTS,
    FlightTimeWindow,
    exact_options,
    start_times,
    time_window,
)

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
    "DEFAULT_T_CAP",
    "DEFAULT_T_LO",
    "GLOBAL_TIME_STARTS",
    "GLOBAL_BOUND_STARTS",
    "CONFIRM_MARGINS",
    "FALLBACK_MARGINS",
    "MAX_DESCENTS",
    "DISTINCT_REL",
    "start_times",
    "EXACT_METHOD",
    "EXACT_OPTIONS",
    "exact_options",
]
