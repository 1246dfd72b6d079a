"""The adaptive mesh loop (``mesh="adaptive"``) as a small state machine.

A refinement *rule* judges a solved mesh and proposes the next one; the loop in
:func:`refine_adaptively` only solves, asks the rule, verifies and records. Two rules:

- :class:`PhRule`, the pseudospectral ph rule (Patterson, Hager & Rao) with free knots
  (Ross & Fahroo's soft knots): every switch the solve shows (a control entering or
  leaving a bound, a bang-bang switch, a state or path constraint becoming active or
  inactive) gets a free knot, bracketed around its estimate, so that each arc is one
  smooth polynomial and the NLP places the junction to solver precision; where a
  segment's error estimate is above the target its degree rises or it splits.
- :class:`HRule`, the h rule of the local schemes (trapezoid, Hermite-Simpson): more
  intervals where the error per unit time is above the target, and a grid point at
  each switch.

Each pass of the loop ends in one of the :class:`MeshOutcome` values, whose message is
``MESSAGES[outcome]``; ``stats["mesh_history"]`` holds one :class:`MeshStep` per solve
(as a dict, so that it stores as JSON).
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import TYPE_CHECKING, Callable

import numpy as np

from .mesh import REFINE_MARGIN, Mesh, place_switches, refine, segment_errors, switch_residual
from .mesh_outcome import MeshOutcome, MeshStep, mesh_message
from .optimality import cost_shortfall
from .switches import constraint_switches, saturated_arcs, state_arcs, switch_times

if TYPE_CHECKING:
    from .solution import Solution

__all__ = ["Estimate", "PhRule", "HRule", "refine_adaptively", "switch_times_of"]


#: A free knot serves a switch when it lies within this fraction of its bracket's width
#: from the switch's estimate (estimates from a costate are accurate to a small fraction
#: of the node spacing; a knot the NLP left loose slides by much more).
SERVE_FRACTION = 0.25

#: Free-knot solves in a row that may leave a switch unserved (no free knot near it, or
#: one pressed against its bracket) before the rule places breaks at the switches by
#: hand instead, as for ``knots="fixed"``.
FREE_KNOT_ATTEMPTS = 3
#: Switches closer than this (a fraction of the final time) are one junction, served by
#: one knot (two controls leaving their bounds together, a control and a constraint).
SAME_SWITCH = 1e-6

#: Where a segment's estimate is this far below the target and another segment needs
#: a re-solve anyway, its degree falls (a neighbour's mesh may be larger than needed).
COARSEN_BELOW = 1e-3


@dataclasses.dataclass
class Estimate:
    """What a rule reads off one solve.

    Attributes
    ----------
    solved : Mesh
        The mesh as solved: free knots where the NLP put them.
    errors : ndarray
        Per segment, in the rule's measure.
    switches : list of float
        Switch times, s from the solve's start (``sol.t_initial``: 0, or a phase's start).
    residual : float
        :attr:`MeshStep.switch_residual`.
    sol : Solution
        The solve read.
    arcs : tuple
        The saturated control and state arcs it shows on ``solved``
        (:func:`methods.switches.saturated_arcs`, :func:`methods.switches.state_arcs`).
    cost_errors : ndarray, shape (segments, 2), or None
        Per segment, the cost the control loses to the optimal one, off its bounds and
        on a bound it should leave (:func:`methods.optimality.cost_shortfall` with
        ``split``), over ``max(1, |cost|)``; None where it cannot be estimated (path
        constraints, an active state bound) or the rule does not judge the cost.
    """

    solved: Mesh
    errors: np.ndarray
    switches: list
    residual: float
    sol: object = None
    arcs: tuple = ()
    cost_errors: np.ndarray | None = None

    @property
    def worst(self) -> float:
        return float(np.max(self.errors))

    @property
    def cost_error(self) -> float | None:
        """The relative cost error estimate of the whole solve (None: not estimated)."""
        return None if self.cost_errors is None else float(np.sum(self.cost_errors))

    @property
    def held_cost_error(self) -> float:
        """The part of :attr:`cost_error` on bounds the control should leave (0: none)."""
        return 0.0 if self.cost_errors is None else float(np.sum(self.cost_errors[:, 1]))


def solved_mesh(mesh: Mesh, sol: Solution) -> Mesh:
    """``mesh`` with its free knots moved to where the solve put them (brackets kept)."""
    if not mesh.free:
        return mesh
    breaks = list(mesh.breaks)
    for j, v in zip(mesh.free, sol.extras["knots"]):
        # Into its own bracket: IPOPT may end a variable up to its bound_relax_factor
        # beyond a bound, and a bracket can end at a neighbouring break (measured at
        # fig5's P0 = 0: a knot 1e-9 past its right neighbour, an invalid mesh).
        lo, hi = mesh.knots[j - 1]
        breaks[j] = min(max(float(v), lo), hi)
    # Each bracket, held within the solved neighbours (a neighbouring free knot may have
    # moved into it) and around the knot itself.
    knots = tuple(
        None if k is None else (min(max(k[0], breaks[j]), breaks[j + 1]), max(min(k[1], breaks[j + 2]), breaks[j + 1]))
        for j, k in enumerate(mesh.knots)
    )
    return Mesh(tuple(breaks), mesh.nodes, knots, mesh.bound_arcs, mesh.state_arcs)


class PhRule:
    """The pseudospectral ph rule with a free knot at every switch.

    Parameters
    ----------
    min_nodes, max_nodes : int
        Degree range of a segment (options ``mesh_min_nodes``, ``mesh_max_nodes``).
    integrator : str
        Re-integrator of the error estimate.
    own_costate : bool
        Locate switches with the method's own costate (LG, LGR).
    free_knots : bool
        Put free knots at the switches (else breaks are placed by hand, as the h rule
        does).
    cost_tol : float or None
        Option ``mesh_cost_tol``: with free knots and without an own costate (LGL, CGL),
        a mesh converges only when its relative cost error estimate
        (:attr:`Estimate.cost_error`) is at most this, and a segment whose share of it
        per unit of normalised time is above it is refined; None: the state errors
        alone decide.
    """

    order = None

    def __init__(
        self,
        *,
        min_nodes: int,
        max_nodes: int,
        integrator: str,
        own_costate: bool,
        free_knots: bool = True,
        cost_tol: float | None = None,
    ):
        self.min_nodes, self.max_nodes = min_nodes, max_nodes
        self.integrator, self.own_costate, self.free_knots = integrator, own_costate, free_knots
        self.cost_tol = cost_tol
        self._unserved = 0  # free-knot solves in a row that left a switch unserved

    def estimate(self, sol: Solution, mesh: Mesh) -> Estimate:
        solved = solved_mesh(mesh, sol)
        errors = segment_errors(sol, solved, self.integrator)
        # From the solve's start: a phase of a multi-phase problem starts at t_initial.
        t0 = sol.t_initial
        switches = sorted(ts - t0 for ts in switch_times(sol, own_costate=self.own_costate) + constraint_switches(sol))
        arcs = (saturated_arcs(sol, solved, self.own_costate), state_arcs(sol, solved)) if self.free_knots else ()
        residual = self._residual(solved, switches, sol.t_final - t0)
        cost_errors = None
        if self.judges_cost:
            lost = cost_shortfall(sol, solved.breaks, split=True)
            cost_errors = None if lost is None else lost / max(1.0, abs(float(sol.cost)))
        return Estimate(solved, self._scale(errors, solved), switches, residual, sol, arcs, cost_errors)

    def _scale(self, errors, mesh):
        return errors

    def _residual(self, mesh: Mesh, switches, tf: float) -> float:
        """0 when every switch sits in a free knot's bracket, away from its ends, one
        knot per switch (the NLP then places the knot on it); else how far the hard
        breaks are from them."""
        if not self.free_knots:
            return switch_residual(mesh, switches, tf)
        worst = 0.0
        for ts, k in zip(switches, self._serving_knots(mesh, switches, tf)):
            worst = max(worst, 0.0 if k is not None else switch_residual(Mesh(mesh.breaks, mesh.nodes), [ts], tf))
        # A knot pressed against its bracket wants to move beyond it.
        for j in mesh.free:
            lo, hi = mesh.knots[j - 1]
            room = hi - lo
            if min(mesh.breaks[j] - lo, hi - mesh.breaks[j]) < 1e-6 * room:
                worst = max(worst, math.inf)
        return worst

    @staticmethod
    def _serving_knots(mesh: Mesh, switches, tf: float) -> list:
        """Per switch (s), the free knot that serves it, or None. A knot serves a switch
        its bracket holds when the NLP put it within :data:`SERVE_FRACTION` of the
        bracket's width from it (a knot farther off slid away, loosely held), and it
        serves one switch only: a bracket that holds two switches holds two junctions,
        and its one knot, put between them, pins a single junction where the solve shows
        an arc (seed-umax15 from 4 x 10 with lg: verified but 2.4e-4 above the
        optimum), so it serves neither. Switches closer than :data:`SAME_SWITCH`
        (fraction of the final time) are one."""
        distinct = []
        for ts in sorted(switches):
            if not distinct or ts / tf - distinct[-1] > SAME_SWITCH:
                distinct.append(ts / tf)
        crowded = {j for j in mesh.free if sum(mesh.knots[j - 1][0] < d < mesh.knots[j - 1][1] for d in distinct) > 1}
        out, taken, last = [], set(crowded), None
        for ts in switches:
            s = ts / tf
            if last is not None and abs(s - last[0]) <= SAME_SWITCH:
                out.append(last[1])
                continue
            near = [
                (abs(mesh.breaks[j] - s), j)
                for j in mesh.free
                if j not in taken
                and mesh.knots[j - 1][0] < s < mesh.knots[j - 1][1]
                and abs(mesh.breaks[j] - s) <= SERVE_FRACTION * (mesh.knots[j - 1][1] - mesh.knots[j - 1][0])
            ]
            j = min(near)[1] if near else None
            if j is not None:
                taken.add(j)
            out.append(j)
            last = (s, j)
        return out

    @property
    def judges_cost(self) -> bool:
        """Whether this rule judges the cost as well as the states (``cost_tol``)."""
        # Only with free knots: a break placed by hand misses its junction by about the
        # node spacing, and the cost error that leaves is not the polynomials' to remove.
        # Only without an own costate: Gauss and Radau are adjoint-consistent, their cost
        # errors about the squares of their state errors (seed-umax15, lgr: 7.5e-11 at a
        # state estimate of 1.7e-8), so mesh_tol already bounds them.
        return self.cost_tol is not None and self.free_knots and not self.own_costate

    def _cost_met(self, est: Estimate) -> bool:
        return not self.judges_cost or est.cost_error is None or est.cost_error <= self.cost_tol

    def converged(self, est: Estimate, target: float) -> bool:
        if not self._cost_met(est):
            return False
        # Without free knots a break misplaced by d costs about d^2 in the objective.
        if not self.free_knots:
            return est.worst <= target and est.residual <= math.sqrt(10 * target)
        # With free knots, every switch must lie in a knot's bracket, and the arcs the
        # solve shows saturated must be the ones it fixed (else a knot is only loosely
        # held: a free control on a saturated arc lets it slide).
        return (
            est.worst <= target and est.residual == 0.0 and est.arcs == (est.solved.bound_arcs, est.solved.state_arcs)
        )

    def next_mesh(self, est: Estimate, tf: float, target: float, force: bool = False) -> Mesh:
        """The mesh of the next solve: the ph rule on the errors, then a free knot at
        every switch (``tf``: the solve's duration, ``t_final - t_initial``; ``force``:
        refine every segment, as if each estimate were ten times the target, since what
        failed is not in the estimates)."""
        mesh, errors = est.solved, np.asarray(est.errors, dtype=float)
        if not self._cost_met(est):
            # A segment whose share of the cost error, per unit of normalised time, is
            # above mesh_cost_tol counts as above the target by as much.
            # (The part on a bound is a junction in the wrong place: the knot moves.)
            errors = np.maximum(errors, target * est.cost_errors[:, 0] / (self.cost_tol * mesh.widths))
        if force:
            errors = np.maximum(errors, 10 * target)
        # (Coarsening goes with free knots: the placed-break loop is kept as it was.)
        coarse = self._coarsen(mesh, errors, target) if self.free_knots and np.any(errors > target) else mesh
        refined = refine(
            coarse, errors, tol=target, min_nodes=self.min_nodes, max_nodes=self.max_nodes, order=self.order
        )
        if self.free_knots and mesh.free:
            self._unserved = self._unserved + 1 if est.residual > 0 else 0
            if self._unserved >= FREE_KNOT_ATTEMPTS:
                # The switch structure does not settle (near a feasibility limit the arcs
                # come and go): from here on, breaks are placed at the switches instead.
                self.free_knots = False
                refined = Mesh(refined.breaks, refined.nodes)
        if not self.free_knots:
            return place_switches(refined, est.switches, tf, default_nodes=self._split_nodes)
        # Each switch's knot: where the NLP put it, unless none serves the switch, it
        # pressed against its bracket, or the cost the solve loses on bounds its control
        # should leave is above mesh_cost_tol (then at the switch: the NLP left a
        # junction where the cost is flat to it). A knot no switch claims stays as a
        # fixed break: free, it would be a flat direction of the NLP.
        wanted = []
        misplaced = self.judges_cost and est.held_cost_error > self.cost_tol
        for ts, j in zip(est.switches, self._serving_knots(mesh, est.switches, tf)):
            s = ts / tf
            if (
                j is None
                or misplaced
                or min(mesh.breaks[j] - mesh.knots[j - 1][0], mesh.knots[j - 1][1] - mesh.breaks[j])
                < 1e-6 * (mesh.knots[j - 1][1] - mesh.knots[j - 1][0])
            ):
                wanted.append(s)
            else:
                wanted.append(mesh.breaks[j])
        placed = place_switches(
            refined, [w * tf for w in sorted(wanted)], tf, default_nodes=self._split_nodes, min_width=1e-9
        )
        free = [int(np.argmin(np.abs(np.asarray(placed.breaks) - w))) for w in wanted]
        placed = placed.with_free_knots([j for j in sorted(set(free)) if 0 < j < len(placed.breaks) - 1])
        return dataclasses.replace(
            placed, bound_arcs=saturated_arcs(est.sol, placed, self.own_costate), state_arcs=state_arcs(est.sol, placed)
        )

    _split_nodes = None

    def _coarsen(self, mesh: Mesh, errors, target: float) -> Mesh:
        nodes = [
            max(self.min_nodes, n - max(1, math.ceil(math.log(target / e) / math.log(max(n, 2)))) + 1)
            if 0 < e < COARSEN_BELOW * target
            else n
            for n, e in zip(mesh.nodes, errors)
        ]
        return Mesh(mesh.breaks, tuple(nodes), mesh.knots)


class HRule(PhRule):
    """The h rule of an order-``order`` local scheme: intervals where the error per unit
    time is above the target, and a grid point at every switch (placed by hand: a local
    scheme's free knots are phases of free duration, :class:`methods.MultiPhaseOCP`)."""

    def __init__(self, *, order: int, integrator: str, own_costate: bool):
        super().__init__(min_nodes=1, max_nodes=1, integrator=integrator, own_costate=own_costate, free_knots=False)
        self.order = order

    _split_nodes = 1

    def _scale(self, errors, mesh):
        # A local scheme's errors add up over its many intervals: judge each per unit
        # of normalised time, so that their sum stays within the target.
        return errors / mesh.widths

    def _coarsen(self, mesh, errors, target):
        return mesh


def refine_adaptively(
    solve_on: Callable,
    verify: Callable | None,
    rule: PhRule,
    mesh: Mesh,
    guess: object,
    make_guess: Callable,
    *,
    tol: float,
    max_iterations: int,
    max_total_nodes: int | None = None,
) -> tuple:
    """Solve, estimate, refine, until the mesh meets ``tol`` and its solution verifies.

    Parameters
    ----------
    solve_on : callable
        ``solve_on(mesh, guess) -> Solution`` (one NLP solve, no verification).
    verify : callable or None
        ``verify(sol) -> Verification``; None skips it.
    rule : PhRule or HRule
    mesh : Mesh
        The first mesh.
    guess
        The first solve's guess; later ones come from ``make_guess(sol)``.
    tol : float
        Option ``mesh_tol``.
    max_iterations : int
        Refinements after the first solve, at most.
    max_total_nodes : int or None
        Option ``mesh_max_total_nodes``: the loop stops (:attr:`MeshOutcome.NODE_LIMIT`)
        rather than solve a mesh with more nodes; None for no limit.

    Returns
    -------
    sol, outcome, status, history, final_mesh
        The last solution, a :class:`MeshOutcome`, its message, the list of
        :class:`MeshStep` and the mesh that solution was solved on (free knots where
        the NLP put them).
    """
    history, target, why, next_nodes, last = [], tol, "", None, None
    for it in range(max_iterations + 1):
        t0 = time.perf_counter()
        sol = solve_on(mesh, guess)
        est = rule.estimate(sol, mesh) if sol.success else None
        step = MeshStep.of(
            it,
            mesh,
            est,
            sol.success,
            sol.stats.get("iterations"),
            time.perf_counter() - t0,
            sol.extras.get("knots", []),
        )
        history.append(step)
        if est is None:
            if last is not None and mesh.free and rule.free_knots and it < max_iterations:
                # Next to a feasibility limit an NLP with free knots can fail where breaks
                # placed at the switches solve (the seed 1 % above its shortest flight,
                # lgl: Infeasible_Problem_Detected at 666 nodes): from the last solve
                # that succeeded, the breaks are placed from here on.
                rule.free_knots = False
                mesh, guess = rule.next_mesh(last, last.sol.t_final, target), make_guess(last.sol)
                continue
            outcome = MeshOutcome.NLP_FAILED
            break
        last = est
        failed_check = False
        if rule.converged(est, target):
            check = verify(sol) if verify is not None else None
            if check is not None:
                step.verified, step.verification = bool(check.passed), check.message
            if check is None or check.passed:
                outcome = MeshOutcome.CONVERGED
                break
            if it == max_iterations:
                outcome = MeshOutcome.UNVERIFIED_AT_LIMIT
                break
            target /= REFINE_MARGIN
            why, failed_check = f"the solution of iteration {it} failed verification", True
        elif it == max_iterations:
            outcome = MeshOutcome.ITERATION_LIMIT
            break
        nxt = rule.next_mesh(est, sol.t_final, target, force=failed_check)
        if nxt == mesh:
            outcome = MeshOutcome.STALLED
            break
        if max_total_nodes is not None and nxt.total_nodes > max_total_nodes:
            outcome, next_nodes = MeshOutcome.NODE_LIMIT, nxt.total_nodes
            break
        mesh, guess = nxt, make_guess(sol)
    final = est.solved if est is not None else mesh
    status = mesh_message(
        outcome,
        step,
        tol=tol,
        target=target,
        why=why,
        status=sol.status,
        next_nodes=next_nodes,
        node_limit=max_total_nodes,
    )
    return sol, outcome, status, [s.as_dict() for s in history], final


def switch_times_of(sol: Solution) -> list[float]:
    """The control switches of a solution on an adaptive mesh, s: where the NLP put a
    free knot for a switch, the knot (the junction it located); else the switch as the
    last solve shows it (:func:`methods.switches.switch_times`); [] without a mesh history
    (``stats["mesh_history"]`` and ``stats["mesh"]`` of :func:`refine_adaptively`'s caller)."""
    history = sol.stats.get("mesh_history") or []
    if not history:
        return []
    last, tf = history[-1], float(sol.t_final)
    brackets = [b for b in (sol.stats.get("mesh") or {}).get("knots") or [] if b is not None]
    knots = [k * tf for k in last.get("knots") or []]
    out = []
    for s in last.get("switches") or []:
        near = [k for k, (lo, hi) in zip(knots, brackets) if lo * tf <= s <= hi * tf]
        out.append(near[0] if near else float(s))
    return sorted(out)
