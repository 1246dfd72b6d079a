"""Which method and mesh to use: the fastest and the most robust verified case at each accuracy.

Pure logic on a table of cases, one row per case, so that it can be tested on
synthetic rows; the comparison report (:mod:`reports.comparison`) feeds it the
study's rows and renders what it returns.

Notes
-----
A case *qualifies* for an accuracy target ``e`` when it verified (independent
re-integration within tolerance), is not the reference itself, and its relative cost
error against the reference is at most ``e``. Among the qualifying cases:

- the **fastest** has the smallest time to a verified answer, the median solve time
  plus the verification time (s); the build, paid once per NLP structure, is shown
  beside it but not ranked. Ties (equal time) go to the smaller error, then to the
  label in alphabetical order, so the choice does not depend on the row order;
- the **most robust** has the highest share of verified solves from the perturbed
  starts of the robustness groups (the same method and mesh), ties going to the
  higher share of converged starts, then to the faster case. A configuration
  without robustness data is never the most robust.

An unverified case is never recommended, however accurate its cost.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd

__all__ = ["TARGETS", "Choice", "recommend", "call_time", "rates"]

#: Relative cost errors the recommendation answers, loosest first.
TARGETS = (1e-4, 1e-6, 1e-8)


@dataclasses.dataclass(frozen=True)
class Choice:
    """The recommendation for one accuracy target.

    Attributes
    ----------
    target : float
        Relative cost error.
    fastest : pandas.Series or None
        The fastest qualifying case (None: no verified case reaches the target).
    robust : pandas.Series or None
        The most robust qualifying configuration's case (None: no qualifying case has
        robustness data).
    candidates : int
        How many cases qualify.
    """

    target: float
    fastest: pd.Series | None
    robust: pd.Series | None
    candidates: int


def call_time(rows: pd.DataFrame) -> pd.Series:
    """Time to a verified answer, s: median solve time ``t_med`` plus ``verify_time_s``
    (a missing verification time counts as 0, a missing solve time makes it NaN)."""
    verify = pd.to_numeric(rows.get("verify_time_s", pd.Series(0.0, index=rows.index)), errors="coerce")
    return pd.to_numeric(rows["t_med"], errors="coerce") + verify.fillna(0.0)


def _qualifying(rows: pd.DataFrame, target: float) -> pd.DataFrame:
    ref = rows["is_reference"].astype(bool) if "is_reference" in rows else pd.Series(False, index=rows.index)
    err = pd.to_numeric(rows["err"], errors="coerce")
    ok = rows["verified"].astype(bool) & ~ref & (err <= target)
    out = rows[ok].copy()
    out["_time"] = call_time(out)
    return out[np.isfinite(out["_time"])]


def recommend(rows: pd.DataFrame, targets=TARGETS) -> list[Choice]:
    """The fastest and the most robust verified case for each accuracy target.

    Parameters
    ----------
    rows : DataFrame
        One row per timed case with ``label`` (method and mesh, text), ``err``
        (relative cost error against the reference), ``verified`` (bool), ``t_med``
        (median solve time, s), optionally ``verify_time_s`` (s), ``is_reference``
        (bool), ``verified_rate`` and ``success_rate`` (shares in [0, 1] of the
        configuration's perturbed starts that verified and converged; NaN where the
        study has no robustness data for it).
    targets : sequence of float
        Relative cost errors, default :data:`TARGETS`.

    Returns
    -------
    list of Choice
        One per target, in the order given.
    """
    out = []
    for target in targets:
        ok = _qualifying(rows, target)
        if ok.empty:
            out.append(Choice(target, None, None, 0))
            continue
        fastest = ok.sort_values(["_time", "err", "label"], kind="stable").iloc[0]
        robust = None
        if "verified_rate" in ok:
            rated = ok[pd.to_numeric(ok["verified_rate"], errors="coerce").notna()].copy()
            if not rated.empty:
                rated["_v"] = -pd.to_numeric(rated["verified_rate"])
                rated["_s"] = -pd.to_numeric(rated.get("success_rate", 0.0), errors="coerce").fillna(0.0)
                robust = rated.sort_values(["_v", "_s", "_time", "err", "label"], kind="stable").iloc[0]
                robust = robust.drop(["_v", "_s"])
        out.append(Choice(target, fastest.drop("_time"), None if robust is None else robust.drop("_time"), len(ok)))
    return out


def rates(labels, start_success, start_verified) -> tuple[float, float, int]:
    """Shares of the perturbed starts (labels ``random-K``) that converged and that
    verified, and their number; NaN shares where there is none. The inputs are a row's
    ``start_labels``, ``start_success`` and ``start_verified`` lists (a store written
    before ``start_success`` existed gives NaN for that share)."""

    def listed(v):
        return list(v) if isinstance(v, (list, tuple, np.ndarray)) else []

    labels, conv, ok = listed(labels), listed(start_success), listed(start_verified)
    picks = [i for i, lb in enumerate(labels) if str(lb).startswith("random-")]
    if not picks or len(ok) != len(labels):
        return math.nan, math.nan, 0
    success = float(np.mean([conv[i] for i in picks])) if len(conv) == len(labels) else math.nan
    return success, float(np.mean([ok[i] for i in picks])), len(picks)
