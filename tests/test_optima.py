"""The rules that compare costs (studies.optima): whether two are the same optimum, for the
sweeps' count of distinct optima and the control-bound search, and whether one is lower."""

from studies.optima import DISTINCT_REL, same_optimum
from studies.case import distinct_optima


def test_same_optimum_is_relative_above_1_and_absolute_below():
    assert same_optimum(100.0 * (1 + 0.9 * DISTINCT_REL), 100.0)
    assert not same_optimum(100.0 * (1 + 1.1 * DISTINCT_REL), 100.0)
    assert same_optimum(0.9 * DISTINCT_REL, 0.0)  # the absolute floor below a cost of 1
    assert not same_optimum(1.1 * DISTINCT_REL, 0.0)
    assert same_optimum(-3.0, -3.0 * (1 + 0.5 * DISTINCT_REL))


def test_distinct_optima_counts_with_the_same_rule():
    costs = [1.0, 1.0 + 0.5 * DISTINCT_REL, 2.0, 2.0 * (1 + 2 * DISTINCT_REL)]
    assert distinct_optima(costs) == 3
    assert distinct_optima(costs, rel=1e-3) == 2


def test_lower_optimum_takes_a_real_improvement_and_keeps_a_tie():
    from studies.feasibility.window import _better
    from studies.optima import LOWER_REL, lower_optimum

    assert lower_optimum(100.0 * (1 - 1.1 * LOWER_REL), 100.0)
    assert not lower_optimum(100.0 * (1 - 0.9 * LOWER_REL), 100.0)  # a tie keeps the earlier optimum
    assert not lower_optimum(100.0, 100.0) and not lower_optimum(101.0, 100.0)
    assert lower_optimum(-1.0 - 2 * LOWER_REL, -1.0)  # relative to |b| for a negative cost too
    # The window's shortest flight uses the same rule; any flight beats none.
    assert _better(0.5, None) and _better(0.5, 0.6) and not _better(0.6 * (1 - 0.5 * LOWER_REL), 0.6)
