"""The cost error of a solve, per mesh segment, from the optimality residual H_u.

A transcription can meet its dynamics to ``mesh_tol`` and still miss the optimal cost by
more: LGL's and CGL's controls converge more slowly with the degree than their states
(seed-umax15, LGL, free knots: every segment's state error below 5e-8, the cost 4.1e-8
above J*). What the cost loses is second order in the control's error, and to that
order it is

    J(u) - J(u*) ~ 1/2 integral of H_u^T H_uu^-1 H_u dt

over the arcs where a control is off its bounds, with ``H = L + lambda^T f`` along the
solution and the adjoint costate :func:`methods.switches.adjoint_costate`, which is
independent of the method (Newton's step on the control, ``-H_uu^-1 H_u``, removes that
much cost). On the same solve it gives 5.49e-6 against the true 5.41e-6.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import numpy as np

from .switches import ACTIVE_TOL, _derivative_functions, adjoint_costate

if TYPE_CHECKING:
    from .solution import Solution

__all__ = ["cost_shortfall"]


def cost_shortfall(sol: Solution, breaks: Sequence[float], split: bool = False) -> np.ndarray | None:
    """Per segment, the cost the solve's control loses to the optimal one (cost units).

    Parameters
    ----------
    sol : Solution
    breaks : sequence of float
        The segments' breaks, fractions of the solve's span ``[t_initial, t_final]``.

    split : bool
        Also tell where it comes from (below).

    Returns
    -------
    ndarray, shape (len(breaks) - 1,), or (len(breaks) - 1, 2) with ``split``, or None
        ``1/2 integral of H_u^T H_uu^-1 H_u`` on each segment, by Gauss-Legendre
        quadrature with one point more than the segment has nodes, over the
        controls strictly inside their bounds and with ``H_uu > 0`` (a control on which
        ``H`` is linear, bang-bang or singular, has no such estimate and adds 0).
        None where no adjoint costate exists (path constraints, or the conditions do
        not determine it: :func:`~methods.switches.adjoint_costate`). With ``split``,
        column 0 is the part off the bounds (a polynomial short of the optimal control:
        more nodes remove it) and column 1 the part on a bound the control should leave
        (a junction in the wrong place: moving the knot removes it).
    """
    ocp = sol.ocp
    if ocp is None or ocp.n_u == 0 or ocp.functions().n_g or _on_a_state_bound(sol):
        return None
    t0, tf = sol.t_initial, sol.t_final
    edges = t0 + np.asarray(breaks, dtype=float) * (tf - t0)
    counts = np.histogram(sol.t, bins=edges)[0]
    points, weights, owner = [], [], []
    for k, (a, b) in enumerate(zip(edges[:-1], edges[1:])):
        z, w = np.polynomial.legendre.leggauss(int(max(counts[k], 2)) + 1)
        points.append(a + (b - a) * (z + 1) / 2)
        weights.append(w * (b - a) / 2)
        owner.append(np.full(z.size, k))
    tg, wg, seg = (np.concatenate(v) for v in (points, weights, owner))
    grid = np.unique(np.concatenate([sol.t, tg]))
    lam = adjoint_costate(sol, grid)
    if lam is None:
        return None
    lam = lam[np.searchsorted(grid, tg)]
    lo, hi = (np.asarray(v, dtype=float) for v in ocp.u_bounds)
    x, u = sol.state_at(tg), np.clip(sol.control_at(tg), lo, hi)
    d = _derivative_functions(ocp.functions(), ocp.n_x, ocp.n_u)
    n, p = tg.size, np.repeat(ocp.parameter_vector[:, None], tg.size, axis=1)
    args = (tg, x.T, u.T, lam.T, p)
    Hu, Huu = (np.asarray(d[k].map(n)(*args)).T for k in ("Hu", "Huu"))
    span = np.where(np.isfinite(hi - lo), np.maximum(1.0, np.abs(hi - lo)), 1.0)
    # Where Newton's step -H_u / H_uu stays feasible: off the bounds, or on a bound with
    # the step pointing back inside (a control held on a bound it should leave, as a
    # saturated arc fixed one segment too far does).
    at_lo, at_hi = u <= lo + ACTIVE_TOL * span, u >= hi - ACTIVE_TOL * span
    off = (Huu > 0) & ~at_lo & ~at_hi
    held = (Huu > 0) & ((at_lo & (Hu < 0)) | (at_hi & (Hu > 0)))
    loss = Hu**2 / np.where(Huu > 0, Huu, 1.0)
    parts = [0.5 * np.sum(np.where(mask, loss, 0.0), axis=1) for mask in (off, held)]
    if not all(np.all(np.isfinite(v)) for v in parts):
        return None
    out = np.column_stack([np.bincount(seg, weights=wg * v, minlength=len(breaks) - 1) for v in parts])
    return out if split else out.sum(axis=1)


def _on_a_state_bound(sol: Solution) -> bool:
    """Whether a state touches one of its bounds: there the bound's multiplier enters
    the adjoint equation, which :func:`~methods.switches.adjoint_costate` leaves out."""
    lo, hi = (np.asarray(v, dtype=float) for v in sol.ocp.x_bounds)
    x = np.asarray(sol.x, dtype=float)
    tol_lo, tol_hi = (ACTIVE_TOL * np.maximum(1.0, np.abs(np.where(np.isfinite(v), v, 0.0))) for v in (lo, hi))
    return bool(np.any(x <= lo + tol_lo) or np.any(x >= hi - tol_hi))
