"""The paper report's Figures 8 and 9: the toe height for several flight times, and the posture of the shortest."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from studies.records import flag, is_true

from ..document import Figure, Section, table_html
from ..figures import STYLE, stick_figure_axes
from .data import SHORTEST_PAPER_T_S, STRIKE_WINDOW_S, fig8_rows
from .original import paper_box
from .plotting import save_figure
from .study import Study, converged_unverified, num
from .text import branch_text, missing_text, row_class, state_text

# pyplot after ..figures, which selects the file-only backend first.
import matplotlib.pyplot as plt  # noqa: E402,I001

__all__ = ["fig8_section"]


def fig8_section(st: Study, figdir: Path) -> Section:
    """Figures 8 and 9 redrawn (toe heights, the shortest flight's postures) into ``figdir``, with the table."""
    rows = fig8_rows(st)
    shortest = f", and the posture at T = {min(rows['_T']):g} s" if not rows.empty else ""
    sec = Section("figures-8-9", "Figures 8-9: toe height for several flight times" + shortest)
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
        axes[2].axvspan(0, STRIKE_WINDOW_S, color="tab:red", alpha=0.06, label=f"first {STRIKE_WINDOW_S:g} s")
        axes[2].set_title(f"first {1.5 * STRIKE_WINDOW_S:g} s, without the constraint")
        axes[2].set_xlabel("t (s)")
        axes[2].set_ylabel("toe height h (mm)")
        for ax in axes:
            ax.axhline(0.0, color="k", lw=1.2)
            if ax.get_legend_handles_labels()[0]:  # a subset (the quick look) may leave a panel empty
                ax.legend(loc="best", fontsize=7)
        fig.suptitle("Toe height over the flight at P0 = 0 (Fig. 8 analogue); ground h = 0")
        path = save_figure(fig, figdir / "fig-8-toe.png")
    sec.figures.append(
        Figure(
            path,
            "Toe height above the ground against time for each flight time, without and with "
            f"the constraint h(t) ≥ 0, and the first {1.5 * STRIKE_WINDOW_S:g} s enlarged. Dashed: converged but "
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
    traj = st.trajectory(r["case"]) if is_true(r["verified"]) or converged_unverified(r) else None
    if traj is None:
        return 0.0
    t = np.asarray(traj["t_dense"])
    return float(np.max(np.asarray(traj["toe_dense"])[t <= t_end]))


def _toe_curve(ax, st: Study, r, colour, scale: float) -> None:
    """One case's toe height (``scale``: m to the axis unit); a failed case only in the legend."""
    state = state_text(r)
    traj = st.trajectory(r["case"]) if is_true(r["verified"]) or converged_unverified(r) else None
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
        path = save_figure(fig, figdir / "fig-9-posture.png")
    sec.figures.append(
        Figure(
            path,
            f"Postures over the T = {SHORTEST_PAPER_T_S:g} s flight at P0 = 0 with "
            "unbounded rates, the ballistic centre-of-mass path, the toe path and the ground.",
            "fig-9-posture",
        )
    )
