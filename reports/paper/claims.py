"""The paper report's claims: each checkable claim of Sections 4 and 5, its rule, and, under
every reading of the conventions that affect it (:mod:`.readings`), the value the study
reproduces and the verdict.

One rule per claim, applied the same way under every reading: a reading only changes what
the rule reads (the paper's P0, the angle curves, the bound of the figures, the stand-in
groups). A rule that holds on part of its domain only gives a scoped verdict: "reproduced"
with ``scope`` saying where ("for T >= 0.141 s", "on seed-umax15; not on seed-T1").
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable

import numpy as np

import hopmodel
from studies.records import flag, is_true

from .data import (
    ANGLE_NAMES,
    BODY_TOL_DEG,
    LINEAR_R2,
    NOT_COMPARABLE,
    NOT_EVALUATED,
    NOT_REPRODUCED,
    PAPER_ANKLE_DEG,
    PAPER_BODY_DEG,
    REPRODUCED,
    SATURATION_NODES,
    SATURATION_TOL,
    SHARP_RATIO,
    SHORTEST_PAPER_T_S,
    STRIKE_DEPTH_M,
    STRIKE_WINDOW_S,
    T_SPLIT_S,
    TURN_TOL_DEG,
    WIDTH_TOL,
    angle_ranges,
    angles_deg,
    bound_summary,
    fig5_points,
    finest_variant,
    fit_line,
    p0_window,
    saturated_nodes,
    seed_infeasibility,
    series_by,
    straight_path_balance,
    turning_points,
    window_summary,
    window_text,
    winding_text,
)
from .readings import Reading, readings, full_readings, project
from .study import P0_ZERO, Study, group_rows, num
from .text import cap_text, runs_text, seed_words, sig_digits, state_text, umax_text

__all__ = ["CLAIMS", "evaluate", "summary", "VERDICTS"]

VERDICTS = (REPRODUCED, NOT_REPRODUCED, NOT_COMPARABLE, NOT_EVALUATED)
#: Points of the dense T grid on which the ballistic claims are judged.
BALLISTIC_POINTS = 4000


@dataclasses.dataclass(frozen=True)
class Claim:
    """A checkable claim of the paper.

    Attributes
    ----------
    id : int
        Its number in the table.
    text, rule : callable
        ``f(st) -> str``: the paper's words (with the study's seed), and the rule.
    affects : tuple of str
        Conventions (:data:`.readings.CONVENTIONS`) whose reading changes what the rule reads.
    judge : callable
        ``f(st, reading) -> (value, verdict, scope)``.
    anchors : tuple of str
        Figures and tables that show it; ``section`` when none was produced.
    """

    id: int
    text: Callable
    rule: Callable
    affects: tuple
    judge: Callable
    anchors: tuple
    section: str


# --------------------------------------------------------------------------- shared pieces


def _aggregate(items, where: str = "on") -> tuple[str, str, str]:
    """(value, verdict, scope) from per-part results ``(label, ok, text)``; ``ok`` None for
    a part the rule cannot judge. All judged parts hold: reproduced; none: not reproduced;
    some: reproduced, scoped to them."""
    value = "; ".join(t for _, _, t in items)
    judged = [(lab, ok) for lab, ok, _ in items if ok is not None]
    if not judged:
        return value or "nothing to judge", NOT_EVALUATED, ""
    good = [lab for lab, ok in judged if ok]
    bad = [lab for lab, ok in judged if not ok]
    if not good:
        return value, NOT_REPRODUCED, ""
    if not bad:
        return value, REPRODUCED, ""
    return value, REPRODUCED, f"{where} {', '.join(good)}; not {where} {', '.join(bad)}"


def _scope_runs(x, ok, unit: str = "s", name: str = "T") -> tuple[str, str]:
    """Verdict and scope of a rule judged on each step of a sorted grid ``x`` (``ok[i]`` for
    the step from x[i] to x[i+1]): where it holds on part of the grid only, the runs."""
    ok = np.asarray(ok, dtype=bool)
    if ok.all():
        return REPRODUCED, ""
    if not ok.any():
        return NOT_REPRODUCED, ""
    runs, start = [], None
    for i, good in enumerate(ok):
        if good and start is None:
            start = i
        if (not good or i == len(ok) - 1) and start is not None:
            runs.append((x[start], x[i + 1] if good else x[i]))
            start = None
    parts = [
        f"{name} >= {a:.3g} {unit}"
        if b == x[-1]
        else (f"{name} <= {b:.3g} {unit}" if a == x[0] else f"{a:.3g} <= {name} <= {b:.3g} {unit}")
        for a, b in runs
    ]
    return REPRODUCED, "for " + " and ".join(parts)


def _stated_bound(st: Study, rd: Reading) -> float:
    return rd.bound(st.stated().u_max)


def _same(a, b) -> bool:
    """Two bounds (rad/s, inf for none) are the same."""
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= 1e-9 * max(1.0, abs(b))


# --------------------------------------------------------------------------- 1: the seed


def _judge_seed(st: Study, rd: Reading):
    seed, bound = group_rows(st, "seed", rd), bound_summary(st, rd)
    window = window_summary(group_rows(st, "seed-window", rd))
    stated = st.stated()
    parts = [
        f"{r['case']}: {state_text(r)}"
        + (f" (terminal error {sig_digits(r.get('terminal_error'), 3)} rad)" if state_text(r) != "verified" else "")
        for _, r in seed.iterrows()
    ]
    if bound is not None and bound["n"]:
        span = (
            f"{sig_digits(bound['min'], 5)} rad/s"
            if bound["n"] == 1
            else f"{sig_digits(bound['min'], 5)}-{sig_digits(bound['max'], 5)} rad/s"
        )
        parts.append(
            f"minimum bound {span} ({bound['n']} methods/meshes, spread {sig_digits(100 * bound['spread_rel'], 2)} %, "
            f"bracketed {bound['bracketed']}/{bound['n']})"
        )
    if window is not None and len(group_rows(st, "seed-window", rd)):
        parts.append(window_text(window))
    f5 = fig5_points(st, rd)
    at = f5[(f5["_P0"] - stated.P0).abs() <= P0_ZERO] if f5 is not None else None
    fig5_empty = at is not None and len(at) and not at["_ok"].iloc[0]
    if window is None or not len(group_rows(st, "seed-window", rd)):
        if at is not None and len(at):
            parts.append(
                f"Fig. 5 window at the paper's P0 = {stated.P0:g} (model P0 = {num(at['P0'].iloc[0]):g}): "
                + ("none feasible" if fig5_empty else f"T from {sig_digits(at['T_min'].iloc[0])} s")
            )
    if rd.P0_sign != 1.0 and len(seed):
        parts.insert(0, f"solved at the model's P0 = {num(seed['P0'].iloc[0]):g}")
    if not seed.empty and flag(seed["verified"]).any():
        verdict = REPRODUCED
    elif seed.empty and not seed_infeasibility(st, rd) and not fig5_empty:
        verdict = NOT_EVALUATED
    else:
        verdict = NOT_REPRODUCED
    return "; ".join(parts) or "no seed group under this reading", verdict, ""


# --------------------------------------------------------------------------- 2-6: Figs. 2-4 on the variants


def _over_variants(st: Study, rd: Reading, test) -> tuple[str, str, str]:
    """Apply ``test(name, traj, sc) -> (ok or None, text)`` to each verified variant."""
    items = []
    for gid in st.variant_groups(rd):
        ch = finest_variant(st, gid, rd)
        name = st.variant_name(gid)
        if ch is None:
            items.append((name, None, f"{name}: no verified row"))
            continue
        ok, text = test(name, ch[1], ch[2])
        items.append((name, ok, f"{name}: {text}"))
    if not items:
        return "no variant under this reading", NOT_EVALUATED, ""
    return _aggregate(items)


def _judge_saturation(st, rd):
    def test(name, traj, sc):
        if not math.isfinite(sc.u_max):
            return None, "unbounded"
        sat = saturated_nodes(traj, sc.u_max)
        return (
            max(sat) >= SATURATION_NODES,
            f"hip {sat[0]}, ankle {sat[1]} of {len(traj['t'])} nodes at {sc.u_max:g} rad/s",
        )

    return _over_variants(st, rd, test)


def _width_text(r) -> str:
    return ", ".join(f"{n} {v[2]:.0f}" for n, v in r.items()) + " deg"


def _judge_largest(st, rd):
    def test(name, traj, sc):
        r = angle_ranges(traj, rd.absolute)
        w = [v[2] for v in r.values()]
        return w[2] > max(w[:2]), "widths " + _width_text(r)

    return _over_variants(st, rd, test)


def _judge_width(st, rd):
    width = PAPER_ANKLE_DEG[1] - PAPER_ANKLE_DEG[0]

    def test(name, traj, sc):
        n, (lo, hi, w) = list(angle_ranges(traj, rd.absolute).items())[2]
        return abs(w - width) <= WIDTH_TOL * width, f"{n} {lo:.1f} to {hi:.1f} deg (width {w:.1f})"

    return _over_variants(st, rd, test)


def _judge_rise_fall(st, rd):
    def test(name, traj, sc):
        y = angles_deg(traj, rd.absolute)[:, 2]
        t = np.asarray(traj["t_dense"])
        turns = turning_points(y)
        label = ANGLE_NAMES[rd.absolute][2]
        if not turns:
            return False, f"{label} monotone from {y[0]:.1f} to {y[-1]:.1f} deg"
        desc = ", ".join(f"a {kind} of {y[k]:.1f} deg at t = {t[k]:.3f} s" for k, kind in turns)
        return (
            turns[0][1] == "max" and len(turns) == 1,
            f"{label} from {y[0]:.1f} deg through {desc} to {y[-1]:.1f} deg",
        )

    return _over_variants(st, rd, test)


def _judge_body(st, rd):
    def test(name, traj, sc):
        lo, hi, w = angle_ranges(traj)["body th1"]
        ok = abs(lo - PAPER_BODY_DEG[0]) <= BODY_TOL_DEG and abs(hi - PAPER_BODY_DEG[1]) <= BODY_TOL_DEG
        return ok, f"body {lo:.1f} to {hi:.1f} deg (width {w:.1f})"

    return _over_variants(st, rd, test)


# --------------------------------------------------------------------------- 7-8: Fig. 5


def _fig5_usable(st, rd):
    """The fig5 rows at the paper's P0 >= 0 with a feasible, verified window, split by what
    their T_max is: (rows, feasible, capped, uncapped with a finite T_max, missing T_max)."""
    rows = fig5_points(st, rd)
    if rows is None:
        return None
    ok = rows[rows["_ok"] & (rows["_P0"] >= -P0_ZERO)]
    finite = ok["T_max"].map(lambda v: math.isfinite(num(v)))
    return rows, ok, ok[ok["_capped"]], ok[~ok["_capped"] & finite], ok[~ok["_capped"] & ~finite]


def _usable_text(ok, capped, unc, missing) -> str:
    return (
        f"{len(unc)} usable point(s) of {len(ok)} feasible at P0 ≥ 0"
        + (f"; {len(capped)} at the cap (not comparable)" if len(capped) else "")
        + (f"; {len(missing)} without a verified T_max" if len(missing) else "")
    )


def _judge_fig5_falls(st, rd):
    parts = _fig5_usable(st, rd)
    if parts is None:
        return "group fig5 not in this study", NOT_EVALUATED, ""
    rows, ok, capped, unc, missing = parts
    cap = rows["window_T_cap"].max()
    empty = rows[~rows["_ok"] & (rows["_P0"] >= -P0_ZERO)]["_P0"]
    desc = []
    if len(capped):
        desc.append(f"T_max ≥ {cap:g} s (cap) for P0 = {runs_text(rows['_P0'], capped['_P0'])}")
    if len(unc):
        desc.append(
            f"uncapped T_max from {sig_digits(unc['T_max'].iloc[0])} s at P0 = {unc['_P0'].iloc[0]:g} to "
            f"{sig_digits(unc['T_max'].iloc[-1])} s at P0 = {unc['_P0'].iloc[-1]:g}"
        )
    if len(missing):
        desc.append(f"no verified T_max at P0 = {runs_text(rows['_P0'], missing['_P0'])}")
    if len(empty):
        desc.append(f"no feasible flight at P0 = {runs_text(rows['_P0'], empty)}")
    value = (
        "; ".join(desc)
        + f" (the paper's P0 ≥ 0, u_max = {umax_text(rows['u_max'].iloc[0])}); "
        + _usable_text(ok, capped, unc, missing)
    )
    # A capped T_max is only a lower bound (claim 8's rule): it is no value to compare,
    # except that one at a larger P0 than an uncapped T_max below the cap is a rise.
    if (
        len(capped)
        and len(unc)
        and capped["_P0"].max() > unc["_P0"].min()
        and (unc.loc[unc["_P0"] < capped["_P0"].max(), "T_max"].astype(float) < cap * (1 - 1e-9)).any()
    ):
        return value + "; a capped T_max follows a shorter one", NOT_REPRODUCED, ""
    if len(unc) < 2:
        return value, NOT_COMPARABLE if len(capped) else NOT_EVALUATED, ""
    tmax = unc["T_max"].astype(float).to_numpy()
    mono = bool(np.all(np.diff(tmax) <= 1e-9 * np.maximum(tmax[:-1], 1.0)))
    scope = f"on the {len(unc)} usable points" if len(unc) < len(ok) else ""
    return value, REPRODUCED if mono else NOT_REPRODUCED, scope if mono else ""


def _judge_fig5_exp(st, rd):
    parts = _fig5_usable(st, rd)
    if parts is None:
        return "group fig5 not in this study", NOT_EVALUATED, ""
    rows, ok, capped, unc, missing = parts
    cap = rows["window_T_cap"].max()
    low = ok[ok["_P0"] <= 0.01 + P0_ZERO]
    low_unc = unc[unc["_P0"] <= 0.01 + P0_ZERO]
    info = ""
    if len(unc) >= 3:
        b, _, r2fit = fit_line(unc["_P0"], np.log(unc["T_max"].astype(float)))
        info = (
            f"; for reference, on the {len(unc)} uncapped points an exponential T_max ~ exp({b:.3g} P0) fits "
            f"with R² = {r2fit:.3f}"
        )
    if low["_capped"].any():
        return (
            f"T_max ≥ {cap:g} s (cap) at P0 = {runs_text(rows['_P0'], low[low['_capped']]['_P0'])}: the longest "
            "flight is not bounded below the cap, so there is no curve to fit (the model has no joint limits); "
            + _usable_text(ok, capped, unc, missing)
            + winding_text(st)
            + info,
            NOT_COMPARABLE,
            "",
        )
    if len(low_unc) >= 3:
        b, _, r2fit = fit_line(low_unc["_P0"], np.log(low_unc["T_max"].astype(float)))
        return (
            f"log-linear fit on {len(low_unc)} points: slope {b:.3g} per kg m^2/s, R² = {r2fit:.3f}",
            REPRODUCED if (r2fit >= 0.9 and b < 0) else NOT_REPRODUCED,
            "",
        )
    return (
        f"{len(low_unc)} usable point(s) in [0, 0.01] of {len(low)} feasible; "
        + _usable_text(ok, capped, unc, missing)
        + info,
        NOT_EVALUATED,
        "",
    )


# --------------------------------------------------------------------------- 9, 12: flight time at P0 = 0


def _fig7_series(st: Study, u: float):
    """The fig7 series at bound ``u`` (rad/s), or None."""
    for vals, g in series_by(st.group("fig7"), "T", ["u_max"]):
        if _same(num(vals[0]), u):
            return g
    return None


def _judge_arbitrary(st, rd):
    u = _stated_bound(st, rd)
    g = _fig7_series(st, u)
    w = p0_window(st)
    items = []
    if g is not None:
        v = g[g["_state"] == "verified"]
        items.append(
            (
                "fig7",
                len(v) == len(g),
                f"fig7 at u_max = {umax_text(u)}: {len(v)} of {len(g)} flight times "
                "verified" + (f" (T from {v['_x'].min():g} to {v['_x'].max():g} s)" if len(v) else ""),
            )
        )
    if w is not None and _same(num(w["u_max"]), u):
        if is_true(w.get("feasible")):
            shortest = g["_x"].min() if g is not None else SHORTEST_PAPER_T_S
            items.append(
                (
                    "window",
                    num(w["T_min"]) <= shortest + 1e-12 and is_true(w.get("T_max_capped")),
                    f"window at P0 = 0: {sig_digits(w['T_min'])} s to "
                    + cap_text(w.get("T_max"), w.get("T_max_capped"), w.get("window_T_cap")),
                )
            )
        else:
            items.append(("window", False, f"no feasible flight time at P0 = 0, u_max = {umax_text(u)}"))
    if not items:
        return f"no fig7 series or window at u_max = {umax_text(u)}", NOT_EVALUATED, ""
    value = "; ".join(t for _, _, t in items)
    return value, REPRODUCED if all(ok for _, ok, _ in items) else NOT_REPRODUCED, ""


def _judge_fig7(st, rd):
    u = _stated_bound(st, rd)
    g = _fig7_series(st, u)
    if g is None:
        return f"no fig7 series at u_max = {umax_text(u)}", NOT_EVALUATED, ""
    v = g[g["_state"] == "verified"]
    if len(v) < 2:
        return f"u_max = {umax_text(u)}: {len(v)} verified point(s)", NOT_EVALUATED, ""
    T, J = v["_x"].to_numpy(), v["cost"].astype(float).to_numpy()
    falling = bool(np.all(np.diff(J) <= 1e-9 * J[:-1]))
    slopes_ok, slopes = _slope_signs(v["dJ_dT"], -1, "dJ/dT")
    mono = falling and slopes_ok  # the sweep and the optima's own derivatives agree
    p = (
        f"u_max = {umax_text(u)}: {len(v)} of {len(g)} verified, J {J[0]:.4g} at {T[0]:g} s to {J[-1]:.4g} "
        f"rad^2/s at {T[-1]:g} s, " + ("monotone" if falling else "not monotone") + slopes
    )
    if math.isinf(u):
        jt = J * T
        p += f"; J T = {np.median(jt):.5g} rad^2 within {100 * np.ptp(jt) / np.median(jt):.2g} %"
    mid = np.isclose(T, T_SPLIT_S)
    if not mono:
        return p, NOT_REPRODUCED, ""
    if T[0] < T_SPLIT_S < T[-1] and mid.any():
        Jm = J[mid][0]
        ratio = ((J[0] - Jm) / (T_SPLIT_S - T[0])) / max((Jm - J[-1]) / (T[-1] - T_SPLIT_S), 1e-300)
        p += f"; mean slope below {T_SPLIT_S:g} s is {ratio:.3g} times the one above"
        return p, REPRODUCED if ratio >= SHARP_RATIO else NOT_REPRODUCED, ""
    return (
        p + f"; no verified flight on both sides of {T_SPLIT_S:g} s",
        REPRODUCED,
        f"for T >= {T[0]:g} s (the sharp fall below {T_SPLIT_S:g} s is not checkable: no verified flight there)",
    )


def _slope_signs(derivatives, sign: int, name: str) -> tuple[bool, str]:
    """Whether the optima's own derivatives (``dJ_dP0``, ``dJ_dT``: methods.sensitivity)
    have the sign ``sign`` a monotone claim needs, and the text saying so; (True, "")
    where the rows carry none (a store from before they were recorded)."""
    d = derivatives.astype(float).dropna()
    if d.empty:
        return True, ""
    agree = int((sign * d >= 0).sum())
    return agree == len(d), (
        f"; {name} {'≥' if sign > 0 else '≤'} 0 at {agree} of {len(d)} points ({d.min():.4g} to {d.max():.4g})"
    )


# --------------------------------------------------------------------------- 10-11: Fig. 6


def _fig6_reading(st: Study, rd: Reading):
    """The fig6 series at the reading's bound, with ``_x`` the paper's P0: [(T, frame)]."""
    u = _stated_bound(st, rd)
    out = []
    for vals, g in series_by(st.group("fig6"), "P0", ["T", "u_max"]):
        if _same(num(vals[1]), u):
            g = g.copy()
            g["_x"] = g["_x"].map(lambda p: 0.0 if abs(p) < P0_ZERO else rd.paper_P0(p))
            out.append((vals[0], g.sort_values("_x")))
    return out


def _judge_fig6_line(st, rd):
    series = _fig6_reading(st, rd)
    if not series:
        return f"no fig6 series at u_max = {umax_text(_stated_bound(st, rd))}", NOT_EVALUATED, ""
    items = []
    for T, g in series:
        v = g[g["_state"] == "verified"]
        pos = v[v["_x"] >= -P0_ZERO]
        label = f"T = {T:g} s"
        if len(pos) < 3:
            items.append((label, None, f"{label}: {len(pos)} verified point(s) at P0 ≥ 0, too few"))
            continue
        b, _, r2fit = fit_line(pos["_x"], pos["cost"].astype(float))
        mono = bool(np.all(np.diff(pos["cost"].astype(float)) >= 0))
        low = pos.loc[pos["cost"].astype(float).idxmin(), "_x"]
        slopes_ok, slopes = _slope_signs(pos["dJ_dP0"].map(rd.paper_P0), +1, "dJ/dP0")
        items.append(
            (
                label,
                mono and r2fit >= LINEAR_R2 and slopes_ok,
                f"{label}: {len(pos)} verified at P0 ≥ 0 ({pos['_x'].min():g} to {pos['_x'].max():g}), "
                + ("monotone" if mono else f"not monotone (lowest at P0 = {low:g})")
                + f", slope {b:.4g} rad^2/s per kg m^2/s, R² = {r2fit:.2f}"
                + slopes,
            )
        )
    return _aggregate(items)


def _judge_fig6_zero(st, rd):
    series = _fig6_reading(st, rd)
    if not series:
        return f"no fig6 series at u_max = {umax_text(_stated_bound(st, rd))}", NOT_EVALUATED, ""
    items = []
    for T, g in series:
        v = g[(g["_state"] == "verified") & (g["_x"] >= -P0_ZERO)]
        label = f"T = {T:g} s"
        if len(v) < 3 or not (v["_x"].abs() <= P0_ZERO).any():
            items.append(
                (
                    label,
                    None,
                    f"{label}: {len(v)} verified point(s) at P0 ≥ 0"
                    + ("" if (v["_x"].abs() <= P0_ZERO).any() else ", none at P0 = 0"),
                )
            )
            continue
        best = v.loc[v["cost"].astype(float).idxmin()]
        items.append(
            (
                label,
                abs(best["_x"]) <= P0_ZERO,
                f"{label}: min J = {num(best['cost']):.4g} rad^2/s at P0 = {best['_x']:g} "
                f"(P0 T = {best['_x'] * T:.3g} kg m^2)",
            )
        )
    value, verdict, scope = _aggregate(items)
    react, p0t = straight_path_balance(st.stated())
    value += (
        f"; the straight joint path turns the body by {react:.1f} deg at P0 = 0, a model drift "
        f"P0 T = {p0t:.3g} kg m^2 cancels it (closed form from D(x))"
    )
    return value, verdict, scope


# --------------------------------------------------------------------------- 13-15: Figs. 8-9, ballistics


def _short_case(st: Study, u: float):
    """The T = 0.1 s, P0 = 0 case without clearance at bound ``u``: from fig8, else fig7."""
    for gid in ("fig8", "fig7"):
        rows = st.group(gid)
        if rows.empty:
            continue
        hit = rows[
            np.isclose(rows["T"].map(num), SHORTEST_PAPER_T_S)
            & ~flag(rows["toe_clearance"])
            & rows["u_max"].map(lambda x: _same(num(x), u))
            & (rows["P0"].map(num).abs() <= P0_ZERO)
        ]
        if len(hit):
            return hit.iloc[0]
    return None


def _strike(st: Study, rd: Reading):
    """(value, verdict, scope) of the toe strike at T = 0.1 s under reading ``rd``."""
    u = _stated_bound(st, rd)
    r = _short_case(st, u)
    if r is None:
        return f"no T = {SHORTEST_PAPER_T_S:g} s case at P0 = 0, u_max = {umax_text(u)}", NOT_EVALUATED, ""
    state = state_text(r)
    if state != "verified":
        if "infeasible" in state.lower():
            w = p0_window(st)
            extra = (
                f"; the window at P0 = 0 starts at {sig_digits(w['T_min'])} s"
                if w is not None and _same(num(w["u_max"]), u) and is_true(w.get("feasible"))
                else ""
            )
            return f"{r['case']}: {state}: no such flight at u_max = {umax_text(u)}{extra}", NOT_REPRODUCED, ""
        return f"{r['case']}: {state}, so not counted", NOT_EVALUATED, ""
    traj = st.trajectory(r["case"])
    t, h = np.asarray(traj["t_dense"]), np.asarray(traj["toe_dense"])
    inner = (t > 0) & (t <= STRIKE_WINDOW_S)
    below = np.nonzero((h < -STRIKE_DEPTH_M) & (t > 0) & (t < t[-1]))[0]
    value = (
        f"u_max = {umax_text(u)}: min toe height over (0, {STRIKE_WINDOW_S:g}] s = {1000 * h[inner].min():.2f} "
        f"mm, h({STRIKE_WINDOW_S:g} s) = {1000 * np.interp(STRIKE_WINDOW_S, t, h):.1f} mm; lowest inside the "
        f"whole flight {1000 * num(r.get('toe_min_m')):.2f} mm"
    )
    if len(below):
        value += f"; first below ground at t = {t[below[0]]:.4f} s"
    strikes = bool(len(below)) and t[below[0]] <= STRIKE_WINDOW_S
    return value, REPRODUCED if strikes else NOT_REPRODUCED, ""


def _ballistic_grid(st: Study):
    """The dense T grid (s) over the studied flight times (fig8, else fig7), or None."""
    Ts = [num(t) for gid in ("fig8", "fig7") for t in st.group(gid).get("T", [])]
    Ts = [t for t in Ts if math.isfinite(t)]
    if len(Ts) < 2:
        return None
    return np.linspace(min(Ts), max(Ts), BALLISTIC_POINTS)


def _lift(sc: hopmodel.Scenario) -> float:
    """Height (m) the centre of mass gains from take-off to landing: (F-G)_y(x0) - (F-G)_y(xT)."""
    d0, dT = (float(hopmodel.toe_rel_com(x, sc.params)[1]) for x in (sc.x0, sc.xT))
    return d0 - dT


def _ballistics(sc: hopmodel.Scenario, T: np.ndarray):
    """Over flight times ``T`` (s): vy0 (m/s), the highest centre-of-mass point above take-off
    (m) and the horizontal distance (m), in closed form (docs/model.md: vy0 = lift / T + g T / 2,
    y_G - y_G(0) = vy0 t - g t^2 / 2, x distance vx0 T); :func:`hopmodel.vy0` on a grid."""
    g = sc.params.g
    vy = _lift(sc) / T + g * T / 2
    rise = np.where(vy / g <= T, vy**2 / (2 * g), vy * T - g * T**2 / 2)
    return vy, rise, sc.vx0 * T


def _judge_height(st, rd):
    T = _ballistic_grid(st)
    if T is None:
        return "groups fig8 and fig7 not in this study", NOT_EVALUATED, ""
    sc = st.stated()
    _, rise, dist = _ballistics(sc, T)
    ok = (np.diff(rise) >= -1e-12) & (np.diff(dist) >= -1e-12)
    verdict, scope = _scope_runs(T, ok)
    lift = _lift(sc)
    value = (
        f"over T = {T[0]:g} to {T[-1]:g} s ({len(T)} points): rise {rise[0]:.3f} to {rise[-1]:.3f} m, distance "
        f"{dist[0]:.2f} to {dist[-1]:.2f} m (distance = vx0 T, vx0 = {sc.vx0:g} m/s, not given by the paper)"
    )
    if lift > 0:
        value += (
            f"; for T <= {math.sqrt(2 * lift / sc.params.g):.3f} s the highest point is the landing, {lift:.3f} m up"
        )
    return value, verdict, scope


def _judge_vy0(st, rd):
    T = _ballistic_grid(st)
    if T is None:
        return "groups fig8 and fig7 not in this study", NOT_EVALUATED, ""
    sc = st.stated()
    vy = _ballistics(sc, T)[0]
    verdict, scope = _scope_runs(T, np.diff(vy) >= 0)
    lift = _lift(sc)
    value = f"vy0 {vy[0]:.3f} m/s at T = {T[0]:g} s to {vy[-1]:.3f} m/s at {T[-1]:g} s"
    if lift > 0:
        value += (
            f"; vy0 = {lift:.4f} m / T + g T / 2 is smallest, {vy.min():.3f} m/s, at T = "
            f"{math.sqrt(2 * lift / sc.params.g):.3f} s, and below that a shorter flight needs more"
        )
    return value, verdict, scope


# --------------------------------------------------------------------------- the list


_VAR = ()

CLAIMS = (
    Claim(
        1,
        lambda st: f"The seed ({seed_words(st.stated())}) reaches the goal within T (Sec. 4, Figs. 2-4).",
        lambda st: (
            "reproduced if a method's solution of the seed verifies (independent re-integration); not "
            "reproduced if none does, or if no flight of its T exists (the minimum control bound and the "
            "windows say by how much)"
        ),
        ("p0",),
        _judge_seed,
        ("tab-seed", "tab-seed-bound", "tab-seed-window"),
        "feasibility",
    ),
    Claim(
        2,
        lambda st: "When a control would exceed its limit it runs along the limit (Fig. 4).",
        lambda st: (
            f"on each verified variant with a bound, some control is within {SATURATION_TOL:g} (relative) "
            f"of u_max at >= {SATURATION_NODES} nodes (the seed itself is infeasible, so the nearest "
            "feasible variants stand in); scoped to the variants where it holds"
        ),
        ("p0",),
        _judge_saturation,
        _VAR,
        "figures-2-4",
    ),
    Claim(
        3,
        lambda st: "The ankle joint's range is the largest of the three (Fig. 3).",
        lambda st: (
            "the third curve (ankle th23; absolute angles: foot th3) is wider than the other two on each "
            "verified variant; scoped to the variants where it holds"
        ),
        ("p0", "angles"),
        _judge_largest,
        _VAR,
        "figures-2-4",
    ),
    Claim(
        4,
        lambda st: (
            f"The ankle ranges over about {PAPER_ANKLE_DEG[0]:g} to {PAPER_ANKLE_DEG[1]:g} deg, a width "
            f"of {PAPER_ANKLE_DEG[1] - PAPER_ANKLE_DEG[0]:g} deg (Fig. 3)."
        ),
        lambda st: (
            f"the third curve's width within ±{100 * WIDTH_TOL:g} % of "
            f"{PAPER_ANKLE_DEG[1] - PAPER_ANKLE_DEG[0]:g} deg on each verified variant, scoped to those "
            "where it holds; the end values are not compared (the paper's curve does not pass through its "
            "own boundary values)"
        ),
        ("p0", "angles"),
        _judge_width,
        _VAR,
        "figures-2-4",
    ),
    Claim(
        5,
        lambda st: "The foot's joint first rises, then falls (Fig. 3).",
        lambda st: (
            f"the third curve has exactly one turning point (reversals under {TURN_TOL_DEG:g} deg ignored) "
            "and it is a "
            "maximum, on each verified variant; scoped to those where it holds"
        ),
        ("p0", "angles"),
        _judge_rise_fall,
        _VAR,
        "figures-2-4",
    ),
    Claim(
        6,
        lambda st: f"The body swings between about {PAPER_BODY_DEG[0]:g} and {PAPER_BODY_DEG[1]:g} deg (Fig. 3).",
        lambda st: (
            f"min and max of th1 each within ±{BODY_TOL_DEG:g} deg of {PAPER_BODY_DEG[0]:g} and "
            f"{PAPER_BODY_DEG[1]:g} deg on each verified variant (th1 is the same in both angle readings); "
            "scoped to those where it holds"
        ),
        ("p0",),
        _judge_body,
        _VAR,
        "figures-2-4",
    ),
    Claim(
        7,
        lambda st: (
            "The maximum allowable flight time falls as the initial angular momentum P0 grows (Fig. 5, conclusion 1)."
        ),
        lambda st: (
            "T_max never increases with the paper's P0 over the feasible swept P0 ≥ 0 with a verified, "
            "uncapped T_max (a capped one is a lower bound only, as in claim 8: not comparable; it counts "
            "against the claim only where it follows a shorter T_max); not comparable if fewer than 2 "
            "such points remain because the others are capped, not evaluated if because they are missing"
        ),
        ("p0",),
        _judge_fig5_falls,
        ("fig-5-window", "tab-fig5"),
        "figure-5",
    ),
    Claim(
        8,
        lambda st: "Below P0 = 0.01 kg m^2/s the maximum flight time falls roughly exponentially (Fig. 5).",
        lambda st: (
            "not comparable if any feasible P0 in [0, 0.01] reaches the search cap; else a line through "
            "log T_max against P0 on >= 3 points in [0, 0.01] with R² >= 0.9 and negative slope"
        ),
        ("p0",),
        _judge_fig5_exp,
        ("fig-5-window", "tab-fig5"),
        "figure-5",
    ),
    Claim(
        9,
        lambda st: "At P0 = 0 the flight time can be chosen arbitrarily (Sec. 4 and conclusion 1).",
        lambda st: (
            "reproduced if at P0 = 0 under the reading's bound every fig7 flight time verifies and, where "
            "the study has the Fig. 5 window for that bound, it reaches from the shortest fig7 time to the "
            "cap"
        ),
        ("bound",),
        _judge_arbitrary,
        ("fig-5-window", "fig-7-cost-T", "tab-fig7"),
        "figure-7",
    ),
    Claim(
        10,
        lambda st: "J grows with P0, approximately along a straight line (Fig. 6).",
        lambda st: (
            f"on each fig6 series (T) at the reading's bound with >= 3 verified points at the paper's "
            f"P0 ≥ 0: J non-decreasing in P0 and a least-squares line with R² >= {LINEAR_R2:g}; scoped to "
            "the series where it holds"
        ),
        ("p0", "bound"),
        _judge_fig6_line,
        ("fig-6-cost-P0", "tab-fig6"),
        "figure-6",
    ),
    Claim(
        11,
        lambda st: "Initial angular momentum is unfavourable: P0 should be zero at take-off (Sec. 4, conclusion 1).",
        lambda st: (
            "on each fig6 series at the reading's bound with >= 3 verified points at the paper's P0 ≥ 0, "
            "one of them at 0, the smallest verified J lies at P0 = 0; scoped to the series where it holds"
        ),
        ("p0", "bound"),
        _judge_fig6_zero,
        ("fig-6-cost-P0", "tab-fig6"),
        "figure-6",
    ),
    Claim(
        12,
        lambda st: (
            f"At P0 = 0, J falls as the flight time grows, sharply below {T_SPLIT_S:g} s (Fig. 7, conclusion 2)."
        ),
        lambda st: (
            f"over the verified fig7 points at the reading's bound: J non-increasing in T, and the mean "
            f"slope |dJ/dT| below {T_SPLIT_S:g} s >= {SHARP_RATIO:g} times the one above; scoped to the "
            "verified flight times when none lies below"
        ),
        ("bound",),
        _judge_fig7,
        ("fig-7-cost-T", "tab-fig7"),
        "figure-7",
    ),
    Claim(
        13,
        lambda st: (
            f"At T = {SHORTEST_PAPER_T_S:g} s the toe is below the ground in the first "
            f"{STRIKE_WINDOW_S:g} s: the foot strikes the ground (Fig. 8, 9)."
        ),
        lambda st: (
            f"reproduced if the T = {SHORTEST_PAPER_T_S:g} s flight at P0 = 0 without clearance, at the "
            f"reading's bound, verifies and its dense toe height is below -{STRIKE_DEPTH_M:g} m at some t in "
            f"(0, {STRIKE_WINDOW_S:g}] s; not reproduced if it does not, or if that flight is infeasible"
        ),
        ("bound",),
        _strike,
        ("fig-8-toe", "tab-fig8", "fig-9-posture"),
        "figures-8-9",
    ),
    Claim(
        14,
        lambda st: (
            "Shorter flights lower the height and the horizontal distance of the centre of mass (Fig. 8 "
            "text, conclusion 2)."
        ),
        lambda st: (
            f"from the ballistic path on {BALLISTIC_POINTS} flight times over the studied range: the highest "
            "centre-of-mass point above take-off and the horizontal distance are non-decreasing in T; scoped "
            "to the T where it holds"
        ),
        (),
        _judge_height,
        ("fig-8-toe", "tab-fig8"),
        "figures-8-9",
    ),
    Claim(
        15,
        lambda st: (
            "Longer flights need a greater vertical take-off velocity of the centre of mass (Sec. 4, conclusion 2)."
        ),
        lambda st: (
            f"vy0(T) from the ballistics (model.md), on {BALLISTIC_POINTS} flight times over the studied "
            "range, is non-decreasing in T; scoped to the T where it holds"
        ),
        (),
        _judge_vy0,
        ("fig-8-toe", "tab-fig8"),
        "figures-8-9",
    ),
)


def evaluate(st: Study) -> list[dict]:
    """Every claim under every reading of the conventions that affect it.

    Returns
    -------
    list of dict
        One per claim and reading: ``id``, ``claim``, ``reading`` (a key of
        :mod:`.readings`), ``verdict`` (one of :data:`VERDICTS`), ``scope`` ("" or where a
        scoped verdict holds), ``value``, ``rule``, ``anchors``, ``section``.
    """
    out = []
    for c in CLAIMS:
        text, rule = c.text(st), c.rule(st)
        for rd in readings(st.readings, c.affects):
            value, verdict, scope = c.judge(st, rd)
            out.append(
                {
                    "id": c.id,
                    "claim": text,
                    "reading": rd.key,
                    "verdict": verdict,
                    "scope": scope,
                    "value": value,
                    "rule": rule,
                    "anchors": list(c.anchors),
                    "section": c.section,
                }
            )
    return out


def summary(st: Study, rows: list[dict]) -> list[dict]:
    """Per full reading (every declared convention fixed): the count of each verdict over
    the claims, each claim judged under that reading's projection on what affects it."""
    by = {(r["id"], r["reading"]): r for r in rows}
    out = []
    for rd in full_readings(st.readings):
        counts = dict.fromkeys(VERDICTS, 0)
        scoped = 0
        for c in CLAIMS:
            r = by[(c.id, project(rd, c.affects))]
            counts[r["verdict"]] += 1
            scoped += bool(r["scope"]) and r["verdict"] == REPRODUCED
        out.append({"reading": rd.key, **counts, "of them scoped": scoped})
    return out
