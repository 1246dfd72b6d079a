"""hopstudy's own methods as rows of the peers table: build, timed re-solves, whole verified calls."""

from __future__ import annotations

import time

from .._common import median_spread, straight_line_guess
from .settings import ADAPTIVE_MESH_TOL, TOL


def run_hopstudy(method, sc, ocp, intervals, repeats):
    from methods import clear_build_cache, get_method
    from methods.direct import AUTO_MX_SOLVES

    guess = straight_line_guess(sc)
    method, _, k = method.partition("/")
    if k.startswith("adaptive"):
        mesh = {"mesh": "adaptive", "mesh_tol": float(k.partition("@")[2] or ADAPTIVE_MESH_TOL)}
    else:
        segments = int(k) if k else 1
        mesh = {"nodes": intervals // segments, "segments": segments} if k else {"nodes": intervals}
    m = get_method(method)(**mesh, tol=TOL, verify=False)
    clear_build_cache()  # the first call pays the build, whatever ran before in this process
    first = time.perf_counter()
    sol = m.solve(ocp, guess=guess)
    first = time.perf_counter() - first
    build = sol.stats.get("build_time_s", 0.0)
    # symbolic="auto" builds each structure as MX and rebuilds it as SX for its third
    # solve: solve until every NLP (an adaptive mesh's too) is on that final graph, so
    # the timed calls below reuse their builds, as the table says.
    for _ in range(AUTO_MX_SOLVES):
        m.solve(ocp, guess=guess)
    times, solver = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        s = m.solve(ocp, guess=guess)
        times.append(time.perf_counter() - t0)
        solver.append(s.stats.get("solver_time_s"))
    # The whole verified call a user makes (the default verification, CVODES), on
    # the NLPs built above.
    checked = get_method(method)(**mesh, tol=TOL)
    calls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        checked.solve(ocp, guess=guess)
        calls.append(time.perf_counter() - t0)
    note = ", ".join(f"{a}={b}" for a, b in mesh.items()) + "; IPOPT via CasADi"
    if k.startswith("adaptive"):
        note += f"; {sol.stats.get('mesh_status')}; solve_s is the whole refinement"
    return {
        "build_s": build,
        "first_call_s": first,
        "times": times,
        "call_s": median_spread(calls)[0],
        "solver_s": median_spread(solver)[0],
        "iterations": sol.stats.get("iterations"),
        "nodes": sol.t.size,
        "note": note,
    }, sol
