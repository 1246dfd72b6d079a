"""YAPSS on the hopper, self-contained: numpy, CasADi and yapss only, no hopstudy.

YAPSS 0.2.3 pins ``casadi <= 3.7.2`` and hopstudy runs on CasADi 3.8, so the peers
run may run this module in a side environment (``--yapss-python PATH``, made by
:mod:`.envs`) as ``python -m benchmarks.peers.yapss_script`` with the repository root
on ``PYTHONPATH``: it reads one problem as JSON on stdin and writes the raw answer as
JSON on stdout (:mod:`.protocol`). hopstudy's verification of that answer happens in
hopstudy's own interpreter.

The problem carries the dynamics as a tape (:func:`.protocol.tape`) of ``F(x, u) ->
dx/dt`` (rad/s), replayed on YAPSS's traced symbols; the boundary postures ``x0``,
``xT`` (rad), ``T`` (s), ``u_max`` (rad/s), ``scheme`` ("LGR", "LGL", "LG"),
``segments`` (equal in length), ``points`` (collocation points per segment), ``tol``
and ``repeats``. The initial guess: states on the straight line from x0 to xT,
controls constant at (xT - x0)[1:] / T. CasADi derivatives (``"auto"``), IPOPT
through YAPSS's own binding, YAPSS's defaults otherwise.

The answer: ``t``, ``x`` (the state nodes), ``t_c``, ``u_c`` (the control nodes),
``cost``, ``ipopt_status`` (0 is success) and its ``message``, ``first_s`` (the first
``solve()``, set-up included) and ``times`` (the re-solves, each of which builds its
NLP anew, as YAPSS does), and the versions it ran on.
"""

from __future__ import annotations

import sys
import time

from .protocol import ARITHMETIC, replay, serve


def solve(pr: dict) -> dict:
    """Solve the problem ``pr`` (see the module docstring) with YAPSS: the raw answer."""
    import casadi as ca
    import numpy as np
    import yapss
    from yapss.math import arctan2

    # numpy's functions, which YAPSS's traced symbols support (arctan2 its own).
    ops = {
        **ARITHMETIC,
        "atan2": arctan2,
        "sin": np.sin,
        "cos": np.cos,
        "tan": np.tan,
        "sqrt": np.sqrt,
        "exp": np.exp,
        "log": np.log,
        "fabs": np.abs,
    }
    x0, xT, T = np.asarray(pr["x0"], dtype=float), np.asarray(pr["xT"], dtype=float), float(pr["T"])
    K, n = int(pr["segments"]), int(pr["points"])
    u_line = (xT - x0)[1:] / T
    t_start = time.perf_counter()
    p = yapss.Problem(name="hopper", nx=[3], nu=[2], nq=[1])

    def objective(arg):
        arg.objective = arg.phase[0].integral[0]

    def continuous(arg):
        x, u = arg.phase[0].state, arg.phase[0].control
        arg.phase[0].dynamics[:] = replay(pr["F"], [x, u], ops)[0]
        arg.phase[0].integrand[:] = (u[0] * u[0] + u[1] * u[1],)

    p.functions.objective, p.functions.continuous = objective, continuous
    b = p.bounds.phase[0]
    b.initial_time.lower = b.initial_time.upper = 0.0
    b.final_time.lower = b.final_time.upper = T
    b.initial_state.lower[:] = b.initial_state.upper[:] = x0
    b.final_state.lower[:] = b.final_state.upper[:] = xT
    b.control.lower[:], b.control.upper[:] = -float(pr["u_max"]), float(pr["u_max"])
    g = p.guess.phase[0]
    g.time = (0.0, T)
    g.state = tuple((float(a), float(c)) for a, c in zip(x0, xT))
    g.control = tuple((float(v), float(v)) for v in u_line)
    g.integral = (float(u_line @ u_line * T),)
    p.mesh.phase[0].collocation_points = K * [n]
    p.mesh.phase[0].fraction = K * [1 / K]
    p.spectral_method = pr["scheme"].lower()
    p.derivatives.method = "auto"  # CasADi's derivatives (YAPSS's default, said once)
    p.ipopt_options.tol = float(pr["tol"])
    p.ipopt_options.print_level = 0
    p.ipopt_options.sb = "yes"
    sol = p.solve()
    first = time.perf_counter() - t_start
    times = []
    for _ in range(int(pr["repeats"])):
        t0 = time.perf_counter()
        p.solve()  # YAPSS builds its NLP anew in every solve()
        times.append(time.perf_counter() - t0)
    ph = sol.phase[0]
    return {
        "t": np.asarray(ph.time, dtype=float).tolist(),
        "x": np.asarray(ph.state, dtype=float).T.tolist(),
        "t_c": np.asarray(ph.time_c, dtype=float).tolist(),
        "u_c": np.asarray(ph.control, dtype=float).T.tolist(),
        "cost": float(sol.objective),
        "ipopt_status": int(sol.nlp_info.ipopt_status),
        "message": str(sol.nlp_info.ipopt_status_message),
        "first_s": first,
        "times": times,
        "python": sys.version.split()[0],
        "casadi": ca.__version__,
        "yapss": yapss.__version__,
    }


if __name__ == "__main__":
    serve(solve)
