"""The paper's claims on the maximum flight time against P0: claims 7-8 (Fig. 5)."""

from __future__ import annotations

import math

import numpy as np

from .data import NOT_COMPARABLE, NOT_EVALUATED, NOT_REPRODUCED, REPRODUCED, fig5_points, fit_line, winding_text
from .judging import Claim
from .study import P0_ZERO, num
from .text import runs_text, sig_digits, umax_text

__all__ = ["CLAIMS"]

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


CLAIMS = (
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
)
