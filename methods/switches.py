"""Switch detection: where a solution's controls leave or enter their bounds and its constraints become active.

Where a control enters or leaves a bound, a polynomial segment spanning the kink
converges only algebraically; with a mesh break (or a free knot) at the switch each
side is smooth (the nonsmoothness detection of Liu, Hager & Rao [1]). This module
reads the switches off a solved transcription, for the refinement step of
:mod:`methods.mesh` and the adaptive loop of :mod:`methods.refinement`:

- :func:`switch_times`: where a control enters or leaves a bound, from the crossings
  of a switching signal (:func:`switching_signal`: the unconstrained minimiser of the
  Hamiltonian, with the method's costate or :func:`adjoint_costate`, or the control
  itself);
- :func:`constraint_switches`: where a state bound or a path constraint becomes
  active or inactive;
- :func:`saturated_arcs` and :func:`state_arcs`: the segments of a mesh on which a
  control or a state stays on a bound.

References
----------
.. [1] F. Liu, W. W. Hager, A. V. Rao, "Adaptive mesh refinement method for optimal
   control using nonsmoothness detection and mesh size reduction", J. Franklin
   Institute 352(10), 4081-4106, 2015.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .mesh import Mesh
    from .solution import Solution

__all__ = [
    "switch_times",
    "switching_signal",
    "state_arcs",
    "saturated_arcs",
    "adjoint_costate",
    "constraint_switches",
]


#: RK4 steps between consecutive nodes in :func:`adjoint_costate`: on the hopper (lgl 4 x 10,
#: seed-umax15) 8 are within 1.4e-8 (relative) of 64, as close as DOP853 at rtol 1e-10,
#: which this replaced, came (1.3e-8); 4 are 4e-7 off, 16 4e-9.
ADJOINT_STEPS = 8

#: A node whose control lies within this distance of a bound (times max(1, |bound|))
#: counts as on the bound.
ACTIVE_TOL = 1e-6


def switch_times(sol: Solution, own_costate: bool = False) -> list[float]:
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


def switching_signal(sol: Solution, own_costate: bool = False) -> tuple[np.ndarray, np.ndarray, list] | None:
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


def state_arcs(sol: Solution, mesh: "Mesh") -> tuple:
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
    s, x = _fractions(sol, t), np.asarray(sol.x, dtype=float)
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


def saturated_arcs(sol: Solution, mesh: "Mesh", own_costate: bool = False) -> tuple:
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
    s = _fractions(sol, t)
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


def _fractions(sol: Solution, t: np.ndarray) -> np.ndarray:
    """Times ``t`` (s) as fractions of the solve's horizon ``[t_initial, t_final]`` (a
    phase of a multi-phase problem starts at its ``t_initial``), as a mesh's breaks are."""
    t0 = sol.t_initial
    return (t - t0) / (sol.t_final - t0)


def adjoint_costate(sol: Solution, t: np.ndarray) -> np.ndarray | None:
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


def constraint_switches(sol: Solution) -> list[float]:
    """Times (s) where a state bound or a path constraint becomes active or inactive:
    between neighbouring nodes where a run of two or more active nodes (within
    :data:`ACTIVE_TOL`) begins or ends."""
    ocp = sol.ocp
    t = np.asarray(sol.t, dtype=float)
    t, idx = np.unique(t, return_index=True)
    signals = []
    x = np.asarray(sol.x, dtype=float)[idx]
    for i, (lo, hi) in enumerate(zip(*ocp.x_bounds)):
        if np.isfinite(lo) or np.isfinite(hi):
            signals.append((x[:, i], lo, hi))
    if ocp.functions().n_g:
        fns, p = ocp.functions(), ocp.parameter_vector
        u = np.asarray(sol.u, dtype=float)[idx]
        g = np.asarray(fns.g.map(t.size)(t, x.T, u.T, np.repeat(p[:, None], t.size, axis=1)))
        signals += [(g[i], 0.0, math.inf) for i in range(g.shape[0])]
    out = []
    for v, lo, hi in signals:
        on = np.zeros(t.size, dtype=bool)
        if np.isfinite(hi):
            on |= v >= hi - ACTIVE_TOL * max(1.0, abs(hi))
        if np.isfinite(lo):
            on |= v <= lo + ACTIVE_TOL * max(1.0, abs(lo))
        # An arc is two or more active nodes in a row; a lone active node is a touch,
        # and a run that reaches an end of the horizon is its boundary condition (the
        # moon lander lands on h >= 0), with no junction inside.
        run = on & (np.concatenate([on[1:], [False]]) | np.concatenate([[False], on[:-1]]))
        starts = [j + 1 for j in np.flatnonzero(~run[:-1] & run[1:])]
        ends = [j for j in np.flatnonzero(run[:-1] & ~run[1:])]
        for a in starts:
            b = next((e for e in ends if e >= a), None)
            if b is None:
                continue  # the run reaches the final time
            out += [float(0.5 * (t[a - 1] + t[a])), float(0.5 * (t[b] + t[b + 1]))]
    return sorted(out)
