"""The paper's claims on the seed and its nearest feasible variants: claims 1-6 (Sec. 4, Figs. 2-4)."""

from __future__ import annotations

import math

import numpy as np

from studies.records import flag

from .data import (
    ANGLE_NAMES,
    BODY_TOL_DEG,
    NOT_EVALUATED,
    NOT_REPRODUCED,
    PAPER_ANKLE_DEG,
    PAPER_BODY_DEG,
    REPRODUCED,
    SATURATION_NODES,
    SATURATION_TOL,
    TURN_TOL_DEG,
    WIDTH_TOL,
    angle_ranges,
    angles_deg,
    bound_summary,
    fig5_points,
    finest_variant,
    saturated_nodes,
    seed_infeasibility,
    turning_points,
    window_summary,
    window_text,
)
from .judging import Claim, aggregate
from .readings import Reading
from .study import P0_ZERO, Study, group_rows, num
from .text import seed_words, sig_digits, state_text

__all__ = ["CLAIMS"]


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
    return aggregate(items)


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
)
