"""Per-method solve time: every registered method on the paper's feasible scenarios.

Run::

    pytest benchmarks/test_bench_methods.py                       # quick: nodes 20, seed-umax15
    HOPSTUDY_BENCH_FULL=1 pytest benchmarks/test_bench_methods.py # nodes 20, 40, 80, both scenarios

What is timed is the *re-solve*: the NLP is built by a first solve outside the timed
part, then ``Method.solve(ocp, guess)`` (verification off) from the same straight-line
guess is timed by pytest-benchmark. ``benchmark.extra_info`` and the table
``benchmarks/results/methods.md`` record, from one more solve with verification:
build time, IPOPT iterations, ``solve_time_s`` (the solver call), ``solver_time_s``
(CasADi's clock of the whole nlpsol call), ``function_time_s`` (of which in the NLP's
functions), ``ipopt_internal_s`` (the rest: IPOPT itself, mostly the linear solves),
``overhead_s`` (the wall time of a re-solve outside IPOPT: guess, bounds, unpacking)
and its share of IPOPT's time, cost and verified (the last re-solve, verified by
``methods.verification.verify`` outside the timed part).

``indirect`` runs at its default (a 40-node ``lgr`` warm start) and
``python-control`` at 20 time intervals only (SLSQP with finite differences: seconds
per solve); both are timed over 3 rounds (1 in quick mode), without a warm-up solve
(they build nothing to reuse).
"""

from __future__ import annotations

import statistics
import time

import pytest

from _common import SCENARIOS, bench_median, full_mode, problem, straight_line_guess

COLUMNS = [
    "scenario",
    "method",
    "nodes",
    "build_s",
    "solve_median_s",
    "solve_min_s",
    "solve_max_s",
    "rounds",
    "solver_s",
    "function_s",
    "ipopt_internal_s",
    "overhead_s",
    "overhead_share",
    "iterations",
    "n_variables",
    "cost",
    "verified",
    "status",
]
NOTES = [
    "solve_median_s (min, max over `rounds`): wall time of the re-solve, Method.solve with verification off "
    "and the NLP built before (pytest-benchmark's median where it timed). solver_s, function_s: medians of "
    "CasADi's t_wall_total of the nlpsol call and of its t_wall_nlp_* (the NLP's functions).",
    "ipopt_internal_s = solver_s - function_s (IPOPT itself: linear solves, line search); overhead_s: median "
    "of (wall - solver) per re-solve, the time outside IPOPT (guess, bounds, unpacking); overhead_share = "
    "overhead_s / solver_s (issue 6's target: <= 0.30). verified: methods.verification.verify of the last re-solve.",
    "Command: HOPSTUDY_BENCH_FULL=1 pytest benchmarks/test_bench_methods.py",
]
#: Methods with their own fixed setting (not the node grid) and fewer rounds.
OWN_SETTING = {"indirect": {"nodes": 40}, "python-control": {"nodes": 20}}
SLOW_ROUNDS = 3
#: The option the ``nodes`` of a case sets where it is not ``nodes``: the indirect method's warm start's.
NODES_OPTION = {"indirect": "warm_start_nodes"}


def _cases(full: bool):
    from methods import available_methods

    scenarios = SCENARIOS if full else SCENARIOS[:1]
    grid = (20, 40, 80) if full else (20,)
    out = []
    for sc in scenarios:
        for m in available_methods():
            if m in OWN_SETTING:
                n = OWN_SETTING[m]["nodes"] if full else min(OWN_SETTING[m]["nodes"], grid[-1])
                out.append(pytest.param(sc, m, n, id=f"{sc}-{m}-{n}"))
            else:
                out += [pytest.param(sc, m, n, id=f"{sc}-{m}-{n}") for n in grid]
    return out


def pytest_generate_tests(metafunc):
    if {"scenario", "method", "nodes"} <= set(metafunc.fixturenames):
        metafunc.parametrize(("scenario", "method", "nodes"), _cases(full_mode(metafunc.config)))


def test_resolve(benchmark, bench_tables, bench_full, scenario, method, nodes):
    from methods import DirectMethod, clear_build_cache, get_method
    from methods.verification import verify

    sc, ocp = problem(scenario)
    guess = straight_line_guess(sc)
    cls = get_method(method)
    direct = issubclass(cls, DirectMethod)
    m = cls(**{NODES_OPTION.get(method, "nodes"): nodes}, verify=False)
    clear_build_cache()  # an NLP built by an earlier test (indirect's lgr warm start, say) is not reused
    build = None
    if direct:
        build = m.solve(ocp, guess=guess).stats.get("build_time_s")  # outside the timed part
    records, last = [], []

    def resolve():
        t0 = time.perf_counter()
        sol = m.solve(ocp, guess=guess)
        wall = time.perf_counter() - t0
        st = sol.stats
        records.append((wall, st.get("solve_time_s"), st.get("solver_time_s"), st.get("function_time_s")))
        last[:] = [sol]
        return sol

    if method in OWN_SETTING:
        benchmark.pedantic(resolve, rounds=SLOW_ROUNDS if bench_full else 1, iterations=1)
    else:
        benchmark(resolve)
    sol = last[0]
    if not direct:
        build = sol.stats.get("build_time_s")
    t0 = time.perf_counter()
    v = verify(sol)
    verify_s = time.perf_counter() - t0
    walls = [r[0] for r in records]
    med = lambda i: _median([r[i] for r in records])  # noqa: E731
    solver, function = med(2), med(3)
    overhead = _median([r[0] - r[2] for r in records if r[2] is not None])
    info = {
        "build_s": build,
        "solve_median_s": bench_median(benchmark, _median(walls)),
        "solve_min_s": min(walls),
        "solve_max_s": max(walls),
        "rounds": len(walls),
        "solve_s": med(1),
        "solver_s": solver,
        "function_s": function,
        "ipopt_internal_s": solver - function if solver is not None and function is not None else None,
        "overhead_s": overhead,
        "overhead_share": overhead / solver if solver and overhead is not None else None,
        "iterations": sol.stats.get("iterations"),
        "n_variables": sol.stats.get("n_variables"),
        "cost": sol.cost,
        "verified": bool(sol.success and v.passed),
        "status": sol.status,
        "verify_s": verify_s,
        "verification": v.message,
    }
    benchmark.extra_info.update({k: v for k, v in info.items() if v is not None})
    bench_tables.add(
        "methods",
        "Per-method re-solve time on the paper scenarios",
        COLUMNS,
        {"scenario": scenario, "method": method, "nodes": nodes, **info},
        NOTES,
    )


def _median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None
