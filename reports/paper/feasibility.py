"""The paper report's feasibility section: the seed solved as stated, its minimum bound and window, the variants."""

from __future__ import annotations

import math

import pandas as pd

from studies.records import flag, is_true

from ..document import Section, table_html
from .data import bound_summary, seed_infeasibility, window_summary, window_text
from .study import Study, num
from .text import (
    cap_text,
    mesh_text,
    extreme_by,
    missing_text,
    row_class,
    seed_words,
    seven_digits,
    sig_digits,
    state_text,
    switches_text,
)

__all__ = ["feasibility_section"]


def feasibility_section(st: Study, claim_rows: list[dict]) -> Section:
    """The seed solved as stated, its minimum control bound and flight-time window, the verdict, the variants."""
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
                "T_min by": extreme_by(rows),
                "switches (s)": [
                    switches_text(v) for v in rows.get("window_min_switch_times", pd.Series("", index=rows.index))
                ],
                "T_max": [
                    cap_text(r.get("T_max"), r.get("T_max_capped"), r.get("window_T_cap")) for _, r in rows.iterrows()
                ],
                "T_max by": extreme_by(rows, "max").where(~flag(rows["T_max_capped"]), ""),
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
                'minimum time; T_max by "max. time" or "energy" likewise, below the cap)',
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
