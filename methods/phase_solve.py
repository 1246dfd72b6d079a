"""Solving a multi-phase problem: :func:`solve_phases`, on fixed meshes or refining each phase's own.

:func:`solve_phases` (which ``methods.solve`` calls for a
:class:`~methods.phases.MultiPhaseOCP`) checks the method and the options of every
phase, makes each phase's guess, and solves the one NLP of :mod:`methods.phase_nlp`
once, or, with ``mesh="adaptive"``, refines each phase's mesh by its method's own
refinement rule (:mod:`methods.refinement`: the ph rule with free knots, or the h
rule), one joint NLP per pass, until every phase meets its tolerances and the
solution verifies; the loop ends in a :class:`methods.mesh_outcome.MeshOutcome`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Sequence

import numpy as np

from .direct import DirectMethod
from .guess import Guess
from .mesh import REFINE_MARGIN, Mesh
from .ocp import OCP
from .phase_nlp import _solve_once, _verify
from .phases import MultiPhaseOCP, MultiPhaseSolution
from .mesh_outcome import MeshOutcome, MeshStep, mesh_message
from .solution import Solution

__all__ = ["solve_phases"]


def solve_phases(
    mp: MultiPhaseOCP,
    method: type,
    guess: MultiPhaseSolution | Sequence | None = None,
    phase_options: Sequence[dict] | None = None,
    **options: object,
) -> MultiPhaseSolution:
    """Solve a :class:`MultiPhaseOCP` with a direct method (``methods.solve`` calls this).

    Parameters
    ----------
    mp : MultiPhaseOCP
    method : DirectMethod subclass
    guess : MultiPhaseSolution, list or None
        An earlier solution of a problem with as many phases (each phase's guess
        is its trajectory stretched onto the new duration; a solution of this very
        NLP is also a warm start of its multipliers), or one guess per phase in any
        form ``solve`` accepts for an OCP, as functions of the time since the
        phase's start, or None (straight lines in each phase).
    phase_options : list of dict, optional
        One dict per phase, over ``options`` for that phase: ``nodes``, ``segments``,
        ``mesh``, ... The NLP's solver options (``tol``, ``max_iter``, ``ipopt``,
        ``symbolic``, ``compile``, ``verbose``, ``dual_warm_start``) are the first
        phase's; a phase's ``verify_tol`` also bounds the residual of the links at
        its end.
    **options
        The method's options, for every phase.

    Raises
    ------
    ValueError
        A method that is not direct, ``phase_options`` of the wrong length or not
        dicts, an unknown or invalid option, a bad guess; before any work.
    """
    name = getattr(method, "name", method)
    if not (isinstance(method, type) and issubclass(method, DirectMethod)):
        raise ValueError(
            f"method {name!r} does not solve multi-phase problems (MultiPhaseOCP); use a direct "
            "method: lgl, lg, lgr, cgl, trapezoid, hermite-simpson or multiple-shooting"
        )
    n = mp.n_phases
    if phase_options is None:
        phase_options = [{}] * n
    if (
        not isinstance(phase_options, (list, tuple))
        or len(phase_options) != n
        or not all(isinstance(o, dict) for o in phase_options)
    ):
        raise ValueError(f"`phase_options` must be a list of one dict per phase ({n} phases), got {phase_options!r}")
    methods = [method(**{**options, **o}) for o in phase_options]
    guesses = _phase_guesses(mp, guess)
    if any(m.adaptive for m in methods):
        sol = _solve_adaptive(mp, methods, guesses, guess)
    else:
        sol = _solve_once(mp, methods, guesses, guess)
        if methods[0].opts["verify"]:
            _verify(sol, methods, mp)
    sol.stats["options"] = {k: v for k, v in methods[0].opts.items() if v is not None}
    sol.stats["phase_options"] = [dict(o) for o in phase_options]
    return sol


def _phase_guesses(mp: MultiPhaseOCP, guess) -> list[Guess]:
    if isinstance(guess, MultiPhaseSolution):
        if len(guess.phases) != mp.n_phases:
            raise ValueError(f"`guess` has {len(guess.phases)} phases, the problem {mp.n_phases}")
        return [_stretched(ph, g) for ph, g in zip(mp.phases, guess.phases)]
    if guess is None:
        guess = [None] * mp.n_phases
    if not isinstance(guess, (list, tuple)) or len(guess) != mp.n_phases:
        raise ValueError(
            "`guess` of a MultiPhaseOCP must be a MultiPhaseSolution, a list of one guess per "
            f"phase ({mp.n_phases}), or None"
        )
    return [Guess.from_user(ph, g) for ph, g in zip(mp.phases, guess)]


def _stretched(ph: OCP, sol: Solution) -> Guess:
    """A phase's guess from a phase solution: its trajectory, from its start, on the
    time since the phase's start, stretched onto the new duration."""
    d_old = sol.t_final - sol.t_initial
    d_new = ph.t_final if ph.t_final is not None else min(max(d_old, ph.t_final_bounds[0]), ph.t_final_bounds[1])
    k, t0 = d_old / d_new, sol.t_initial
    return Guess(
        lambda t: sol.state_at(t0 + np.asarray(t, dtype=float) * k),
        lambda t: sol.control_at(t0 + np.asarray(t, dtype=float) * k),
        d_new,
    )


def _solve_adaptive(mp: MultiPhaseOCP, methods, guesses, prior) -> MultiPhaseSolution:
    """``mesh="adaptive"``: the loop of :func:`methods.refinement.refine_adaptively`,
    with one rule per adaptive phase (its method's own, :meth:`DirectMethod._refinement_rule`,
    as for a one-phase solve) and one joint NLP.

    Each pass solves the one NLP of every phase's mesh; then each adaptive phase's
    rule estimates its own phase solution on its own mesh (:meth:`PhRule.estimate`,
    on the phase's horizon) and judges it against that phase's target (its
    ``mesh_tol``). When every adaptive phase meets its target, the whole solution is
    verified (every phase and every link, :func:`methods.phase_nlp._verify`); if it
    fails, the phases that failed (all of them when only a link did) aim tenfold lower
    and are refined as if every estimate were ten times the target. Otherwise each
    phase that misses its target gets its rule's next mesh (``next_mesh``); a phase
    that meets it keeps its mesh. The loop ends in a :class:`MeshOutcome`: converged
    (verified), converged-unverified, nlp-failed, iteration-limit (the first phase's
    ``max_mesh_iterations`` refinements), stalled (no phase's mesh changes) or
    node-limit (a phase's next mesh has more nodes than its ``mesh_max_total_nodes``).

    Sets in ``stats``: ``mesh`` (per phase, the final mesh as a dict, free knots where
    the NLP put them and re-bracketed around there, as for one phase; None for a phase
    without a mesh), ``mesh_outcome`` (the :class:`MeshOutcome` value),
    ``mesh_status`` (its message from :data:`methods.mesh_outcome.MESSAGES`, formatted
    from the worst phase and naming it, :func:`_status`), ``mesh_converged`` (the
    outcome is converged), ``mesh_time_s``, and ``mesh_history``: one row per solve,
    ``{"iteration", "success", "phases", "verified", "verification"}`` where
    ``phases`` holds per phase the :meth:`MeshStep.as_dict` of that phase (None for a
    phase on a fixed mesh): its mesh, its error estimates, switch residual, knots and
    switches (s from the phase's start), the joint solve's IPOPT iterations, the
    joint solve's time plus its own estimate's, and its own verification where every
    phase met its target; ``verified`` and ``verification`` (the whole solution's,
    links included) only where it was checked.
    """
    o = methods[0].opts
    t_start = time.perf_counter()
    n = len(methods)
    adaptive = [i for i, m in enumerate(methods) if m.adaptive]
    rules = [m._refinement_rule() if m.adaptive else None for m in methods]
    meshes = []
    for m in methods:
        mesh = getattr(m, "mesh", None)
        if m.adaptive and m.mesh_order is not None:  # local schemes refine interval by interval
            grid = mesh.interval_grid()
            mesh = Mesh(tuple(float(v) for v in grid), (1,) * (grid.size - 1))
        meshes.append(mesh)
    tols = [m.opts["mesh_tol"] for m in methods]
    targets = list(tols)
    max_iterations = o["max_mesh_iterations"]
    history, totals = [], {"solve_time_s": 0.0, "build_time_s": 0.0, "iterations": 0}
    why, next_nodes, worst, ests = "", None, adaptive[0], [None] * n
    for it in range(max_iterations + 1):
        t0 = time.perf_counter()
        fixed = [m._on_mesh(mesh) if m.adaptive else m for m, mesh in zip(methods, meshes)]
        sol = _solve_once(mp, fixed, guesses, prior)
        for k in totals:
            totals[k] += max(0, sol.stats.get(k) or 0)
        solve_time = time.perf_counter() - t0
        steps, ests = [None] * n, [None] * n
        for i in adaptive:
            t1 = time.perf_counter()
            ph = sol.phases[i]
            est = rules[i].estimate(_for_estimate(mp, i, ph), meshes[i]) if sol.success else None
            ests[i] = est
            steps[i] = MeshStep.of(
                it,
                meshes[i],
                est,
                sol.success,
                sol.stats.get("iterations"),
                solve_time + time.perf_counter() - t1,
                ph.extras.get("knots", []),
            )
        row = {"iteration": it, "success": bool(sol.success), "phases": steps}
        history.append(row)
        if not sol.success:
            outcome = MeshOutcome.NLP_FAILED
            break
        behind = [i for i in adaptive if not rules[i].converged(ests[i], targets[i])]
        failed = set()
        if not behind:
            check = _verify(sol, methods, mp) if o["verify"] else None
            if check is not None:
                row.update(verified=bool(check.passed), verification=check.message)
                for i in adaptive:
                    steps[i].verified = bool(sol.phases[i].verification.passed)
                    steps[i].verification = sol.phases[i].verification.message
            if check is None or check.passed:
                outcome, worst = MeshOutcome.CONVERGED, _worst(ests, targets, adaptive)
                break
            # Within the estimates but not verified (they restart each segment from the
            # solution's state, so over many segments they can add up past verify_tol):
            # the phases that failed, or all when only a link did, aim tenfold lower.
            failed = {i for i in adaptive if not sol.phases[i].verification.passed} or set(adaptive)
            if it == max_iterations:
                outcome, worst = MeshOutcome.UNVERIFIED_AT_LIMIT, _worst(ests, targets, sorted(failed))
                break
            targets = [t / REFINE_MARGIN if i in failed else t for i, t in enumerate(targets)]
            why = f"the solution of iteration {it} failed verification"
        elif it == max_iterations:
            outcome, worst = MeshOutcome.ITERATION_LIMIT, _worst(ests, targets, behind)
            break
        new = list(meshes)
        for i in set(behind) | failed:
            new[i] = rules[i].next_mesh(ests[i], _duration(sol.phases[i]), targets[i], force=i in failed)
        if new == meshes:
            outcome, worst = MeshOutcome.STALLED, _worst(ests, targets, behind or adaptive)
            break
        over = [
            (new[i].total_nodes / limit, -i)
            for i in adaptive
            if (limit := methods[i].opts["mesh_max_total_nodes"]) is not None and new[i].total_nodes > limit
        ]
        if over:
            worst = -max(over)[1]  # the farthest over its limit, the first on a tie
            outcome, next_nodes = MeshOutcome.NODE_LIMIT, new[worst].total_nodes
            break
        meshes, prior = new, sol
        guesses = [_stretched(ph_ocp, ph) for ph_ocp, ph in zip(mp.phases, sol.phases)]
    if o["verify"] and sol.verification is None:
        _verify(sol, methods, mp)
    final = [mesh if est is None else est.solved for mesh, est in zip(meshes, ests)]
    # A sweep's next case would start from each free knot re-bracketed around where
    # this solve put it, as for one phase.
    handed = [None if f is None else f.with_free_knots(f.free) if f.free else f for f in final]
    sol.stats.update(totals)
    sol.stats.update(
        mesh=[None if mesh is None else mesh.as_dict() for mesh in handed],
        mesh_history=[
            {**row, "phases": [None if s is None else s.as_dict() for s in row["phases"]]} for row in history
        ],
        mesh_status=_status(
            outcome,
            history[-1]["phases"][worst],
            worst,
            adaptive,
            tol=tols[worst],
            target=targets[worst],
            why=why,
            status=sol.status,
            next_nodes=next_nodes,
            node_limit=methods[worst].opts["mesh_max_total_nodes"],
        ),
        mesh_outcome=outcome.value,
        mesh_converged=outcome is MeshOutcome.CONVERGED,
        mesh_time_s=time.perf_counter() - t_start,
    )
    return sol


def _duration(ph: Solution) -> float:
    return ph.t_final - ph.t_initial


def _worst(ests, targets, phases) -> int:
    """Of ``phases``, the one whose largest error estimate is highest against its target
    (the first on a tie)."""

    def ratio(i):
        r = ests[i].worst / targets[i]
        return math.inf if math.isnan(r) else r

    return max(phases, key=lambda i: (ratio(i), -i))


def _for_estimate(mp: MultiPhaseOCP, i: int, ph: Solution) -> Solution:
    """Phase ``i``'s solution as its rule's estimate reads it: its problem with the ends
    that meet a link pinned to the solution's own states there. The estimate's
    adjoint costate (:func:`methods.switches.adjoint_costate`, for the methods whose own
    costate does not locate switches) would otherwise take a free linked end for a free
    end of the problem and impose ``lambda = dM/dx`` there, where the link's multiplier
    belongs; pinned, the stationarity of the Hamiltonian alone determines it."""
    boundaries = {j for j, _ in mp.links}
    ocp, changes = ph.ocp, {}
    if i - 1 in boundaries and any(v is None for v in ocp.x_initial):
        changes["x_initial"] = [float(a) if v is None else v for v, a in zip(ocp.x_initial, ph.x[0])]
    if i in boundaries and any(v is None for v in ocp.x_final):
        changes["x_final"] = [float(a) if v is None else v for v, a in zip(ocp.x_final, ph.x[-1])]
    return dataclasses.replace(ph, ocp=ocp.replace(**changes)) if changes else ph


def _status(outcome, step, worst, adaptive, *, tol, target, why, status, next_nodes, node_limit) -> str:
    """The outcome's message (:data:`methods.mesh_outcome.MESSAGES`) formatted from phase
    ``worst``'s last :class:`MeshStep`, its ``mesh_tol`` and its target, and naming that
    phase (the one over its node limit; else the one farthest from its target among
    those that missed it, or failed verification, or all)."""
    message = mesh_message(
        outcome,
        step,
        tol=tol,
        target=target,
        why=why,
        status=status,
        next_nodes=next_nodes,
        node_limit=node_limit,
    )
    if outcome is MeshOutcome.NLP_FAILED:
        return message  # one NLP for all phases
    return f"{message}; phase {worst}, the worst of the adaptive phases {adaptive}"
