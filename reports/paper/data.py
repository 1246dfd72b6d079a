"""The analyses the paper report's claims and figures share: bounds, windows, variants, joint ranges, series.

Each reads the study's rows (:class:`.study.Study`) and trajectories and gives the
numbers the claims judge and the figures draw; the verdicts' names and the tolerances
of the claims' rules are here too (each stated in the claims table).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import pandas as pd

import hopmodel
from studies.records import flag, is_true

from .readings import Reading
from .study import Study, converged_unverified, group_rows, num, p0_value
from .text import sig_digits, state_text, umax_text

__all__ = [
    "fit_line",
    "bound_summary",
    "window_summary",
    "window_text",
    "finest_variant",
    "ANGLE_NAMES",
    "angles_deg",
    "angle_ranges",
    "turning_points",
    "saturated_nodes",
    "winding_text",
    "straight_path_balance",
    "series_by",
    "seed_infeasibility",
    "fig5_points",
    "fig6_series",
    "p0_window",
    "fig8_rows",
]

REPRODUCED = "reproduced"
NOT_REPRODUCED = "not reproduced"
NOT_COMPARABLE = "not comparable"
NOT_EVALUATED = "not evaluated"

#: The paper's Fig. 3 numbers (deg), in its own, unstated, angle convention.
PAPER_ANKLE_DEG = (48.0, 205.0)
PAPER_BODY_DEG = (-16.0, 5.0)
#: Tolerances of the verdicts (each stated in the claims table).
BODY_TOL_DEG = 3.0
WIDTH_TOL = 0.10
SATURATION_TOL = 1e-3
SATURATION_NODES = 2
STRIKE_WINDOW_S = 0.02
STRIKE_DEPTH_M = 1e-6
LINEAR_R2 = 0.9
SHARP_RATIO = 3.0
T_SPLIT_S = 0.5
SHORTEST_PAPER_T_S = 0.1
#: Turns of a curve smaller than this (deg) are not counted as turning points.
TURN_TOL_DEG = 1.0


def fit_line(x: Iterable, y: Iterable) -> tuple[float, float, float]:
    """Least-squares line ``y = a + b x``: (b, a, R²)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    b, a = np.polyfit(x, y, 1)
    ss = ((y - y.mean()) ** 2).sum()
    r2 = 1.0 - ((y - (a + b * x)) ** 2).sum() / ss if ss > 0 else 1.0
    return b, a, r2


def bound_summary(st: Study, rd: Reading | None = None) -> dict | None:
    """The minimum control bound of the seed over its confirming (verified) rows."""
    rows = group_rows(st, "seed-bound", rd)
    if rows.empty:
        return None
    ok = rows[flag(rows["verified"]) & rows["u_max_min"].notna()]
    s = ok["u_max_min"].astype(float) if not ok.empty else pd.Series(dtype=float)
    return {
        "rows": rows,
        "n": len(ok),
        "n_rows": len(rows),
        "min": s.min() if len(s) else math.nan,
        "max": s.max() if len(s) else math.nan,
        "spread_rel": (s.max() - s.min()) / s.min() if len(s) else math.nan,
        "bracketed": int(flag(ok["bound_bracketed"]).sum()),
        "methods": sorted(set(ok["method"])) if len(ok) else [],
    }


def window_summary(rows: pd.DataFrame) -> dict | None:
    """Flight-time window over the feasible rows of a window group (times in s)."""
    if rows.empty:
        return None
    ok = rows[flag(rows["feasible"]) & flag(rows["verified"])]
    tmin = ok["T_min"].dropna()
    tmax = ok["T_max"].dropna()
    capped = flag(ok["T_max_capped"])
    cap = ok["window_T_cap"].max() if len(ok) else math.nan
    return {
        "rows": rows,
        "n": len(ok),
        "n_rows": len(rows),
        "T_min_lo": tmin.min() if len(tmin) else math.nan,
        "T_min_hi": tmin.max() if len(tmin) else math.nan,
        "T_min_spread_rel": (tmin.max() - tmin.min()) / tmin.min() if len(tmin) else math.nan,
        "all_capped": bool(len(ok)) and bool(capped.all()),
        "cap": cap,
        "T_max_lo": tmax.min() if len(tmax) else math.nan,
        "methods": sorted(set(ok["method"])) if len(ok) else [],
    }


def window_text(w: dict) -> str:
    """One line on a :func:`window_summary`."""
    u = umax_text(w["rows"]["u_max"].iloc[0])
    if w["n"] == 0:
        return f"no feasible flight time found at {u}"
    tmax = f"≥ {sig_digits(w['cap'])} s (cap)" if w["all_capped"] else f"{sig_digits(w['T_max_lo'])} s"
    return (
        f"window at {u}: T from {sig_digits(w['T_min_lo'])} s (spread {sig_digits(100 * w['T_min_spread_rel'], 2)} % "
        f"over {w['n']} rows) to {tmax}"
    )


def finest_variant(st: Study, gid: str, rd: Reading | None = None) -> tuple[pd.Series, dict, hopmodel.Scenario] | None:
    """The finest verified lgl row of a variant group (else the finest verified row of any
    method), under reading ``rd`` when given (:meth:`Study.reading_group`): (row,
    trajectory, scenario) or None."""
    rows = st.group(gid) if rd is None else st.reading_group(gid, rd)
    if rows.empty:
        return None
    ok = rows[flag(rows["verified"])].copy()
    if ok.empty:
        return None
    ok["_nodes"] = ok["nodes"].fillna(0) if "nodes" in ok else 0
    ok["_lgl"] = ok["method"] == "lgl"
    row = ok.sort_values(["_lgl", "_nodes"], ascending=False).iloc[0]
    traj = st.trajectory(row["case"])
    if traj is None:
        return None
    return row, traj, st.scenario(row["case"])


ANGLE_NAMES = {False: ("body th1", "hip th12", "ankle th23"), True: ("body th1", "leg th2", "foot th3")}


def angles_deg(traj: dict, absolute: bool = False) -> np.ndarray:
    """The dense path's three curves in degrees: th1, th12, th23 (model.md), or with
    ``absolute`` the link angles th1, th2 = th1 - th12, th3 = th2 - th23."""
    x = np.degrees(np.asarray(traj["x_dense"], dtype=float))
    if absolute:
        th2 = x[:, 0] - x[:, 1]
        x = np.column_stack([x[:, 0], th2, th2 - x[:, 2]])
    return x


def angle_ranges(traj: dict, absolute: bool = False) -> dict:
    """Per curve (``ANGLE_NAMES``; model.md's joints, or the absolute link angles): min, max
    and width in degrees over the dense path, in the order body, second, third."""
    x = angles_deg(traj, absolute)
    return {n: (x[:, i].min(), x[:, i].max(), np.ptp(x[:, i])) for i, n in enumerate(ANGLE_NAMES[absolute])}


def turning_points(y: Iterable, tol: float = TURN_TOL_DEG) -> list[tuple[int, str]]:
    """Interior turning points of a curve, ignoring reversals smaller than ``tol`` (a zigzag
    filter): (index, "max" or "min") each, in order."""
    y = np.asarray(y, dtype=float)
    out, lo, hi, ext, direction = [], 0, 0, 0, 0
    for i in range(1, len(y)):
        if direction == 0:
            lo, hi = (i if y[i] < y[lo] else lo), (i if y[i] > y[hi] else hi)
            if y[i] - y[lo] > tol:
                out += [(lo, "min")] if lo > 0 else []
                direction, ext = 1, i
            elif y[hi] - y[i] > tol:
                out += [(hi, "max")] if hi > 0 else []
                direction, ext = -1, i
        elif direction * (y[i] - y[ext]) > 0:
            ext = i
        elif direction * (y[ext] - y[i]) > tol:
            out.append((ext, "max" if direction > 0 else "min"))
            direction, ext = -direction, i
    return out


def saturated_nodes(traj: dict, u_max: float) -> list[int]:
    """Nodes at which each control is at its bound (within SATURATION_TOL, relative)."""
    u = np.abs(np.asarray(traj["u"], dtype=float))
    return [int((u[:, i] >= (1 - SATURATION_TOL) * u_max).sum()) for i in range(u.shape[1])]


def winding_text(st: Study) -> str:
    """Evidence of joint winding: the hip turns of the seed's longest verified flight, as
    a clause to append ("" when the store shows no full turn)."""
    for _, r in st.group("seed-window").iterrows():
        if is_true(r.get("max_verified")) or is_true(r.get("window_cap_verified")):
            traj = st.trajectory(r["case"])
            if traj is not None and "max_x_dense" in traj:
                turns = float(np.ptp(np.asarray(traj["max_x_dense"])[:, 1]) / (2 * np.pi))
                if turns >= 1:
                    return (
                        f"; the seed's longest verified flight (T = {float(traj['max_t_dense'][-1]):g} s) "
                        f"turns the hip {turns:.1f} times"
                    )
    return ""


def straight_path_balance(sc: hopmodel.Scenario) -> tuple[float, float]:
    """Body rotation (deg) of the straight joint path from x0 to xT at P0 = 0, and the
    ``P0 T`` (kg m^2) whose drift cancels it along that path (closed form, from D(x)).

    On ``th12, th23`` linear in time, ``d th1 = (P0 dt - D2 d th12 - D3 d th23) / D1``,
    so the drift over the flight is ``P0 T mean(1/D1)``.
    """
    s = np.linspace(0.0, 1.0, 2001)
    x = sc.x0 + np.outer(s, sc.xT - sc.x0)
    D1, D2, D3 = hopmodel.Delta(x, sc.params)
    step = sc.xT - sc.x0
    reaction = float(np.trapezoid(-(D2 * step[1] + D3 * step[2]) / D1, s))
    return math.degrees(reaction), -reaction / float(np.trapezoid(1.0 / D1, s))


def series_by(rows: pd.DataFrame, key: str, by: list[str]) -> list[tuple[tuple, pd.DataFrame]]:
    """Rows split by ``by`` values, each sorted along ``key``, with the states: ``_state`` the
    text (:func:`.text.state_text`), ``_converged`` whether it converged without verifying."""
    out = []
    if rows.empty:
        return out
    for vals, g in rows.groupby(by, sort=True):
        g = g.copy()
        g["_x"] = g[key].map(p0_value if key == "P0" else num)
        g = g.sort_values("_x")
        g["_state"] = [state_text(r) for _, r in g.iterrows()]
        g["_converged"] = [converged_unverified(r) for _, r in g.iterrows()]
        out.append((vals if isinstance(vals, tuple) else (vals,), g))
    return out


def seed_infeasibility(st: Study, rd: Reading | None = None) -> list[str]:
    """Evidence that the seed as stated is infeasible (under reading ``rd`` when given): the
    minimum bound above its u_max, the shortest feasible flight at its u_max longer than its
    T (empty when neither)."""
    bound, window = bound_summary(st, rd), window_summary(group_rows(st, "seed-window", rd))
    evidence = []
    if bound is not None and bound["n"]:
        u, T = num(bound["rows"]["u_max"].iloc[0]), num(bound["rows"]["T"].iloc[0])
        if bound["min"] > u:
            evidence.append(
                f"the smallest common bound on the joint rates that reaches xT in {T:g} s is "
                f"{sig_digits(bound['min'], 5)} rad/s, above the stated {u:g} rad/s"
            )
    if window is not None and window["n"]:
        u, T = num(window["rows"]["u_max"].iloc[0]), num(window["rows"]["T"].iloc[0])
        if window["T_min_lo"] > T:
            evidence.append(
                f"at {u:g} rad/s the shortest feasible flight is {sig_digits(window['T_min_lo'])} s, "
                f"longer than {T:g} s"
            )
    return evidence


def fig6_series(st: Study) -> list[tuple[tuple, pd.DataFrame]]:
    """The fig6 rows as series by flight time and bound (:func:`series_by` along P0)."""
    rows = st.group("fig6")
    return series_by(rows, "P0", ["T", "u_max"]) if not rows.empty else []


def p0_window(st: Study) -> pd.Series | None:
    """The fig5 row at P0 = 0 (at the fig5 group's bound), or None."""
    rows = st.group("fig5")
    if rows.empty:
        return None
    z = rows[rows["P0"].map(p0_value) == 0.0]
    return z.iloc[0] if len(z) else None


def fig8_rows(st: Study) -> pd.DataFrame:
    """The fig8 rows with ``_T`` (s) and ``_clear`` (toe clearance), without the clearance first, by T."""
    rows = st.group("fig8")
    if rows.empty:
        return rows
    rows = rows.copy()
    rows["_T"] = rows["T"].map(num)
    rows["_clear"] = flag(rows["toe_clearance"])
    return rows.sort_values(["_clear", "_T"]).reset_index(drop=True)


def fig5_points(st: Study, rd: Reading | None = None) -> pd.DataFrame | None:
    """The fig5 rows sorted by ``_P0``, the paper's P0 under reading ``rd`` (the model's without)."""
    rows = st.group("fig5")
    if rows.empty:
        return None
    rows = rows.copy()
    sign = rd.P0_sign if rd is not None else 1.0
    rows["_P0"] = rows["P0"].map(lambda p: p0_value(sign * num(p)))
    rows["_ok"] = flag(rows["feasible"]) & flag(rows["verified"])
    rows["_capped"] = flag(rows["T_max_capped"])
    return rows.sort_values("_P0")
