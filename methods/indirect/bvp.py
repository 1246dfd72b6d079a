"""The multi-arc boundary-value problem of one OCP and arc structure, solved by ``scipy.integrate.solve_bvp``.

An arc structure (:class:`_Arcs`) says on which arcs each control component is free or
pinned at a bound; :class:`_Problem` stacks the arcs into one solve_bvp system with the
switching times as unknown parameters, :class:`_Trajectory` is its solution as functions
of time. :func:`_arc_structure` reads the structure off a saturated-control solution,
:func:`_structure_violation` checks a solution against its own structure.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_bvp
from scipy.optimize import OptimizeResult, brentq

from ..ocp import OCP
from .pmp import _BVPFunctions

#: Gauss-Legendre points per final-mesh interval for the cost quadrature.
_COST_GAUSS_POINTS = 8

#: solve_bvp tolerance of the saturated-control stage. Its residual at a saturation
#: kink falls only like O(h), and the residual estimate carries round-off of order
#: eps |y| / h, so tolerances much below ~1e-7 are out of reach there; 1e-6 locates
#: the switching times well enough for the exact multi-arc stage.
_SATURATED_STAGE_TOL = 1e-6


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

    def times(self, q: ArrayLike) -> np.ndarray:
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
    def fun(self, s: np.ndarray, Y: np.ndarray, q: ArrayLike = ()) -> np.ndarray:
        tau, N = self.times(q), self.N
        out = np.empty_like(Y)
        for k in range(self.arcs.K):
            out[k * N : (k + 1) * N] = self.bf.arc(
                s[None, :], Y[k * N : (k + 1) * N], tau[k], tau[k + 1], self.pvec, *self.arcs.law(k)
            ).full()
        return out

    def fun_jac(self, s: np.ndarray, Y: np.ndarray, q: ArrayLike = ()) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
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

    def bc(self, Ya: np.ndarray, Yb: np.ndarray, q: ArrayLike = ()) -> np.ndarray:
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

    def bc_jac(self, Ya: np.ndarray, Yb: np.ndarray, q: ArrayLike = ()) -> tuple[np.ndarray, ...]:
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

    def solve(
        self, s0: np.ndarray, Y0: np.ndarray, q0: ArrayLike, tol: float, max_nodes: int, verbose: bool
    ) -> OptimizeResult:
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

    def y(self, t: ArrayLike) -> np.ndarray:
        """``[x; lam]`` at times ``t``, shape (2 n_x, len(t))."""
        t, k, sigma = self._locate(t)
        N = self.prob.N
        Y = self.res.sol(sigma).reshape(self.prob.arcs.K, N, t.size)
        return Y[k, :, np.arange(t.size)].T

    def u(self, t: ArrayLike) -> np.ndarray:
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

    def nodes(self) -> tuple[np.ndarray, np.ndarray]:
        """Mesh nodes in s over all arcs (each join once) and ``y`` there."""
        N, K, s = self.prob.N, self.prob.arcs.K, self.res.x
        ts, ys = [], []
        for k in range(K):
            keep = slice(0 if k == 0 else 1, None)
            ts.append((self.tau[k] + s * (self.tau[k + 1] - self.tau[k]))[keep])
            ys.append(self.res.y[k * N : (k + 1) * N, keep])
        return np.concatenate(ts), np.hstack(ys)

    def cost(self) -> float:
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
