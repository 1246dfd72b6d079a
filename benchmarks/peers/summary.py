"""What a run's rows say: the reference optimum, issue 6's and 15's targets, each package's time to accuracy."""

from __future__ import annotations

import math

from .._common import problem
from .settings import REFERENCE_METHOD


def _reference_cost(sc_name):
    """The scenario's reference optimum (None if it does not verify)."""
    from methods import solve

    _, ocp = problem(sc_name)
    ref = solve(ocp, method=REFERENCE_METHOD)
    return float(ref.cost) if ref.verified else None


#: Issue 6's accuracy condition on the timed lgl/lgr rows: cost within this of J_ref.
TARGET_COST_REL = 1e-6


def _target_line(rows, sc_name, ref) -> str:
    """Issue 6's solve-time target read off this run: the fastest lgl or lgr row (any
    mesh of ``intervals`` nodes) that is verified and within ``TARGET_COST_REL`` of
    the reference cost, against the fastest verified peer and rockit's
    DirectCollocation."""
    mine = [
        r
        for r in rows
        if r["scenario"] == sc_name
        and r.get("solve_s")
        and r.get("verified")
        and r["tool"].split(":")[1].split("/")[0] in ("lgl", "lgr")
        and (r.get("cost_vs_reference") or math.inf) <= TARGET_COST_REL
    ]
    peers = [
        r
        for r in rows
        if r["scenario"] == sc_name and r.get("solve_s") and r.get("verified") and not r["tool"].startswith("hopstudy:")
    ]
    dc = next(
        (r for r in rows if r["scenario"] == sc_name and r["tool"] == "rockit:DirectCollocation" and r.get("solve_s")),
        None,
    )
    if not mine:
        return f"{sc_name}: no lgl/lgr row is verified and within {TARGET_COST_REL:g} of the reference cost."
    best = min(mine, key=lambda r: r["solve_s"])
    text = (
        f"{sc_name}: fastest lgl/lgr row verified and within {TARGET_COST_REL:g} of J_ref is {best['tool']} "
        f"at {best['solve_s'] * 1e3:.1f} ms"
    )
    if ref is not None:
        text += f" (cost {best['cost_vs_reference']:.1e} from J_ref = {ref:.10g})"
    if peers:
        fp = min(peers, key=lambda r: r["solve_s"])
        text += (
            f"; fastest verified peer {fp['tool']} {fp['solve_s'] * 1e3:.1f} ms "
            f"(ratio {best['solve_s'] / fp['solve_s']:.2f}, target <= 0.2)"
        )
    if dc:
        text += (
            f"; rockit:DirectCollocation {dc['solve_s'] * 1e3:.1f} ms "
            f"(ratio {best['solve_s'] / dc['solve_s']:.2f}, target <= 0.1)"
        )
    return text + "."


#: The accuracies of the time-to-accuracy rows (issue 15): |J - J_ref| / J_ref.
ACCURACY_TARGETS = (1e-6, 1e-8)
ACCURACY_COLUMNS = ["scenario", "package", "answer", "tool", "time_s", "cost_vs_reference", "nodes", "verify_s"]


def _answer_time(r) -> float | None:
    """The time a row's answer costs: hopstudy's whole verified ``solve()`` call
    (``call_s``); a peer's own re-solve (``solve_s``; hopstudy's verification of it,
    ``verify_s``, is not counted)."""
    return r.get("call_s") if r["tool"].startswith("hopstudy:") else r.get("solve_s")


def time_to_accuracy(rows, sc_name) -> list[dict]:
    """Per package, its best verified answer (the smallest ``cost_vs_reference``, the
    faster of equals) and the time to it; for hopstudy also the fastest verified
    answer within each of :data:`ACCURACY_TARGETS`. A package with no verified answer
    is a row that says so."""
    out = []
    here = [r for r in rows if r["scenario"] == sc_name]
    for package in dict.fromkeys(r["tool"].split(":")[0] for r in here):
        ok = [
            r
            for r in here
            if r["tool"].split(":")[0] == package
            and r.get("verified")
            and r.get("cost_vs_reference") is not None
            and _answer_time(r)
        ]
        picks = [("best verified", min(ok, key=lambda r: (r["cost_vs_reference"], _answer_time(r))) if ok else None)]
        if package == "hopstudy":
            for target in ACCURACY_TARGETS:
                within = [r for r in ok if r["cost_vs_reference"] <= target]
                picks.append((f"fastest verified within {target:g}", min(within, key=_answer_time) if within else None))
        for answer, r in picks:
            row = {"scenario": sc_name, "package": package, "answer": answer}
            if r is None:
                row["tool"] = "none verified"
            else:
                row.update(
                    tool=r["tool"],
                    time_s=_answer_time(r),
                    cost_vs_reference=r["cost_vs_reference"],
                    nodes=r.get("nodes"),
                    verify_s=r.get("verify_s"),
                )
            out.append(row)
    return out


def _accuracy_target_line(acc, sc_name) -> str:
    """Issue 15's target read off this run: hopstudy's fastest verified answer within
    1e-6 of J_ref (its whole call) against the fastest verified peer's answer."""
    mine = next(
        (
            r
            for r in acc
            if r["scenario"] == sc_name
            and r["package"] == "hopstudy"
            and r["answer"] == f"fastest verified within {ACCURACY_TARGETS[0]:g}"
        ),
        None,
    )
    peers = [r for r in acc if r["scenario"] == sc_name and r["package"] != "hopstudy" and r.get("time_s")]
    if mine is None or not mine.get("time_s"):
        return f"{sc_name}: no hopstudy answer is verified and within {ACCURACY_TARGETS[0]:g} of J_ref."
    text = (
        f"{sc_name}: hopstudy's fastest verified answer within {ACCURACY_TARGETS[0]:g} of J_ref is "
        f"{mine['tool']}, {mine['time_s'] * 1e3:.0f} ms for the whole verified call"
    )
    if peers:
        fp = min(peers, key=lambda r: r["time_s"])
        text += (
            f"; the fastest verified peer answer is {fp['tool']}, {fp['time_s'] * 1e3:.0f} ms at "
            f"{fp['cost_vs_reference']:.1e} from J_ref (ratio {mine['time_s'] / fp['time_s']:.2f}, "
            "target <= 0.2)"
        )
    return text + "."
