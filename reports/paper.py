"""The paper report: every checkable claim of Ni & Meng's Sections 4 and 5 against a stored study.

The report reads the study's stored rows (:attr:`studies.StudyResult.table`) and
trajectories (:meth:`studies.StudyResult.trajectory`) only; it never solves. A row
counts as solved only when it verified (independent re-integration); a row that
converged without verifying is shown, marked, and counted as not solved. Any
group of ``studies/paper.toml`` may be missing from the study (a small test
study has a few): its section says so and its claims are "not evaluated".

Angles follow ``docs/model.md`` (absolute body angle ``th1``, relative hip
``th12 = th1 - th2`` and ankle ``th23 = th2 - th3``, counter-clockwise from +x),
shown in degrees.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd

import hopmodel

from .document import Figure, Section, table_html
from .figures import STYLE, joint_angle_axes, joint_rate_axes, posture_animation, stick_figure_axes

# pyplot after .figures, which selects the file-only backend first.
import matplotlib.pyplot as plt  # noqa: E402,I001
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import FuncFormatter  # noqa: E402

__all__ = ["sections"]

REPRODUCED = "reproduced"
NOT_REPRODUCED = "not reproduced"
NOT_COMPARABLE = "not comparable under the stated model"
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
VY0_TOL = 1e-3
SHORTEST_PAPER_T_S = 0.1
#: A sweep's P0 = 0 arrives as a rounding residue of linspace (1e-17).
P0_ZERO = 1e-9

#: Groups of the nearest feasible variants and the paper scenario each solves.
VARIANTS = (("variants", "seed-umax15"), ("variants-T1", "seed-T1"))
_FAILED_COLOUR = "tab:red"


# --------------------------------------------------------------------------- data access


class _Study:
    """The study's rows by group and its trajectories, never failing on a missing group,
    column or trajectory."""

    def __init__(self, result):
        self.result = result
        self.table = result.table
        self.cases = {c.case_id: c for g in result.study.groups for c in g.cases}

    def group(self, gid: str) -> pd.DataFrame:
        t = self.table
        if t.empty or "group" not in t:
            return t.iloc[0:0]
        return t[t["group"] == gid].reset_index(drop=True)

    def trajectory(self, case_id: str):
        try:
            return self.result.trajectory(case_id)
        except KeyError:
            return None

    def scenario(self, case_id: str) -> hopmodel.Scenario:
        return hopmodel.Scenario.from_dict(self.cases[case_id].scenario)


def _col(df: pd.DataFrame, name: str, default=np.nan) -> pd.Series:
    return df[name] if name in df else pd.Series(default, index=df.index, dtype=object)


def _true(v) -> bool:
    """A stored flag: missing (None, NaN) is False; bool(nan) alone would be True."""
    return v is not None and not (isinstance(v, float) and math.isnan(v)) and bool(v)


def _flag(df: pd.DataFrame, name: str) -> pd.Series:
    """A boolean column with missing values (and missing columns) as False."""
    if name not in df:
        return pd.Series(False, index=df.index)
    return df[name].map(_true).astype(bool)


def _num(v) -> float:
    try:
        v = float(v)
    except (TypeError, ValueError):
        return math.nan
    return v


def _options(row) -> dict:
    try:
        return json.loads(row.get("options") or "{}")
    except (TypeError, ValueError):
        return {}


def _mesh(row, prefix: str = "") -> str:
    """``nodes x segments`` of a row: the analyses store the mesh they used as columns."""
    opts = _options(row)
    nodes, segs = _num(row.get(f"{prefix}nodes")), _num(row.get(f"{prefix}segments"))
    if not prefix or math.isnan(nodes):
        nodes, segs = _num(opts.get("nodes")), _num(opts.get("segments"))
    text = f"{nodes:g} nodes" if not math.isnan(nodes) else "default mesh"
    return text + (f" x {segs:g} segments" if not math.isnan(segs) else "")


def _p0(v) -> float:
    v = _num(v)
    return 0.0 if abs(v) < P0_ZERO else v


def _g(v, digits: int = 4) -> str:
    v = _num(v)
    return "–" if math.isnan(v) else f"{v:.{digits}g}"


def _umax_text(u) -> str:
    u = _num(u)
    return "unbounded" if math.isinf(u) else f"{u:g} rad/s"


def _state(row) -> str:
    """verified / converged, not verified / the failure, as the tables and figures show it."""
    if _true(row.get("verified")):
        return "verified"
    if row.get("kind") == "solve" and _true(row.get("success")):
        return "converged, NOT verified"
    return str(row.get("status") or "failed")


def _row_class(row) -> str:
    return "" if _state(row) == "verified" else ("warn" if _state(row).startswith("converged") else "failed")


def _cap_text(T_max, capped, cap) -> str:
    if _true(capped):
        return f"≥ {_g(cap if not math.isnan(_num(cap)) else T_max)} s (cap)"
    return f"{_g(T_max)} s" if not math.isnan(_num(T_max)) else "none"


def _missing(gid: str, what: str) -> str:
    return f"Group {gid} ({what}) is not in this study, so nothing is shown here."


def _runs(grid, chosen) -> str:
    """``chosen`` values of a sorted sweep ``grid`` as runs of neighbours: "-0.1 to -0.02, 0.16 to 0.2"."""
    grid = sorted(set(float(g) for g in grid))
    chosen = {float(c) for c in chosen}
    runs, cur = [], []
    for g in grid:
        if g in chosen:
            cur.append(g)
        elif cur:
            runs.append(cur)
            cur = []
    if cur:
        runs.append(cur)
    return ", ".join(f"{r[0]:g}" if len(r) == 1 else f"{r[0]:g} to {r[-1]:g}" for r in runs)


def _fit_line(x, y):
    """Least-squares line ``y = a + b x``: (b, a, R²)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    b, a = np.polyfit(x, y, 1)
    ss = ((y - y.mean()) ** 2).sum()
    r2 = 1.0 - ((y - (a + b * x)) ** 2).sum() / ss if ss > 0 else 1.0
    return b, a, r2


def _plain_log(axis) -> None:
    """Log-axis tick labels as plain numbers (0.5, 2, 10), minor ones too when a decade is not spanned."""
    fmt = FuncFormatter(lambda v, _: f"{v:g}")
    axis.set_major_formatter(fmt)
    lo, hi = axis.get_view_interval()
    if hi / max(lo, 1e-300) < 20:
        axis.set_minor_formatter(fmt)


def _save(fig, path: Path, legend=None, bottom: float = 0.0) -> Path:
    """Write and close ``fig``; ``legend`` handles go in a strip of height ``bottom``
    (figure fraction) below the panels, added after the layout so it does not squeeze them."""
    fig.tight_layout(rect=(0, bottom, 1, 1))
    if legend:
        fig.legend(handles=legend, loc="lower center", ncol=3, bbox_to_anchor=(0.5, 0.0))
    fig.savefig(path)
    plt.close(fig)
    return path


# --------------------------------------------------------------------------- analyses


def _bound_summary(st: _Study) -> dict | None:
    """The minimum control bound of the seed over its confirming (verified) rows."""
    rows = st.group("seed-bound")
    if rows.empty:
        return None
    ok = rows[_flag(rows, "verified") & _col(rows, "u_max_min").map(_num).notna()]
    s = ok["u_max_min"].astype(float) if not ok.empty else pd.Series(dtype=float)
    return {"rows": rows, "n": len(ok), "n_rows": len(rows),
            "min": s.min() if len(s) else math.nan, "max": s.max() if len(s) else math.nan,
            "spread_rel": (s.max() - s.min()) / s.min() if len(s) else math.nan,
            "bracketed": int(_flag(ok, "bound_bracketed").sum()),
            "methods": sorted(set(ok["method"])) if len(ok) else []}


def _window_summary(rows: pd.DataFrame) -> dict | None:
    """Flight-time window over the feasible rows of a window group (times in s)."""
    if rows.empty:
        return None
    ok = rows[_flag(rows, "feasible") & _flag(rows, "verified")]
    tmin = _col(ok, "T_min").map(_num).dropna()
    tmax = _col(ok, "T_max").map(_num).dropna()
    capped = _flag(ok, "T_max_capped")
    cap = _col(ok, "window_T_cap").map(_num).max() if len(ok) else math.nan
    return {"rows": rows, "n": len(ok), "n_rows": len(rows),
            "T_min_lo": tmin.min() if len(tmin) else math.nan, "T_min_hi": tmin.max() if len(tmin) else math.nan,
            "T_min_spread_rel": (tmin.max() - tmin.min()) / tmin.min() if len(tmin) else math.nan,
            "all_capped": bool(len(ok)) and bool(capped.all()), "cap": cap,
            "T_max_lo": tmax.min() if len(tmax) else math.nan,
            "methods": sorted(set(ok["method"])) if len(ok) else []}


def _window_text(w: dict) -> str:
    """One line on a :func:`_window_summary`."""
    u = _umax_text(w["rows"]["u_max"].iloc[0])
    if w["n"] == 0:
        return f"no feasible flight time found at {u}"
    tmax = f"≥ {_g(w['cap'])} s (cap)" if w["all_capped"] else f"{_g(w['T_max_lo'])} s"
    return (f"window at {u}: T from {_g(w['T_min_lo'])} s (spread {_g(100 * w['T_min_spread_rel'], 2)} % "
            f"over {w['n']} rows) to {tmax}")


def _variant(st: _Study, gid: str):
    """The finest verified lgl row of a variant group (else the finest verified row of any
    method): (row, trajectory, scenario) or None."""
    rows = st.group(gid)
    if rows.empty:
        return None
    ok = rows[_flag(rows, "verified")].copy()
    if ok.empty:
        return None
    ok["_nodes"] = [_num(_options(r).get("nodes", 0)) for _, r in ok.iterrows()]
    ok["_lgl"] = ok["method"] == "lgl"
    row = ok.sort_values(["_lgl", "_nodes"], ascending=False).iloc[0]
    traj = st.trajectory(row["case"])
    if traj is None:
        return None
    return row, traj, st.scenario(row["case"])


def _ranges(traj) -> dict:
    """Per joint: min, max and width in degrees over the dense path."""
    x = np.degrees(np.asarray(traj["x_dense"], dtype=float))
    names = ("body", "hip", "ankle")
    return {n: (x[:, i].min(), x[:, i].max(), np.ptp(x[:, i])) for i, n in enumerate(names)}


def _saturation(traj, u_max: float) -> list[int]:
    """Nodes at which each control is at its bound (within SATURATION_TOL, relative)."""
    u = np.abs(np.asarray(traj["u"], dtype=float))
    return [int((u[:, i] >= (1 - SATURATION_TOL) * u_max).sum()) for i in range(u.shape[1])]


def _winding(st: _Study) -> str:
    """Evidence of joint winding: the hip turns of the seed's longest verified flight, as
    a clause to append ("" when the store shows no full turn)."""
    for _, r in st.group("seed-window").iterrows():
        if _true(r.get("max_verified")) or _true(r.get("window_cap_verified")):
            traj = st.trajectory(r["case"])
            if traj is not None and "max_x_dense" in traj:
                turns = float(np.ptp(np.asarray(traj["max_x_dense"])[:, 1]) / (2 * np.pi))
                if turns >= 1:
                    return (f"; the seed's longest verified flight (T = {float(traj['max_t_dense'][-1]):g} s) "
                            f"turns the hip {turns:.1f} times")
    return ""


def _straight_path_balance(sc: hopmodel.Scenario) -> tuple[float, float]:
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


def _series(rows: pd.DataFrame, key: str, by: list[str]):
    """Rows split by ``by`` values, each sorted along ``key``, with the states."""
    out = []
    if rows.empty:
        return out
    for vals, g in rows.groupby(by, sort=True):
        g = g.copy()
        g["_x"] = g[key].map(_p0 if key == "P0" else _num)
        g = g.sort_values("_x")
        g["_state"] = [_state(r) for _, r in g.iterrows()]
        out.append((vals if isinstance(vals, tuple) else (vals,), g))
    return out


# --------------------------------------------------------------------------- sections


def _feasibility_section(st: _Study) -> Section:
    sec = Section("feasibility", "Feasibility of the seed")
    seed, bound, window = st.group("seed"), _bound_summary(st), _window_summary(st.group("seed-window"))
    if seed.empty:
        sec.paragraphs.append(_missing("seed", "the seed solved as stated"))
    else:
        T, u = _num(seed["T"].iloc[0]), _num(seed["u_max"].iloc[0])
        n_ok = int(_flag(seed, "verified").sum())
        sec.paragraphs.append(
            f"The seed as stated (x0 = [-5, -25, -18] deg, xT = [-5, -125, -35] deg, T = {T:g} s, "
            f"P0 = {_p0(seed['P0'].iloc[0]):g} kg m^2/s, u_max = {_umax_text(u)}) was solved by "
            f"{len(seed)} method(s); {n_ok} verified.")
        df = pd.DataFrame({
            "case": seed["case"], "method": seed["method"], "mesh": [_mesh(r) for _, r in seed.iterrows()],
            "solver status": seed["status"], "state": [_state(r) for _, r in seed.iterrows()],
            "terminal error (rad)": _col(seed, "terminal_error").map(_num),
            "J (rad^2/s), verified only": [_num(r["cost"]) if _true(r["verified"]) else math.nan
                                           for _, r in seed.iterrows()],
            "verification": _col(seed, "verification_message", "")})
        sec.tables.append(table_html(df, caption="The seed solved as stated", table_id="tab-seed",
                                     row_classes=[_row_class(r) for _, r in seed.iterrows()]))
    if bound is None:
        sec.paragraphs.append(_missing("seed-bound", "minimum control bound"))
    else:
        rows = bound["rows"]
        df = pd.DataFrame({
            "case": rows["case"], "method": rows["method"],
            "mesh": [_mesh(r, "bound_") for _, r in rows.iterrows()],
            "minimum bound s* (rad/s)": _col(rows, "u_max_min").map(_num),
            "state": [_state(r) for _, r in rows.iterrows()],
            "bracketed": ["yes" if b else "no" for b in _flag(rows, "bound_bracketed")],
            "at s*(1+margin)": [_state({"verified": r.get("bound_above_verified"), "kind": "solve",
                                        "success": r.get("bound_above_success"),
                                        "status": r.get("bound_above_status")}) for _, r in rows.iterrows()],
            "at s*(1-margin)": _col(rows, "bound_below_status", ""),
            "margin": _col(rows, "bound_margin").map(_num)})
        sec.tables.append(table_html(df, caption="Minimum common bound on both joint rates at T = "
                                     f"{_num(rows['T'].iloc[0]):g} s",
                                     table_id="tab-seed-bound",
                                     row_classes=[_row_class(r) for _, r in rows.iterrows()]))
        if bound["n"]:
            sec.paragraphs.append(
                f"Minimum control bound: s* = {_g(bound['min'], 6)} to {_g(bound['max'], 6)} rad/s over "
                f"{bound['n']} confirming rows ({', '.join(bound['methods'])}); spread (max - min) / min = "
                f"{_g(100 * bound['spread_rel'], 2)} %. Bracketed (feasible at s*(1 + margin), infeasible at "
                f"s*(1 - margin)) on {bound['bracketed']} of {bound['n']}. IPOPT's infeasibility below s* is "
                f"local evidence, not a proof; the agreement of methods and meshes is the evidence.")
        else:
            sec.paragraphs.append("No minimum-bound row verified, so no bound is quoted.")
    if window is None:
        sec.paragraphs.append(_missing("seed-window", "flight-time window"))
    else:
        rows = window["rows"]
        df = pd.DataFrame({
            "case": rows["case"], "method": rows["method"],
            "mesh": [_mesh(r, "window_") for _, r in rows.iterrows()],
            "T_min (s)": _col(rows, "T_min").map(_num),
            "T_max": [_cap_text(r.get("T_max"), r.get("T_max_capped"), r.get("window_T_cap"))
                      for _, r in rows.iterrows()],
            "state": [_state(r) for _, r in rows.iterrows()],
            "min-time solve": _col(rows, "window_min_status", ""),
            "max-time solve": _col(rows, "window_max_status", ""),
            "solve at the cap": _col(rows, "window_cap_status", "")})
        sec.tables.append(table_html(df, caption="Feasible flight-time window at the seed's u_max",
                                     table_id="tab-seed-window",
                                     row_classes=[_row_class(r) for _, r in rows.iterrows()]))
        sec.paragraphs.append(f"Flight-time window: {_window_text(window)}. A capped T_max means the longest "
                              f"flight reached the search cap; it is at least that long.")
    sec.paragraphs.append(_seed_verdict_text(st, seed))
    _variants_table(st, sec)
    return sec


def _seed_infeasibility(st: _Study) -> list[str]:
    """Evidence that the seed as stated is infeasible: the minimum bound above its u_max,
    the shortest feasible flight at its u_max longer than its T (empty when neither)."""
    bound, window = _bound_summary(st), _window_summary(st.group("seed-window"))
    evidence = []
    if bound is not None and bound["n"]:
        u, T = _num(bound["rows"]["u_max"].iloc[0]), _num(bound["rows"]["T"].iloc[0])
        if bound["min"] > u:
            evidence.append(f"the smallest common bound on the joint rates that reaches xT in {T:g} s is "
                            f"{_g(bound['min'], 5)} rad/s, above the stated {u:g} rad/s")
    if window is not None and window["n"]:
        u, T = _num(window["rows"]["u_max"].iloc[0]), _num(window["rows"]["T"].iloc[0])
        if window["T_min_lo"] > T:
            evidence.append(f"at {u:g} rad/s the shortest feasible flight is {_g(window['T_min_lo'])} s, longer "
                            f"than {T:g} s")
    return evidence


def _seed_verdict_text(st: _Study, seed: pd.DataFrame) -> str:
    if not seed.empty and _flag(seed, "verified").any():
        return "At least one method verified a solution of the seed as stated."
    evidence = _seed_infeasibility(st)
    if evidence:
        return ("Under the stated model the paper's seed is infeasible: no method verifies it, "
                + "; ".join(evidence) + ". The nearest feasible variants follow.")
    return "No method verified the seed; this study holds no bound or window evidence that it is infeasible."


def _variants_table(st: _Study, sec: Section) -> None:
    frames, classes = [], []
    for gid, name in VARIANTS:
        rows = st.group(gid)
        if rows.empty:
            sec.paragraphs.append(_missing(gid, f"the variant {name}"))
            continue
        costs = _col(rows, "multistart_costs", None)
        verified_flags = _col(rows, "multistart_verified", None)
        starts = []
        for c, v in zip(costs, verified_flags):
            if not isinstance(c, (list, tuple)):
                starts.append("–")
                continue
            marks = v if isinstance(v, (list, tuple)) else [None] * len(c)
            starts.append(", ".join(_g(ci, 6) + ("" if m is None else (" (v)" if m else " (not verified)"))
                                    for ci, m in zip(c, marks)))
        frames.append(pd.DataFrame({
            "variant": name, "case": rows["case"], "method": rows["method"],
            "mesh": [_mesh(r) for _, r in rows.iterrows()], "T (s)": rows["T"].map(_num),
            "u_max (rad/s)": rows["u_max"].map(_num), "state": [_state(r) for _, r in rows.iterrows()],
            "J (rad^2/s)": [_num(r["cost"]) if _true(r["verified"]) else math.nan for _, r in rows.iterrows()],
            "distinct verified optima": _col(rows, "distinct_optima").map(_num),
            "multistart final costs": starts}))
        classes += [_row_class(r) for _, r in rows.iterrows()]
    if not frames:
        return
    table = pd.concat(frames, ignore_index=True)
    sec.tables.append(table_html(table, table_id="tab-variants", row_classes=classes,
                                 caption="Nearest feasible variants: the seed with u_max = 15 rad/s, and with T = 1 s"))
    if (table["multistart final costs"] != "–").any():
        sec.paragraphs.append(
            "Multistart: each variant row also solved from perturbed starts; the best verified solution is kept and "
            "the number of distinct verified optima (costs equal within 1e-5, relative) is counted. Final costs of "
            "the starts are listed (where the store records it, each marked verified (v) or not); a start ending at "
            "a higher cost that is not counted among the optima did not verify.")


def _variant_figure(st: _Study, gid: str, name: str, figdir: Path, sec: Section) -> None:
    chosen = _variant(st, gid)
    rows = st.group(gid)
    if rows.empty:
        sec.paragraphs.append(_missing(gid, f"the variant {name}"))
        return
    if chosen is None:
        sec.paragraphs.append(f"{name}: no row of group {gid} verified, so no trajectory is drawn as if solved.")
        return
    row, traj, sc = chosen
    T = float(traj["t_dense"][-1])
    r = _ranges(traj)
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(11, 4.6))
        gs = fig.add_gridspec(2, 2, width_ratios=[1.0, 1.25])
        ax_x, ax_s = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[:, 1])
        ax_u = fig.add_subplot(gs[1, 0], sharex=ax_x)
        ax_x.axhspan(*PAPER_BODY_DEG, color="tab:blue", alpha=0.12, label="paper: body -16 to 5 deg")
        joint_angle_axes(ax_x, traj["t_dense"], traj["x_dense"], traj["t"], traj["x"])
        ax_x.set_title("joint angles (Fig. 3 analogue)")
        joint_rate_axes(ax_u, traj["t_dense"], traj["u_dense"], sc.u_max, traj["t"], traj["u"])
        ax_u.set_title("joint rates = controls (Fig. 4 analogue)")
        stick_figure_axes(ax_s, sc, traj["t_dense"], traj["x_dense"], T)
        ax_s.set_title("posture over the flight (Fig. 2 analogue)")
        fig.suptitle(f"{name} ({row['case']}): T = {T:g} s, P0 = {_p0(row['P0']):g} kg m$^2$/s, "
                     f"u_max = {_umax_text(sc.u_max)}, J = {_num(row['cost']):.5g} rad$^2$/s, verified")
        path = _save(fig, figdir / f"fig-{name}.png")
    sec.figures.append(Figure(path, f"{name}: joint angles (deg; model.md convention), joint rates with the bounds "
                                    f"+-{_umax_text(sc.u_max)} (dashed), and postures every T/8 with the ballistic "
                                    f"centre-of-mass path, the toe path and the ground; from the stored {row['case']} "
                                    "solution (dots: nodes). Shaded: the paper's body range.", f"fig-{name}"))
    sat = _saturation(traj, sc.u_max) if math.isfinite(sc.u_max) else [0, 0]
    sec.paragraphs.append(
        f"{name}, from {row['case']} ({len(traj['t'])} nodes, J = {_num(row['cost']):.6g} rad^2/s): body "
        f"{r['body'][0]:.1f} to {r['body'][1]:.1f} deg (width {r['body'][2]:.1f}), hip {r['hip'][0]:.1f} to "
        f"{r['hip'][1]:.1f} deg (width {r['hip'][2]:.1f}), ankle {r['ankle'][0]:.1f} to {r['ankle'][1]:.1f} deg "
        f"(width {r['ankle'][2]:.1f}). Nodes at the bound: hip {sat[0]}, ankle {sat[1]} of {len(traj['t'])}. "
        f"Lowest toe height inside the flight {1000 * _num(row.get('toe_min_m')):.2f} mm.")
    gif = figdir / f"{name}.gif"
    posture_animation(sc, traj["t_dense"], traj["x_dense"], T, gif, frames=40, title=name)
    sec.links.append((f"Animation of the posture over the flight: {name} (GIF)", f"{figdir.name}/{gif.name}"))


def _posture_section(st: _Study, figdir: Path) -> Section:
    sec = Section("figures-2-4", "Figures 2-4: posture, joint angles and controls of the nearest feasible variants")
    sec.paragraphs.append(
        "The paper's seed has no feasible solution under the stated model (see the feasibility section), so "
        "Figures 2-4 are redrawn for the two nearest feasible variants from their stored dense trajectories "
        "(201 points; the finest verified lgl row of each group). Angles are model.md's: th1 the absolute body "
        "angle, th12 = th1 - th2 the hip, th23 = th2 - th3 the ankle, counter-clockwise from the forward "
        "horizontal; the paper does not state the convention of its Fig. 3.")
    for gid, name in VARIANTS:
        _variant_figure(st, gid, name, figdir, sec)
    return sec


def _fig5_section(st: _Study, figdir: Path) -> Section:
    sec = Section("figure-5", "Figure 5: feasible flight-time window against P0")
    rows = st.group("fig5")
    if rows.empty:
        sec.paragraphs.append(_missing("fig5", "flight-time window against P0"))
        return sec
    rows = rows.copy()
    rows["_P0"] = rows["P0"].map(_p0)
    # A case that raised has no window columns at all.
    rows["T_min"], rows["T_max"] = _col(rows, "T_min").map(_num), _col(rows, "T_max").map(_num)
    rows = rows.sort_values("_P0")
    ok = _flag(rows, "feasible") & _flag(rows, "verified")
    capped = _flag(rows, "T_max_capped")
    cap = _col(rows, "window_T_cap").map(_num).max()
    cap = 10.0 if math.isnan(cap) else cap
    u = _num(rows["u_max"].iloc[0])
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(8, 4.2))
        f = rows[ok]
        ax.fill_between(f["_P0"], f["T_min"].astype(float), f["T_max"].astype(float), color="tab:green",
                        alpha=0.12, label="feasible window (between the ends; not sampled)")
        ax.plot(f["_P0"], f["T_min"].astype(float), "o-", color="tab:blue", ms=4, label="T_min (shortest flight)")
        fu = f[~capped[ok]]
        ax.plot(fu["_P0"], fu["T_max"].astype(float), "s-", color="tab:orange", ms=4,
                label="T_max (longest flight)")
        fc = f[capped[ok]]
        if len(fc):
            ax.plot(fc["_P0"], [cap] * len(fc), "^", color="tab:orange", ms=9, mfc="white", mew=1.5,
                    label=f"T_max ≥ {cap:g} s (cap)")
            for p in fc["_P0"]:
                ax.annotate("", xy=(p, cap * 1.45), xytext=(p, cap), arrowprops=dict(arrowstyle="->",
                                                                                      color="tab:orange"))
            ax.text(fc["_P0"].mean(), cap * 1.6, "≥ cap", ha="center", va="bottom", color="tab:orange")
        e = rows[~ok]
        if len(e):
            ax.plot(e["_P0"], [0.03] * len(e), "x", color=_FAILED_COLOUR, ms=7, mew=1.5,
                    transform=ax.get_xaxis_transform(), clip_on=False, label="no feasible flight time")
        # The paper's seed flight time, for reading off whether it lies inside the window.
        ax.axhline(0.5, color="0.3", ls=":", lw=1)
        ax.text(rows["_P0"].min(), 0.5, "seed T = 0.5 s", va="bottom", ha="left", fontsize=8, color="0.3")
        ax.set_yscale("log")
        ax.set_ylim(top=cap * 3)
        _plain_log(ax.yaxis)
        ax.set_xlabel("P0 (kg m$^2$/s)")
        ax.set_ylabel("flight time T (s)")
        ax.set_title(f"Feasible flight times at u_max = {_umax_text(u)} (Fig. 5 analogue)")
        ax.legend(loc="upper right")
        path = _save(fig, figdir / "fig-5-window.png")
    sec.figures.append(Figure(path, "Shortest and longest feasible flight time against the take-off angular momentum "
                                    f"P0 at u_max = {_umax_text(u)} (log time axis). Triangles with arrows: the "
                                    f"longest flight reached the {cap:g} s search cap (at least that long). Red x on "
                                    "the axis: no feasible flight time found (infeasible).", "fig-5-window"))
    df = pd.DataFrame({"P0 (kg m^2/s)": rows["_P0"], "T_min (s)": _col(rows, "T_min").map(_num),
                       "T_max": [_cap_text(r.get("T_max"), r.get("T_max_capped"), r.get("window_T_cap"))
                                 for _, r in rows.iterrows()],
                       "window": ["feasible" if o else "empty" for o in ok],
                       "min-time solve": _col(rows, "window_min_status", ""),
                       "max-time solve": _col(rows, "window_max_status", "")})
    sec.tables.append(table_html(df, caption="Flight-time window per P0", table_id="tab-fig5",
                                 row_classes=["" if o else "failed" for o in ok]))
    sec.paragraphs.append(
        f"{int(ok.sum())} of {len(rows)} P0 values have a feasible flight; {int(capped[ok].sum())} of those reach "
        f"the {cap:g} s cap. The model has no joint-angle limits, so a long flight stays feasible by winding the "
        "joints (whole turns of the hip) whose geometric phase cancels the body's drift P0/D1; where that works "
        "the longest flight is unbounded and only the cap is reported.")
    return sec


def _series_style(u_max) -> dict:
    """Bounded series as large squares drawn first, unbounded as small circles on top, so
    coinciding points (an inactive bound) stay visible."""
    if math.isfinite(_num(u_max)):
        return {"colour": "tab:blue", "marker": "s", "ms": 6.5, "z": 2, "lane": 0.03}
    return {"colour": "tab:orange", "marker": "o", "ms": 3.5, "z": 3, "lane": 0.08}


def _cost_axes(ax, series, u_maxes):
    """J on a log axis: verified filled and joined, converged-unverified hollow, failed as
    x in a lane on the axis (one lane per series)."""
    for (_, g), u in zip(series, u_maxes):
        s = _series_style(u)
        v = g[g["_state"] == "verified"]
        c = g[g["_state"].str.startswith("converged")]
        f = g[(g["_state"] != "verified") & ~g["_state"].str.startswith("converged")]
        # Empty artists are skipped: an unclipped empty line still counts in the layout's bounding box.
        if len(v):
            ax.plot(v["_x"], v["cost"].astype(float), "-", marker=s["marker"], color=s["colour"], ms=s["ms"],
                    lw=1.2, zorder=s["z"])
        if len(c):
            ax.plot(c["_x"], c["cost"].astype(float), s["marker"], color=s["colour"], mfc="white", ms=s["ms"] + 1,
                    zorder=s["z"])
        if len(f):
            ax.plot(f["_x"], [s["lane"]] * len(f), "x", color=s["colour"], ms=6, mew=1.4, zorder=s["z"],
                    transform=ax.get_xaxis_transform(), clip_on=False)
    ax.set_yscale("log")
    _plain_log(ax.yaxis)
    ax.set_ylabel("J (rad$^2$/s)")


def _cost_legend(u_maxes, extra=()) -> list:
    """Legend handles: a line per series, and what the marker fills mean."""
    handles = []
    for u in sorted(set(u_maxes), key=_num):
        s = _series_style(u)
        handles.append(Line2D([], [], color=s["colour"], marker=s["marker"], ms=s["ms"],
                              label=f"u_max = {_umax_text(u)}"))
    handles += [Line2D([], [], ls="", marker="o", color="k", ms=5, label="filled: verified"),
                Line2D([], [], ls="", marker="o", color="k", mfc="white", ms=5,
                       label="hollow: converged, NOT verified"),
                Line2D([], [], ls="", marker="x", color="k", ms=6, mew=1.4, label="x on the axis: infeasible / failed"),
                *extra]
    return handles


def _fig6_series(st: _Study):
    rows = st.group("fig6")
    return _series(rows, "P0", ["T", "u_max"]) if not rows.empty else []


def _fig6_section(st: _Study, figdir: Path) -> Section:
    sec = Section("figure-6", "Figure 6: performance index J against P0")
    series = _fig6_series(st)
    if not series:
        sec.paragraphs.append(_missing("fig6", "J against P0"))
        return sec
    Ts = sorted({vals[0] for vals, _ in series})
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, len(Ts), figsize=(max(5.2 * len(Ts), 8), 4.6), squeeze=False)
        for ax, T in zip(axes[0], Ts):
            ss = [(v, g) for v, g in series if v[0] == T]
            _cost_axes(ax, ss, [v[1] for v, _ in ss])
            ax.set_xlabel("P0 (kg m$^2$/s)")
            ax.set_title(f"T = {T:g} s")
        fig.suptitle("J against the take-off angular momentum P0 (Fig. 6 analogue)")
        path = _save(fig, figdir / "fig-6-cost-P0.png", _cost_legend([v[1] for v, _ in series]), bottom=0.16)
    sec.figures.append(Figure(path, "Energy J against P0 for each flight time and control bound (log J axis). Filled "
                                    "markers joined by lines: verified solutions. Hollow: converged but not "
                                    "verified (not solutions). x on the axis: infeasible or failed.", "fig-6-cost-P0"))
    table, classes = [], []
    for vals, g in series:
        v = g[g["_state"] == "verified"]
        pos = v[v["_x"] >= -P0_ZERO]
        fit = _fit_line(pos["_x"], pos["cost"].astype(float)) if len(pos) >= 3 else (math.nan,) * 3
        best = v.loc[v["cost"].astype(float).idxmin()] if len(v) else None
        table.append({"T (s)": vals[0], "u_max": _umax_text(vals[1]), "cases": len(g), "verified": len(v),
                      "converged, not verified": int(g["_state"].str.startswith("converged").sum()),
                      "infeasible / failed": int(len(g) - len(v) - g["_state"].str.startswith("converged").sum()),
                      "min verified J (rad^2/s)": _num(best["cost"]) if best is not None else math.nan,
                      "at P0 (kg m^2/s)": best["_x"] if best is not None else math.nan,
                      "line slope on P0 ≥ 0 (rad^2 s^-1 per kg m^2/s)": fit[0], "R² of the line": fit[2]})
        classes.append("" if len(v) else "failed")
    sec.tables.append(table_html(pd.DataFrame(table), caption="J against P0: per series", table_id="tab-fig6",
                                 row_classes=classes))
    sec.paragraphs.append(
        "Only verified points count. The series are swept by continuation (each case started from its solved "
        "neighbour) without multistart, so a jump between neighbouring points can be a switch between local optima.")
    return sec


def _fig7_section(st: _Study, figdir: Path) -> Section:
    sec = Section("figure-7", "Figure 7: performance index J against the flight time at P0 = 0")
    rows = st.group("fig7")
    if rows.empty:
        sec.paragraphs.append(_missing("fig7", "J against T at P0 = 0"))
        return sec
    series = _series(rows, "T", ["u_max"])
    w = _p0_window(st)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(9, 5.0))
        _cost_axes(ax, series, [v[0] for v, _ in series])
        extra = [Line2D([], [], color="0.6", ls=":", lw=0.8, label=f"T = {T_SPLIT_S:g} s")]
        unb = [g for v, g in series if math.isinf(_num(v[0]))]
        if unb:
            v = unb[0][unb[0]["_state"] == "verified"]
            if len(v):
                c = float(np.median(v["cost"].astype(float) * v["_x"]))
                tt = np.geomspace(v["_x"].min(), v["_x"].max(), 50)
                extra += ax.plot(tt, c / tt, "--", color="0.3", lw=0.8, zorder=1,
                                 label=f"J = {c:.4g} rad$^2$ / T (time scaling)")
        if w is not None and not math.isnan(_num(w.get("T_min"))):
            ax.axvline(float(w["T_min"]), color="tab:blue", ls="--", lw=0.8)
            ax.text(float(w["T_min"]), 0.97, f" shortest feasible T at\n u_max = {_umax_text(w['u_max'])}: "
                    f"{_num(w['T_min']):.3g} s (Fig. 5)", va="top", fontsize=7, color="tab:blue",
                    transform=ax.get_xaxis_transform())
        ax.axvline(T_SPLIT_S, color="0.6", ls=":", lw=0.8)
        ax.set_xscale("log")
        _plain_log(ax.xaxis)
        ax.set_xlabel("flight time T (s)")
        ax.set_title("J against T at P0 = 0 (Fig. 7 analogue)")
        path = _save(fig, figdir / "fig-7-cost-T.png", _cost_legend([v[0] for v, _ in series], extra), bottom=0.18)
    sec.figures.append(Figure(path, "Energy J against the flight time at P0 = 0 (log-log). Filled: verified; hollow: "
                                    "converged, not verified; x on the axis: infeasible or failed. Dashed grey: "
                                    "J = c / T, the exact law of unbounded rates at P0 = 0 (the path in joint space is "
                                    "free of time, so a flight of any T is the same path re-timed).", "fig-7-cost-T"))
    df = pd.DataFrame({"T (s)": rows["T"].map(_num), "u_max": rows["u_max"].map(_umax_text),
                       "state": [_state(r) for _, r in rows.iterrows()],
                       "J (rad^2/s), verified only": [_num(r["cost"]) if _true(r["verified"]) else math.nan
                                                      for _, r in rows.iterrows()]})
    order = np.lexsort((df["T (s)"].to_numpy(), rows["u_max"].map(_num).to_numpy()))
    df = df.iloc[order].reset_index(drop=True)
    for vals, g in series:
        v = g[g["_state"] == "verified"]
        text = f"u_max = {_umax_text(vals[0])}: {len(v)} of {len(g)} flight times verified"
        if len(v):
            text += f", from T = {v['_x'].min():g} s"
            if math.isinf(_num(vals[0])):
                jt = v["cost"].astype(float) * v["_x"]
                text += (f"; J T = {jt.median():.5g} rad^2 on all of them "
                         f"(spread {100 * np.ptp(jt) / jt.median():.2g} %)"
                         ": with no bound and no drift, the optimal joint path is the same for every T and only its "
                         "timing changes")
        if w is not None and math.isfinite(_num(vals[0])) and not math.isnan(_num(w.get("T_min"))):
            text += (f"; the window of Fig. 5 at P0 = 0 starts at {_g(w['T_min'])} s, so shorter flights are "
                     "infeasible at this bound")
        sec.paragraphs.append(text + ".")
    sec.tables.append(table_html(df, caption="J against T at P0 = 0", table_id="tab-fig7",
                                 row_classes=[_row_class(rows.iloc[i]) for i in order]))
    return sec


def _p0_window(st: _Study):
    """The fig5 row at P0 = 0 (u_max = 6), or None."""
    rows = st.group("fig5")
    if rows.empty:
        return None
    z = rows[rows["P0"].map(_p0) == 0.0]
    return z.iloc[0] if len(z) else None


def _fig8_rows(st: _Study) -> pd.DataFrame:
    rows = st.group("fig8")
    if rows.empty:
        return rows
    rows = rows.copy()
    rows["_T"] = rows["T"].map(_num)
    rows["_clear"] = _flag(rows, "toe_clearance")
    return rows.sort_values(["_clear", "_T"]).reset_index(drop=True)


def _fig8_section(st: _Study, figdir: Path) -> Section:
    sec = Section("figures-8-9", "Figures 8-9: toe height for several flight times, and the posture at T = 0.1 s")
    rows = _fig8_rows(st)
    if rows.empty:
        sec.paragraphs.append(_missing("fig8", "toe height against time"))
        return sec
    Ts = sorted(rows["_T"].unique())
    colours = dict(zip(Ts, plt.cm.plasma(np.linspace(0.0, 0.85, len(Ts)))))
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, 3, figsize=(12, 4.0), gridspec_kw={"width_ratios": [1, 1, 0.8]})
        for ax, clear in zip(axes[:2], (False, True)):
            for _, r in rows[rows["_clear"] == clear].iterrows():
                _toe_curve(ax, st, r, colours[r["_T"]], 1.0)
            ax.set_title(("with" if clear else "without") + " the toe-clearance constraint h(t) ≥ 0")
            ax.set_xlabel("t (s)")
            ax.set_ylabel("toe height h (m)")
        for _, r in rows[~rows["_clear"]].iterrows():
            _toe_curve(axes[2], st, r, colours[r["_T"]], 1000.0)
        axes[2].set_xlim(0, 1.5 * STRIKE_WINDOW_S)
        top = max([_early_max(st, r, 1.5 * STRIKE_WINDOW_S) for _, r in rows[~rows["_clear"]].iterrows()] + [1e-3])
        axes[2].set_ylim(-0.1 * 1000 * top, 1.05 * 1000 * top)
        axes[2].axvspan(0, STRIKE_WINDOW_S, color="tab:red", alpha=0.06, label="first 0.02 s")
        axes[2].set_title("first 0.03 s, without the constraint")
        axes[2].set_xlabel("t (s)")
        axes[2].set_ylabel("toe height h (mm)")
        for ax in axes:
            ax.axhline(0.0, color="k", lw=1.2)
            ax.legend(loc="best", fontsize=7)
        fig.suptitle("Toe height over the flight at P0 = 0 (Fig. 8 analogue); ground h = 0")
        path = _save(fig, figdir / "fig-8-toe.png")
    sec.figures.append(Figure(path, "Toe height above the ground against time for each flight time, without and with "
                                    "the constraint h(t) ≥ 0, and the first 0.03 s enlarged. Dashed: converged but "
                                    "not verified; cases that failed have no curve and are named in the legend.",
                              "fig-8-toe"))
    table, classes = [], []
    base = {r["_T"]: r for _, r in rows[~rows["_clear"]].iterrows()}
    for _, r in rows.iterrows():
        b = base.get(r["_T"])
        extra = (_num(r["cost"]) - _num(b["cost"])
                 if r["_clear"] and b is not None and _true(r["verified"]) and _true(b["verified"]) else math.nan)
        table.append({"T (s)": r["_T"], "toe clearance": "yes" if r["_clear"] else "no", "state": _state(r),
                      "J (rad^2/s), verified only": _num(r["cost"]) if _true(r["verified"]) else math.nan,
                      "lowest toe height (mm)": 1000 * _num(r.get("toe_min_m")),
                      "penetration depth (mm)": 1000 * _num(r.get("penetration_depth_m")),
                      "penetration duration (s)": _num(r.get("penetration_duration_s")),
                      "extra J of the clearance (rad^2/s)": extra})
        classes.append(_row_class(r))
    extras = [e for e in (t["extra J of the clearance (rad^2/s)"] for t in table) if not math.isnan(e)]
    lows = rows[_flag(rows, "verified") & ~rows["_clear"]]
    if len(lows):
        sec.paragraphs.append(
            f"Without the constraint the lowest toe point inside the flight is "
            f"{1000 * _col(lows, 'toe_min_m').map(_num).min():.2f} mm "
            f"above the ground over the {len(lows)} verified flight times"
            + (f"; the constraint h(t) ≥ 0 is then inactive and changes J by at most {max(map(abs, extras)):.1g} "
               f"rad^2/s (solver tolerance) on {len(extras)} verified pairs" if extras else "") + ".")
    sec.tables.append(table_html(pd.DataFrame(table), caption="Ground penetration and the clearance's cost "
                                 "(lowest toe height inside the flight, from 2001 points)", table_id="tab-fig8",
                                 row_classes=classes))
    _fig9(st, rows, figdir, sec)
    return sec


def _early_max(st: _Study, r, t_end: float) -> float:
    """Highest toe point (m) before ``t_end`` of a case that has a curve, else 0."""
    traj = st.trajectory(r["case"]) if _state(r) in ("verified", "converged, NOT verified") else None
    if traj is None:
        return 0.0
    t = np.asarray(traj["t_dense"])
    return float(np.max(np.asarray(traj["toe_dense"])[t <= t_end]))


def _toe_curve(ax, st: _Study, r, colour, scale: float) -> None:
    """One case's toe height (``scale``: m to the axis unit); a failed case only in the legend."""
    state = _state(r)
    traj = st.trajectory(r["case"]) if state in ("verified", "converged, NOT verified") else None
    if traj is None:
        ax.plot([], [], "x", color=colour, label=f"T = {r['_T']:g} s: {state} (no curve)")
        return
    ls = "-" if state == "verified" else "--"
    ax.plot(traj["t_dense"], scale * np.asarray(traj["toe_dense"]), ls, color=colour, lw=1.3,
            label=f"T = {r['_T']:g} s" + ("" if state == "verified" else " (NOT verified)"))


def _fig9(st: _Study, rows: pd.DataFrame, figdir: Path, sec: Section) -> None:
    short = rows[np.isclose(rows["_T"], SHORTEST_PAPER_T_S)]
    drawn = [(r, st.trajectory(r["case"])) for _, r in short.iterrows() if _state(r) == "verified"]
    drawn = [(r, t) for r, t in drawn if t is not None]
    if not drawn:
        sec.paragraphs.append(f"No verified T = {SHORTEST_PAPER_T_S:g} s case in group fig8, so Fig. 9 is not "
                              "redrawn.")
        return
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, len(drawn), figsize=(5.5 * len(drawn), 4.0), squeeze=False)
        for ax, (r, traj) in zip(axes[0], drawn):
            sc = st.scenario(r["case"])
            stick_figure_axes(ax, sc, traj["t_dense"], traj["x_dense"], float(traj["t_dense"][-1]))
            ax.set_title(("with" if r["_clear"] else "without") + f" toe clearance: J = {_num(r['cost']):.5g} "
                         "rad$^2$/s, verified")
        fig.suptitle(f"Posture over the flight at T = {SHORTEST_PAPER_T_S:g} s, P0 = 0 (Fig. 9 analogue)")
        path = _save(fig, figdir / "fig-9-posture.png")
    sec.figures.append(Figure(path, f"Postures over the T = {SHORTEST_PAPER_T_S:g} s flight at P0 = 0 with "
                                    "unbounded rates, the ballistic centre-of-mass path, the toe path and the ground.",
                              "fig-9-posture"))


def _errata_section(st: _Study) -> Section:
    sec = Section("errata", "Errata")
    sec.paragraphs.append("The paper's misprints (docs/model.md), and what the code does instead.")
    misprints = [
        ("Eq. (4): drift of the body angle", "d th1/dt = (-P0 - D2 u1 - D3 u2) / D1",
         "d th1/dt = (+P0 - D2 u1 - D3 u2) / D1, which is what Eq. (3) with mu = P0 gives (hopmodel.dynamics)."),
        ("Eq. (15): LGL differentiation matrix", "misprinted corner entries D00, DNN",
         "D00 = -N(N+1)/4 and DNN = +N(N+1)/4 (methods.nodes, tested against the closed forms)."),
        ("Eq. (13), (21): basis functions and the sum", "basis formula misprinted; the state sum runs i = 0..3",
         "Lagrange basis on the N+1 LGL nodes, summed over i = 0..N."),
        ("Eq. (23): the NLP's controls", "counts three controls", "two controls, u1 = d th12/dt and u2 = d th23/dt."),
        ("Table 1 against the text", "l_S1 = l_1 = 0.11 m, so a_1 = 1, while the text says 0 < a_i < 1",
         "Table 1 is used as printed: the body's centroid lies 0.11 m from the hip, a_1 = 1."),
        ("Abstract and conclusion: the method's name", "'Gaussian pseudospectral'",
         "Section 3 describes the Legendre-Gauss-Lobatto (LGL) pseudospectral method; the code names it lgl and "
         "also has the Gauss (lg) and Radau (lgr) variants."),
    ]
    sec.tables.append(table_html(pd.DataFrame(misprints, columns=["where", "the paper", "the code"]),
                                 caption="Misprints in the paper", table_id="tab-errata"))
    sec.tables.append(table_html(pd.DataFrame(_findings(st), columns=["finding of this study", "evidence"]),
                                 caption="Findings that contradict the paper", table_id="tab-findings"))
    return sec


def _findings(st: _Study) -> list[tuple[str, str]]:
    """(finding, evidence) rows of this study that contradict the paper."""
    out = []
    evidence = _seed_infeasibility(st)
    seed = st.group("seed")
    if evidence and not (not seed.empty and _flag(seed, "verified").any()):
        bound = _bound_summary(st)
        spread = (f" (over {bound['n']} methods and meshes, spread {_g(100 * bound['spread_rel'], 2)} %)"
                  if bound and bound["n"] else "")
        out.append(("The paper's seed (T = 0.5 s, u_max = 6 rad/s) is infeasible under the stated model.",
                    "; ".join(evidence) + spread + "."))
    f5 = st.group("fig5")
    if not f5.empty and _flag(f5, "T_max_capped").any():
        capped = sorted(_p0(p) for p in f5[_flag(f5, "T_max_capped")]["P0"])
        out.append(("The longest flight is unbounded for small P0: the model has no joint limits, so the joints can "
                    "wind (whole turns) to cancel the body's drift.",
                    f"T_max reaches the cap for P0 = {_runs(f5['P0'].map(_p0), capped)} kg m^2/s" + _winding(st) + "."))
    p0w = _p0_window(st)
    if p0w is not None and _true(p0w.get("feasible")):
        out.append(("At P0 = 0 the flight time cannot be chosen arbitrarily with u_max = 6 rad/s.",
                    f"shortest feasible flight {_g(p0w['T_min'])} s at P0 = 0 (Fig. 5 group)."))
    minima = []
    for vals, g in _fig6_series(st):
        v = g[g["_state"] == "verified"]
        if len(v) >= 3:
            best = v.loc[v["cost"].astype(float).idxmin()]
            if abs(best["_x"]) > P0_ZERO:
                minima.append(f"T = {vals[0]:g} s, u_max = {_umax_text(vals[1])}: {_num(best['cost']):.4g} rad^2/s "
                              f"at P0 = {best['_x']:g} kg m^2/s")
    if minima:
        react, p0t = _straight_path_balance(st.scenario(_fig6_series(st)[0][1]["case"].iloc[0]))
        out.append(("J is neither monotone in P0 nor smallest at P0 = 0: a positive P0 lets the body's drift cancel "
                    "the rotation the joint swing causes.",
                    "verified minima: " + "; ".join(minima) + f". The straight joint path from x0 to xT turns the body "
                    f"by {react:.1f} deg at P0 = 0; a drift of P0 T = {p0t:.3g} kg m^2 cancels it."))
    strike = _strike(st)
    if strike is not None and strike["verdict"] == NOT_REPRODUCED:
        out.append(("The toe does not strike the ground at T = 0.1 s.", strike["value"]))
    for name, r in _variant_ranges(st):
        if r["hip"][2] > r["ankle"][2]:
            out.append((f"The hip, not the ankle, has the largest joint range ({name}).",
                        f"hip width {r['hip'][2]:.0f} deg, ankle {r['ankle'][2]:.0f} deg."))
    if not out:
        out.append(("none evaluated", "the groups that would show them are not in this study"))
    return out


# --------------------------------------------------------------------------- claims


def _claim(claim, value, verdict, rule, anchors, section):
    return {"claim": claim, "value": value, "verdict": verdict, "rule": rule, "anchors": anchors,
            "section": section}


def _variant_ranges(st: _Study):
    out = []
    for gid, name in VARIANTS:
        ch = _variant(st, gid)
        if ch is not None:
            out.append((name, _ranges(ch[1])))
    return out


def _claim_seed(st):
    seed, bound, window = st.group("seed"), _bound_summary(st), _window_summary(st.group("seed-window"))
    text = ("The seed (x0 = [-5, -25, -18] deg, xT = [-5, -125, -35] deg, T = 0.5 s, P0 = 0.02 kg m^2/s) reaches the "
            "goal within T with u_max = 6 rad/s (Sec. 4, Figs. 2-4).")
    rule = ("reproduced if a method's solution of the seed verifies (independent re-integration); not reproduced if "
            "none does (the minimum control bound and the window at 6 rad/s say by how much)")
    anchors = ["tab-seed", "tab-seed-bound", "tab-seed-window"]
    if seed.empty and bound is None and window is None:
        return _claim(text, "groups seed, seed-bound, seed-window not in this study", NOT_EVALUATED, rule, anchors,
                      "feasibility")
    parts = [f"{r['case']}: {_state(r)}" + (f" (terminal error {_g(r.get('terminal_error'), 3)} rad)"
                                           if _state(r) != "verified" else "") for _, r in seed.iterrows()]
    if bound is not None and bound["n"]:
        span = (f"{_g(bound['min'], 5)} rad/s" if bound["n"] == 1
                else f"{_g(bound['min'], 5)}-{_g(bound['max'], 5)} rad/s")
        parts.append(f"minimum bound {span} ({bound['n']} methods/meshes, spread {_g(100 * bound['spread_rel'], 2)} %, "
                     f"bracketed {bound['bracketed']}/{bound['n']})")
    if window is not None:
        parts.append(_window_text(window))
    if not seed.empty and _flag(seed, "verified").any():
        verdict = REPRODUCED
    elif seed.empty and not _seed_infeasibility(st):  # neither a solve of the seed nor evidence against it
        verdict = NOT_EVALUATED
    else:
        verdict = NOT_REPRODUCED
    return _claim(text, "; ".join(parts), verdict, rule, anchors, "feasibility")


def _claim_saturation(st):
    text = "When a control would exceed its limit it runs along the limit (Fig. 4)."
    rule = (f"on each variant with a bound, some control is within {SATURATION_TOL:g} (relative) of u_max at >= "
            f"{SATURATION_NODES} nodes (the seed itself is infeasible, so the variants stand in)")
    parts, ok = [], []
    for gid, name in VARIANTS:
        ch = _variant(st, gid)
        if ch is None:
            continue
        _, traj, sc = ch
        if not math.isfinite(sc.u_max):
            continue
        sat = _saturation(traj, sc.u_max)
        parts.append(f"{name}: hip {sat[0]}, ankle {sat[1]} of {len(traj['t'])} nodes at {sc.u_max:g} rad/s")
        ok.append(max(sat) >= SATURATION_NODES)
    anchors = [f"fig-{n}" for _, n in VARIANTS]
    if not ok:
        return _claim(text, "no verified variant in this study", NOT_EVALUATED, rule, anchors, "figures-2-4")
    return _claim(text, "; ".join(parts), REPRODUCED if all(ok) else NOT_REPRODUCED, rule, anchors, "figures-2-4")


def _claims_ranges(st):
    ranges = _variant_ranges(st)
    anchors = [f"fig-{n}" for _, n in VARIANTS]
    conv = " Angles in model.md's convention."
    lo, hi = PAPER_ANKLE_DEG
    width = hi - lo
    texts = ("The ankle joint's range is the largest of the three (Fig. 3).",
             f"The ankle ranges over about {lo:g} to {hi:g} deg, a width of {width:g} deg (Fig. 3).",
             "The foot's joint first rises, then falls (Fig. 3).",
             f"The body swings between about {PAPER_BODY_DEG[0]:g} and {PAPER_BODY_DEG[1]:g} deg (Fig. 3).")
    rules = ("ankle width > hip and body widths on every verified variant",
             f"width within ±{100 * WIDTH_TOL:g} % of {width:g} deg on every verified variant; the end values are not "
             "comparable: the paper's curve does not pass through its own boundary values th23 = -18 and -35 deg, so "
             "its convention differs",
             "the direction depends on the sign convention of the paper's ankle angle, which is not stated (its "
             "values do not match its own x0 and xT); only the shape (one turning point) is compared",
             f"min and max of th1 each within ±{BODY_TOL_DEG:g} deg of {PAPER_BODY_DEG[0]:g} and "
             f"{PAPER_BODY_DEG[1]:g} deg on every verified variant (th1 is comparable: the paper's x0 and xT body "
             "angle, -5 deg, is ours)")
    if not ranges:
        return [_claim(t, "no verified variant in this study", NOT_EVALUATED, r, anchors, "figures-2-4")
                for t, r in zip(texts, rules)]
    fmt = lambda j: "; ".join(f"{n}: {r[j][0]:.1f} to {r[j][1]:.1f} deg (width {r[j][2]:.1f})"  # noqa: E731
                              for n, r in ranges)
    largest = "; ".join(f"{n}: widths body {r['body'][2]:.0f}, hip {r['hip'][2]:.0f}, ankle {r['ankle'][2]:.0f} deg"
                        for n, r in ranges)
    v1 = REPRODUCED if all(r["ankle"][2] > max(r["hip"][2], r["body"][2]) for _, r in ranges) else NOT_REPRODUCED
    v2 = REPRODUCED if all(abs(r["ankle"][2] - width) <= WIDTH_TOL * width for _, r in ranges) else NOT_REPRODUCED
    turning = []
    for gid, name in VARIANTS:
        ch = _variant(st, gid)
        if ch is None:
            continue
        th = np.degrees(np.asarray(ch[1]["x_dense"])[:, 2])
        t = np.asarray(ch[1]["t_dense"])
        k = int(np.argmin(th)) if th.min() < min(th[0], th[-1]) else int(np.argmax(th))
        kind = "falls to a minimum" if th[k] < th[0] else "rises to a maximum"
        turning.append(f"{name}: th23 {kind} of {th[k]:.1f} deg at t = {t[k]:.3f} s, then turns back to "
                       f"{th[-1]:.1f} deg")
    body_ok = all(abs(r["body"][0] - PAPER_BODY_DEG[0]) <= BODY_TOL_DEG and
                  abs(r["body"][1] - PAPER_BODY_DEG[1]) <= BODY_TOL_DEG for _, r in ranges)
    return [_claim(texts[0], largest + "." + conv, v1, rules[0], anchors, "figures-2-4"),
            _claim(texts[1], "ankle " + fmt("ankle") + "." + conv, v2, rules[1], anchors, "figures-2-4"),
            _claim(texts[2], "; ".join(turning) + " (mirror image of rise-then-fall)." + conv, NOT_COMPARABLE,
                   rules[2], anchors, "figures-2-4"),
            _claim(texts[3], "body " + fmt("body") + "." + conv, REPRODUCED if body_ok else NOT_REPRODUCED,
                   rules[3], anchors, "figures-2-4")]


def _fig5_points(st):
    rows = st.group("fig5")
    if rows.empty:
        return None
    rows = rows.copy()
    rows["_P0"] = rows["P0"].map(_p0)
    rows["T_min"], rows["T_max"] = _col(rows, "T_min").map(_num), _col(rows, "T_max").map(_num)
    rows["_ok"] = _flag(rows, "feasible") & _flag(rows, "verified")
    rows["_capped"] = _flag(rows, "T_max_capped")
    return rows.sort_values("_P0")


def _claims_fig5(st):
    rows = _fig5_points(st)
    a = ["fig-5-window", "tab-fig5"]
    t1 = "The maximum allowable flight time falls as the initial angular momentum P0 grows (Fig. 5, conclusion 1)."
    r1 = "T_max (a capped value counted as the cap) never increases with P0 over the feasible swept P0 ≥ 0"
    t2 = "Below P0 = 0.01 kg m^2/s the maximum flight time falls roughly exponentially (Fig. 5)."
    r2 = ("not comparable if any feasible P0 in [0, 0.01] reaches the search cap; else a line through log T_max "
          "against P0 on >= 3 points in [0, 0.01] with R² >= 0.9 and negative slope")
    if rows is None:
        return [_claim(t1, "group fig5 not in this study", NOT_EVALUATED, r1, a, "figure-5"),
                _claim(t2, "group fig5 not in this study", NOT_EVALUATED, r2, a, "figure-5")]
    ok = rows[rows["_ok"] & (rows["_P0"] >= 0)]
    cap = _col(rows, "window_T_cap").map(_num).max()
    tmax = np.where(ok["_capped"], cap, ok["T_max"].map(_num))
    empty = rows[~rows["_ok"]]["_P0"]
    capped_p = ok[ok["_capped"]]["_P0"]
    unc = ok[~ok["_capped"]]
    desc = []
    if len(capped_p):
        desc.append(f"T_max ≥ {cap:g} s (cap) for P0 = {_runs(rows['_P0'], capped_p)}")
    if len(unc) == 1:
        desc.append(f"T_max {_g(unc['T_max'].iloc[0])} s at P0 = {unc['_P0'].iloc[0]:g}")
    elif len(unc):
        desc.append(f"uncapped T_max from {_g(unc['T_max'].iloc[0])} s at P0 = {unc['_P0'].iloc[0]:g} to "
                    f"{_g(unc['T_max'].iloc[-1])} s at P0 = {unc['_P0'].iloc[-1]:g}")
    if len(empty):
        desc.append(f"no feasible flight at P0 = {_runs(rows['_P0'], empty)}")
    value = "; ".join(desc) + f" (u_max = {_umax_text(rows['u_max'].iloc[0])})"
    if len(ok) < 2:
        c1 = _claim(t1, value, NOT_EVALUATED, r1 + " (fewer than 2 feasible P0 ≥ 0)", a, "figure-5")
    else:
        mono = bool(np.all(np.diff(tmax.astype(float)) <= 1e-9 * np.maximum(tmax[:-1], 1.0)))
        c1 = _claim(t1, value, REPRODUCED if mono else NOT_REPRODUCED, r1, a, "figure-5")
    low = ok[ok["_P0"] <= 0.01 + P0_ZERO]
    info = ""
    if len(unc) >= 3:
        b, _, r2fit = _fit_line(unc["_P0"], np.log(unc["T_max"].astype(float)))
        info = (f"; for reference, on the {len(unc)} uncapped points an exponential T_max ~ exp({b:.3g} P0) fits "
                f"with R² = {r2fit:.3f}")
    if low["_capped"].any():
        c2 = _claim(t2, f"T_max ≥ {cap:g} s (cap) at P0 = {_runs(rows['_P0'], low[low['_capped']]['_P0'])}: the "
                        "longest flight is not bounded below the cap, so there is no curve to fit (the model has no "
                        "joint limits)" + _winding(st) + info, NOT_COMPARABLE, r2, a, "figure-5")
    elif len(low) >= 3:
        b, _, r2fit = _fit_line(low["_P0"], np.log(low["T_max"].astype(float)))
        c2 = _claim(t2, f"log-linear fit on {len(low)} points: slope {b:.3g} per kg m^2/s, R² = {r2fit:.3f}",
                    REPRODUCED if (r2fit >= 0.9 and b < 0) else NOT_REPRODUCED, r2, a, "figure-5")
    else:
        c2 = _claim(t2, f"{len(low)} feasible point(s) in [0, 0.01]" + info, NOT_EVALUATED, r2, a, "figure-5")
    return [c1, c2]


def _claim_arbitrary(st):
    text = ("At P0 = 0 the flight time can be chosen arbitrarily (Sec. 4 and conclusion 1).")
    rule = (f"reproduced if at P0 = 0 and u_max = 6 rad/s the window reaches from T_min <= {SHORTEST_PAPER_T_S:g} s "
            "(the shortest flight the paper uses) to the cap; without the window, if every fig7 flight time verifies "
            "at u_max = 6")
    a = ["fig-5-window", "fig-7-cost-T", "tab-fig7"]
    w = _p0_window(st)
    f7 = st.group("fig7")
    parts = []
    verdict = NOT_EVALUATED
    if w is not None:
        if _true(w.get("feasible")):
            parts.append(f"window at P0 = 0, u_max = {_umax_text(w['u_max'])}: {_g(w['T_min'])} s to "
                         + _cap_text(w.get("T_max"), w.get("T_max_capped"), w.get("window_T_cap")))
            arbitrary = _num(w["T_min"]) <= SHORTEST_PAPER_T_S and _true(w.get("T_max_capped"))
        else:
            parts.append("no feasible flight time at P0 = 0, u_max = 6")
            arbitrary = False
        verdict = REPRODUCED if arbitrary else NOT_REPRODUCED
    for vals, g in _series(f7, "T", ["u_max"]):
        v = g[g["_state"] == "verified"]
        parts.append(f"fig7, u_max = {_umax_text(vals[0])}: {len(v)} of {len(g)} flight times verified"
                     + (f" (T from {v['_x'].min():g} to {v['_x'].max():g} s)" if len(v) else ""))
        if w is None and math.isfinite(_num(vals[0])):
            verdict = REPRODUCED if len(v) == len(g) else NOT_REPRODUCED
    if not parts:
        return _claim(text, "groups fig5 and fig7 not in this study", NOT_EVALUATED, rule, a, "figure-7")
    return _claim(text, "; ".join(parts), verdict, rule, a, "figure-7")


def _claims_fig6(st):
    series = _fig6_series(st)
    a = ["fig-6-cost-P0", "tab-fig6"]
    t1 = "J grows with P0, approximately along a straight line (Fig. 6)."
    r1 = (f"on every series with >= 3 verified points at P0 ≥ 0: J non-decreasing in P0 and a least-squares line "
          f"with R² >= {LINEAR_R2:g}; unverified points are not used")
    t2 = ("Initial angular momentum is unfavourable: P0 should be zero at take-off (Sec. 4, conclusion 1).")
    r2 = "on every series with >= 3 verified points, the smallest verified J lies at P0 = 0"
    if not series:
        return [_claim(t1, "group fig6 not in this study", NOT_EVALUATED, r1, a, "figure-6"),
                _claim(t2, "group fig6 not in this study", NOT_EVALUATED, r2, a, "figure-6")]
    parts1, ok1, parts2, ok2 = [], [], [], []
    for vals, g in series:
        v = g[g["_state"] == "verified"]
        conv = int(g["_state"].str.startswith("converged").sum())
        label = f"T = {vals[0]:g} s, u_max = {_umax_text(vals[1])}"
        pos = v[v["_x"] >= -P0_ZERO]
        if len(pos) >= 3:
            b, _, r2fit = _fit_line(pos["_x"], pos["cost"].astype(float))
            mono = bool(np.all(np.diff(pos["cost"].astype(float)) >= 0))
            ok1.append(mono and r2fit >= LINEAR_R2)
            low = pos.loc[pos["cost"].astype(float).idxmin(), "_x"]
            parts1.append(f"{label}: {len(v)}/{len(g)} verified ({conv} converged, not verified, not used); "
                          + ("monotone" if mono else f"not monotone (lowest at P0 = {low:g})")
                          + f", line slope {b:.4g} rad^2/s per kg m^2/s, R² = {r2fit:.2f}")
        else:
            parts1.append(f"{label}: {len(pos)} verified point(s) at P0 ≥ 0 ({conv} converged, not verified), "
                          "too few")
        if len(v) >= 3:
            best = v.loc[v["cost"].astype(float).idxmin()]
            ok2.append(abs(best["_x"]) <= P0_ZERO)
            parts2.append(f"{label}: min J = {_num(best['cost']):.4g} rad^2/s at P0 = {best['_x']:g} "
                          f"(P0 T = {best['_x'] * vals[0]:.3g} kg m^2)")
        else:
            parts2.append(f"{label}: {len(v)} verified point(s), too few")
    c1 = _claim(t1, "; ".join(parts1), (REPRODUCED if all(ok1) else NOT_REPRODUCED) if ok1 else NOT_EVALUATED,
                r1, a, "figure-6")
    extra = ""
    w = _fig5_points(st)
    if w is not None:
        z = w[(w["_P0"] == 0.0) & w["_ok"]]
        pos = w[(w["_P0"] > 0) & w["_ok"]]
        if len(z) and len(pos):
            shortest = pos.loc[pos["T_min"].astype(float).idxmin()]
            extra = (f"; and a positive P0 shortens the shortest feasible flight (T_min {_g(z['T_min'].iloc[0])} s at "
                     f"P0 = 0, {_g(shortest['T_min'])} s at P0 = {shortest['_P0']:g})")
    react, p0t = _straight_path_balance(st.scenario(series[0][1]["case"].iloc[0]))
    extra += (f"; for comparison, the straight joint path rotates the body by {react:.1f} deg at P0 = 0, and a drift "
              f"P0 T = {p0t:.3g} kg m^2 cancels that (closed form from D(x))")
    c2 = _claim(t2, "; ".join(parts2) + extra, (REPRODUCED if all(ok2) else NOT_REPRODUCED) if ok2 else NOT_EVALUATED,
                r2, a + ["fig-5-window"], "figure-6")
    return [c1, c2]


def _claim_fig7(st):
    text = "At P0 = 0, J falls as the flight time grows, sharply below 0.5 s (Fig. 7, conclusion 2)."
    rule = (f"J non-increasing in T over the verified points of every series with >= 2; and, on each series with "
            f"verified points below, at and above {T_SPLIT_S:g} s, the mean slope |dJ/dT| below {T_SPLIT_S:g} s is >= "
            f"{SHARP_RATIO:g} times the one above")
    a = ["fig-7-cost-T", "tab-fig7"]
    rows = st.group("fig7")
    if rows.empty:
        return _claim(text, "group fig7 not in this study", NOT_EVALUATED, rule, a, "figure-7")
    parts, mono_ok, sharp_ok = [], [], []
    for vals, g in _series(rows, "T", ["u_max"]):
        v = g[g["_state"] == "verified"]
        label = f"u_max = {_umax_text(vals[0])}"
        if len(v) < 2:
            parts.append(f"{label}: {len(v)} verified point(s)")
            continue
        T, J = v["_x"].to_numpy(), v["cost"].astype(float).to_numpy()
        mono = bool(np.all(np.diff(J) <= 1e-9 * J[:-1]))
        mono_ok.append(mono)
        p = f"{label}: {len(v)} of {len(g)} verified, J {J[0]:.4g} at {T[0]:g} s to {J[-1]:.4g} rad^2/s at {T[-1]:g} s"
        p += ", monotone" if mono else ", not monotone"
        mid = np.isclose(T, T_SPLIT_S)
        if T[0] < T_SPLIT_S < T[-1] and mid.any():
            Jm = J[mid][0]
            ratio = ((J[0] - Jm) / (T_SPLIT_S - T[0])) / max((Jm - J[-1]) / (T[-1] - T_SPLIT_S), 1e-300)
            sharp_ok.append(ratio >= SHARP_RATIO)
            p += f"; mean slope below 0.5 s is {ratio:.3g} times the one above"
        else:
            p += "; no verified points on both sides of 0.5 s"
        jt = J * T
        if math.isinf(_num(vals[0])):
            p += f"; J T = {np.median(jt):.5g} rad^2 within {100 * np.ptp(jt) / np.median(jt):.2g} %"
        parts.append(p)
    if not (all(mono_ok) and all(sharp_ok)):
        verdict = NOT_REPRODUCED
    elif mono_ok and sharp_ok:
        verdict = REPRODUCED
    else:  # nothing contradicts the claim, but some part of it could not be checked
        verdict = NOT_EVALUATED
    return _claim(text, "; ".join(parts), verdict, rule, a, "figure-7")


def _strike(st):
    """The toe-strike claim's evaluation at T = 0.1 s without clearance, or None without the case."""
    rows = _fig8_rows(st)
    if rows.empty:
        return None
    r = rows[np.isclose(rows["_T"], SHORTEST_PAPER_T_S) & ~rows["_clear"]]
    if r.empty:
        return None
    r = r.iloc[0]
    if _state(r) != "verified":
        return {"value": f"{r['case']}: {_state(r)}, so not counted", "verdict": NOT_EVALUATED}
    traj = st.trajectory(r["case"])
    t, h = np.asarray(traj["t_dense"]), np.asarray(traj["toe_dense"])
    inner = (t > 0) & (t <= STRIKE_WINDOW_S)
    below = np.nonzero((h < -STRIKE_DEPTH_M) & (t > 0) & (t < t[-1]))[0]
    value = (f"min toe height over (0, {STRIKE_WINDOW_S:g}] s = {1000 * h[inner].min():.2f} mm, "
             f"h({STRIKE_WINDOW_S:g} s) = {1000 * np.interp(STRIKE_WINDOW_S, t, h):.1f} mm; lowest inside the whole "
             f"flight {1000 * _num(r.get('toe_min_m')):.2f} mm, penetration {_g(r.get('penetration_duration_s'))} s "
             "(2001-point check)")
    if len(below):
        value += f"; first below ground at t = {t[below[0]]:.4f} s"
    strikes = bool(len(below)) and t[below[0]] <= STRIKE_WINDOW_S
    return {"value": value, "verdict": REPRODUCED if strikes else NOT_REPRODUCED}


def _claims_fig8(st):
    a = ["fig-8-toe", "tab-fig8", "fig-9-posture"]
    t1 = "At T = 0.1 s the toe is below the ground in the first 0.02 s: the foot strikes the ground (Fig. 8, 9)."
    r1 = (f"reproduced if the stored dense toe height of the T = {SHORTEST_PAPER_T_S:g} s case without clearance is "
          f"below -{STRIKE_DEPTH_M:g} m at some t in (0, {STRIKE_WINDOW_S:g}] s")
    s = _strike(st)
    c1 = _claim(t1, s["value"] if s else "no T = 0.1 s case without clearance in this study",
                s["verdict"] if s else NOT_EVALUATED, r1, a, "figures-8-9")
    t2 = ("Shorter flights lower the height and the horizontal distance of the centre of mass (Fig. 8 text, "
          "conclusion 2).")
    r2 = ("from the ballistic path of each fig8 flight time: the highest centre-of-mass point above take-off and the "
          "horizontal distance are non-decreasing in T")
    t3 = "Longer flights need a greater vertical take-off velocity of the centre of mass (Sec. 4, conclusion 2)."
    r3 = (f"vy0(T) from the ballistics (model.md), the measure of the take-off push, is non-decreasing within "
          f"{100 * VY0_TOL:g} % over the fig8 flight times")
    rows = _fig8_rows(st)
    if rows.empty:
        return [c1, _claim(t2, "group fig8 not in this study", NOT_EVALUATED, r2, a, "figures-8-9"),
                _claim(t3, "group fig8 not in this study", NOT_EVALUATED, r3, a, "figures-8-9")]
    heights, dists, vys, Ts = [], [], [], []
    for T, g in rows.groupby("_T"):
        sc = st.scenario(g["case"].iloc[0])
        tt = np.linspace(0.0, T, 401)
        G = hopmodel.com_trajectory(sc, tt, T)
        heights.append(G[:, 1].max() - G[0, 1])
        dists.append(G[-1, 0] - G[0, 0])
        vys.append(hopmodel.vy0(sc, T))
        Ts.append(T)
    d0, dT = (float(hopmodel.toe_rel_com(x, sc.params)[1]) for x in (sc.x0, sc.xT))
    lift = d0 - dT
    ok2 = bool(np.all(np.diff(heights) >= -1e-12) and np.all(np.diff(dists) >= -1e-12))
    v2 = "; ".join(f"T = {T:g} s: rise {h:.3f} m, distance {d:.2f} m" for T, h, d in zip(Ts, heights, dists))
    v2 += (f" (distance = vx0 T with vx0 = {sc.vx0:g} m/s, a scenario parameter the paper does not give; for "
           f"T <= {math.sqrt(2 * lift / sc.params.g):.3f} s the highest point is the landing, {lift:.3f} m up)"
           if lift > 0 else "")
    ok3 = bool(np.all(np.diff(vys) >= -VY0_TOL * np.asarray(vys[:-1])))
    v3 = "; ".join(f"T = {T:g} s: {v:.3f} m/s" for T, v in zip(Ts, vys))
    if lift > 0:
        v3 += (f" (vy0 = {lift:.4f} m / T + g T / 2 is smallest at T = {math.sqrt(2 * lift / sc.params.g):.3f} s; "
               "below that a shorter flight needs more)")
    return [c1, _claim(t2, v2, REPRODUCED if ok2 else NOT_REPRODUCED, r2, a, "figures-8-9"),
            _claim(t3, v3, REPRODUCED if ok3 else NOT_REPRODUCED, r3, a, "figures-8-9")]


def _claims_section(st: _Study, anchors: set[str]) -> Section:
    claims = [_claim_seed(st), _claim_saturation(st), *_claims_ranges(st), *_claims_fig5(st), _claim_arbitrary(st),
              *_claims_fig6(st), _claim_fig7(st), *_claims_fig8(st)]
    targets = [next((x for x in c["anchors"] if x in anchors), c["section"]) for c in claims]
    links = [f"#{t}" for t in targets]
    kinds = {"fig": "figure", "tab": "table"}
    df = pd.DataFrame({"#": range(1, len(claims) + 1), "claim of the paper": [c["claim"] for c in claims],
                       "reproduced value": [c["value"] for c in claims], "verdict": [c["verdict"] for c in claims],
                       "rule": [c["rule"] for c in claims],
                       "shown in": [f"{kinds[t[:3]]} {t[4:]}" if t[3:4] == "-" and t[:3] in kinds else f"section {t}"
                                    for t in targets]})
    classes = ["" if c["verdict"] == REPRODUCED else ("failed" if c["verdict"] == NOT_REPRODUCED else "warn")
               for c in claims]
    counts = pd.Series([c["verdict"] for c in claims]).value_counts()
    sec = Section("claims", "Claims of the paper's Sections 4 and 5")
    sec.paragraphs.append(
        f"{len(claims)} checkable claims; " + ", ".join(f"{counts.get(v, 0)} {v}" for v in
                                                        (REPRODUCED, NOT_REPRODUCED, NOT_COMPARABLE, NOT_EVALUATED))
        + ". Only verified solutions (independently re-integrated, within tolerance) count as solved; a case that "
          "converged without verifying counts as not solved. Angles are in model.md's convention (th1 body, "
          "th12 = th1 - th2 hip, th23 = th2 - th3 ankle, counter-clockwise from the forward horizontal). "
          "'Not evaluated' means the study holds no group (or no verified case) to check the claim.")
    sec.tables.append(table_html(df, caption="Claims, reproduced values and verdicts", table_id="tab-claims",
                                 row_classes=classes, links={"shown in": links}))
    return sec


def sections(result, figdir: Path) -> list[Section]:
    """The paper report's sections, from a study's stored results.

    Parameters
    ----------
    result : studies.StudyResult
        A run of the paper study or of any study with some of its groups (``seed``,
        ``seed-bound``, ``seed-window``, ``variants``, ``variants-T1``, ``fig5`` to
        ``fig8``); a missing group is reported as such and its claims are "not
        evaluated".
    figdir : Path
        Folder for the figures (PNG) and animations (GIF); created if missing. Links
        to the animations are relative, ``figdir.name/FILE``, so the folder is to lie
        beside the report.

    Returns
    -------
    list of Section
        Claims (first), feasibility of the seed, Figures 2-4, 5, 6, 7, 8-9, errata.

    Notes
    -----
    Nothing is solved: every value is read from the stored rows and trajectories,
    or follows from them in closed form (the ballistic centre-of-mass path, a line
    fit). The claims table links each claim to the first of its figures or tables
    that this study produced, else to the section that says it is missing.
    """
    figdir = Path(figdir)
    figdir.mkdir(parents=True, exist_ok=True)
    st = _Study(result)
    body = [_feasibility_section(st), _posture_section(st, figdir), _fig5_section(st, figdir),
            _fig6_section(st, figdir), _fig7_section(st, figdir), _fig8_section(st, figdir), _errata_section(st)]
    anchors = {s.id for s in body} | {f.id for s in body for f in s.figures}
    anchors |= {m for s in body for t in s.tables for m in re.findall(r'<table[^>]* id="([^"]+)"', t)}
    return [_claims_section(st, anchors), *body]
