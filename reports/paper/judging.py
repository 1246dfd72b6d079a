"""What every group of the paper's claims shares: the Claim record and the pieces its judges are built from.

A judge gives ``(value, verdict, scope)``; :func:`aggregate` and :func:`scope_runs` make
the verdict of a rule judged on parts (variants, series) or on each step of a grid.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from typing import Callable

import numpy as np

from .data import NOT_EVALUATED, NOT_REPRODUCED, REPRODUCED
from .readings import Reading
from .study import Study

__all__ = ["Claim", "aggregate", "scope_runs", "stated_bound", "same_bound"]


@dataclasses.dataclass(frozen=True)
class Claim:
    """A checkable claim of the paper.

    Attributes
    ----------
    id : int
        Its number in the table.
    text, rule : callable
        ``f(st) -> str``: the paper's words (with the study's seed), and the rule.
    affects : tuple of str
        Conventions (:data:`.readings.CONVENTIONS`) whose reading changes what the rule reads.
    judge : callable
        ``f(st, reading) -> (value, verdict, scope)``.
    anchors : tuple of str
        Figures and tables that show it; ``section`` when none was produced.
    """

    id: int
    text: Callable
    rule: Callable
    affects: tuple
    judge: Callable
    anchors: tuple
    section: str


def aggregate(items: Sequence[tuple[str, bool | None, str]], where: str = "on") -> tuple[str, str, str]:
    """(value, verdict, scope) from per-part results ``(label, ok, text)``; ``ok`` None for
    a part the rule cannot judge. All judged parts hold: reproduced; none: not reproduced;
    some: reproduced, scoped to them."""
    value = "; ".join(t for _, _, t in items)
    judged = [(lab, ok) for lab, ok, _ in items if ok is not None]
    if not judged:
        return value or "nothing to judge", NOT_EVALUATED, ""
    good = [lab for lab, ok in judged if ok]
    bad = [lab for lab, ok in judged if not ok]
    if not good:
        return value, NOT_REPRODUCED, ""
    if not bad:
        return value, REPRODUCED, ""
    return value, REPRODUCED, f"{where} {', '.join(good)}; not {where} {', '.join(bad)}"


def scope_runs(x: Sequence[float], ok: Iterable[bool], unit: str = "s", name: str = "T") -> tuple[str, str]:
    """Verdict and scope of a rule judged on each step of a sorted grid ``x`` (``ok[i]`` for
    the step from x[i] to x[i+1]): where it holds on part of the grid only, the runs."""
    ok = np.asarray(ok, dtype=bool)
    if ok.all():
        return REPRODUCED, ""
    if not ok.any():
        return NOT_REPRODUCED, ""
    runs, start = [], None
    for i, good in enumerate(ok):
        if good and start is None:
            start = i
        if (not good or i == len(ok) - 1) and start is not None:
            runs.append((x[start], x[i + 1] if good else x[i]))
            start = None
    parts = [
        f"{name} >= {a:.3g} {unit}"
        if b == x[-1]
        else (f"{name} <= {b:.3g} {unit}" if a == x[0] else f"{a:.3g} <= {name} <= {b:.3g} {unit}")
        for a, b in runs
    ]
    return REPRODUCED, "for " + " and ".join(parts)


def stated_bound(st: Study, rd: Reading) -> float:
    """The control bound (rad/s) the figures are read with under ``rd``: the stated seed's, or the reading's."""
    return rd.bound(st.stated().u_max)


def same_bound(a: float, b: float) -> bool:
    """Two bounds (rad/s, inf for none) are the same."""
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= 1e-9 * max(1.0, abs(b))
