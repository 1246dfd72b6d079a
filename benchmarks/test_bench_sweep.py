"""Sweep throughput: the paper's P0 sweep with build-once re-solving and continuation,
against rebuilding and cold-starting every case.

Run::

    pytest benchmarks/test_bench_sweep.py                        # quick: 7 of the 31 P0 values, T = 0.5, unbounded
    HOPSTUDY_BENCH_FULL=1 pytest benchmarks/test_bench_sweep.py  # the whole grid: 31 values, the four settings

The grid is ``studies/paper.toml``'s fig6 group: P0 from -0.1 to 0.2 kg m^2/s in 31
values, at each of T = 0.5 and 1.0 s with u_max = 6 rad/s and unbounded, solved as
that group is: ``lgl`` on 2 segments of 20 nodes. Each setting is one continuation
chain (the study runner's unit of work); a last ``whole grid`` row sums the four.

- ``reuse``: the build cache is emptied once, then every case is solved in grid
  order with the one NLP built for the first, warm-started (primal and dual) from
  the last verified solution (continuation), as the study runner does.
- ``rebuild``: the build cache is emptied before every case, which is solved from
  the straight-line guess (cold start).

Timed: the solve calls (build included where it happens), not the verification,
which is done outside the timed part for both (and is the same work for both).
``test_sweep_agreement`` then compares the optima case by case: costs must agree to
1e-6 relative where both verified; disagreements (different local optima, a case
verified by one only) are listed in ``benchmarks/results/sweep.md``, not failed.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from _common import full_mode

MESH = {"nodes": 20, "segments": 2}  # studies/paper.toml, group fig6
SETTINGS = {"T0.5-unbounded": {"T": 0.5, "u_max": math.inf}, "T0.5-umax6": {"T": 0.5, "u_max": 6.0},
            "T1.0-unbounded": {"T": 1.0, "u_max": math.inf}, "T1.0-umax6": {"T": 1.0, "u_max": 6.0}}
WHOLE = "whole grid"
TITLE = "P0 sweep: build once + continuation against rebuild + cold start"
REL_TOL = 1e-6
COLUMNS = ["setting", "arm", "cases", "wall_s", "build_s", "solver_s", "per_case_ms", "verified", "iterations",
           "ratio", "agree", "disagree", "only_one_verified", "note"]
NOTES = ["reuse: one NLP (lgl, 2 segments of 20 nodes, as the paper study's fig6) for the whole sweep, each case "
         "warm-started from the last verified solution; rebuild: build cache emptied before every case, straight-line "
         "guess.",
         "wall_s: the solve calls only (builds included), verification outside; ratio = rebuild wall_s / reuse "
         "wall_s (issue 6's target: >= 5); whole grid: the four settings' sums.",
         "An infeasible case costs both arms about the same: IPOPT needs 40-110 iterations to declare it "
         "infeasible from either start, so settings that are mostly infeasible gain only the builds.",
         "Command: HOPSTUDY_BENCH_FULL=1 pytest benchmarks/test_bench_sweep.py"]

_RESULTS: dict = {}


def _grid(full: bool):
    P0 = np.linspace(-0.1, 0.2, 31)
    return P0 if full else P0[::5]


def _settings(full: bool):
    return list(SETTINGS) if full else list(SETTINGS)[:1]


def pytest_generate_tests(metafunc):
    full = full_mode(metafunc.config)
    if "arm" in metafunc.fixturenames:
        metafunc.parametrize(("setting", "arm"), [(s, a) for s in _settings(full) for a in ("reuse", "rebuild")])
    elif "setting" in metafunc.fixturenames:
        metafunc.parametrize("setting", _settings(full))


def _sweep(setting: str, arm: str, P0s) -> dict:
    from hopmodel import flight_ocp, paper_scenario
    from methods import clear_build_cache, solve
    from methods.solution import verify

    base = paper_scenario("seed").replace(**SETTINGS[setting])
    clear_build_cache()
    timed, builds, solver, iterations, costs, verified, prev = 0.0, 0.0, 0.0, 0, [], [], None
    for P0 in P0s:
        ocp = flight_ocp(base.replace(P0=float(P0)))
        if arm == "rebuild":
            clear_build_cache()
        guess = prev if arm == "reuse" else None
        t0 = time.perf_counter()
        sol = solve(ocp, method="lgl", **MESH, guess=guess, verify=False)
        timed += time.perf_counter() - t0
        st = sol.stats
        builds += st.get("build_time_s") or 0.0
        solver += st.get("solver_time_s") or 0.0
        iterations += st.get("iterations") or 0
        ok = bool(sol.success and verify(sol).passed)
        costs.append(float(sol.cost))
        verified.append(ok)
        if ok:
            prev = sol
    return {"wall_s": timed, "build_s": builds, "solver_s": solver, "iterations": iterations,
            "costs": costs, "verified": verified, "P0": [float(p) for p in P0s]}


def test_sweep(benchmark, bench_tables, bench_full, setting, arm):
    P0s = _grid(bench_full)
    out = {}

    def run():
        out.update(_sweep(setting, arm, P0s))

    benchmark.pedantic(run, rounds=1, iterations=1)
    _RESULTS[(setting, arm)] = out
    n = len(P0s)
    row = {"setting": setting, "arm": arm, "cases": n, "wall_s": out["wall_s"], "build_s": out["build_s"],
           "solver_s": out["solver_s"], "per_case_ms": 1e3 * out["wall_s"] / n, "verified": sum(out["verified"]),
           "iterations": out["iterations"]}
    benchmark.extra_info.update({k: v for k, v in row.items() if k not in ("setting", "arm")})
    bench_tables.add("sweep", TITLE, COLUMNS, row, NOTES)


def test_sweep_agreement(bench_tables, setting):
    a, b = _RESULTS.get((setting, "reuse")), _RESULTS.get((setting, "rebuild"))
    if not a or not b:
        pytest.skip("needs both arms of test_sweep in the same session")
    agree, disagree, one = 0, [], []
    for P0, ca, cb, va, vb in zip(a["P0"], a["costs"], b["costs"], a["verified"], b["verified"]):
        if va and vb:
            if abs(ca - cb) <= REL_TOL * max(1.0, abs(cb)):
                agree += 1
            else:
                disagree.append(f"P0={P0:+.3f}: reuse {ca:.8g}, rebuild {cb:.8g}")
        elif va != vb:
            one.append(f"P0={P0:+.3f}: verified by {'reuse' if va else 'rebuild'} only")
    ratio = b["wall_s"] / a["wall_s"] if a["wall_s"] else math.nan
    note = "; ".join(disagree + one) or "all optima agree"
    bench_tables.add("sweep", TITLE, COLUMNS,
                     {"setting": setting, "arm": "comparison", "cases": len(a["P0"]), "ratio": ratio,
                      "agree": agree, "disagree": len(disagree), "only_one_verified": len(one), "note": note},
                     NOTES)
    print(f"{setting}: rebuild/reuse = {ratio:.2f}x; {agree} agree, {len(disagree)} disagree, "
          f"{len(one)} verified by one arm only")


def test_sweep_whole_grid(bench_tables, bench_full):
    settings = _settings(bench_full)
    runs = {(s, arm): _RESULTS.get((s, arm)) for s in settings for arm in ("reuse", "rebuild")}
    if len(settings) < 2 or not all(runs.values()):
        pytest.skip("needs both arms of every setting of the full grid in the same session")
    total = {arm: {k: sum(runs[(s, arm)][k] for s in settings) for k in ("wall_s", "build_s", "solver_s", "iterations")}
             for arm in ("reuse", "rebuild")}
    n = sum(len(runs[(s, "reuse")]["P0"]) for s in settings)
    for arm, t in total.items():
        bench_tables.add("sweep", TITLE, COLUMNS,
                         {"setting": WHOLE, "arm": arm, "cases": n, **t, "per_case_ms": 1e3 * t["wall_s"] / n,
                          "verified": sum(sum(runs[(s, arm)]["verified"]) for s in settings)}, NOTES)
    ratio = total["rebuild"]["wall_s"] / total["reuse"]["wall_s"]
    bench_tables.add("sweep", TITLE, COLUMNS, {"setting": WHOLE, "arm": "comparison", "cases": n, "ratio": ratio},
                     NOTES)
    print(f"whole grid: rebuild/reuse = {ratio:.2f}x over {n} cases")
