"""The paper's claims on the energy J: at P0 = 0 against the flight time, and against P0 (claims 9-12, Figs. 5-7)."""

from __future__ import annotations

import math

import numpy as np

from studies.records import is_true

from .data import (
    LINEAR_R2,
    NOT_EVALUATED,
    NOT_REPRODUCED,
    REPRODUCED,
    SHARP_RATIO,
    SHORTEST_PAPER_T_S,
    T_SPLIT_S,
    fit_line,
    p0_window,
    series_by,
    straight_path_balance,
)
from .judging import Claim, aggregate, same_bound, stated_bound
from .readings import Reading
from .study import P0_ZERO, Study, num
from .text import cap_text, sig_digits, umax_text

__all__ = ["CLAIMS"]

# --------------------------------------------------------------------------- 9, 12: flight time at P0 = 0


def _fig7_series(st: Study, u: float):
    """The fig7 series at bound ``u`` (rad/s), or None."""
    for vals, g in series_by(st.group("fig7"), "T", ["u_max"]):
        if same_bound(num(vals[0]), u):
            return g
    return None


def _judge_arbitrary(st, rd):
    u = stated_bound(st, rd)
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
    if w is not None and same_bound(num(w["u_max"]), u):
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
    u = stated_bound(st, rd)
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
    u = stated_bound(st, rd)
    out = []
    for vals, g in series_by(st.group("fig6"), "P0", ["T", "u_max"]):
        if same_bound(num(vals[1]), u):
            g = g.copy()
            g["_x"] = g["_x"].map(lambda p: 0.0 if abs(p) < P0_ZERO else rd.paper_P0(p))
            out.append((vals[0], g.sort_values("_x")))
    return out


def _judge_fig6_line(st, rd):
    series = _fig6_reading(st, rd)
    if not series:
        return f"no fig6 series at u_max = {umax_text(stated_bound(st, rd))}", NOT_EVALUATED, ""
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
    return aggregate(items)


def _judge_fig6_zero(st, rd):
    series = _fig6_reading(st, rd)
    if not series:
        return f"no fig6 series at u_max = {umax_text(stated_bound(st, rd))}", NOT_EVALUATED, ""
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
    value, verdict, scope = aggregate(items)
    react, p0t = straight_path_balance(st.stated())
    value += (
        f"; the straight joint path turns the body by {react:.1f} deg at P0 = 0, a model drift "
        f"P0 T = {p0t:.3g} kg m^2 cancels it (closed form from D(x))"
    )
    return value, verdict, scope


CLAIMS = (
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
)
