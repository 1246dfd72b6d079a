"""The paper report's Figure 5: the feasible flight-time window against P0, with its tables."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from studies.feasibility import DEFAULT_T_CAP
from studies.records import NO_FLIGHT_TIME, flag

from ..document import Figure, Section, table_html
from ..figures import STYLE
from .original import paper_box
from .plotting import plain_log, save_figure
from .study import Study, num, p0_value
from .text import (
    branch_text,
    cap_text,
    extreme_by,
    missing_text,
    seven_digits,
    sig_digits,
    state_text,
    switches_text,
    umax_text,
)

# pyplot after ..figures, which selects the file-only backend first.
import matplotlib.pyplot as plt  # noqa: E402,I001

__all__ = ["fig5_section"]

_FAILED_COLOUR = "tab:red"
#: How the texts write an arc structure (:meth:`studies.feasibility.arcs.ArcStructure.text`).
_ARC_NOTATION = "a phase each, one symbol a rate, u1 then u2: + on the upper bound, - on the lower, 0 between them"


def fig5_section(st: Study, figdir: Path) -> Section:
    """Figure 5 redrawn (the feasible flight-time window against P0) into ``figdir``, with its tables."""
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
    cap = DEFAULT_T_CAP if math.isnan(cap) else cap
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
        plain_log(ax.yaxis)
        ax.set_xlabel("P0 (kg m$^2$/s)")
        ax.set_ylabel("flight time T (s)")
        ax.set_title(f"Feasible flight times at u_max = {umax_text(u)} (Fig. 5 analogue)")
        ax.legend(loc="upper right")
        path = save_figure(fig, figdir / "fig-5-window.png")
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
    by = extreme_by(rows)
    exact = ok & (by == "min. time")
    finite = ok & ~capped & pd.to_numeric(rows["T_max"], errors="coerce").notna()
    df = pd.DataFrame(
        {
            "P0 (kg m^2/s)": rows["_P0"],
            "T_min (s)": [seven_digits(v) if o else "–" for v, o in zip(rows["T_min"], ok)],
            "by": by.where(ok, ""),
            "T_max": [
                cap_text(r.get("T_max"), r.get("T_max_capped"), r.get("window_T_cap")) for _, r in rows.iterrows()
            ],
            "T_max by": extreme_by(rows, "max").where(finite, ""),
            "window": ["feasible" if o else _window_state(r) for o, (_, r) in zip(ok, rows.iterrows())],
        }
    )
    sec.tables.append(
        table_html(
            df,
            caption="Flight-time window per P0 (empty: no feasible flight time; the "
            f"solvers' statuses are in {st.result.study.name}_cases.csv). T_min by "
            '"min. time": a verified minimum-time flight; by "energy": a verified '
            "energy-optimal flight just above an unverified minimum time, an upper bound. "
            'T_max by "max. time": a verified maximum-time flight; by "energy": a verified '
            "energy-optimal flight just below an unverified maximum time, a lower bound",
            table_id="tab-fig5",
            row_classes=["" if o else "failed" for o in ok],
            fold=3,
        )
    )
    sec.paragraphs.append(_exact_text(rows, ok, exact))
    sec.paragraphs += [t for t in [_kinematic_text(rows, ok)] if t]
    sec.tables += _switch_table(
        rows,
        "min",
        ok,
        "The control switches of each verified shortest flight: where a joint rate reaches or "
        'leaves its bound (by "min. time": where the NLP put the free knots, or the junctions of the '
        'phases where the minimum time was solved on its arcs; by "energy": the switches of the '
        "confirming energy-optimal flight)",
        "tab-fig5-switches",
    )
    sec.paragraphs.append(_max_text(rows, finite))
    sec.tables += _switch_table(
        rows,
        "max",
        finite,
        'The control switches of each verified longest flight below the cap (by "max. time": the '
        'junctions of the phases of the maximum time solved on its arcs; by "energy": the switches of '
        "the confirming energy-optimal flight)",
        "tab-fig5-max-switches",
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
    arcs = exact & rows.get("window_min_arcs", pd.Series("", index=rows.index)).fillna("").astype(bool)
    text = (
        f"T_min is a verified minimum-time flight at {n_exact} of the {n_ok} feasible P0 values: the "
        "minimum-time problem solved on an adaptive mesh with a free knot at each switch, so that the NLP "
        "places the junctions, and re-integrated with its own control."
    )
    if arcs.any():
        text += (
            f" At P0 = {', '.join(sig_digits(v) for v in rows.loc[arcs, '_P0'])} free knots did not verify (a rate "
            "off both bounds on part of the flight, which one mesh cannot represent), and the minimum time was "
            "solved on its arcs instead: one phase of free duration per arc, each rate fixed on its bound or "
            f"free between them (the arcs, {_ARC_NOTATION}; "
            + "; ".join(
                f"P0 = {sig_digits(p0)}: {a}" for p0, a in zip(rows.loc[arcs, "_P0"], rows.loc[arcs, "window_min_arcs"])
            )
            + ")."
        )
    rest = rows[ok & ~exact]
    if len(rest):
        why = {}
        for _, r in rest.iterrows():
            # The first clause says why (the rest repeats it for the other checks).
            reason = str(r.get("window_min_exact") or "the exact solve did not run").split(";")[0]
            why.setdefault(reason, []).append(sig_digits(r["_P0"]))
        text += (
            " At the remaining P0 no minimum-time solve verified, and T_min is the verified "
            "energy-optimal flight just above the shortest unverified minimum time (an upper bound); the exact "
            "solve ended: " + "; ".join(f"P0 = {', '.join(v)}: {k}" for k, v in why.items()) + "."
        )
        cand = pd.to_numeric(rest.get("window_min_candidate_t_final"), errors="coerce")
        gap = (pd.to_numeric(rest["T_min"], errors="coerce") / cand - 1.0).dropna()
        if len(gap):
            text += (
                f" Those flights lie at most {sig_digits(gap.max(), 2)} (relative) above the shortest converged "
                "minimum time, which is itself no proof of a shorter flight."
            )
    return text


def _switch_table(rows: pd.DataFrame, which: str, keep: pd.Series, caption: str, table_id: str) -> list:
    """The switch times of the kept rows' verified T_min (``which="min"``) or T_max
    (``"max"``) as a one-table list; empty where no kept row lists any."""
    col = f"window_{which}_switch_times"
    listed = keep & rows.get(col, pd.Series("", index=rows.index)).fillna("").astype(bool)
    if not listed.any():
        return []
    sw, T = rows[listed], f"T_{which}"
    df = pd.DataFrame(
        {
            "P0 (kg m^2/s)": sw["_P0"],
            f"{T} (s)": [seven_digits(v) for v in sw[T]],
            "by": extreme_by(rows, which)[listed],
            "switches (s)": [switches_text(v) for v in sw[col]],
        }
    )
    return [table_html(df, caption=caption, table_id=table_id, fold=2)]


def _max_text(rows: pd.DataFrame, finite: pd.Series) -> str:
    """How each T_max below the cap was found: a verified maximum-time flight on its arcs,
    or the energy confirmation below an unverified maximum time."""
    by = extreme_by(rows, "max")
    exact = finite & (by == "max. time")
    arcs = exact & rows.get("window_max_arcs", pd.Series("", index=rows.index)).fillna("").astype(bool)
    text = (
        f"T_max lies below the cap at {int(finite.sum())} P0 values, and is a verified maximum-time flight at "
        f"{int(exact.sum())} of them"
    )
    if arcs.any():
        text += (
            ": the maximum-time problem solved on the arcs of the longest converged flight, one phase of free "
            "duration per arc, each rate fixed on its bound or free between them, so that the NLP places "
            f"the junctions (the arcs, {_ARC_NOTATION}; "
            + "; ".join(
                f"P0 = {sig_digits(p0)}: {a}" for p0, a in zip(rows.loc[arcs, "_P0"], rows.loc[arcs, "window_max_arcs"])
            )
            + ")"
        )
    text += "."
    rest = rows[finite & (by == "energy")]
    if len(rest):
        cand = pd.to_numeric(rest.get("window_max_candidate_t_final"), errors="coerce")
        gap = (1.0 - pd.to_numeric(rest["T_max"], errors="coerce") / cand).dropna()
        text += (
            f" At P0 = {', '.join(sig_digits(v) for v in rest['_P0'])} no maximum-time solve verified (on the "
            "fixed mesh its bang-bang rates overshoot the bound between nodes; on its arcs it missed the "
            "landing), and T_max is the verified energy-optimal flight just below the longest unverified "
            "maximum time, a lower bound on the longest flight"
            + (f", at most {sig_digits(gap.max(), 2)} (relative) below it" if len(gap) else "")
            + "."
        )
    return text


#: A T_min this close to the kinematic bound (relative) is that bound.
KINEMATIC_REL = 1e-6


def kinematic_min_time(r: pd.Series) -> float:
    """The shortest flight any control allows, s: the joint that moves furthest at its full
    rate the whole flight, ``max(|dth12|, |dth23|) / u_max``.

    The model's joint equations are ``dth12/dt = u1`` and ``dth23/dt = u2`` with
    ``|u_i| <= u_max`` (docs/model.md), so no flight is shorter, whatever P0 is."""
    turn = max(abs(num(r[f"xT_{j}_deg"]) - num(r[f"x0_{j}_deg"])) for j in ("th12", "th23"))
    return math.radians(turn) / num(r["u_max"])


def _kinematic_text(rows: pd.DataFrame, ok: pd.Series) -> str:
    """The P0 values whose T_min is the kinematic bound, said as such (a plateau of equal
    T_min there is physics, not a solver artefact); "" where none is."""
    at = [
        (r["_P0"], kinematic_min_time(r))
        for o, (_, r) in zip(ok, rows.iterrows())
        if o and abs(num(r["T_min"]) - kinematic_min_time(r)) <= KINEMATIC_REL * kinematic_min_time(r)
    ]
    if not at:
        return ""
    return (
        f"At P0 = {', '.join(sig_digits(p) for p, _ in at)} T_min is the kinematic bound "
        f"{seven_digits(at[0][1])} s: the joint that turns furthest moves at its full rate for the whole flight "
        "(dth12/dt = u1, dth23/dt = u2, |u| ≤ u_max), so no control gives a shorter flight, whatever the momentum."
    )


def _window_state(r) -> str:
    """A window case that is not feasible: "empty" when the search found no feasible
    flight time, else its state (a timeout, an error)."""
    state = state_text(r)
    return "empty" if state == NO_FLIGHT_TIME else state
