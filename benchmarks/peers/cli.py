"""The command line of ``python -m benchmarks.peers``: every tool on every scenario, the tables and their notes."""

from __future__ import annotations

import argparse
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from .._common import RESULTS, SCENARIOS, CpuSteal, write_tables
from . import __doc__ as PACKAGE_DOC
from . import interpreters as peer_interpreters
from . import settings
from .interpreters import PEER_PYTHON, PEER_PYTHON_OPTIONS
from .runner import _run_group, _worker
from .settings import COLUMNS, REFERENCE_METHOD, TOL, TOOLS
from .summary import ACCURACY_COLUMNS, _accuracy_target_line, _reference_cost, _target_line, time_to_accuracy


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.peers", description=PACKAGE_DOC.split("\n\n")[0])
    ap.add_argument(
        "--quick",
        action="store_true",
        help="CI mode: one scenario, 10 intervals, one repeat (times are not meaningful)",
    )
    ap.add_argument("--out", type=Path, default=RESULTS, help="output folder (default benchmarks/results)")
    ap.add_argument("--repeats", type=int, default=None, help="timed re-solves per tool (default 7; quick 1)")
    ap.add_argument("--intervals", type=int, default=None, help="mesh intervals / nodes (default 40; quick 10)")
    ap.add_argument("--tools", default=None, help=f"comma-separated subset of {','.join(TOOLS)}")
    ap.add_argument("--scenarios", default=None, help=f"comma-separated (default {','.join(SCENARIOS)})")
    ap.add_argument(
        "--timeout", type=float, default=None, help="s per package and scenario subprocess (default 1800; quick 45)"
    )
    ap.add_argument(
        "--python",
        default=None,
        metavar="PATH",
        help="interpreter for the MPOPT peer (Python >= 3.12 with mpopt, casadi, numpy); default: this one",
    )
    ap.add_argument(
        "--yapss-python",
        default=None,
        metavar="PATH",
        help="interpreter for the YAPSS peer (with yapss, its casadi <= 3.7.2, numpy), e.g. the one "
        "`python -m benchmarks.peers.envs yapss` prints; default: this one",
    )
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    intervals = args.intervals or (10 if args.quick else 40)
    repeats = args.repeats or (1 if args.quick else 7)
    scenarios = args.scenarios.split(",") if args.scenarios else (["seed-umax15"] if args.quick else list(SCENARIOS))
    timeout = args.timeout or (45.0 if args.quick else 1800.0)
    # Each peer's interpreter given (PEER_PYTHON), and the options that pass them on to a worker.
    peer_python = {
        package: path
        for package, option in PEER_PYTHON_OPTIONS.items()
        if (path := getattr(args, option[2:].replace("-", "_")))
    }
    interpreters = [a for package, path in peer_python.items() for a in (PEER_PYTHON_OPTIONS[package], path)]
    if args.worker:
        if args.quick:
            settings.SLSQP_MAXITER = settings.QUICK_SLSQP_MAXITER
        PEER_PYTHON.update(peer_python)
        peer_interpreters.PEER_TIMEOUT_S = timeout
        return _worker(args.worker.split(","), scenarios[0], intervals, repeats)
    tools = args.tools.split(",") if args.tools else list(TOOLS)
    unknown = sorted(set(tools) - set(TOOLS))
    if unknown:
        ap.error(f"unknown tool(s) {unknown}; tools: {','.join(TOOLS)}")
    groups = []
    for sc_name in scenarios:
        by_package: dict[str, list[str]] = {}
        for t in tools:
            # A mesh refinement runs alone: however long it takes, it costs only its row.
            by_package.setdefault(t if "adaptive" in t else t.split(":")[0], []).append(t)
        groups += [(ts, sc_name) for ts in by_package.values()]
    # Full runs one subprocess at a time, so the timings do not compete for the cores.
    steal = CpuSteal().start()
    with ThreadPoolExecutor(max_workers=2 if args.quick else 1) as pool:
        results = list(
            pool.map(lambda g: _run_group(g[0], g[1], intervals, repeats, timeout, args.quick, interpreters), groups)
        )
    rows = [r for group in results for r in group]
    steal = steal.stop()
    targets, accuracy = [], []
    for sc_name in scenarios:
        ref = _reference_cost(sc_name)
        for r in rows:
            if r["scenario"] == sc_name and r.get("cost") is not None and ref is not None:
                r["cost_vs_reference"] = abs(r["cost"] - ref) / abs(ref)
        targets.append(_target_line(rows, sc_name, ref))
        accuracy += time_to_accuracy(rows, sc_name)
        targets.append(_accuracy_target_line(accuracy, sc_name))
        ours = [
            r
            for r in rows
            if r["scenario"] == sc_name and r["tool"].startswith("hopstudy:") and r.get("verified") and r.get("solve_s")
        ]
        best = min(ours, key=lambda r: r["solve_s"]) if ours else None
        for r in rows:
            if r["scenario"] == sc_name and best and r.get("solve_s"):
                r["ratio"] = r["solve_s"] / best["solve_s"]
        if best:
            print(f"{sc_name}: hopstudy's fastest verified method is {best['tool']} ({best['solve_s'] * 1e3:.1f} ms)")
    for r in rows:
        print(
            f"{r['scenario']:<12s} {r['tool']:<28s} build {r.get('build_s') or float('nan'):8.3f} s  "
            f"solve {r.get('solve_s') or float('nan'):8.4f} s  cost {r.get('cost') or float('nan'):11.6g}  "
            f"verified {r.get('verified')}  {r.get('status', '')}"
        )
    notes = [
        f"tolerance {TOL:g} where the tool takes one; {intervals} intervals; straight-line initial guess "
        "(states linear from x0 to xT, joint rates (xT - x0)[1:] / T); repeats: "
        f"{repeats} (dymos and python-control: 1).",
        "build_s: set-up until the first solve could start (hopstudy: NLP build; rockit, pycollo: first call "
        "minus its NLP solve); solve_s: median wall time of the re-solves from the same guess, verification "
        "excluded; solver_s: the solver's own clock (IPOPT t_wall_total) where exposed; verify_s: hopstudy's "
        "verification of the answer (CVODES); call_s: hopstudy's whole solve() call with its verification "
        "(median of the same repeats), for a peer its solve_s.",
        "ratio: solve_s / solve_s of hopstudy's fastest verified method on the same scenario.",
        "verified: hopstudy's verification (methods.verification.verify: re-integration of the tool's own "
        "control by CVODES at 1e-10; terminal, boundary and cost error <= 1e-6, state deviation <= 1e-4).",
        f"cost_vs_reference: |cost - J_ref| / J_ref, J_ref from hopstudy's `{REFERENCE_METHOD}` method "
        "(exact multi-arc boundary-value problem) on the same scenario.",
        "Controls between nodes, as each tool represents them (what verify re-integrates): on each "
        "segment the Lagrange polynomial through that segment's control nodes for hopstudy's pseudospectral "
        "methods, YAPSS, MPOPT, pycollo and dymos (for LGR and LG, whose control nodes exclude the segment "
        "end, extended to it); piecewise constant for rockit.",
        "A failure is a row: verified = no with the failed checks in the note (the answer came back and "
        "does not re-integrate); status error with the tool's own exception message (a crash, for MPOPT "
        "raised in its own interpreter); skipped with the reason; not installed; not run (the tool's "
        "subprocess timed out or died).",
        "YAPSS builds its NLP anew in every solve(), so its solve_s includes the build. YAPSS 0.2.3 pins "
        "casadi <= 3.7.2, so with '.[peers]' every tool here runs on that CasADi, unless YAPSS has its own "
        "interpreter (--yapss-python); YAPSS's and MPOPT's interpreters and CasADi are in their notes. "
        "MPOPT starts from its own guess built from the same end values (states "
        "linear in the node index, not in time).",
        *targets,
        "Command: python -m benchmarks.peers"
        + (" --quick" if args.quick else "")
        + "".join(f" {a}" for a in interpreters),
    ]
    csv_path, md_path = write_tables(
        rows, COLUMNS, args.out, "peers", "hopstudy and the peer tools on the hopper's flight phase", notes, steal
    )
    acc_csv, acc_md = write_tables(
        accuracy,
        ACCURACY_COLUMNS,
        args.out,
        "peers_accuracy",
        "Time to accuracy: each tool's best verified answer",
        [
            "time_s: hopstudy's whole verified solve() call (call_s: build reused, refinement and verification "
            "included); a peer's own re-solve (solve_s), hopstudy's verification of it (verify_s) not counted.",
            "cost_vs_reference: |cost - J_ref| / J_ref; best verified: the smallest, among the package's verified "
            "configurations in this run.",
            *targets[1::2],
            notes[-1],
        ],
        steal,
    )
    for r in accuracy:
        print(
            f"{r['scenario']:<12s} {r['package']:<15s} {r['answer']:<32s} {r['tool']:<30s} "
            f"{(r.get('time_s') or float('nan')) * 1e3:9.1f} ms  {r.get('cost_vs_reference') or float('nan'):.1e}"
        )
    print(f"wrote {csv_path}, {md_path}, {acc_csv} and {acc_md}")
    return 0
