"""Verification's cost against IPOPT's, with each re-integrator, at about 40 nodes.

Usage::

    python benchmarks/verify_speed.py [--repeats N] [--out DIR] [--scenarios NAME,...]

For each case (a method and mesh on a paper scenario, tolerance 1e-10, the
benchmarks' straight-line guess) the NLP is built and solved once, then timed:
``ipopt_s`` (IPOPT's own clock, ``solver_time_s``, median of the re-solves),
``verify_cvodes_s`` and ``verify_scipy_s`` (``methods.verification.verify`` with
``integrator="cvodes"`` and ``"scipy"``, median of ``--repeats`` calls after one
untimed call, so CVODES's one-time compile per structure is excluded and shown as
``cvodes_compile_s``), their ratios to ``ipopt_s``; the same in CPU time of this
process (``time.process_time``), which a loaded machine inflates less than wall time:
``solve_cpu_s`` (the whole re-solve, IPOPT and the little around it),
``verify_cpu_s`` (CVODES) and ``cpu_ratio``; and ``call_s``: a whole
``solve()`` with the default verification. ``agree`` is the largest difference of
the two verifications' terminal errors and state deviations (rad). The load average
and the CPU steal (/proc/stat) over the run go below the table: on a shared machine
every time is inflated.

Output: ``DIR/verify_speed.csv`` and ``DIR/verify_speed.md`` (default
``benchmarks/results``).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import RESULTS, SCENARIOS, CpuSteal, problem, straight_line_guess, write_tables  # noqa: E402

#: (label, method, options): the meshes of about 40 nodes the tables of docs/performance.md use.
CASES = (
    ("lgl 2 x 20", "lgl", {"nodes": 20, "segments": 2}),
    ("lgr 4 x 10", "lgr", {"nodes": 10, "segments": 4}),
    ("lgl 1 x 40", "lgl", {"nodes": 40}),
    ("trapezoid 40", "trapezoid", {"nodes": 40}),
    ("hermite-simpson 40", "hermite-simpson", {"nodes": 40}),
    ("multiple-shooting 40", "multiple-shooting", {"nodes": 40}),
)
COLUMNS = [
    "scenario",
    "case",
    "ipopt_s",
    "verify_cvodes_s",
    "cvodes_ratio",
    "verify_scipy_s",
    "scipy_ratio",
    "solve_cpu_s",
    "verify_cpu_s",
    "cpu_ratio",
    "cvodes_compile_s",
    "call_s",
    "verified",
    "agree",
]


def _median(fn, repeats, clock=time.perf_counter):
    times = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return statistics.median(times)


def measure(sc_name, label, method, options, repeats) -> dict:
    from methods import get_method
    from methods.reintegrate import clear_integrator_cache
    from methods.verification import verify

    sc, ocp = problem(sc_name)
    guess = straight_line_guess(sc)
    m = get_method(method)(**options, tol=1e-10, verify=False)
    m.solve(ocp, guess=guess)  # the build
    ipopt, ipopt_cpu = [], []
    for _ in range(repeats):
        t0 = time.process_time()
        sol = m.solve(ocp, guess=guess)
        ipopt_cpu.append(time.process_time() - t0)
        ipopt.append(sol.stats.get("solver_time_s") or sol.stats["solve_time_s"])
    clear_integrator_cache()
    t0 = time.perf_counter()
    fast = verify(sol)
    compile_s = time.perf_counter() - t0
    v_cvodes = _median(lambda: verify(sol, integrator="cvodes"), repeats)
    v_scipy = _median(lambda: verify(sol, integrator="scipy"), repeats)
    cpu = _median(lambda: verify(sol, integrator="cvodes"), repeats, time.process_time)
    ref = verify(sol, integrator="scipy")
    whole = get_method(method)(**options, tol=1e-10)
    whole.solve(ocp, guess=guess)
    call = _median(lambda: whole.solve(ocp, guess=guess), repeats)
    ip = statistics.median(ipopt)
    return {
        "scenario": sc_name,
        "case": label,
        "ipopt_s": ip,
        "verify_cvodes_s": v_cvodes,
        "cvodes_ratio": v_cvodes / ip,
        "verify_scipy_s": v_scipy,
        "scipy_ratio": v_scipy / ip,
        "solve_cpu_s": statistics.median(ipopt_cpu),
        "verify_cpu_s": cpu,
        "cpu_ratio": cpu / statistics.median(ipopt_cpu),
        "cvodes_compile_s": max(0.0, compile_s - v_cvodes),
        "call_s": call,
        "verified": fast.passed,
        "agree": max(
            abs(fast.terminal_error - ref.terminal_error), abs(fast.max_state_deviation - ref.max_state_deviation)
        ),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7, help="timed calls per figure (default 7)")
    ap.add_argument("--out", type=Path, default=RESULTS, help="output folder (default benchmarks/results)")
    ap.add_argument("--scenarios", default=",".join(SCENARIOS), help=f"comma-separated (default {','.join(SCENARIOS)})")
    args = ap.parse_args(argv)
    load0, steal = os.getloadavg(), CpuSteal().start()
    rows = []
    for sc_name in args.scenarios.split(","):
        for label, method, options in CASES:
            r = measure(sc_name, label, method, options, args.repeats)
            rows.append(r)
            print(
                f"{sc_name:<12s} {label:<22s} IPOPT {r['ipopt_s'] * 1e3:7.1f} ms  verify cvodes "
                f"{r['verify_cvodes_s'] * 1e3:6.1f} ms ({r['cvodes_ratio']:.2f}; CPU {r['cpu_ratio']:.2f})  scipy "
                f"{r['verify_scipy_s'] * 1e3:6.1f} ms ({r['scipy_ratio']:.2f})  call {r['call_s'] * 1e3:7.1f} ms",
                flush=True,
            )
    steal, load1 = steal.stop(), os.getloadavg()
    notes = [
        f"Medians of {args.repeats} calls; tolerance 1e-10; straight-line guess. cvodes_ratio and "
        "scipy_ratio: verification time over IPOPT's own (target of issue 15: cvodes_ratio <= 0.25 at "
        "40 nodes).",
        f"Load average (1 min) {load0[0]:.2f} at the start, {load1[0]:.2f} at the end: "
        + (
            "other processes shared the cores, so every time is inflated; re-measure idle."
            if max(load0[0], load1[0]) > 1.0
            else "the machine was about idle."
        ),
        "Command: python benchmarks/verify_speed.py" + (f" --repeats {args.repeats}" if args.repeats != 7 else ""),
    ]
    csv_path, md_path = write_tables(
        rows, COLUMNS, args.out, "verify_speed", "Verification's time against IPOPT's", notes, steal
    )
    print(f"wrote {csv_path} and {md_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
