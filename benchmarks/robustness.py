"""Monte Carlo robustness: samples per second of the compiled flights (issue 23).

Runs a one-group ``robustness`` study (``studies.robustness``) through the runner with a
fresh store, on ``seed-umax15`` with P0 off by 5 % and every other error on, open loop
and TVLQR, and reports the wall time and its parts: the plan's solve, the trackers
(Riccati sweeps), the compiled flights, and the samples per second of the flights
alone and of the whole run; beside them the CPU time of the flights and of the worker
processes, which on the shared machine is the better estimate of an idle run's wall time.
Issue 23's target: 1,000 samples in at most 60 s on the idle
2-core machine.

    python benchmarks/robustness.py [--samples 1000] [--workers 1] [--blocks 1] [--out DIR]
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path

from _common import RESULTS, CpuSteal, fmt, machine, write_tables

STUDY = """
[study]
name = "robustness-bench"
[scenarios.s]
base = "seed-umax15"
[[group]]
id = "bench"
kind = "robustness"
scenario = "s"
methods = [{{ method = "lgl", nodes = 10, segments = 4, mesh = "adaptive" }}]
samples = {samples}
seed = 23
blocks = {blocks}
errors = {{ P0_rel = 0.05, mass_rel = 0.05, inertia_rel = 0.1, posture_deg = 1.0 }}
controllers = [{{ controller = "open-loop" }}, {{ controller = "tvlqr", Q = 1.0, R = 1.0, Qf = 1e3 }}]
"""


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--blocks", type=int, default=1)
    ap.add_argument("--out", type=Path, default=RESULTS)
    a = ap.parse_args(argv)
    from studies import run
    from studies.robustness import samples

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "study.toml"
        p.write_text(STUDY.format(samples=a.samples, blocks=a.blocks))
        load = os.getloadavg()[0]  # the machine is shared: say how busy it was
        steal = CpuSteal().start()
        t0 = time.perf_counter()
        res = run(p, workers=a.workers, store=Path(tmp) / "store", quiet=True)
        wall = time.perf_counter() - t0
        stolen = steal.stop()
        # The cases ran in worker processes, reaped when the pool closed: their CPU time,
        # which a loaded shared machine inflates far less than the wall time.
        cpu = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu_s = cpu.ru_utime + cpu.ru_stime
        r = res.robustness
        n = len(samples(res))
    flights = float(r["rollout_time_s"].sum())
    row = {
        "samples": a.samples,
        "controllers": n // a.samples if a.samples else 0,
        "workers": a.workers,
        "blocks": a.blocks,
        "wall_s": wall,
        "case_wall_s": float(r["wall_time_s"].max()),
        "plan_s": float(r["plan_solve_time_s"].max()),
        "trackers_s": float(r["tracker_time_s"].sum()),
        "flights_s": flights,
        "flights_per_s": n / flights if flights else float("nan"),
        "flights_cpu_s": float(r["rollout_cpu_s"].sum()),
        "workers_cpu_s": cpu_s,
        "samples_per_s_whole_run": a.samples / wall,
        "load_avg_1min_before": load,
        **{k: machine()[k] for k in ("cpu", "cores")},
    }
    cols = list(row)
    write_tables([row], cols, a.out, "robustness", "Monte Carlo robustness: samples per second", steal=stolen)
    print(" | ".join(f"{k} = {fmt(v) if isinstance(v, float) else v}" for k, v in row.items()))
    return [row]


if __name__ == "__main__":
    main()
