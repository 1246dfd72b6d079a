"""Meshes of the direct transcriptions, and their adaptive refinement.

A :class:`Mesh` splits the normalised horizon ``[0, 1]`` into segments at
``breaks`` and gives each segment a number of ``nodes``: collocation points for the
pseudospectral family, equal intervals for trapezoid and Hermite-Simpson.

:func:`refine` is the refinement step behind ``mesh="adaptive"`` (driven by
:meth:`methods.direct.DirectMethod.solve`):

1. **Error estimate** (:func:`segment_errors`). Each segment is re-integrated from
   the solution's state at its first point with the applied control (the control
   interpolant clipped to its bounds) by verification's re-integrator
   (:func:`methods.solution.reintegrate`: CVODES, or scipy's DOP853), and compared
   with the solution's state interpolant on a dense grid:
   ``e_k = max |x_reint - x| / (1 + max |x|)`` over the segment's points and states.
   This is the estimate of Patterson, Hager & Rao [1] with the integration done by
   an adaptive integrator instead of a higher-degree quadrature, so it serves every
   method family and sees what clipping an overshooting control costs.
2. **Switch placement** (:func:`switch_times`). Where a control enters or leaves a
   bound, a polynomial segment spanning the kink converges only algebraically;
   with a break at the switch each side is smooth. Switches are located between the
   nodes where a control's activity changes, and a break is put there (or the
   nearest break moved there), at every iteration, since the switch moves as the
   mesh improves.
3. **Degree or split** (ph rule of [1]). A segment with ``e_k > tol`` needs about
   ``P = ceil(log(e_k / tol) / log(N_k))`` more points. Pseudospectral: if
   ``N_k + P <= max_nodes`` the degree rises (p), else the segment is split into
   ``max(ceil((N_k + P) / min_nodes), 2)`` equal parts of ``min_nodes`` points (h).
   Local collocation (order ``r``): ``e_k`` is divided by the segment's width (a
   fraction of the final time), so that the errors of many short intervals add up to
   at most ``tol``, and the segment's intervals grow by the factor
   ``(e_k / tol)^(1 / r)``, at most fourfold.

References
----------
.. [1] M. A. Patterson, W. W. Hager, A. V. Rao, "A ph mesh refinement method for
   optimal control", Optimal Control Applications and Methods 36(4), 398-421, 2015.
.. [2] F. Liu, W. W. Hager, A. V. Rao, "Adaptive mesh refinement method for optimal
   control using nonsmoothness detection and mesh size reduction", J. Franklin
   Institute 352(10), 4081-4106, 2015.
"""

from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np

from .reintegrate import ReintegrationError, reintegrate

__all__ = ["Mesh", "segment_errors", "switch_times", "switch_residual", "place_switches", "refine"]


#: Relative and absolute tolerance of the per-segment re-integration.
ESTIMATE_TOL = 1e-11

#: A refined segment aims at mesh_tol / REFINE_MARGIN: the error model behind the
#: ph and h rules is only asymptotic, and aiming at the tolerance itself left most
#: segments just above it, one more solve (and NLP build) each time; a sweep's
#: neighbour starting from this mesh then usually meets the tolerance at once.
REFINE_MARGIN = 10.0

#: RK4 steps between consecutive nodes in :func:`adjoint_costate`: on the hopper (lgl 4 x 10,
#: seed-umax15) 8 are within 1.4e-8 (relative) of 64, as close as DOP853 at rtol 1e-10,
#: which this replaced, came (1.3e-8); 4 are 4e-7 off, 16 4e-9.
ADJOINT_STEPS = 8

#: A node whose control lies within this distance of a bound (times max(1, |bound|))
#: counts as on the bound.
ACTIVE_TOL = 1e-6


@dataclasses.dataclass(frozen=True)
class Mesh:
    """Segment breaks on ``[0, 1]`` and the number of nodes of each segment.

    Attributes
    ----------
    breaks : tuple of float
        Strictly increasing, from 0.0 to 1.0 (fractions of the final time).
    nodes : tuple of int
        One count per segment: collocation points (pseudospectral) or intervals
        (local collocation).
    """

    breaks: tuple
    nodes: tuple
    #: One entry per interior break: None for a hard knot (a fixed time), or the
    #: bracket ``(lo, hi)`` (fractions of the final time) within which the NLP places a
    #: free knot, with ``breaks`` holding its estimate. Empty: every knot is hard.
    knots: tuple = ()
    #: Empty, or one entry per segment with one value per control: +1 (-1) fixes the
    #: control to its upper (lower) bound on that segment, 0 leaves it free (an arc
    #: known to be saturated, :func:`saturated_arcs`).
    bound_arcs: tuple = ()
    #: The same for the states: +1 (-1) holds a state on its upper (lower) bound over
    #: the segment (a state-constrained arc, :func:`state_arcs`).
    state_arcs: tuple = ()

    def __post_init__(self):
        if self.state_arcs and len(self.state_arcs) != len(self.nodes):
            raise ValueError(f"option `state_arcs` has {len(self.state_arcs)} entries for {len(self.nodes)} segments")
        if not any(any(r) for r in self.state_arcs):
            object.__setattr__(self, "state_arcs", ())
        if self.bound_arcs and len(self.bound_arcs) != len(self.nodes):
            raise ValueError(f"option `bound_arcs` has {len(self.bound_arcs)} entries for {len(self.nodes)} segments")
        if not any(any(r) for r in self.bound_arcs):
            object.__setattr__(self, "bound_arcs", ())
        if self.knots and len(self.knots) != len(self.breaks) - 2:
            raise ValueError(f"option `knots` has {len(self.knots)} entries for {len(self.breaks) - 2} interior breaks")
        if not any(k is not None for k in self.knots):
            object.__setattr__(self, "knots", ())
        for j, k in enumerate(self.knots):
            if k is not None and not (self.breaks[j] <= k[0] <= self.breaks[j + 1] <= k[1] <= self.breaks[j + 2]):
                raise ValueError(
                    f"option `knots`: the bracket {list(k)} of break {j + 1} must hold its estimate "
                    f"{self.breaks[j + 1]} and lie within its neighbours"
                )

    @property
    def free(self) -> list[int]:
        """Indices into ``breaks`` of the free knots."""
        return [j + 1 for j, k in enumerate(self.knots) if k is not None]

    def with_free_knots(self, which=None) -> "Mesh":
        """This mesh with the interior breaks ``which`` (indices into ``breaks``; None:
        all) free, each bracketed by the midpoints to its neighbours."""
        b = self.breaks
        which = range(1, len(b) - 1) if which is None else which
        knots = list(self.knots) if self.knots else [None] * (len(b) - 2)
        for j in which:
            knots[j - 1] = (0.5 * (b[j - 1] + b[j]), 0.5 * (b[j] + b[j + 1]))
        return Mesh(self.breaks, self.nodes, tuple(knots), self.bound_arcs, self.state_arcs)

    @property
    def segments(self) -> int:
        return len(self.nodes)

    @property
    def total_nodes(self) -> int:
        return int(sum(self.nodes))

    @property
    def widths(self) -> np.ndarray:
        return np.diff(self.breaks)

    @classmethod
    def from_options(cls, nodes, segments, min_nodes: int) -> "Mesh":
        """The mesh that options ``nodes`` and ``segments`` describe.

        Parameters
        ----------
        nodes : int or sequence of int
            Nodes of every segment, or one count per segment.
        segments : int or sequence of float
            A number of equal segments, or the breaks in ``[0, 1]`` (from 0 to 1,
            strictly increasing).
        min_nodes : int
            The smallest admissible count.

        Raises
        ------
        ValueError
            Naming the option: counts below ``min_nodes``, breaks that do not run
            from 0 to 1 or do not increase, or a list of counts whose length is not
            the number of segments.
        """
        if isinstance(segments, numbers.Integral) and not isinstance(segments, bool):
            breaks = np.linspace(0.0, 1.0, int(segments) + 1)
            if not isinstance(nodes, numbers.Integral) and segments == 1:
                breaks = np.linspace(0.0, 1.0, len(nodes) + 1)  # segments left at its default
        else:
            breaks = np.asarray(segments, dtype=float)
        if (
            breaks.ndim != 1
            or breaks.size < 2
            or not np.all(np.isfinite(breaks))
            or breaks[0] != 0.0
            or breaks[-1] != 1.0
            or np.any(np.diff(breaks) <= 0)
        ):
            raise ValueError(
                "option `segments` must be an integer >= 1 or breakpoints in [0, 1] "
                f"from 0 to 1, strictly increasing; got {segments!r}"
            )
        K = breaks.size - 1
        counts = [nodes] * K if isinstance(nodes, numbers.Integral) else list(nodes)
        if len(counts) != K:
            raise ValueError(f"option `nodes` has {len(counts)} entries for {K} segments")
        for n in counts:
            if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < min_nodes:
                raise ValueError(f"option `nodes` must be integers >= {min_nodes}, got {nodes!r}")
        return cls(tuple(float(b) for b in breaks), tuple(int(n) for n in counts))

    def interval_grid(self) -> np.ndarray:
        """The grid of a local scheme: each segment cut into ``nodes`` equal intervals
        (fractions of the final time, from 0 to 1)."""
        pieces = [np.linspace(a, b, n + 1)[:-1] for a, b, n in zip(self.breaks[:-1], self.breaks[1:], self.nodes)]
        return np.concatenate(pieces + [[1.0]])

    def as_dict(self) -> dict:
        d = {"breaks": list(self.breaks), "nodes": list(self.nodes)}
        if self.knots:
            d["knots"] = [None if k is None else list(k) for k in self.knots]
        if self.bound_arcs:
            d["bound_arcs"] = [list(r) for r in self.bound_arcs]
        if self.state_arcs:
            d["state_arcs"] = [list(r) for r in self.state_arcs]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Mesh":
        """The inverse of :meth:`as_dict`."""
        knots = tuple(None if k is None else tuple(k) for k in d.get("knots") or ())
        return cls(
            tuple(d["breaks"]),
            tuple(d["nodes"]),
            knots,
            tuple(tuple(r) for r in d.get("bound_arcs") or ()),
            tuple(tuple(r) for r in d.get("state_arcs") or ()),
        )


def count_or_list(minimum):
    """An Option check: an integer >= ``minimum``, or a non-empty list of numbers
    (checked in full by :meth:`Mesh.from_options`)."""

    def check(v):
        if isinstance(v, (list, tuple)):
            return len(v) > 0 and all(isinstance(e, numbers.Real) and not isinstance(e, bool) for e in v)
        return v >= minimum

    return check


def segment_errors(sol, mesh: Mesh, integrator: str = "cvodes") -> np.ndarray:
    """Relative state error of each segment of ``mesh`` (step 1 of the module notes).

    Parameters
    ----------
    sol : Solution
        Solved on ``mesh``.
    mesh : Mesh
    integrator : {"cvodes", "scipy"}
        The re-integrator (:func:`methods.solution.reintegrate`).

    Returns
    -------
    ndarray, shape (mesh.segments,)
        ``e_k``, dimensionless; ``inf`` where the re-integration failed.
    """
    t0 = sol.t_initial  # a phase of a multi-phase problem spans [t0, t_final]
    tf = sol.t_final - t0
    inner = np.asarray(sol.breakpoints if sol.breakpoints is not None else [], dtype=float)
    errors = np.empty(mesh.segments)
    for k, (a, b) in enumerate(zip(t0 + np.asarray(mesh.breaks[:-1]) * tf, t0 + np.asarray(mesh.breaks[1:]) * tf)):
        # The method's own breakpoints inside the segment (a local method's intervals),
        # where its control may have a kink: the integrator restarts there.
        cuts = np.unique(np.concatenate([[a, b], inner[(inner > a) & (inner < b)]]))
        pieces = [(c0, c1, np.linspace(c0, c1, 12)) for c0, c1 in zip(cuts[:-1], cuts[1:])]
        try:
            ts, zs, _ = reintegrate(sol, sol.state_at(a), pieces, integrator, ESTIMATE_TOL, with_cost=False)
        except ReintegrationError:
            errors[k] = math.inf
            continue
        x_re = np.vstack(zs)
        x_own = sol.state_at(np.concatenate(ts))
        errors[k] = float(np.max(np.abs(x_re - x_own))) / (1.0 + float(np.max(np.abs(x_own))))
    return errors


def switch_times(sol, own_costate: bool = False) -> list[float]:
    """Times (s) where a control enters or leaves one of its bounds.

    Per control, by the curvature ``L_uu`` of the running cost:

    - ``L_uu > 0`` (bound arcs of an energy-like cost): the switching signal is the
      unconstrained minimiser of the Hamiltonian ``H = L + lambda^T f``,
      ``u - H_u / H_uu`` (one Newton step, exact for control-affine problems with a
      quadratic cost), whose crossing of a bound is smooth, unlike the clipped
      control's. The costate is the method's own estimate (``own_costate``: LG and
      LGR, whose estimates converge) or else :func:`adjoint_costate`. The NLP's own
      kink sits on a mesh break, so a signal from its controls would keep a switch
      where the mesh put it; and LGL's costate oscillates on saturated segments.
    - ``L_uu = 0`` (bang-bang): where the control crosses the middle of its bounds,
      linear between two neighbouring nodes (costate estimates are too coarse at a
      jump to place it).

    Without a costate (path constraints), from the controls: between two
    neighbouring nodes whose activity differs (on the upper bound, the lower, or off
    both), where the line through the two nearest nodes off the bound meets it.
    """
    ocp = sol.ocp
    lo, hi = (np.asarray(b, dtype=float) for b in ocp.u_bounds)
    sig = switching_signal(sol, own_costate)
    if sig is None:
        return []  # no bound, no switch
    t, signal, kinds = sig
    out = []
    for i, kind in enumerate(kinds):
        if kind == "signal":
            for bound, sign in ((hi[i], 1.0), (lo[i], -1.0)):
                if np.isfinite(bound):
                    out += _crossings(t, sign * (signal[:, i] - bound))
        elif kind == "bang-bang":
            out += _crossings(t, signal[:, i] - 0.5 * (lo[i] + hi[i]), reach=1)
        elif kind == "control":
            out += _switches_from_controls(t, signal[:, i], lo[i], hi[i])
    return sorted(out)


def switching_signal(sol, own_costate: bool = False):
    """The signal whose crossings of a bound are the switches, at the solution's nodes.

    Returns
    -------
    (t, signal, kinds) or None
        ``t`` the distinct node times (s), ``signal`` shape (len(t), n_u) and per control
        its kind: ``"signal"`` (the unconstrained minimiser of the Hamiltonian,
        ``u - H_u / H_uu``, beyond a bound on a saturated arc), ``"bang-bang"`` (the
        clipped control), ``"control"`` (the clipped control, no costate) or ``None``
        (an unbounded control). None when no control has a bound.
    """
    ocp = sol.ocp
    t = np.asarray(sol.t, dtype=float)
    order = np.argsort(t, kind="stable")
    keep = np.concatenate([[True], np.diff(t[order]) > 0])  # a join's node counted once
    idx = order[keep]
    lo, hi = (np.asarray(b, dtype=float) for b in ocp.u_bounds)
    if not (np.any(np.isfinite(lo)) or np.any(np.isfinite(hi))):
        return None
    t, u = t[idx], np.clip(np.asarray(sol.u, dtype=float)[idx], lo, hi)
    x = sol.state_at(t)
    d = _derivative_functions(ocp.functions(), ocp.n_x, ocp.n_u)
    n, p = t.size, np.repeat(ocp.parameter_vector[:, None], t.size, axis=1)
    Luu = np.asarray(d["Huu"].map(n)(t, x.T, u.T, np.zeros((ocp.n_x, n)), p)).reshape(ocp.n_u, n)
    curved = [bool(np.all(Luu[i] > 0)) for i in range(ocp.n_u)]
    lam = None
    if any(curved):
        if own_costate and sol.costate is not None and np.all(np.isfinite(sol.costate)):
            lam = np.asarray(sol.costate, dtype=float)[idx]
        else:
            lam = adjoint_costate(sol, t)
    signal, kinds = u.copy(), []
    if lam is not None:
        args = (t, x.T, u.T, lam.T, p)
        Hu = np.asarray(d["Hu"].map(n)(*args)).reshape(ocp.n_u, n)
        free = u - (Hu / np.where(Luu > 0, np.asarray(d["Huu"].map(n)(*args)).reshape(ocp.n_u, n), 1.0)).T
    for i in range(ocp.n_u):
        if not (np.isfinite(lo[i]) or np.isfinite(hi[i])):
            kinds.append(None)
        elif curved[i] and lam is not None:
            signal[:, i] = free[:, i]
            kinds.append("signal")
        elif not curved[i] and np.all(Luu[i] == 0) and np.isfinite(lo[i]) and np.isfinite(hi[i]):
            kinds.append("bang-bang")
        else:
            kinds.append("control")
    return t, signal, kinds


def state_arcs(sol, mesh: "Mesh") -> tuple:
    """Per segment of ``mesh`` and per state: +1 where every node of ``sol`` in the
    segment (its ends included) has the state on its upper bound (within
    :data:`ACTIVE_TOL`), -1 on its lower bound, 0 elsewhere; () when none is.

    On a segment so marked the next transcription holds the state on its bound (the
    constrained arc of Bryson and Denham's problem), so that the free knots at the arc's
    ends are its junctions."""
    lo, hi = (np.asarray(b, dtype=float) for b in sol.ocp.x_bounds)
    if not (np.any(np.isfinite(lo)) or np.any(np.isfinite(hi))):
        return ()
    t = np.asarray(sol.t, dtype=float)
    s, x = t / sol.t_final, np.asarray(sol.x, dtype=float)
    out = []
    for a, b in zip(mesh.breaks[:-1], mesh.breaks[1:]):
        inside = (s >= a - 1e-12) & (s <= b + 1e-12)
        row = []
        for i in range(x.shape[1]):
            side = 0
            for bound, sgn in ((hi[i], 1), (lo[i], -1)):
                if (
                    np.isfinite(bound)
                    and inside.sum() >= 2
                    and np.all(np.abs(x[inside, i] - bound) <= ACTIVE_TOL * max(1.0, abs(bound)))
                ):
                    side = sgn
            row.append(side)
        out.append(tuple(row))
    return tuple(out) if any(any(r) for r in out) else ()


def saturated_arcs(sol, mesh: "Mesh", own_costate: bool = False) -> tuple:
    """Per segment of ``mesh`` and per control: +1 where ``sol`` holds the control on
    its upper bound over the whole segment, -1 on its lower bound, 0 elsewhere.

    A segment counts as saturated when at every node of ``sol`` inside it, away from its
    ends (a tenth of its width), the switching signal (:func:`switching_signal`) lies on
    or beyond the bound or the control sits on it (within :data:`ACTIVE_TOL`), and there
    is at least one such node. On a segment so marked the next transcription fixes
    the control to its bound, so that a free knot at the arc's end has to sit where
    the control leaves the bound."""
    sig = switching_signal(sol, own_costate)
    if sig is None:
        return ()
    t, signal, kinds = sig
    lo, hi = (np.asarray(b, dtype=float) for b in sol.ocp.u_bounds)
    u = np.clip(sol.control_at(t), lo, hi)
    s = t / sol.t_final
    out = []
    for a, b in zip(mesh.breaks[:-1], mesh.breaks[1:]):
        inside = (s > a + 0.1 * (b - a)) & (s < b - 0.1 * (b - a))
        row = []
        for i, kind in enumerate(kinds):
            side = 0
            if kind is not None and inside.any():
                v, ui = signal[inside, i], u[inside, i]
                for bound, sgn in ((hi[i], 1), (lo[i], -1)):
                    slack = ACTIVE_TOL * max(1.0, abs(bound))
                    if np.isfinite(bound) and np.all((sgn * (v - bound) >= -slack) | (abs(ui - bound) <= slack)):
                        side = sgn
            row.append(side)
        out.append(tuple(row))
    return tuple(out) if any(any(r) for r in out) else ()


def adjoint_costate(sol, t) -> np.ndarray | None:
    """A costate along ``sol`` from the adjoint equation, independent of the method.

    ``dlambda/dt = -H_x = -(L_x + f_x^T lambda)`` is linear in ``lambda``, so
    ``lambda(t) = Phi(t) lambda_0 + psi(t)`` with ``Phi`` and ``psi`` integrated along
    the solution's states and applied controls, piece by piece between its
    breakpoints, by the classical Runge-Kutta scheme with :data:`ADJOINT_STEPS` steps
    between nodes (a fixed grid, so that every coefficient comes from one vectorised
    evaluation: the adaptive DOP853 this replaced called the model once a stage from
    Python, 62 % of a Hermite-Simpson refinement's time).
    ``lambda_0`` is the least-squares solution of the stationarity ``H_u = 0`` at
    every node where a control lies strictly inside its bounds, and of the
    transversality conditions of free boundary states.

    Returns
    -------
    ndarray, shape (len(t), n_x), or None
        None with path constraints (their multipliers would enter ``H``) or when the
        conditions do not determine ``lambda_0``.
    """
    ocp = sol.ocp
    fns = ocp.functions()
    if fns.n_g or ocp.n_u == 0:
        return None
    n_x, n_u = ocp.n_x, ocp.n_u
    d = _derivative_functions(fns, n_x, n_u)
    p = ocp.parameter_vector
    n = t.size
    x, u_own = sol.state_at(t), sol.control_at(t)
    lo, hi = (np.asarray(b, dtype=float) for b in ocp.u_bounds)
    tf = sol.t_final
    t0 = sol.t_initial  # a phase's start
    cuts = np.unique(np.concatenate([[t0, tf], np.asarray(sol.breakpoints if sol.breakpoints is not None else [])]))
    cuts = cuts[(cuts >= t0) & (cuts <= tf)]
    # Classical RK4 piece by piece, ADJOINT_STEPS steps between consecutive nodes, with
    # every stage's coefficients from one vectorised evaluation (the control's left
    # limit at each piece's end): the equation is linear in Z = [Phi | psi], so a step
    # is a few n_x x (n_x + 1) products.
    q, pieces, stages, ends = ADJOINT_STEPS, [], [], []
    for a, b in zip(cuts[:-1], cuts[1:]):
        inside = (t >= a) & (t <= b)
        knots = np.unique(np.concatenate([[a, b], t[inside]]))
        grid = np.append((knots[:-1, None] + np.diff(knots)[:, None] * (np.arange(q) / q)).ravel(), b)
        pieces.append((inside, knots, grid))
        stages.append(np.concatenate([grid, 0.5 * (grid[:-1] + grid[1:])]))
        ends.append(np.full(stages[-1].size, np.nextafter(b, a)))
    st, m = np.concatenate(stages), sum(x.size for x in stages)
    us = np.clip(sol.control_at(np.minimum(st, np.concatenate(ends))), lo, hi)
    A_l = np.asarray(d["fx_Lx"].map(m)(st, sol.state_at(st).T, us.T, np.repeat(p[:, None], m, axis=1)))
    if not np.all(np.isfinite(A_l)):
        return None
    M_all = -A_l[: n_x * n_x].T.reshape(m, n_x, n_x)  # -f_x^T (the rows hold vec(f_x), column-major)
    C_all = -A_l[n_x * n_x :].T  # -L_x
    Z = np.hstack([np.eye(n_x), np.zeros((n_x, 1))])  # at the start
    Z_at = np.empty((t.size, n_x, n_x + 1))
    start = 0
    for inside, knots, grid in pieces:
        steps = grid.size - 1
        M, C = M_all[start : start + 2 * steps + 1], C_all[start : start + 2 * steps + 1]
        start += 2 * steps + 1

        def slope(j, Y):  # dZ/dt at stage j: M Z, plus -L_x in the psi column
            out = M[j] @ Y
            out[:, -1] += C[j]
            return out

        at = [Z]
        for k in range(steps):
            h, mid = grid[k + 1] - grid[k], steps + 1 + k
            k1 = slope(k, Z)
            k2 = slope(mid, Z + 0.5 * h * k1)
            k3 = slope(mid, Z + 0.5 * h * k2)
            k4 = slope(k + 1, Z + h * k3)
            Z = Z + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if (k + 1) % q == 0:
                at.append(Z)
        if not np.all(np.isfinite(Z)):
            return None
        if inside.any():
            Z_at[inside] = np.stack(at)[np.searchsorted(knots, t[inside])]
    u = np.clip(u_own, lo, hi)
    args = (t, x.T, u.T, np.repeat(p[:, None], n, axis=1))
    fu = np.asarray(d["fu"].map(n)(*args)).reshape(n_x, n_u, n, order="F")
    Lu = np.asarray(d["Lu"].map(n)(*args)).reshape(n_u, n)
    rows, rhs_ls = [], []
    for k in range(n):
        Phi, psi = Z_at[k, :, :n_x], Z_at[k, :, n_x]
        for i in range(n_u):
            span = max(1.0, abs(hi[i] - lo[i])) if np.isfinite(hi[i] - lo[i]) else 1.0
            if lo[i] + ACTIVE_TOL * span < u[k, i] < hi[i] - ACTIVE_TOL * span:
                rows.append(fu[:, i, k] @ Phi)
                rhs_ls.append(-(Lu[i, k] + fu[:, i, k] @ psi))
    Mx = np.asarray(d["Mx"](tf, x[-1], p)).ravel()
    for i in range(n_x):
        if ocp.x_initial[i] is None:  # lambda_i(0) = 0
            rows.append(np.eye(n_x)[i])
            rhs_ls.append(0.0)
        if ocp.x_final[i] is None:  # lambda_i(t_f) = dM/dx_i
            rows.append(Z_at[-1, i, :n_x])
            rhs_ls.append(Mx[i] - Z_at[-1, i, n_x])
    if len(rows) < n_x:
        return None
    A_ls = np.array(rows)
    if np.linalg.matrix_rank(A_ls) < n_x:
        return None
    lam0 = np.linalg.lstsq(A_ls, np.array(rhs_ls), rcond=None)[0]
    return np.einsum("kij,j->ki", Z_at[:, :, :n_x], lam0) + Z_at[:, :, n_x]


def _derivative_functions(fns, n_x, n_u) -> dict:
    """CasADi functions of the adjoint and the Hamiltonian, made once per traced problem."""
    cached = getattr(fns, "_adjoint", None)
    if cached is None:
        import casadi as ca

        t, x, u = ca.SX.sym("t"), ca.SX.sym("x", n_x), ca.SX.sym("u", n_u)
        lam, p, tf = ca.SX.sym("lam", n_x), ca.SX.sym("p", fns.f.size1_in(3)), ca.SX.sym("tf")
        f, L = fns.f(t, x, u, p), fns.L(t, x, u, p)
        H = L + ca.dot(lam, f)
        Hu = ca.gradient(H, u)
        targs = [t, x, u, p]
        cached = {
            # Dense: adjoint_costate reads its rows as full vectors (vec(f_x), then L_x).
            "fx_Lx": ca.Function(
                "fx_Lx", targs, [ca.densify(ca.vertcat(ca.vec(ca.jacobian(f, x)), ca.gradient(L, x)))]
            ),
            "fu": ca.Function("fu", targs, [ca.densify(ca.vec(ca.jacobian(f, u)))]),
            "Lu": ca.Function("Lu", targs, [ca.gradient(L, u)]),
            "Mx": ca.Function("Mx", [tf, x, p], [ca.gradient(fns.M(tf, x, p), x)]),
            "Hu": ca.Function("H_u", [t, x, u, lam, p], [Hu]),
            "Huu": ca.Function("H_uu", [t, x, u, lam, p], [ca.diag(ca.jacobian(Hu, u))]),
        }
        fns._adjoint = cached
    return cached


def _crossings(t, r, reach: int = 3) -> list[float]:
    """Zeros of the signal ``r`` at the points ``t``: where it changes sign between
    two neighbours, the root of the least-squares quadratic through the ``reach``
    points on each side (the costate estimates of LGL oscillate from node to node,
    and a fit averages that out), else of the line between the two."""
    out = []
    for j in np.flatnonzero(np.sign(r[1:]) * np.sign(r[:-1]) < 0):
        root = t[j] + (t[j + 1] - t[j]) * r[j] / (r[j] - r[j + 1])
        lo, hi = max(0, j + 1 - reach), min(t.size, j + 1 + reach)
        if hi - lo >= 4:
            c = np.polynomial.polynomial.Polynomial.fit(t[lo:hi], r[lo:hi], 2)
            roots = [z.real for z in c.roots() if abs(z.imag) < 1e-12 and t[j] <= z.real <= t[j + 1]]
            if len(roots) == 1:
                root = roots[0]
        out.append(float(root))
    return out


def _switches_from_controls(t, u, lo: float, hi: float) -> list[float]:
    """Switches of one control from its node values alone (see :func:`switch_times`)."""
    state = np.zeros(t.size, dtype=int)
    if np.isfinite(hi):
        state[u >= hi - ACTIVE_TOL * max(1.0, abs(hi))] = 1
    if np.isfinite(lo):
        state[u <= lo + ACTIVE_TOL * max(1.0, abs(lo))] = -1
    out = []
    for j in np.flatnonzero(state[1:] != state[:-1]):
        a, b = j, j + 1
        if state[a] != 0 and state[b] != 0:
            out.append(0.5 * (t[a] + t[b]))
            continue
        on, off = (a, b) if state[a] != 0 else (b, a)
        bound = hi if state[on] == 1 else lo
        nxt = off + (1 if off > on else -1)
        ts = 0.5 * (t[a] + t[b])
        if 0 <= nxt < t.size and state[nxt] == 0 and u[nxt] != u[off]:
            cand = t[off] + (bound - u[off]) * (t[nxt] - t[off]) / (u[nxt] - u[off])
            if math.isfinite(cand):
                ts = cand
        out.append(float(min(max(ts, t[a]), t[b])))
    return out


def switch_residual(mesh: Mesh, switches, t_final: float) -> float:
    """How far the breaks are from the switches a solve on ``mesh`` found: the largest
    distance (fraction of the final time) from a switch to the break serving it (the
    nearest, within a quarter of its segments); infinite when a switch has none."""
    breaks = np.asarray(mesh.breaks)
    worst = 0.0
    for ts in switches:
        s = ts / t_final
        j = int(np.argmin(np.abs(breaks - s)))
        room = min(breaks[j] - breaks[j - 1], breaks[j + 1] - breaks[j]) if 0 < j < breaks.size - 1 else 0.0
        d = abs(breaks[j] - s)
        worst = max(worst, d if d <= 0.25 * room else math.inf)
    return worst


def place_switches(mesh: Mesh, switches, t_final: float, default_nodes: int | None, min_width: float = 1e-6) -> Mesh:
    """``mesh`` with a break at every switch (s).

    The nearest break moves to the switch when it lies within a quarter of its
    neighbouring segments and no earlier switch took it (two close switches are two
    breaks); otherwise the segment containing the switch splits there,
    each part with ``default_nodes`` (None: the segment's own count). Breaks closer
    than ``min_width`` (a fraction of the final time) to a switch stay as they are.
    """
    breaks = list(mesh.breaks)
    nodes = list(mesh.nodes)
    moved = set()  # breaks already put at a switch: another switch nearby splits instead
    for ts in switches:
        s = ts / t_final
        if not min_width < s < 1.0 - min_width:
            continue
        j = int(np.argmin([abs(b - s) for b in breaks]))
        if 0 < j < len(breaks) - 1 and breaks[j] not in moved:
            room = min(breaks[j] - breaks[j - 1], breaks[j + 1] - breaks[j])
            if abs(breaks[j] - s) <= 0.25 * room:
                if s - breaks[j - 1] > min_width and breaks[j + 1] - s > min_width:
                    breaks[j] = s
                    moved.add(s)
                continue
        if abs(breaks[j] - s) <= min_width:
            continue
        k = int(np.searchsorted(breaks, s) - 1)
        breaks.insert(k + 1, s)
        nodes.insert(k + 1, nodes[k] if default_nodes is None else default_nodes)
        moved.add(s)
    return Mesh(tuple(breaks), tuple(nodes))


def refine(mesh: Mesh, errors, tol: float, *, min_nodes: int, max_nodes: int, order: int | None) -> Mesh:
    """The next mesh from the segment errors (step 3 of the module notes).

    Parameters
    ----------
    mesh : Mesh
    errors : array_like
        ``e_k`` per segment (:func:`segment_errors`).
    tol : float
        The target ``mesh_tol``.
    min_nodes, max_nodes : int
        Pseudospectral degree range per segment (``mesh_min_nodes``, ``mesh_max_nodes``).
    order : int or None
        None for the pseudospectral (ph) rule; the local scheme's order (2
        trapezoid, 3 Hermite-Simpson) for the h rule.
    """
    breaks, nodes = [mesh.breaks[0]], []
    for k, (n, e) in enumerate(zip(mesh.nodes, errors)):
        a, b = mesh.breaks[k], mesh.breaks[k + 1]
        if e <= tol:
            nodes.append(n)
            breaks.append(b)
            continue
        ratio = REFINE_MARGIN * e / tol if math.isfinite(e) else 1e6
        if order is not None:
            # The error per unit time of an order-r scheme falls like h^r.
            nodes.append(min(4 * n, max(n + 1, math.ceil(n * ratio ** (1.0 / order)))))
            breaks.append(b)
            continue
        P = max(1, math.ceil(math.log(ratio) / math.log(max(n, 2))))
        if n + P <= max_nodes:
            nodes.append(n + P)
            breaks.append(b)
        else:
            parts = max(math.ceil((n + P) / min_nodes), 2)
            for i in range(1, parts + 1):
                nodes.append(min_nodes)
                breaks.append(b if i == parts else a + (b - a) * i / parts)
    return Mesh(tuple(breaks), tuple(nodes))
