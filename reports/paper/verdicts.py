"""The paper report's sections on the claims' verdicts: the claims matrix first, the rules and evidence last."""

from __future__ import annotations

import html

import pandas as pd

from ..document import Section, table_html
from .claims import CLAIMS, summary
from .data import NOT_COMPARABLE, NOT_EVALUATED, NOT_REPRODUCED, REPRODUCED
from .readings import full_readings, project
from .study import Study

__all__ = ["claims_section", "evidence_section", "verdict_text", "MARKS"]

#: The mark of each verdict in the claims matrix (a scoped "reproduced" is bracketed).
MARKS = {REPRODUCED: "\u2713", NOT_REPRODUCED: "\u2717", NOT_COMPARABLE: "\u2260", NOT_EVALUATED: "\u00b7"}
#: Short names of the readings' ways, for the matrix's column heads.
_WAY_LETTERS = {"p0-as-printed": "P", "absolute-angles": "A", "unbounded": "U"}


def verdict_text(r: dict) -> str:
    """A claims row's verdict, followed by its scope (where a scoped verdict holds) where it has one."""
    return r["verdict"] + (f" {r['scope']}" if r["scope"] else "")


def _reading_label(key: str) -> str:
    """``model`` as is; another reading by the letters of its ways (``P+U``)."""
    return "model" if key == "model" else "+".join(_WAY_LETTERS.get(w, w) for w in key.split("+"))


def _mark(r: dict) -> str:
    mark = MARKS[r["verdict"]]
    return f"({mark})" if r["scope"] and r["verdict"] == REPRODUCED else mark


def _verdict_class(verdict: str) -> str:
    return "v-" + verdict.replace(" ", "-")


def _matrix_html(st: Study, rows: list[dict], targets: dict) -> str:
    """The claims matrix: one row a claim, one column a full reading, the verdict's mark
    in each cell (the claim judged under the reading's projection on what affects it)."""
    full = full_readings(st.readings)
    by = {(r["id"], r["reading"]): r for r in rows}
    kinds = {"fig": "figure", "tab": "table"}
    head = "".join(
        f'<th class="mark" title="{html.escape(rd.key)}">{html.escape(_reading_label(rd.key))}</th>' for rd in full
    )
    body = []
    for c in CLAIMS:
        first = by[(c.id, "model")]
        cells = []
        for rd in full:
            r = by[(c.id, project(rd, c.affects))]
            tip = html.escape(verdict_text(r))
            cells.append(f'<td class="mark {_verdict_class(r["verdict"])}" title="{tip}">{_mark(r)}</td>')
        t = targets[c.id]
        where = f"{kinds[t[:3]]} {t[4:]}" if t[3:4] == "-" and t[:3] in kinds else f"section {t}"
        body.append(
            f'<tr><td><a href="#claim-{c.id}">{c.id}</a></td><td>{html.escape(first["claim"])}</td>'
            f'{"".join(cells)}<td><a href="#{html.escape(t)}">{html.escape(where)}</a></td></tr>'
        )
    return (
        f'<table class="data matrix" id="tab-claims"><caption>Claims and their verdict under each reading '
        f"(rules and evidence: appendix)</caption><thead><tr><th>#</th><th>claim of the paper</th>{head}"
        f"<th>shown in</th></tr></thead><tbody>{''.join(body)}</tbody></table>"
    )


def claims_section(st: Study, rows: list[dict], anchors: set[str]) -> Section:
    """The first section: the verdicts per reading, and the claims matrix."""
    targets = {r["id"]: next((x for x in r["anchors"] if x in anchors), r["section"]) for r in rows}
    n = len({r["id"] for r in rows})
    sec = Section("claims", "Claims and verdicts")
    summ = summary(st, rows)
    model = next((s for s in summ if s["reading"] == "model"), None)
    if model is not None:
        counts = ", ".join(
            f"{model[v]} {v}" for v in (REPRODUCED, NOT_REPRODUCED, NOT_COMPARABLE, NOT_EVALUATED) if model[v]
        )
        sec.paragraphs.append(
            f"{n} checkable claims of the paper's Sections 4 and 5. Under the model as stated "
            f"(docs/model.md): {counts}."
        )
    best = max(summ, key=lambda s: s[REPRODUCED]) if summ else None
    if best is not None and len(summ) > 1:
        ties = [s["reading"] for s in summ if s[REPRODUCED] == best[REPRODUCED]]
        sec.paragraphs.append(
            "The reading of the paper's open conventions that reproduces most: "
            + " and ".join(ties)
            + f" ({best[REPRODUCED]} of {n})."
        )
    sec.tables.append(
        table_html(
            pd.DataFrame(summ).rename(columns={"reading": "reading (every convention fixed)"}),
            caption="Verdicts per reading",
            table_id="tab-readings",
        )
    )
    letters = "; ".join(f"{letter} = {way}" for way, letter in _WAY_LETTERS.items() if way in st.readings)
    sec.paragraphs.append(
        f"Marks: {MARKS[REPRODUCED]} reproduced, ({MARKS[REPRODUCED]}) reproduced on part of the domain (the scope "
        f"is in the appendix), {MARKS[NOT_REPRODUCED]} not reproduced, {MARKS[NOT_COMPARABLE]} not comparable, "
        f"{MARKS[NOT_EVALUATED]} not evaluated. Columns: the readings"
        + (f" ({letters}; '+' joins them)" if letters else "")
        + "."
    )
    sec.tables.append(_matrix_html(st, rows, targets))
    return sec


def evidence_section(st: Study, rows: list[dict]) -> Section:
    """The appendix: each claim once with its rule, then its verdict and reproduced value
    under each reading that affects it (a collapsible block in the HTML)."""
    name = st.result.study.name
    sec = Section("claims-evidence", "Appendix A: claims, rules and evidence", appendix=True)
    sec.paragraphs.append(
        "Each claim is judged under every reading of the paper's open conventions that affects it. The readings: "
        "'model' is docs/model.md as is; 'p0-as-printed' reads Eq. (4) with its printed drift -P0/D1, so the paper's "
        "P0 is the model's -P0; 'absolute-angles' reads Fig. 3 in the absolute link angles th1, th2, th3 instead of "
        "th1, th12 = th1 - th2, th23 = th2 - th3; 'unbounded' reads Figs. 6-9 and the claims at P0 = 0 with "
        "unbounded joint rates instead of the seed's bound as stated; '+' joins them. One rule per claim, applied "
        "the same way under each reading; a verdict with a scope holds there only. Only verified solutions "
        "(independently re-integrated, within tolerance) count as solved. 'Not evaluated' means the study holds no "
        f"group (or no verified case) to check the claim under that reading. The same rows are in {name}_claims.json "
        f"and {name}_claims.csv beside this report, and every case of the study, with its key fields, in "
        f"{name}_cases.csv."
    )
    for cid in dict.fromkeys(r["id"] for r in rows):
        rs = [r for r in rows if r["id"] == cid]
        df = pd.DataFrame(
            {
                "reading": [r["reading"] for r in rs],
                "verdict": [verdict_text(r) for r in rs],
                "reproduced value": [r["value"] for r in rs],
            }
        )
        classes = [
            "" if r["verdict"] == REPRODUCED else ("failed" if r["verdict"] == NOT_REPRODUCED else "warn") for r in rs
        ]
        marks = " ".join(f"{_reading_label(r['reading'])} {_mark(r)}" for r in rs)
        sec.tables.append(
            f'<details class="claim" id="claim-{cid}" open><summary><b>{cid}.</b> {html.escape(rs[0]["claim"])} '
            f'<span class="marks">{html.escape(marks)}</span></summary>'
            f'<p class="rule"><b>Rule:</b> {html.escape(rs[0]["rule"])}</p>'
            + table_html(df, table_id=f"tab-evidence-{cid}", classes="data evidence", row_classes=classes)
            + "</details>"
        )
    return sec
