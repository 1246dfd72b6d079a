"""The paper report's figure sections: Figures 2-4 (the nearest feasible variants), 5, 6, 7 and 8-9,
each drawn from the stored rows and trajectories, with its table and its paragraphs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from studies.records import NO_FLIGHT_TIME, flag, is_true
from studies.screen import SCREENED_STATUS

from ..document import Figure, Section, table_html
from .original import paper_box
from ..figures import STYLE, from_cache, joint_angle_axes, joint_rate_axes, posture_animation, stick_figure_axes
from .data import (
    PAPER_BODY_DEG,
    SHORTEST_PAPER_T_S,
    STRIKE_WINDOW_S,
    T_SPLIT_S,
    angle_ranges,
    fig6_series,
    fig8_rows,
    finest_variant,
    fit_line,
    p0_window,
    saturated_nodes,
    series_by,
)
from .study import P0_ZERO, Study, num, p0_value
from .text import (
    branch_text,
    cap_text,
    min_by,
    missing_text,
    row_class,
    seven_digits,
    sig_digits,
    state_text,
    switches_text,
    umax_text,
)

# pyplot after ..figures, which selects the file-only backend first.
import matplotlib.pyplot as plt  # noqa: E402,I001
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import FuncFormatter  # noqa: E402

_FAILED_COLOUR = "tab:red"


def _plain_log(axis) -> None:
    """Log-axis tick labels as plain numbers (0.5, 2, 10), minor ones too when a decade is not spanned."""
    fmt = FuncFormatter(lambda v, _: f"{v:g}")
    axis.set_major_formatter(fmt)
    lo, hi = axis.get_view_interval()
    if hi / max(lo, 1e-300) < 20:
        axis.set_minor_formatter(fmt)


def _save(fig, path: Path, legend=None, bottom: float = 0.0) -> Path:
    """Write and close ``fig``; ``legend`` handles go in a strip of height ``bottom``
    (figure fraction) below the panels, added after the layout so it does not squeeze them.
    A figure drawn from the same data in the last build is copied instead (:func:`from_cache`)."""
    if from_cache(path):
        plt.close(fig)
        return path
    fig.tight_layout(rect=(0, bottom, 1, 1))
    if legend:
        fig.legend(handles=legend, loc="lower center", ncol=3, bbox_to_anchor=(0.5, 0.0))
    fig.savefig(path)
    plt.close(fig)
    return path


def _variant_figure(st: Study, gid: str, name: str, figdir: Path, sec: Section) -> None:
    chosen = finest_variant(st, gid)
    rows = st.group(gid)
    if rows.empty:
        sec.paragraphs.append(missing_text(gid, f"the variant {name}"))
        return
    if chosen is None:
        sec.paragraphs.append(f"{name}: no row of group {gid} verified, so no trajectory is drawn as if solved.")
        return
    row, traj, sc = chosen
    T = float(traj["t_dense"][-1])
    r, ra = angle_ranges(traj), angle_ranges(traj, absolute=True)
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(11, 4.6))
        gs = fig.add_gridspec(2, 2, width_ratios=[1.0, 1.25])
        ax_x, ax_s = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[:, 1])
        ax_u = fig.add_subplot(gs[1, 0], sharex=ax_x)
        ax_x.axhspan(
            *PAPER_BODY_DEG,
            color="tab:blue",
            alpha=0.12,
            label=f"paper: body {PAPER_BODY_DEG[0]:g} to {PAPER_BODY_DEG[1]:g} deg",
        )
        joint_angle_axes(ax_x, traj["t_dense"], traj["x_dense"], traj["t"], traj["x"])
        ax_x.set_title("joint angles (Fig. 3 analogue)")
        joint_rate_axes(ax_u, traj["t_dense"], traj["u_dense"], sc.u_max, traj["t"], traj["u"])
        ax_u.set_title("joint rates = controls (Fig. 4 analogue)")
        stick_figure_axes(ax_s, sc, traj["t_dense"], traj["x_dense"], T)
        ax_s.set_title("posture over the flight (Fig. 2 analogue)")
        fig.suptitle(
            f"{name} ({row['case']}): T = {T:g} s, P0 = {p0_value(row['P0']):g} kg m$^2$/s, "
            f"u_max = {umax_text(sc.u_max)}, J = {num(row['cost']):.5g} rad$^2$/s, verified"
        )
        path = _save(fig, figdir / f"fig-{name}.png")
    sec.figures.append(
        Figure(
            path,
            f"{name}: joint angles (deg; docs/model.md's convention), joint rates with the "
            "bounds "
            f"+-{umax_text(sc.u_max)} (dashed), and postures every T/8 with the ballistic "
            f"centre-of-mass path, the toe path and the ground; from the stored {row['case']} "
            "solution (dots: nodes). Shaded: the paper's body range.",
            f"fig-{name}",
            original="" if sec.figures else paper_box("2-4"),
        )
    )
    sat = saturated_nodes(traj, sc.u_max) if math.isfinite(sc.u_max) else [0, 0]

    def ranges(rr):
        return ", ".join(f"{n} {v[0]:.1f} to {v[1]:.1f} deg (width {v[2]:.1f})" for n, v in rr.items())

    sec.paragraphs.append(
        f"{name}, from {row['case']} ({len(traj['t'])} nodes, J = {num(row['cost']):.6g} rad^2/s): {ranges(r)}; "
        f"in absolute link angles {ranges({k: v for k, v in ra.items() if 'th1' not in k})}. Nodes at the bound: "
        f"hip {sat[0]}, ankle {sat[1]} of {len(traj['t'])}. Lowest toe height inside the flight "
        f"{1000 * num(row.get('toe_min_m')):.2f} mm."
    )
    gif = figdir / f"{name}.gif"
    posture_animation(sc, traj["t_dense"], traj["x_dense"], T, gif, frames=40, title=name)
    sec.links.append((f"Animation of the posture over the flight: {name} (GIF)", f"{figdir.name}/{gif.name}"))


def _posture_section(st: Study, figdir: Path) -> Section:
    sec = Section("figures-2-4", "Figures 2-4: posture, joint angles and controls of the nearest feasible variants")
    gids = st.variant_groups()
    sec.paragraphs.append(
        f"Figures 2-4 are redrawn for the {len(gids)} nearest feasible variant(s) of the seed (its feasibility is "
        "in the feasibility section) from their stored dense trajectories (the finest verified lgl row of each "
        "group); a variant solved at the model's -P0 stands in for the paper's seed under the printed sign of "
        "Eq. (4) (reading p0-as-printed). Angles drawn are docs/model.md's: th1 the absolute body angle, "
        "th12 = th1 - th2 the hip, th23 = th2 - th3 the ankle, counter-clockwise from the forward horizontal. The "
        "paper does not state the convention of its Fig. 3, so the claims also read it in absolute link angles "
        "th2 = th1 - th12, th3 = th2 - th23 (reading absolute-angles); each variant's ranges are given in both."
    )
    for gid in gids:
        _variant_figure(st, gid, st.variant_name(gid), figdir, sec)
    return sec


def _fig5_section(st: Study, figdir: Path) -> Section:
    sec = Section("figure-5", "Figure 5: feasible flight-time window against P0")
    rows = st.group("fig5")
    if rows.empty:
        sec.paragraphs.append(missing_text("fig5", "flight-time window against P0"))
        return sec
    rows = rows.copy()
    rows["_P0"] = rows["P0"].map(p0_value)
    # A case that raised has no window columns at all.
    rows = rows.sort_values("_P0")
    ok = flag(rows["feasible"]) & flag(rows["verified"])
    capped = flag(rows["T_max_capped"])
    cap = rows["window_T_cap"].max()
    cap = 10.0 if math.isnan(cap) else cap
    u = num(rows["u_max"].iloc[0])
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(8, 4.2))
        f = rows[ok]
        ax.fill_between(
            f["_P0"],
            f["T_min"].astype(float),
            f["T_max"].astype(float),
            color="tab:green",
            alpha=0.12,
            label="feasible window (between the ends; not sampled)",
        )
        ax.plot(f["_P0"], f["T_min"].astype(float), "o-", color="tab:blue", ms=4, label="T_min (shortest flight)")
        fu = f[~capped[ok]]
        ax.plot(fu["_P0"], fu["T_max"].astype(float), "s-", color="tab:orange", ms=4, label="T_max (longest flight)")
        fc = f[capped[ok]]
        if len(fc):
            ax.plot(
                fc["_P0"],
                [cap] * len(fc),
                "^",
                color="tab:orange",
                ms=9,
                mfc="white",
                mew=1.5,
                label=f"T_max ≥ {cap:g} s (cap)",
            )
            for p in fc["_P0"]:
                ax.annotate(
                    "", xy=(p, cap * 1.45), xytext=(p, cap), arrowprops=dict(arrowstyle="->", color="tab:orange")
                )
            ax.text(fc["_P0"].mean(), cap * 1.6, "≥ cap", ha="center", va="bottom", color="tab:orange")
        e = rows[~ok]
        if len(e):
            ax.plot(
                e["_P0"],
                [0.03] * len(e),
                "x",
                color=_FAILED_COLOUR,
                ms=7,
                mew=1.5,
                transform=ax.get_xaxis_transform(),
                clip_on=False,
                label="no feasible flight time",
            )
        # The paper's seed flight time, for reading off whether it lies inside the window.
        T_seed = st.stated().T
        ax.axhline(T_seed, color="0.3", ls=":", lw=1)
        ax.text(rows["_P0"].min(), T_seed, f"seed T = {T_seed:g} s", va="bottom", ha="left", fontsize=8, color="0.3")
        ax.set_yscale("log")
        ax.set_ylim(top=cap * 3)
        _plain_log(ax.yaxis)
        ax.set_xlabel("P0 (kg m$^2$/s)")
        ax.set_ylabel("flight time T (s)")
        ax.set_title(f"Feasible flight times at u_max = {umax_text(u)} (Fig. 5 analogue)")
        ax.legend(loc="upper right")
        path = _save(fig, figdir / "fig-5-window.png")
    sec.figures.append(
        Figure(
            path,
            "Shortest and longest feasible flight time against the take-off angular momentum "
            f"P0 at u_max = {umax_text(u)} (log time axis). Triangles with arrows: the "
            f"longest flight reached the {cap:g} s search cap (at least that long). Red x on "
            "the axis: no feasible flight time found (infeasible).",
            "fig-5-window",
            original=paper_box("5"),
        )
    )
    # Three blocks side by side: a P0 a line, read down each block (the solver statuses
    # of each case are in NAME_cases.csv).
    by = min_by(rows)
    exact = ok & (by == "min. time")
    df = pd.DataFrame(
        {
            "P0 (kg m^2/s)": rows["_P0"],
            "T_min (s)": [seven_digits(v) if o else "–" for v, o in zip(rows["T_min"], ok)],
            "by": by.where(ok, ""),
            "T_max": [
                cap_text(r.get("T_max"), r.get("T_max_capped"), r.get("window_T_cap")) for _, r in rows.iterrows()
            ],
            "window": ["feasible" if o else _window_state(r) for o, (_, r) in zip(ok, rows.iterrows())],
        }
    )
    sec.tables.append(
        table_html(
            df,
            caption="Flight-time window per P0 (empty: no feasible flight time; the "
            f"solvers' statuses are in {st.result.study.name}_cases.csv). T_min by "
            '"min. time": a verified minimum-time flight; by "energy": a verified '
            "energy-optimal flight just above an unverified minimum time, an upper bound",
            table_id="tab-fig5",
            row_classes=["" if o else "failed" for o in ok],
            fold=3,
        )
    )
    sec.paragraphs.append(_exact_text(rows, ok, exact))
    if exact.any():
        sw = rows[exact]
        sec.tables.append(
            table_html(
                pd.DataFrame(
                    {
                        "P0 (kg m^2/s)": sw["_P0"],
                        "T_min (s)": [seven_digits(v) for v in sw["T_min"]],
                        "switches (s)": [switches_text(v) for v in sw["window_min_switch_times"]],
                    }
                ),
                caption="The control switches of each verified minimum-time flight (where the NLP put the free knots)",
                table_id="tab-fig5-switches",
                fold=2,
            )
        )
    sec.paragraphs.append(
        f"{int(ok.sum())} of {len(rows)} P0 values have a feasible flight; {int(capped[ok].sum())} of those reach "
        f"the {cap:g} s cap. The model has no joint-angle limits, so a long flight stays feasible by winding the "
        "joints (whole turns of the hip) whose geometric phase cancels the body's drift P0/D1; where that works "
        "the longest flight is unbounded and only the cap is reported."
    )
    sec.paragraphs += [t for t in [branch_text(rows, "Figure 5")] if t]
    return sec


def _exact_text(rows: pd.DataFrame, ok: pd.Series, exact: pd.Series) -> str:
    """How each feasible T_min was found: a verified minimum-time flight, or the energy
    confirmation where the exact solve did not verify (with what it said)."""
    n_ok, n_exact = int(ok.sum()), int(exact.sum())
    text = (
        f"T_min is a verified minimum-time flight at {n_exact} of the {n_ok} feasible P0 values: the "
        "minimum-time problem solved on an adaptive mesh with a free knot at each switch, so that the NLP "
        "places the junctions, and re-integrated with its own control."
    )
    rest = rows[ok & ~exact]
    if len(rest):
        why = {}
        for _, r in rest.iterrows():
            # The first clause says why (the rest repeats it for the other checks).
            reason = str(r.get("window_min_exact") or "the exact solve did not run").split(";")[0]
            why.setdefault(reason, []).append(sig_digits(r["_P0"]))
        text += (
            " At the others the exact solve did not verify, and T_min is the verified energy-optimal flight "
            "just above the shortest unverified minimum time (an upper bound): "
            + "; ".join(f"P0 = {', '.join(v)}: {k}" for k, v in why.items())
            + "."
        )
    return text


def _window_state(r) -> str:
    """A window case that is not feasible: "empty" when the search found no feasible
    flight time, else its state (a timeout, an error)."""
    state = state_text(r)
    return "empty" if state == NO_FLIGHT_TIME else state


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
        c = g[g["_state"].str.startswith("converged")]
        screened = g[g["_state"] == SCREENED_STATUS]
        f = g[(g["_state"] != "verified") & ~g["_state"].str.startswith("converged") & (g["_state"] != SCREENED_STATUS)]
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
    _plain_log(ax.yaxis)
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


def _fig6_section(st: Study, figdir: Path) -> Section:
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
        path = _save(fig, figdir / "fig-6-cost-P0.png", _cost_legend([v[1] for v, _ in series]), bottom=0.16)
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
                "converged, not verified": int(g["_state"].str.startswith("converged").sum()),
                "infeasible / failed": int(len(g) - len(v) - g["_state"].str.startswith("converged").sum()),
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


def _fig7_section(st: Study, figdir: Path) -> Section:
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
        _plain_log(ax.xaxis)
        ax.set_xlabel("flight time T (s)")
        ax.set_title("J against T at P0 = 0 (Fig. 7 analogue)")
        path = _save(fig, figdir / "fig-7-cost-T.png", _cost_legend([v[0] for v, _ in series], extra), bottom=0.18)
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


def _fig8_section(st: Study, figdir: Path) -> Section:
    sec = Section("figures-8-9", "Figures 8-9: toe height for several flight times, and the posture at T = 0.1 s")
    rows = fig8_rows(st)
    if rows.empty:
        sec.paragraphs.append(missing_text("fig8", "toe height against time"))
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
            if ax.get_legend_handles_labels()[0]:  # a subset (the quick look) may leave a panel empty
                ax.legend(loc="best", fontsize=7)
        fig.suptitle("Toe height over the flight at P0 = 0 (Fig. 8 analogue); ground h = 0")
        path = _save(fig, figdir / "fig-8-toe.png")
    sec.figures.append(
        Figure(
            path,
            "Toe height above the ground against time for each flight time, without and with "
            "the constraint h(t) ≥ 0, and the first 0.03 s enlarged. Dashed: converged but "
            "not verified; cases that failed have no curve and are named in the legend.",
            "fig-8-toe",
            original=paper_box("8-9"),
        )
    )
    table, classes = [], []
    base = {r["_T"]: r for _, r in rows[~rows["_clear"]].iterrows()}
    for _, r in rows.iterrows():
        b = base.get(r["_T"])
        extra = (
            num(r["cost"]) - num(b["cost"])
            if r["_clear"] and b is not None and is_true(r["verified"]) and is_true(b["verified"])
            else math.nan
        )
        table.append(
            {
                "T (s)": r["_T"],
                "toe clearance": "yes" if r["_clear"] else "no",
                "state": state_text(r),
                "J (rad^2/s), verified only": num(r["cost"]) if is_true(r["verified"]) else math.nan,
                "lowest toe height (mm)": 1000 * num(r.get("toe_min_m")),
                "penetration depth (mm)": 1000 * num(r.get("penetration_depth_m")),
                "penetration duration (s)": num(r.get("penetration_duration_s")),
                "extra J of the clearance (rad^2/s)": extra,
            }
        )
        classes.append(row_class(r))
    extras = [e for e in (t["extra J of the clearance (rad^2/s)"] for t in table) if not math.isnan(e)]
    lows = rows[flag(rows["verified"]) & ~rows["_clear"]]
    if len(lows):
        sec.paragraphs.append(
            f"Without the constraint the lowest toe point inside the flight is "
            f"{1000 * lows['toe_min_m'].min():.2f} mm "
            f"above the ground over the {len(lows)} verified flight times"
            + (
                f"; the constraint h(t) ≥ 0 is then inactive and changes J by at most {max(map(abs, extras)):.1g} "
                f"rad^2/s (solver tolerance) on {len(extras)} verified pairs"
                if extras
                else ""
            )
            + "."
        )
    sec.tables.append(
        table_html(
            pd.DataFrame(table),
            caption="Ground penetration and the clearance's cost "
            "(lowest toe height inside the flight, from 2001 points)",
            table_id="tab-fig8",
            row_classes=classes,
        )
    )
    _fig9(st, rows, figdir, sec)
    sec.paragraphs += [t for t in [branch_text(rows, "Figures 8-9")] if t]
    return sec


def _early_max(st: Study, r, t_end: float) -> float:
    """Highest toe point (m) before ``t_end`` of a case that has a curve, else 0."""
    traj = st.trajectory(r["case"]) if state_text(r) in ("verified", "converged, NOT verified") else None
    if traj is None:
        return 0.0
    t = np.asarray(traj["t_dense"])
    return float(np.max(np.asarray(traj["toe_dense"])[t <= t_end]))


def _toe_curve(ax, st: Study, r, colour, scale: float) -> None:
    """One case's toe height (``scale``: m to the axis unit); a failed case only in the legend."""
    state = state_text(r)
    traj = st.trajectory(r["case"]) if state in ("verified", "converged, NOT verified") else None
    if traj is None:
        ax.plot([], [], "x", color=colour, label=f"T = {r['_T']:g} s: {state} (no curve)")
        return
    ls = "-" if state == "verified" else "--"
    ax.plot(
        traj["t_dense"],
        scale * np.asarray(traj["toe_dense"]),
        ls,
        color=colour,
        lw=1.3,
        label=f"T = {r['_T']:g} s" + ("" if state == "verified" else " (NOT verified)"),
    )


def _fig9(st: Study, rows: pd.DataFrame, figdir: Path, sec: Section) -> None:
    short = rows[np.isclose(rows["_T"], SHORTEST_PAPER_T_S)]
    drawn = [(r, st.trajectory(r["case"])) for _, r in short.iterrows() if state_text(r) == "verified"]
    drawn = [(r, t) for r, t in drawn if t is not None]
    if not drawn:
        sec.paragraphs.append(f"No verified T = {SHORTEST_PAPER_T_S:g} s case in group fig8, so Fig. 9 is not redrawn.")
        return
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, len(drawn), figsize=(5.5 * len(drawn), 4.0), squeeze=False)
        for ax, (r, traj) in zip(axes[0], drawn):
            sc = st.scenario(r["case"])
            stick_figure_axes(ax, sc, traj["t_dense"], traj["x_dense"], float(traj["t_dense"][-1]))
            ax.set_title(
                ("with" if r["_clear"] else "without") + f" toe clearance: J = {num(r['cost']):.5g} rad$^2$/s, verified"
            )
        fig.suptitle(f"Posture over the flight at T = {SHORTEST_PAPER_T_S:g} s, P0 = 0 (Fig. 9 analogue)")
        path = _save(fig, figdir / "fig-9-posture.png")
    sec.figures.append(
        Figure(
            path,
            f"Postures over the T = {SHORTEST_PAPER_T_S:g} s flight at P0 = 0 with "
            "unbounded rates, the ballistic centre-of-mass path, the toe path and the ground.",
            "fig-9-posture",
        )
    )
