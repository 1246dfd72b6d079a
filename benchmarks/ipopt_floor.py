"""IPOPT's floor: what one iteration costs on a trivial NLP, against the hopper's NLPs.

Usage::

    python benchmarks/ipopt_floor.py [--quick] [--out DIR] [--repeats N] [--peers CSV]

Issue 6 asks for ``lgl`` and ``lgr`` solves at 40 nodes in 1/5 of the fastest peer's
time and 1/10 of rockit DirectCollocation's. This script measures how low any solve
through ``nlpsol("ipopt")`` (MUMPS, hopstudy's options, tolerance 1e-10) can go on
this machine, whatever the transcription:

- ``trivial:n`` rows: a chained Rosenbrock function of ``n`` variables (n = 2, 10)
  with one inequality, from the classic start -1.2. Its functions cost next to
  nothing, so ``ms_per_iteration`` is IPOPT's fixed cost of an iteration (the MUMPS
  calls, IPOPT's own vector work, CasADi's callbacks) for a KKT system of a few rows.
- hopper rows: ``lgl`` and ``lgr`` with 40 nodes on 1, 2 and 4 segments, both
  scenarios, from the benchmarks' straight-line guess: median re-solve time
  (``--repeats``, verification off), IPOPT iterations, time per iteration and the
  NLP functions' share (CasADi's ``t_wall_nlp_*``).
- ``floor_ms``: the row's iterations times the smallest trivial ``ms_per_iteration``,
  the time those iterations would take if the NLP cost nothing to evaluate or factor.
  ``target_ms``: issue 6's bound for that scenario, the smaller of the fastest verified
  peer's ``solve_s`` / 5 and rockit DirectCollocation's / 10, read from a peers table
  (``--peers``, default ``benchmarks/results/peers.csv`` when it exists; a target is
  only meaningful from a peers run in the same conditions). ``target_ms_per_iteration``
  is what an iteration may cost to meet it in the row's iteration count.

``--quick`` (CI): the 2-variable trivial NLP and 10 nodes on ``seed-umax15``, three
repeats; it shows the script runs. Output: ``DIR/ipopt_floor.csv`` and ``.md``
(default ``benchmarks/results``).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import RESULTS, SCENARIOS, CpuSteal, median_spread, problem, straight_line_guess, write_tables  # noqa: E402

COLUMNS = [
    "case",
    "scenario",
    "variables",
    "iterations",
    "solve_ms",
    "solve_min_ms",
    "solve_max_ms",
    "ms_per_iteration",
    "function_ms",
    "floor_ms",
    "target_ms",
    "target_ms_per_iteration",
    "status",
]
TOL = 1e-10


def trivial(n: int, repeats: int) -> dict:
    """IPOPT on a chained Rosenbrock NLP in ``n`` variables, one inequality."""
    import casadi as ca
    import numpy as np

    x = ca.SX.sym("x", n)
    f = ca.sum1(100 * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2)
    solver = ca.nlpsol(
        "trivial",
        "ipopt",
        {"x": x, "f": f, "g": ca.sumsqr(x)},
        {
            "print_time": False,
            "record_time": True,
            "error_on_fail": False,
            "ipopt": {"print_level": 0, "sb": "yes", "tol": TOL},
        },
    )
    args = {"x0": np.full(n, -1.2), "lbx": -10.0, "ubx": 10.0, "lbg": 0.0, "ubg": float(n)}
    solver(**args)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        solver(**args)
        times.append(time.perf_counter() - t0)
    st = solver.stats()
    fun = sum(v for k, v in st.items() if k.startswith("t_wall_nlp_"))
    return _row(f"trivial:{n}", "", n, int(st["iter_count"]), times, fun, st["return_status"])


def hopper(method: str, segments: int, nodes: int, scenario: str, repeats: int) -> dict:
    """A re-solve of hopstudy's built NLP from the straight-line guess."""
    from methods import get_method

    sc, ocp = problem(scenario)
    guess = straight_line_guess(sc)
    m = get_method(method)(nodes=nodes // segments, segments=segments, verify=False)
    sol = m.solve(ocp, guess=guess)  # builds
    times, fun = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        sol = m.solve(ocp, guess=guess)
        times.append(time.perf_counter() - t0)
        fun.append(sol.stats["function_time_s"])
    case = method if segments == 1 else f"{method}/{segments}"
    return _row(
        case, scenario, sol.stats["n_variables"], sol.stats["iterations"], times, median_spread(fun)[0], sol.status
    )


def _row(case, scenario, n, iterations, times, function_s, status) -> dict:
    med, lo, hi = median_spread(times)
    return {
        "case": case,
        "scenario": scenario,
        "variables": n,
        "iterations": iterations,
        "solve_ms": 1e3 * med,
        "solve_min_ms": 1e3 * lo,
        "solve_max_ms": 1e3 * hi,
        "ms_per_iteration": 1e3 * med / iterations if iterations > 0 else math.nan,
        "function_ms": 1e3 * function_s,
        "status": str(status),
    }


def targets(path: Path) -> dict:
    """Issue 6's bound per scenario (ms) from a peers table, or {} without one."""
    if not path.is_file():
        return {}
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    out = {}
    for sc in {r["scenario"] for r in rows}:
        peers = [
            r
            for r in rows
            if r["scenario"] == sc
            and not r["tool"].startswith("hopstudy:")
            and r.get("verified") in ("True", "yes")
            and r.get("solve_s")
        ]
        bounds = []
        if peers:
            bounds.append(min(float(r["solve_s"]) for r in peers) / 5)
        dc = [r for r in rows if r["scenario"] == sc and r["tool"] == "rockit:DirectCollocation" and r.get("solve_s")]
        if dc:
            bounds.append(float(dc[0]["solve_s"]) / 10)
        if bounds:
            out[sc] = 1e3 * min(bounds)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="CI mode: one tiny case of each kind, three repeats")
    ap.add_argument("--out", type=Path, default=RESULTS, help="output folder (default benchmarks/results)")
    ap.add_argument("--repeats", type=int, default=None, help="timed re-solves per row (default 15; quick 3)")
    ap.add_argument(
        "--peers",
        type=Path,
        default=RESULTS / "peers.csv",
        help="peers table to read issue 6's targets from (default benchmarks/results/peers.csv)",
    )
    args = ap.parse_args(argv)
    if args.repeats is not None and args.repeats < 1:
        ap.error("--repeats must be a positive integer")
    repeats = args.repeats or (3 if args.quick else 15)
    steal = CpuSteal().start()
    rows = [trivial(n, repeats) for n in ((2,) if args.quick else (2, 10))]
    floor = min(r["ms_per_iteration"] for r in rows)
    cases = (
        [("lgl", 1, 10, "seed-umax15")]
        if args.quick
        else [(m, k, 40, sc) for sc in SCENARIOS for m in ("lgl", "lgr") for k in (1, 2, 4)]
    )
    for method, k, nodes, sc in cases:
        rows.append(hopper(method, k, nodes, sc, repeats))
        print(
            f"{rows[-1]['case']:8s} {sc}: {rows[-1]['solve_ms']:.1f} ms, {rows[-1]['iterations']} iterations",
            flush=True,
        )
    bound = targets(args.peers)
    for r in rows:
        if r["scenario"]:
            r["floor_ms"] = r["iterations"] * floor
            r["target_ms"] = bound.get(r["scenario"])
            if r["target_ms"] is not None and r["iterations"] > 0:
                r["target_ms_per_iteration"] = r["target_ms"] / r["iterations"]
    notes = [
        f"floor_ms: iterations x {floor:.3f} ms, the cheapest trivial iteration; target_ms: issue 6's bound "
        f"(fastest verified peer / 5, rockit DirectCollocation / 10, the smaller) from {args.peers.name}"
        + ("" if bound else " (not found: no targets)")
        + ".",
        "Command: python benchmarks/ipopt_floor.py" + (" --quick" if args.quick else ""),
    ]
    csv_path, md_path = write_tables(
        rows,
        COLUMNS,
        args.out,
        "ipopt_floor",
        "IPOPT's floor: one iteration on a trivial NLP against the hopper's",
        notes,
        steal.stop(),
    )
    print(f"wrote {md_path} and {csv_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
