"""The energy confirmation of fig5's shortest flights: its time per method and margin.

Where fig5's minimum time does not verify (P0 = -0.01, 0 and 0.01 kg m^2/s at
u_max = 6 rad/s), :func:`studies.feasibility.time_window` proves a flight time feasible
by a verified energy-optimal solve just above the shortest converged minimum time. This
script finds that candidate as the window does (the minimum-time problem on LGL's 16 x 10
nodes from the scenario's T and :func:`studies.feasibility.start_times`, the shortest
converged one), then times the confirmation at each margin on each method's adaptive mesh
from the window's 16 x 10 start mesh: LGR and LG with free knots (the window's
``exact_method`` and a second method), LGL with placed breaks (the window's fallback,
what every confirmation ran on before 2026-12-25). Each row is one whole ``solve()``
call, build and verification included, with the NLP cache cleared before it.

    python benchmarks/confirm.py [--quick] [--out DIR] [--p0 0.01,0,-0.01]

``--quick`` runs LGR at the 1e-3 margin only (the smoke test's mode).

Writes ``confirm.csv`` and ``confirm.md``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from _common import RESULTS, CpuSteal, write_tables

MARGINS = (1e-6, 1e-3)
CONFIGS = (
    ("lgr", {}),
    ("lg", {}),
    ("lgl", {"knots": "fixed"}),
)


def candidate(ocp):
    """The shortest converged minimum-time flight of the window's search (LGL, 16 x 10)."""
    from studies.feasibility import DEFAULT_T_CAP, DEFAULT_T_LO, GLOBAL_TIME_STARTS, start_times
    from studies.feasibility.transforms import solve_time_extremal

    bounds = (DEFAULT_T_LO, DEFAULT_T_CAP)
    sols = [
        solve_time_extremal(ocp.replace(t_final=T0), "min", bounds, "lgl", nodes=10, segments=16)
        for T0 in [ocp.t_final, *start_times(*bounds, GLOBAL_TIME_STARTS)]
    ]
    return min((s for s in sols if s.success), key=lambda s: s.t_final)


def main(argv=None) -> int:
    import hopmodel
    from methods import clear_build_cache, solve
    from methods.refinement import switch_times_of

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(RESULTS))
    ap.add_argument("--p0", default="0.01,0,-0.01", help="comma-separated P0 values, kg m^2/s")
    ap.add_argument("--quick", action="store_true", help="LGR at the 1e-3 margin only")
    args = ap.parse_args(argv)
    margins, configs = (MARGINS[-1:], CONFIGS[:1]) if args.quick else (MARGINS, CONFIGS)
    rows = []
    steal = CpuSteal().start()
    for P0 in (float(v) for v in args.p0.split(",")):
        ocp = hopmodel.flight_ocp(hopmodel.paper_scenario("seed").replace(P0=P0))
        cand = candidate(ocp)
        for margin in margins:
            T = cand.t_final * (1 + margin)
            for method, extra in configs:
                clear_build_cache()
                t0 = time.perf_counter()
                sol = solve(
                    ocp.replace(t_final=T), method=method, guess=cand, mesh="adaptive", nodes=10, segments=16, **extra
                )
                wall = time.perf_counter() - t0
                rows.append(
                    {
                        "P0": P0,
                        "candidate (s)": f"{cand.t_final:.9f}",
                        "margin": f"{margin:.0e}",
                        "T (s)": f"{T:.9f}",
                        "method": method + (" placed" if extra else " free knots"),
                        "verified": sol.verified,
                        "solves": len(sol.stats.get("mesh_history") or []),
                        "time (s)": round(wall, 2),
                        "J": f"{sol.cost:.9f}",
                        "switches (s)": ", ".join(f"{v:.5f}" for v in switch_times_of(sol)) if sol.verified else "",
                    }
                )
                print(rows[-1], flush=True)
    columns = list(rows[0])
    paths = write_tables(
        rows,
        columns,
        Path(args.out),
        "confirm",
        "fig5: the energy confirmation of the shortest flight, per method and margin",
        notes=["Each row: one cold solve() call (build, IPOPT, refinement, verification) from the candidate."],
        steal=steal.stop(),
    )
    print("\n".join(str(p) for p in paths))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
