"""A peer's answer as a ``methods.Solution`` for hopstudy's verification: nodes and interpolants between them."""

from __future__ import annotations

import numpy as np


class PiecewiseLagrange:
    """Piecewise polynomials: on each segment the Lagrange polynomial through that
    segment's nodes (how pseudospectral tools such as pycollo and dymos represent
    states and controls). ``segments`` is a list of ``(t_nodes, values)``; ``ends``
    the segments' right ends in s (default: each one's last node; a Radau or Gauss
    control has no node at its segment's end). scipy has no piecewise class for it:
    a ``BarycentricInterpolator`` per segment, each time sent to its segment."""

    def __init__(self, segments, ends=None):
        from scipy.interpolate import BarycentricInterpolator

        self.ends = np.array([seg[0][-1] for seg in segments] if ends is None else ends, dtype=float)
        self.polys = [BarycentricInterpolator(t, v, axis=0) for t, v in segments]

    def __call__(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.clip(np.searchsorted(self.ends, t, side="left"), 0, len(self.polys) - 1)
        out = np.empty((t.size, np.asarray(self.polys[0](t[:1])).reshape(1, -1).shape[1]))
        for j in np.unique(k):
            out[k == j] = np.asarray(self.polys[j](t[k == j])).reshape(-1, out.shape[1])
        return out


def piecewise_constant(grid, values):
    """``u(t) = u_k`` on ``[t_k, t_{k+1})`` (rockit's controls), ``values`` one row per
    grid point; before the grid the first row, from its end on the last: scipy's
    ``interp1d(kind="previous")``."""
    from scipy.interpolate import interp1d

    values = np.asarray(values, dtype=float)
    return interp1d(
        np.asarray(grid, dtype=float),
        values,
        kind="previous",
        axis=0,
        bounds_error=False,
        fill_value=(values[0], values[-1]),
        assume_sorted=True,
    )


def hermite_state(ocp, grid, x, u_const):
    """Cubic Hermite state between grid points with slopes ``f(x, u)`` from each
    interval's own (constant) control: for tools whose states are only known on the
    grid (rockit). Only ``max_state_deviation`` depends on it, not the terminal
    error or the cost.

    A ``scipy.interpolate.BPoly``: on interval k the cubic's Bernstein coefficients are
    ``x_k``, ``x_k + h f0_k / 3``, ``x_{k+1} - h f1_k / 3`` and ``x_{k+1}``, with ``f0_k``
    and ``f1_k`` the slopes at its two ends. Not ``CubicHermiteSpline``, which takes one
    slope per grid point: here the intervals either side of a point have their own."""
    from scipy.interpolate import BPoly

    fns, p = ocp.functions(), ocp.parameter_vector
    t, x = np.asarray(grid, dtype=float), np.asarray(x, dtype=float)
    n = t.size - 1
    f = fns.f.map(n)
    uk = np.asarray(u_const[:n], dtype=float).T
    P = np.repeat(p[:, None], n, axis=1)
    f0 = np.asarray(f(t[:-1][None, :], x[:-1].T, uk, P)).T
    f1 = np.asarray(f(t[1:][None, :], x[1:].T, uk, P)).T
    h = np.diff(t)[:, None]
    return BPoly(np.stack([x[:-1], x[:-1] + h * f0 / 3, x[1:] - h * f1 / 3, x[1:]]), t)


def _segments_from(t, x, u, ends=None):
    """Split node arrays into segments, at repeated times (dymos) or at ``ends``."""
    t = np.asarray(t, dtype=float).ravel()
    if ends is None:
        cuts = np.flatnonzero(np.diff(t) <= 1e-14 * max(1.0, t[-1])) + 1
        bounds = np.concatenate([[0], cuts, [t.size]])
        segs = [(a, b) for a, b in zip(bounds[:-1], bounds[1:])]
    else:
        segs = ends
    return [(t[a:b], x[a:b]) for a, b in segs], [(t[a:b], u[a:b]) for a, b in segs]


def peer_solution(ocp, name, t, x, u, cost, success, status, state_fn, control_fn, breakpoints):
    """A ``methods.Solution`` from a peer's nodes and interpolants (for ``verify``)."""
    from methods import Solution

    t = np.asarray(t, dtype=float).ravel()
    keep = np.concatenate([[True], np.diff(t) > 1e-14 * max(1.0, t[-1])])
    return Solution(
        success=bool(success),
        status=str(status),
        cost=float(cost),
        t=t[keep],
        x=np.asarray(x, dtype=float)[keep],
        u=np.asarray(u, dtype=float)[keep],
        t_final=float(t[-1]),
        costate=None,
        stats={},
        method=name,
        ocp=ocp,
        state_interpolant=state_fn,
        control_interpolant=control_fn,
        breakpoints=np.asarray(breakpoints, dtype=float),
    )
