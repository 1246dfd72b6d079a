"""The pseudospectral family's polynomials: each segment's points and derivative, and a solution's interpolant.

A :class:`Scheme` is the data that distinguishes one pseudospectral method (its
collocation points, which of them carry the state polynomial, its quadrature
weights and differentiation matrix on a segment); a :class:`PiecewisePolynomial`
evaluates the state or control polynomials of a solved transcription, segment by
segment, in barycentric form.
"""

from __future__ import annotations

import dataclasses
from typing import Callable

import numpy as np

from .interpolation import barycentric_weights, differentiation_matrix

__all__ = ["Scheme", "PiecewisePolynomial"]


@dataclasses.dataclass(frozen=True)
class Scheme:
    """The data that distinguishes one pseudospectral method.

    Attributes
    ----------
    points : callable
        ``points(n) -> (tau, w)``: the ``n`` collocation points on [-1, 1] and their
        quadrature weights (from :mod:`methods.nodes`).
    prepend_start, append_end : bool
        Whether the state support adds ``-1`` (LG) or ``+1`` (LG, LGR) to the
        collocation points.
    end_by_quadrature : bool
        The end state is not on the state polynomial but ``X_0 + h sum w_i f_i``
        (Gauss pseudospectral).
    min_nodes : int
        Smallest admissible ``nodes``.
    """

    points: Callable
    prepend_start: bool = False
    append_end: bool = False
    end_by_quadrature: bool = False
    min_nodes: int = 2

    def segment(self, n: int) -> dict:
        """Points of one segment on [-1, 1] and how they are used.

        Returns
        -------
        dict
            ``pts`` (all state points, from -1 to +1), ``colloc`` (indices of the
            collocation points in ``pts``), ``poly`` (indices of the state
            polynomial's points), ``w`` (weights at the collocation points) and
            ``D`` (derivative of the state polynomial at the collocation points,
            shape (len(colloc), len(poly))).
        """
        tau, w = self.points(n)
        pts = np.concatenate([[-1.0] if self.prepend_start else [], tau, [1.0] if self.append_end else []])
        colloc = np.arange(n) + (1 if self.prepend_start else 0)
        poly = np.arange(len(pts) - 1) if self.end_by_quadrature else np.arange(len(pts))
        D = differentiation_matrix(pts[poly], at=pts[colloc])
        return {"pts": pts, "colloc": colloc, "poly": poly, "w": w, "D": D}


class PiecewisePolynomial:
    """Lagrange interpolation on each segment of ``[t0, t0 + t_final]``.

    Parameters
    ----------
    t_final : float
        The span in s (the duration of a phase).
    tau : list of ndarray
        Interpolation points on [-1, 1], one array per segment.
    values : list of ndarray
        Values at those points, shape (len(tau_k), n), one per segment.
    breaks : array_like, optional
        Segment boundaries as fractions of ``t_final`` (from 0 to 1, one more than
        segments); default equal segments.
    t0 : float, optional
        Start in s (default 0; a later phase of a multi-phase problem starts later).

    Notes
    -----
    Evaluation uses the second (true) barycentric formula [5], stable for the high
    degrees pseudospectral methods use; it is written out here rather than through
    ``scipy.interpolate.BarycentricInterpolator`` because re-integration calls it
    once per integrator stage with a single time, where scipy's per-call overhead
    dominated the whole verification. At a join the right segment is used (the left
    one at ``t_f``).

    References
    ----------
    .. [5] J.-P. Berrut, L. N. Trefethen, "Barycentric Lagrange interpolation",
       SIAM Review 46(3), 2004.
    """

    def __init__(self, t_final, tau, values, breaks=None, t0=0.0):
        self.t_final = float(t_final)
        self.K = len(tau)
        self.n = np.asarray(values[0]).shape[1]
        fractions = np.linspace(0.0, 1.0, self.K + 1) if breaks is None else np.asarray(breaks, dtype=float)
        self._t = t0 + fractions * self.t_final
        self._scale = 2.0 / np.diff(self._t)
        self._tau = [np.asarray(tk, dtype=float) for tk in tau]
        self._v = [barycentric_weights(tk) for tk in self._tau]
        self._y = [np.asarray(vk, dtype=float) for vk in values]

    def _where(self, t):
        k = np.clip(np.searchsorted(self._t, t, side="right") - 1, 0, self.K - 1)
        return k, (t - self._t[k]) * self._scale[k] - 1.0

    def __call__(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k, tau = self._where(t)
        if t.size == 1:  # the integrator's case: skip the grouping
            return self._segment(int(k[0]), tau)
        out = np.empty((t.size, self.n))
        for j in np.unique(k):
            m = k == j
            out[m] = self._segment(j, tau[m])
        return out

    def point(self, t: float) -> np.ndarray:
        """The value at one time ``t`` in s, shape (n,): the same formula without the
        array bookkeeping, for re-integration (``Solution.state_at`` and
        ``control_at`` use it for a scalar time)."""
        j, tau = self._where(t)
        j = int(j)
        diff = tau - self._tau[j]
        k = np.abs(diff).argmin()
        if diff[k] == 0.0:  # at a node the formula is 0/0; take the value
            return self._y[j][k].copy()
        c = self._v[j] / diff
        return (c @ self._y[j]) / c.sum()

    def _segment(self, j, tau):
        diff = tau[:, None] - self._tau[j][None, :]
        exact = diff == 0.0
        if exact.any():  # at a node the formula is 0/0; take the value
            hit = exact.any(axis=1)
            diff[exact] = 1.0
            c = self._v[j] / diff
            c[hit] = exact[hit]
        else:
            c = self._v[j] / diff
        return (c @ self._y[j]) / c.sum(axis=1, keepdims=True)
