"""One rule decides whether two costs are the same optimum (studies.optima), for the
sweeps' count of distinct optima and the control-bound search alike."""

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
