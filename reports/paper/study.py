"""The paper report's view of a stored study: its rows by group, trajectories, scenarios and readings.

Nothing here fails on a group or a trajectory the study does not have (a small test
study has a few of ``studies/paper.toml``'s groups): a missing group has no rows, a
missing trajectory is None.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import pandas as pd

import hopmodel
from studies.records import VIEWS, is_true

from .readings import Reading

if TYPE_CHECKING:  # a type only
    from studies import StudyResult

__all__ = ["Study", "num", "p0_value", "group_rows", "converged_unverified", "P0_ZERO", "VARIANT_GROUPS"]

#: A sweep's P0 = 0 arrives as a rounding residue of linspace (1e-17).
P0_ZERO = 1e-9

#: Groups of the nearest feasible variants under the model reading; a reading's stand-ins
#: replace them (:class:`.readings.Reading`).
VARIANT_GROUPS = ("variants", "variants-T1")


class Study:
    """The study's rows by group and its trajectories, never failing on a missing group
    or trajectory."""

    def __init__(self, result: StudyResult):
        self.result = result
        self.table = result.table
        self.views = {kind: getattr(result, attr) for kind, attr in VIEWS.items()}
        self.cases = {c.case_id: c for g in result.study.groups for c in g.cases}

    def group(self, gid: str) -> pd.DataFrame:
        """The group's rows in its kind's view (a group has one kind); no rows when the
        study has no such group."""
        kinds = self.table.loc[self.table["group"] == gid, "kind"]
        view = self.views[kinds.iloc[0]] if len(kinds) else self.views["solve"]
        return view[view["group"] == gid].reset_index(drop=True)

    def trajectory(self, case_id: str) -> dict | None:
        """The case's stored arrays, None where the store has none."""
        try:
            return self.result.arrays(case_id)
        except KeyError:
            return None

    def scenario(self, case_id: str) -> hopmodel.Scenario:
        """The case's scenario as the study states it."""
        return hopmodel.Scenario.from_dict(self.cases[case_id].scenario)

    @property
    def readings(self) -> dict:
        """The study's declared readings (``[readings.NAME]``; empty: the model reading only)."""
        return getattr(self.result.study, "readings", {}) or {}

    def stated(self) -> hopmodel.Scenario:
        """The paper's seed as this study states it: the scenario of group ``seed``, else the
        model's paper seed."""
        g = next((g for g in self.result.study.groups if g.id == "seed" and g.cases), None)
        return hopmodel.Scenario.from_dict(g.cases[0].scenario) if g else hopmodel.paper_scenario("seed")

    def reading_group(self, gid: str, rd: Reading) -> pd.DataFrame:
        """Rows of ``gid`` under reading ``rd``: its stand-in's, kept only where the paper's P0
        read from the row is the stated seed's (so a model-P0 group is not used under the
        printed sign, and a stand-in not under the model)."""
        rows = self.group(rd.group(gid))
        if rows.empty:
            return rows
        want = self.stated().P0
        keep = [abs(rd.paper_P0(num(p)) - want) <= P0_ZERO for p in rows["P0"]]
        return rows[keep].reset_index(drop=True)

    def variant_groups(self, rd: Reading | None = None) -> list[str]:
        """The variant groups under reading ``rd`` (all that the study has, stand-ins too, when None)."""
        gids = list(VARIANT_GROUPS)
        if rd is None:
            for table in self.readings.values():
                gids += [b for a, b in table.get("stand_in", {}).items() if a in VARIANT_GROUPS]
            return [g for g in dict.fromkeys(gids) if not self.group(g).empty]
        return [g for g in dict.fromkeys(rd.group(g) for g in gids) if not self.reading_group(g, rd).empty]

    def variant_name(self, gid: str) -> str:
        """A variant's name from how its scenario differs from the stated seed: "seed-umax15",
        "seed-T1", "seed-P0-0.02-umax30"."""
        rows = self.group(gid)
        if rows.empty:
            return gid
        sc, base = self.scenario(rows["case"].iloc[0]), self.stated()
        name = "seed"
        if abs(sc.P0 - base.P0) > P0_ZERO:
            name += f"-P0{sc.P0:g}"
        if sc.u_max != base.u_max:
            name += "-unbounded" if math.isinf(sc.u_max) else f"-umax{sc.u_max:g}"
        if sc.T != base.T:
            name += f"-T{sc.T:g}"
        return name


def num(v: object) -> float:
    """A stored value as a float, NaN where it is missing or not a number."""
    try:
        v = float(v)
    except (TypeError, ValueError):
        return math.nan
    return v


def p0_value(v: object) -> float:
    """A stored P0 (kg m^2/s), 0 where a sweep's zero arrives as a rounding residue (:data:`P0_ZERO`)."""
    v = num(v)
    return 0.0 if abs(v) < P0_ZERO else v


def group_rows(st: Study, gid: str, rd: Reading | None = None) -> pd.DataFrame:
    """A group's rows, under reading ``rd`` when given (:meth:`Study.reading_group`)."""
    return st.group(gid) if rd is None else st.reading_group(gid, rd)


def converged_unverified(row: pd.Series | dict) -> bool:
    """Whether a case is a solve that converged but did not verify: its record's outcome
    (:data:`studies.records.OUTCOMES`) is ``not verified`` and the solver reported success."""
    return row.get("outcome") == "not verified" and row.get("kind") == "solve" and is_true(row.get("success"))
