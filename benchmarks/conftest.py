"""Settings of the pytest-benchmark suites: quick by default, full on request.

Quick (the default, for CI and a first look): nodes 20 on ``seed-umax15`` only, few
rounds. Full: ``HOPSTUDY_BENCH_FULL=1`` (or ``--bench-full`` when pytest is started
on this folder), nodes 20, 40 and 80 on ``seed-umax15`` and ``seed-T1``, the sweep
on its whole grid. Both work with ``--benchmark-disable`` (every benchmark then runs
once, untimed by pytest-benchmark, and the tables keep the suites' own timings).

The suites also write their tables (``methods.csv``/``.md``, ``sweep.csv``/``.md``)
to ``HOPSTUDY_BENCH_OUT`` (default ``benchmarks/results``) at the end of the session.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import RESULTS, CpuSteal, full_mode, write_tables  # noqa: E402


def pytest_addoption(parser):
    group = parser.getgroup("hopstudy benchmarks")
    group.addoption(
        "--bench-full", action="store_true", default=False, help="full benchmark grid (same as HOPSTUDY_BENCH_FULL=1)"
    )


class Tables:
    """Rows the suites record, written as tables when the session ends."""

    def __init__(self):
        self.tables: dict[str, dict] = {}
        self.steal = CpuSteal().start()

    def add(self, stem: str, title: str, columns: list[str], row: dict, notes=()):
        t = self.tables.setdefault(stem, {"title": title, "columns": columns, "rows": [], "notes": list(notes)})
        t["rows"].append(row)

    def write(self, out: Path):
        steal = self.steal.stop()
        for stem, t in self.tables.items():
            write_tables(t["rows"], t["columns"], out, stem, t["title"], t["notes"], steal)


_TABLES = Tables()


@pytest.fixture(scope="session")
def bench_tables() -> Tables:
    return _TABLES


@pytest.fixture(scope="session")
def bench_full(request) -> bool:
    return full_mode(request.config)


def pytest_sessionfinish(session, exitstatus):
    if _TABLES.tables:
        out = Path(os.environ.get("HOPSTUDY_BENCH_OUT", RESULTS))
        _TABLES.write(out)
