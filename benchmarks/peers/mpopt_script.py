"""MPOPT on the hopper, self-contained: numpy, CasADi and mpopt only, no hopstudy.

MPOPT 1.0.2 needs Python >= 3.12, so the peers run may run this module with another
interpreter (``--python PATH``) as ``python -m benchmarks.peers.mpopt_script`` with the
repository root on ``PYTHONPATH``: it reads one problem as JSON on stdin and writes the
raw answer (nodes, cost, timings) as JSON on stdout (:mod:`.protocol`). hopstudy's
verification of that answer happens in hopstudy's own interpreter.

The problem carries the dynamics as a serialized CasADi function ``F(x, u) -> dx/dt``
(rad/s), the boundary postures ``x0``, ``xT`` (rad), ``T`` (s), ``u_max`` (rad/s),
``scheme`` ("LGR", "LGL", "LG"), ``segments`` and ``degree`` (the polynomial degree of
each segment), ``tol``, ``repeats``, and ``adaptive`` (``{"max_residual": ...,
"max_iter": ...}`` for MPOPT's ph-adaptive refinement, or null).

MPOPT's settings otherwise: its defaults, which bound the control also at the
midpoints between nodes (``midu = 1``), and its own initial guess from the same end
values (states linear in the node index from x0 to xT, controls constant at
(xT - x0)[1:] / T).
"""

from __future__ import annotations

import sys
import time

from .protocol import serve


def solve(pr: dict) -> dict:
    """Solve the problem ``pr`` (see the module docstring) with MPOPT: the raw answer."""
    import casadi as ca
    import numpy as np
    from mpopt import mp

    F = ca.Function.deserialize(pr["F"])
    x0, xT, T, u_max = np.asarray(pr["x0"]), np.asarray(pr["xT"]), float(pr["T"]), float(pr["u_max"])
    t_start = time.perf_counter()
    ocp = mp.OCP(n_states=3, n_controls=2, n_phases=1)
    ocp.dynamics[0] = lambda x, u, t: ca.vertsplit(F(ca.vertcat(*ca.vertsplit(x)), ca.vertcat(*ca.vertsplit(u))))
    ocp.running_costs[0] = lambda x, u, t: u[0] ** 2 + u[1] ** 2
    ocp.terminal_constraints[0] = lambda xf, tf, x0_, t0: [xf[i] - float(xT[i]) for i in range(3)]
    ocp.x00[0], ocp.xf0[0] = x0, xT
    u_line = (xT - x0)[1:] / T
    ocp.u00[0] = ocp.uf0[0] = u_line
    ocp.lbu[0], ocp.ubu[0] = -u_max, u_max
    ocp.lbtf[0] = ocp.ubtf[0] = T
    ocp.tf0[0] = T
    K, n = int(pr["segments"]), int(pr["degree"])
    ipopt = {"ipopt.tol": float(pr["tol"]), "record_time": True}
    adaptive = pr.get("adaptive")
    if adaptive:
        opt = mp.mpopt_ph_adaptive(
            ocp, n_segments=K, poly_orders=[n] * K, scheme=pr["scheme"], max_residual=float(adaptive["max_residual"])
        )
        t0 = time.perf_counter()
        sol = opt.solve_ph(max_iter=int(adaptive["max_iter"]), solve_dict={"nlp_solver_options": ipopt})
        build, times = None, [time.perf_counter() - t0]
    else:
        opt = mp.mpopt(ocp, n_segments=K, poly_orders=[n] * K, scheme=pr["scheme"])
        opt.create_solver(options=ipopt)
        build = time.perf_counter() - t_start
        sol = opt.solve()
        times = []
        for _ in range(max(1, int(pr["repeats"]))):
            t0 = time.perf_counter()
            sol = opt.solve()  # the built NLP, from MPOPT's initial guess again
            times.append(time.perf_counter() - t0)
    st = opt.nlp_solver.stats()
    post = opt.process_results(sol, plot=False, residual_dx=False)
    x, u, t, _ = post.get_data(interpolate=False)
    return {
        "t": np.asarray(t, dtype=float).ravel().tolist(),
        "x": np.asarray(x, dtype=float).tolist(),
        "u": np.asarray(u, dtype=float).tolist(),
        "cost": float(sol["f"]),
        "success": bool(st.get("success")),
        "status": str(st.get("return_status", "")),
        "iterations": st.get("iter_count"),
        "solver_s": st.get("t_wall_total"),
        "build_s": build,
        "python": sys.version.split()[0],
        "casadi": ca.__version__,
        "times": times,
        "degrees": [int(p) for p in opt.poly_orders],
        "seg_widths": [float(h) for h in np.asarray(opt._nlp_sw_params, dtype=float).ravel()],
    }


if __name__ == "__main__":
    serve(solve)
