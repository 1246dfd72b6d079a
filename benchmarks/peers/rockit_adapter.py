"""The rockit adapter: ``MultipleShooting`` (RK4) and ``DirectCollocation`` on the hopper, through IPOPT."""

from __future__ import annotations

import time

import numpy as np

from .._common import median_spread
from .interpolants import PiecewiseLagrange, hermite_state, peer_solution, piecewise_constant
from .settings import TOL


def run_rockit(kind, sc, ocp, intervals, repeats):
    import casadi as ca
    from rockit import DirectCollocation, MultipleShooting, Ocp

    fns = ocp.functions()
    P = ca.DM(ocp.parameter_vector)
    t_start = time.perf_counter()
    o = Ocp(T=float(sc.T))
    x, u = o.state(3), o.control(2)
    o.set_der(x, fns.f(0, x, u, P))  # the dynamics do not depend on t
    o.subject_to(o.at_t0(x) == sc.x0)
    o.subject_to(o.at_tf(x) == sc.xT)
    o.subject_to(-sc.u_max <= (u <= sc.u_max))
    o.add_objective(o.integral(u[0] ** 2 + u[1] ** 2))
    o.set_initial(x, ca.DM(sc.x0) + ca.DM(sc.xT - sc.x0) * o.t / sc.T)
    o.set_initial(u, ca.DM((sc.xT - sc.x0)[1:] / sc.T))
    o.solver(
        "ipopt",
        {
            "expand": True,
            "print_time": False,
            "record_time": True,
            "ipopt.tol": TOL,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
        },
    )
    o.method(MultipleShooting(N=intervals, intg="rk") if kind == "MultipleShooting" else DirectCollocation(N=intervals))
    try:
        sol = o.solve()
    except RuntimeError:  # rockit raises when IPOPT does not succeed
        sol = o.non_converged_solution
    first = time.perf_counter() - t_start
    st = sol.stats
    build = first - float(st.get("t_wall_total", 0.0))
    times, solver = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        try:
            s = o.solve()
        except RuntimeError:
            s = o.non_converged_solution
        times.append(time.perf_counter() - t0)
        solver.append(s.stats.get("t_wall_total"))
    tg, xs = sol.sample(x, grid="control")
    _, us = sol.sample(u, grid="control")
    xs, us = np.asarray(xs), np.asarray(us)
    cost = float(sol.value(o.objective))
    if kind == "DirectCollocation":
        # The state is rockit's collocation polynomial on each interval: through the
        # interval's start and its collocation roots.
        tr, xr = sol.sample(x, grid="integrator_roots")
        tr, xr = np.asarray(tr, dtype=float).ravel(), np.asarray(xr, dtype=float).reshape(-1, 3)
        d = tr.size // intervals
        state = PiecewiseLagrange(
            [
                (np.concatenate([[tg[k]], tr[k * d : (k + 1) * d]]), np.vstack([xs[k], xr[k * d : (k + 1) * d]]))
                for k in range(intervals)
            ]
        )
    else:
        state = hermite_state(ocp, tg, xs, us)
    ps = peer_solution(
        ocp,
        f"rockit:{kind}",
        tg,
        xs,
        us,
        cost,
        st.get("success", False),
        st.get("return_status", ""),
        state,
        piecewise_constant(tg, us),
        tg,
    )
    note = (
        "MultipleShooting(N=%d, intg='rk')" % intervals
        if kind == "MultipleShooting"
        else "DirectCollocation(N=%d) (degree 4, radau)" % intervals
    )
    return {
        "build_s": build,
        "first_call_s": first,
        "times": times,
        "solver_s": median_spread(solver)[0],
        "iterations": st.get("iter_count"),
        "nodes": tg.size,
        "note": note,
    }, ps
