"""The indirect method: Pontryagin's necessary conditions as a boundary-value problem.

With the Hamiltonian ``H = L + lam^T f`` the extremals satisfy

    x'   =  dH/dlam = f(t, x, u*),
    lam' = -dH/dx,
    u*   =  argmin_{u in U} H(t, x, u, lam),

plus the boundary and transversality conditions. CasADi derives ``dH/dx``, ``dH/du``
and every Jacobian symbolically from the OCP's own functions; ``scipy.integrate.
solve_bvp`` (4th-order Lobatto IIIA collocation with residual-controlled mesh
refinement) solves the boundary-value problem, starting from a direct method's
states and costate estimate. Bounded controls are solved in two stages: first with
the saturated control law, then exactly on the arc structure that stage reveals.

References
----------
.. [1] L. S. Pontryagin, V. G. Boltyanskii, R. V. Gamkrelidze, E. F. Mishchenko,
   "The Mathematical Theory of Optimal Processes", Interscience, 1962.
.. [2] A. E. Bryson, Y.-C. Ho, "Applied Optimal Control", Hemisphere, 1975, Ch. 2-3.
.. [3] J. Kierzenka, L. F. Shampine, "A BVP solver based on residual control and the
   MATLAB PSE", ACM Trans. Math. Software 27(3), 2001 (the algorithm of solve_bvp).
"""

from __future__ import annotations

import dataclasses
import time
from typing import ClassVar

import casadi as ca
import numpy as np
from scipy.integrate import solve_bvp
from scipy.optimize import brentq

from .base import Method
from .guess import Guess
from .options import COMMON_OPTIONS, Option
from .cache import LRUCache
from .ocp import OCP
from .solution import Solution

__all__ = ["Indirect"]

# Operations whose derivative jumps or vanishes almost everywhere: Pontryagin's
# conditions as derived here need L, f and M continuously differentiable.
_NONSMOOTH_OPS = {
    getattr(ca, name): name[3:].lower()
    for name in (
        "OP_FABS",
        "OP_FMIN",
        "OP_FMAX",
        "OP_SIGN",
        "OP_FLOOR",
        "OP_CEIL",
        "OP_FMOD",
        "OP_REMAINDER",
        "OP_COPYSIGN",
        "OP_IF_ELSE_ZERO",
        "OP_LT",
        "OP_LE",
        "OP_EQ",
        "OP_NE",
        "OP_NOT",
        "OP_AND",
        "OP_OR",
    )
    if hasattr(ca, name)
}

#: Gauss-Legendre points per final-mesh interval for the cost quadrature.
_COST_GAUSS_POINTS = 8

#: solve_bvp tolerance of the saturated-control stage. Its residual at a saturation
#: kink falls only like O(h), and the residual estimate carries round-off of order
#: eps |y| / h, so tolerances much below ~1e-7 are out of reach there; 1e-6 locates
#: the switching times well enough for the exact multi-arc stage.
_SATURATED_STAGE_TOL = 1e-6


def _nonsmooth_ops(fn: ca.Function) -> list[str]:
    """Names of the non-smooth operations in an SX function's instruction list."""
    return sorted(
        {
            _NONSMOOTH_OPS[op]
            for op in (fn.instruction_id(k) for k in range(fn.n_instructions()))
            if op in _NONSMOOTH_OPS
        }
    )


@dataclasses.dataclass
class _BVPFunctions:
    """The boundary-value problem of one OCP structure as CasADi functions.

    ``y = [x; lam]``. The control law on an arc is
    ``u = (1 - m) * clip(u_free, clo, chi) + m * v``: ``m`` (0/1 per component) pins a
    component at the value ``v``, the others take the unconstrained minimiser
    ``u_free(t, x, lam)`` saturated at ``[clo, chi]``. Arc functions take the arc's
    normalised time ``sigma in [0, 1]`` with ``t = ta + sigma (tb - ta)``:

    ``arc(sigma, y, ta, tb, p, clo, chi, m, v) -> dy/dsigma``, ``arc_jac -> (d/dy,
    d/dta, d/dtb)``, ``integrand(...) -> L``, ``control(...) -> u``;
    ``ufree(t, y, p)``, ``ufree_jac -> (d/dt, d/dy)``;
    ``final(yb, tf, p, xf, mf) -> mf (x - xf) + (1 - mf)(lam - dM/dx)`` with
    ``final_jac -> (d/dyb, d/dtf)``; ``hamilton(yb, tf, p, clo, chi, m, v) ->
    H + dM/dtf`` with ``hamilton_jac``; ``huu(t, x, p) -> d2H/du2``.
    """

    arc: ca.Function
    arc_jac: ca.Function
    integrand: ca.Function
    control: ca.Function
    ufree: ca.Function
    ufree_jac: ca.Function
    final: ca.Function
    final_jac: ca.Function
    hamilton: ca.Function
    hamilton_jac: ca.Function
    huu: ca.Function
    huu_diagonal: bool
    build_time_s: float
    owner: OCP  # keeps the structure key's callables alive


def _derive(ocp: OCP) -> _BVPFunctions:
    """Derive the BVP of ``ocp`` symbolically, checking the supported class on the way.

    Raises
    ------
    ValueError
        Non-smooth operations in the costs or dynamics, dynamics not affine in ``u``,
        or ``dH/du`` not linear in ``u``.
    """
    t0 = time.perf_counter()
    fns = ocp.functions()
    for field, fn in (("running_cost", fns.L), ("dynamics", fns.f), ("terminal_cost", fns.M)):
        bad = _nonsmooth_ops(fn)
        if bad:
            raise ValueError(
                f"`{field}` uses non-smooth operations {bad}: non-smooth or unsupported cost "
                "for the indirect method (it needs continuously differentiable L, f and M)"
            )
    n, m_u = ocp.n_x, ocp.n_u
    t, tf = ca.SX.sym("t"), ca.SX.sym("tf")
    x, lam, u = ca.SX.sym("x", n), ca.SX.sym("lam", n), ca.SX.sym("u", m_u)
    p = ca.SX.sym("p", len(ocp.parameters))

    f = fns.f(t, x, u, p)
    if ca.depends_on(ca.jacobian(f, u), u):
        raise ValueError("`dynamics` must be affine in the controls (df/du independent of u) for the indirect method")
    H = fns.L(t, x, u, p) + ca.dot(lam, f)
    Hu = ca.gradient(H, u)
    Huu = ca.jacobian(Hu, u)
    if ca.depends_on(Huu, u):
        raise ValueError(
            "`running_cost` must be quadratic in the controls (dH/du linear in u): "
            "non-smooth or unsupported cost for the indirect method"
        )
    diagonal = all(Huu[i, j].is_zero() for i in range(m_u) for j in range(m_u) if i != j)
    # dH/du = Hu0 + Huu u is linear in u, so its root is one linear solve.
    Hu0 = ca.substitute(Hu, u, ca.DM.zeros(m_u))
    u_free = -Hu0 / ca.diag(Huu) if diagonal else -ca.solve(Huu, Hu0)
    clo, chi, pin, val = (ca.SX.sym(k, m_u) for k in ("clo", "chi", "m", "v"))
    # Saturating each component is the exact box-constrained minimiser when H is
    # separable in u (diagonal Huu); the solve checks that before using bounds.
    law = ca.Function(
        "law", [t, x, lam, p, clo, chi, pin, val], [(1 - pin) * ca.fmin(ca.fmax(u_free, clo), chi) + pin * val]
    )
    H_fn = ca.Function("H", [t, x, u, lam, p], [H])
    costate_rhs = ca.Function("lam_dot", [t, x, u, lam, p], [-ca.gradient(H, x)])
    law_args = [clo, chi, pin, val]

    sigma, ta, tb = ca.SX.sym("sigma"), ca.SX.sym("ta"), ca.SX.sym("tb")
    y = ca.SX.sym("y", 2 * n)
    ts, xs, ls = ta + sigma * (tb - ta), y[:n], y[n:]
    us = law(ts, xs, ls, p, *law_args)
    # -dH/dx is taken at fixed u and then evaluated at the law: where u is the free
    # minimiser dH/du = 0, where it is pinned or saturated du/dx = 0, so no chain-rule term.
    dyds = (tb - ta) * ca.vertcat(fns.f(ts, xs, us, p), costate_rhs(ts, xs, us, ls, p))
    arc_args = [sigma, y, ta, tb, p, *law_args]
    arc = ca.Function("arc", arc_args, [dyds])
    arc_jac = ca.Function("arc_jac", arc_args, [ca.jacobian(dyds, y), ca.jacobian(dyds, ta), ca.jacobian(dyds, tb)])
    integrand = ca.Function("arc_L", arc_args, [fns.L(ts, xs, us, p)])
    control = ca.Function("arc_u", arc_args, [us])

    uf = ca.substitute(u_free, ca.vertcat(x, lam), y)
    ufree = ca.Function("ufree", [t, y, p], [uf])
    ufree_jac = ca.Function("ufree_jac", [t, y, p], [ca.jacobian(uf, t), ca.jacobian(uf, y)])

    yb = ca.SX.sym("yb", 2 * n)
    xf, mf = ca.SX.sym("xf", n), ca.SX.sym("mf", n)
    xb, lb = yb[:n], yb[n:]
    Mb = fns.M(tf, xb, p)
    # x_i(tf) = xf_i where fixed, lam_i(tf) = dM/dx_i where free.
    r_final = mf * (xb - xf) + (1 - mf) * (lb - ca.gradient(Mb, xb))
    final = ca.Function("final", [yb, tf, p, xf, mf], [r_final])
    final_jac = ca.Function("final_jac", [yb, tf, p, xf, mf], [ca.jacobian(r_final, yb), ca.jacobian(r_final, tf)])
    r_H = H_fn(tf, xb, law(tf, xb, lb, p, *law_args), lb, p) + ca.gradient(Mb, tf)  # H(tf) = -dM/dtf
    ham_args = [yb, tf, p, *law_args]
    hamilton = ca.Function("hamilton", ham_args, [r_H])
    hamilton_jac = ca.Function("hamilton_jac", ham_args, [ca.jacobian(r_H, yb), ca.jacobian(r_H, tf)])
    huu = ca.Function("Huu", [t, x, p], [ca.substitute(Huu, lam, ca.DM.zeros(n))])
    return _BVPFunctions(
        arc,
        arc_jac,
        integrand,
        control,
        ufree,
        ufree_jac,
        final,
        final_jac,
        hamilton,
        hamilton_jac,
        huu,
        diagonal,
        time.perf_counter() - t0,
        ocp,
    )


@dataclasses.dataclass
class _Arcs:
    """An arc structure: ``K`` arcs separated by ``K - 1`` interior switching times.

    Attributes
    ----------
    pin, value : ndarray, shape (K, n_u)
        Per arc, which components are held at a bound (1) and at which value.
    clo, chi : ndarray, shape (n_u,)
        Saturation of the free components (the control bounds in the saturated
        stage, infinite in the multi-arc stage).
    switches : list of (int, float)
        For each interior switching time, the component that meets its bound there
        and that bound: the switching condition is ``u_free_i(tau) = bound``.
    """

    pin: np.ndarray
    value: np.ndarray
    clo: np.ndarray
    chi: np.ndarray
    switches: list

    @property
    def K(self) -> int:
        return self.pin.shape[0]

    def law(self, k: int) -> tuple:
        return self.clo, self.chi, self.pin[k], self.value[k]


class _Problem:
    """The multi-arc boundary-value problem of one OCP and arc structure for solve_bvp.

    The state of solve_bvp stacks the arcs, ``Y = [y_1; ...; y_K]`` on a common
    ``sigma in [0, 1]``; its unknown parameters are the interior switching times and,
    when free, the final time.
    """

    def __init__(self, ocp: OCP, bf: _BVPFunctions, arcs: _Arcs):
        self.ocp, self.bf, self.arcs = ocp, bf, arcs
        self.n = ocp.n_x
        self.N = 2 * ocp.n_x
        self.free_tf = ocp.free_final_time
        self.n_q = arcs.K - 1 + (1 if self.free_tf else 0)
        self.pvec = ocp.parameter_vector
        self.x0 = np.array([0.0 if v is None else v for v in ocp.x_initial])
        self.xf = np.array([0.0 if v is None else v for v in ocp.x_final])
        self.m0 = np.array([v is not None for v in ocp.x_initial], dtype=float)
        self.mf = np.array([v is not None for v in ocp.x_final], dtype=float)

    def times(self, q) -> np.ndarray:
        """``tau_0 = 0, tau_1, ..., tau_K = t_f``."""
        K = self.arcs.K
        tf = float(q[-1]) if self.free_tf else self.ocp.t_final
        return np.concatenate([[0.0], np.asarray(q[: K - 1], dtype=float), [tf]])

    def _q_index(self, j):
        """Index of ``tau_j`` in the parameter vector, or None where it is a constant."""
        if 1 <= j <= self.arcs.K - 1:
            return j - 1
        if j == self.arcs.K and self.free_tf:
            return self.arcs.K - 1
        return None

    # CasADi evaluates a function column by column when given (rows, m) inputs,
    # which is exactly solve_bvp's vectorised layout.
    def fun(self, s, Y, q=()):
        tau, N = self.times(q), self.N
        out = np.empty_like(Y)
        for k in range(self.arcs.K):
            out[k * N : (k + 1) * N] = self.bf.arc(
                s[None, :], Y[k * N : (k + 1) * N], tau[k], tau[k + 1], self.pvec, *self.arcs.law(k)
            ).full()
        return out

    def fun_jac(self, s, Y, q=()):
        tau, N, M = self.times(q), self.N, s.size
        K = self.arcs.K
        dfdy = np.zeros((N * K, N * K, M))
        dfdq = np.zeros((N * K, self.n_q, M))
        for k in range(K):
            rows = slice(k * N, (k + 1) * N)
            Jy, Ja, Jb = (
                J.full() for J in self.bf.arc_jac(s[None, :], Y[rows], tau[k], tau[k + 1], self.pvec, *self.arcs.law(k))
            )
            dfdy[rows, rows] = Jy.reshape(N, M, N).transpose(0, 2, 1)
            for j, J in ((k, Ja), (k + 1, Jb)):
                iq = self._q_index(j)
                if iq is not None:
                    dfdq[rows, iq] += J
        return (dfdy, dfdq) if self.n_q else dfdy

    def bc(self, Ya, Yb, q=()):
        tau, n, N, K = self.times(q), self.n, self.N, self.arcs.K
        r = [self.m0 * (Ya[:n] - self.x0) + (1 - self.m0) * Ya[n:N]]  # x_i(0) = x0_i, or lam_i(0) = 0
        r += [Ya[k * N : (k + 1) * N] - Yb[(k - 1) * N : k * N] for k in range(1, K)]  # continuity
        yK = Yb[(K - 1) * N :]
        r.append(self.bf.final(yK, tau[-1], self.pvec, self.xf, self.mf).full().ravel())
        for k, (i, bound) in enumerate(self.arcs.switches, start=1):
            r.append([float(self.bf.ufree(tau[k], Yb[(k - 1) * N : k * N], self.pvec)[i]) - bound])
        if self.free_tf:
            r.append(self.bf.hamilton(yK, tau[-1], self.pvec, *self.arcs.law(K - 1)).full().ravel())
        return np.concatenate(r)

    def bc_jac(self, Ya, Yb, q=()):
        tau, n, N, K = self.times(q), self.n, self.N, self.arcs.K
        R = N * K + self.n_q
        dA, dB, dQ = np.zeros((R, N * K)), np.zeros((R, N * K)), np.zeros((R, self.n_q))
        dA[np.arange(n), np.arange(n)] = self.m0
        dA[np.arange(n), n + np.arange(n)] = 1 - self.m0
        row = n
        for k in range(1, K):
            dA[row : row + N, k * N : (k + 1) * N] = np.eye(N)
            dB[row : row + N, (k - 1) * N : k * N] = -np.eye(N)
            row += N
        yK, iK = Yb[(K - 1) * N :], self._q_index(K)
        Jy, Jt = (J.full() for J in self.bf.final_jac(yK, tau[-1], self.pvec, self.xf, self.mf))
        dB[row : row + n, (K - 1) * N :] = Jy
        if iK is not None:
            dQ[row : row + n, iK] = Jt.ravel()
        row += n
        for k, (i, _) in enumerate(self.arcs.switches, start=1):
            Jt, Jy = (J.full() for J in self.bf.ufree_jac(tau[k], Yb[(k - 1) * N : k * N], self.pvec))
            dB[row, (k - 1) * N : k * N] = Jy[i]
            dQ[row, k - 1] = Jt[i, 0]
            row += 1
        if self.free_tf:
            Jy, Jt = (J.full() for J in self.bf.hamilton_jac(yK, tau[-1], self.pvec, *self.arcs.law(K - 1)))
            dB[row, (K - 1) * N :] = Jy.ravel()
            dQ[row, iK] = Jt[0, 0]
        return (dA, dB, dQ) if self.n_q else (dA, dB)

    def solve(self, s0, Y0, q0, tol, max_nodes, verbose):
        if self.n_q:
            args = dict(fun=self.fun, bc=self.bc, fun_jac=self.fun_jac, bc_jac=self.bc_jac, p=q0)
        else:  # solve_bvp calls fun(x, y) without the parameter argument when p is None
            args = dict(
                fun=lambda s, Y: self.fun(s, Y),
                bc=lambda a, b: self.bc(a, b),
                fun_jac=lambda s, Y: self.fun_jac(s, Y),
                bc_jac=lambda a, b: self.bc_jac(a, b),
            )
        # A diverging Newton iteration overflows on the way to its failure status; the
        # status reports it, floating-point warnings would only repeat it.
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            return solve_bvp(x=s0, y=Y0, tol=tol, max_nodes=max_nodes, verbose=2 if verbose else 0, **args)


class _Trajectory:
    """The solution of a multi-arc BVP as functions of time ``t`` in s."""

    def __init__(self, prob: _Problem, res):
        self.prob, self.res = prob, res
        self.tau = prob.times(res.p if prob.n_q else ())

    def _locate(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.clip(np.searchsorted(self.tau, t, side="right") - 1, 0, self.prob.arcs.K - 1)
        sigma = (t - self.tau[k]) / (self.tau[k + 1] - self.tau[k])
        return t, k, sigma

    def y(self, t):
        """``[x; lam]`` at times ``t``, shape (2 n_x, len(t))."""
        t, k, sigma = self._locate(t)
        N = self.prob.N
        Y = self.res.sol(sigma).reshape(self.prob.arcs.K, N, t.size)
        return Y[k, :, np.arange(t.size)].T

    def u(self, t):
        """Controls at times ``t``, shape (len(t), n_u)."""
        t, k, sigma = self._locate(t)
        out = np.empty((t.size, self.prob.ocp.n_u))
        N, bf = self.prob.N, self.prob.bf
        Y = self.res.sol(sigma)
        for kk in np.unique(k):
            j = np.nonzero(k == kk)[0]
            out[j] = (
                bf.control(
                    sigma[j][None, :],
                    Y[kk * N : (kk + 1) * N, j],
                    self.tau[kk],
                    self.tau[kk + 1],
                    self.prob.pvec,
                    *self.prob.arcs.law(kk),
                )
                .full()
                .T
            )
        return out

    def nodes(self):
        """Mesh nodes in s over all arcs (each join once) and ``y`` there."""
        N, K, s = self.prob.N, self.prob.arcs.K, self.res.x
        ts, ys = [], []
        for k in range(K):
            keep = slice(0 if k == 0 else 1, None)
            ts.append((self.tau[k] + s * (self.tau[k + 1] - self.tau[k]))[keep])
            ys.append(self.res.y[k * N : (k + 1) * N, keep])
        return np.concatenate(ts), np.hstack(ys)

    def cost(self):
        """``sum over arcs of the Gauss-Legendre integral of L`` plus ``M(t_f, x(t_f))``."""
        prob, N = self.prob, self.prob.N
        gx, gw = np.polynomial.legendre.leggauss(_COST_GAUSS_POINTS)
        a, b = self.res.x[:-1, None], self.res.x[1:, None]
        sq = (a + (b - a) * (gx + 1) / 2).ravel()
        wq = ((b - a) / 2 * gw).ravel()
        Yq = self.res.sol(sq)
        J = 0.0
        for k in range(prob.arcs.K):
            L = (
                prob.bf.integrand(
                    sq[None, :], Yq[k * N : (k + 1) * N], self.tau[k], self.tau[k + 1], prob.pvec, *prob.arcs.law(k)
                )
                .full()
                .ravel()
            )
            J += (self.tau[k + 1] - self.tau[k]) * float(L @ wq)
        x_end = self.res.y[(prob.arcs.K - 1) * N : (prob.arcs.K - 1) * N + prob.n, -1]
        return J + float(prob.ocp.functions().M(self.tau[-1], x_end, prob.pvec))


def _arc_structure(ocp: OCP, bf: _BVPFunctions, traj: _Trajectory) -> tuple[_Arcs, np.ndarray]:
    """Arcs and switching times of a saturated-control solution.

    A component is on its lower (upper) bound where the free minimiser lies below
    (above) it. Mode changes between neighbouring mesh points (and midpoints) are
    located by Brent's method on ``u_free_i(t) - bound`` along the spline.
    """
    lo, hi = (np.asarray(b, dtype=float) for b in ocp.u_bounds)
    tn, _ = traj.nodes()
    grid = np.unique(np.concatenate([tn, 0.5 * (tn[:-1] + tn[1:])]))
    pvec = ocp.parameter_vector

    def v(t):
        return bf.ufree(np.atleast_1d(t)[None, :], traj.y(t), pvec).full()  # (n_u, len(t))

    V = v(grid)
    mode = np.where(V < lo[:, None], -1, np.where(V > hi[:, None], 1, 0))
    events = []
    for i in range(ocp.n_u):
        for j in np.nonzero(np.diff(mode[i]))[0]:
            for bound in sorted(
                {
                    lo[i] if -1 in (mode[i, j], mode[i, j + 1]) else None,
                    hi[i] if 1 in (mode[i, j], mode[i, j + 1]) else None,
                }
                - {None}
            ):
                g = lambda t, i=i, bound=bound: float(v(t)[i, 0]) - bound  # noqa: E731
                events.append((brentq(g, grid[j], grid[j + 1], xtol=1e-14, rtol=1e-14), i, bound))
    events.sort()
    tau = np.array([0.0] + [e[0] for e in events] + [traj.tau[-1]])
    mid = v(0.5 * (tau[:-1] + tau[1:]))
    pin = ((mid < lo[:, None]) | (mid > hi[:, None])).T.astype(float)
    value = np.where(mid.T < lo, lo, np.where(mid.T > hi, hi, 0.0))
    n_u = ocp.n_u
    arcs = _Arcs(pin, value, np.full(n_u, -np.inf), np.full(n_u, np.inf), [(i, b) for _, i, b in events])
    return arcs, tau


class Indirect(Method):
    """Pontryagin's minimum principle solved as a boundary-value problem by ``solve_bvp``.

    Sign convention: ``H = L + lam^T f``, ``lam' = -dH/dx``, ``u* = argmin_u H`` (the
    costate is the gradient of the optimal cost-to-go, ``lam = dJ*/dx``; the LGR
    costate estimate uses the same convention).

    Options
    -------
    tol : float
        ``solve_bvp``'s ``tol``: bound on the relative collocation residual
        (default 1e-8); the boundary conditions are held to the same ``bc_tol``.
    max_nodes : int
        Largest number of mesh nodes along the trajectory (default 20000), per
        stage; in the multi-arc stage every arc carries the common mesh, so
        solve_bvp's limit there is ``max_nodes // arcs``.
    warm_start : str
        Registered direct method whose states and costate estimate start the BVP
        (default ``"lgr"``); it must yield a costate.
    nodes : int
        ``nodes`` of the warm-start solve (default 40); solve_bvp refines its own
        mesh from there.
    max_iter : int
        Iteration limit of the warm-start solve (default 3000): solve_bvp has no
        iteration limit of its own, only ``max_nodes``.
    warm_start_options : dict
        Further options of the warm-start method (default none; they override
        ``nodes`` and ``max_iter``). ``verify`` defaults to False there.
    verify_tol, verify, verbose
        As for every method.

    Supported problems
    ------------------
    ``n_u >= 1``; ``L``, ``f``, ``M`` smooth (no ``fabs``, ``fmax``, ``if_else``, ...);
    ``f`` affine in ``u``; ``dH/du`` linear in ``u`` with ``d2H/du2`` positive
    definite (a running cost quadratic and strictly convex in ``u``); box bounds on
    ``u`` only when ``d2H/du2`` is diagonal; no path constraints and no state bounds.
    Anything else raises ``ValueError`` before any work. A free final time is
    allowed; ``t_final_bounds`` are not constraints of the BVP: a solution outside
    them is reported as ``success=False``.

    Notes
    -----
    With ``dH/du = H_u0(t, x, lam) + H_uu(t, x) u``, the unconstrained minimiser is
    ``u_free = -H_uu^{-1} H_u0`` and the constrained one ``u* = clip(u_free, u_lo,
    u_hi)`` (componentwise saturation, exact for a diagonal ``H_uu``). Time is
    normalised, ``t = s t_f`` with ``s in [0, 1]``, and ``y = [x; lam]`` solves

        dy/ds = t_f [ f(t, x, u*);  -dH/dx(t, x, u*, lam) ]

    with ``n_x`` conditions at each end: ``x_i(0) = x0_i`` for fixed entries,
    ``lam_i(0) = 0`` for free ones; ``x_i(t_f) = xf_i`` for fixed entries,
    ``lam_i(t_f) = dM/dx_i`` for free ones. A free ``t_f`` is an unknown parameter of
    ``solve_bvp`` with the extra condition ``H(t_f) = -dM/dt_f`` (``H(t_f) = 0``
    without a Mayer time term). All Jacobians (``fun_jac``, ``bc_jac``) come from
    CasADi; the functions are derived once per :attr:`OCP.structure_key`, the OCP's
    parameter values and bounds enter as numeric arguments.

    *Bounded controls.* The saturation makes the right-hand side only piecewise
    smooth. At a kink the collocation residual falls only like ``O(h)`` while
    solve_bvp's residual estimate carries round-off ``~ eps |y| / h``, so tight
    tolerances are unreachable (on the hopper, ``tol = 1e-8`` exhausts any mesh).
    Hence two stages, no smoothing:

    1. the saturated law ``u*`` above, at ``tol = max(tol, 1e-6)``;
    2. the exact multi-arc problem on the arc structure stage 1 reveals: arcs
       ``[tau_{k-1}, tau_k]`` on which each control component is either free
       (``u_free``) or pinned at a bound, each mapped to ``sigma in [0, 1]`` and
       stacked into one solve_bvp system, the interior switching times ``tau_k``
       unknown parameters with the conditions ``u_free_i(tau_k) = bound`` (the
       component that switches there) and continuity ``y_{k+1}(0) = y_k(1)``. Every
       arc is smooth, so the requested ``tol`` is reached on a modest mesh. The
       result is checked against its own structure (free components within their
       bounds, pinned ones beyond them); a violation is ``success=False``.

    Without finite control bounds stage 1 alone runs, at ``tol``.

    The cost is ``J = sum_k (tau_k - tau_{k-1}) sum_i w_i L(sigma_i) + M(t_f,
    x(t_f))``: an 8-point Gauss-Legendre rule on every interval of the final mesh,
    evaluated on solve_bvp's C1 cubic spline and the arc's control law.

    ``state_at`` is that spline (arc by arc); ``control_at`` applies the control law
    to the spline's state and costate. ``costate`` is the BVP's ``lam`` at the mesh
    nodes. ``breakpoints`` are the switching times (where the control's derivative
    jumps), None without bounds.

    Extras: ``warm_start`` (dict: ``method``, ``cost``, ``success``, ``time_s`` of the
    warm start, or ``from_guess=True`` when a given Solution's costate was used),
    ``bvp_message``, ``bvp_status`` (solve_bvp's status code), ``mesh_nodes`` (of
    the common ``sigma`` mesh), ``max_rms_residual`` (largest relative collocation
    residual on the final mesh); with bounds ``saturated_stage`` (solve_bvp's
    message, iterations, mesh nodes and time of stage 1) and, once stage 1 has
    converged, ``switching_times`` (s) and ``arc_modes`` (per arc, each component's
    ``"free"``, ``"lower"`` or ``"upper"``). A failed stage 1 is returned as the
    result (its own iterate, ``success=False``).

    Stats: ``solve_time_s`` is the time inside solve_bvp (both stages, not the warm
    start), ``iterations`` solve_bvp's mesh iterations summed over the stages,
    ``n_variables`` = ``n_constraints`` = the size of the final Newton system
    (mesh nodes x 2 n_x x arcs, plus the switching times and a free final time).
    """

    name = "indirect"
    order = 5
    has_costate = True
    own_mesh = True
    options = {
        **COMMON_OPTIONS,
        "nodes": Option(
            40,
            int,
            lambda v: v >= 2,
            "an integer >= 2",
            "nodes of the warm-start direct solve (solve_bvp refines its own mesh)",
        ),
        "tol": Option(
            1e-8, float, lambda v: 0 < v < 1, "a number in (0, 1)", "solve_bvp's tol (relative collocation residual)"
        ),
        "max_nodes": Option(20000, int, lambda v: v >= 3, "an integer >= 3", "mesh-node limit of solve_bvp"),
        "warm_start": Option(
            "lgr", str, None, "a registered method name", "direct method giving the initial states and costates"
        ),
        "warm_start_options": Option({}, dict, None, "a dict of options", "further options of the warm-start method"),
    }

    # Derived BVP functions by OCP structure, shared across instances.
    _cache: ClassVar[LRUCache] = LRUCache(32)

    def __init__(self, **options):
        super().__init__(**options)
        from . import get_method  # lazily: methods/__init__ imports this module

        name = self.opts["warm_start"]
        if name == self.name:
            raise ValueError("option `warm_start` must name a direct method, not 'indirect' itself")
        try:
            cls = get_method(name)
        except ValueError as exc:
            raise ValueError(f"option `warm_start`: {exc}") from None
        if not cls.has_costate:
            raise ValueError(f"option `warm_start`: method {name!r} yields no costate estimate")
        try:
            self._warm = cls(
                **{
                    "verify": False,
                    "nodes": self.opts["nodes"],
                    "max_iter": self.opts["max_iter"],
                    **self.opts["warm_start_options"],
                }
            )
        except ValueError as exc:
            raise ValueError(f"option `warm_start_options`: {exc}") from None

    def functions(self, ocp: OCP) -> _BVPFunctions:
        """The BVP's CasADi functions for this structure, derived on first use."""
        key = ocp.structure_key
        bf = self._cache.get(key)
        if bf is None:
            bf = _derive(ocp)
            self._cache.put(key, bf)
        return bf

    @staticmethod
    def _check_class(ocp: OCP):
        if ocp.n_u == 0:
            raise ValueError("`n_u` = 0: the indirect method needs a control to minimise H over")
        if ocp.path_constraints is not None:
            raise ValueError("`path_constraints` are not supported by the indirect method")
        if np.isfinite(np.concatenate(ocp.x_bounds)).any():
            raise ValueError("`x_bounds` (state constraints) are not supported by the indirect method")

    @staticmethod
    def _check_values(ocp: OCP, bf: _BVPFunctions, guess: Guess):
        """Convexity along the guess and the bounded case's diagonal ``d2H/du2``."""
        if not bf.huu_diagonal and np.isfinite(np.concatenate(ocp.u_bounds)).any():
            raise ValueError(
                "`u_bounds` need a running cost whose Hessian d2H/du2 is diagonal "
                "(controls not coupled in L), so that saturating each component "
                "minimises H; this one couples them"
            )
        # H_uu depends on (t, x) at most; test it where the solution is expected to be.
        ts = np.linspace(0.0, guess.t_final, 5)
        for ti, xi in zip(ts, guess.x(ts)):
            Huu = bf.huu(ti, xi, ocp.parameter_vector).full()
            if not np.all(np.isfinite(Huu)) or np.any(np.linalg.eigvalsh(0.5 * (Huu + Huu.T)) <= 0):
                raise ValueError(
                    f"`running_cost` is not strictly convex in the controls: d2H/du2 = "
                    f"{Huu.tolist()} at t = {ti:.4g} s is not positive definite, so "
                    "dH/du = 0 has no unique minimiser (non-smooth or unsupported cost)"
                )

    def _initial_mesh(self, ocp: OCP, guess: Guess):
        """Mesh ``s``, ``y = [x; lam]`` and ``t_f`` guesses from a direct solve or a given Solution."""
        prev = guess.solution
        if prev is not None and prev.costate is not None:
            start, info = prev, {"method": prev.method, "cost": prev.cost, "from_guess": True}
        else:
            t0 = time.perf_counter()
            start = self._warm.solve(ocp, guess=guess)
            info = {
                "method": start.method,
                "cost": start.cost,
                "success": start.success,
                "time_s": time.perf_counter() - t0,
            }
            if start.costate is None:
                raise ValueError(f"option `warm_start`: method {start.method!r} returned no costate estimate")
        tf_start = start.t_final
        # solve_bvp needs strictly increasing nodes spanning [0, 1].
        node_s, keep = np.unique(np.asarray(start.t) / tf_start, return_index=True)
        s = np.unique(np.concatenate([[0.0], node_s, [1.0]]))
        s = s[(s >= 0.0) & (s <= 1.0)]
        lam = np.column_stack([np.interp(s, node_s, start.costate[keep, i]) for i in range(ocp.n_x)])
        y = np.vstack([start.state_at(s * tf_start).T, lam.T])
        if not np.all(np.isfinite(y)):
            raise ValueError(f"the warm start ({start.method}) has non-finite states or costates")
        if ocp.free_final_time:
            lo, hi = ocp.t_final_bounds
            tf = float(np.clip(tf_start, lo, hi))
        else:
            tf = ocp.t_final
        return s, y, tf, info

    def _solve(self, ocp: OCP, guess: Guess) -> Solution:
        self._check_class(ocp)
        fresh = ocp.structure_key not in self._cache
        bf = self.functions(ocp)
        self._check_values(ocp, bf, guess)
        s0, y0, tf0, warm_info = self._initial_mesh(ocp, guess)

        n_u, tol, max_nodes, verbose = ocp.n_u, self.opts["tol"], self.opts["max_nodes"], self.opts["verbose"]
        lo, hi = (np.asarray(b, dtype=float) for b in ocp.u_bounds)
        bounded = bool(np.isfinite(np.concatenate([lo, hi])).any())
        zeros = np.zeros((1, n_u))
        saturated = _Problem(ocp, bf, _Arcs(zeros, zeros, lo, hi, []))
        q0 = [tf0] if ocp.free_final_time else ()
        t0 = time.perf_counter()
        res = saturated.solve(s0, y0, q0, max(tol, _SATURATED_STAGE_TOL) if bounded else tol, max_nodes, verbose)
        solve_time = time.perf_counter() - t0
        traj, iterations, extras = _Trajectory(saturated, res), int(res.niter), {}
        success, status = bool(res.success), str(res.message)

        if bounded:
            extras["saturated_stage"] = {
                "bvp_message": res.message,
                "iterations": int(res.niter),
                "mesh_nodes": int(res.x.size),
                "solve_time_s": solve_time,
            }
        if bounded and res.success:
            arcs, tau = _arc_structure(ocp, bf, traj)
            prob = _Problem(ocp, bf, arcs)
            # A common sigma mesh for all arcs: as fine as stage 1's mesh per arc on average.
            sig = np.linspace(0.0, 1.0, int(np.clip(res.x.size // arcs.K, 20, 500)))
            Y0 = np.vstack([traj.y(tau[k] + sig * (tau[k + 1] - tau[k])) for k in range(arcs.K)])
            q0 = np.concatenate([tau[1:-1], [tau[-1]] if ocp.free_final_time else []])
            t0 = time.perf_counter()
            try:
                # `max_nodes` counts nodes along the whole trajectory; every arc has the common mesh.
                multi = prob.solve(sig, Y0, q0, tol, max(3, max_nodes // arcs.K), verbose)
            except MemoryError:
                # SuperLU refuses to factorise the Newton system of a runaway mesh (a tol
                # below what round-off allows); stage 1's solution is then the last iterate.
                multi = None
            solve_time += time.perf_counter() - t0
            if multi is None:
                success, status = (
                    False,
                    (
                        "multi-arc stage: solve_bvp ran out of memory factorising the Newton "
                        "system (tol too tight?); returning the saturated stage's solution"
                    ),
                )
            else:
                res, traj, iterations = multi, _Trajectory(prob, multi), iterations + int(multi.niter)
                success, status = bool(res.success), str(res.message)
                if success:
                    broken = _structure_violation(ocp, bf, traj, lo, hi, tol)
                    if broken:
                        success, status = False, f"{status}; the arc structure is inconsistent: {broken}"
            extras.update(switching_times=traj.tau[1:-1].copy() if multi else tau[1:-1], arc_modes=_modes(arcs, lo))

        tf = float(traj.tau[-1])
        if ocp.free_final_time and not ocp.t_final_bounds[0] <= tf <= ocp.t_final_bounds[1]:
            success = False
            status += f"; t_final = {tf:.6g} s lies outside `t_final_bounds` = {ocp.t_final_bounds}"
        t, Y = traj.nodes()
        n = ocp.n_x

        def state_interpolant(tq):
            return traj.y(tq)[:n].T

        prob = traj.prob
        n_var = res.x.size * prob.N * prob.arcs.K + prob.n_q
        stats = {
            "method": self.name,
            "build_time_s": bf.build_time_s if fresh else 0.0,
            "solve_time_s": solve_time,
            "iterations": iterations,
            # Newton solves a square system: collocation residuals plus boundary conditions.
            "n_variables": n_var,
            "n_constraints": n_var,
        }
        return Solution(
            success=success,
            status=status,
            cost=traj.cost(),
            t=t,
            x=Y[:n].T.copy(),
            u=traj.u(t),
            t_final=tf,
            costate=Y[n:].T.copy(),
            stats=stats,
            method=self.name,
            ocp=ocp,
            state_interpolant=state_interpolant,
            control_interpolant=traj.u,
            breakpoints=traj.tau.copy() if prob.arcs.K > 1 else None,
            extras={
                "warm_start": warm_info,
                "bvp_message": res.message,
                "bvp_status": int(res.status),
                "mesh_nodes": int(res.x.size),
                "max_rms_residual": float(np.max(res.rms_residuals)) if res.rms_residuals.size else 0.0,
                **extras,
            },
        )


def _modes(arcs: _Arcs, lo: np.ndarray) -> list[tuple[str, ...]]:
    """Per arc, each component's mode: ``"free"``, ``"lower"`` or ``"upper"``."""
    return [
        tuple(
            "free" if not arcs.pin[k, i] else ("lower" if arcs.value[k, i] == lo[i] else "upper")
            for i in range(arcs.pin.shape[1])
        )
        for k in range(arcs.K)
    ]


def _structure_violation(ocp: OCP, bf: _BVPFunctions, traj: _Trajectory, lo, hi, tol) -> str:
    """Where the multi-arc solution contradicts its own arc structure ("" if nowhere).

    On a free arc ``u_free`` must lie within the bounds, on a pinned arc beyond the
    bound it is pinned at (both up to a margin for the solver's tolerance).
    """
    t, Y = traj.nodes()
    V = bf.ufree(t[None, :], Y, ocp.parameter_vector).full()
    _, k, _ = traj._locate(t)
    arcs = traj.prob.arcs
    margin = (
        100
        * tol
        * np.maximum(
            1.0, np.maximum(np.abs(np.where(np.isfinite(lo), lo, 0)), np.abs(np.where(np.isfinite(hi), hi, 0)))
        )
    )
    for i in range(ocp.n_u):
        pin, val, v = arcs.pin[k, i], arcs.value[k, i], V[i]
        bad = np.where(
            pin == 1,
            np.where(val == lo[i], v > lo[i] + margin[i], v < hi[i] - margin[i]),
            (v < lo[i] - margin[i]) | (v > hi[i] + margin[i]),
        )
        if bad.any():
            j = int(np.argmax(bad))
            return f"control {i} at t = {t[j]:.6g} s (u_free = {v[j]:.6g}, arc {int(k[j])})"
    return ""
