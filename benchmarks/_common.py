"""What the benchmark scripts and suites share: the machine, tables, the problems.

Imported by ``benchmarks/*.py`` run as scripts (``python benchmarks/mesh.py``), by the
package ``benchmarks.peers`` (``python -m benchmarks.peers``) and by the pytest-benchmark
suites; it puts the repository root on ``sys.path`` so the benchmarks also run from a
checkout that is not installed.
"""

from __future__ import annotations

import csv
import math
import os
import platform
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

#: Default output folder of the scripts.
RESULTS = ROOT / "benchmarks" / "results"

#: The two feasible paper scenarios every benchmark solves.
SCENARIOS = ("seed-umax15", "seed-T1")


def machine() -> dict:
    """The machine and software a benchmark ran on (for the tables' headers)."""
    import casadi
    import numpy
    import scipy

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "casadi": casadi.__version__,
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "platform": platform.platform(),
    }


class CpuSteal:
    """Share of CPU time the hypervisor took from this machine (``steal`` in
    /proc/stat) between ``start()`` and ``stop()``: timings taken while it is high
    are noisy. None where /proc/stat is unreadable."""

    @staticmethod
    def _read():
        try:
            with open("/proc/stat") as fh:
                v = [int(a) for a in fh.readline().split()[1:]]
            return sum(v[:8]), v[7]
        except (OSError, ValueError, IndexError):
            return None

    def start(self):
        self._t0 = self._read()
        return self

    def stop(self) -> float | None:
        t1 = self._read()
        if not self._t0 or not t1 or t1[0] == self._t0[0]:
            return None
        return (t1[1] - self._t0[1]) / (t1[0] - self._t0[0])


def median_spread(times) -> tuple[float, float, float]:
    """Median, min and max of a list of times (nan for an empty list)."""
    times = [t for t in times if t is not None and math.isfinite(t)]
    if not times:
        return math.nan, math.nan, math.nan
    return statistics.median(times), min(times), max(times)


def fmt(value, digits=4) -> str:
    """A table cell: numbers to ``digits`` significant figures, None as empty."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if math.isnan(value):
            return ""
        return f"{value:.{digits}g}"
    return str(value)


def write_tables(
    rows: list[dict],
    columns: list[str],
    out: Path,
    stem: str,
    title: str,
    notes: list[str] = (),
    steal: float | None = None,
) -> tuple[Path, Path]:
    """Write ``rows`` as ``out/stem.csv`` and ``out/stem.md`` (a markdown table with
    the machine and ``notes`` below it). Returns both paths."""
    out.mkdir(parents=True, exist_ok=True)
    csv_path, md_path = out / f"{stem}.csv", out / f"{stem}.md"
    with open(csv_path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({c: r.get(c, "") for c in columns})
    m = machine()
    lines = [f"# {title}", "", "| " + " | ".join(columns) + " |", "|" + "|".join("---" for _ in columns) + "|"]
    lines += ["| " + " | ".join(fmt(r.get(c)).replace("|", "/") for c in columns) + " |" for r in rows]
    lines += [
        "",
        f"Machine: {m['cpu']}, {m['cores']} cores; Python {m['python']}, CasADi {m['casadi']}, "
        f"NumPy {m['numpy']}, SciPy {m['scipy']} ({m['platform']})"
        + (f"; CPU steal during the run {100 * steal:.1f} %." if steal is not None else "."),
    ]
    lines += [""] + [f"- {n}" for n in notes] if notes else []
    md_path.write_text("\n".join(lines) + "\n")
    return csv_path, md_path


#: The page of measured times the README links: one section per benchmark that writes it.
PERFORMANCE = ROOT / "docs" / "performance.md"


def write_performance(stem: str, md_path: Path, load_before: tuple | None = None) -> Path:
    """Put the table ``md_path`` (from :func:`write_tables`) into :data:`PERFORMANCE` as
    the section of benchmark ``stem``, replacing the one an earlier run wrote, with the
    date (UTC) and the load average before the run (1, 5, 15 min): the one source of the
    measured times the README quotes."""
    import datetime

    start, end = f"<!-- bench:{stem} -->", f"<!-- /bench:{stem} -->"
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    load = ", ".join(f"{v:.1f}" for v in load_before) if load_before else "unknown"
    body = md_path.read_text().strip().replace("\n# ", "\n### ")
    body = "### " + body[2:] if body.startswith("# ") else body
    section = f"{start}\nMeasured {date}; load average before the run {load}.\n\n{body}\n{end}"
    text = PERFORMANCE.read_text() if PERFORMANCE.is_file() else "# Measured times\n"
    if start in text and end in text:
        text = text[: text.index(start)] + section + text[text.index(end) + len(end) :]
    else:
        text = text.rstrip() + "\n\n" + section + "\n"
    PERFORMANCE.write_text(text)
    return PERFORMANCE


def problem(name: str):
    """``(scenario, ocp)`` for a paper scenario name."""
    from hopmodel import flight_ocp, paper_scenario

    sc = paper_scenario(name)
    return sc, flight_ocp(sc)


def straight_line_guess(sc):
    """The benchmarks' common initial guess, as ``(x(t), u(t))`` callables.

    States on the straight line from ``x0`` to ``xT``; joint rates constant at the
    line's slope ``(xT - x0)[1:] / T`` (rad, rad/s). Every tool gets these values.
    """
    import numpy as np

    x0, xT, T = np.asarray(sc.x0), np.asarray(sc.xT), float(sc.T)
    u_line = (xT - x0)[1:] / T

    def x(t):
        s = np.atleast_1d(np.asarray(t, dtype=float))[:, None] / T
        return x0 + s * (xT - x0)

    def u(t):
        return np.tile(u_line, (np.atleast_1d(t).size, 1))

    return x, u


def full_mode(config=None) -> bool:
    """True when the full grid was asked for (environment variable or option)."""
    if os.environ.get("HOPSTUDY_BENCH_FULL", "") not in ("", "0"):
        return True
    return bool(config is not None and config.getoption("--bench-full", default=False))


def bench_median(benchmark, fallback):
    """pytest-benchmark's median (s) when it timed the function, else ``fallback``."""
    stats = getattr(benchmark, "stats", None)
    inner = getattr(stats, "stats", None)
    median = getattr(inner, "median", None)
    return float(median) if median is not None else fallback
