"""The exact time-extremal flight on its arcs: one phase of free duration per arc.

A minimum- or maximum-time control of a control-affine system is bang-bang, possibly
with arcs off both bounds (singular arcs) between the bang arcs. A single mesh, even
with free knots at the switches, cannot represent such an arc: its control chatters
between the bounds at consecutive nodes and the solution does not verify (fig5 at
P0 = 0.01: the ankle rate off its bound on about 6 % of the flight). Written as phases,
one per arc, each of free duration, with every control fixed at its bound on its bang
arcs and free between the bounds on the others, the NLP places every junction itself and
the control of an interior arc is one smooth polynomial.

:func:`arc_structure` reads the arcs from a converged solution, :func:`arc_ocp` writes
the problem on them (:class:`methods.MultiPhaseOCP`), :func:`solve_on_arcs` does both and
solves it. Nothing here knows the hopper.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

import methods
from methods import OCP, MultiPhaseOCP, Solution

from .transforms import _final_time, _negative_final_time

__all__ = [
    "ArcStructure",
    "arc_structure",
    "arc_ocp",
    "solve_on_arcs",
    "ARC_METHOD",
    "ARC_OPTIONS",
    "ARC_ADAPTIVE_OPTIONS",
    "ARC_ADAPTIVE_MAX_OPTIONS",
    "BOUND_TOL",
    "PREFER",
]

#: A control within this share of its bound range of a bound is on it.
BOUND_TOL = 1e-2
#: Interior runs of at most this many nodes between two bang arcs are a smeared switch.
SMEARED_NODES = 2
#: The method of the solve on arcs. Gauss (LG) collocates neither end of a phase, and is
#: the one that verifies on fig5's interior arcs (P0 = 0.01, 2026-12-25: T = 1.090316303 s
#: on 10, 20 and 4 x 10 nodes a phase, 0.17-0.47 s); LGR's free control at each phase's
#: uncollocated end lets the interior arc drift, and its solutions miss the landing by
#: 4e-2 to 1.5e-1 rad on fixed meshes.
ARC_METHOD = "lg"
#: Its options: 10 nodes a phase, fixed (one polynomial an arc), and at most 150 IPOPT
#: iterations a solve, as the exact solve (:data:`.window.EXACT_OPTIONS`): a structure
#: that verifies does so well within them (fig5, 2026-12-25), while one that does not
#: ran on for 11 s (P0 = -0.01, against 4.9 s capped) and a whole window for 129 s.
ARC_OPTIONS = {"nodes": 10, "max_iter": 150}
#: The options of a second, adaptive attempt where no fixed mesh verifies, capped: at
#: fig5's P0 = -0.01 the fixed meshes miss the landing by 1e-2 rad (10 and 20 nodes a
#: phase), while two refinements verify 2.787259 s in 16 s (four: 2.787256 s in 120 s).
ARC_ADAPTIVE_OPTIONS = {"mesh": "adaptive", "max_mesh_iterations": 2, "mesh_max_total_nodes": 300}
#: The adaptive attempt of a maximum time on arcs (:func:`.window.time_window`): at fig5's
#: P0 = 0.04 and 0.1 (2026-12-25) two refinements do not verify, five verify (12 and 7 s
#: on the reading of fewer arcs; both readings give the same final time to 2e-8).
ARC_ADAPTIVE_MAX_OPTIONS = {"mesh": "adaptive", "max_mesh_iterations": 5, "mesh_max_total_nodes": 800}
#: Values of :func:`solve_on_arcs`'s ``prefer``.
PREFER = ("more", "fewer")


@dataclasses.dataclass(frozen=True)
class ArcStructure:
    """The arcs of a control history.

    Attributes
    ----------
    edges : tuple of float
        Phase boundaries as fractions of the final time, from 0 to 1.
    signs : tuple of tuple of int
        Per phase, per control: +1 on the upper bound, -1 on the lower, 0 between them.
    """

    edges: tuple
    signs: tuple

    @property
    def n_phases(self) -> int:
        return len(self.signs)

    def text(self) -> str:
        """The structure as text, one symbol per control and phase (``+``, ``-``, ``0``)."""
        sym = {1: "+", -1: "-", 0: "0"}
        return " | ".join("".join(sym[s] for s in ph) for ph in self.signs)


def _labels(u: np.ndarray, lo: float, hi: float) -> np.ndarray:
    tol = BOUND_TOL * (hi - lo)
    return np.where(u >= hi - tol, 1, np.where(u <= lo + tol, -1, 0))


def _runs(labels: np.ndarray) -> list[list]:
    """``[label, first, last]`` (node indices) of each run of equal labels."""
    runs = []
    for k, v in enumerate(labels):
        if runs and runs[-1][0] == v:
            runs[-1][2] = k
        else:
            runs.append([int(v), k, k])
    return runs


def _control_arcs(tau: np.ndarray, labels: np.ndarray, smeared: bool) -> list[tuple]:
    """``(label, tau_start, tau_end)`` of one control's arcs. A one-node bang run inside
    interior nodes is chatter (part of the interior arc); with ``smeared``, an interior
    run of at most :data:`SMEARED_NODES` nodes between two bang arcs is their switch."""
    runs = _runs(labels)
    changed = True
    while changed:  # chatter: a lone bound node between interior ones
        changed = False
        for i in range(1, len(runs) - 1):
            r = runs[i]
            if r[0] != 0 and r[1] == r[2] and runs[i - 1][0] == 0 and runs[i + 1][0] == 0:
                runs[i - 1][2] = runs[i + 1][2]
                del runs[i : i + 2]
                changed = True
                break
    if smeared:
        out = []
        for i, r in enumerate(runs):
            inner = 0 < i < len(runs) - 1
            if inner and r[0] == 0 and r[2] - r[1] + 1 <= SMEARED_NODES and runs[i - 1][0] and runs[i + 1][0]:
                continue
            out.append(r)
        runs = out
    arcs = []
    for i, (v, a, b) in enumerate(runs):
        start = 0.0 if i == 0 else 0.5 * (tau[runs[i - 1][2]] + tau[a])
        end = 1.0 if i == len(runs) - 1 else 0.5 * (tau[b] + tau[runs[i + 1][1]])
        if arcs and arcs[-1][0] == v:
            arcs[-1] = (v, arcs[-1][1], end)
        else:
            arcs.append((v, start, end))
    return arcs


def arc_structure(sol: Solution, u_bounds, smeared: bool = True) -> ArcStructure | None:
    """The arcs of ``sol``'s controls at its nodes, merged over the controls.

    Parameters
    ----------
    sol : methods.Solution
        A converged solution (its ``t``, ``u`` and ``t_final``).
    u_bounds : (lower, upper)
        The control bounds, finite.
    smeared : bool
        Read an interior run of at most :data:`SMEARED_NODES` nodes between two bang arcs
        as their switch (True, default) or as an interior arc (False).

    Returns
    -------
    ArcStructure or None
        None when a bound is not finite or the controls never reach a bound.
    """
    lo, hi = (np.asarray(b, dtype=float) for b in u_bounds)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        return None
    tau = (np.asarray(sol.t, dtype=float) - float(sol.t[0])) / (float(sol.t_final) - float(sol.t[0]))
    u = np.asarray(sol.u, dtype=float)  # (nodes, n_u)
    per = [_control_arcs(tau, _labels(u[:, j], lo[j], hi[j]), smeared) for j in range(u.shape[1])]
    if all(len(a) == 1 and a[0][0] == 0 for a in per):
        return None
    edges = sorted({e for arcs in per for (_, a, b) in arcs for e in (a, b)})
    signs = []
    for a, b in zip(edges[:-1], edges[1:]):
        mid = 0.5 * (a + b)
        signs.append(tuple(next(v for (v, s, e) in arcs if s <= mid <= e) for arcs in per))
    return ArcStructure(tuple(edges), tuple(signs))


def _zero_cost(t, x, u, *p):
    """No running cost: a phase before the last has no objective of its own."""
    return 0 * t


def arc_ocp(ocp: OCP, sense: str, structure: ArcStructure, t_final: float, t_cap: float) -> MultiPhaseOCP:
    """The time-extremal problem of ``ocp`` on ``structure``'s arcs.

    Parameters
    ----------
    ocp : OCP
        The original problem with finite control bounds (its costs are dropped).
    sense : {"min", "max"}
    structure : ArcStructure
    t_final : float
        The flight time the structure was read at, s: each phase's duration guess.
    t_cap : float
        Upper bound of each phase's duration, s.

    Returns
    -------
    MultiPhaseOCP
        One phase per arc, durations free in ``(0, t_cap]``, the controls fixed at
        their bounds on the bang arcs; the last phase's terminal cost is the absolute
        final time (``"min"``) or its negative (``"max"``).
    """
    lo, hi = (np.asarray(b, dtype=float) for b in ocp.u_bounds)
    n = structure.n_phases
    phases = []
    for i, signs in enumerate(structure.signs):
        ub_lo = [hi[j] if s > 0 else lo[j] for j, s in enumerate(signs)]
        ub_hi = [lo[j] if s < 0 else hi[j] for j, s in enumerate(signs)]
        last = i == n - 1
        duration = (structure.edges[i + 1] - structure.edges[i]) * t_final
        phases.append(
            ocp.replace(
                x_initial=ocp.x_initial if i == 0 else None,
                x_final=ocp.x_final if last else None,
                running_cost=None if last else _zero_cost,
                terminal_cost=(_final_time if sense == "min" else _negative_final_time) if last else None,
                u_bounds=(ub_lo, ub_hi),
                t_final=None,
                t_final_bounds=(1e-9 * t_cap, t_cap),
                t_final_guess=min(max(duration, 1e-9 * t_cap), t_cap),
            )
        )
    return MultiPhaseOCP(phases=phases, parameters=dict(ocp.parameters or {}), name=f"{sense}-time on arcs")


def _guesses(mp: MultiPhaseOCP, sol: Solution, structure: ArcStructure) -> list[dict]:
    """Each phase's guess: ``sol`` on the phase's share of its flight, the controls clipped
    into the phase's bounds."""
    tf = float(sol.t_final)
    out = []
    for ph, a in zip(mp.phases, structure.edges[:-1]):
        lo, hi = (np.asarray(b, dtype=float) for b in ph.u_bounds)
        t0 = a * tf

        def x(t, t0=t0):
            return sol.state_at(t0 + np.asarray(t, dtype=float))

        def u(t, t0=t0, lo=lo, hi=hi):
            return np.clip(np.asarray(sol.control_at(t0 + np.asarray(t, dtype=float)), dtype=float), lo, hi)

        out.append({"x": x, "u": u, "t_final": ph.t_final_guess})
    return out


def solve_on_arcs(
    ocp: OCP,
    sense: str,
    sol: Solution,
    t_cap: float,
    method: str = ARC_METHOD,
    adaptive: dict | None = None,
    prefer: str = "more",
    **options,
):
    """The time-extremal problem of ``ocp`` on the arcs of ``sol``, solved from it.

    Both readings of the structure (:func:`arc_structure`'s ``smeared``) are tried where
    they differ, on a fixed mesh (``options``, default :data:`ARC_OPTIONS`); with
    ``adaptive``, where neither verifies, each once more on an adaptive mesh (for
    example :data:`ARC_ADAPTIVE_OPTIONS`), the one ``prefer`` names first. The first
    verified solution is returned (among the fixed ones, the better final time), else the
    last one solved.

    Parameters
    ----------
    ocp : OCP
        The original problem (fixed or free final time; finite control bounds).
    sense : {"min", "max"}
    sol : methods.Solution
        A converged time-extremal solution of ``ocp`` (any mesh).
    t_cap : float
        Upper bound of each phase's duration, s.
    method : str
        A direct method (default :data:`ARC_METHOD`).
    adaptive : dict, optional
        The options, over ``options``, of the adaptive attempt where no fixed mesh
        verifies (default None: none).
    prefer : {"more", "fewer"}
        The reading the adaptive attempt takes first: of more arcs (default: room for an
        interior arc that the other reading takes for a switch; fig5's minimum time at
        P0 = -0.01 verifies only so) or of fewer (fewer phases to refine: fig5's maximum
        times at P0 = 0.04 to 0.1 verify 1.5-4.6x faster so, 2026-12-25; at 0.05 only
        the other reading verifies).
    **options
        The method's options (default :data:`ARC_OPTIONS`).

    Returns
    -------
    (methods.MultiPhaseSolution, ArcStructure) or None
        None when ``sol`` shows no arc structure.
    """
    if prefer not in PREFER:
        raise ValueError(f"`prefer` must be one of {PREFER}, got {prefer!r}")
    options = {**ARC_OPTIONS, **options}
    readings = []
    for smeared in (True, False):
        st = arc_structure(sol, ocp.u_bounds, smeared=smeared)
        if st is not None and not any(st.signs == r.signs for r in readings):
            readings.append(st)
    best = None
    stages = [options] + ([{**options, **adaptive}] if adaptive is not None else [])
    # The adaptive stage, at 4-20 s a try, takes the preferred reading first.
    preferred = sorted(readings, key=lambda r: -r.n_phases if prefer == "more" else r.n_phases)
    for stage in stages:
        for st in readings if stage is options else preferred:
            mp = arc_ocp(ocp, sense, st, float(sol.t_final), t_cap)
            try:
                res = methods.solve(mp, method=method, guess=_guesses(mp, sol, st), **stage)
            except ValueError:
                continue
            if best is None or (res.verified and (not best[0].verified or _further(res, best[0], sense))):
                best = (res, st)
            if res.verified and stage is not options:
                return best
        if best is not None and best[0].verified:
            return best
    if best is None or not math.isfinite(float(best[0].t_final)):
        return None
    return best


def _further(a, b, sense: str) -> bool:
    """``a``'s final time is the better extreme than ``b``'s."""
    return a.t_final < b.t_final if sense == "min" else a.t_final > b.t_final
