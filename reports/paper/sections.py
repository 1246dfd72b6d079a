"""The paper report's text sections (claims table, feasibility of the seed, errata and findings)
and :func:`sections`, which assembles the whole report."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pandas as pd

from ..document import Section, table_html
from .data import (
    REPRODUCED, NOT_REPRODUCED, NOT_COMPARABLE, NOT_EVALUATED, P0_ZERO, VARIANTS, _Study, _col, _true, _flag,
    _num, _mesh, _p0, _g, _umax_text, _state, _row_class, _cap_text, _missing, _runs, _bound_summary,
    _window_summary, _window_text, _winding, _straight_path_balance, _seed_infeasibility, _fig6_series,
    _p0_window, _variant_ranges,
)
from .figures import _posture_section, _fig5_section, _fig6_section, _fig7_section, _fig8_section
from .claims import (
    _claim_seed, _claim_saturation, _claims_ranges, _claims_fig5, _claim_arbitrary, _claims_fig6, _claim_fig7,
    _strike, _claims_fig8,
)


def _feasibility_section(st: _Study) -> Section:
    sec = Section("feasibility", "Feasibility of the seed")
    seed, bound, window = st.group("seed"), _bound_summary(st), _window_summary(st.group("seed-window"))
    if seed.empty:
        sec.paragraphs.append(_missing("seed", "the seed solved as stated"))
    else:
        T, u = _num(seed["T"].iloc[0]), _num(seed["u_max"].iloc[0])
        n_ok = int(_flag(seed, "verified").sum())
        sec.paragraphs.append(
            f"The seed as stated (x0 = [-5, -25, -18] deg, xT = [-5, -125, -35] deg, T = {T:g} s, "
            f"P0 = {_p0(seed['P0'].iloc[0]):g} kg m^2/s, u_max = {_umax_text(u)}) was solved by "
            f"{len(seed)} method(s); {n_ok} verified.")
        df = pd.DataFrame({
            "case": seed["case"], "method": seed["method"], "mesh": [_mesh(r) for _, r in seed.iterrows()],
            "solver status": seed["status"], "state": [_state(r) for _, r in seed.iterrows()],
            "terminal error (rad)": _col(seed, "terminal_error").map(_num),
            "J (rad^2/s), verified only": [_num(r["cost"]) if _true(r["verified"]) else math.nan
                                           for _, r in seed.iterrows()],
            "verification": _col(seed, "verification_message", "")})
        sec.tables.append(table_html(df, caption="The seed solved as stated", table_id="tab-seed",
                                     row_classes=[_row_class(r) for _, r in seed.iterrows()]))
    if bound is None:
        sec.paragraphs.append(_missing("seed-bound", "minimum control bound"))
    else:
        rows = bound["rows"]
        df = pd.DataFrame({
            "case": rows["case"], "method": rows["method"],
            "mesh": [_mesh(r, "bound_") for _, r in rows.iterrows()],
            "minimum bound s* (rad/s)": _col(rows, "u_max_min").map(_num),
            "state": [_state(r) for _, r in rows.iterrows()],
            "bracketed": ["yes" if b else "no" for b in _flag(rows, "bound_bracketed")],
            "at s*(1+margin)": [_state({"verified": r.get("bound_above_verified"), "kind": "solve",
                                        "success": r.get("bound_above_success"),
                                        "status": r.get("bound_above_status")}) for _, r in rows.iterrows()],
            "at s*(1-margin)": _col(rows, "bound_below_status", ""),
            "margin": _col(rows, "bound_margin").map(_num)})
        sec.tables.append(table_html(df, caption="Minimum common bound on both joint rates at T = "
                                     f"{_num(rows['T'].iloc[0]):g} s",
                                     table_id="tab-seed-bound",
                                     row_classes=[_row_class(r) for _, r in rows.iterrows()]))
        if bound["n"]:
            sec.paragraphs.append(
                f"Minimum control bound: s* = {_g(bound['min'], 6)} to {_g(bound['max'], 6)} rad/s over "
                f"{bound['n']} confirming rows ({', '.join(bound['methods'])}); spread (max - min) / min = "
                f"{_g(100 * bound['spread_rel'], 2)} %. Bracketed (feasible at s*(1 + margin), infeasible at "
                f"s*(1 - margin)) on {bound['bracketed']} of {bound['n']}. IPOPT's infeasibility below s* is "
                f"local evidence, not a proof; the agreement of methods and meshes is the evidence.")
        else:
            sec.paragraphs.append("No minimum-bound row verified, so no bound is quoted.")
    if window is None:
        sec.paragraphs.append(_missing("seed-window", "flight-time window"))
    else:
        rows = window["rows"]
        df = pd.DataFrame({
            "case": rows["case"], "method": rows["method"],
            "mesh": [_mesh(r, "window_") for _, r in rows.iterrows()],
            "T_min (s)": _col(rows, "T_min").map(_num),
            "T_max": [_cap_text(r.get("T_max"), r.get("T_max_capped"), r.get("window_T_cap"))
                      for _, r in rows.iterrows()],
            "state": [_state(r) for _, r in rows.iterrows()],
            "min-time solve": _col(rows, "window_min_status", ""),
            "max-time solve": _col(rows, "window_max_status", ""),
            "solve at the cap": _col(rows, "window_cap_status", "")})
        sec.tables.append(table_html(df, caption="Feasible flight-time window at the seed's u_max",
                                     table_id="tab-seed-window",
                                     row_classes=[_row_class(r) for _, r in rows.iterrows()]))
        sec.paragraphs.append(f"Flight-time window: {_window_text(window)}. A capped T_max means the longest "
                              f"flight reached the search cap; it is at least that long.")
    sec.paragraphs.append(_seed_verdict_text(st, seed))
    _variants_table(st, sec)
    return sec


def _seed_verdict_text(st: _Study, seed: pd.DataFrame) -> str:
    if not seed.empty and _flag(seed, "verified").any():
        return "At least one method verified a solution of the seed as stated."
    evidence = _seed_infeasibility(st)
    if evidence:
        return ("Under the stated model the paper's seed is infeasible: no method verifies it, "
                + "; ".join(evidence) + ". The nearest feasible variants follow.")
    return "No method verified the seed; this study holds no bound or window evidence that it is infeasible."


def _variants_table(st: _Study, sec: Section) -> None:
    frames, classes = [], []
    for gid, name in VARIANTS:
        rows = st.group(gid)
        if rows.empty:
            sec.paragraphs.append(_missing(gid, f"the variant {name}"))
            continue
        costs = _col(rows, "multistart_costs", None)
        verified_flags = _col(rows, "multistart_verified", None)
        starts = []
        for c, v in zip(costs, verified_flags):
            if not isinstance(c, (list, tuple)):
                starts.append("–")
                continue
            marks = v if isinstance(v, (list, tuple)) else [None] * len(c)
            starts.append(", ".join(_g(ci, 6) + ("" if m is None else (" (v)" if m else " (not verified)"))
                                    for ci, m in zip(c, marks)))
        frames.append(pd.DataFrame({
            "variant": name, "case": rows["case"], "method": rows["method"],
            "mesh": [_mesh(r) for _, r in rows.iterrows()], "T (s)": rows["T"].map(_num),
            "u_max (rad/s)": rows["u_max"].map(_num), "state": [_state(r) for _, r in rows.iterrows()],
            "J (rad^2/s)": [_num(r["cost"]) if _true(r["verified"]) else math.nan for _, r in rows.iterrows()],
            "distinct verified optima": _col(rows, "distinct_optima").map(_num),
            "multistart final costs": starts}))
        classes += [_row_class(r) for _, r in rows.iterrows()]
    if not frames:
        return
    table = pd.concat(frames, ignore_index=True)
    sec.tables.append(table_html(table, table_id="tab-variants", row_classes=classes,
                                 caption="Nearest feasible variants: the seed with u_max = 15 rad/s, and with T = 1 s"))
    if (table["multistart final costs"] != "–").any():
        sec.paragraphs.append(
            "Multistart: each variant row also solved from perturbed starts; the best verified solution is kept and "
            "the number of distinct verified optima (costs equal within 1e-5, relative) is counted. Final costs of "
            "the starts are listed (where the store records it, each marked verified (v) or not); a start ending at "
            "a higher cost that is not counted among the optima did not verify.")


def _errata_section(st: _Study) -> Section:
    sec = Section("errata", "Errata")
    sec.paragraphs.append("The paper's misprints (shared/spec/model.md), and what the code does instead.")
    misprints = [
        ("Eq. (4): drift of the body angle", "d th1/dt = (-P0 - D2 u1 - D3 u2) / D1",
         "d th1/dt = (+P0 - D2 u1 - D3 u2) / D1, which is what Eq. (3) with mu = P0 gives (hopmodel.dynamics)."),
        ("Eq. (15): LGL differentiation matrix", "misprinted corner entries D00, DNN",
         "D00 = -N(N+1)/4 and DNN = +N(N+1)/4 (methods.nodes, tested against the closed forms)."),
        ("Eq. (13), (21): basis functions and the sum", "basis formula misprinted; the state sum runs i = 0..3",
         "Lagrange basis on the N+1 LGL nodes, summed over i = 0..N."),
        ("Eq. (23): the NLP's controls", "counts three controls", "two controls, u1 = d th12/dt and u2 = d th23/dt."),
        ("Table 1 against the text", "l_S1 = l_1 = 0.11 m, so a_1 = 1, while the text says 0 < a_i < 1",
         "Table 1 is used as printed: the body's centroid lies 0.11 m from the hip, a_1 = 1."),
        ("Abstract and conclusion: the method's name", "'Gaussian pseudospectral'",
         "Section 3 describes the Legendre-Gauss-Lobatto (LGL) pseudospectral method; the code names it lgl and "
         "also has the Gauss (lg) and Radau (lgr) variants."),
    ]
    sec.tables.append(table_html(pd.DataFrame(misprints, columns=["where", "the paper", "the code"]),
                                 caption="Misprints in the paper", table_id="tab-errata"))
    sec.tables.append(table_html(pd.DataFrame(_findings(st), columns=["finding of this study", "evidence"]),
                                 caption="Findings that contradict the paper", table_id="tab-findings"))
    return sec


def _findings(st: _Study) -> list[tuple[str, str]]:
    """(finding, evidence) rows of this study that contradict the paper."""
    out = []
    evidence = _seed_infeasibility(st)
    seed = st.group("seed")
    if evidence and not (not seed.empty and _flag(seed, "verified").any()):
        bound = _bound_summary(st)
        spread = (f" (over {bound['n']} methods and meshes, spread {_g(100 * bound['spread_rel'], 2)} %)"
                  if bound and bound["n"] else "")
        out.append(("The paper's seed (T = 0.5 s, u_max = 6 rad/s) is infeasible under the stated model.",
                    "; ".join(evidence) + spread + "."))
    f5 = st.group("fig5")
    if not f5.empty and _flag(f5, "T_max_capped").any():
        capped = sorted(_p0(p) for p in f5[_flag(f5, "T_max_capped")]["P0"])
        out.append(("The longest flight is unbounded for small P0: the model has no joint limits, so the joints can "
                    "wind (whole turns) to cancel the body's drift.",
                    f"T_max reaches the cap for P0 = {_runs(f5['P0'].map(_p0), capped)} kg m^2/s" + _winding(st) + "."))
    p0w = _p0_window(st)
    if p0w is not None and _true(p0w.get("feasible")):
        out.append(("At P0 = 0 the flight time cannot be chosen arbitrarily with u_max = 6 rad/s.",
                    f"shortest feasible flight {_g(p0w['T_min'])} s at P0 = 0 (Fig. 5 group)."))
    minima = []
    for vals, g in _fig6_series(st):
        v = g[g["_state"] == "verified"]
        if len(v) >= 3:
            best = v.loc[v["cost"].astype(float).idxmin()]
            if abs(best["_x"]) > P0_ZERO:
                minima.append(f"T = {vals[0]:g} s, u_max = {_umax_text(vals[1])}: {_num(best['cost']):.4g} rad^2/s "
                              f"at P0 = {best['_x']:g} kg m^2/s")
    if minima:
        react, p0t = _straight_path_balance(st.scenario(_fig6_series(st)[0][1]["case"].iloc[0]))
        out.append(("J is neither monotone in P0 nor smallest at P0 = 0: a positive P0 lets the body's drift cancel "
                    "the rotation the joint swing causes.",
                    "verified minima: " + "; ".join(minima) + f". The straight joint path from x0 to xT turns the body "
                    f"by {react:.1f} deg at P0 = 0; a drift of P0 T = {p0t:.3g} kg m^2 cancels it."))
    strike = _strike(st)
    if strike is not None and strike["verdict"] == NOT_REPRODUCED:
        out.append(("The toe does not strike the ground at T = 0.1 s.", strike["value"]))
    for name, r in _variant_ranges(st):
        if r["hip"][2] > r["ankle"][2]:
            out.append((f"The hip, not the ankle, has the largest joint range ({name}).",
                        f"hip width {r['hip'][2]:.0f} deg, ankle {r['ankle'][2]:.0f} deg."))
    if not out:
        out.append(("none evaluated", "the groups that would show them are not in this study"))
    return out


def _claims_section(st: _Study, anchors: set[str]) -> Section:
    claims = [_claim_seed(st), _claim_saturation(st), *_claims_ranges(st), *_claims_fig5(st), _claim_arbitrary(st),
              *_claims_fig6(st), _claim_fig7(st), *_claims_fig8(st)]
    targets = [next((x for x in c["anchors"] if x in anchors), c["section"]) for c in claims]
    links = [f"#{t}" for t in targets]
    kinds = {"fig": "figure", "tab": "table"}
    df = pd.DataFrame({"#": range(1, len(claims) + 1), "claim of the paper": [c["claim"] for c in claims],
                       "reproduced value": [c["value"] for c in claims], "verdict": [c["verdict"] for c in claims],
                       "rule": [c["rule"] for c in claims],
                       "shown in": [f"{kinds[t[:3]]} {t[4:]}" if t[3:4] == "-" and t[:3] in kinds else f"section {t}"
                                    for t in targets]})
    classes = ["" if c["verdict"] == REPRODUCED else ("failed" if c["verdict"] == NOT_REPRODUCED else "warn")
               for c in claims]
    counts = pd.Series([c["verdict"] for c in claims]).value_counts()
    sec = Section("claims", "Claims of the paper's Sections 4 and 5")
    sec.paragraphs.append(
        f"{len(claims)} checkable claims; " + ", ".join(f"{counts.get(v, 0)} {v}" for v in
                                                        (REPRODUCED, NOT_REPRODUCED, NOT_COMPARABLE, NOT_EVALUATED))
        + ". Only verified solutions (independently re-integrated, within tolerance) count as solved; a case that "
          "converged without verifying counts as not solved. Angles are in model.md's convention (th1 body, "
          "th12 = th1 - th2 hip, th23 = th2 - th3 ankle, counter-clockwise from the forward horizontal). "
          "'Not evaluated' means the study holds no group (or no verified case) to check the claim.")
    sec.tables.append(table_html(df, caption="Claims, reproduced values and verdicts", table_id="tab-claims",
                                 row_classes=classes, links={"shown in": links}))
    return sec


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
    Nothing is solved: every value is read from the stored rows and trajectories,
    or follows from them in closed form (the ballistic centre-of-mass path, a line
    fit). The claims table links each claim to the first of its figures or tables
    that this study produced, else to the section that says it is missing.
    """
    figdir = Path(figdir)
    figdir.mkdir(parents=True, exist_ok=True)
    st = _Study(result)
    body = [_feasibility_section(st), _posture_section(st, figdir), _fig5_section(st, figdir),
            _fig6_section(st, figdir), _fig7_section(st, figdir), _fig8_section(st, figdir), _errata_section(st)]
    anchors = {s.id for s in body} | {f.id for s in body for f in s.figures}
    anchors |= {m for s in body for t in s.tables for m in re.findall(r'<table[^>]* id="([^"]+)"', t)}
    return [_claims_section(st, anchors), *body]
