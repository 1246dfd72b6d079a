"""Pseudospectral (orthogonal collocation) transcriptions: LGL, LG, LGR and CGL.

The family differs only in data, as the Runge-Kutta family does in its tableau:
which points carry the state polynomial, which of them are collocated, the
quadrature weights, and whether the final state follows from quadrature (LG).
:class:`Pseudospectral` holds the one transcription; each registered method only
names its scheme.

On segment ``k`` of ``K`` equal mesh intervals (``segments=K``), time maps to
``tau in [-1, 1]`` by ``t = (k + (tau + 1)/2) t_f / K``, and the defects are

    sum_j D_ij X_j - h f(t_i, X_i, U_i) = 0,   h = t_f / (2K),

at the collocation points ``i``; the running cost is ``h sum_i w_i L_i``. States are
shared at the joins (continuity), controls are per segment.

References
----------
.. [1] F. Fahroo, I. M. Ross, "Costate estimation by a Legendre pseudospectral
   method", J. Guidance, Control, and Dynamics 24(2), 2001.
.. [2] D. A. Benson et al., "Direct trajectory optimization and costate estimation
   via an orthogonal collocation method", JGCD 29(6), 2006.
.. [3] D. Garg et al., "A unified framework for the numerical solution of optimal
   control problems using pseudospectral methods", Automatica 46(11), 2010.
.. [4] N. Yingge, M. Xiangyan, "Optimal motion planning of hopping robot based on
   pseudospectral method during flight phase" (the paper hopstudy reproduces), Sec. 3.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, ClassVar

import casadi as ca
import numpy as np

from . import nodes as nodes_mod
from .base import DirectMethod, NLPBuilder, Option

__all__ = ["Scheme", "Pseudospectral", "LGL", "LG", "LGR", "CGL", "PiecewisePolynomial"]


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

    def segment(self, n: int):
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
        D = nodes_mod.differentiation_matrix(pts[poly], at=pts[colloc])
        return {"pts": pts, "colloc": colloc, "poly": poly, "w": w, "D": D}


class PiecewisePolynomial:
    """Lagrange interpolation on each of ``K`` equal segments of ``[0, t_f]``.

    Parameters
    ----------
    t_final : float
        s.
    tau : list of ndarray
        Interpolation points on [-1, 1], one array per segment.
    values : list of ndarray
        Values at those points, shape (len(tau_k), n), one per segment.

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

    def __init__(self, t_final, tau, values):
        self.t_final = float(t_final)
        self.K = len(tau)
        self.n = np.asarray(values[0]).shape[1]
        self._tau = [np.asarray(tk, dtype=float) for tk in tau]
        self._v = [nodes_mod.barycentric_weights(tk) for tk in self._tau]
        self._y = [np.asarray(vk, dtype=float) for vk in values]

    def __call__(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        s = t * (self.K / self.t_final)
        k = np.minimum(s.astype(int), self.K - 1)
        tau = 2.0 * (s - k) - 1.0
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
        s = t * self.K / self.t_final
        j = min(int(s), self.K - 1)
        diff = (2.0 * (s - j) - 1.0) - self._tau[j]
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


class Pseudospectral(DirectMethod):
    """Orthogonal collocation with a global (or piecewise, ``segments > 1``) polynomial.

    Options
    -------
    nodes : int
        Collocation points per segment (default 40).
    segments : int
        Equal mesh intervals (default 1: a global polynomial).

    Plus the common options (``tol``, ``max_iter``, ``verify_tol``, ``verify``,
    ``verbose``, ``ipopt``).

    Notes
    -----
    IPOPT runs with ``mumps_scaling=0``: a global differentiation matrix makes the
    KKT system nearly dense, and MUMPS's automatic scaling (its default, 77) then
    costs as much as the factorisation itself at every iteration. Off, a 40-node
    re-solve of the hopper takes about 40 % less time with the same iterates
    (``benchmarks/ipopt_timing.py --ipopt mumps_scaling=77`` shows the difference);
    the sparse transcriptions keep IPOPT's default, where scaling off gains nothing.

    Extras: ``extras["defect_multipliers"]`` (the NLP multipliers of the defects,
    shape (K, n_colloc, n_x)).
    """

    scheme: ClassVar[Scheme]
    #: ``lambda_i = -nu_i / w_i`` maps defect multipliers to the costate (derivation in
    #: :meth:`_costate`); schemes without a published mapping set this False.
    has_costate: ClassVar[bool] = True
    ipopt_defaults = {"mumps_scaling": 0}

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        if "scheme" in cls.__dict__:
            m = cls.scheme.min_nodes
            cls.options = {
                **DirectMethod.options,
                "nodes": Option(40, int, lambda v: v >= m, f"an integer >= {m}", "collocation points per segment"),
                "segments": Option(1, int, lambda v: v >= 1, "an integer >= 1", "mesh intervals"),
            }

    def _transcribe(self, b: NLPBuilder):
        ocp, fns = b.ocp, b.fns
        n, K = self.opts["nodes"], self.opts["segments"]
        seg = self.scheme.segment(n)
        pts, colloc, poly, w, D = seg["pts"], seg["colloc"], seg["poly"], seg["w"], seg["D"]
        m = len(pts) - 1  # state rows each segment adds (its end is the next one's start)
        s = np.concatenate([(k + (pts[:-1] + 1) / 2) / K for k in range(K)] + [[1.0]])
        X = b.variable("X", K * m + 1, ocp.n_x, "x", s=s, initial=True, final=True)
        s_u = np.concatenate([(k + (pts[colloc] + 1) / 2) / K for k in range(K)])
        U = b.variable("U", K * len(colloc), ocp.n_u, "u", s=s_u)
        h = b.tf / (2 * K)
        nc = len(colloc)
        f_map, L_map, g_map = (fn.map(nc) for fn in (fns.f, fns.L, fns.g))
        Dm = ca.DM(D)
        cost = 0
        for k in range(K):
            Xk = X[k * m:(k + 1) * m + 1, :]
            Uk = U[k * nc:(k + 1) * nc, :]
            Xc = Xk[colloc.tolist(), :]
            tk = b.tf * ca.DM(s_u[k * nc:(k + 1) * nc]).T
            F = f_map(tk, Xc.T, Uk.T, ca.repmat(b.pvec, 1, nc))  # (n_x, nc)
            b.constrain(-h * F.T, linear=Dm @ Xk[poly.tolist(), :], name="defect")
            cost = cost + h * (L_map(tk, Xc.T, Uk.T, ca.repmat(b.pvec, 1, nc)) @ ca.DM(w))
            if self.scheme.end_by_quadrature:
                b.constrain(Xk[-1, :].T - Xk[0, :].T - h * (F @ ca.DM(w)), name="end")
            if fns.n_g:
                b.constrain(g_map(tk, Xc.T, Uk.T, ca.repmat(b.pvec, 1, nc)), 0.0, np.inf, name="path")
        b.add_cost(cost)
        b.mayer(X[-1, :].T)
        return {"seg": seg, "K": K, "m": m, "s": s, "s_u": s_u}

    def _unpack(self, b, layout, w, lam_g, tf, p):
        seg, K, m = layout["seg"], layout["K"], layout["m"]
        pts, colloc, poly = seg["pts"], seg["colloc"], seg["poly"]
        X, U = b.value("X", w), b.value("U", w)
        nc = len(colloc)
        t = layout["s"] * tf
        Xs = [X[k * m:(k + 1) * m + 1] for k in range(K)]
        Us = [U[k * nc:(k + 1) * nc] for k in range(K)]
        state = PiecewisePolynomial(tf, [pts[poly]] * K, [Xk[poly] for Xk in Xs])
        control = PiecewisePolynomial(tf, [pts[colloc]] * K, Us)
        u_nodes = control(t)
        # Where a node is collocated, report the NLP's own control, not the interpolant's.
        for k in range(K):
            u_nodes[k * m + colloc[colloc < m]] = Us[k][colloc < m]
        if m in colloc:  # the last point of the last segment (LGL, CGL)
            u_nodes[-1] = Us[-1][-1]
        nu = np.stack([lam_g[a:b_].reshape(b.ocp.n_x, nc).T for a, b_ in b.constraint_rows("defect")])
        nu_end = [lam_g[a:b_] for a, b_ in b.constraint_rows("end")]
        costate = self._costate(seg, nu, nu_end, K, m) if self.has_costate else None
        return {
            "t": t, "x": X, "u": u_nodes, "costate": costate,
            "state_interpolant": state, "control_interpolant": control,
            "breakpoints": np.linspace(0.0, tf, K + 1),
            "extras": {"defect_multipliers": nu},
        }

    def _costate(self, seg, nu, nu_end, K, m):
        """Costate at the state nodes from the defect multipliers.

        With the NLP Lagrangian ``J + sum_i nu_i^T (sum_j D_ij X_j - h f_i)``,
        stationarity in ``U_i`` gives ``L_u - (nu_i / w_i) f_u = 0``; the continuous
        condition ``L_u + lambda^T f_u = 0`` then maps ``lambda_i = -nu_i / w_i`` at
        the collocation points. Gauss adds the end constraint's multiplier ``nu_f``:
        ``lambda_i = -(nu_i / w_i + nu_f)``, ``lambda(t_f) = -nu_f`` and
        ``lambda(t_0) = D_{:,0}^T nu - nu_f`` [2]. Non-collocated ends of Radau use
        ``lambda(t_f) = -D_{:,end}^T nu`` [3].
        """
        colloc, w, D = seg["colloc"], seg["w"], seg["D"]
        n_x = nu.shape[2]
        lam = np.full((K * m + 1, n_x), np.nan)
        for k in range(K):
            lk = -nu[k] / w[:, None]
            if self.scheme.end_by_quadrature:
                lk = lk - nu_end[k][None, :]
                lam[k * m] = D[:, 0] @ nu[k] - nu_end[k]
                if k == K - 1:
                    lam[-1] = -nu_end[k]
            rows = k * m + colloc
            keep = rows < (k + 1) * m if k < K - 1 else np.ones_like(rows, dtype=bool)
            lam[rows[keep]] = lk[keep]
            if k == K - 1 and self.scheme.append_end and not self.scheme.end_by_quadrature:
                lam[-1] = -D[:, -1] @ nu[k]
        return lam


class LGL(Pseudospectral):
    """Legendre-Gauss-Lobatto pseudospectral method (the paper's, Section 3).

    ``nodes`` LGL points per segment, all collocated, including both ends [1]. The
    differentiation matrix has ``D_00 = -N(N+1)/4`` and ``D_NN = +N(N+1)/4``
    (the paper's Eq. (15) misprints both signs).
    """

    name = "lgl"
    scheme = Scheme(nodes_mod.lgl, min_nodes=2)


class LG(Pseudospectral):
    """Gauss pseudospectral method (Benson, Huntington): collocation at ``nodes`` LG
    points, the state polynomial also through ``-1``, the end state by Gauss
    quadrature of the dynamics [2]."""

    name = "lg"
    scheme = Scheme(nodes_mod.lg, prepend_start=True, append_end=True, end_by_quadrature=True, min_nodes=2)


class LGR(Pseudospectral):
    """Radau pseudospectral method (Garg, Rao; GPOPS-II): collocation at ``nodes`` LGR
    points including ``-1``, the final point ``+1`` on the state polynomial but not
    collocated [3]."""

    name = "lgr"
    scheme = Scheme(nodes_mod.lgr, append_end=True, min_nodes=2)


class CGL(Pseudospectral):
    """Chebyshev-Gauss-Lobatto pseudospectral method: collocation at ``nodes`` CGL
    points with Clenshaw-Curtis quadrature weights.

    No costate estimate: the KKT conditions of this transcription discretise the
    costate equation with the operator ``-(w_i / w_j) D_ji``, which with
    Clenshaw-Curtis weights is inconsistent (its error falls like 1/N, against
    machine precision for LGL), so there is no mapping to publish. The same
    inconsistency makes the controls converge only algebraically (about N^-2) on
    smooth problems, while the cost still converges fast (tests/test_convergence.py
    records both).
    """

    name = "cgl"
    scheme = Scheme(nodes_mod.cgl, min_nodes=2)
    has_costate = False
