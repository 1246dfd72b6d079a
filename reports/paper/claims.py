"""The paper report's claims: each checkable claim of Sections 4 and 5, its rule, the value the
study reproduces and the verdict."""

from __future__ import annotations

import math

import numpy as np

import hopmodel

from .data import (
    REPRODUCED, NOT_REPRODUCED, NOT_COMPARABLE, NOT_EVALUATED, PAPER_ANKLE_DEG, PAPER_BODY_DEG, BODY_TOL_DEG,
    WIDTH_TOL, SATURATION_TOL, SATURATION_NODES, STRIKE_WINDOW_S, STRIKE_DEPTH_M, LINEAR_R2, SHARP_RATIO,
    T_SPLIT_S, VY0_TOL, SHORTEST_PAPER_T_S, P0_ZERO, VARIANTS, _col, _true, _flag, _num, _g, _umax_text, _state,
    _cap_text, _runs, _fit_line, _bound_summary, _window_summary, _window_text, _variant, _saturation, _winding,
    _straight_path_balance, _series, _seed_infeasibility, _fig6_series, _p0_window, _fig8_rows, _variant_ranges,
    _fig5_points,
)


def _claim(claim, value, verdict, rule, anchors, section):
    return {"claim": claim, "value": value, "verdict": verdict, "rule": rule, "anchors": anchors,
            "section": section}


def _claim_seed(st):
    seed, bound, window = st.group("seed"), _bound_summary(st), _window_summary(st.group("seed-window"))
    text = ("The seed (x0 = [-5, -25, -18] deg, xT = [-5, -125, -35] deg, T = 0.5 s, P0 = 0.02 kg m^2/s) reaches the "
            "goal within T with u_max = 6 rad/s (Sec. 4, Figs. 2-4).")
    rule = ("reproduced if a method's solution of the seed verifies (independent re-integration); not reproduced if "
            "none does (the minimum control bound and the window at 6 rad/s say by how much)")
    anchors = ["tab-seed", "tab-seed-bound", "tab-seed-window"]
    if seed.empty and bound is None and window is None:
        return _claim(text, "groups seed, seed-bound, seed-window not in this study", NOT_EVALUATED, rule, anchors,
                      "feasibility")
    parts = [f"{r['case']}: {_state(r)}" + (f" (terminal error {_g(r.get('terminal_error'), 3)} rad)"
                                           if _state(r) != "verified" else "") for _, r in seed.iterrows()]
    if bound is not None and bound["n"]:
        span = (f"{_g(bound['min'], 5)} rad/s" if bound["n"] == 1
                else f"{_g(bound['min'], 5)}-{_g(bound['max'], 5)} rad/s")
        parts.append(f"minimum bound {span} ({bound['n']} methods/meshes, spread {_g(100 * bound['spread_rel'], 2)} %, "
                     f"bracketed {bound['bracketed']}/{bound['n']})")
    if window is not None:
        parts.append(_window_text(window))
    if not seed.empty and _flag(seed, "verified").any():
        verdict = REPRODUCED
    elif seed.empty and not _seed_infeasibility(st):  # neither a solve of the seed nor evidence against it
        verdict = NOT_EVALUATED
    else:
        verdict = NOT_REPRODUCED
    return _claim(text, "; ".join(parts), verdict, rule, anchors, "feasibility")


def _claim_saturation(st):
    text = "When a control would exceed its limit it runs along the limit (Fig. 4)."
    rule = (f"on each variant with a bound, some control is within {SATURATION_TOL:g} (relative) of u_max at >= "
            f"{SATURATION_NODES} nodes (the seed itself is infeasible, so the variants stand in)")
    parts, ok = [], []
    for gid, name in VARIANTS:
        ch = _variant(st, gid)
        if ch is None:
            continue
        _, traj, sc = ch
        if not math.isfinite(sc.u_max):
            continue
        sat = _saturation(traj, sc.u_max)
        parts.append(f"{name}: hip {sat[0]}, ankle {sat[1]} of {len(traj['t'])} nodes at {sc.u_max:g} rad/s")
        ok.append(max(sat) >= SATURATION_NODES)
    anchors = [f"fig-{n}" for _, n in VARIANTS]
    if not ok:
        return _claim(text, "no verified variant in this study", NOT_EVALUATED, rule, anchors, "figures-2-4")
    return _claim(text, "; ".join(parts), REPRODUCED if all(ok) else NOT_REPRODUCED, rule, anchors, "figures-2-4")


def _claims_ranges(st):
    ranges = _variant_ranges(st)
    anchors = [f"fig-{n}" for _, n in VARIANTS]
    conv = " Angles in model.md's convention."
    lo, hi = PAPER_ANKLE_DEG
    width = hi - lo
    texts = ("The ankle joint's range is the largest of the three (Fig. 3).",
             f"The ankle ranges over about {lo:g} to {hi:g} deg, a width of {width:g} deg (Fig. 3).",
             "The foot's joint first rises, then falls (Fig. 3).",
             f"The body swings between about {PAPER_BODY_DEG[0]:g} and {PAPER_BODY_DEG[1]:g} deg (Fig. 3).")
    rules = ("ankle width > hip and body widths on every verified variant",
             f"width within ±{100 * WIDTH_TOL:g} % of {width:g} deg on every verified variant; the end values are not "
             "comparable: the paper's curve does not pass through its own boundary values th23 = -18 and -35 deg, so "
             "its convention differs",
             "the direction depends on the sign convention of the paper's ankle angle, which is not stated (its "
             "values do not match its own x0 and xT); only the shape (one turning point) is compared",
             f"min and max of th1 each within ±{BODY_TOL_DEG:g} deg of {PAPER_BODY_DEG[0]:g} and "
             f"{PAPER_BODY_DEG[1]:g} deg on every verified variant (th1 is comparable: the paper's x0 and xT body "
             "angle, -5 deg, is ours)")
    if not ranges:
        return [_claim(t, "no verified variant in this study", NOT_EVALUATED, r, anchors, "figures-2-4")
                for t, r in zip(texts, rules)]
    fmt = lambda j: "; ".join(f"{n}: {r[j][0]:.1f} to {r[j][1]:.1f} deg (width {r[j][2]:.1f})"  # noqa: E731
                              for n, r in ranges)
    largest = "; ".join(f"{n}: widths body {r['body'][2]:.0f}, hip {r['hip'][2]:.0f}, ankle {r['ankle'][2]:.0f} deg"
                        for n, r in ranges)
    v1 = REPRODUCED if all(r["ankle"][2] > max(r["hip"][2], r["body"][2]) for _, r in ranges) else NOT_REPRODUCED
    v2 = REPRODUCED if all(abs(r["ankle"][2] - width) <= WIDTH_TOL * width for _, r in ranges) else NOT_REPRODUCED
    turning = []
    for gid, name in VARIANTS:
        ch = _variant(st, gid)
        if ch is None:
            continue
        th = np.degrees(np.asarray(ch[1]["x_dense"])[:, 2])
        t = np.asarray(ch[1]["t_dense"])
        k = int(np.argmin(th)) if th.min() < min(th[0], th[-1]) else int(np.argmax(th))
        kind = "falls to a minimum" if th[k] < th[0] else "rises to a maximum"
        turning.append(f"{name}: th23 {kind} of {th[k]:.1f} deg at t = {t[k]:.3f} s, then turns back to "
                       f"{th[-1]:.1f} deg")
    body_ok = all(abs(r["body"][0] - PAPER_BODY_DEG[0]) <= BODY_TOL_DEG and
                  abs(r["body"][1] - PAPER_BODY_DEG[1]) <= BODY_TOL_DEG for _, r in ranges)
    return [_claim(texts[0], largest + "." + conv, v1, rules[0], anchors, "figures-2-4"),
            _claim(texts[1], "ankle " + fmt("ankle") + "." + conv, v2, rules[1], anchors, "figures-2-4"),
            _claim(texts[2], "; ".join(turning) + " (mirror image of rise-then-fall)." + conv, NOT_COMPARABLE,
                   rules[2], anchors, "figures-2-4"),
            _claim(texts[3], "body " + fmt("body") + "." + conv, REPRODUCED if body_ok else NOT_REPRODUCED,
                   rules[3], anchors, "figures-2-4")]


def _claims_fig5(st):
    rows = _fig5_points(st)
    a = ["fig-5-window", "tab-fig5"]
    t1 = "The maximum allowable flight time falls as the initial angular momentum P0 grows (Fig. 5, conclusion 1)."
    r1 = "T_max (a capped value counted as the cap) never increases with P0 over the feasible swept P0 ≥ 0"
    t2 = "Below P0 = 0.01 kg m^2/s the maximum flight time falls roughly exponentially (Fig. 5)."
    r2 = ("not comparable if any feasible P0 in [0, 0.01] reaches the search cap; else a line through log T_max "
          "against P0 on >= 3 points in [0, 0.01] with R² >= 0.9 and negative slope")
    if rows is None:
        return [_claim(t1, "group fig5 not in this study", NOT_EVALUATED, r1, a, "figure-5"),
                _claim(t2, "group fig5 not in this study", NOT_EVALUATED, r2, a, "figure-5")]
    ok = rows[rows["_ok"] & (rows["_P0"] >= 0)]
    cap = _col(rows, "window_T_cap").map(_num).max()
    tmax = np.where(ok["_capped"], cap, ok["T_max"].map(_num))
    empty = rows[~rows["_ok"]]["_P0"]
    capped_p = ok[ok["_capped"]]["_P0"]
    unc = ok[~ok["_capped"]]
    desc = []
    if len(capped_p):
        desc.append(f"T_max ≥ {cap:g} s (cap) for P0 = {_runs(rows['_P0'], capped_p)}")
    if len(unc) == 1:
        desc.append(f"T_max {_g(unc['T_max'].iloc[0])} s at P0 = {unc['_P0'].iloc[0]:g}")
    elif len(unc):
        desc.append(f"uncapped T_max from {_g(unc['T_max'].iloc[0])} s at P0 = {unc['_P0'].iloc[0]:g} to "
                    f"{_g(unc['T_max'].iloc[-1])} s at P0 = {unc['_P0'].iloc[-1]:g}")
    if len(empty):
        desc.append(f"no feasible flight at P0 = {_runs(rows['_P0'], empty)}")
    value = "; ".join(desc) + f" (u_max = {_umax_text(rows['u_max'].iloc[0])})"
    if len(ok) < 2:
        c1 = _claim(t1, value, NOT_EVALUATED, r1 + " (fewer than 2 feasible P0 ≥ 0)", a, "figure-5")
    else:
        mono = bool(np.all(np.diff(tmax.astype(float)) <= 1e-9 * np.maximum(tmax[:-1], 1.0)))
        c1 = _claim(t1, value, REPRODUCED if mono else NOT_REPRODUCED, r1, a, "figure-5")
    low = ok[ok["_P0"] <= 0.01 + P0_ZERO]
    info = ""
    if len(unc) >= 3:
        b, _, r2fit = _fit_line(unc["_P0"], np.log(unc["T_max"].astype(float)))
        info = (f"; for reference, on the {len(unc)} uncapped points an exponential T_max ~ exp({b:.3g} P0) fits "
                f"with R² = {r2fit:.3f}")
    if low["_capped"].any():
        c2 = _claim(t2, f"T_max ≥ {cap:g} s (cap) at P0 = {_runs(rows['_P0'], low[low['_capped']]['_P0'])}: the "
                        "longest flight is not bounded below the cap, so there is no curve to fit (the model has no "
                        "joint limits)" + _winding(st) + info, NOT_COMPARABLE, r2, a, "figure-5")
    elif len(low) >= 3:
        b, _, r2fit = _fit_line(low["_P0"], np.log(low["T_max"].astype(float)))
        c2 = _claim(t2, f"log-linear fit on {len(low)} points: slope {b:.3g} per kg m^2/s, R² = {r2fit:.3f}",
                    REPRODUCED if (r2fit >= 0.9 and b < 0) else NOT_REPRODUCED, r2, a, "figure-5")
    else:
        c2 = _claim(t2, f"{len(low)} feasible point(s) in [0, 0.01]" + info, NOT_EVALUATED, r2, a, "figure-5")
    return [c1, c2]


def _claim_arbitrary(st):
    text = ("At P0 = 0 the flight time can be chosen arbitrarily (Sec. 4 and conclusion 1).")
    rule = (f"reproduced if at P0 = 0 and u_max = 6 rad/s the window reaches from T_min <= {SHORTEST_PAPER_T_S:g} s "
            "(the shortest flight the paper uses) to the cap; without the window, if every fig7 flight time verifies "
            "at u_max = 6")
    a = ["fig-5-window", "fig-7-cost-T", "tab-fig7"]
    w = _p0_window(st)
    f7 = st.group("fig7")
    parts = []
    verdict = NOT_EVALUATED
    if w is not None:
        if _true(w.get("feasible")):
            parts.append(f"window at P0 = 0, u_max = {_umax_text(w['u_max'])}: {_g(w['T_min'])} s to "
                         + _cap_text(w.get("T_max"), w.get("T_max_capped"), w.get("window_T_cap")))
            arbitrary = _num(w["T_min"]) <= SHORTEST_PAPER_T_S and _true(w.get("T_max_capped"))
        else:
            parts.append("no feasible flight time at P0 = 0, u_max = 6")
            arbitrary = False
        verdict = REPRODUCED if arbitrary else NOT_REPRODUCED
    for vals, g in _series(f7, "T", ["u_max"]):
        v = g[g["_state"] == "verified"]
        parts.append(f"fig7, u_max = {_umax_text(vals[0])}: {len(v)} of {len(g)} flight times verified"
                     + (f" (T from {v['_x'].min():g} to {v['_x'].max():g} s)" if len(v) else ""))
        if w is None and math.isfinite(_num(vals[0])):
            verdict = REPRODUCED if len(v) == len(g) else NOT_REPRODUCED
    if not parts:
        return _claim(text, "groups fig5 and fig7 not in this study", NOT_EVALUATED, rule, a, "figure-7")
    return _claim(text, "; ".join(parts), verdict, rule, a, "figure-7")


def _claims_fig6(st):
    series = _fig6_series(st)
    a = ["fig-6-cost-P0", "tab-fig6"]
    t1 = "J grows with P0, approximately along a straight line (Fig. 6)."
    r1 = (f"on every series with >= 3 verified points at P0 ≥ 0: J non-decreasing in P0 and a least-squares line "
          f"with R² >= {LINEAR_R2:g}; unverified points are not used")
    t2 = ("Initial angular momentum is unfavourable: P0 should be zero at take-off (Sec. 4, conclusion 1).")
    r2 = "on every series with >= 3 verified points, the smallest verified J lies at P0 = 0"
    if not series:
        return [_claim(t1, "group fig6 not in this study", NOT_EVALUATED, r1, a, "figure-6"),
                _claim(t2, "group fig6 not in this study", NOT_EVALUATED, r2, a, "figure-6")]
    parts1, ok1, parts2, ok2 = [], [], [], []
    for vals, g in series:
        v = g[g["_state"] == "verified"]
        conv = int(g["_state"].str.startswith("converged").sum())
        label = f"T = {vals[0]:g} s, u_max = {_umax_text(vals[1])}"
        pos = v[v["_x"] >= -P0_ZERO]
        if len(pos) >= 3:
            b, _, r2fit = _fit_line(pos["_x"], pos["cost"].astype(float))
            mono = bool(np.all(np.diff(pos["cost"].astype(float)) >= 0))
            ok1.append(mono and r2fit >= LINEAR_R2)
            low = pos.loc[pos["cost"].astype(float).idxmin(), "_x"]
            parts1.append(f"{label}: {len(v)}/{len(g)} verified ({conv} converged, not verified, not used); "
                          + ("monotone" if mono else f"not monotone (lowest at P0 = {low:g})")
                          + f", line slope {b:.4g} rad^2/s per kg m^2/s, R² = {r2fit:.2f}")
        else:
            parts1.append(f"{label}: {len(pos)} verified point(s) at P0 ≥ 0 ({conv} converged, not verified), "
                          "too few")
        if len(v) >= 3:
            best = v.loc[v["cost"].astype(float).idxmin()]
            ok2.append(abs(best["_x"]) <= P0_ZERO)
            parts2.append(f"{label}: min J = {_num(best['cost']):.4g} rad^2/s at P0 = {best['_x']:g} "
                          f"(P0 T = {best['_x'] * vals[0]:.3g} kg m^2)")
        else:
            parts2.append(f"{label}: {len(v)} verified point(s), too few")
    c1 = _claim(t1, "; ".join(parts1), (REPRODUCED if all(ok1) else NOT_REPRODUCED) if ok1 else NOT_EVALUATED,
                r1, a, "figure-6")
    extra = ""
    w = _fig5_points(st)
    if w is not None:
        z = w[(w["_P0"] == 0.0) & w["_ok"]]
        pos = w[(w["_P0"] > 0) & w["_ok"]]
        if len(z) and len(pos):
            shortest = pos.loc[pos["T_min"].astype(float).idxmin()]
            extra = (f"; and a positive P0 shortens the shortest feasible flight (T_min {_g(z['T_min'].iloc[0])} s at "
                     f"P0 = 0, {_g(shortest['T_min'])} s at P0 = {shortest['_P0']:g})")
    react, p0t = _straight_path_balance(st.scenario(series[0][1]["case"].iloc[0]))
    extra += (f"; for comparison, the straight joint path rotates the body by {react:.1f} deg at P0 = 0, and a drift "
              f"P0 T = {p0t:.3g} kg m^2 cancels that (closed form from D(x))")
    c2 = _claim(t2, "; ".join(parts2) + extra, (REPRODUCED if all(ok2) else NOT_REPRODUCED) if ok2 else NOT_EVALUATED,
                r2, a + ["fig-5-window"], "figure-6")
    return [c1, c2]


def _claim_fig7(st):
    text = "At P0 = 0, J falls as the flight time grows, sharply below 0.5 s (Fig. 7, conclusion 2)."
    rule = (f"J non-increasing in T over the verified points of every series with >= 2; and, on each series with "
            f"verified points below, at and above {T_SPLIT_S:g} s, the mean slope |dJ/dT| below {T_SPLIT_S:g} s is >= "
            f"{SHARP_RATIO:g} times the one above")
    a = ["fig-7-cost-T", "tab-fig7"]
    rows = st.group("fig7")
    if rows.empty:
        return _claim(text, "group fig7 not in this study", NOT_EVALUATED, rule, a, "figure-7")
    parts, mono_ok, sharp_ok = [], [], []
    for vals, g in _series(rows, "T", ["u_max"]):
        v = g[g["_state"] == "verified"]
        label = f"u_max = {_umax_text(vals[0])}"
        if len(v) < 2:
            parts.append(f"{label}: {len(v)} verified point(s)")
            continue
        T, J = v["_x"].to_numpy(), v["cost"].astype(float).to_numpy()
        mono = bool(np.all(np.diff(J) <= 1e-9 * J[:-1]))
        mono_ok.append(mono)
        p = f"{label}: {len(v)} of {len(g)} verified, J {J[0]:.4g} at {T[0]:g} s to {J[-1]:.4g} rad^2/s at {T[-1]:g} s"
        p += ", monotone" if mono else ", not monotone"
        mid = np.isclose(T, T_SPLIT_S)
        if T[0] < T_SPLIT_S < T[-1] and mid.any():
            Jm = J[mid][0]
            ratio = ((J[0] - Jm) / (T_SPLIT_S - T[0])) / max((Jm - J[-1]) / (T[-1] - T_SPLIT_S), 1e-300)
            sharp_ok.append(ratio >= SHARP_RATIO)
            p += f"; mean slope below 0.5 s is {ratio:.3g} times the one above"
        else:
            p += "; no verified points on both sides of 0.5 s"
        jt = J * T
        if math.isinf(_num(vals[0])):
            p += f"; J T = {np.median(jt):.5g} rad^2 within {100 * np.ptp(jt) / np.median(jt):.2g} %"
        parts.append(p)
    if not (all(mono_ok) and all(sharp_ok)):
        verdict = NOT_REPRODUCED
    elif mono_ok and sharp_ok:
        verdict = REPRODUCED
    else:  # nothing contradicts the claim, but some part of it could not be checked
        verdict = NOT_EVALUATED
    return _claim(text, "; ".join(parts), verdict, rule, a, "figure-7")


def _strike(st):
    """The toe-strike claim's evaluation at T = 0.1 s without clearance, or None without the case."""
    rows = _fig8_rows(st)
    if rows.empty:
        return None
    r = rows[np.isclose(rows["_T"], SHORTEST_PAPER_T_S) & ~rows["_clear"]]
    if r.empty:
        return None
    r = r.iloc[0]
    if _state(r) != "verified":
        return {"value": f"{r['case']}: {_state(r)}, so not counted", "verdict": NOT_EVALUATED}
    traj = st.trajectory(r["case"])
    t, h = np.asarray(traj["t_dense"]), np.asarray(traj["toe_dense"])
    inner = (t > 0) & (t <= STRIKE_WINDOW_S)
    below = np.nonzero((h < -STRIKE_DEPTH_M) & (t > 0) & (t < t[-1]))[0]
    value = (f"min toe height over (0, {STRIKE_WINDOW_S:g}] s = {1000 * h[inner].min():.2f} mm, "
             f"h({STRIKE_WINDOW_S:g} s) = {1000 * np.interp(STRIKE_WINDOW_S, t, h):.1f} mm; lowest inside the whole "
             f"flight {1000 * _num(r.get('toe_min_m')):.2f} mm, penetration {_g(r.get('penetration_duration_s'))} s "
             "(2001-point check)")
    if len(below):
        value += f"; first below ground at t = {t[below[0]]:.4f} s"
    strikes = bool(len(below)) and t[below[0]] <= STRIKE_WINDOW_S
    return {"value": value, "verdict": REPRODUCED if strikes else NOT_REPRODUCED}


def _claims_fig8(st):
    a = ["fig-8-toe", "tab-fig8", "fig-9-posture"]
    t1 = "At T = 0.1 s the toe is below the ground in the first 0.02 s: the foot strikes the ground (Fig. 8, 9)."
    r1 = (f"reproduced if the stored dense toe height of the T = {SHORTEST_PAPER_T_S:g} s case without clearance is "
          f"below -{STRIKE_DEPTH_M:g} m at some t in (0, {STRIKE_WINDOW_S:g}] s")
    s = _strike(st)
    c1 = _claim(t1, s["value"] if s else "no T = 0.1 s case without clearance in this study",
                s["verdict"] if s else NOT_EVALUATED, r1, a, "figures-8-9")
    t2 = ("Shorter flights lower the height and the horizontal distance of the centre of mass (Fig. 8 text, "
          "conclusion 2).")
    r2 = ("from the ballistic path of each fig8 flight time: the highest centre-of-mass point above take-off and the "
          "horizontal distance are non-decreasing in T")
    t3 = "Longer flights need a greater vertical take-off velocity of the centre of mass (Sec. 4, conclusion 2)."
    r3 = (f"vy0(T) from the ballistics (model.md), the measure of the take-off push, is non-decreasing within "
          f"{100 * VY0_TOL:g} % over the fig8 flight times")
    rows = _fig8_rows(st)
    if rows.empty:
        return [c1, _claim(t2, "group fig8 not in this study", NOT_EVALUATED, r2, a, "figures-8-9"),
                _claim(t3, "group fig8 not in this study", NOT_EVALUATED, r3, a, "figures-8-9")]
    heights, dists, vys, Ts = [], [], [], []
    for T, g in rows.groupby("_T"):
        sc = st.scenario(g["case"].iloc[0])
        tt = np.linspace(0.0, T, 401)
        G = hopmodel.com_trajectory(sc, tt, T)
        heights.append(G[:, 1].max() - G[0, 1])
        dists.append(G[-1, 0] - G[0, 0])
        vys.append(hopmodel.vy0(sc, T))
        Ts.append(T)
    d0, dT = (float(hopmodel.toe_rel_com(x, sc.params)[1]) for x in (sc.x0, sc.xT))
    lift = d0 - dT
    ok2 = bool(np.all(np.diff(heights) >= -1e-12) and np.all(np.diff(dists) >= -1e-12))
    v2 = "; ".join(f"T = {T:g} s: rise {h:.3f} m, distance {d:.2f} m" for T, h, d in zip(Ts, heights, dists))
    v2 += (f" (distance = vx0 T with vx0 = {sc.vx0:g} m/s, a scenario parameter the paper does not give; for "
           f"T <= {math.sqrt(2 * lift / sc.params.g):.3f} s the highest point is the landing, {lift:.3f} m up)"
           if lift > 0 else "")
    ok3 = bool(np.all(np.diff(vys) >= -VY0_TOL * np.asarray(vys[:-1])))
    v3 = "; ".join(f"T = {T:g} s: {v:.3f} m/s" for T, v in zip(Ts, vys))
    if lift > 0:
        v3 += (f" (vy0 = {lift:.4f} m / T + g T / 2 is smallest at T = {math.sqrt(2 * lift / sc.params.g):.3f} s; "
               "below that a shorter flight needs more)")
    return [c1, _claim(t2, v2, REPRODUCED if ok2 else NOT_REPRODUCED, r2, a, "figures-8-9"),
            _claim(t3, v3, REPRODUCED if ok3 else NOT_REPRODUCED, r3, a, "figures-8-9")]
