"""Wall time and peak memory of ``hopstudy run paper``, from an empty and from a full store.

Usage::

    python benchmarks/bench_paper.py [--quick] [--only GLOB] [--workers N] [--out DIR] [--study paper-quick]
                                     [--performance]

Runs the command line (``python -m hopstudy run paper --store TMP --quiet``) as a
subprocess twice in a fresh temporary store: *cold* (every case solved) and *warm*
(every case found in the store). Reported per run: wall time (s), exit status, the
CLI's case counts, the peak resident memory of the largest single process of the
run (``ru_maxrss`` from ``os.wait4``: the CLI or one of its pool workers) and the
peak of the whole process tree's summed PSS (proportional set size: shared library
pages count once; sampled from ``/proc`` every 50 ms, Linux only; empty elsewhere).
Written to ``DIR/bench_paper.csv`` and ``.md`` (``bench_paper_quick`` for ``--study
paper-quick``); ``--performance`` also puts the table, with the date, the machine, the CPU
steal and the load average, into docs/performance.md, the page of measured times the
README links (a run with ``--only`` or ``--quick`` is a part, so it does not).

``--quick`` (CI) runs only the seed group's two plain solves (``--only 'seed/*'``);
``--only`` takes any case glob (``'seed*'`` is the seed group with its feasibility
analyses, about a minute here).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import RESULTS, ROOT, CpuSteal, write_performance, write_tables  # noqa: E402

QUICK_ONLY = "seed/*"
COLUMNS = [
    "run",
    "only",
    "workers",
    "exit",
    "wall_s",
    "cpu_s",
    "cases",
    "solved_now",
    "from_store",
    "verified",
    "peak_rss_single_MiB",
    "peak_pss_tree_MiB",
    "error",
]


def _tree_memory(root_pid: int) -> int:
    """Memory (bytes) of ``root_pid`` and its descendants, from /proc: the sum of
    their PSS (shared pages such as CasADi's libraries split between the processes
    that map them, so they count once), or of their RSS where PSS is unreadable."""
    parents = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as fh:
                stat = fh.read()
            # The command name may hold spaces: the fields after its closing paren.
            parents[int(entry)] = int(stat[stat.rindex(")") + 2 :].split()[1])
        except (OSError, ValueError, IndexError):
            continue
    tree, todo = set(), [root_pid]
    while todo:
        pid = todo.pop()
        if pid not in tree:
            tree.add(pid)
            todo.extend(c for c, p in parents.items() if p == pid)
    total = 0
    for pid in tree:
        try:
            with open(f"/proc/{pid}/smaps_rollup") as fh:
                total += next(int(line.split()[1]) * 1024 for line in fh if line.startswith("Pss:"))
        except (OSError, StopIteration, ValueError):
            try:
                with open(f"/proc/{pid}/statm") as fh:
                    total += int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
            except (OSError, ValueError, IndexError):
                pass
    return total


class _Sampler(threading.Thread):
    """Samples the process tree's memory until stopped; keeps the peak."""

    def __init__(self, pid: int, period: float = 0.05):
        super().__init__(daemon=True)
        self.pid, self.period, self.peak = pid, period, 0
        self._halt = threading.Event()
        self.available = os.path.isdir("/proc")

    def run(self):
        while self.available and not self._halt.is_set():
            try:
                self.peak = max(self.peak, _tree_memory(self.pid))
            except OSError:
                pass
            self._halt.wait(self.period)

    def stop(self):
        self._halt.set()
        self.join()


def run_once(store: Path, only: str | None, workers: int | None, timeout_s: float, study: str = "paper") -> dict:
    """One ``hopstudy run STUDY`` into ``store``; never raises for a failed run."""
    cmd = [sys.executable, "-m", "hopstudy", "run", study, "--store", str(store), "--quiet"]
    if only:
        cmd += ["--only", only]
    if workers:
        cmd += ["--workers", str(workers)]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    out_file = tempfile.TemporaryFile(mode="w+")
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=out_file, stderr=subprocess.STDOUT)
    sampler = _Sampler(proc.pid)
    sampler.start()
    deadline = t0 + timeout_s
    status, usage, error = None, None, ""
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        if time.perf_counter() > deadline:
            proc.kill()
            pid, status, usage = os.wait4(proc.pid, 0)
            error = f"killed after {timeout_s:g} s"
            break
        time.sleep(0.02)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)  # so Popen does not wait again
    sampler.stop()
    out_file.seek(0)
    text = out_file.read()
    m = re.search(r"(\d+) cases \((\d+) solved now, (\d+) from the store\), (\d+) verified", text)
    if proc.returncode != 0 and not error:
        error = (text.strip().splitlines() or ["no output"])[-1][:200]
    # ru_maxrss is in KiB on Linux: the largest single process of the run (the CLI
    # or, once waited for, a pool worker), not their sum.
    return {
        "only": only or "(all)",
        "workers": workers or os.cpu_count(),
        "exit": proc.returncode,
        "wall_s": wall,
        # The CLI's own CPU plus that of the workers it waited for: the work done,
        # which the hypervisor's steal inflates much less than the wall time.
        "cpu_s": usage.ru_utime + usage.ru_stime if usage else None,
        "cases": int(m.group(1)) if m else None,
        "solved_now": int(m.group(2)) if m else None,
        "from_store": int(m.group(3)) if m else None,
        "verified": int(m.group(4)) if m else None,
        "peak_rss_single_MiB": usage.ru_maxrss / 1024 if usage else None,
        "peak_pss_tree_MiB": sampler.peak / 2**20 if sampler.available and sampler.peak else None,
        "error": error,
        "output": text,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help=f"only the cases {QUICK_ONLY!r} (CI)")
    ap.add_argument("--only", help="a case glob passed to `hopstudy run --only`")
    ap.add_argument("--workers", type=int, default=None, help="worker processes (default: cores)")
    ap.add_argument("--out", type=Path, default=RESULTS, help="output folder (default benchmarks/results)")
    ap.add_argument("--timeout", type=float, default=3600.0, help="s, per run (default 3600)")
    ap.add_argument("--study", default="paper", help="paper (default) or paper-quick, the quick look")
    ap.add_argument(
        "--performance",
        action="store_true",
        help="also write the table into docs/performance.md (the README's measured times)",
    )
    args = ap.parse_args(argv)
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    only = args.only or (QUICK_ONLY if args.quick else None)
    rows = []
    steal = CpuSteal().start()
    with tempfile.TemporaryDirectory(prefix="hopstudy-bench-paper-") as tmp:
        store = Path(tmp) / "store"
        for label in ("cold", "warm"):
            r = run_once(store, only, args.workers, args.timeout, args.study)
            r["run"] = label
            rows.append(r)
            print(
                f"{label}: {r['wall_s']:.2f} s ({r['cpu_s'] or 0:.1f} s CPU), exit {r['exit']}, cases {r['cases']} "
                f"({r['solved_now']} solved, {r['from_store']} from the store), "
                f"peak RSS {r['peak_rss_single_MiB'] or 0:.0f} MiB single / "
                f"{r['peak_pss_tree_MiB'] or 0:.0f} MiB tree (PSS)" + (f"  [{r['error']}]" if r["error"] else "")
            )
    notes = [
        "cold: empty store; warm: the same store again, every case cached.",
        "cpu_s: user + system CPU time of the CLI and the workers it waited for (os.wait4), the work "
        "done: steadier than wall_s when the hypervisor steals CPU.",
        "peak_rss_single_MiB: ru_maxrss (os.wait4) of the largest single process of the run; "
        "peak_pss_tree_MiB: peak of the summed PSS (shared pages counted once) of the CLI and its "
        "workers, sampled every 50 ms.",
        f"Command: python -m hopstudy run {args.study} --store TMP --quiet"
        + (f" --only '{only}'" if only else "")
        + (f" --workers {args.workers}" if args.workers else ""),
    ]
    stem = "bench_paper" if args.study == "paper" else f"bench_{args.study.replace('-', '_')}"
    csv_path, md_path = write_tables(
        rows, COLUMNS, args.out, stem, f"hopstudy run {args.study}: wall time and peak memory", notes, steal.stop()
    )
    print(f"wrote {csv_path} and {md_path}")
    if args.performance and not only:
        print(f"wrote {write_performance(stem, md_path, load)}")
    return 0 if all(r["exit"] == 0 and not r["error"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
