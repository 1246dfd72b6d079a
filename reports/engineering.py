"""The method comparison's sections for an engineer choosing a transcription: what to use and what it costs.

What :mod:`reports.comparison` does not answer by itself: which method and mesh to
use at a given accuracy (:mod:`reports.recommend`), what the build and the timing
are worth (repeats, CPU steal), how accurate the reference is, and how robust each
method is to its initial guess; and the cases' CSV. Every number comes from the
study's rows (:class:`reports.comparison_data.ScenarioCases`); nothing is solved here.
:mod:`reports.trajectories` adds the sections drawn from the trajectories.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from studies.records import is_missing

from . import comparison_data as data
from .cases import METHODS_CASES, write_cases
from .document import Figure, Section, table_html
from .figures import STYLE
from .formatting import count_cell, error_text, exp_text, number_cell
from .recommend import TARGETS, call_time, recommend

__all__ = [
    "write_cases_csv",
    "recommendation_section",
    "timing_section",
    "reference_section",
    "robustness_section",
    "STEAL_WARN",
    "MIN_REPEATS",
]

#: A case whose share of stolen CPU time exceeds this gets a visible warning: its times
#: measure the machine's other guests as much as the solver.
STEAL_WARN = 0.05

#: Timed repeats a case needs for its minimum and median to mean something.
MIN_REPEATS = 5


def _seconds(v) -> str:
    return f"{v:.3g} s" if data.finite(v) else "unknown"


# ---------------------------------------------------------------- the CSV


def write_cases_csv(scenarios: list[data.ScenarioCases], path: Path) -> Path:
    """``NAME_cases.csv``: every case, timed and robustness alike, in the columns of
    :data:`reports.cases.METHODS_CASES`."""
    frames = []
    for sc in scenarios:
        for rows in (sc.rows, sc.robust):
            if rows.empty:
                continue
            frames.append(
                rows.assign(
                    scenario=sc.label,
                    cost_error=rows["err"],
                    solve_time_median_s=rows["t_med"],
                    solve_time_min_s=rows["t_min"],
                    starts_success_rate=data.column(rows, "success_rate"),
                    starts_verified_rate=data.column(rows, "verified_rate"),
                )
            )
    df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(METHODS_CASES))
    if len(df):  # the verified configurations first, in the study's order within each
        df = df.sort_values("verified", ascending=False, kind="stable", key=lambda v: v.fillna(False).astype(bool))
    return write_cases(df, METHODS_CASES, path)


# ---------------------------------------------------------------- recommendation


def recommendation_section(scenarios: list[data.ScenarioCases]) -> Section:
    """Per scenario and accuracy target, the fastest and the most robust verified case."""
    paragraphs = [
        "For each accuracy target, the fastest and the most robust case that reaches it. Only verified cases "
        "count; the reference does not compete. Fastest: the shortest time to a verified answer (median solve "
        "time plus the verification), the build shown beside it since a sweep pays it once per NLP structure. "
        "Most robust: the highest share of verified solves from the perturbed starts of the robustness groups "
        "(same method and mesh), ties to the faster. A dash: no verified case reaches the target, or none that "
        "reaches it was run from perturbed starts. The accuracy is measured against the reference, so it is "
        "only as good as the reference's own (see 'The reference's accuracy')."
    ]
    tables = []
    for sc in scenarios:
        if sc.reference is None or not sc.reference["verified"]:
            paragraphs.append(f"{sc.label}: no verified reference, so no recommendation.")
            continue
        records = []
        for choice in recommend(sc.rows, TARGETS):
            f, r = choice.fastest, choice.robust
            records.append(
                {
                    "target": exp_text(choice.target),
                    "fastest verified": None if f is None else data.case_name(f),
                    "time (s)": None if f is None else f"{float(call_time(f.to_frame().T).iloc[0]):.3g}",
                    "build (s)": None if f is None else number_cell(f.get("build_time_s"), ".3g"),
                    "error": None if f is None else error_text(f["err"]),
                    "most robust": None if r is None else data.case_name(r),
                    "verified starts": None if r is None else f"{r['verified_rate']:.0%} of {int(r['n_starts'])}",
                    "its time (s)": None if r is None else f"{float(call_time(r.to_frame().T).iloc[0]):.3g}",
                    "its error": None if r is None else error_text(r["err"]),
                    "candidates": str(choice.candidates),
                }
            )
        tables.append(
            table_html(
                pd.DataFrame(records),
                caption=f"Recommendation, {sc.label}",
                table_id=f"table-recommend-{sc.slug}",
                classes="data wide",
            )
        )
    return Section("recommendation", "Recommendation", paragraphs, tables=tables)


# ---------------------------------------------------------------- timing


def _build_figure(sc, colours, markers, path: Path) -> int:
    """Build time against the mesh's nodes, per method; returns the cases drawn."""
    rows = sc.rows
    built = rows[
        np.isfinite(pd.to_numeric(data.column(rows, "build_time_s"), errors="coerce"))
        & (pd.to_numeric(data.column(rows, "build_time_s"), errors="coerce") > 0)
        & np.isfinite(rows["total_nodes"])
    ]
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(7.6, 3.8))
        for method, g in built.groupby("kind", sort=False):
            ax.plot(
                g["total_nodes"], g["build_time_s"], markers[method], color=colours[method], ls="none", label=method
            )
            ax.plot(g["total_nodes"], g["t_med"], markers[method], mfc="none", mec=colours[method], ls="none")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("nodes of the whole mesh")
        ax.set_ylabel("time (s)")
        ax.set_title(f"{sc.label}\nfilled: build; hollow: median solve", fontsize=9)
        if not built.empty:
            ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0))
        fig.tight_layout()
        fig.savefig(path)
        plt.close(fig)
    return len(built)


def timing_section(scenarios: list[data.ScenarioCases], colours: dict, markers: dict, figdir: Path) -> Section:
    """What the times are worth: the repeats, the CPU steal, the build against the solve (figures to ``figdir``)."""
    rows = pd.concat([sc.rows for sc in scenarios], ignore_index=True)
    steal = pd.to_numeric(data.column(rows, "cpu_steal"), errors="coerce")
    repeats = pd.to_numeric(data.column(rows, "repeats"), errors="coerce")
    paragraphs = [
        f"Every timed case is solved {count_cell(repeats.min()) if repeats.notna().any() else 'an unknown number of'}"
        f"{'' if repeats.min() == repeats.max() else ' to ' + str(count_cell(repeats.max()))} times from the same "
        "guess; the tables give the minimum (the machine's best) and the median (its typical) solve time, which "
        "excludes the build (the first call's NLP construction, paid once per problem structure and reused by "
        "later solves) and the verification (timed once). The CPU steal of each case is the share of CPU time "
        "the hypervisor gave to other guests while its repeats ran (/proc/stat); the machine load of other "
        "processes is not recorded, so compare cases within one run."
    ]
    warnings = []
    if repeats.notna().any() and repeats.min() < MIN_REPEATS:
        few = rows[repeats < MIN_REPEATS]
        warnings.append(
            f"{len(few)} case(s) timed with fewer than {MIN_REPEATS} repeats (e.g. "
            f"{data.case_name(few.iloc[0])}, {count_cell(few.iloc[0].get('repeats'))}): their "
            "minimum and median are not robust."
        )
    if steal.notna().any():
        paragraphs.append(
            f"CPU steal over the timed cases: median {100 * steal.median():.2f} %, largest {100 * steal.max():.2f} %."
        )
        high = rows[steal > STEAL_WARN]
        if not high.empty:
            listed = ", ".join(f"{data.case_name(r)} ({100 * r['cpu_steal']:.1f} %)" for _, r in high.iterrows())
            warnings.append(
                f"CPU steal above {100 * STEAL_WARN:g} % in {len(high)} case(s): {listed}. Their "
                "times are inflated by other guests of the machine; rerun them on a quiet machine "
                "before relying on them."
            )
    else:
        warnings.append(
            "No CPU steal recorded (a store written before it was, or not Linux): the times "
            "cannot be checked for a loaded machine."
        )
    figures = []
    for sc in scenarios:
        fig_id = f"fig-build-{sc.slug}"
        path = figdir / f"{fig_id}.png"
        if _build_figure(sc, colours, markers, path):
            figures.append(
                Figure(
                    path,
                    f"Build time (filled) and median solve time (hollow) against the mesh's "
                    f"nodes, {sc.label}. Cases whose NLP was reused (build 0) are not drawn.",
                    fig_id,
                )
            )
        ratio = (sc.rows["build_time_s"] / sc.rows["t_med"]) if "build_time_s" in sc.rows else pd.Series(dtype=float)
        ratio = ratio[np.isfinite(ratio) & (ratio > 0)]
        if not ratio.empty:
            worst = sc.rows.loc[ratio.idxmax()]
            paragraphs.append(
                f"{sc.label}: the build takes longer than the median solve in {int((ratio > 1).sum())} "
                f"of {len(ratio)} built cases; at most {ratio.max():.3g} times longer "
                f"({data.case_name(worst)}: build {_seconds(worst['build_time_s'])}, solve "
                f"{_seconds(worst['t_med'])})."
            )
    return Section("timing", "Timing: build, repeats and the machine", paragraphs, figures=figures, warnings=warnings)


# ---------------------------------------------------------------- the reference


def _max_difference(traj, ref_traj, key: str) -> float:
    """Largest ``|v(t) - v_ref(t)|`` over the case's dense grid, the reference's dense
    sample interpolated there; NaN where either lacks it."""
    t, v = data.dense_samples(traj, key)
    t_ref, v_ref = data.dense_samples(ref_traj, key)
    if t is None or t_ref is None or v.ndim != 2 or v_ref.ndim != 2 or v.shape[1] != v_ref.shape[1]:
        return np.nan
    interp = np.column_stack([np.interp(t, t_ref, v_ref[:, i]) for i in range(v_ref.shape[1])])
    return float(np.max(np.abs(v - interp)))


def _stated_accuracy(ref: pd.Series) -> str:
    tol = ref.get("tol")  # the typed option column: missing where the case gives none
    tol = data.option_default(ref["method"], "tol") if is_missing(tol) else tol
    what = (
        (
            f"solve_bvp's tolerance {tol:g} on the boundary-value residual"
            if ref["method"] == "indirect"
            else f"the solver tolerance {tol:g}"
        )
        if data.finite(tol)
        else "an unknown solver tolerance"
    )
    checks = [
        f"{name} {error_text(ref.get(col))}"
        for name, col in (
            ("cost error", "cost_error"),
            ("terminal error", "terminal_error"),
            ("state deviation", "max_state_deviation"),
        )
        if data.finite(ref.get(col))
    ]
    return f"stated: {what}" + (f"; its own verification: {', '.join(checks)}" if checks else "")


def _resolution_sentence(agreement: float) -> str:
    """What an agreement of two independent solutions says about the targets: unless
    their errors cancel, the reference's own cost error is at most about the agreement
    plus the direct solution's error, so a target looser than it is resolved."""
    resolved = [t for t in TARGETS if t > agreement]
    if not resolved:
        return (
            f"No target is resolved: the reference and the closest direct solution differ by more than "
            f"{exp_text(min(TARGETS))}."
        )
    return (
        f"Two independent solutions agree within {error_text(agreement)}, so (barring errors that cancel) the "
        f"reference's own cost error is of that order or smaller, and the targets down to "
        f"{exp_text(min(resolved))} are resolved against it."
    )


def reference_section(scenarios: list[data.ScenarioCases]) -> Section:
    """How accurate each scenario's reference is: stated, and measured against the direct solutions."""
    paragraphs = [
        "Every cost error in this report is against the scenario's reference, so the reference's own accuracy "
        "bounds what the report can resolve. Stated: the tolerance the reference was solved to and its own "
        "verification figures. Measured: its agreement with the finest verified direct solution (the "
        "highest-order method on the largest mesh), in cost (relative), states (rad) and controls (rad/s) on "
        "the dense grid, and with the closest verified direct solution in cost."
    ]
    for sc in scenarios:
        ref = sc.reference
        if ref is None:
            paragraphs.append(f"{sc.label}: no reference.")
            continue
        rows = sc.rows
        direct = rows[
            rows["verified"] & ~rows["is_reference"] & (rows["method"] != ref["method"]) & np.isfinite(rows["err"])
        ]
        text = f"{sc.label}: reference {data.case_name(ref)}; {_stated_accuracy(ref)}."
        if direct.empty:
            text += " Measured: no other verified solution to compare with."
        else:
            finest = data.finest_row(direct)
            closest = direct.loc[direct["err"].idxmin()]
            text += (
                f" Measured: the finest verified direct solution, {data.case_name(finest)}, agrees to "
                f"{error_text(finest['err'])} in cost, {error_text(_max_difference(finest['traj'], ref['traj'], 'x'))} "
                f"rad in the states and {error_text(_max_difference(finest['traj'], ref['traj'], 'u'))} rad/s in "
                f"the controls; the closest in cost, {data.case_name(closest)}, to {error_text(closest['err'])}. "
                + _resolution_sentence(float(closest["err"]))
            )
        paragraphs.append(text)
    return Section("reference-accuracy", "The reference's accuracy", paragraphs)


# ---------------------------------------------------------------- robustness


def robustness_section(scenarios: list[data.ScenarioCases]) -> Section:
    """Per robustness configuration, the shares of its perturbed starts that converged and verified."""
    records, classes = [], []
    for sc in scenarios:
        for _, r in sc.robust.iterrows():
            records.append(
                {
                    "scenario": sc.label,
                    "method and mesh": data.case_name(r),
                    "perturbed starts": count_cell(r["n_starts"]),
                    "converged": f"{r['success_rate']:.0%}" if data.finite(r["success_rate"]) else None,
                    "verified": f"{r['verified_rate']:.0%}" if data.finite(r["verified_rate"]) else None,
                    "distinct verified optima": count_cell(r.get("distinct_optima")),
                    "kept: cost error": error_text(r["err"]) if r["verified"] else "none verified",
                }
            )
            classes.append("" if data.finite(r["verified_rate"]) and r["verified_rate"] == 1 else "warn")
    n = int(max((sc.robust["n_starts"].max() for sc in scenarios if not sc.robust.empty), default=0))
    text = (
        "Each configuration below is solved from the straight-line guess and from "
        f"{n if n else 'K'} perturbed starts (studies/starts.py: the straight line plus a random smooth bump "
        "in each state, seeded by the case, with matching controls). Converged and verified: the shares of the "
        "perturbed starts that did; distinct verified optima: how many different verified costs all its "
        "starts found (more than one: local optima); kept: the best verified start's cost error against the "
        "reference. Shaded: some perturbed start did not verify."
    )
    if not records:
        return Section(
            "robustness",
            "Robustness to the initial guess",
            [text, "This study has no robustness cases (groups with multistart > 0)."],
        )
    return Section(
        "robustness",
        "Robustness to the initial guess",
        [text],
        tables=[
            table_html(
                pd.DataFrame(records),
                caption="Success and verification from perturbed starts",
                table_id="table-robustness",
                row_classes=classes,
            )
        ],
    )
