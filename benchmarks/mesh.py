"""Adaptive against fixed meshes: the time to a verified answer within 1e-6 and 1e-8 of J*.

Pseudospectral methods run the adaptive loop three times: from 4 x 10 nodes with the
default knots ("adaptive": free knots at the switches), from 4 x 10 nodes with breaks
placed at the estimated switches by hand (``knots="fixed"``, the loop of hopstudy 0.4:
"placed"), and from the default mesh with ``knots="free"`` ("free"), so the table
compares them.

For each method with a mesh, on both feasible paper scenarios, every configuration is
solved from the straight-line guess with a cold build (the NLP cache is cleared before
each), and the whole ``solve()`` call is timed: build, IPOPT, refinement and
verification, what a user waits for. J* is ``indirect``'s optimum. A configuration
counts for an accuracy only when it is verified and its cost lies within that
relative distance of J*; the table gives, per method and scenario, the fastest such
configuration, fixed and adaptive.

    python benchmarks/mesh.py [--quick] [--out DIR] [--methods lgl,lgr]

``--quick`` solves a few configurations only (the smoke test's mode). Writes
``mesh.csv`` (every configuration) and ``mesh_fastest.csv`` / ``.md`` (the table).
"""

from __future__ import annotations

import argparse
import math
import time

from _common import RESULTS, SCENARIOS, CpuSteal, problem, write_tables

PSEUDOSPECTRAL = ("lgl", "lgr", "lg", "cgl")
LOCAL = ("trapezoid", "hermite-simpson")
ACCURACIES = (1e-6, 1e-8)


def configurations(method: str, quick: bool) -> list[tuple[str, dict]]:
    """``(label, options)``: fixed meshes of growing size, then adaptive ones."""
    if method in PSEUDOSPECTRAL:
        fixed = [(K, n) for K in (1, 2, 4, 8, 16) for n in (10, 20, 40) if K * n <= 320]
        start = {"nodes": 10, "segments": 4}
    else:
        fixed = [(1, n) for n in (40, 80, 160, 320, 640)]
        start = {"nodes": 20}
    tols = (1e-6, 1e-8, 1e-9) if method in PSEUDOSPECTRAL else (1e-5, 1e-6, 1e-7)
    if quick:
        fixed, tols = fixed[:2], tols[:1]
    out = [(f"fixed {K} x {n}" if K > 1 else f"fixed {n}", {"nodes": n, "segments": K}) for K, n in fixed]
    out += [(f"adaptive {t:.0e}", {**start, "mesh": "adaptive", "mesh_tol": t}) for t in tols]
    if method in PSEUDOSPECTRAL:
        out += [(f"placed {t:.0e}", {**start, "mesh": "adaptive", "mesh_tol": t, "knots": "fixed"}) for t in tols]
        # From the default mesh (one segment, so no break is free at the first solve):
        # what solve(ocp, method=m, mesh="adaptive") does.
        out += [(f"free {t:.0e}", {"mesh": "adaptive", "mesh_tol": t, "knots": "free"}) for t in tols]
    return out


def main(argv=None) -> int:
    from methods import clear_build_cache, solve

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a few configurations only")
    ap.add_argument("--out", default=str(RESULTS), help="output folder")
    ap.add_argument("--methods", default=",".join(PSEUDOSPECTRAL + LOCAL), help="comma-separated methods")
    args = ap.parse_args(argv)
    names = [m for m in args.methods.split(",") if m]
    steal = CpuSteal().start()
    rows, fastest = [], []
    for name in SCENARIOS[:1] if args.quick else SCENARIOS:
        _, ocp = problem(name)
        ref = solve(ocp, method="indirect")
        if not ref.verified:
            raise SystemExit(f"the indirect reference of {name} did not verify: {ref.verification.message}")
        for method in names:
            mine = []
            for label, opts in configurations(method, args.quick):
                clear_build_cache()
                t0 = time.perf_counter()
                sol = solve(ocp, method=method, **opts)
                wall = time.perf_counter() - t0
                err = abs(sol.cost - ref.cost) / abs(ref.cost) if math.isfinite(sol.cost) else math.inf
                mesh = sol.stats.get("mesh")
                row = {
                    "scenario": name,
                    "method": method,
                    "mesh": label,
                    "verified": sol.verified,
                    "cost_error": err,
                    "time_s": wall,
                    "total_nodes": sum(mesh["nodes"]) if mesh else opts["nodes"] * opts.get("segments", 1),
                    "mesh_iterations": len(sol.stats.get("mesh_history", [])) or 1,
                    "message": sol.verification.message if sol.verification else "",
                }
                rows.append(row)
                mine.append(row)
                print(
                    f"{name:12s} {method:16s} {label:16s} verified={sol.verified!s:5s} err={err:.1e} {wall:6.2f} s",
                    flush=True,
                )
            for kind in ("fixed", "adaptive", "placed", "free"):
                entry = {"scenario": name, "method": method, "mesh": kind}
                for acc in ACCURACIES:
                    ok = [r for r in mine if r["mesh"].startswith(kind) and r["verified"] and r["cost_error"] <= acc]
                    best = min(ok, key=lambda r: r["time_s"], default=None)
                    entry[f"within {acc:.0e}"] = (
                        f"{best['time_s']:.2f} s ({best['mesh']}, {best['total_nodes']} nodes)"
                        if best
                        else "none verified"
                    )
                if any(r["mesh"].startswith(kind) for r in mine):
                    fastest.append(entry)
    s = steal.stop()
    write_tables(
        rows,
        ["scenario", "method", "mesh", "verified", "cost_error", "time_s", "total_nodes", "mesh_iterations", "message"],
        _out(args),
        "mesh",
        "Every mesh configuration",
        steal=s,
    )
    write_tables(
        fastest,
        ["scenario", "method", "mesh"] + [f"within {a:.0e}" for a in ACCURACIES],
        _out(args),
        "mesh_fastest",
        "Time to a verified answer within 1e-6 and 1e-8 of J* (indirect), cold build",
        notes=[
            "Whole solve() call: build, IPOPT, mesh refinement and verification, from the "
            "straight-line guess, NLP cache cleared before each configuration.",
            "Command: python benchmarks/mesh.py",
        ],
        steal=s,
    )
    return 0


def _out(args):
    from pathlib import Path

    return Path(args.out)


if __name__ == "__main__":
    raise SystemExit(main())
