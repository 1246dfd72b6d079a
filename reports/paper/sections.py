"""The paper report assembled: its sections in the reader's order, the claims and cases files beside it.

:func:`sections` evaluates the claims (:mod:`.claims`) and writes the claims section and
the evidence appendix (:mod:`.verdicts`), the feasibility of the seed
(:mod:`.feasibility`), the figure sections (:mod:`.figures_posture`,
:mod:`.figures_window`, :mod:`.figures_cost`, :mod:`.figures_toe`) and the errata
(:mod:`.errata`); a study that is a subset of the paper study is marked as such.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from ..cases import PAPER_CASES, write_cases
from ..document import Section
from .claims import evaluate
from .errata import errata_section
from .feasibility import feasibility_section
from .figures_cost import fig6_section, fig7_section
from .figures_posture import posture_section
from .figures_toe import fig8_section
from .figures_window import fig5_section
from .study import Study
from .verdicts import claims_section, evidence_section

if TYPE_CHECKING:  # a type only
    from studies import StudyResult

__all__ = ["sections"]


def _claims_files(rows: list[dict], out: Path, name: str) -> list[Path]:
    """``NAME_claims.json`` and ``NAME_claims.csv`` in ``out``, from the claims rows."""
    keep = ["id", "claim", "reading", "verdict", "scope", "value", "rule"]
    records = [{k: r[k] for k in keep} for r in rows]
    json_path, csv_path = out / f"{name}_claims.json", out / f"{name}_claims.csv"
    json_path.write_text(json.dumps(records, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    pd.DataFrame(records, columns=keep).to_csv(csv_path, index=False)
    return [json_path, csv_path]


#: The paper study's groups each section draws.
_SECTION_GROUPS = {
    "feasibility": ("seed", "seed-bound", "seed-window", "seed-p0", "seed-bound-p0"),
    "figures-2-4": ("variants", "variants-T1", "variants-p0"),
    "figure-5": ("fig5",),
    "figure-6": ("fig6",),
    "figure-7": ("fig7",),
    "figures-8-9": ("fig8",),
}


def _subset_warnings(result, body: list[Section]) -> list[str]:
    """A study other than the shipped paper study is a subset of it (``paper-quick``, a
    test's variant): the first section says so with the case counts, and each section
    with a group of the paper study says how many of its cases this study has."""
    from studies import load_study

    full = load_study("paper")
    if result.study.name == full.name:
        return []
    full_n = pd.Series([c.group for c in full.cases]).value_counts()
    mine = pd.Series([c.group for c in result.study.cases]).value_counts()
    for sec in body:
        groups = [g for g in _SECTION_GROUPS.get(sec.id, ()) if g in full_n]
        if groups:
            counts = ", ".join(f"{g} {int(mine.get(g, 0))} of {int(full_n[g])}" for g in groups)
            sec.warnings.append(f"A subset of the paper study: cases per group {counts}.")
    return [
        f"A subset: this report is built from the study {result.study.name!r} ({len(result.study.cases)} "
        f"cases), not from the paper study ({len(full.cases)} cases). Its figures show fewer points and its "
        "verdicts hold on these points only; `hopstudy report paper` builds the full reproduction."
    ]


def sections(result: StudyResult, figdir: Path) -> list[Section]:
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
    The claims rows (:func:`.claims.evaluate`) are also written beside ``figdir``, as
    ``NAME_claims.json`` (a list of objects: ``id``, ``claim``, ``reading``, ``verdict``,
    ``scope``, ``value``, ``rule``) and ``NAME_claims.csv`` (the same columns), NAME the
    study's; the claims table is rendered from the same rows. Every case of the study
    is written as ``NAME_cases.csv`` (columns :data:`reports.cases.PAPER_CASES`).

    Nothing is solved: every value is read from the stored rows and trajectories,
    or follows from them in closed form (the ballistic centre-of-mass path, a line
    fit). The claims table links each claim to the first of its figures or tables
    that this study produced, else to the section that says it is missing.
    """
    figdir = Path(figdir)
    figdir.mkdir(parents=True, exist_ok=True)
    st = Study(result)
    rows = evaluate(st)
    _claims_files(rows, figdir.parent, result.study.name)
    # One row a case, in the table's order, with each kind's own columns from its view.
    every_kind = pd.concat([result.solves, result.bounds, result.windows], ignore_index=True)
    order = {c: i for i, c in enumerate(result.table["case"])}
    write_cases(
        every_kind.sort_values("case", key=lambda c: c.map(order)),
        PAPER_CASES,
        figdir.parent / f"{result.study.name}_cases.csv",
    )
    body = [
        feasibility_section(st, rows),
        posture_section(st, figdir),
        fig5_section(st, figdir),
        fig6_section(st, figdir),
        fig7_section(st, figdir),
        fig8_section(st, figdir),
        errata_section(st, rows),
    ]
    anchors = {s.id for s in body} | {f.id for s in body for f in s.figures}
    anchors |= {m for s in body for t in s.tables for m in re.findall(r'<table[^>]* id="([^"]+)"', t)}
    first = claims_section(st, rows, anchors)
    first.warnings += _subset_warnings(result, body)
    return [first, *body, evidence_section(st, rows)]
