"""Why a solve failed, in a few seconds: is the control bound the obstacle, what bound
would do, and which registered scenario is the nearest one known to be feasible."""

from __future__ import annotations

import dataclasses
import math

__all__ = ["Diagnosis", "diagnose", "QUICK_ANALYSIS"]

#: The quick analysis: the min-max problem on 8 segments of 8 LGL nodes, one start,
#: and its bracketing energy solves on the same fixed mesh (no adaptive refinement).
#: Measured on the seed: 13.47 rad/s in about 2 s, against the verified 13.456 rad/s
#: of the defaults (studies.feasibility); 4 segments give 13.50-13.52 rad/s.
QUICK_ANALYSIS = {"method": "lgl", "nodes": 8, "segments": 8, "mesh": "fixed", "global_search": False}

#: How far above the quick estimate a variant's bound must lie to be called feasible:
#: the estimate is not verified (measured within 0.5 % of the verified bound).
SAFETY = 0.05


@dataclasses.dataclass(frozen=True)
class Diagnosis:
    """What the quick analysis says about a scenario whose solve failed.

    Attributes
    ----------
    u_max : float
        The scenario's control bound, rad/s.
    min_control_bound : float or None
        The quick estimate of the smallest feasible bound, rad/s (not verified); None
        when the min-max solve did not converge either.
    bound_is_the_issue : bool
        The estimate exceeds ``u_max``: no control within the bound reaches the
        landing posture in the flight time, whatever the mesh.
    nearest_feasible : str or None
        The registered scenario (``hopmodel.paper_scenarios``) that differs from this
        one only in a bound at least ``(1 + SAFETY)`` times the estimate, the smallest
        such bound; a larger bound keeps every control of a smaller one feasible.
    nearest_u_max : float or None
        Its bound, rad/s.
    analysis : str
        How the estimate was made, for the message.
    time_s : float
        Wall time of the analysis, s.
    """

    u_max: float
    min_control_bound: float | None
    bound_is_the_issue: bool
    nearest_feasible: str | None
    nearest_u_max: float | None
    analysis: str
    time_s: float

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    def lines(self) -> list[str]:
        """The verdict for a terminal, one finding a line."""
        est = self.min_control_bound
        how = f"(quick estimate: {self.analysis}; studies.min_control_bound gives the verified figure)"
        if est is None:
            return [f"the quick analysis of the control bound did not converge either {how}"]
        if self.bound_is_the_issue:
            out = [
                f"INFEASIBLE at u_max = {self.u_max:g} rad/s: this flight needs u_max of about {est:.4g} rad/s {how}"
            ]
            if self.nearest_feasible:
                out.append(
                    f"nearest feasible variant: {self.nearest_feasible} (u_max = {self.nearest_u_max:g} "
                    f"rad/s), e.g. hopstudy solve {self.nearest_feasible}"
                )
            else:
                out.append(f"no registered scenario is known feasible; try --set u_max={math.ceil(est * 1.05)}")
            out.append(
                "or change the flight time: studies.flight_time_window(scenario) finds the feasible "
                "window at this bound"
            )
            return out
        return [
            f"the control bound is not the obstacle: about {est:.4g} rad/s suffices {how}; the solver "
            f"failed on this mesh (try more --nodes or --segments, or --mesh adaptive)"
        ]


def diagnose(scenario) -> Diagnosis | None:
    """Estimate the smallest feasible control bound of a scenario and name the
    nearest registered variant known to be feasible.

    Parameters
    ----------
    scenario : hopmodel.Scenario
        The scenario whose solve failed.

    Returns
    -------
    Diagnosis or None
        None for an unbounded control (``u_max`` infinite): the bound is no obstacle.
    """
    import time

    import hopmodel
    from studies import min_control_bound

    if not math.isfinite(scenario.u_max):
        return None
    t0 = time.perf_counter()
    res = min_control_bound(scenario, **QUICK_ANALYSIS)
    est = res.u_max
    issue = est is not None and est > scenario.u_max
    best = None
    if issue:
        mine = {k: v for k, v in scenario.as_dict().items() if k != "u_max"}
        for name in hopmodel.paper_scenarios():
            other = hopmodel.paper_scenario(name)
            same_but_bound = {k: v for k, v in other.as_dict().items() if k != "u_max"} == mine
            if same_but_bound and other.u_max >= est * (1 + SAFETY) and (best is None or other.u_max < best[1]):
                best = (name, other.u_max)
    q = QUICK_ANALYSIS
    analysis = f"min-max solve, {q['method']} on {q['segments']} x {q['nodes']} nodes, fixed mesh, one start"
    return Diagnosis(
        u_max=float(scenario.u_max),
        min_control_bound=est,
        bound_is_the_issue=issue,
        nearest_feasible=best[0] if best else None,
        nearest_u_max=best[1] if best else None,
        analysis=analysis,
        time_s=time.perf_counter() - t0,
    )
