"""The python-control adapter: hopstudy's ``python-control`` method (``solve_ocp`` collocation, SLSQP)."""

from __future__ import annotations

import time

from .._common import straight_line_guess
from . import settings
from .settings import TOL


def run_python_control(sc, ocp, intervals, repeats):
    from methods import get_method

    guess = straight_line_guess(sc)
    m = get_method("python-control")(nodes=intervals, tol=TOL, max_iter=settings.SLSQP_MAXITER, verify=False)
    times, sol = [], None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        sol = m.solve(ocp, guess=guess)
        times.append(time.perf_counter() - t0)
    return {
        "build_s": sol.stats.get("build_time_s"),
        "first_call_s": times[0],
        "times": times,
        "solver_s": None,
        "iterations": sol.stats.get("iterations"),
        "nodes": sol.t.size,
        "note": f"hopstudy's python-control method, {intervals + 1} time points, SLSQP ftol={TOL:g}",
    }, sol
