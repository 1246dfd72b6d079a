"""The method comparison report: every method on every scenario of a study, from stored results.

For each scenario (identified by the rows' scenario columns, not by group names) the
report gives a table of all cases, the cost error against node count, the cost error
against solve time with its Pareto front, and a short generated summary of which
method reaches a given accuracy fastest; :mod:`reports.engineering` adds the
recommendation, timing, reference-accuracy and robustness sections and writes
``NAME_cases.csv``, :mod:`reports.trajectories` the plateau and trajectory sections.
This module writes the summary and assembles the report from
:mod:`reports.comparison_data` (the cases and their errors),
:mod:`reports.comparison_figures` and :mod:`reports.comparison_tables` (the per-case
appendix). Nothing here solves anything: the numbers and trajectories come from the
study's store.

Cases of groups with ``multistart`` > 0 are the robustness cases: they are kept apart
(``ScenarioCases.robust``) and enter only the robustness table and the recommendation's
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

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from . import engineering, trajectories
from .comparison_data import ScenarioCases, case_name, finest_row, finite, own_mesh, scenarios_of, why_not_verified
from .comparison_figures import convergence_section, method_colours, method_markers, pareto_section
from .comparison_tables import tables_section
from .document import Section, table_html
from .formatting import ACCURACY_TARGETS, exp_text, number_cell, seconds_cell, targets_text
from .recommend import call_time

if TYPE_CHECKING:  # a type only
    from studies import StudyResult

__all__ = ["sections"]


def sections(result: StudyResult, figdir: Path) -> list[Section]:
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
    scenarios = scenarios_of(result)
    if not scenarios:
        empty = "This study has no solved cases to compare."
        return [Section("summary", "Summary", [empty])]
    every = pd.concat([s.rows for s in scenarios] + [s.robust for s in scenarios])
    colours, markers = method_colours(every), method_markers(every)
    engineering.write_cases_csv(scenarios, figdir.parent / f"{result.study.name}_cases.csv")
    summary = _summary_section(scenarios)
    # The stage folder is built inside the output folder: a suite report already there is linked.
    if (figdir.parent.parent / "suite.html").is_file():
        summary.links.append(("The suite report: performance profiles on problems with known optima", "suite.html"))
    # The reader's order: what to use and the accuracy-against-time figure first, the
    # evidence after, the per-case tables last, in an appendix.
    return [
        engineering.recommendation_section(scenarios),
        pareto_section(scenarios, colours, markers, figdir),
        summary,
        convergence_section(scenarios, colours, markers, figdir),
        engineering.timing_section(scenarios, colours, markers, figdir),
        engineering.reference_section(scenarios),
        trajectories.plateau_section(scenarios, figdir),
        trajectories.trajectories_section(scenarios, colours, markers, figdir),
        engineering.robustness_section(scenarios),
        tables_section(scenarios),
    ]


# ---------------------------------------------------------------- summary


def _never_verified_sentence(sc: ScenarioCases) -> str:
    parts = []
    for method, g in sc.rows.groupby("method", sort=False):
        if g["verified"].any():
            continue
        statuses = "; ".join(f"{n} x {s}" for s, n in g["status"].fillna("unknown").astype(str).value_counts().items())
        converged = "all converged" if g["success"].all() else f"{int(g['success'].sum())} of {len(g)} converged"
        finest = finest_row(g)
        where = "" if own_mesh(finest["method"]) or not finite(finest["nodes"]) else f" at {int(finest['nodes'])} nodes"
        parts.append(
            f"{method} ({len(g)} case{'s' if len(g) != 1 else ''}, {converged}: {statuses}; "
            f"finest{where}: {why_not_verified(finest)})"
        )
    if not parts:
        return "Every method verified on at least one case."
    return "Never verified: " + "; ".join(parts) + "."


def _never_accurate_sentence(sc: ScenarioCases) -> str:
    """Methods that verify but whose verified cases all stay above the loosest target:
    verification checks a solution against its own discretisation, not optimality."""
    loosest = max(ACCURACY_TARGETS)
    parts = []
    for method, g in sc.rows[sc.rows["verified"] & ~sc.rows["is_reference"]].groupby("method", sort=False):
        if not (g["err"] <= loosest).any() and np.isfinite(g["err"]).any():
            best = g.loc[g["err"].idxmin()]
            parts.append(f"{method} (best {best['err']:.1e}, {case_name(best)})")
    if not parts:
        return ""
    return (
        f"Verified but never within {exp_text(loosest)} of the reference: "
        + "; ".join(parts)
        + ": a verified solution is consistent with its own discretisation, not necessarily optimal."
    )


def _summary_section(scenarios: list[ScenarioCases]) -> Section:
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
            paragraphs.append(f"No case verified, so no method counts as reaching {targets_text()}.")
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


def _accuracy_table(sc: ScenarioCases) -> str:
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
                "cost error <=": exp_text(target),
                "fastest verified case": case_name(best) if best is not None else None,
                "solve + verify (s)": seconds_cell(best["_call"]) if best is not None else None,
                "its cost error": number_cell(best["err"], ".1e") if best is not None else None,
                "then (s)": "; ".join(f"{case_name(r)} ({seconds_cell(r['_call'])})" for _, r in others.iterrows())
                or None,
            }
        )
    return table_html(
        pd.DataFrame(out),
        caption=f"{sc.label}: the fastest verified case per accuracy target",
        table_id=f"table-accuracy-{sc.slug}",
    )
