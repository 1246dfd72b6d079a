"""The paper report's errata: the paper's misprints, and the findings of this study that contradict it."""

from __future__ import annotations

import pandas as pd

from ..document import Section, table_html
from .data import NOT_COMPARABLE, NOT_REPRODUCED, REPRODUCED
from .study import Study
from .verdicts import verdict_text

__all__ = ["errata_section"]


def errata_section(st: Study, rows: list[dict]) -> Section:
    """The errata: the paper's misprints, the findings against it and those that depend on the reading."""
    sec = Section("errata", "Errata")
    sec.paragraphs.append(
        "The paper's misprints (docs/model.md), and what the code does instead. The printed sign "
        "of Eq. (4) is also read as printed: the claims' 'p0-as-printed' reading."
    )
    misprints = [
        (
            "Eq. (4): drift of the body angle",
            "d th1/dt = (-P0 - D2 u1 - D3 u2) / D1",
            "d th1/dt = (+P0 - D2 u1 - D3 u2) / D1, which is what Eq. (3) with mu = P0 gives (hopmodel.dynamics).",
        ),
        (
            "Eq. (15): LGL differentiation matrix",
            "misprinted corner entries D00, DNN",
            "D00 = -N(N+1)/4 and DNN = +N(N+1)/4 (methods.nodes, tested against the closed forms).",
        ),
        (
            "Eq. (13), (21): basis functions and the sum",
            "basis formula misprinted; the state sum runs i = 0..3",
            "Lagrange basis on the N+1 LGL nodes, summed over i = 0..N.",
        ),
        ("Eq. (23): the NLP's controls", "counts three controls", "two controls, u1 = d th12/dt and u2 = d th23/dt."),
        (
            "Table 1 against the text",
            "l_S1 = l_1 = 0.11 m, so a_1 = 1, while the text says 0 < a_i < 1",
            "Table 1 is used as printed: the body's centroid lies 0.11 m from the hip, a_1 = 1.",
        ),
        (
            "Abstract and conclusion: the method's name",
            "'Gaussian pseudospectral'",
            "Section 3 describes the Legendre-Gauss-Lobatto (LGL) pseudospectral method; the code names it lgl and "
            "also has the Gauss (lg) and Radau (lgr) variants.",
        ),
    ]
    sec.tables.append(
        table_html(
            pd.DataFrame(misprints, columns=["where", "the paper", "the code"]),
            caption="Misprints in the paper",
            table_id="tab-errata",
        )
    )
    against, depends = _findings(rows)
    if not against:
        against = [("–", "none", "no claim is not reproduced under every reading that affects it")]
    sec.tables.append(
        table_html(
            pd.DataFrame(against, columns=["claim", "finding of this study", "evidence"]),
            caption="Findings that contradict the paper (under every reading)",
            table_id="tab-findings",
        )
    )
    if depends:
        sec.tables.append(
            table_html(
                pd.DataFrame(depends, columns=["claim", "the paper says", "not reproduced under", "elsewhere"]),
                caption="Findings that depend on the reading",
                table_id="tab-findings-reading",
            )
        )
    return sec


def _findings(rows: list[dict]) -> tuple[list, list]:
    """Claims not reproduced under every reading that affects them (findings against the
    paper), and claims whose verdict depends on the reading, each naming its readings."""
    against, depends = [], []
    for cid in dict.fromkeys(r["id"] for r in rows):
        rs = [r for r in rows if r["id"] == cid]
        judged = [r for r in rs if r["verdict"] in (REPRODUCED, NOT_REPRODUCED, NOT_COMPARABLE)]
        bad = [r for r in judged if r["verdict"] == NOT_REPRODUCED]
        if not bad:
            continue
        if len(bad) == len(judged):
            against.append(
                (
                    cid,
                    f"Not reproduced: {rs[0]['claim']}",
                    "under " + ", ".join(r["reading"] for r in bad) + ": " + bad[0]["value"],
                )
            )
        else:
            others = [r for r in rs if r["verdict"] != NOT_REPRODUCED]
            depends.append(
                (
                    cid,
                    rs[0]["claim"],
                    ", ".join(r["reading"] for r in bad),
                    "; ".join(f"{r['reading']}: {verdict_text(r)}" for r in others),
                )
            )
    return against, depends
