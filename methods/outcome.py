"""How a solve ended, as data: :class:`Outcome`, mapped once from each solver's own status.

``Solution.status`` keeps the solver's text for people (IPOPT's return status,
``solve_bvp``'s message, SLSQP's); programs read ``Solution.outcome`` instead of
matching that text. The mapping is :func:`outcome_of`, the only place that reads it.
"""

from __future__ import annotations

import enum

__all__ = ["Outcome", "outcome_of", "IPOPT_OUTCOMES"]


class Outcome(str, enum.Enum):
    """How the solver ended (whether the answer verifies is ``Solution.verified``).

    Attributes
    ----------
    CONVERGED
        The solver met its tolerance: IPOPT ``Solve_Succeeded``, ``solve_bvp`` status
        0, SLSQP's success.
    ACCEPTABLE
        IPOPT stopped at its acceptable tolerances (``Solved_To_Acceptable_Level``).
    INFEASIBLE
        The solver declares the constraints infeasible (IPOPT
        ``Infeasible_Problem_Detected``): local evidence, not a proof.
    ITERATION_LIMIT
        Out of iterations (IPOPT ``Maximum_Iterations_Exceeded``, SLSQP's iteration
        limit) or of mesh nodes (``solve_bvp`` status 1).
    TIME_LIMIT
        IPOPT ``Maximum_CpuTime_Exceeded`` or ``Maximum_WallTime_Exceeded``.
    FAILED
        Anything else: a failed restoration, an error in the step computation, a
        number that is not finite, a singular Jacobian, a status no mapping knows.
    """

    CONVERGED = "converged"
    ACCEPTABLE = "acceptable"
    INFEASIBLE = "infeasible"
    ITERATION_LIMIT = "iteration-limit"
    TIME_LIMIT = "time-limit"
    FAILED = "failed"


#: IPOPT's return statuses (CasADi's ``stats()["return_status"]``) that are not a failure
#: of some other kind; every other one is :attr:`Outcome.FAILED`.
IPOPT_OUTCOMES = {
    "Solve_Succeeded": Outcome.CONVERGED,
    "Solved_To_Acceptable_Level": Outcome.ACCEPTABLE,
    "Infeasible_Problem_Detected": Outcome.INFEASIBLE,
    "Maximum_Iterations_Exceeded": Outcome.ITERATION_LIMIT,
    "Maximum_CpuTime_Exceeded": Outcome.TIME_LIMIT,
    "Maximum_WallTime_Exceeded": Outcome.TIME_LIMIT,
}

#: Texts of the other solvers that name an iteration limit (``solve_bvp``'s status 1,
#: SciPy's SLSQP exit mode 9).
_ITERATION_LIMIT_TEXTS = ("maximum number of mesh nodes", "iteration limit")


def outcome_of(status: str, success: bool | None = None) -> Outcome:
    """The :class:`Outcome` of a solver's ``status`` text.

    Parameters
    ----------
    status : str
        The solver's status (``Solution.status``, a record's ``status``); text after a
        ``;`` (an addition of hopstudy's, such as a final time outside its bounds) is
        not read.
    success : bool, optional
        Whether the solver reported success: decides a status no mapping names (a
        converged ``solve_bvp`` or SLSQP message); without it such a status is
        :attr:`Outcome.FAILED`.
    """
    head = str(status).split(";")[0].strip()
    if head in IPOPT_OUTCOMES:
        return IPOPT_OUTCOMES[head]
    if any(t in head.lower() for t in _ITERATION_LIMIT_TEXTS):
        return Outcome.ITERATION_LIMIT
    return Outcome.CONVERGED if success else Outcome.FAILED
