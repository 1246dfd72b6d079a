"""A peer's answer as a ``methods.Solution`` for hopstudy's verification: nodes and interpolants between them."""

from __future__ import annotations

import numpy as np


class PiecewiseLagrange:
    """Piecewise polynomials: on each segment the Lagrange polynomial through that
    segment's nodes (how pseudospectral tools such as pycollo and dymos represent
    states and controls). ``segments`` is a list of ``(t_nodes, values)``; ``ends``
    the segments' right ends in s (default: each one's last node; a Radau or Gauss
    control has no node at its segment's end)."""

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


class PiecewiseConstant:
    """``u(t) = u_k`` on ``[t_k, t_{k+1})`` (rockit's controls)."""

    def __init__(self, grid, values):
        self.grid, self.values = np.asarray(grid, dtype=float), np.asarray(values, dtype=float)

    def __call__(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.clip(np.searchsorted(self.grid, t, side="right") - 1, 0, self.values.shape[0] - 1)
        return self.values[k]


class HermiteState:
    """Cubic Hermite state between grid points with slopes ``f(x, u)`` from each
    interval's own (constant) control: for tools whose states are only known on the
    grid (rockit). Only ``max_state_deviation`` depends on it, not the terminal
    error or the cost."""

    def __init__(self, ocp, grid, x, u_const):
        fns, p = ocp.functions(), ocp.parameter_vector
        self.t, self.x = np.asarray(grid, dtype=float), np.asarray(x, dtype=float)
        n = self.t.size - 1
        f = fns.f.map(n)
        uk = np.asarray(u_const[:n], dtype=float).T
        P = np.repeat(p[:, None], n, axis=1)
        self.f0 = np.asarray(f(self.t[:-1][None, :], self.x[:-1].T, uk, P)).T
        self.f1 = np.asarray(f(self.t[1:][None, :], self.x[1:].T, uk, P)).T

    def __call__(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 2)
        h = (self.t[k + 1] - self.t[k])[:, None]
        s = (t - self.t[k])[:, None] / h
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        return h00 * self.x[k] + h10 * h * self.f0[k] + h01 * self.x[k + 1] + h11 * h * self.f1[k]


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
