"""The paper report's Figures 6 and 7: the energy J against P0 and against the flight time, with their tables."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from studies.records import is_true
from studies.screen import SCREENED_STATUS

from ..document import Figure, Section, table_html
from ..figures import STYLE
from .data import T_SPLIT_S, fig6_series, fit_line, p0_window, series_by
from .original import paper_box
from .plotting import plain_log, save_figure
from .study import P0_ZERO, Study, num, p0_value
from .text import branch_text, missing_text, sig_digits, state_text, umax_text

# pyplot after ..figures, which selects the file-only backend first.
import matplotlib.pyplot as plt  # noqa: E402,I001
from matplotlib.lines import Line2D  # noqa: E402

__all__ = ["fig6_section", "fig7_section"]


def _series_style(u_max) -> dict:
    """Bounded series as large squares drawn first, unbounded as small circles on top, so
    coinciding points (an inactive bound) stay visible."""
    if math.isfinite(num(u_max)):
        return {"colour": "tab:blue", "marker": "s", "ms": 6.5, "z": 2, "lane": 0.03}
    return {"colour": "tab:orange", "marker": "o", "ms": 3.5, "z": 3, "lane": 0.08}


def _cost_axes(ax, series, u_maxes):
    """J on a log axis: verified filled and joined, converged-unverified hollow, failed as
    x in a lane on the axis (one lane per series), screened-infeasible cases (decided by
    their min-max bound s*, no energy solve) as triangles in that lane, with the least s*."""
    for (_, g), u in zip(series, u_maxes):
        s = _series_style(u)
        v = g[g["_state"] == "verified"]
        c = g[g["_converged"]]
        screened = g[g["_state"] == SCREENED_STATUS]
        f = g[(g["_state"] != "verified") & ~g["_converged"] & (g["_state"] != SCREENED_STATUS)]
        if len(screened):
            ax.plot(
                screened["_x"],
                [s["lane"]] * len(screened),
                "v",
                color=s["colour"],
                mfc="white",
                ms=5,
                zorder=s["z"],
                transform=ax.get_xaxis_transform(),
                clip_on=False,
            )
            ax.text(
                0.01,
                s["lane"] + 0.03,
                f"{len(screened)} screened, s* ≥ {screened['screen_bound'].astype(float).min():.3g} rad/s",
                fontsize=6.5,
                color=s["colour"],
                transform=ax.transAxes,
            )
        # Empty artists are skipped: an unclipped empty line still counts in the layout's bounding box.
        if len(v):
            ax.plot(
                v["_x"],
                v["cost"].astype(float),
                "-",
                marker=s["marker"],
                color=s["colour"],
                ms=s["ms"],
                lw=1.2,
                zorder=s["z"],
            )
        if len(c):
            ax.plot(
                c["_x"],
                c["cost"].astype(float),
                s["marker"],
                color=s["colour"],
                mfc="white",
                ms=s["ms"] + 1,
                zorder=s["z"],
            )
        if len(f):
            ax.plot(
                f["_x"],
                [s["lane"]] * len(f),
                "x",
                color=s["colour"],
                ms=6,
                mew=1.4,
                zorder=s["z"],
                transform=ax.get_xaxis_transform(),
                clip_on=False,
            )
    ax.set_yscale("log")
    plain_log(ax.yaxis)
    ax.set_ylabel("J (rad$^2$/s)")


def _cost_legend(u_maxes, extra=()) -> list:
    """Legend handles: a line per series, and what the marker fills mean."""
    handles = []
    for u in sorted(set(u_maxes), key=num):
        s = _series_style(u)
        handles.append(
            Line2D([], [], color=s["colour"], marker=s["marker"], ms=s["ms"], label=f"u_max = {umax_text(u)}")
        )
    handles += [
        Line2D([], [], ls="", marker="o", color="k", ms=5, label="filled: verified"),
        Line2D([], [], ls="", marker="o", color="k", mfc="white", ms=5, label="hollow: converged, NOT verified"),
        Line2D([], [], ls="", marker="x", color="k", ms=6, mew=1.4, label="x on the axis: infeasible / failed"),
        Line2D([], [], ls="", marker="v", color="k", mfc="white", ms=5, label="▽ on the axis: screened, s* > u_max"),
        *extra,
    ]
    return handles


def fig6_section(st: Study, figdir: Path) -> Section:
    """Figure 6 redrawn (J against P0, a panel per flight time) into ``figdir``, with its table per series."""
    sec = Section("figure-6", "Figure 6: performance index J against P0")
    series = fig6_series(st)
    if not series:
        sec.paragraphs.append(missing_text("fig6", "J against P0"))
        return sec
    Ts = sorted({vals[0] for vals, _ in series})
    p0 = st.group("fig6")["P0"].map(p0_value)
    sec.paragraphs.append(
        f"P0 swept from {p0.min():g} to {p0.max():g} kg m^2/s ({p0.nunique()} values) at T = "
        + ", ".join(f"{T:g}" for T in Ts)
        + " s; the claims read P0 with either sign of Eq. (4)."
    )
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, len(Ts), figsize=(max(5.2 * len(Ts), 8), 4.6), squeeze=False)
        for ax, T in zip(axes[0], Ts):
            ss = [(v, g) for v, g in series if v[0] == T]
            _cost_axes(ax, ss, [v[1] for v, _ in ss])
            ax.set_xlabel("P0 (kg m$^2$/s)")
            ax.set_title(f"T = {T:g} s")
        fig.suptitle("J against the take-off angular momentum P0 (Fig. 6 analogue)")
        path = save_figure(fig, figdir / "fig-6-cost-P0.png", _cost_legend([v[1] for v, _ in series]), bottom=0.16)
    sec.figures.append(
        Figure(
            path,
            "Energy J against P0 for each flight time and control bound (log J axis). Filled "
            "markers joined by lines: verified solutions. Hollow: converged but not "
            "verified (not solutions). x on the axis: infeasible or failed. Triangles on "
            "the axis: screened infeasible, their smallest control bound s* (the min-max "
            "problem on the energy solve's first mesh) above u_max by more than the margin, "
            "so no energy solve ran; the least such s* is written beside them.",
            "fig-6-cost-P0",
            original=paper_box("6"),
        )
    )
    table = []
    for vals, g in series:
        v = g[g["_state"] == "verified"]
        pos = v[v["_x"] >= -P0_ZERO]
        fit = fit_line(pos["_x"], pos["cost"].astype(float)) if len(pos) >= 3 else (math.nan,) * 3
        best = v.loc[v["cost"].astype(float).idxmin()] if len(v) else None
        table.append(
            {
                "T (s)": vals[0],
                "u_max": umax_text(vals[1]),
                "cases": len(g),
                "verified": len(v),
                "converged, not verified": int(g["_converged"].sum()),
                "infeasible / failed": int(len(g) - len(v) - g["_converged"].sum()),
                "of which screened by s*": int((g["_state"] == SCREENED_STATUS).sum()),
                "min verified J (rad^2/s)": num(best["cost"]) if best is not None else math.nan,
                "at P0 (kg m^2/s)": best["_x"] if best is not None else math.nan,
                "line slope on P0 ≥ 0 (rad^2 s^-1 per kg m^2/s)": fit[0],
                "R² of the line": fit[2],
                # The optimum's own derivatives (methods.sensitivity), beside the sweep's line.
                "dJ/dP0 on P0 ≥ 0, least": pos["dJ_dP0"].astype(float).min() if len(pos) else math.nan,
                "dJ/dP0 on P0 ≥ 0, greatest": pos["dJ_dP0"].astype(float).max() if len(pos) else math.nan,
                "dJ/dP0 at min J": num(best["dJ_dP0"]) if best is not None else math.nan,
                "dJ/dT at min J (rad^2/s^2)": num(best["dJ_dT"]) if best is not None else math.nan,
            }
        )
    # One column a series, one row a quantity: a few series of many quantities.
    wide = pd.DataFrame(table)
    wide.index = [f"T = {t:g} s, u_max = {u}" for t, u in zip(wide.pop("T (s)"), wide.pop("u_max"))]
    tall = wide.T.rename_axis("per series").reset_index()
    sec.tables.append(table_html(tall, caption="J against P0: per series (T, u_max)", table_id="tab-fig6"))
    sec.paragraphs.append(
        "Only verified points count. The series are swept by continuation (each case started from its solved "
        "neighbour) without multistart, so a jump between neighbouring points can be a switch between local optima."
    )
    sec.paragraphs += [t for t in [branch_text(st.group("fig6"), "Figure 6")] if t]
    return sec


def fig7_section(st: Study, figdir: Path) -> Section:
    """Figure 7 redrawn (J against the flight time at P0 = 0, a series per bound) into ``figdir``, with its table."""
    sec = Section("figure-7", "Figure 7: performance index J against the flight time at P0 = 0")
    rows = st.group("fig7")
    if rows.empty:
        sec.paragraphs.append(missing_text("fig7", "J against T at P0 = 0"))
        return sec
    series = series_by(rows, "T", ["u_max"])
    w = p0_window(st)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(9, 5.0))
        _cost_axes(ax, series, [v[0] for v, _ in series])
        extra = [Line2D([], [], color="0.6", ls=":", lw=0.8, label=f"T = {T_SPLIT_S:g} s")]
        unb = [g for v, g in series if math.isinf(num(v[0]))]
        if unb:
            v = unb[0][unb[0]["_state"] == "verified"]
            if len(v):
                c = float(np.median(v["cost"].astype(float) * v["_x"]))
                tt = np.geomspace(v["_x"].min(), v["_x"].max(), 50)
                extra += ax.plot(
                    tt, c / tt, "--", color="0.3", lw=0.8, zorder=1, label=f"J = {c:.4g} rad$^2$ / T (time scaling)"
                )
        if w is not None and not math.isnan(num(w.get("T_min"))):
            ax.axvline(float(w["T_min"]), color="tab:blue", ls="--", lw=0.8)
            ax.text(
                float(w["T_min"]),
                0.97,
                f" shortest feasible T at\n u_max = {umax_text(w['u_max'])}: {num(w['T_min']):.3g} s (Fig. 5)",
                va="top",
                fontsize=7,
                color="tab:blue",
                transform=ax.get_xaxis_transform(),
            )
        ax.axvline(T_SPLIT_S, color="0.6", ls=":", lw=0.8)
        ax.set_xscale("log")
        plain_log(ax.xaxis)
        ax.set_xlabel("flight time T (s)")
        ax.set_title("J against T at P0 = 0 (Fig. 7 analogue)")
        path = save_figure(
            fig, figdir / "fig-7-cost-T.png", _cost_legend([v[0] for v, _ in series], extra), bottom=0.18
        )
    sec.figures.append(
        Figure(
            path,
            "Energy J against the flight time at P0 = 0 (log-log). Filled: verified; hollow: "
            "converged, not verified; x on the axis: infeasible or failed. Dashed grey: "
            "J = c / T, the exact law of unbounded rates at P0 = 0 (the path in joint space is "
            "free of time, so a flight of any T is the same path re-timed).",
            "fig-7-cost-T",
            original=paper_box("7"),
        )
    )
    # One row a flight time, one column a bound: half the rows of one a case.
    cells: dict[float, dict] = {}
    for _, r in rows.iterrows():
        cells.setdefault(num(r["T"]), {})[f"u_max = {umax_text(r['u_max'])}"] = (
            f"{num(r['cost']):.6g}" + _slopes(r) if is_true(r["verified"]) else state_text(r)
        )
    df = pd.DataFrame([{"T (s)": T, **cells[T]} for T in sorted(cells)])
    all_verified = {
        T: all(state_text(r) == "verified" for _, r in rows[rows["T"].map(num) == T].iterrows()) for T in cells
    }
    for vals, g in series:
        v = g[g["_state"] == "verified"]
        text = f"u_max = {umax_text(vals[0])}: {len(v)} of {len(g)} flight times verified"
        if len(v):
            text += f", from T = {v['_x'].min():g} s"
            if math.isinf(num(vals[0])):
                jt = v["cost"].astype(float) * v["_x"]
                text += (
                    f"; J T = {jt.median():.5g} rad^2 on all of them "
                    f"(spread {100 * np.ptp(jt) / jt.median():.2g} %)"
                    ": with no bound and no drift, the optimal joint path is the same for every T and only its "
                    "timing changes"
                )
        if w is not None and math.isfinite(num(vals[0])) and not math.isnan(num(w.get("T_min"))):
            text += (
                f"; the window of Fig. 5 at P0 = 0 starts at {sig_digits(w['T_min'])} s, so shorter flights are "
                "infeasible at this bound"
            )
        sec.paragraphs.append(text + ".")
    sec.tables.append(
        table_html(
            df,
            caption="J (rad^2/s) against T at P0 = 0 where verified, else the case's state",
            table_id="tab-fig7",
            row_classes=["" if all_verified[T] else "warn" for T in sorted(cells)],
            fold=2,
        )
    )
    sec.paragraphs += [t for t in [branch_text(rows, "Figure 7")] if t]
    return sec


def _slopes(r) -> str:
    """The kept optimum's sensitivities (``dJ_dT``, ``dJ_dP0``) after its cost, where known."""
    parts = [
        f"{label} {num(r.get(col)):.4g}"
        for label, col in (("dJ/dT", "dJ_dT"), ("dJ/dP0", "dJ_dP0"))
        if col in r and math.isfinite(num(r.get(col)))
    ]
    return f" ({', '.join(parts)})" if parts else ""
