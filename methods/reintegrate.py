"""Re-integrate a solution's dynamics under its applied control, piece by piece.

:func:`reintegrate` runs CasADi's CVODES, compiled and fed each piece's control as its
exact Chebyshev series, or scipy's DOP853. The compiled integrators are cached per OCP
structure (:func:`clear_integrator_cache`), and so are the mapped functions that
:func:`methods.verification.verify` evaluates along the re-integration.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Sequence

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from .cache import LRUCache
from .ocp import NumericFunction

if TYPE_CHECKING:
    from .solution import Solution

__all__ = ["reintegrate", "ReintegrationError", "INTEGRATORS", "clear_integrator_cache"]

#: Tolerances of the re-integration, relative and absolute (both integrators).
REINTEGRATION_TOL = 1e-10

#: The re-integrators :func:`verify` offers: CasADi's CVODES (compiled, the default)
#: and ``scipy.integrate.solve_ivp``'s DOP853 (Python, one control evaluation per stage).
INTEGRATORS = ("cvodes", "scipy")

#: The CVODES path feeds each piece's control to the integrator as a Chebyshev series
#: fitted through the interpolant; it is used only where that series reproduces
#: ``control_at`` on the comparison grid within this, relative to ``max(1, |u|)``
#: (exact polynomials agree to round-off, about 1e-13). Elsewhere the piece falls back
#: to scipy.
CONTROL_FIT_TOL = 1e-10


class ReintegrationError(RuntimeError):
    """The re-integration of a piece failed (the integrator's own message)."""


def reintegrate(
    sol: Solution,
    z0: ArrayLike,
    pieces: Sequence[tuple[float, float, ArrayLike]],
    integrator: str = "cvodes",
    tol: float = REINTEGRATION_TOL,
    with_cost: bool = True,
) -> tuple[list[np.ndarray], list[np.ndarray], set[str]]:
    """Integrate ``sol``'s dynamics with its applied control over consecutive pieces.

    Parameters
    ----------
    sol : Solution
        Its ``control_at`` clipped to ``u_bounds`` is the control.
    z0 : array_like
        State at the first piece's start (``n_x`` values, plus the running cost's
        integral so far when ``with_cost``).
    pieces : list of (a, b, t_eval)
        Consecutive intervals ``[a, b]`` (s), each free of breakpoints inside, so
        the control is smooth on it (where it jumps at ``b``, its left limit is
        applied), and increasing output times ``t_eval`` from ``a`` to ``b``
        included. Each piece starts from the previous one's end state.
    integrator : {"cvodes", "scipy"}
    tol : float
        Relative and absolute tolerance.
    with_cost : bool
        Integrate the running cost as an extra state.

    Returns
    -------
    t : list of ndarray
        Per piece, the output times (``t_eval``; for CVODES, whose output grid is
        normalised to ``[0, 1]``, to within 1e-12 of the piece's length).
    z : list of ndarray
        Per piece, the states at those times, shape (len(t_eval), len(z0)).
    used : set of str
        The integrators that ran: ``"cvodes"``, ``"scipy"`` (asked for, or a
        piece's control is not a polynomial CVODES can be fed exactly).

    Raises
    ------
    ReintegrationError
        An integrator failed or produced non-finite values.

    Notes
    -----
    CVODES (Adams, functional iteration: the flight dynamics are not stiff) runs in
    normalised time ``tau = (t - a) / (b - a)`` with ``dz/dtau = (b - a) [f, L]``; the
    control is ``clip(sum_k c_k T_k(2 tau - 1), u_lo, u_hi)``, a Chebyshev series whose
    coefficients ``c_k`` interpolate ``control_at`` at ``d + 1`` Chebyshev points, ``d``
    one less than the method's nodes in ``[a, b]`` (every method's control on a piece
    is a polynomial of at most that degree). The series is used only where it
    reproduces ``control_at`` on ``t_eval`` inside the piece within
    :data:`CONTROL_FIT_TOL`, so the integrator sees the solution's own interpolant, not
    an approximation of it; other pieces go to scipy. The coefficients, the piece, the
    bounds and the OCP's parameters are integrator parameters, so one compiled
    integrator serves every piece with the same normalised output grid and degree
    (consecutive ones in one call), across solves of one OCP structure
    (:func:`clear_integrator_cache`).
    """
    ocp = sol.ocp
    z = np.asarray(z0, dtype=float)
    plan = _cvodes_plan(sol, pieces) if integrator == "cvodes" else [None] * len(pieces)
    out_t, out_z, used = [], [], set()
    i = 0
    while i < len(pieces):
        if plan[i] is None:
            a, b, t_eval = pieces[i]
            t, zz = _scipy_piece(sol, z, a, b, np.asarray(t_eval, dtype=float), tol, with_cost)
            out_t.append(t)
            out_z.append(zz)
            used.add("scipy")
            z, i = zz[-1], i + 1
            continue
        key = plan[i][0]
        j = i + 1
        while j < len(pieces) and plan[j] is not None and plan[j][0] == key:
            j += 1
        F = _cvodes(ocp, key, tol, with_cost, j - i)
        try:
            zf = np.asarray(F(z, np.column_stack([plan[k][1] for k in range(i, j)])))
        except RuntimeError as exc:
            raise ReintegrationError(f"CVODES: {str(exc).strip().splitlines()[-1][:200]}") from None
        if not np.all(np.isfinite(zf)):
            raise ReintegrationError("CVODES produced non-finite states")
        m = len(key[1])
        for k in range(i, j):
            a, h = pieces[k][0], pieces[k][1] - pieces[k][0]
            zk = np.vstack([z, zf[:, (k - i) * m : (k - i + 1) * m].T])
            out_t.append(a + np.concatenate([[0.0], key[1]]) * h)
            out_z.append(zk)
            z = zk[-1]
        used.add("cvodes")
        i = j
    return out_t, out_z, used


def _scipy_piece(sol, z0, a, b, t_eval, tol, with_cost):
    """One piece of :func:`reintegrate` by ``solve_ivp`` (DOP853)."""
    ocp = sol.ocp
    fns = ocp.functions()
    fn = NumericFunction(fns.fL if with_cost else fns.f)
    p = ocp.parameter_vector
    ulo, uhi = (np.asarray(v, dtype=float) for v in ocp.u_bounds)
    end = np.nextafter(b, a)

    def rhs(t, z):
        # The control's left limit at the piece's end: DOP853's last stage sits on the
        # breakpoint, where a jumping control already holds the next piece's value.
        return fn(t, z[: ocp.n_x], np.clip(sol.control_at(min(t, end)), ulo, uhi), p)

    try:
        r = solve_ivp(rhs, (a, b), z0, method="DOP853", t_eval=t_eval, rtol=tol, atol=tol)
    except Exception as exc:  # a control interpolant that produced NaN, say
        raise ReintegrationError(str(exc)) from None
    if not r.success or not np.all(np.isfinite(r.y)):
        raise ReintegrationError(r.message)
    return r.t, r.y.T


def _cvodes_plan(sol: Solution, pieces) -> list:
    """Per piece, ``((degree, tau_out), parameters)`` of its CVODES call, or None
    where the Chebyshev series does not reproduce the control (see
    :func:`reintegrate`). One ``control_at`` call serves every piece, and the pieces
    of one degree are fitted and checked together."""
    ocp = sol.ocp
    n_u, n = ocp.n_u, len(pieces)
    nodes = np.sort(np.asarray(sol.t, dtype=float))
    a = np.array([pc[0] for pc in pieces], dtype=float)
    b = np.array([pc[1] for pc in pieces], dtype=float)
    h = b - a
    degrees = np.maximum(0, np.searchsorted(nodes, b, side="right") - np.searchsorted(nodes, a, side="left") - 1)
    grids = [np.asarray(pc[2], dtype=float) for pc in pieces]
    coefs = [np.zeros((d + 1, 0)) for d in degrees]
    good = np.ones(n, dtype=bool)
    if n_u:
        samples = [a[k] + (_chebyshev_points(int(degrees[k])) + 1) / 2 * h[k] for k in range(n)]
        inner = [g[1:-1] for g in grids]
        with np.errstate(all="ignore"):
            values = sol.control_at(np.concatenate(samples + inner))
        cut = np.cumsum([x.size for x in samples] + [x.size for x in inner])[:-1]
        parts = np.split(values, cut)
        for d in np.unique(degrees):
            ks = np.flatnonzero(degrees == d)
            d = int(d)
            S = np.stack([parts[k] for k in ks])  # (G, d + 1, n_u)
            C = np.einsum("ij,gjn->gin", _chebyshev_inverse(d), S)  # (G, d + 1, n_u)
            counts = np.array([inner[k].size for k in ks])
            pid = np.repeat(np.arange(ks.size), counts)
            t_in = np.concatenate([inner[k] for k in ks])
            own = np.concatenate([parts[n + k] for k in ks]) if t_in.size else np.zeros((0, n_u))
            with np.errstate(all="ignore"):
                x = np.clip(2 * (t_in - a[ks][pid]) / h[ks][pid] - 1, -1.0, 1.0)
                V = np.cos(np.arccos(x)[:, None] * np.arange(d + 1))  # T_j(x), (M, d + 1)
                err = np.abs(np.einsum("mj,mjn->mn", V, C[pid]) - own).max(axis=1, initial=0.0)
                worst = np.zeros(ks.size)
                np.maximum.at(worst, pid, err)
                scale = np.maximum(1.0, np.abs(S).max(axis=(1, 2)))
            ok = np.isfinite(C).all(axis=(1, 2)) & (worst <= CONTROL_FIT_TOL * scale)
            good[ks] = ok
            for g, k in enumerate(ks):
                coefs[k] = C[g]
    tail = np.concatenate(
        [np.asarray(ocp.u_bounds[0], dtype=float), np.asarray(ocp.u_bounds[1], dtype=float), ocp.parameter_vector]
    )
    plan = []
    for k in range(n):
        if not good[k]:
            plan.append(None)
            continue
        tau = np.round((grids[k][1:] - a[k]) / h[k], 12)
        tau[-1] = 1.0
        plan.append(((int(degrees[k]), tuple(tau)), np.concatenate([coefs[k].ravel(), [a[k], h[k]], tail])))
    return plan


@functools.lru_cache(maxsize=None)
def _chebyshev_points(d: int) -> np.ndarray:
    """The ``d + 1`` Chebyshev points of the first kind on [-1, 1]."""
    return np.cos(np.pi * (np.arange(d + 1) + 0.5) / (d + 1))


@functools.lru_cache(maxsize=None)
def _chebyshev_inverse(d: int) -> np.ndarray:
    """Values at :func:`_chebyshev_points` to Chebyshev coefficients (degree ``d``)."""
    return np.linalg.inv(np.polynomial.chebyshev.chebvander(_chebyshev_points(d), d))


#: Compiled re-integrators by (OCP structure, degree and normalised output grid,
#: tolerance, with cost, pieces a call), least recently used first out.
_INTEGRATOR_CACHE = LRUCache(256)


def clear_integrator_cache() -> None:
    """Empty the cache of compiled CVODES re-integrators."""
    _INTEGRATOR_CACHE.clear()


def _cvodes(ocp, piece_key: tuple, tol: float, with_cost: bool, count: int) -> ca.Function:
    """``F(z0, par) -> z``: ``count`` consecutive pieces of :func:`reintegrate` in one
    call (``par`` one column a piece; ``z`` the states at every piece's ``tau_out``,
    side by side), built once per key."""
    key = (ocp.structure_key, piece_key, tol, with_cost, count)
    hit = _INTEGRATOR_CACHE.get(key)
    if hit is not None:
        return hit[1]
    degree, tau_out = piece_key
    if count > 1:
        one = _cvodes(ocp, piece_key, tol, with_cost, 1)
        z0, pp = ca.MX.sym("z0", one.size1_in(0)), ca.MX.sym("par", one.size1_in(1))
        zs = one(z0, pp)
        step = ca.Function("step", [z0, pp], [zs[:, -1], zs])
        F = step.mapaccum("pieces", count)
        z0, pp = ca.MX.sym("z0", one.size1_in(0)), ca.MX.sym("par", one.size1_in(1), count)
        F = ca.Function("pieces", [z0, pp], [F(z0, pp)[1]])
    else:
        fns = ocp.functions()
        n_x, n_u = ocp.n_x, ocp.n_u
        tau, a, h = ca.SX.sym("tau"), ca.SX.sym("a"), ca.SX.sym("h")
        z = ca.SX.sym("z", n_x + (1 if with_cost else 0))
        c = ca.SX.sym("c", n_u * (degree + 1))
        lo, hi, p = ca.SX.sym("lo", n_u), ca.SX.sym("hi", n_u), ca.SX.sym("p", len(ocp.parameters))
        s = 2 * tau - 1
        T = [ca.SX(1.0), s]
        for _ in range(2, degree + 1):
            T.append(2 * s * T[-1] - T[-2])
        # c holds the (degree + 1, n_u) coefficients row by row: column-major (n_u, degree + 1).
        u = (
            ca.fmin(ca.fmax(ca.reshape(c, n_u, degree + 1) @ ca.vertcat(*T[: degree + 1]), lo), hi)
            if n_u
            else ca.SX(0, 1)
        )
        rhs = (fns.fL if with_cost else fns.f)(a + h * tau, z[:n_x], u, p)
        par = ca.vertcat(c, a, h, lo, hi, p)
        intg = ca.integrator(
            "reintegrate",
            "cvodes",
            {"x": z, "t": tau, "p": par, "ode": h * rhs},
            0.0,
            list(tau_out),
            {
                "abstol": tol,
                "reltol": tol,
                "linear_multistep_method": "adams",
                "nonlinear_solver_iteration": "functional",
                "disable_internal_warnings": True,
            },
        )
        z0, pp = ca.MX.sym("z0", z.shape[0]), ca.MX.sym("par", par.shape[0])
        F = ca.Function("piece", [z0, pp], [intg(x0=z0, p=pp)["xf"]])
    _INTEGRATOR_CACHE.put(key, (ocp.functions(), F))  # keeps the OCP, so the ids in the key, alive
    return F


#: ``fn.map(n)`` by ``(id(fn), n)`` (building a map costs more than evaluating it);
#: the value keeps ``fn`` alive, so its id is not reused.
_MAP_CACHE = LRUCache(256)


def _mapped(fn: ca.Function, n: int) -> ca.Function:
    key = (id(fn), n)
    hit = _MAP_CACHE.get(key)
    if hit is None:
        hit = (fn, fn.map(n))
        _MAP_CACHE.put(key, hit)
    return hit[1]
