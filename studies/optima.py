"""When two local optima are the same: one relative tolerance for every search that compares costs.

A local solver started from several guesses reaches several local optima, some of them
the same one to the solver's tolerance. The sweeps count the different verified optima
of a case's starts (:func:`studies.runner.distinct_optima`) and the control-bound search
skips a start whose energy optimum an earlier start reached
(:func:`studies.feasibility.control_bound`); both decide with :func:`same_optimum`.
"""

from __future__ import annotations

__all__ = ["DISTINCT_REL", "same_optimum"]

#: Two optima are the same when their costs agree to this (relative; with an absolute
#: floor of the same size below a cost of 1).
DISTINCT_REL = 1e-5


def same_optimum(a: float, b: float, rel: float = DISTINCT_REL) -> bool:
    """Cost ``a`` is the same optimum as cost ``b``: ``|a - b| <= rel max(1, |b|)``.

    ``b`` is the reference (an optimum found earlier): its size scales the tolerance,
    with an absolute floor of ``rel`` below a cost of 1.
    """
    return abs(a - b) <= rel * max(1.0, abs(b))
