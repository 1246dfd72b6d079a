"""The paper report's text sections (claims table, feasibility of the seed, errata and findings)
and :func:`sections`, which assembles the whole report."""

from __future__ import annotations

import html
import json
import math
import re
from pathlib import Path

import pandas as pd

from studies.records import flag, is_true

from ..cases import PAPER_CASES, write_cases
from ..document import Section, table_html
from .data import (
    NOT_COMPARABLE,
    NOT_EVALUATED,
    NOT_REPRODUCED,
    REPRODUCED,
    bound_summary,
    seed_infeasibility,
    window_summary,
    window_text,
)
from .figures_cost import fig6_section, fig7_section
from .figures_posture import posture_section
from .figures_toe import fig8_section
from .figures_window import fig5_section
from .claims import CLAIMS, evaluate, summary
from .readings import full_readings, project
from .study import Study, num
from .text import (
    cap_text,
    mesh_text,
    min_by,
    missing_text,
    row_class,
    seed_words,
    seven_digits,
    sig_digits,
    state_text,
    switches_text,
)


def _feasibility_section(st: Study, claim_rows: list[dict]) -> Section:
    sec = Section("feasibility", "Feasibility of the seed")
    seed, bound, window = st.group("seed"), bound_summary(st), window_summary(st.group("seed-window"))
    if seed.empty:
        sec.paragraphs.append(missing_text("seed", "the seed solved as stated"))
    else:
        n_ok = int(flag(seed["verified"]).sum())
        sec.paragraphs.append(
            f"The seed as stated ({seed_words(st.stated())}) was solved by {len(seed)} method(s); {n_ok} verified."
        )
        df = pd.DataFrame(
            {
                "case": seed["case"],
                "method": seed["method"],
                "mesh": [mesh_text(r) for _, r in seed.iterrows()],
                "solver status": seed["status"],
                "state": [state_text(r) for _, r in seed.iterrows()],
                "terminal error (rad)": seed["terminal_error"],
                "J (rad^2/s), verified only": [
                    num(r["cost"]) if is_true(r["verified"]) else math.nan for _, r in seed.iterrows()
                ],
            }
        )
        sec.tables.append(
            table_html(
                df,
                caption="The seed solved as stated",
                table_id="tab-seed",
                row_classes=[row_class(r) for _, r in seed.iterrows()],
            )
        )
    if bound is None:
        sec.paragraphs.append(missing_text("seed-bound", "minimum control bound"))
    else:
        rows = bound["rows"]
        df = pd.DataFrame(
            {
                "case": rows["case"],
                "method": rows["method"],
                "mesh": [mesh_text(r, "bound_") for _, r in rows.iterrows()],
                "minimum bound s* (rad/s)": rows["u_max_min"],
                "state": [state_text(r) for _, r in rows.iterrows()],
                "bracketed": ["yes" if b else "no" for b in flag(rows["bound_bracketed"])],
                "at s*(1+margin)": [
                    state_text(
                        {
                            "verified": r.get("bound_above_verified"),
                            "kind": "solve",
                            "success": r.get("bound_above_success"),
                            "status": r.get("bound_above_status"),
                        }
                    )
                    for _, r in rows.iterrows()
                ],
                "at s*(1-margin)": rows["bound_below_status"],
                "margin": rows["bound_margin"],
            }
        )
        sec.tables.append(
            table_html(
                df,
                caption=f"Minimum common bound on both joint rates at T = {num(rows['T'].iloc[0]):g} s",
                table_id="tab-seed-bound",
                row_classes=[row_class(r) for _, r in rows.iterrows()],
            )
        )
        if bound["n"]:
            sec.paragraphs.append(
                f"Minimum control bound: s* = {sig_digits(bound['min'], 6)} to {sig_digits(bound['max'], 6)} "
                f"rad/s over {bound['n']} confirming rows ({', '.join(bound['methods'])}); spread (max - min) / min = "
                f"{sig_digits(100 * bound['spread_rel'], 2)} %. Bracketed (feasible at s*(1 + margin), infeasible at "
                f"s*(1 - margin)) on {bound['bracketed']} of {bound['n']}. IPOPT's infeasibility below s* is "
                f"local evidence, not a proof; the agreement of methods and meshes is the evidence."
            )
        else:
            sec.paragraphs.append("No minimum-bound row verified, so no bound is quoted.")
    if window is None:
        sec.paragraphs.append(missing_text("seed-window", "flight-time window"))
    else:
        rows = window["rows"]
        df = pd.DataFrame(
            {
                "case": rows["case"],
                "method": rows["method"],
                "mesh": [mesh_text(r, "window_") for _, r in rows.iterrows()],
                "T_min (s)": [seven_digits(v) for v in rows["T_min"]],
                "T_min by": min_by(rows),
                "switches (s)": [
                    switches_text(v) for v in rows.get("window_min_switch_times", pd.Series("", index=rows.index))
                ],
                "T_max": [
                    cap_text(r.get("T_max"), r.get("T_max_capped"), r.get("window_T_cap")) for _, r in rows.iterrows()
                ],
                "state": [state_text(r) for _, r in rows.iterrows()],
                "min-time solve": rows["window_min_status"],
                "max-time solve": rows["window_max_status"],
                "solve at the cap": rows["window_cap_status"],
            }
        )
        sec.tables.append(
            table_html(
                df,
                caption="Feasible flight-time window at the seed's u_max (T_min by "
                '"min. time": a verified minimum-time flight, its switches listed; by '
                '"energy": a verified energy-optimal flight just above an unverified '
                "minimum time)",
                table_id="tab-seed-window",
                row_classes=[row_class(r) for _, r in rows.iterrows()],
            )
        )
        sec.paragraphs.append(
            f"Flight-time window: {window_text(window)}. A capped T_max means the longest "
            f"flight reached the search cap; it is at least that long."
        )
    sec.paragraphs.append(_seed_verdict_text(st, seed))
    for r in claim_rows:
        if r["id"] == 1 and r["reading"] != "model":
            sec.paragraphs.append(f"Under the reading {r['reading']}: the seed is {r['verdict']} ({r['value']}).")
    _variants_table(st, sec)
    return sec


def _seed_verdict_text(st: Study, seed: pd.DataFrame) -> str:
    if not seed.empty and flag(seed["verified"]).any():
        return "At least one method verified a solution of the seed as stated."
    evidence = seed_infeasibility(st)
    if evidence:
        return (
            "Under the stated model the paper's seed is infeasible: no method verifies it, "
            + "; ".join(evidence)
            + ". The nearest feasible variants follow."
        )
    return "No method verified the seed; this study holds no bound or window evidence that it is infeasible."


def _variants_table(st: Study, sec: Section) -> None:
    frames, classes = [], []
    for gid in st.variant_groups():
        rows, name = st.group(gid), st.variant_name(gid)
        costs = rows["start_costs"]
        verified_flags = rows["start_verified"]
        starts = []
        for c, v in zip(costs, verified_flags):
            if not isinstance(c, (list, tuple)):
                starts.append("–")
                continue
            marks = v if isinstance(v, (list, tuple)) else [None] * len(c)
            starts.append(_start_costs(c, marks))
        frames.append(
            pd.DataFrame(
                {
                    "variant": name,
                    "case": rows["case"],
                    "method": rows["method"],
                    "mesh": [mesh_text(r) for _, r in rows.iterrows()],
                    "T (s)": rows["T"].map(num),
                    "u_max (rad/s)": rows["u_max"].map(num),
                    "state": [state_text(r) for _, r in rows.iterrows()],
                    "J (rad^2/s)": [num(r["cost"]) if is_true(r["verified"]) else math.nan for _, r in rows.iterrows()],
                    "distinct verified optima": rows["distinct_optima"],
                    "costs per start": starts,
                }
            )
        )
        classes += [row_class(r) for _, r in rows.iterrows()]
    if not frames:
        return
    table = pd.concat(frames, ignore_index=True)
    sec.tables.append(
        table_html(
            table,
            table_id="tab-variants",
            row_classes=classes,
            caption="Nearest feasible variants: " + ", ".join(table["variant"].unique()),
        )
    )
    if (table["costs per start"] != "–").any():
        sec.paragraphs.append(
            "Multistart: each variant row also solved from perturbed starts; the best verified solution is kept and "
            "the number of distinct verified optima (costs equal within 1e-5, relative) is counted. Final costs of "
            "the starts are listed, equal ones once with their count (x4: four starts; where the store records it, "
            "each marked verified (v) or not); a start ending at a higher cost that is not counted among the optima "
            "did not verify."
        )


def _start_costs(costs, marks) -> str:
    """The starts' final costs, equal ones (to 6 digits) once with their count:
    "132.48 (v) x4, 203.724 (not verified)"."""
    counts: dict[str, int] = {}
    for c, m in zip(costs, marks):
        text = sig_digits(c, 6) + ("" if m is None else (" (v)" if m else " (not verified)"))
        counts[text] = counts.get(text, 0) + 1
    return ", ".join(t + (f" x{n}" if n > 1 else "") for t, n in counts.items())


def _errata_section(st: Study, rows: list[dict]) -> Section:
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


def _verdict_text(r: dict) -> str:
    return r["verdict"] + (f" {r['scope']}" if r["scope"] else "")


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
                    "; ".join(f"{r['reading']}: {_verdict_text(r)}" for r in others),
                )
            )
    return against, depends


def _claims_files(rows: list[dict], out: Path, name: str) -> list[Path]:
    """``NAME_claims.json`` and ``NAME_claims.csv`` in ``out``, from the claims rows."""
    keep = ["id", "claim", "reading", "verdict", "scope", "value", "rule"]
    records = [{k: r[k] for k in keep} for r in rows]
    json_path, csv_path = out / f"{name}_claims.json", out / f"{name}_claims.csv"
    json_path.write_text(json.dumps(records, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    pd.DataFrame(records, columns=keep).to_csv(csv_path, index=False)
    return [json_path, csv_path]


#: The mark of each verdict in the claims matrix (a scoped "reproduced" is bracketed).
MARKS = {REPRODUCED: "\u2713", NOT_REPRODUCED: "\u2717", NOT_COMPARABLE: "\u2260", NOT_EVALUATED: "\u00b7"}
#: Short names of the readings' ways, for the matrix's column heads.
_WAY_LETTERS = {"p0-as-printed": "P", "absolute-angles": "A", "unbounded": "U"}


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
            tip = html.escape(_verdict_text(r))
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


def _claims_section(st: Study, rows: list[dict], anchors: set[str]) -> Section:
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


def _evidence_section(st: Study, rows: list[dict]) -> Section:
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
                "verdict": [_verdict_text(r) for r in rs],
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


def sections(result, figdir: Path) -> list[Section]:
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
        _feasibility_section(st, rows),
        posture_section(st, figdir),
        fig5_section(st, figdir),
        fig6_section(st, figdir),
        fig7_section(st, figdir),
        fig8_section(st, figdir),
        _errata_section(st, rows),
    ]
    anchors = {s.id for s in body} | {f.id for s in body for f in s.figures}
    anchors |= {m for s in body for t in s.tables for m in re.findall(r'<table[^>]* id="([^"]+)"', t)}
    first = _claims_section(st, rows, anchors)
    first.warnings += _subset_warnings(result, body)
    return [first, *body, _evidence_section(st, rows)]
