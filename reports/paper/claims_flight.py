"""The paper's claims on the shortest flight and the ballistics: claims 13-15 (Figs. 8-9, Sec. 4)."""

from __future__ import annotations

import math

import numpy as np

import hopmodel
from studies.records import flag, is_true

from .data import (
    NOT_EVALUATED,
    NOT_REPRODUCED,
    REPRODUCED,
    SHORTEST_PAPER_T_S,
    STRIKE_DEPTH_M,
    STRIKE_WINDOW_S,
    p0_window,
)
from .judging import Claim, same_bound, scope_runs, stated_bound
from .readings import Reading
from .study import P0_ZERO, Study, num
from .text import sig_digits, state_text, umax_text

__all__ = ["CLAIMS", "BALLISTIC_POINTS"]

#: Points of the dense T grid on which the ballistic claims are judged.
BALLISTIC_POINTS = 4000


# --------------------------------------------------------------------------- 13-15: Figs. 8-9, ballistics


def _short_case(st: Study, u: float):
    """The ``SHORTEST_PAPER_T_S``, P0 = 0 case without clearance at bound ``u``: from fig8, else fig7."""
    for gid in ("fig8", "fig7"):
        rows = st.group(gid)
        if rows.empty:
            continue
        hit = rows[
            np.isclose(rows["T"].map(num), SHORTEST_PAPER_T_S)
            & ~flag(rows["toe_clearance"])
            & rows["u_max"].map(lambda x: same_bound(num(x), u))
            & (rows["P0"].map(num).abs() <= P0_ZERO)
        ]
        if len(hit):
            return hit.iloc[0]
    return None


def _strike(st: Study, rd: Reading):
    """(value, verdict, scope) of the toe strike at ``SHORTEST_PAPER_T_S`` under reading ``rd``."""
    u = stated_bound(st, rd)
    r = _short_case(st, u)
    if r is None:
        return f"no T = {SHORTEST_PAPER_T_S:g} s case at P0 = 0, u_max = {umax_text(u)}", NOT_EVALUATED, ""
    state = state_text(r)
    if state != "verified":
        if r["outcome"] == "infeasible":
            w = p0_window(st)
            extra = (
                f"; the window at P0 = 0 starts at {sig_digits(w['T_min'])} s"
                if w is not None and same_bound(num(w["u_max"]), u) and is_true(w.get("feasible"))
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
    verdict, scope = scope_runs(T, ok)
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
    verdict, scope = scope_runs(T, np.diff(vy) >= 0)
    lift = _lift(sc)
    value = f"vy0 {vy[0]:.3f} m/s at T = {T[0]:g} s to {vy[-1]:.3f} m/s at {T[-1]:g} s"
    if lift > 0:
        value += (
            f"; vy0 = {lift:.4f} m / T + g T / 2 is smallest, {vy.min():.3f} m/s, at T = "
            f"{math.sqrt(2 * lift / sc.params.g):.3f} s, and below that a shorter flight needs more"
        )
    return value, verdict, scope


CLAIMS = (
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
