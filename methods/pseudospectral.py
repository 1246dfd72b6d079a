"""Pseudospectral (orthogonal collocation) transcriptions: LGL, LG, LGR and CGL.

The family differs only in data, as the Runge-Kutta family does in its tableau:
which points carry the state polynomial, which of them are collocated, the
quadrature weights, and whether the final state follows from quadrature (LG).
:class:`Pseudospectral` holds the one transcription; each registered method only
names its scheme (:class:`methods.polynomial.Scheme`).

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
from typing import ClassVar

import casadi as ca
import numpy as np

from . import nodes as nodes_mod
from .direct import DirectMethod
from .interpolation import interpolation_matrix
from .nlp import NLPBuilder
from .options import Option, mesh_options
from .mesh import Mesh
from .polynomial import PiecewisePolynomial, Scheme

__all__ = ["Pseudospectral", "LGL", "LG", "LGR", "CGL"]


class Pseudospectral(DirectMethod):
    """Orthogonal collocation with a global (or piecewise, ``segments > 1``) polynomial.

    Options
    -------
    nodes : int or list of int
        Collocation points per segment (default 40), or one count per segment.
    segments : int or list of float
        Equal mesh intervals (default 1: a global polynomial), or the breakpoints
        in [0, 1] (fractions of the final time, from 0 to 1).
    mesh : {"fixed", "adaptive"}
        ``"adaptive"``: hp refinement from the mesh above (:mod:`methods.mesh`).
    control_bounds_between : bool or None
        Bound the control polynomial also midway between its points and at the
        segment ends (extra variables tied to it by linear constraints). Default
        None: on adaptive meshes, off on fixed ones (the published transcriptions).

    Plus the common options (``tol``, ``max_iter``, ``verify_tol``, ``verify``,
    ``verbose``, ``ipopt``) and the refinement's (``mesh_tol``, ``max_mesh_iterations``,
    ``mesh_min_nodes``, ``mesh_max_nodes``).

    Notes
    -----
    IPOPT runs with ``mumps_scaling=0``: a global differentiation matrix makes the
    KKT system nearly dense, and MUMPS's automatic scaling (its default, 77) then
    costs as much as the factorisation itself at every iteration. Off, a 40-node
    re-solve of the hopper takes about 40 % less time with the same iterates
    (``benchmarks/ipopt_timing.py --ipopt mumps_scaling=77`` shows the difference);
    the sparse transcriptions keep IPOPT's default, where scaling off gains nothing.

    The control is one polynomial per segment through its collocation points, so
    where the optimal control saturates it overshoots the bound between nodes, and
    the clipped control that verification applies then misses the end state (on the
    hopper at ``u_max = 15``: by about 1e-3 rad on one 40-node polynomial). Such a
    problem verifies with segment breaks at the switching times, which
    ``mesh="adaptive"`` places.

    Extras: ``extras["defect_multipliers"]`` (the NLP multipliers of the defects, one
    array (n_colloc_k, n_x) per segment).
    """

    scheme: ClassVar[Scheme]
    #: ``lambda_i = -nu_i / w_i`` maps defect multipliers to the costate (derivation in
    #: :meth:`_costate`); schemes without a published mapping set this False.
    has_costate = True
    rank = 4
    adaptive_mesh = True
    ipopt_defaults = {"mumps_scaling": 0}
    mesh_order = None  # the ph rule of methods.mesh.refine

    @property
    def bounds_between_nodes(self) -> bool:
        """Option ``control_bounds_between``, whose default (None) means: on adaptive meshes."""
        v = self.opts["control_bounds_between"]
        return self.adaptive if v is None else v

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        if "scheme" in cls.__dict__:
            m = cls.scheme.min_nodes
            cls.min_nodes = m
            cls.options = {
                **DirectMethod.options,
                **mesh_options(m, 40, "collocation points per segment"),
                "knots": Option(
                    None,
                    (str, list, tuple, type(None)),
                    _knots_check,
                    'None, one of "fixed", "free", or one entry per interior break: None (fixed) or a bracket [lo, hi]',
                    'segment breaks as decision variables: "free" lets the NLP place every interior break of '
                    "`segments` within the midpoints to its neighbours (Ross and Fahroo's soft knots); a list "
                    "gives each break's bracket (fractions of the final time) or None for a fixed break. "
                    'Adaptive meshes: "free" puts free knots at the switches, "fixed" places breaks at the '
                    "estimated switches; None: fixed on fixed meshes, free at the switches on adaptive ones",
                ),
                "bound_arcs": Option(
                    None,
                    (list, tuple, type(None)),
                    _bound_arcs_check,
                    "None, or one list per segment with one of -1, 0, +1 per control",
                    "fix a control to its upper (+1) or lower (-1) bound on a segment (an arc known to be "
                    "saturated: adaptive meshes set it, so a free knot at the arc's end finds the switch)",
                ),
                "state_arcs": Option(
                    None,
                    (list, tuple, type(None)),
                    _bound_arcs_check,
                    "None, or one list per segment with one of -1, 0, +1 per state",
                    "hold a state on its upper (+1) or lower (-1) bound over a segment (an arc on a state bound: "
                    "adaptive meshes set it, so free knots at the arc's ends find its junctions)",
                ),
                "control_bounds_between": Option(
                    None,
                    (bool, type(None)),
                    None,
                    "True, False or None",
                    "also bound the control polynomial midway between its points and at the segment ends "
                    "(None: on adaptive meshes only), so it cannot overshoot a bound there",
                ),
            }

    def __init__(self, **options):
        super().__init__(**options)
        knots = self.opts["knots"]
        if knots == "free":
            self.mesh = self.mesh.with_free_knots()
        elif isinstance(knots, (list, tuple)):
            self.mesh = Mesh(
                self.mesh.breaks,
                self.mesh.nodes,
                tuple(None if k is None else (float(k[0]), float(k[1])) for k in knots),
            )
        if self.opts["bound_arcs"] is not None:
            self.mesh = dataclasses.replace(
                self.mesh, bound_arcs=tuple(tuple(int(v) for v in r) for r in self.opts["bound_arcs"])
            )
            self.opts["bound_arcs"] = [list(r) for r in self.mesh.bound_arcs] or None
        if self.opts["state_arcs"] is not None:
            self.mesh = dataclasses.replace(
                self.mesh, state_arcs=tuple(tuple(int(v) for v in r) for r in self.opts["state_arcs"])
            )
            self.opts["state_arcs"] = [list(r) for r in self.mesh.state_arcs] or None
        # One spelling per mesh, so equal meshes share one built NLP.
        if self.mesh.knots:
            self.opts["knots"] = [None if k is None else list(k) for k in self.mesh.knots]

    def _transcribe(self, b: NLPBuilder):
        ocp, fns = b.ocp, b.fns
        mesh = self.mesh
        segs = [self.scheme.segment(n) for n in mesh.nodes]
        breaks = np.asarray(mesh.breaks)
        s, s_u = _node_fractions(segs, breaks)  # at the knots' estimates: where guesses are sampled
        X = b.variable("X", s.size, ocp.n_x, "x", s=s, initial=True, final=True)
        U = b.variable("U", sum(len(v) for v in s_u), ocp.n_u, "u", s=np.concatenate(s_u))
        brk = _break_symbols(b, mesh)
        cost = 0
        x0 = u0 = 0
        for k, sg in enumerate(segs):
            colloc, poly, w = sg["colloc"], sg["poly"], sg["w"]
            m, nc = len(sg["pts"]) - 1, len(colloc)
            Xk = X[x0 : x0 + m + 1, :]
            Uk = U[u0 : u0 + nc, :]
            x0, u0 = x0 + m, u0 + nc
            Xc = Xk[colloc.tolist(), :]
            # A control collocated at a segment's end stays free there: with both ends
            # collocated (LGL, CGL) and every control fixed, the defects would outnumber
            # the free states.
            ends = (
                [j for j, c in enumerate(colloc) if sg["pts"][c] in (-1.0, 1.0)]
                if self.scheme.points in (nodes_mod.lgl, nodes_mod.cgl)
                else []
            )
            pinned = [u0 - nc + j for j in range(nc) if j not in ends]
            for i, side in enumerate(mesh.bound_arcs[k] if mesh.bound_arcs else ()):
                if side:
                    b.pin(U, pinned, i, side)
            for i, side in enumerate(mesh.state_arcs[k] if mesh.state_arcs else ()):
                if side:
                    b.pin(X, range(x0 - m, x0 + 1), i, side)
            h = b.tf * (brk[k + 1] - brk[k]) / 2
            tk = b.times(brk[k] + (brk[k + 1] - brk[k]) * ca.DM((sg["pts"][colloc] + 1) / 2).T)
            args = (tk, Xc.T, Uk.T, ca.repmat(b.pvec, 1, nc))
            F = fns.f.map(nc)(*args)  # (n_x, nc)
            b.constrain(-h * F.T, linear=ca.DM(sg["D"]) @ Xk[poly.tolist(), :], name="defect")
            cost = cost + h * (fns.L.map(nc)(*args) @ ca.DM(w))
            if self.scheme.end_by_quadrature:
                b.constrain(Xk[-1, :].T - Xk[0, :].T - h * (F @ ca.DM(w)), name="end")
            if fns.n_g:
                b.constrain(fns.g.map(nc)(*args), 0.0, np.inf, name="path")
            if self.bounds_between_nodes and ocp.n_u:
                # The control polynomial at the points between the collocation points
                # (and the segment's ends), as variables that carry the control bounds.
                pts_u = sg["pts"][colloc]
                knots = np.unique(np.concatenate([[-1.0], pts_u, [1.0]]))
                between = [knots[:-1] + (knots[1:] - knots[:-1]) * f for f in CHECK_FRACTIONS]
                check = np.setdiff1d(np.concatenate(between + [knots]), pts_u)
                V = b.variable(
                    f"U_between_{k}",
                    check.size,
                    ocp.n_u,
                    "u",
                    s=breaks[k] + (check + 1) / 2 * (breaks[k + 1] - breaks[k]),
                )
                b.constrain(-V, linear=ca.DM(interpolation_matrix(pts_u, check)) @ Uk, name="control_between")
        b.add_cost(cost)
        b.mayer(X[-1, :].T)
        return {"segs": segs}

    def _unpack(self, b, layout, w, lam_g, tf, p, t0=0.0):
        segs, mesh = layout["segs"], self.mesh
        X, U = b.value("X", w), b.value("U", w)
        breaks = np.asarray(mesh.breaks)
        if mesh.free:
            breaks[mesh.free] = b.value("knots", w).ravel()
        t = t0 + _node_fractions(segs, breaks)[0] * tf
        Xs, Us, u_nodes = [], [], []
        x0 = u0 = 0
        for sg in segs:
            m, nc = len(sg["pts"]) - 1, len(sg["colloc"])
            Xs.append(X[x0 : x0 + m + 1])
            Us.append(U[u0 : u0 + nc])
            x0, u0 = x0 + m, u0 + nc
        state = PiecewisePolynomial(
            tf, [sg["pts"][sg["poly"]] for sg in segs], [Xk[sg["poly"]] for Xk, sg in zip(Xs, segs)], breaks, t0
        )
        control = PiecewisePolynomial(tf, [sg["pts"][sg["colloc"]] for sg in segs], Us, breaks, t0)
        # Where a node is collocated, report the NLP's own control, not the interpolant's.
        row = 0
        for k, (sg, Uk) in enumerate(zip(segs, Us)):
            m, colloc = len(sg["pts"]) - 1, sg["colloc"]
            uk = control(t[row : row + m])
            uk[colloc[colloc < m]] = Uk[colloc < m]
            u_nodes.append(uk)
            row += m
        last = control(t[-1:])
        if len(segs[-1]["pts"]) - 1 in segs[-1]["colloc"]:  # the last point of the last segment (LGL, CGL)
            last = Us[-1][-1:]
        u_nodes = np.vstack(u_nodes + [last])
        n_x = b.ocp.n_x
        nu = [lam_g[a:b_].reshape(n_x, (b_ - a) // n_x).T for a, b_ in b.constraint_rows("defect")]
        nu_end = [lam_g[a:b_] for a, b_ in b.constraint_rows("end")]
        costate = self._costate(segs, nu, nu_end, X.shape[0]) if self.has_costate else None
        return {
            "t": t,
            "x": X,
            "u": u_nodes,
            "costate": costate,
            "state_interpolant": state,
            "control_interpolant": control,
            "breakpoints": t0 + breaks * tf,
            "extras": {
                "defect_multipliers": nu,
                **({"knots": [float(breaks[j]) for j in mesh.free]} if mesh.free else {}),
            },
        }

    def _costate(self, segs, nu, nu_end, rows):
        """Costate at the state nodes from the defect multipliers.

        With the NLP Lagrangian ``J + sum_i nu_i^T (sum_j D_ij X_j - h f_i)``,
        stationarity in ``U_i`` gives ``L_u - (nu_i / w_i) f_u = 0``; the continuous
        condition ``L_u + lambda^T f_u = 0`` then maps ``lambda_i = -nu_i / w_i`` at
        the collocation points. Gauss adds the end constraint's multiplier ``nu_f``:
        ``lambda_i = -(nu_i / w_i + nu_f)``, ``lambda(t_f) = -nu_f`` and
        ``lambda(t_0) = D_{:,0}^T nu - nu_f`` [2]. Non-collocated ends of Radau use
        ``lambda(t_f) = -D_{:,end}^T nu`` [3].
        """
        K = len(segs)
        n_x = nu[0].shape[1]
        lam = np.full((rows, n_x), np.nan)
        start = 0
        for k, sg in enumerate(segs):
            colloc, w, D = sg["colloc"], sg["w"], sg["D"]
            m = len(sg["pts"]) - 1
            lk = -nu[k] / w[:, None]
            if self.scheme.end_by_quadrature:
                lk = lk - nu_end[k][None, :]
                lam[start] = D[:, 0] @ nu[k] - nu_end[k]
                if k == K - 1:
                    lam[-1] = -nu_end[k]
            rows_k = start + colloc
            keep = rows_k < start + m if k < K - 1 else np.ones_like(rows_k, dtype=bool)
            lam[rows_k[keep]] = lk[keep]
            if k == K - 1 and self.scheme.append_end and not self.scheme.end_by_quadrature:
                lam[-1] = -D[:, -1] @ nu[k]
            start += m
        return lam


#: Where ``control_bounds_between`` bounds the control polynomial between two
#: neighbouring control points (fractions of their gap).
CHECK_FRACTIONS = (0.5,)

#: The smallest width of a segment between two free knots, as a fraction of its width
#: at the estimates: keeps every segment's time scaling positive.
MIN_KNOT_GAP = 1e-3


def _knots_check(v) -> bool:
    if v is None:
        return True
    if isinstance(v, str):
        return v in ("fixed", "free")
    return all(
        k is None
        or (
            isinstance(k, (list, tuple))
            and len(k) == 2
            and all(isinstance(e, (int, float)) and np.isfinite(e) for e in k)
        )
        for k in v
    )


def _bound_arcs_check(v) -> bool:
    return v is None or all(isinstance(r, (list, tuple)) and all(e in (-1, 0, 1) for e in r) for r in v)


def _break_symbols(b: NLPBuilder, mesh: Mesh) -> list:
    """The segment breaks as fractions of the final time: numbers at hard knots,
    decision variables (block ``"knots"``, bounded by their brackets) at free ones.

    A free knot enters the time scaling ``(t_{k+1} - t_k) / 2`` of the segments on
    both sides of it, so the NLP moves it to where the solution has its corner
    (Ross and Fahroo's soft knots)."""
    brk = [float(v) for v in mesh.breaks]
    free = mesh.free
    if not free:
        return brk
    lo = np.array([[mesh.knots[j - 1][0]] for j in free])
    hi = np.array([[mesh.knots[j - 1][1]] for j in free])
    T = b.variable("knots", len(free), 1, "free", guess=np.array([[mesh.breaks[j]] for j in free]), lb=lo, ub=hi)
    for i, j in enumerate(free):
        brk[j] = T[i]
    for k in range(len(brk) - 1):
        if k in free and k + 1 in free:  # (a bracket keeps a knot next to a hard break away from it)
            gap = MIN_KNOT_GAP * (mesh.breaks[k + 1] - mesh.breaks[k])
            b.constrain(brk[k + 1] - brk[k], gap, np.inf, name="knot_order")
    return brk


def _node_fractions(segs, breaks):
    """Normalised times of the state rows (each segment adds all its points but the
    last, which is the next segment's first) and, per segment, of its control rows."""
    s = np.concatenate(
        [breaks[k] + (sg["pts"][:-1] + 1) / 2 * (breaks[k + 1] - breaks[k]) for k, sg in enumerate(segs)] + [[1.0]]
    )
    s_u = [breaks[k] + (sg["pts"][sg["colloc"]] + 1) / 2 * (breaks[k + 1] - breaks[k]) for k, sg in enumerate(segs)]
    return s, s_u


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
    smooth_costate = True
    scheme = Scheme(nodes_mod.lg, prepend_start=True, append_end=True, end_by_quadrature=True, min_nodes=2)


class LGR(Pseudospectral):
    """Radau pseudospectral method (Garg, Rao; GPOPS-II): collocation at ``nodes`` LGR
    points including ``-1``, the final point ``+1`` on the state polynomial but not
    collocated [3]."""

    name = "lgr"
    smooth_costate = True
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
