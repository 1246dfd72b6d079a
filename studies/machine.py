"""What the machine did while a case was timed: the share of CPU time stolen by the hypervisor.

On a shared virtual machine the hypervisor may run other guests on "our" cores; Linux
counts that time as *steal* in ``/proc/stat``. A timing taken while steal is high
measures the neighbours as much as the solver, so each timed case records it.
"""

from __future__ import annotations

import math
from pathlib import Path

__all__ = ["cpu_times", "steal_fraction"]

#: The kernel's aggregate CPU counters (USER_HZ ticks since boot).
PROC_STAT = Path("/proc/stat")


def cpu_times(path: Path = PROC_STAT) -> tuple[int, int] | None:
    """``(steal, total)`` ticks of all CPUs since boot, or None where ``/proc/stat`` is
    missing or unreadable (not Linux).

    The first line is ``cpu user nice system idle iowait irq softirq steal guest
    guest_nice``; guest time is already counted in user time, so the total is the sum
    of the first eight fields.
    """
    try:
        first = path.read_text().splitlines()[0].split()
    except (OSError, IndexError):
        return None
    if not first or first[0] != "cpu" or len(first) < 9:
        return None
    ticks = [int(v) for v in first[1:9]]
    return ticks[7], sum(ticks)


def steal_fraction(before: tuple[int, int] | None, after: tuple[int, int] | None) -> float:
    """The share of CPU time stolen between two :func:`cpu_times` readings, in [0, 1];
    NaN where either reading is missing or no tick elapsed."""
    if before is None or after is None or after[1] <= before[1]:
        return math.nan
    return (after[0] - before[0]) / (after[1] - before[1])
