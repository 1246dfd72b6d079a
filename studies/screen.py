"""Screening a sweep's infeasible cases by the min-max control bound (issue 15, item 5).

At a finite control bound most cases of the paper's P0 sweep are infeasible, and IPOPT
needs 40-110 iterations to say so from any start, so continuation saves little there.
The cheaper evidence is the min-max bound ``s*`` (:func:`studies.feasibility.min_max_control_ocp`):
the smallest common bound ``|u_i| <= s`` the case's dynamics and boundary values admit
at its flight time. A group with ``screen = "min_control_bound"`` solves ``s*`` first;
when ``s* > u_max (1 + margin)`` the case is recorded as infeasible with ``s*`` as its
evidence, and the energy solve runs only otherwise (:class:`BoundScreen`).

Notes
-----
Which NLP. The screen solves the min-max problem on the energy solve's own first mesh:
the case's method, nodes and segments on a fixed mesh, with the control bounded between
nodes exactly where the energy solve's first mesh bounds it (an adaptive mesh does:
``control_bounds_between``). An adaptive energy solve that is infeasible stops on that
first mesh ("the NLP failed on mesh iteration 0"), so its verdict is a verdict on that
NLP. With ``u = s v`` and ``v`` in the same box at the same points, the energy NLP at
``u_max`` is feasible exactly when the discrete min-max optimum is at most ``u_max``:
the screen and the energy solve judge the same feasible set, and ``s*`` carries no
discretisation error relative to the verdict it replaces (against the continuous
problem both have the mesh's error alike).

Local optima, and the neighbour rule. ``s*`` is IPOPT's local optimum of a
nonconvex problem, and it can lie well above the global one: on the fig6 grid at
``u_max = 6`` (``lgl``, 4 x 10 nodes, bounds between nodes) two feasible cases have
``s* = 8.47`` (T = 0.5 s, P0 = 0.07) and ``6.81`` rad/s (T = 1 s, P0 = 0.02), 41 % and
13 % above their ``u_max``, both next to a feasible case. No margin tells those apart
from infeasible cases (``s* = 8.49`` and ``8.76`` next to them are infeasible), so the
screen does not decide a case next to a verified one: the case after a verified one
is not screened (:meth:`BoundScreen.record`), and the runner's backward pass solves a
screened case whose right neighbour verified from that neighbour
(:func:`studies.chain.run_chain`). The screen decides the inside of infeasible
stretches only; on the fig6 grid its verdicts are then the energy solves' on all 82
cases at ``u_max = 6`` (benchmarks/README.md).

Why a margin, and why 5 %. On the verdict's own mesh ``s*`` has no discretisation
error relative to the verdict, and IPOPT's tolerance on it is 1e-8 (``tol``).
The margin makes ``s*`` evidence for the continuous problem too: between 4 x 10 and
16 x 10 nodes ``s*`` moved by at most 1 % on the same branch of the fig6 grid (P0 =
-0.2 to 0.2 in steps of 0.04, T = 0.5 s; without bounds between nodes; two of the 11
values changed branch, by 6 and 19 %, which no margin covers), so
:data:`SCREEN_MARGIN` = 0.05 is five times that.

Which start. The min-max problem starts from the case's energy optimum without
control bounds (:func:`studies.feasibility.solve_min_max`'s default), that smooth
problem continued along the chain from the neighbour's own (one NLP each, built once
a chain). Continuing the min-max problem itself from the neighbour's ``s*`` was
measured and rejected: it stays on the branch it started on, and on the fig6 grid
with bounds between nodes took 2067 IPOPT iterations for the 41 cases at T = 0.5 s
against 1298, and reached ``s* = 6.41`` at P0 = 0.08 (a feasible case; from the
unbounded optimum: 3.49).

A screened case skips the energy solve and the group's ``multistart`` starts: the
screen decides it. The screen applies to ``solve`` cases with a finite control bound
solved by a direct method; elsewhere the verdict column says why it did not.
"""

from __future__ import annotations

import math
import time

import numpy as np

__all__ = ["SCREENS", "SCREEN_MARGIN", "SCREENED_STATUS", "BoundScreen", "screen_options"]

#: The values of a group's ``screen`` key (besides leaving it out).
SCREENS = ("min_control_bound",)
#: Relative margin above ``u_max`` that ``s*`` must exceed to decide "infeasible" (module Notes).
SCREEN_MARGIN = 0.05
#: The ``status`` of a case the screen decided.
SCREENED_STATUS = "screened infeasible"


def screen_options(options: dict) -> dict:
    """The method options of the screen's min-max solve: the energy solve's first mesh.

    The mesh-steering options are dropped (a fixed mesh of the same nodes and segments)
    and the control is bounded between nodes where the energy solve's first mesh bounds
    it; verification is off (the evidence is the converged bound, module Notes).
    """
    from methods.options import MESH_STEERING

    opts = {k: v for k, v in options.items() if k not in MESH_STEERING}
    if options.get("mesh") == "adaptive" and options.get("control_bounds_between") is None:
        opts["control_bounds_between"] = True
    opts["verify"] = False
    return opts


class BoundScreen:
    """The min-max screen of one chain: it keeps the last energy optimum without
    control bounds, the next case's start.

    Parameters
    ----------
    method : str
        A registered method (the case's).
    margin : float
        Relative margin, default :data:`SCREEN_MARGIN`.
    """

    def __init__(self, method: str, margin: float = SCREEN_MARGIN):
        self.method = method
        self.margin = float(margin)
        self._free = None
        self._after_verified = False

    def record(self, verified: bool) -> None:
        """The verdict of the case just decided: the next case is not screened after a
        verified one (module Notes, the neighbour rule)."""
        self._after_verified = bool(verified)

    def check(self, ocp, options: dict) -> dict:
        """Screen one case.

        Parameters
        ----------
        ocp : methods.OCP
            The case's energy-optimal problem.
        options : dict
            The case's method options (:func:`screen_options` derives the screen's).

        Returns
        -------
        dict
            Row columns: ``screen_verdict`` (``"infeasible"``: ``s*`` above the margin,
            the energy solve is skipped; ``"solve"``: not decided, the energy solve runs;
            ``"not converged"``: the min-max solve failed, the energy solve runs;
            ``"not screened"``: the chain's previous case verified, the energy solve runs;
            ``"not applicable"`` with the reason in ``screen_message``), ``screen_bound``
            (``s*``, rad/s, NaN when unknown), ``screen_margin``, ``screen_time_s``
            (wall, s) and ``screen_iterations`` (IPOPT's, both solves).
        """
        from methods import DirectMethod, get_method

        from .feasibility import solve_min_max

        row = {
            "screen_bound": math.nan,
            "screen_margin": self.margin,
            "screen_time_s": 0.0,
            "screen_iterations": 0,
            "screen_message": "",
        }
        u_hi = None if ocp.u_bounds is None else np.abs(np.concatenate([np.ravel(b) for b in ocp.u_bounds]))
        if not issubclass(get_method(self.method), DirectMethod):
            return {**row, "screen_verdict": "not applicable", "screen_message": "not a direct method"}
        if u_hi is None or not np.all(np.isfinite(u_hi)) or np.ptp(u_hi) > 0:
            return {**row, "screen_verdict": "not applicable", "screen_message": "no finite common control bound"}
        if self._after_verified:
            return {
                **row,
                "screen_verdict": "not screened",
                "screen_message": "the previous case of the chain verified (neighbour rule)",
            }
        import methods

        t0 = time.perf_counter()
        opts = screen_options(options)
        free = methods.solve(ocp.replace(u_bounds=None), method=self.method, guess=self._free, **opts)
        if free.success:
            self._free = free
        sol = solve_min_max(ocp, self.method, start=free, **opts)
        u_max = float(u_hi[0])
        row.update(
            screen_time_s=time.perf_counter() - t0,
            screen_iterations=int((free.stats.get("iterations") or 0) + (sol.stats.get("iterations") or 0)),
        )
        if not sol.success:
            return {**row, "screen_verdict": "not converged", "screen_message": str(sol.status)}
        s = float(sol.cost)
        infeasible = s > u_max * (1.0 + self.margin)
        text = (
            f"min-max bound s* = {s:.6g} rad/s {'>' if infeasible else '<='} u_max (1 + {self.margin:g}) = "
            f"{u_max * (1 + self.margin):.6g} rad/s"
        )
        return {
            **row,
            "screen_bound": s,
            "screen_verdict": "infeasible" if infeasible else "solve",
            "screen_message": text,
        }
