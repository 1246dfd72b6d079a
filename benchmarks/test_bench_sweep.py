"""Sweep throughput: the paper's fig6 chains with build-once re-solving and continuation,
with and without the min-max screen, against rebuilding and cold-starting every case.

Run::

    pytest benchmarks/test_bench_sweep.py                        # quick: 6 of the 41 P0 values, T = 0.5, u_max = 6
    HOPSTUDY_BENCH_FULL=1 pytest benchmarks/test_bench_sweep.py  # the whole grid: 41 values, the four settings
    HOPSTUDY_BENCH_FULL=1 pytest benchmarks/test_bench_sweep.py -k umax6   # the two bounded chains only

The grid, the mesh and the screen are read from ``studies/paper.toml``'s fig6 group:
P0 from -0.2 to 0.2 kg m^2/s in 41 values, at each of T = 0.5 and 1.0 s with
u_max = 6 rad/s and unbounded, ``lgl`` on an adaptive mesh from 4 segments of 10
nodes. Each setting is one continuation chain (the study runner's unit of work); a
last ``whole grid`` row sums the settings run.

- ``reuse``: the build cache is emptied once, then every case is solved in grid
  order with the NLPs built for the first, warm-started (primal and dual) from the
  last verified solution (continuation), as the study runner's forward pass does.
- ``screen``: as ``reuse``, each case first screened by its min-max bound ``s*``
  (``studies.screen.BoundScreen``, the group's ``screen = "min_control_bound"``):
  a case with ``s* > u_max (1 + margin)`` is infeasible without the energy solve,
  except after a verified case; a screened case next to a verified right neighbour
  is then solved from it (the runner's neighbour rule, ``checked``).
- ``rebuild``: the build cache is emptied before every case, which is solved from
  the straight-line guess (cold start), without the screen.

Timed: the solve calls (builds and the screen's solves included), as wall time
(``wall_s``) and as this process's CPU time (``cpu_s``, ``time.process_time``: on a
machine shared with other work the wall time is inflated, the CPU time much less).
Verification is done outside the timed part for every arm (the same work for each).
``test_sweep_agreement`` then compares the verdicts (verified or not) and the optima
case by case: costs must agree to 1e-6 relative where both verified; disagreements
(different local optima, a case verified by one only) are listed in the table's
``note`` column, not failed.
"""

from __future__ import annotations

import math
import time

import pytest

from _common import full_mode

SETTINGS = {
    "T0.5-unbounded": {"T": 0.5, "u_max": math.inf},
    "T0.5-umax6": {"T": 0.5, "u_max": 6.0},
    "T1.0-unbounded": {"T": 1.0, "u_max": math.inf},
    "T1.0-umax6": {"T": 1.0, "u_max": 6.0},
}
QUICK_SETTING = "T0.5-umax6"
ARMS = ("reuse", "screen", "rebuild")
WHOLE = "whole grid"
TITLE = "fig6 chains: build once + continuation (with and without the screen) against rebuild + cold start"
REL_TOL = 1e-6
COLUMNS = [
    "setting",
    "arm",
    "cases",
    "wall_s",
    "cpu_s",
    "build_s",
    "solver_s",
    "screen_s",
    "per_case_ms",
    "verified",
    "screened",
    "checked",
    "iterations",
    "ratio",
    "cpu_ratio",
    "agree",
    "disagree",
    "only_one_verified",
    "note",
]
NOTES = [
    "Grid, mesh and screen from studies/paper.toml's fig6 group (lgl, adaptive from 4 x 10 nodes). reuse: "
    "build once, each case warm-started from the last verified solution; screen: the same, each case first "
    "screened by its min-max bound s* (infeasible when s* > u_max (1 + margin), energy solve skipped), "
    "except after a verified case, and a screened case next to a verified right neighbour solved from it "
    "(checked; the runner's neighbour rule); screen_s: wall time of the screen's own solves; screened: cases "
    "decided by s* in the end; "
    "rebuild: build cache emptied before every case, straight-line guess, no screen.",
    "wall_s, cpu_s: the solve calls only (builds and the screen's solves included; cpu_s = time.process_time), "
    "verification outside; ratio = rebuild wall_s / arm's wall_s, cpu_ratio the same for cpu_s "
    "(issue 15's target on the u_max = 6 chains: screen >= 5x); whole grid: the settings' sums.",
    "agree / disagree / only_one_verified: the arm against rebuild, case by case (costs within 1e-6 where "
    "both verified).",
    "Command: HOPSTUDY_BENCH_FULL=1 pytest benchmarks/test_bench_sweep.py",
]

_RESULTS: dict = {}


def _fig6():
    """The fig6 group's P0 values and method options, and its screen (studies/paper.toml)."""
    from studies.spec import builtin_study_path, load_study

    group = next(g for g in load_study(builtin_study_path("paper")).groups if g.id == "fig6")
    case = group.cases[0]
    P0s = sorted({c.sweep["P0"] for c in group.cases})
    return P0s, case.method, dict(case.options), case.kind_args.get("screen")


def _grid(full: bool):
    P0s = _fig6()[0]
    return P0s if full else P0s[::8]


def _settings(full: bool):
    return list(SETTINGS) if full else [QUICK_SETTING]


def pytest_generate_tests(metafunc):
    full = full_mode(metafunc.config)
    if "arm" in metafunc.fixturenames:
        metafunc.parametrize(("setting", "arm"), [(s, a) for s in _settings(full) for a in ARMS])
    elif "setting" in metafunc.fixturenames:
        metafunc.parametrize("setting", _settings(full))


def _sweep(setting: str, arm: str, P0s) -> dict:
    from hopmodel import flight_ocp, paper_scenario
    from methods import clear_build_cache, solve
    from methods.verification import verify
    from studies.screen import BoundScreen

    _, method, options, screen_name = _fig6()
    assert screen_name == "min_control_bound", "the fig6 group no longer screens: update this benchmark"
    base = paper_scenario("seed").replace(**SETTINGS[setting])
    screen = BoundScreen(method) if arm == "screen" else None
    clear_build_cache()
    out = {k: 0.0 for k in ("wall_s", "cpu_s", "build_s", "solver_s", "screen_s")}
    out.update(iterations=0, screened=0, checked=0, costs=[], verified=[], bounds=[], P0=[float(p) for p in P0s])
    ocps = [flight_ocp(base.replace(P0=float(P0))) for P0 in P0s]
    sols = [None] * len(ocps)

    def energy(i, guess):
        t0, c0 = time.perf_counter(), time.process_time()
        sol = solve(ocps[i], method=method, **options, guess=guess, verify=False)
        out["wall_s"] += time.perf_counter() - t0
        out["cpu_s"] += time.process_time() - c0
        st = sol.stats
        out["build_s"] += st.get("build_time_s") or 0.0
        out["solver_s"] += st.get("solver_time_s") or 0.0
        out["iterations"] += st.get("iterations") or 0
        sol.extras["bench_verified"] = bool(sol.success and verify(sol).passed)
        sols[i] = sol
        return sol.extras["bench_verified"]

    prev = None
    for i, ocp in enumerate(ocps):
        if arm == "rebuild":
            clear_build_cache()
        if screen is not None:
            t0, c0 = time.perf_counter(), time.process_time()
            verdict = screen.check(ocp, options)
            out["wall_s"] += time.perf_counter() - t0
            out["cpu_s"] += time.process_time() - c0
            out["screen_s"] += time.perf_counter() - t0
            out["iterations"] += verdict["screen_iterations"]
            out["bounds"].append(verdict["screen_bound"])
            if verdict["screen_verdict"] == "infeasible":
                screen.record(False)
                continue
        if energy(i, prev if arm != "rebuild" else None):
            prev = sols[i]
        if screen is not None:
            screen.record(sols[i].extras["bench_verified"])
    if screen is not None:
        # The runner's neighbour rule: a screened case next to a verified right neighbour
        # is solved from it (right to left, as its backward pass).
        for i in reversed(range(len(ocps) - 1)):
            right = sols[i + 1]
            if sols[i] is None and right is not None and right.extras["bench_verified"]:
                out["checked"] += 1
                energy(i, right)
    for sol in sols:
        out["screened"] += sol is None
        out["costs"].append(float(sol.cost) if sol is not None else math.nan)
        out["verified"].append(bool(sol is not None and sol.extras["bench_verified"]))
    return out


def test_sweep(benchmark, bench_tables, bench_full, setting, arm):
    P0s = _grid(bench_full)
    out = {}

    def run():
        out.update(_sweep(setting, arm, P0s))

    benchmark.pedantic(run, rounds=1, iterations=1)
    _RESULTS[(setting, arm)] = out
    n = len(P0s)
    row = {
        "setting": setting,
        "arm": arm,
        "cases": n,
        **{k: out[k] for k in ("wall_s", "cpu_s", "build_s", "solver_s", "iterations")},
        "per_case_ms": 1e3 * out["wall_s"] / n,
        "verified": sum(out["verified"]),
        "screened": out["screened"] if arm == "screen" else None,
        "screen_s": out["screen_s"] if arm == "screen" else None,
        "checked": out["checked"] if arm == "screen" else None,
    }
    if arm == "screen":
        s = [(p, b, v) for p, b, v in zip(out["P0"], out["bounds"], out["verified"])]
        feas = [b for _, b, v in s if v and math.isfinite(b)]
        row["note"] = (
            (f"s* (rad/s) on the verified cases: max {max(feas):.4g}; " if feas else "")
            + "s* per P0: "
            + ", ".join(f"{p:+.2f}: {b:.4g}" for p, b, _ in s)
        )
    benchmark.extra_info.update({k: v for k, v in row.items() if k not in ("setting", "arm", "note")})
    bench_tables.add("sweep", TITLE, COLUMNS, row, NOTES)


def _compare(a: dict, b: dict):
    """Case-by-case agreement of run ``a`` with run ``b``: (agree, disagreements, one-verified)."""
    agree, disagree, one = 0, [], []
    for P0, ca, cb, va, vb in zip(a["P0"], a["costs"], b["costs"], a["verified"], b["verified"]):
        if va and vb:
            if abs(ca - cb) <= REL_TOL * max(1.0, abs(cb)):
                agree += 1
            else:
                disagree.append(f"P0={P0:+.3f}: {ca:.8g} against {cb:.8g}")
        elif va != vb:
            one.append(f"P0={P0:+.3f}: verified {'here' if va else 'by rebuild'} only")
        else:
            agree += 1  # the same verdict: neither verified
    return agree, disagree, one


def test_sweep_agreement(bench_tables, setting):
    runs = {arm: _RESULTS.get((setting, arm)) for arm in ARMS}
    if not all(runs.values()):
        pytest.skip("needs every arm of test_sweep in the same session")
    ref = runs["rebuild"]
    for arm in ("reuse", "screen"):
        a = runs[arm]
        agree, disagree, one = _compare(a, ref)
        ratio = ref["wall_s"] / a["wall_s"] if a["wall_s"] else math.nan
        cpu_ratio = ref["cpu_s"] / a["cpu_s"] if a["cpu_s"] else math.nan
        bench_tables.add(
            "sweep",
            TITLE,
            COLUMNS,
            {
                "setting": setting,
                "arm": f"{arm} vs rebuild",
                "cases": len(a["P0"]),
                "ratio": ratio,
                "cpu_ratio": cpu_ratio,
                "agree": agree,
                "disagree": len(disagree),
                "only_one_verified": len(one),
                "note": "; ".join(disagree + one) or "all verdicts agree",
            },
            NOTES,
        )
        print(
            f"{setting}: rebuild/{arm} = {ratio:.2f}x wall, {cpu_ratio:.2f}x CPU; {agree} agree, "
            f"{len(disagree)} disagree, {len(one)} verified by one arm only"
        )


def test_sweep_whole_grid(bench_tables, bench_full):
    settings = [s for s in _settings(bench_full) if all((s, arm) in _RESULTS for arm in ARMS)]
    if len(settings) < 2:
        pytest.skip("needs every arm of at least two settings in the same session")
    keys = ("wall_s", "cpu_s", "build_s", "solver_s", "iterations")
    total = {arm: {k: sum(_RESULTS[(s, arm)][k] for s in settings) for k in keys} for arm in ARMS}
    n = sum(len(_RESULTS[(s, "reuse")]["P0"]) for s in settings)
    for arm, t in total.items():
        bench_tables.add(
            "sweep",
            TITLE,
            COLUMNS,
            {
                "setting": WHOLE + f" ({', '.join(settings)})",
                "arm": arm,
                "cases": n,
                **t,
                "per_case_ms": 1e3 * t["wall_s"] / n,
                "verified": sum(sum(_RESULTS[(s, arm)]["verified"]) for s in settings),
            },
            NOTES,
        )
    for arm in ("reuse", "screen"):
        bench_tables.add(
            "sweep",
            TITLE,
            COLUMNS,
            {
                "setting": WHOLE + f" ({', '.join(settings)})",
                "arm": f"{arm} vs rebuild",
                "cases": n,
                "ratio": total["rebuild"]["wall_s"] / total[arm]["wall_s"],
                "cpu_ratio": total["rebuild"]["cpu_s"] / total[arm]["cpu_s"],
            },
            NOTES,
        )
