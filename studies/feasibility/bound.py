"""The search for the smallest common control bound at which an OCP is feasible.

:func:`control_bound` solves the min-max problem (:func:`.transforms.min_max_control_ocp`)
from the energy optima of several starts and brackets its optimum with energy-optimal
solves just above and just below it; :class:`MinControlBound` is its result.
"""

from __future__ import annotations

import dataclasses
import numbers
import time
from typing import Any

import numpy as np

import methods
from methods import OCP, Solution

from ..optima import same_optimum
from ..starts import perturbed_guess
from .search import (
    _best,
    _check,
    _energy_options,
    _flat,
    _multistart_count,
    _num,
    _resolve_options,
    _search_count,
    _seed,
)
from .transforms import FORMULATIONS, _vectorised, solve_min_max
from .confirm import confirm_options
from .window import EXACT_METHOD, exact_options

__all__ = ["MinControlBound", "control_bound", "DEFAULT_MARGIN", "GLOBAL_BOUND_STARTS", "MAX_DESCENTS"]

#: Relative distance of the energy-problem checks from the bound (1 %).
DEFAULT_MARGIN = 1e-2
#: Perturbed starts of the bound's global search (``global_search=True``).
GLOBAL_BOUND_STARTS = 2
#: Times a bound is lowered, at most, because a flight verifies just below it (the
#: min-max problem re-solved from that flight, :func:`control_bound`).
MAX_DESCENTS = 3


@dataclasses.dataclass(frozen=True, eq=False)
class MinControlBound:
    """The smallest control bound at which a fixed-time flight is feasible.

    Attributes
    ----------
    u_max : float or None
        ``s*`` in rad/s: the optimum of the min-max problem, or None when the solve did
        not converge.
    success : bool
        The min-max solve converged and its solution verified, or the bound is
        bracketed: the energy problem verifies just above it and fails just below
        (:attr:`bracketed`; the energy solves run on adaptive meshes).
    solution : methods.Solution or None
        The min-max solution (states ``[th1, th12, th23, s]``; with ``formulation``
        ``"scaled"`` its controls are ``v = u / s``, see :meth:`control_at`).
    evidence : dict
        ``"margin"`` (relative), and ``"above"`` / ``"below"``: the energy-optimal problem
        (``hopmodel.flight_ocp``) at ``u_max * (1 + margin)`` (expected feasible) and
        ``u_max * (1 - margin)`` (expected infeasible), each a dict with ``u_max``
        (rad/s), ``method`` (the method that decided it: above, the exact method's
        adaptive mesh, :data:`.window.EXACT_METHOD`, unless only the analysis's own
        verified), ``success``, ``verified``, ``status``, ``message``, ``cost``
        (rad^2/s) and ``solution``. Both None when ``u_max`` is None.
    status : str
        The min-max solve's solver status.
    message : str
        Its verification message (``"ok"`` or what failed), and whether the bracket
        stands in for it.
    method : str
    options : dict
        The method options used (defaults filled in).
    formulation : str
        ``"scaled"`` or ``"path"`` (:func:`min_max_control_ocp`).
    control_overshoot : float or None
        Largest excursion of the control interpolant beyond ``u_max`` between nodes,
        rad/s (reported, not gated, as for any control bound).
    time_s : float
        Wall time of the whole analysis, s.
    searches : list of dict
        One a start of the min-max problem, in order: ``start`` (its label), and
        ``success``, ``verified``, ``status``, ``message``, ``cost`` (the bound, rad/s),
        ``t_final`` of its solve, or ``skipped`` with the reason (an energy optimum
        that did not converge or was reached by an earlier start).
    """

    u_max: float | None
    success: bool
    solution: Solution | None
    evidence: dict
    status: str
    message: str
    method: str
    options: dict
    formulation: str
    control_overshoot: float | None
    time_s: float
    searches: list = dataclasses.field(default_factory=list)

    @property
    def bracketed(self) -> bool:
        """The energy problem verifies just above the bound and fails just below it."""
        above, below = self.evidence.get("above"), self.evidence.get("below")
        return bool(above and below and above["verified"] and not below["success"])

    def control_at(self, t: float | np.ndarray) -> np.ndarray:
        """The min-max control ``u(t)`` in rad/s (``s v(t)`` for ``"scaled"``)."""
        if self.solution is None:
            raise ValueError("no solution: the min-max solve failed")
        u = self.solution.control_at(t)
        return u * self.solution.x[0, -1] if self.formulation == "scaled" else u

    def as_dict(self) -> dict:
        """One row of a results table: floats, None, bools and strings only."""
        d = {
            "u_max": self.u_max,
            "success": self.success,
            "bracketed": self.bracketed,
            "status": self.status,
            "message": self.message,
            "method": self.method,
            "nodes": self.options.get("nodes"),
            "segments": self.options.get("segments"),
            "formulation": self.formulation,
            "control_overshoot": self.control_overshoot,
            "margin": self.evidence.get("margin"),
            "time_s": self.time_s,
        }
        if self.solution is not None:
            st = self.solution.stats
            d.update(
                iterations=st.get("iterations"),
                solve_time_s=st.get("solve_time_s"),
                build_time_s=st.get("build_time_s"),
            )
        for side in ("above", "below"):
            e = self.evidence.get(side)
            d.update(_flat(f"{side}", e) if e else {f"{side}_u_max": None, f"{side}_verified": None})
        return d


def control_bound(
    ocp: OCP,
    method: str = "lgl",
    nodes: int | None = None,
    margin: float = DEFAULT_MARGIN,
    formulation: str = "scaled",
    global_search: bool | int = True,
    multistart: int = 0,
    seed: int = 0,
    **options: Any,
) -> MinControlBound:
    """The smallest common bound ``|u_i| <= s`` for which ``ocp``'s constraints are feasible.

    The generic analysis behind :func:`min_control_bound` (which documents the
    parameters and the search); ``ocp`` is any :class:`methods.OCP` with a running
    cost, whose own control bounds are ignored. The evidence solves ``ocp`` with
    ``|u_i| <= s* (1 +- margin)``.

    Raises
    ------
    ValueError
        Before any solve: ``ocp`` not an OCP, ``nodes`` not an integer >= 2, ``margin``
        outside (0, 0.5), ``global_search``, ``multistart`` or ``seed`` not as
        documented, an unknown method, formulation or option.
    """
    t_start = time.perf_counter()
    if not isinstance(ocp, OCP):
        raise ValueError(f"`ocp` must be a methods.OCP, got {type(ocp).__name__}")
    if isinstance(margin, bool) or not isinstance(margin, numbers.Real) or not 0 < margin < 0.5:
        raise ValueError(f"`margin` must be a number in (0, 0.5), got {margin!r}")
    if formulation not in FORMULATIONS:
        raise ValueError(f"`formulation` must be one of {list(FORMULATIONS)}, got {formulation!r}")
    n_random = _search_count(global_search, GLOBAL_BOUND_STARTS) + _multistart_count(multistart)
    rng = np.random.default_rng(_seed(seed))
    name, opts = _resolve_options(method, nodes, options)

    # The local search starts the min-max problem from the energy optimum without
    # control bounds; the global search also from the energy optima reached from
    # perturbed starts (other windings of the joints), each distinct one once.
    free = ocp.replace(u_bounds=None)
    starts = [methods.solve(free, method=name, **opts)]
    for _ in range(n_random):
        starts.append(methods.solve(free, method=name, guess=perturbed_guess(free, rng), **opts))
    seen, candidates, searches = [], [], []
    for k, start in enumerate(starts):
        label = "energy optimum" if k == 0 else f"random-{k}"
        if k and (not start.success or any(same_optimum(start.cost, c) for c in seen)):
            searches.append(
                {
                    "start": label,
                    "skipped": "start did not converge"
                    if not start.success
                    else "same energy optimum as an earlier start",
                }
            )
            continue
        seen.append(float(start.cost))
        mm = solve_min_max(ocp, name, formulation, start=start, **opts)
        candidates.append(mm)
        searches.append({"start": label, **_check(mm)})
    sol = _best(candidates, key=lambda s: s.cost) or candidates[0]
    u_max = _num(sol.cost) if sol.success else None
    evidence: dict[str, Any] = {"margin": float(margin), "above": None, "below": None}
    descents = 0
    while u_max is not None:
        # With multistart, the infeasible side is also started from the search's other
        # min-max solutions and perturbed starts (each a slow solve near the limit).
        others = [c for c in candidates if c is not sol and c.success] if multistart else []
        evidence = _bracket(
            ocp, name, opts, sol, u_max, margin, formulation, others, rng, _multistart_count(multistart)
        )
        below = evidence["below"]
        if not below["verified"] or descents >= MAX_DESCENTS:
            break
        # A flight verifies below the bound: the min-max problem from it is lower.
        lower = solve_min_max(ocp, name, formulation, start=below["solution"], **opts)
        searches.append({"start": f"verified flight at {below['u_max']:.6g}", **_check(lower)})
        descents += 1
        if not (lower.success and lower.cost < u_max):
            break  # the bound stays above a verified flight: not bracketed, and said so below
        candidates.append(lower)
        sol, u_max = lower, _num(lower.cost)
    v = sol.verification
    overshoot = None
    if v is not None and u_max is not None:
        overshoot = float(v.control_overshoot * u_max if formulation == "scaled" else v.path_violation)
    message = v.message if v is not None else "not verified"
    above, below = evidence["above"], evidence["below"]
    bracketed = bool(above and below and above["verified"] and not below["success"])
    lower_flight = bool(below and below["verified"])
    if lower_flight:
        message = (
            f"a flight verifies at {below['u_max']:.6g} rad/s, below the bound ({below['start']}); "
            f"the min-max search from it did not lower the bound"
        )
    elif bracketed and not sol.verified:
        # The min-max control is bang-bang with singular arcs, which a fixed mesh
        # does not re-integrate to the tolerance; the verified energy solve just above
        # and the failure just below are the evidence then.
        message = f"bracketed by the energy solves (the min-max solution itself {message})"
    return MinControlBound(
        u_max=u_max,
        success=bool((sol.verified or bracketed) and not lower_flight),
        solution=sol,
        evidence=evidence,
        status=str(sol.status),
        message=message,
        method=name,
        options=opts,
        formulation=formulation,
        control_overshoot=overshoot,
        time_s=time.perf_counter() - t_start,
        searches=searches,
    )


def _bracket(ocp, name, opts, sol, u_max, margin, formulation, others, rng, n_random) -> dict:
    """The energy solves that bracket the bound ``u_max`` of the min-max solution ``sol``.

    Above, at ``u_max (1 + margin)``, from the min-max trajectory (expected feasible);
    below, at ``u_max (1 - margin)``, from the min-max trajectory, then from each other
    converged min-max solution ``others`` (other windings) and ``n_random`` perturbed
    starts, until one converges (expected: none does; IPOPT's infeasibility is local,
    so each start that fails is evidence, none a proof). Each side is a dict with
    ``u_max`` (rad/s), ``start`` (the label of the start that decided it: the first that
    converged, else the last), ``starts`` (how many were tried), the :func:`_check`
    record and ``solution``.
    """
    n = ocp.n_u
    bounded = {}

    def from_min_max(mm, b):
        xs, us = _vectorised(mm.state_at, ocp.n_x + 1), _vectorised(mm.control_at, n)
        s = mm.x[0, -1]
        phys = (lambda t: us(t) * s) if formulation == "scaled" else us
        guess = {"x": lambda t: xs(t)[:, :-1], "u": lambda t: np.clip(phys(t), -b, b)}
        if ocp.free_final_time:
            guess["t_final"] = mm.t_final
        return guess

    evidence: dict[str, Any] = {"margin": float(margin)}
    for side, factor in (("above", 1 + margin), ("below", 1 - margin)):
        b = u_max * factor
        bounded[side] = ocp.replace(u_bounds=([-b] * n, [b] * n))
        starts = [("min-max solution", lambda b=b: from_min_max(sol, b))]
        if side == "below":
            starts += [
                (f"min-max solution {k + 1} of the search", lambda m=m, b=b: from_min_max(m, b))
                for k, m in enumerate(others)
            ]
            starts += [(f"random-{k + 1}", lambda: perturbed_guess(bounded["below"], rng)) for k in range(n_random)]
        # Feasible above is proved by any verified flight: first on the exact method's
        # adaptive mesh (LGR, free knots: 0.5-1.5 s where LGL's placed breaks take 5-7 s
        # on seed-p0), then on the analysis's own. The infeasible side stays the
        # analysis's own evidence.
        plans = [(name, _energy_options(name, opts))]
        if side == "above":
            plans.insert(0, (EXACT_METHOD, confirm_options(exact_options(EXACT_METHOD, opts), opts)))
        for k, (label, make) in enumerate(starts):
            for method, options in plans:
                e_sol = methods.solve(bounded[side], method=method, guess=make(), **options)
                if e_sol.verified:
                    break
            evidence[side] = {
                "u_max": b,
                "start": label,
                "starts": k + 1,
                "method": method,
                **_check(e_sol),
                "solution": e_sol,
            }
            if e_sol.success:
                break
    return evidence
