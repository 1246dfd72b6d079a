"""Solving a multi-phase problem: :func:`solve_phases`, on fixed meshes or refining each phase's own.

:func:`solve_phases` (which ``methods.solve`` calls for a
:class:`~methods.phases.MultiPhaseOCP`) checks the method and the options of every
phase, makes each phase's guess, and solves the one NLP of :mod:`methods.phase_nlp`
once, or, with ``mesh="adaptive"``, refines the phases' meshes one by one
(:func:`methods.mesh.refine`, :func:`methods.mesh.place_switches`) until every phase
meets its tolerances and the solution verifies.
"""

from __future__ import annotations

import math
import time
from typing import Sequence

import numpy as np

from .direct import DirectMethod
from .guess import Guess
from .mesh import REFINE_MARGIN, Mesh, place_switches, refine, segment_errors, switch_residual
from .ocp import OCP
from .phase_nlp import _solve_once, _verify
from .phases import MultiPhaseOCP, MultiPhaseSolution
from .solution import Solution
from .switches import switch_times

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


def _estimate(m: DirectMethod, mesh: Mesh, ph: Solution):
    """A phase's segment errors (per unit of normalised time for a local scheme, as
    for one phase), its switches (s from its start), their residual on ``mesh``, and
    its duration (s)."""
    errors = segment_errors(ph, mesh, m.opts["verify_integrator"])
    if m.mesh_order is not None:
        errors = errors / mesh.widths
    duration = ph.t_final - ph.t_initial
    switches = [ts - ph.t_initial for ts in switch_times(ph, own_costate=m.smooth_costate)]
    return errors, switches, switch_residual(mesh, switches, duration), duration


def _next_mesh(m: DirectMethod, mesh: Mesh, estimate, target: float, force: bool) -> Mesh:
    """The refined mesh of one phase; ``force``: every segment refined as if its error
    were ten times the target when the estimates alone change nothing."""
    errors, switches, _, duration = estimate

    def step(e):
        return refine(
            mesh, e, target, min_nodes=m.opts["mesh_min_nodes"], max_nodes=m.opts["mesh_max_nodes"], order=m.mesh_order
        )

    refined = step(errors)
    if refined == mesh and force:
        refined = step(np.maximum(errors, 10 * target))
    return place_switches(refined, switches, duration, default_nodes=1 if m.mesh_order is not None else None)


def _solve_adaptive(mp: MultiPhaseOCP, methods, guesses, prior) -> MultiPhaseSolution:
    """``mesh="adaptive"``: the rule of :meth:`DirectMethod._solve_adaptive`, phase by
    phase. After each solve, every adaptive phase's segment errors and switches are
    estimated on its own horizon; a phase within ``mesh_tol`` (and its breaks within
    ``sqrt(10 mesh_tol)`` of its switches) keeps its mesh, the others are refined
    (:func:`methods.mesh.refine`, :func:`methods.mesh.place_switches`), and all are
    re-solved warm-started from the last solution, until every phase is within its
    tolerances and the solution verifies (else the targets tighten tenfold), the
    first phase's ``max_mesh_iterations`` are spent, or no mesh changes."""
    o = methods[0].opts
    t_start = time.perf_counter()
    meshes = []
    for m in methods:
        mesh = getattr(m, "mesh", None)
        if m.adaptive and m.mesh_order is not None:  # local schemes refine interval by interval
            grid = mesh.interval_grid()
            mesh = Mesh(tuple(float(v) for v in grid), (1,) * (grid.size - 1))
        meshes.append(mesh)
    targets = [m.opts["mesh_tol"] for m in methods]
    history, totals, status = [], {"solve_time_s": 0.0, "build_time_s": 0.0, "iterations": 0}, ""
    for it in range(o["max_mesh_iterations"] + 1):
        fixed = [m._on_mesh(mesh) if m.adaptive else m for m, mesh in zip(methods, meshes)]
        sol = _solve_once(mp, fixed, guesses, prior)
        for k in totals:
            totals[k] += max(0, sol.stats.get(k) or 0)
        row = {
            "iteration": it,
            "meshes": [None if mesh is None else mesh.as_dict() for mesh in meshes],
            "success": sol.success,
        }
        history.append(row)
        if not sol.success:
            status = f"stopped: the NLP failed on mesh iteration {it} ({sol.status})"
            break
        estimates = [_estimate(m, mesh, ph) if m.adaptive else None for m, mesh, ph in zip(methods, meshes, sol.phases)]
        row.update(
            max_errors=[None if e is None else float(np.max(e[0])) for e in estimates],
            switch_residuals=[None if e is None else e[2] for e in estimates],
        )
        within = [
            e is None or (float(np.max(e[0])) <= t and e[2] <= math.sqrt(10 * t)) for e, t in zip(estimates, targets)
        ]
        failed = set()
        if all(within):
            check = _verify(sol, methods, mp) if o["verify"] else None
            row["verified"] = None if check is None else bool(check.passed)
            if check is None or check.passed or it == o["max_mesh_iterations"]:
                status = f"converged: every phase within its mesh_tol at iteration {it}" + (
                    ""
                    if check is None or check.passed
                    else "; its solution failed verification, and max_mesh_iterations is spent"
                )
                break
            # Within the estimates but not verified (they restart each segment from the
            # solution's state, so over many segments they can add up past verify_tol):
            # the phases that failed, or all when only a link did, aim tenfold lower.
            failed = {i for i, ph in enumerate(sol.phases) if not ph.verification.passed} or set(range(len(meshes)))
            targets = [t / REFINE_MARGIN if i in failed else t for i, t in enumerate(targets)]
        elif it == o["max_mesh_iterations"]:
            status = (
                f"not converged after {it} refinements (max_mesh_iterations): max error estimates "
                f"{row['max_errors']}, switch residuals {row['switch_residuals']}"
            )
            break
        new = [
            mesh if e is None else _next_mesh(m, mesh, e, t, force=i in failed)
            for i, (m, mesh, e, t) in enumerate(zip(methods, meshes, estimates, targets))
        ]
        if new == meshes:
            status = (
                f"stalled at iteration {it}: the refinement returns the same meshes; max error estimates "
                f"{row['max_errors']}"
            )
            break
        meshes, prior = new, sol
        guesses = [_stretched(ph_ocp, ph) for ph_ocp, ph in zip(mp.phases, sol.phases)]
    if o["verify"] and sol.verification is None:
        _verify(sol, methods, mp)
    sol.stats.update(totals)
    sol.stats.update(
        mesh=[None if mesh is None else mesh.as_dict() for mesh in meshes],
        mesh_history=history,
        mesh_status=status,
        mesh_converged=status.startswith("converged"),
        mesh_time_s=time.perf_counter() - t_start,
    )
    return sol
