"""Pontryagin's necessary conditions of an OCP, derived symbolically as the CasADi functions of its BVP.

:func:`_derive` forms ``H = L + lam^T f``, the costate equation ``lam' = -dH/dx``, the
control law ``u* = argmin_u H`` and the boundary, transversality and switching
conditions, with every Jacobian, once per OCP structure; on the way it checks that the
problem is of the class the method supports (smooth ``L``, ``f``, ``M``; ``f`` affine in
``u``; ``dH/du`` linear in ``u``).
"""

from __future__ import annotations

import dataclasses
import time

import casadi as ca

from ..ocp import OCP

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
