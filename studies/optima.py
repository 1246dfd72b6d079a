"""When two local optima are the same, and when one is lower: the rules every search that compares costs uses.

A local solver started from several guesses reaches several local optima, some of them
the same one to the solver's tolerance. The sweeps count the different verified optima
of a case's starts (:func:`studies.case.distinct_optima`) and the control-bound search
skips a start whose energy optimum an earlier start reached
(:func:`studies.feasibility.control_bound`); both decide with :func:`same_optimum`.
A start replaces the kept optimum only when it is lower by more than solver noise: a
sweep case's kept start (:func:`studies.case.run_case`), the best-optimum pass
(:mod:`studies.bestopt`) and the shortest flight of a window search
(:func:`studies.feasibility.time_window`) all decide with :func:`lower_optimum`.
"""

from __future__ import annotations

__all__ = ["DISTINCT_REL", "same_optimum", "LOWER_REL", "lower_optimum"]

#: Two optima are the same when their costs agree to this (relative; with an absolute
#: floor of the same size below a cost of 1).
DISTINCT_REL = 1e-5


def same_optimum(a: float, b: float, rel: float = DISTINCT_REL) -> bool:
    """Cost ``a`` is the same optimum as cost ``b``: ``|a - b| <= rel max(1, |b|)``.

    ``b`` is the reference (an optimum found earlier): its size scales the tolerance,
    with an absolute floor of ``rel`` below a cost of 1.
    """
    return abs(a - b) <= rel * max(1.0, abs(b))


#: One optimum is lower than another when below it by more than this (relative, no floor):
#: ten times finer than :data:`DISTINCT_REL`, since a tie must keep the earlier optimum
#: (its neighbours continue from it) while a real improvement of any size is taken.
LOWER_REL = 1e-6


def lower_optimum(a: float, b: float, rel: float = LOWER_REL) -> bool:
    """Cost ``a`` is lower than the reference cost ``b`` by more than ``rel |b|``."""
    return a < b - rel * abs(b)
