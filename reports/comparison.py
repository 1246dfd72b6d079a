"""The method comparison report: every method on every scenario of a study, from stored results.

For each scenario (identified by the rows' scenario columns, not by group names) the
report gives a table of all cases, the cost error against node count, the cost error
against solve time with its Pareto front, and a short generated summary of which
method reaches a given accuracy fastest; :mod:`reports.engineering` adds the
recommendation, timing, reference-accuracy, plateau, trajectory and robustness
sections and writes ``NAME_cases.csv``. Nothing here solves anything: the numbers
and trajectories come from the study's store.

Cases of groups with ``multistart`` > 0 are the robustness cases: they are kept apart
(``_Scenario.robust``) and enter only the robustness table and the recommendation's
"most robust" choice, through the configuration (method, mesh and size) they share
with a timed case.

Notes
-----
The accuracy of a case is its relative cost error against the scenario's reference,

    e = |J - J_ref| / max(1, |J_ref|),

scaled as the verification's own cost error (:class:`methods.Verification`). The
reference is the verified indirect (PMP) solution where there is one, else the
verified solution of the highest-ranked method at the most nodes (``Method.rank``).
A scenario without any verified case falls back to its finest converged case and
says so, so that a small study still shows how its methods compare.
"""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.lines import Line2D

from .document import Figure, Section, table_html
from .figures import STYLE
from .comparison_data import (
    _Scenario,
    _case_name,
    _finest,
    _finite,
    _has_costate,
    _own_mesh,
    _scenarios,
    _sorted_rows,
    _why_not_verified,
)
from .recommend import TARGETS, call_time

__all__ = ["sections", "ACCURACY_TARGETS"]

#: Relative cost errors the summary and the recommendation ask about, loosest first.
ACCURACY_TARGETS = TARGETS

#: Height (fraction of the axes) where failed cases are drawn, below every solved point.
_FAILED_Y = 0.03

#: Shorter names of verification figures for a narrow table column.
_SHORT_CHECKS = {"state deviation": "state dev.", "angular_momentum drift": "drift", "path violation": "path"}


def sections(result, figdir: Path) -> list[Section]:
    """The method comparison report's sections, with their figures written to ``figdir``.

    Parameters
    ----------
    result : studies.StudyResult
        A study of ``solve`` cases (other kinds are ignored); any methods, node
        counts and scenarios, including failed cases and cases without trajectories.
    figdir : Path
        Existing folder for the PNG files (the report's ``NAME_files`` folder).

    Returns
    -------
    list of Section
        Summary, per-scenario tables, convergence plots, accuracy against solve time.
    """
    figdir = Path(figdir)
    scenarios = _scenarios(result)
    if not scenarios:
        empty = "This study has no solved cases to compare."
        return [Section("summary", "Summary", [empty])]
    from . import engineering  # it builds on this module's scenarios

    every = pd.concat([s.rows for s in scenarios] + [s.robust for s in scenarios])
    colours, markers = _method_colours(every), _method_markers(every)
    engineering.write_cases_csv(scenarios, figdir.parent / f"{result.study.name}_cases.csv")
    summary = _summary_section(scenarios)
    # The stage folder is built inside the output folder: a suite report already there is linked.
    if (figdir.parent.parent / "suite.html").is_file():
        summary.links.append(("The suite report: performance profiles on problems with known optima", "suite.html"))
    # The reader's order: what to use and the accuracy-against-time figure first, the
    # evidence after, the per-case tables last, in an appendix.
    return [
        engineering.recommendation_section(scenarios),
        _pareto_section(scenarios, colours, markers, figdir),
        summary,
        _convergence_section(scenarios, colours, markers, figdir),
        engineering.timing_section(scenarios, colours, markers, figdir),
        engineering.reference_section(scenarios),
        engineering.plateau_section(scenarios, figdir),
        engineering.trajectories_section(scenarios, colours, markers, figdir),
        engineering.robustness_section(scenarios),
        _tables_section(scenarios),
    ]


# ---------------------------------------------------------------- summary


def _exp(v: float) -> str:
    """``1e-04`` as ``1e-4``."""
    return re.sub(r"e([-+])0*(\d)", r"e\1\2", f"{v:.0e}")


def _targets_text() -> str:
    return " and ".join(_exp(t) for t in ACCURACY_TARGETS)


def _never_verified_sentence(sc: _Scenario) -> str:
    parts = []
    for method, g in sc.rows.groupby("method", sort=False):
        if g["verified"].any():
            continue
        statuses = "; ".join(f"{n} x {s}" for s, n in g["status"].fillna("unknown").astype(str).value_counts().items())
        converged = "all converged" if g["success"].all() else f"{int(g['success'].sum())} of {len(g)} converged"
        finest = _finest(g)
        where = (
            "" if _own_mesh(finest["method"]) or not _finite(finest["nodes"]) else f" at {int(finest['nodes'])} nodes"
        )
        parts.append(
            f"{method} ({len(g)} case{'s' if len(g) != 1 else ''}, {converged}: {statuses}; "
            f"finest{where}: {_why_not_verified(finest)})"
        )
    if not parts:
        return "Every method verified on at least one case."
    return "Never verified: " + "; ".join(parts) + "."


def _never_accurate_sentence(sc: _Scenario) -> str:
    """Methods that verify but whose verified cases all stay above the loosest target:
    verification checks a solution against its own discretisation, not optimality."""
    loosest = max(ACCURACY_TARGETS)
    parts = []
    for method, g in sc.rows[sc.rows["verified"] & ~sc.rows["is_reference"]].groupby("method", sort=False):
        if not (g["err"] <= loosest).any() and np.isfinite(g["err"]).any():
            best = g.loc[g["err"].idxmin()]
            parts.append(f"{method} (best {best['err']:.1e}, {_case_name(best)})")
    if not parts:
        return ""
    return (
        f"Verified but never within {_exp(loosest)} of the reference: "
        + "; ".join(parts)
        + ": a verified solution is consistent with its own discretisation, not necessarily optimal."
    )


def _summary_section(scenarios: list[_Scenario]) -> Section:
    tables = []
    paragraphs = [
        "Accuracy is the relative cost error |J - J_ref| / max(1, |J_ref|) against each scenario's reference: "
        "the verified indirect (PMP) solution where there is one, else the verified solution of the "
        "highest-order method at the most nodes. A case counts as reaching an accuracy only if it also "
        "verified (re-integrating its own control reproduces its final state, cost and momentum within the "
        "verification tolerances, 1e-6 by default). "
        "Times are the median over the timed repeats of the solver call plus the verification's time."
    ]
    for sc in scenarios:
        paragraphs.append(f"{sc.label}: the reference is {sc.reference_text}.")
        if sc.reference is not None and not sc.reference["verified"]:
            paragraphs.append(f"No case verified, so no method counts as reaching {_targets_text()}.")
        elif sc.reference is not None:
            tables.append(_accuracy_table(sc))
            if _never_accurate_sentence(sc):
                paragraphs.append(_never_accurate_sentence(sc))
        paragraphs.append(_never_verified_sentence(sc))
    paragraphs.append(
        "The same methods on a suite of problems with known optima (bang-bang, state-constrained, "
        "singular, free-time, nonlinear and unstable ones, and these two hopper scenarios) are "
        "compared in the suite report (`hopstudy report suite`), linked below when built beside this "
        "one."
    )
    return Section("summary", "Summary", paragraphs, tables=tables)


def _accuracy_table(sc: _Scenario) -> str:
    """Per accuracy target: the fastest verified case that reaches it (median solve plus
    verification, as the recommendation ranks), its error, and each other method's fastest."""
    out = []
    rows = sc.rows
    for target in ACCURACY_TARGETS:
        ok = rows[rows["verified"] & ~rows["is_reference"] & (rows["err"] <= target) & np.isfinite(rows["t_med"])]
        ok = ok.assign(_call=call_time(ok)).sort_values(["_call", "err"], kind="stable") if not ok.empty else ok
        best = ok.iloc[0] if not ok.empty else None
        others = ok.drop_duplicates("method").iloc[1:] if not ok.empty else ok
        out.append(
            {
                "cost error <=": _exp(target),
                "fastest verified case": _case_name(best) if best is not None else None,
                "solve + verify (s)": _seconds(best["_call"]) if best is not None else None,
                "its cost error": _fmt(best["err"], ".1e") if best is not None else None,
                "then (s)": "; ".join(f"{_case_name(r)} ({_seconds(r['_call'])})" for _, r in others.iterrows())
                or None,
            }
        )
    return table_html(
        pd.DataFrame(out),
        caption=f"{sc.label}: the fastest verified case per accuracy target",
        table_id=f"table-accuracy-{sc.slug}",
    )


# ---------------------------------------------------------------- tables


def _fmt(v, spec: str) -> str | None:
    """A number as text, None (rendered as a dash) where it is missing."""
    return format(float(v), spec) if _finite(v) else None


def _count(v) -> str | None:
    return str(int(v)) if _finite(v) else None


def _breakable(text: str) -> str:
    """Solver statuses such as ``Maximum_Iterations_Exceeded`` with a zero-width space
    after each underscore, so a narrow table column can wrap them."""
    return text.replace("_", "_\u200b")


def _success_cell(r: pd.Series) -> str:
    return "yes" if r["success"] else "NO: " + _breakable(str(r.get("status") or "failed"))


def _verified_cell(r: pd.Series) -> str:
    """``yes``, or ``NO`` with the verification figures that failed."""
    if r["verified"]:
        return "yes"
    if r["failed"]:
        return "NO"
    message = str(r.get("verification_message") or "")
    if not message.startswith("failed:"):
        return "NO" + (f": {message}" if message not in ("", "nan", "ok") else "")
    # "failed: terminal error 1.39e-05 > 1e-06; cost error ..." -> "terminal, cost"
    names = [
        re.sub(r"(\s+error)?\s+[-+0-9.eE]+\s*>.*$", "", part.strip())
        for part in message.removeprefix("failed:").split(";")
    ]
    return "NO: " + ", ".join(_SHORT_CHECKS.get(n, n.replace("_", " ")) for n in names if n)


def _mesh_cells(r: pd.Series) -> dict:
    return {"method and mesh": r["label"], "nodes": _count(r["nodes"]), "seg.": _count(r["segments"])}


def _seconds(v) -> str | None:
    return _fmt(v, ".3g")


def _tables(sc: _Scenario) -> list[str]:
    """Two tables per scenario, each narrow enough for a page: what the cases found
    (accuracy and verification), and what they cost (time and size); the verified cases
    first, in the study's order within each."""
    rows = sc.rows.sort_values("verified", ascending=False, kind="stable")
    accuracy, cost = [], []
    for _, r in rows.iterrows():
        size = (
            f"{int(r['n_variables'])} / {int(r['n_constraints'])}"
            if _finite(r.get("n_variables")) and _finite(r.get("n_constraints"))
            else None
        )
        accuracy.append(
            {
                **_mesh_cells(r),
                "verified": _verified_cell(r),
                "cost J (rad^2/s)": _fmt(r["cost"], ".8g"),
                "cost error": "0 (ref.)" if r["is_reference"] else _fmt(r["err"], ".1e"),
                "x(T) error (rad)": _fmt(r.get("terminal_error"), ".1e"),
                "drift (kg m^2/s)": _fmt(r.get("drift_angular_momentum"), ".1e"),
                "costate error (rad/s)": "0 (ref.)"
                if r["is_reference"] and _has_costate(r["traj"])
                else _fmt(r["costate_err"], ".1e"),
            }
        )
        build = r.get("build_time_s")
        cost.append(
            {
                **_mesh_cells(r),
                "success": _success_cell(r),
                "build (s)": "reused" if _finite(build) and build == 0 else _seconds(build),
                "solve median (s)": _seconds(r["t_med"]),
                "solve min (s)": _seconds(r["t_min"]),
                "solve max (s)": _seconds(r["t_max"]),
                "verify (s)": _seconds(r.get("verify_time_s")),
                "rep.": _count(r.get("repeats")),
                "steal": _fmt(100 * r["cpu_steal"], ".1f") + " %" if _finite(r.get("cpu_steal")) else None,
                "iter.": _count(r.get("iterations")),
                "NLP size: var. / con.": size,
            }
        )
    classes = ["" if v else "failed" for v in rows["verified"]]
    return [
        table_html(
            pd.DataFrame(accuracy),
            caption=f"{sc.label}: accuracy and verification. Reference: {sc.reference_text}.",
            table_id=f"table-{sc.slug}",
            row_classes=classes,
        ),
        table_html(
            pd.DataFrame(cost),
            caption=f"{sc.label}: build, solve and verification times, solver iterations and NLP size.",
            table_id=f"table-cost-{sc.slug}",
            row_classes=classes,
            classes="data wide",
        ),
    ]


def _tables_section(scenarios: list[_Scenario]) -> Section:
    has_indirect = any((sc.rows["method"] == "indirect").any() for sc in scenarios)
    text = (
        "Two tables per scenario, every timed case of it in each: what it found, then what it cost. Shaded "
        "rows did not verify; 'verified' then names the "
        "verification figures that failed (state dev.: the state deviation between nodes), and 'success' "
        "the solver status of a case that did not converge. Method and mesh: 'p' one polynomial, 'hK' K equal "
        "segments, 'adaptive' the method's own mesh refinement (nodes and seg. are then the final mesh's: "
        "all its nodes, its segments). Seg.: mesh segments. "
        "Cost error is relative to the scenario's reference (see the caption; its own row reads '0 (ref.)'). "
        "The x(T) error is the terminal re-integration error, the largest difference of the re-integrated "
        "final state from the method's own. Drift: largest deviation of the angular momentum from P0 along "
        "the re-integration. Costate error: largest absolute difference of the method's costate estimate at "
        "its nodes from the reference's costate interpolated there; a dash where the method (or the "
        "reference) gives no costate. Build: the NLP's construction, paid once per problem structure ('reused' "
        "where a built NLP served); solve: the solver call over the timed repeats (rep.); verify: the "
        "re-integration check; steal: the share of CPU time the hypervisor gave other guests during the "
        "repeats. Iter.: solver iterations. NLP size: decision variables / constraints."
    )
    if has_indirect:
        text += (
            " For the indirect method, nodes are the points of solve_bvp's final adaptive mesh and the "
            "NLP size is the size of its final Newton system."
        )
    return Section(
        "scenario-tables",
        "Appendix: per-case results",
        [text],
        tables=[t for sc in scenarios for t in _tables(sc)],
        appendix=True,
    )


# ---------------------------------------------------------------- figures


def _method_colours(rows: pd.DataFrame) -> dict:
    order = list(dict.fromkeys(_sorted_rows(rows)["kind"]))
    cmap = plt.get_cmap("tab10")
    return {m: cmap(i % 10) for i, m in enumerate(order)}


#: Marker shapes, one per method, so that methods are told apart without colour.
_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "p", "h", "*")


def _method_markers(rows: pd.DataFrame) -> dict:
    order = list(dict.fromkeys(_sorted_rows(rows)["kind"]))
    return {m: _MARKERS[i % len(_MARKERS)] for i, m in enumerate(order)}


def _mesh_style(label: str) -> str:
    """Line style of a configuration's mesh: solid one polynomial (or a uniform local
    mesh), dashed 2, dash-dot 4, dotted 8 or more segments; adaptive cases as points."""
    last = label.split()[-1]
    if last == "adaptive":
        return "none"
    if last.startswith("h") and last[1:].isdigit():
        k = int(last[1:])
        return "--" if k <= 2 else "-." if k <= 4 else ":"
    return "-"


def _targets(ax) -> None:
    for target in ACCURACY_TARGETS:
        ax.axhline(target, color="0.5", ls=":", lw=0.9)
        ax.annotate(
            _exp(target),
            (1.0, target),
            xycoords=("axes fraction", "data"),
            xytext=(2, 0),
            textcoords="offset points",
            va="center",
            fontsize=7,
            color="0.4",
        )


def _marker_legend(ax, colours: dict, methods, markers: dict | None = None, meshes: bool = False) -> None:
    markers = markers or {}
    handles = [Line2D([], [], color=colours[m], marker=markers.get(m, "o"), ls="", label=m) for m in methods]
    if meshes:
        handles += [
            Line2D([], [], color="0.3", ls=ls, label=name)
            for ls, name in (("-", "p / uniform"), ("--", "h2"), ("-.", "h4"), (":", "h8"))
        ]
        handles.append(Line2D([], [], color="0.3", marker="o", ms=8, ls="", label="adaptive (large)"))
    handles += [
        Line2D([], [], color="k", marker="o", ls="", label="verified"),
        Line2D([], [], color="k", marker="o", mfc="none", ls="", label="not verified"),
        Line2D([], [], color="k", marker="x", ls="", label="did not converge"),
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.06, 1.0))


def _points(ax, x, y, colour, verified, marker="o", ms=5) -> None:
    """Verified points filled, unverified ones hollow."""
    v = np.asarray(verified, dtype=bool)
    ax.plot(np.asarray(x)[v], np.asarray(y)[v], marker, color=colour, ms=ms, ls="none")
    ax.plot(np.asarray(x)[~v], np.asarray(y)[~v], marker, mfc="white", mec=colour, ms=ms, ls="none")


def _failed_points(ax, x, colour) -> None:
    # y in axes coordinates: below every solved point whatever the error range.
    ax.plot(
        x,
        np.full(len(x), _FAILED_Y),
        "x",
        color=colour,
        ms=6,
        mew=1.5,
        transform=ax.get_xaxis_transform(),
        clip_on=False,
    )


def _drawable(rows: pd.DataFrame):
    """Converged non-reference points with a positive error, and failed cases."""
    solved = rows[~rows["failed"] & ~rows["is_reference"] & (rows["err"] > 0)]
    return solved, rows[rows["failed"]]


def _no_data(ax, text) -> None:
    ax.set_yscale("log")
    ax.set_ylim(1e-10, 1.0)
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="0.4")


def _node_ticks(ax, nodes) -> None:
    ticks = sorted({int(n) for n in nodes if _finite(n) and n > 0})
    if ticks:
        ax.set_xscale("log", base=2)
        ax.set_xticks(ticks)
        ax.set_xticklabels([str(t) for t in ticks])
        ax.minorticks_off()


def _convergence_figure(sc: _Scenario, colours: dict, markers: dict, path: Path) -> int:
    """Cost error against all nodes of the mesh, one line per method and mesh; returns
    how many cases could not be drawn."""
    rows = sc.rows
    solved, failed = _drawable(rows)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(7.6, 4.4))
        for label, g in solved.groupby("label", sort=False):
            g = g[np.isfinite(g["total_nodes"])].sort_values("total_nodes")
            method, style = g["kind"].iloc[0] if len(g) else "", _mesh_style(label)
            if g.empty:
                continue
            if style != "none":
                ax.plot(g["total_nodes"], g["err"], ls=style, color=colours[method], lw=1)
            _points(
                ax,
                g["total_nodes"],
                g["err"],
                colours[method],
                g["verified"],
                markers[method],
                ms=8 if style == "none" else 5,
            )
        if solved.empty:
            _no_data(ax, "no cost errors to draw" if sc.reference is not None else "no reference: no cost errors")
        else:
            ax.set_yscale("log")
            _targets(ax)
        for method, g in failed.groupby("kind", sort=False):
            _failed_points(ax, g["total_nodes"][np.isfinite(g["total_nodes"])], colours[method])
        # Ticks at the fixed meshes' sizes: the adaptive ones fall anywhere.
        _node_ticks(ax, pd.concat([solved["total_nodes"][solved["mesh"] != "adaptive"], failed["total_nodes"]]))
        ax.set_xlabel("nodes of the whole mesh (collocation points, mesh intervals or shooting intervals)")
        _finish_error_figure(fig, ax, sc, colours, [solved, failed], path, markers, meshes=True)
    return int((~np.isfinite(solved["total_nodes"])).sum() + (~np.isfinite(failed["total_nodes"])).sum())


def _finish_error_figure(
    fig, ax, sc: _Scenario, colours: dict, frames: list, path: Path, markers=None, meshes: bool = False
) -> None:
    """The cost-error axis label, the scenario's title, the legend of the methods drawn
    in ``frames``; then write the figure to ``path`` and free it."""
    ax.set_ylabel("relative cost error |J - J_ref| / max(1, |J_ref|)")
    ax.set_title(f"{sc.label}\nreference: {_short_reference(sc)}", fontsize=9)
    _marker_legend(ax, colours, list(dict.fromkeys(pd.concat(frames)["kind"])), markers, meshes)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _short_reference(sc: _Scenario) -> str:
    if sc.reference is None:
        return "none"
    verified = "" if sc.reference["verified"] else ", NOT verified"
    return f"{_case_name(sc.reference)}{verified}, J = {sc.reference['cost']:.9g} rad^2/s"


def _pareto_front(points: pd.DataFrame) -> pd.DataFrame:
    """The verified points no other verified point beats in both time and error."""
    ok = points[points["verified"] & np.isfinite(points["t_med"])].sort_values(["t_med", "err"])
    best, keep = np.inf, []
    for idx, r in ok.iterrows():
        if r["err"] < best:
            best = r["err"]
            keep.append(idx)
    return ok.loc[keep]


def _pareto_figure(sc: _Scenario, colours: dict, markers: dict, path: Path) -> tuple[int, pd.DataFrame]:
    """Cost error against median solve time; returns the undrawable count and the front."""
    rows = sc.rows
    solved, failed = _drawable(rows)
    timed = solved[np.isfinite(solved["t_med"])]
    front = _pareto_front(timed)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(7.2, 3.8))
        for method, g in timed.groupby("kind", sort=False):
            _points(ax, g["t_med"], g["err"], colours[method], g["verified"], markers[method])
        if timed.empty:
            _no_data(ax, "no cost errors to draw" if sc.reference is not None else "no reference: no cost errors")
        else:
            ax.set_yscale("log")
            _targets(ax)
        if not front.empty:
            ax.step(front["t_med"], front["err"], where="post", color="k", lw=1.2, zorder=1)
            ax.plot(front["t_med"], front["err"], "o", ms=9, mfc="none", mec="k", mew=1.2)
            for k, (_, r) in enumerate(front.iterrows()):
                # Alternately above and below: neighbours on the front are often close in time.
                ax.annotate(
                    _point_label(r),
                    (r["t_med"], r["err"]),
                    xytext=(7, 5 if k % 2 == 0 else -5),
                    textcoords="offset points",
                    va="center",
                    fontsize=7,
                )
        for method, g in failed.groupby("kind", sort=False):
            _failed_points(ax, g["t_med"][np.isfinite(g["t_med"])], colours[method])
        ref = sc.reference
        if ref is not None and _finite(ref["t_med"]):
            ax.axvline(ref["t_med"], color="0.3", ls="--", lw=0.9)
            ax.annotate(
                f"reference ({ref['method']})",
                (ref["t_med"], 0.97),
                xycoords=("data", "axes fraction"),
                xytext=(-3, 0),
                textcoords="offset points",
                rotation=90,
                ha="right",
                va="top",
                fontsize=7,
            )
        ax.set_xscale("log")
        ax.set_xlabel("median solve time (s)")
        _finish_error_figure(fig, ax, sc, colours, [timed, failed], path, markers)
    undrawn = int(len(solved) - len(timed) + (~np.isfinite(failed["t_med"])).sum())
    return undrawn, front


def _point_label(r: pd.Series) -> str:
    label = str(r.get("label", r["method"]))
    if _own_mesh(r["method"]) or r.get("mesh") == "adaptive" or not _finite(r["nodes"]):
        return label
    return f"{label} {int(r['nodes'])}"


def _undrawn_note(n: int) -> str:
    return f" {n} case{'s' if n != 1 else ''} without a node count or solve time could not be placed." if n else ""


def _convergence_section(scenarios, colours, markers, figdir: Path) -> Section:
    figures = []
    for sc in scenarios:
        fig_id = f"fig-convergence-{sc.slug}"
        path = figdir / f"{fig_id}.png"
        undrawn = _convergence_figure(sc, colours, markers, path)
        figures.append(
            Figure(
                path,
                (
                    f"Cost error against nodes, {sc.label}. Filled: verified; hollow: converged but not verified; "
                    f"x at the bottom: did not converge (no cost). Dotted lines: the accuracies {_targets_text()}. The "
                    f"reference ({_short_reference(sc)}) has no error by definition and is not drawn."
                    + _undrawn_note(undrawn)
                ),
                fig_id,
            )
        )
    text = (
        "Relative cost error against the number of nodes of the whole mesh for each method and mesh (log "
        "scales), one figure per scenario: colour and marker shape name the method, the line style its mesh. "
        "The node counts of different families are not the same unit: a pseudospectral node is a "
        "collocation point, a trapezoid or Hermite-Simpson node a mesh interval, a multiple-shooting node "
        "a shooting interval."
    )
    return Section("convergence", "Convergence with the number of nodes", [text], figures=figures)


def _pareto_section(scenarios, colours, markers, figdir: Path) -> Section:
    figures, paragraphs = (
        [],
        [
            "Relative cost error against median solve time (log-log), one figure per scenario. The black step "
            "line joins the Pareto-optimal verified cases: no other verified case is both faster and more "
            "accurate. Unverified cases are drawn hollow and never join the front."
        ],
    )
    if any((sc.rows["method"] == "indirect").any() for sc in scenarios):
        paragraphs.append(
            "The indirect method's time is that of solve_bvp alone; its direct warm start is not included."
        )
    for sc in scenarios:
        fig_id = f"fig-pareto-{sc.slug}"
        path = figdir / f"{fig_id}.png"
        undrawn, front = _pareto_figure(sc, colours, markers, path)
        listed = ", ".join(f"{_point_label(r)} ({r['t_med']:.3g} s, {r['err']:.1e})" for _, r in front.iterrows())
        paragraphs.append(
            f"{sc.label}: Pareto front "
            + (listed if listed else "empty (no verified case with an error and a time)")
            + "."
        )
        figures.append(
            Figure(
                path,
                (
                    f"Accuracy against solve time, {sc.label}. Filled: verified; hollow: not verified; "
                    "x at the bottom: did not converge; rings and step line: the Pareto front; "
                    "dashed: the reference's solve time." + _undrawn_note(undrawn)
                ),
                fig_id,
            )
        )
    return Section("pareto", "Accuracy against solve time", paragraphs, figures=figures)
