"""The result of a study run: its tables, read from the store, and each case's arrays and Solution."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import pandas as pd

from . import records
from .arrays import SOLUTION_PREFIX
from .store import Store
from .study import Study
from .tables import Tables

if TYPE_CHECKING:
    from methods import Solution

__all__ = ["StudyResult"]


@dataclasses.dataclass
class StudyResult:
    """What :func:`run` returns.

    Attributes
    ----------
    study : Study
    tables : studies.tables.Tables
        The tidy tables of this run's selection, from the store: :attr:`table`,
        :attr:`solves`, :attr:`bounds` and :attr:`windows` are its frames.
    store : Store
    keys : dict
        ``case_id -> store key``.
    ran, skipped : int
        Problems solved in this run (cases of different groups that are the same
        problem, by store key, are solved once), and cases found in the store.
    """

    study: Study
    tables: Tables
    store: Store
    keys: dict
    ran: int
    skipped: int

    @property
    def table(self) -> pd.DataFrame:
        """One row a case, the columns every case has (:data:`studies.records.COMMON`,
        the typed method options, ``param_*``, ``sweep_*``)."""
        return self.tables.table

    @property
    def solves(self) -> pd.DataFrame:
        """The ``solve`` cases with their solutions' figures (:data:`studies.records.SOLVE`)."""
        return self.tables.solves

    @property
    def bounds(self) -> pd.DataFrame:
        """The ``min_control_bound`` cases with their bounds (:data:`studies.records.BOUND`)."""
        return self.tables.bounds

    @property
    def windows(self) -> pd.DataFrame:
        """The ``flight_time_window`` cases with their windows (:data:`studies.records.WINDOW`)."""
        return self.tables.windows

    @property
    def robustness(self) -> pd.DataFrame:
        """The ``robustness`` cases, a block of samples each (:data:`studies.records.ROBUST`);
        the samples themselves: :func:`studies.robustness.samples`."""
        return self.tables.robustness

    def __repr__(self) -> str:
        counts = ", ".join(f"{n} {k}" for k, n in self.table["outcome"].value_counts().items())
        return (
            f"StudyResult(study={self.study.name!r}, cases={len(self.table)} ({counts or 'none stored'}), "
            f"groups={self.table['group'].nunique()}, ran={self.ran}, skipped={self.skipped}, "
            f"store={str(self.store.path)!r})"
        )

    def summary(self) -> pd.DataFrame:
        """Cases by group and outcome: one row a group (study order), one column an
        outcome (:data:`studies.records.OUTCOMES`, those that occur), and ``cases``."""
        t = self.table
        order = list(dict.fromkeys(t["group"]))
        counts = pd.crosstab(t["group"], t["outcome"]).reindex(index=order, fill_value=0)
        counts = counts[[k for k in records.OUTCOMES if k in counts.columns]]
        counts.columns.name = None
        counts.insert(0, "cases", counts.sum(axis=1))
        return counts

    def _repr_html_(self) -> str:
        import html

        head = html.escape(repr(self).split(", groups=")[0] + ")")
        return f"<p>{head}</p>{self.summary().to_html()}"

    def arrays(self, case_id: str) -> dict | None:
        """The stored arrays of a case: ``t``, ``x``, ``u`` (nodes), ``t_dense``,
        ``x_dense``, ``u_dense`` (interpolants), ``toe_dense`` (m), ``costate``
        where the method gives one, and the case's Solution as ``solution_*``
        arrays (:meth:`solution`); None for a case without a trajectory."""
        if case_id not in self.keys:
            raise KeyError(f"no case {case_id!r} in this study run")
        return self.store.trajectory(self.keys[case_id])

    def trajectory(self, case_id: str) -> dict | None:
        """Deprecated: :meth:`arrays` (the same dict); :meth:`solution` gives a Solution."""
        import warnings

        warnings.warn(
            "StudyResult.trajectory() is renamed arrays(); solution() gives the case's Solution",
            FutureWarning,
            stacklevel=2,
        )
        return self.arrays(case_id)

    def solution(self, case_id: str, which: str | None = None) -> Solution:
        """The stored Solution of a case (:meth:`methods.Solution.from_arrays`: no
        ``ocp``, interpolants resampled), the one its row describes.

        Parameters
        ----------
        case_id : str
        which : {"min", "max"}, optional
            For a ``flight_time_window`` case, which of its two solutions (the
            shortest or the longest flight); required there, refused elsewhere. A
            ``min_control_bound`` case gives its min-max solution (the bound as a
            fourth state).

        Raises
        ------
        KeyError
            No such case in this run.
        ValueError
            A case without a stored solution (a failed analysis, an error, or a
            record written before hopstudy stored solutions), or a wrong ``which``.
        """
        from methods import Solution

        traj = self.arrays(case_id)
        windows = next(c.kind for c in self.study.cases if c.case_id == case_id) == "flight_time_window"
        if windows and which not in ("min", "max"):
            raise ValueError(f"case {case_id!r} is a flight-time window: give `which` = 'min' or 'max'")
        if not windows and which is not None:
            raise ValueError(f"`which` applies to flight-time windows only, not to case {case_id!r}")
        prefix = (f"{which}_" if windows else "") + SOLUTION_PREFIX
        arrays = {k[len(prefix) :]: v for k, v in (traj or {}).items() if k.startswith(prefix)}
        if not arrays:
            raise ValueError(
                f"case {case_id!r} has no stored solution (failed, or stored before hopstudy "
                "kept solutions: rerun it with force=True)"
            )
        return Solution.from_arrays(arrays)

    def row(self, case_id: str) -> pd.Series:
        """A case's row in its kind's view: the common columns and its own results."""
        kind = self.table.set_index("case").loc[case_id, "kind"]
        return getattr(self.tables, records.VIEWS[kind]).set_index("case").loc[case_id]

    @property
    def failed(self) -> pd.DataFrame:
        """Rows that did not verify (infeasible, not converged, errors, timeouts)."""
        return self.table[~records.flag(self.table["verified"])]
