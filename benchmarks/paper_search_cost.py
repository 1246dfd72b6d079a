"""What the best-optimum search costs in the paper study: cold runs with and without it.

    python benchmarks/paper_search_cost.py [--out DIR]

Runs the study cold twice (``studies.run``, as ``hopstudy run``), each in its own
empty store: on ``studies/paper.toml``
as shipped (the global search: every analysis from several starts, the variant groups
with ``multistart``), and on a copy with the local search (``global_search = false`` on
every analysis group, no ``multistart``, no ``best_optimum``). Prints, per run, the wall time, the CPU time
of the run and its workers, and the CPU steal (/proc/stat); then, per group, the sum of
the cases' wall times and the answers that differ (costs beyond 1e-6 relative, window
and bound times beyond 1e-6 s or rad/s). Writes ``DIR/paper_search_cost.md``.
"""

from __future__ import annotations

import argparse
import re
import resource
import sys
import tempfile
import time
from pathlib import Path

from _common import RESULTS

ROOT = Path(__file__).resolve().parent.parent


def local_variant(text: str) -> str:
    """``paper.toml`` with the local search: analyses from one start, no multistart, no
    best-optimum pass."""
    text = text.replace('name = "paper"', 'name = "paper-local"', 1)
    text = re.sub(r'(kind = "(?:min_control_bound|flight_time_window)"\n)', r"\1global_search = false\n", text)
    text = re.sub(r"\nbest_optimum = true\n", "\n", text)  # nor the re-seeding pass (studies.bestopt)
    text = re.sub(r"\nbest_optimum_starts = \d+\n", "\n", text)  # nor its random starts
    return re.sub(r"\nmultistart = \d+\n", "\n", text)


def _jiffies():
    fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    return sum(fields[:8]), fields[7]


def timed_run(study: Path, store: Path):
    """A cold run of ``study`` into ``store``: its StudyResult and its wall time, CPU
    time (this process and its finished workers) and CPU steal."""
    from studies import run

    total0, steal0 = _jiffies()
    cpu0 = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = run(study, store=store, quiet=True)
    wall = time.perf_counter() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    total1, steal1 = _jiffies()
    cpu = sum((b.ru_utime + b.ru_stime) - (a.ru_utime + a.ru_stime) for a, b in zip(cpu0, cpu1))
    return res, {"wall_s": wall, "cpu_s": cpu, "steal": (steal1 - steal0) / max(1, total1 - total0)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        local = tmp / "paper-local.toml"
        local.write_text(local_variant((ROOT / "studies" / "paper.toml").read_text()))
        g, g_time = timed_run(ROOT / "studies" / "paper.toml", tmp / "global")
        loc, l_time = timed_run(local, tmp / "local")
    runs = {"global search (as shipped)": g_time, "local search": l_time}
    lines = [
        "# The paper study with and without the best-optimum search (cold runs)",
        "",
        "| search | wall (s) | CPU (s) | CPU steal |",
        "|---|---|---|---|",
    ]
    lines += [f"| {k} | {v['wall_s']:.1f} | {v['cpu_s']:.0f} | {100 * v['steal']:.2f} % |" for k, v in runs.items()]
    lines += ["", "| group | cases' wall, global (s) | local (s) |", "|---|---|---|"]
    sums = g.table.groupby("group").wall_time_s.sum(), loc.table.groupby("group").wall_time_s.sum()
    lines += [f"| {grp} | {sums[0][grp]:.1f} | {sums[1].get(grp, float('nan')):.1f} |" for grp in sums[0].index]
    differ = []
    for view, col, rel in (
        ("solves", "cost", True),
        ("windows", "T_min", False),
        ("windows", "T_max", False),
        ("bounds", "bound_above_u_max", False),
    ):
        both = getattr(g, view).merge(getattr(loc, view), on="case", suffixes=("_g", "_l"))
        a, b = both[f"{col}_g"].astype(float), both[f"{col}_l"].astype(float)
        gap = (b - a).abs() / (a.abs() if rel else 1.0)
        differ += [
            f"- {case}: {col} {x:.6g} (global) against {y:.6g} (local)"
            for case, x, y in zip(both.case[gap > 1e-6], a[gap > 1e-6], b[gap > 1e-6])
        ]
    lines += [
        "",
        "Answers that differ:" if differ else "No answer differs.",
        *differ,
        "",
        "Command: python benchmarks/paper_search_cost.py",
    ]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "paper_search_cost.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
