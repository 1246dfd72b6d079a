"""The robustness report: the flight plan flown under errors, open loop and tracked.

Tracked by TVLQR, with the optimum's own slope dJ/dP0 (``report = "robustness"``; the
study ``studies/robustness.toml``). Every number comes from the stored rows."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from studies.records import is_true
from studies.robustness import ERRORS, LANDING_TOL_DEG, samples

from .document import Figure, Section, table_html
from .figures import STYLE

# pyplot after .figures, which selects the file-only backend first.
import matplotlib.pyplot as plt  # noqa: E402,I001

__all__ = ["sections"]


def _errors_text(case_kind_args: dict) -> str:
    errs = case_kind_args.get("errors", {})
    if not errs:
        return "no errors"
    return ", ".join(f"{k} = {v:g} ({ERRORS[k]})" for k, v in errs.items())


def _summary(df: pd.DataFrame) -> pd.DataFrame:
    """Per group, method and controller: the landing error's distribution, the share on
    target, the extra energy, the peak rate and the early toe strikes."""
    out = []
    for (gid, method, ctrl), g in df.groupby(["group", "method", "controller"], sort=True):
        e = g["landing_error_deg"]
        out.append(
            {
                "group": gid,
                "method": method,
                "controller": ctrl,
                "samples": len(g),
                "landing error median (deg)": e.median(),
                "95th percentile (deg)": e.quantile(0.95),
                "max (deg)": e.max(),
                f"within {LANDING_TOL_DEG:g} deg (%)": 100 * float((e <= LANDING_TOL_DEG).mean()),
                "extra energy median (rad^2/s)": g["extra_cost"].median(),
                "extra energy 95th pct (rad^2/s)": g["extra_cost"].quantile(0.95),
                "extra energy median (% of plan)": 100 * float((g["extra_cost"] / g["plan_cost"]).median()),
                "peak rate / u_max, max": g["peak_u_ratio"].max(),
                "early toe strikes (%)": 100 * float(g["toe_strike"].mean()),
            }
        )
    return pd.DataFrame(out)


def _paired(g: pd.DataFrame) -> str:
    """The controllers compared sample by sample (they fly the same robots): the share of
    samples where each feedback controller lands farther off than open loop."""
    wide = g.pivot_table(index=["method", "sample"], columns="controller", values="landing_error_deg")
    loop = [c for c in wide.columns if c.startswith("open-loop")]
    if not loop:
        return ""
    worse = {c: float((wide[c] > wide[loop[0]]).mean()) for c in wide.columns if not c.startswith("open-loop")}
    if not worse:
        return ""
    text = ";".join(
        f" {c.split('[')[0]} lands farther off than open loop on {100 * w:.3g} % of the same samples"
        for c, w in worse.items()
    )
    # A likely reason, not a measured one: the linear law assumes the correction is applied.
    return text + (
        " (a correction the rate bound clips is not the one the Riccati equation assumed)."
        if any(w > 0 for w in worse.values())
        else "."
    )


def _group_args(result, gid: str) -> dict:
    for g in result.study.groups:
        if g.id == gid and g.cases:
            return g.cases[0].kind_args
    return {}


def _distribution_figure(df: pd.DataFrame, figdir: Path) -> Path:
    groups = sorted(df["group"].unique())
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
        box, ecdf = axes
        labels, data = [], []
        for gid in groups:
            for ctrl, g in df[df["group"] == gid].groupby("controller", sort=True):
                labels.append(f"{gid}\n{ctrl.split('[')[0]}")
                data.append(g["landing_error_deg"].to_numpy())
                e = np.sort(g["landing_error_deg"].to_numpy())
                ecdf.step(e, np.arange(1, e.size + 1) / e.size, where="post", label=f"{gid}: {ctrl.split('[')[0]}")
        box.boxplot(data, whis=(5, 95), showfliers=False)
        box.set_xticks(range(1, len(labels) + 1), labels, fontsize=7)
        box.set_ylabel("landing posture error (deg, largest angle)")
        box.set_title("whiskers: 5th to 95th percentile")
        ecdf.axvline(LANDING_TOL_DEG, color="0.5", ls=":", lw=0.8)
        ecdf.set_xscale("log")
        ecdf.set_xlabel("landing posture error (deg)")
        ecdf.set_ylabel("share of samples")
        ecdf.set_title("empirical CDF (dotted: the on-target tolerance)")
        ecdf.legend(fontsize=7)
        fig.suptitle("Landing posture error under sampled errors: open loop against TVLQR")
        fig.tight_layout()
        path = figdir / "robustness-landing-error.png"
        fig.savefig(path)
        plt.close(fig)
    return path


def _monte_carlo(result, figdir: Path) -> Section:
    sec = Section("robustness", "Robustness: the plan under errors, open loop and with TVLQR")
    df = samples(result)
    if df.empty:
        sec.paragraphs.append("This study has no robustness samples.")
        return sec
    summary = _summary(df)
    for gid in sorted(df["group"].unique()):
        g = df[df["group"] == gid]
        args = _group_args(result, gid)
        sec.paragraphs.append(
            f"Group {gid}: the plan of T = {g['T'].iloc[0]:g} s, P0 = {g['P0'].iloc[0]:g} kg m^2/s, "
            f"u_max = {g['u_max'].iloc[0]:g} rad/s, flown by {g['sample'].nunique()} sampled robots "
            f"(seed {args.get('seed')}; standard deviations {_errors_text(args)}), every controller on the "
            "same samples, rates clipped to u_max."
        )
        s = summary[summary["group"] == gid].set_index("controller")
        parts = [
            f"{ctrl.split('[')[0]}: median landing error {r['landing error median (deg)']:.3g} deg "
            f"(95th percentile {r['95th percentile (deg)']:.3g} deg), "
            f"{r[f'within {LANDING_TOL_DEG:g} deg (%)']:.3g} % within {LANDING_TOL_DEG:g} deg, median extra "
            f"energy {r['extra energy median (rad^2/s)']:.3g} rad^2/s "
            f"({r['extra energy median (% of plan)']:.3g} % of the plan's), "
            f"early toe strikes in {r['early toe strikes (%)']:.3g} %"
            for ctrl, r in s.iterrows()
        ]
        sec.paragraphs.append(f"{gid}: " + "; ".join(parts) + "." + _paired(g))
    sec.figures.append(
        Figure(
            _distribution_figure(df, figdir),
            "Landing posture error (the largest of the three landing angles' errors) of every "
            "sample, open loop and tracked by TVLQR: box plots (median, quartiles, 5th-95th "
            "percentile whiskers) and empirical distribution functions.",
            "robustness-landing-error",
        )
    )
    sec.tables.append(
        table_html(summary, caption="Monte Carlo summary per group and controller", table_id="tab-robustness")
    )
    sec.paragraphs.append(
        "The extra energy is the run's integral of u1^2 + u2^2 minus the plan's; it can be negative where the "
        "sampled robot needs less (a larger P0 turns the body for free). An early toe strike is the toe below the "
        "ground before the planned landing time, the centre of mass flying the planned ballistic arc from the "
        "sampled posture's height. Where the plan rides the rate bound, the clipped feedback has no authority "
        "left, which limits what TVLQR recovers."
    )
    return sec


def _slope(result, figdir: Path) -> Section:
    sec = Section("slope", "dJ/dP0 along the Fig. 6 curve")
    solves = result.solves
    rows = solves[solves["verified"].map(is_true)] if len(solves) else solves
    if rows.empty:
        sec.paragraphs.append("This study has no verified energy solves to take dJ/dP0 along.")
        return sec
    table = []
    with plt.rc_context(STYLE):
        fig, (ax_j, ax_d) = plt.subplots(1, 2, figsize=(11, 4.2))
        for (gid, T, u), g in rows.groupby(["group", "T", "u_max"], sort=True):
            g = g.sort_values("P0")
            p0, J, d = (g[c].astype(float).to_numpy() for c in ("P0", "cost", "dJ_dP0"))
            ax_j.plot(p0, J, "o-", ms=3, label=f"T = {T:g} s")
            ax_d.plot(p0, d, "o-", ms=3, label=f"T = {T:g} s: dJ/dP0 of the optimum")
            if p0.size >= 3:
                fd = np.gradient(J, p0)
                ax_d.plot(p0, fd, "x", ms=4, color=ax_d.lines[-1].get_color(), label=f"T = {T:g} s: sweep slope")
                gap = np.abs(fd - d) / np.maximum(np.abs(d), 1e-12)
            else:
                gap = np.full(p0.size, math.nan)
            table.append(
                {
                    "group": gid,
                    "T (s)": T,
                    "u_max": u,
                    "verified": len(g),
                    "dJ/dP0 least": np.nanmin(d),
                    "dJ/dP0 greatest": np.nanmax(d),
                    "P0 where dJ/dP0 changes sign": ", ".join(f"{p:.3g}" for p in p0[1:][np.diff(np.sign(d)) != 0])
                    or "none",
                    "median |sweep slope - dJ/dP0| / |dJ/dP0|": float(np.nanmedian(gap)),
                }
            )
        ax_j.set_xlabel("P0 (kg m$^2$/s)")
        ax_j.set_ylabel("J (rad$^2$/s)")
        ax_d.axhline(0, color="0.5", lw=0.6)
        ax_d.set_xlabel("P0 (kg m$^2$/s)")
        ax_d.set_ylabel("dJ/dP0 (rad$^2$ s$^{-1}$ per kg m$^2$/s)")
        ax_d.legend(fontsize=7)
        fig.suptitle("The optimum's slope in P0: from the NLP's multipliers, and the sweep's central differences")
        fig.tight_layout()
        path = figdir / "robustness-dJdP0.png"
        fig.savefig(path)
        plt.close(fig)
    sec.figures.append(
        Figure(
            path,
            "Left: J against P0 (verified points). Right: dJ/dP0 of each optimum "
            "(methods.sensitivity, the NLP's parameter multiplier on the final mesh) "
            "and the sweep's own central-difference slope (crosses).",
            "robustness-dJdP0",
        )
    )
    sec.tables.append(table_html(pd.DataFrame(table), caption="dJ/dP0 per series", table_id="tab-slope"))
    sec.paragraphs.append(
        "The derivative is the mesh's own; the sweep's central differences also straddle mesh changes "
        "(an adaptive mesh per point), so the two agree to the sweep's spacing, not to the solver's tolerance."
    )
    return sec


def sections(result, figdir: Path) -> list[Section]:
    """The robustness report's sections, with their figures written to ``figdir``.

    Parameters
    ----------
    result : studies.StudyResult
        A study with ``robustness`` groups and, optionally, ``solve`` groups along P0
        (their ``dJ_dP0`` column).
    figdir : Path
        Existing folder for the PNG files.

    Returns
    -------
    list of Section
    """
    figdir = Path(figdir)
    return [_monte_carlo(result, figdir), _slope(result, figdir)]
