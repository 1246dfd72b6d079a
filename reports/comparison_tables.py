"""The method comparison's appendix: per scenario, a table of what each case found and one of what it cost."""

from __future__ import annotations

import re

import pandas as pd

from .comparison_data import ScenarioCases, finite, has_costate
from .document import Section, table_html
from .formatting import count_cell, number_cell, seconds_cell

__all__ = ["tables_section"]

#: Shorter names of verification figures for a narrow table column.
_SHORT_CHECKS = {"state deviation": "state dev.", "angular_momentum drift": "drift", "path violation": "path"}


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
    return {"method and mesh": r["label"], "nodes": count_cell(r["nodes"]), "seg.": count_cell(r["segments"])}


def _tables(sc: ScenarioCases) -> list[str]:
    """Two tables per scenario, each narrow enough for a page: what the cases found
    (accuracy and verification), and what they cost (time and size); the verified cases
    first, in the study's order within each."""
    rows = sc.rows.sort_values("verified", ascending=False, kind="stable")
    accuracy, cost = [], []
    for _, r in rows.iterrows():
        size = (
            f"{int(r['n_variables'])} / {int(r['n_constraints'])}"
            if finite(r.get("n_variables")) and finite(r.get("n_constraints"))
            else None
        )
        accuracy.append(
            {
                **_mesh_cells(r),
                "verified": _verified_cell(r),
                "cost J (rad^2/s)": number_cell(r["cost"], ".8g"),
                "cost error": "0 (ref.)" if r["is_reference"] else number_cell(r["err"], ".1e"),
                "x(T) error (rad)": number_cell(r.get("terminal_error"), ".1e"),
                "drift (kg m^2/s)": number_cell(r.get("drift_angular_momentum"), ".1e"),
                "costate error (rad/s)": "0 (ref.)"
                if r["is_reference"] and has_costate(r["traj"])
                else number_cell(r["costate_err"], ".1e"),
            }
        )
        build = r.get("build_time_s")
        cost.append(
            {
                **_mesh_cells(r),
                "success": _success_cell(r),
                "build (s)": "reused" if finite(build) and build == 0 else seconds_cell(build),
                "solve median (s)": seconds_cell(r["t_med"]),
                "solve min (s)": seconds_cell(r["t_min"]),
                "solve max (s)": seconds_cell(r["t_max"]),
                "verify (s)": seconds_cell(r.get("verify_time_s")),
                "rep.": count_cell(r.get("repeats")),
                "steal": number_cell(100 * r["cpu_steal"], ".1f") + " %" if finite(r.get("cpu_steal")) else None,
                "iter.": count_cell(r.get("iterations")),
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


def tables_section(scenarios: list[ScenarioCases]) -> Section:
    """The appendix: per scenario, what every timed case found and what it cost."""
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
