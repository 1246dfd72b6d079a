"""A claim about the sign of a slope is judged from the optima's derivatives as well
(dJ_dP0, dJ_dT of methods.sensitivity), on synthetic rows: the sweep alone cannot tell a
curve that dips between its points."""

import numpy as np

from reports.paper import claims as C
from reports.paper import claims_cost
from tests.test_paper_claims import UNBOUNDED, _fig6, _fig7, _study, _verdict


def test_fig6_line_needs_rising_derivatives():
    p = np.linspace(0.0, 0.04, 5)
    rows = _fig6(p, 100 + 1000 * p)
    agree = _study({"fig6": [{**r, "dJ_dP0": 1000.0} for r in rows]})
    assert _verdict(claims_cost._judge_fig6_line, agree, UNBOUNDED) == C.REPRODUCED
    assert "dJ/dP0 ≥ 0 at 5 of 5 points" in claims_cost._judge_fig6_line(agree, UNBOUNDED)[0]
    # The same costs, but one optimum falls where it stands: the line claim fails.
    dip = _study({"fig6": [{**r, "dJ_dP0": -50.0 if i == 2 else 1000.0} for i, r in enumerate(rows)]})
    assert _verdict(claims_cost._judge_fig6_line, dip, UNBOUNDED) == C.NOT_REPRODUCED


def test_fig7_needs_falling_derivatives():
    T = np.array([0.1, 0.2, 0.5, 1.0, 2.0])
    rows = _fig7(T, 120 / T, float("inf"))
    agree = _study({"fig7": [{**r, "dJ_dT": -120 / r["T"] ** 2} for r in rows]})
    assert _verdict(claims_cost._judge_fig7, agree, UNBOUNDED) == C.REPRODUCED
    rising = _study({"fig7": [{**r, "dJ_dT": 1.0} for r in rows]})
    assert _verdict(claims_cost._judge_fig7, rising, UNBOUNDED) == C.NOT_REPRODUCED
