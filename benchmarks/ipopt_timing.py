"""Where a re-solve's time goes inside IPOPT: its iteration log and timing statistics.

Usage::

    python benchmarks/ipopt_timing.py [--method lgl] [--nodes 40] [--scenario seed-umax15]
                                      [--ipopt KEY=VALUE ...]

Builds the NLP with a first solve, then re-solves it once from the straight-line
guess with ``print_level=5`` and ``print_timing_statistics=yes`` (IPOPT prints to the
process's standard output), followed by hopstudy's own split of the same solve:
wall time, CasADi's ``t_wall_total``, the NLP functions' share, and the iterations.
``--ipopt`` passes extra IPOPT options (``--ipopt mu_strategy=adaptive``), to try
one against the default in the same conditions.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import problem, straight_line_guess  # noqa: E402


def _value(text: str):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--method", default="lgl")
    ap.add_argument("--nodes", type=int, default=40)
    ap.add_argument("--segments", type=int, default=None)
    ap.add_argument("--scenario", default="seed-umax15")
    ap.add_argument("--ipopt", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    from methods import get_method

    extra = dict(kv.split("=", 1) for kv in args.ipopt)
    extra = {k: _value(v) for k, v in extra.items()}
    sc, ocp = problem(args.scenario)
    guess = straight_line_guess(sc)
    seg = {} if args.segments is None else {"segments": args.segments}
    loud = get_method(args.method)(
        nodes=args.nodes, verify=False, **seg, ipopt={**extra, "print_level": 5, "print_timing_statistics": "yes"}
    )
    loud.solve(ocp, guess=guess)  # builds the NLP (and prints a first log, ignore it)
    print("\n==== the re-solve ====\n", flush=True)
    t0 = time.perf_counter()
    sol = loud.solve(ocp, guess=guess)
    wall = time.perf_counter() - t0
    s = sol.stats
    sys.stdout.flush()
    print(
        f"\n{args.method} nodes={args.nodes} on {args.scenario} {extra or ''}: wall {wall * 1e3:.1f} ms, "
        f"nlpsol {s['solver_time_s'] * 1e3:.1f} ms (functions {s['function_time_s'] * 1e3:.1f} ms), "
        f"{s['iterations']} iterations, {s['n_variables']} variables, {s['n_constraints']} constraints, "
        f"cost {sol.cost:.10g}, {sol.status}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
