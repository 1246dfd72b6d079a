"""The method comparison's sections for an engineer choosing a transcription.

What :mod:`reports.comparison` does not answer by itself: which method and mesh to
use at a given accuracy (:mod:`reports.recommend`), what the build and the timing
are worth (repeats, CPU steal), how accurate the reference is, why a single
polynomial stalls on a bounded control, what the costates and trajectories look like
against the reference, and how robust each method is to its initial guess. Every
number comes from the study's rows and trajectories (:class:`comparison._Scenario`);
nothing is solved here.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from studies.records import parse_options

from . import comparison as cmp
from . import comparison_data as data
from .cases import METHODS_CASES, write_cases
from .document import Figure, Section, table_html
from .figures import STYLE
from .recommend import TARGETS, call_time, recommend

__all__ = [
    "write_cases_csv",
    "recommendation_section",
    "timing_section",
    "reference_section",
    "plateau_section",
    "trajectories_section",
    "robustness_section",
    "STEAL_WARN",
    "MIN_REPEATS",
]

#: A case whose share of stolen CPU time exceeds this gets a visible warning: its times
#: measure the machine's other guests as much as the solver.
STEAL_WARN = 0.05

#: Timed repeats a case needs for its minimum and median to mean something.
MIN_REPEATS = 5

#: A control counts as saturated where it is within this fraction of its bound.
SATURATION_REL = 1e-3


def _short(v: float) -> str:
    return f"{v:.1e}" if data._finite(v) else "-"


def _seconds(v) -> str:
    return f"{v:.3g} s" if data._finite(v) else "unknown"


# ---------------------------------------------------------------- the CSV


def write_cases_csv(scenarios, path: Path) -> Path:
    """``NAME_cases.csv``: every case, timed and robustness alike, in the columns of
    :data:`reports.cases.METHODS_CASES`."""
    frames = []
    for sc in scenarios:
        for rows in (sc.rows, sc.robust):
            if rows.empty:
                continue
            frames.append(
                rows.assign(
                    scenario=sc.label,
                    cost_error=rows["err"],
                    solve_time_median_s=rows["t_med"],
                    solve_time_min_s=rows["t_min"],
                    starts_success_rate=data._column(rows, "success_rate"),
                    starts_verified_rate=data._column(rows, "verified_rate"),
                )
            )
    df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(METHODS_CASES))
    if len(df):  # the verified configurations first, in the study's order within each
        df = df.sort_values("verified", ascending=False, kind="stable", key=lambda v: v.fillna(False).astype(bool))
    return write_cases(df, METHODS_CASES, path)


# ---------------------------------------------------------------- recommendation


def recommendation_section(scenarios) -> Section:
    paragraphs = [
        "For each accuracy target, the fastest and the most robust case that reaches it. Only verified cases "
        "count; the reference does not compete. Fastest: the shortest time to a verified answer (median solve "
        "time plus the verification), the build shown beside it since a sweep pays it once per NLP structure. "
        "Most robust: the highest share of verified solves from the perturbed starts of the robustness groups "
        "(same method and mesh), ties to the faster. A dash: no verified case reaches the target, or none that "
        "reaches it was run from perturbed starts. The accuracy is measured against the reference, so it is "
        "only as good as the reference's own (see 'The reference's accuracy')."
    ]
    tables = []
    for sc in scenarios:
        if sc.reference is None or not sc.reference["verified"]:
            paragraphs.append(f"{sc.label}: no verified reference, so no recommendation.")
            continue
        records = []
        for choice in recommend(sc.rows, TARGETS):
            f, r = choice.fastest, choice.robust
            records.append(
                {
                    "target": cmp._exp(choice.target),
                    "fastest verified": None if f is None else data._case_name(f),
                    "time (s)": None if f is None else f"{float(call_time(f.to_frame().T).iloc[0]):.3g}",
                    "build (s)": None if f is None else cmp._fmt(f.get("build_time_s"), ".3g"),
                    "error": None if f is None else _short(f["err"]),
                    "most robust": None if r is None else data._case_name(r),
                    "verified starts": None if r is None else f"{r['verified_rate']:.0%} of {int(r['n_starts'])}",
                    "its time (s)": None if r is None else f"{float(call_time(r.to_frame().T).iloc[0]):.3g}",
                    "its error": None if r is None else _short(r["err"]),
                    "candidates": str(choice.candidates),
                }
            )
        tables.append(
            table_html(
                pd.DataFrame(records),
                caption=f"Recommendation, {sc.label}",
                table_id=f"table-recommend-{sc.slug}",
                classes="data wide",
            )
        )
    return Section("recommendation", "Recommendation", paragraphs, tables=tables)


# ---------------------------------------------------------------- timing


def _build_figure(sc, colours, markers, path: Path) -> int:
    """Build time against the mesh's nodes, per method; returns the cases drawn."""
    rows = sc.rows
    built = rows[
        np.isfinite(pd.to_numeric(data._column(rows, "build_time_s"), errors="coerce"))
        & (pd.to_numeric(data._column(rows, "build_time_s"), errors="coerce") > 0)
        & np.isfinite(rows["total_nodes"])
    ]
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(7.6, 3.8))
        for method, g in built.groupby("kind", sort=False):
            ax.plot(
                g["total_nodes"], g["build_time_s"], markers[method], color=colours[method], ls="none", label=method
            )
            ax.plot(g["total_nodes"], g["t_med"], markers[method], mfc="none", mec=colours[method], ls="none")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("nodes of the whole mesh")
        ax.set_ylabel("time (s)")
        ax.set_title(f"{sc.label}\nfilled: build; hollow: median solve", fontsize=9)
        if not built.empty:
            ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0))
        fig.tight_layout()
        fig.savefig(path)
        plt.close(fig)
    return len(built)


def timing_section(scenarios, colours, markers, figdir: Path) -> Section:
    rows = pd.concat([sc.rows for sc in scenarios], ignore_index=True)
    steal = pd.to_numeric(data._column(rows, "cpu_steal"), errors="coerce")
    repeats = pd.to_numeric(data._column(rows, "repeats"), errors="coerce")
    paragraphs = [
        f"Every timed case is solved {cmp._count(repeats.min()) if repeats.notna().any() else 'an unknown number of'}"
        f"{'' if repeats.min() == repeats.max() else ' to ' + str(cmp._count(repeats.max()))} times from the same "
        "guess; the tables give the minimum (the machine's best) and the median (its typical) solve time, which "
        "excludes the build (the first call's NLP construction, paid once per problem structure and reused by "
        "later solves) and the verification (timed once). The CPU steal of each case is the share of CPU time "
        "the hypervisor gave to other guests while its repeats ran (/proc/stat); the machine load of other "
        "processes is not recorded, so compare cases within one run."
    ]
    warnings = []
    if repeats.notna().any() and repeats.min() < MIN_REPEATS:
        few = rows[repeats < MIN_REPEATS]
        warnings.append(
            f"{len(few)} case(s) timed with fewer than {MIN_REPEATS} repeats (e.g. "
            f"{data._case_name(few.iloc[0])}, {cmp._count(few.iloc[0].get('repeats'))}): their "
            "minimum and median are not robust."
        )
    if steal.notna().any():
        paragraphs.append(
            f"CPU steal over the timed cases: median {100 * steal.median():.2f} %, largest {100 * steal.max():.2f} %."
        )
        high = rows[steal > STEAL_WARN]
        if not high.empty:
            listed = ", ".join(f"{data._case_name(r)} ({100 * r['cpu_steal']:.1f} %)" for _, r in high.iterrows())
            warnings.append(
                f"CPU steal above {100 * STEAL_WARN:g} % in {len(high)} case(s): {listed}. Their "
                "times are inflated by other guests of the machine; rerun them on a quiet machine "
                "before relying on them."
            )
    else:
        warnings.append(
            "No CPU steal recorded (a store written before it was, or not Linux): the times "
            "cannot be checked for a loaded machine."
        )
    figures = []
    for sc in scenarios:
        fig_id = f"fig-build-{sc.slug}"
        path = figdir / f"{fig_id}.png"
        if _build_figure(sc, colours, markers, path):
            figures.append(
                Figure(
                    path,
                    f"Build time (filled) and median solve time (hollow) against the mesh's "
                    f"nodes, {sc.label}. Cases whose NLP was reused (build 0) are not drawn.",
                    fig_id,
                )
            )
        ratio = (sc.rows["build_time_s"] / sc.rows["t_med"]) if "build_time_s" in sc.rows else pd.Series(dtype=float)
        ratio = ratio[np.isfinite(ratio) & (ratio > 0)]
        if not ratio.empty:
            worst = sc.rows.loc[ratio.idxmax()]
            paragraphs.append(
                f"{sc.label}: the build takes longer than the median solve in {int((ratio > 1).sum())} "
                f"of {len(ratio)} built cases; at most {ratio.max():.3g} times longer "
                f"({data._case_name(worst)}: build {_seconds(worst['build_time_s'])}, solve "
                f"{_seconds(worst['t_med'])})."
            )
    return Section("timing", "Timing: build, repeats and the machine", paragraphs, figures=figures, warnings=warnings)


# ---------------------------------------------------------------- the reference


def _dense(traj, key: str):
    if traj is None or f"{key}_dense" not in traj or "t_dense" not in traj:
        return None, None
    return np.asarray(traj["t_dense"], dtype=float), np.asarray(traj[f"{key}_dense"], dtype=float)


def _max_difference(traj, ref_traj, key: str) -> float:
    """Largest ``|v(t) - v_ref(t)|`` over the case's dense grid, the reference's dense
    sample interpolated there; NaN where either lacks it."""
    t, v = _dense(traj, key)
    t_ref, v_ref = _dense(ref_traj, key)
    if t is None or t_ref is None or v.ndim != 2 or v_ref.ndim != 2 or v.shape[1] != v_ref.shape[1]:
        return np.nan
    interp = np.column_stack([np.interp(t, t_ref, v_ref[:, i]) for i in range(v_ref.shape[1])])
    return float(np.max(np.abs(v - interp)))


def _stated_accuracy(ref: pd.Series) -> str:
    opts = parse_options(ref.get("options"))
    tol = opts.get("tol", data._option_default(ref["method"], "tol"))
    what = (
        (
            f"solve_bvp's tolerance {tol:g} on the boundary-value residual"
            if ref["method"] == "indirect"
            else f"the solver tolerance {tol:g}"
        )
        if data._finite(tol)
        else "an unknown solver tolerance"
    )
    checks = [
        f"{name} {_short(ref.get(col))}"
        for name, col in (
            ("cost error", "cost_error"),
            ("terminal error", "terminal_error"),
            ("state deviation", "max_state_deviation"),
        )
        if data._finite(ref.get(col))
    ]
    return f"stated: {what}" + (f"; its own verification: {', '.join(checks)}" if checks else "")


def _resolution_sentence(agreement: float) -> str:
    """What an agreement of two independent solutions says about the targets: unless
    their errors cancel, the reference's own cost error is at most about the agreement
    plus the direct solution's error, so a target looser than it is resolved."""
    resolved = [t for t in TARGETS if t > agreement]
    if not resolved:
        return (
            f"No target is resolved: the reference and the closest direct solution differ by more than "
            f"{cmp._exp(min(TARGETS))}."
        )
    return (
        f"Two independent solutions agree within {_short(agreement)}, so (barring errors that cancel) the "
        f"reference's own cost error is of that order or smaller, and the targets down to "
        f"{cmp._exp(min(resolved))} are resolved against it."
    )


def reference_section(scenarios) -> Section:
    paragraphs = [
        "Every cost error in this report is against the scenario's reference, so the reference's own accuracy "
        "bounds what the report can resolve. Stated: the tolerance the reference was solved to and its own "
        "verification figures. Measured: its agreement with the finest verified direct solution (the "
        "highest-order method on the largest mesh), in cost (relative), states (rad) and controls (rad/s) on "
        "the dense grid, and with the closest verified direct solution in cost."
    ]
    for sc in scenarios:
        ref = sc.reference
        if ref is None:
            paragraphs.append(f"{sc.label}: no reference.")
            continue
        rows = sc.rows
        direct = rows[
            rows["verified"] & ~rows["is_reference"] & (rows["method"] != ref["method"]) & np.isfinite(rows["err"])
        ]
        text = f"{sc.label}: reference {data._case_name(ref)}; {_stated_accuracy(ref)}."
        if direct.empty:
            text += " Measured: no other verified solution to compare with."
        else:
            finest = data._finest(direct)
            closest = direct.loc[direct["err"].idxmin()]
            text += (
                f" Measured: the finest verified direct solution, {data._case_name(finest)}, agrees to "
                f"{_short(finest['err'])} in cost, {_short(_max_difference(finest['traj'], ref['traj'], 'x'))} "
                f"rad in the states and {_short(_max_difference(finest['traj'], ref['traj'], 'u'))} rad/s in "
                f"the controls; the closest in cost, {data._case_name(closest)}, to {_short(closest['err'])}. "
                + _resolution_sentence(float(closest["err"]))
            )
        paragraphs.append(text)
    return Section("reference-accuracy", "The reference's accuracy", paragraphs)


# ---------------------------------------------------------------- the plateau


def _saturation(ref_traj, u_max: float):
    """Per control: the share of the flight on its bound and the number of saturated arcs."""
    t, u = _dense(ref_traj, "u")
    if t is None or not data._finite(u_max):
        return None
    on = np.abs(u) >= u_max * (1 - SATURATION_REL)
    arcs = [int(np.sum(np.diff(np.concatenate([[0], on[:, i].astype(int), [0]])) == 1)) for i in range(u.shape[1])]
    return [float(on[:, i].mean()) for i in range(u.shape[1])], arcs


def _mesh_family(r: pd.Series) -> str:
    return (
        "adaptive"
        if r["mesh"] == "adaptive"
        else ("one polynomial" if not (data._finite(r["segments"]) and r["segments"] > 1) else "equal segments")
    )


def _plateau_figure(sc, ps: pd.DataFrame, path: Path) -> None:
    families = {"one polynomial": ("o", "-"), "equal segments": ("s", "--"), "adaptive": ("D", "none")}
    u_max = float(sc.rows["u_max"].iloc[0])
    t_ref, u_ref = _dense(sc.reference["traj"], "u")
    with plt.rc_context(STYLE):
        fig, (ax_u, ax_e) = plt.subplots(1, 2, figsize=(9.6, 3.6))
        if t_ref is not None:
            # Shade where the reference is on its bound (any control).
            on = np.any(np.abs(u_ref) >= u_max * (1 - SATURATION_REL), axis=1)
            edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
            for a, b in zip(edges[::2], edges[1::2]):
                ax_u.axvspan(t_ref[a], t_ref[min(b, len(t_ref) - 1)], color="0.85", lw=0)
            for fam, (marker, ls) in families.items():
                g = ps[(ps["family"] == fam) & ~ps["failed"]]
                if g.empty:
                    continue
                case = g.loc[g["total_nodes"].idxmax()] if fam == "one polynomial" else g.loc[g["err"].idxmin()]
                t, u = _dense(case["traj"], "u")
                if t is None:
                    continue
                ur = np.column_stack([np.interp(t, t_ref, u_ref[:, i]) for i in range(u_ref.shape[1])])
                ax_u.semilogy(
                    t,
                    np.maximum(np.max(np.abs(u - ur), axis=1), 1e-12),
                    ls=ls if ls != "none" else ":",
                    color="0.2",
                    lw=1,
                    marker=marker,
                    markevery=max(1, len(t) // 15),
                    ms=3.5,
                    label=f"{fam}: {cmp._point_label(case)}",
                )
            ax_u.set_xlabel("t (s)")
            ax_u.set_ylabel("max |u - u_ref| (rad/s), unclipped")
            ax_u.legend(loc="lower left", fontsize=7)
        for fam, (marker, ls) in families.items():
            g = ps[(ps["family"] == fam) & ~ps["failed"] & (ps["err"] > 0)]
            if g.empty:
                continue
            best = g.sort_values("err").groupby("total_nodes", sort=True).head(1).sort_values("total_nodes")
            if ls != "none":
                ax_e.plot(best["total_nodes"], best["err"], ls=ls, color="0.3", lw=1)
            v = best["verified"].to_numpy(bool)
            ax_e.plot(best["total_nodes"][v], best["err"][v], marker, color="0.2", ls="none", label=fam)
            ax_e.plot(best["total_nodes"][~v], best["err"][~v], marker, mfc="white", mec="0.2", ls="none")
        ax_e.set_xscale("log")
        ax_e.set_yscale("log")
        ax_e.set_xlabel("nodes of the whole mesh")
        ax_e.set_ylabel("best relative cost error")
        ax_e.legend(loc="best")
        fig.suptitle(sc.label, fontsize=9)
        fig.tight_layout()
        fig.savefig(path)
        plt.close(fig)


def _best(g: pd.DataFrame, verified: bool = True) -> pd.Series | None:
    g = g[g["verified"]] if verified else g[~g["failed"]]
    g = g[np.isfinite(g["err"])]
    return None if g.empty else g.loc[g["err"].idxmin()]


def plateau_section(scenarios, figdir: Path) -> Section:
    paragraphs = [
        "Where the joint-rate bound is active the optimal control is continuous but has corners where it enters "
        "and leaves the bound. One global polynomial cannot follow a corner: it overshoots between its nodes, "
        "the clipped control then misses the end state, and its cost error stops falling with more nodes (a "
        "plateau). Mesh breaks at or near the corners make every segment smooth again. The data of each bounded "
        "scenario, across every pseudospectral method:"
    ]
    figures = []
    for sc in scenarios:
        if sc.reference is None or "u_max" not in sc.rows or not data._finite(sc.rows["u_max"].iloc[0]):
            continue
        sat = _saturation(sc.reference["traj"], float(sc.rows["u_max"].iloc[0]))
        ps = sc.rows[sc.rows["method"].map(data._is_pseudospectral).astype(bool) & ~sc.rows["is_reference"]].copy()
        if sat is None or ps.empty:
            continue
        shares, arcs = sat
        u_max = float(sc.rows["u_max"].iloc[0])
        text = (
            f"{sc.label}: the reference's controls are on the bound |u| = {u_max:g} rad/s for "
            + ", ".join(
                f"{100 * s:.0f} % of the flight in {a} arc{'s' if a != 1 else ''} (u{i + 1})"
                for i, (s, a) in enumerate(zip(shares, arcs))
            )
            + "."
        )
        if not any(arcs):
            paragraphs.append(text + " No saturated arc, so no plateau is expected.")
            continue
        ps["family"] = [_mesh_family(r) for _, r in ps.iterrows()]
        parts = []
        for fam in ("one polynomial", "equal segments", "adaptive"):
            g = ps[ps["family"] == fam]
            if g.empty:
                continue
            best, best_any = _best(g), _best(g, verified=False)
            piece = f"{fam}: best verified {_short(best['err']) if best is not None else 'none'}"
            if best is not None:
                piece += f" ({data._case_name(best)})"
            if best_any is not None and (best is None or best_any["err"] < best["err"]):
                piece += f", best converged {_short(best_any['err'])} ({data._case_name(best_any)}, not verified)"
            if fam == "one polynomial":
                ladder = g[~g["failed"]].sort_values("err").groupby("total_nodes").head(1).sort_values("total_nodes")
                piece += "; best error at " + ", ".join(
                    f"{int(n)} nodes {_short(e)}" for n, e in zip(ladder["total_nodes"], ladder["err"])
                )
                over = pd.to_numeric(data._column(ladder, "control_overshoot"), errors="coerce")
                if over.notna().any():
                    piece += f"; overshoot of the bound between nodes up to {over.max():.2g} (relative)"
            parts.append(piece)
        paragraphs.append(text + " " + "; ".join(parts) + ".")
        fig_id = f"fig-plateau-{sc.slug}"
        path = figdir / f"{fig_id}.png"
        _plateau_figure(sc, ps, path)
        figures.append(
            Figure(
                path,
                (
                    f"{sc.label}. Left: how far the method's own (unclipped) control is from the "
                    "reference's, for the largest one-polynomial case and the most accurate "
                    "equal-segment and adaptive cases; shaded: the reference on its bound. Right: "
                    "the best cost error at each mesh size of the pseudospectral methods, by mesh "
                    "family; filled: verified, hollow: not verified."
                ),
                fig_id,
            )
        )
    if len(paragraphs) == 1:
        paragraphs.append("No scenario of this study has an active bound and a pseudospectral case.")
    return Section("plateau", "Why one polynomial stalls on a bounded control", paragraphs, figures=figures)


# ---------------------------------------------------------------- trajectories


def _shown_cases(sc) -> pd.DataFrame:
    """Per method (and integrator), its most accurate verified case (the converged one where none verified)."""
    rows = sc.rows[~sc.rows["is_reference"] & ~sc.rows["failed"] & np.isfinite(sc.rows["err"])]
    picks = []
    for _, g in rows.groupby("kind", sort=False):
        best = _best(g) if g["verified"].any() else _best(g, verified=False)
        if best is not None and best["traj"] is not None:
            picks.append(best)
    return pd.DataFrame(picks)


def _costate_figure(sc, shown, colours, markers, path: Path) -> bool:
    ref = sc.reference["traj"]
    with_costate = [r for _, r in shown.iterrows() if data._has_costate(r["traj"])]
    if not data._has_costate(ref) or not with_costate:
        return False
    lam_ref, t_ref = np.asarray(ref["costate"], dtype=float), np.asarray(ref["t"], dtype=float)
    n = lam_ref.shape[1]
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, n, figsize=(3.0 * n + 1.6, 3.2), squeeze=False)
        for i, ax in enumerate(axes[0]):
            ax.plot(t_ref, lam_ref[:, i], color="k", lw=1.4, label=f"reference ({sc.reference['method']})")
            for r in with_costate:
                lam, t = np.asarray(r["traj"]["costate"], dtype=float), np.asarray(r["traj"]["t"], dtype=float)
                if lam.ndim == 2 and lam.shape[1] == n and len(t) == len(lam):
                    ax.plot(
                        t,
                        lam[:, i],
                        markers[r["kind"]],
                        color=colours[r["kind"]],
                        ms=3.5,
                        ls="none",
                        label=f"{cmp._point_label(r)} (error {_short(r['costate_err'])})",
                    )
            ax.set_xlabel("t (s)")
            ax.set_title(f"costate {i + 1}", fontsize=9)
        axes[0][-1].legend(loc="upper left", bbox_to_anchor=(1.02, 1.0))
        fig.suptitle(sc.label, fontsize=9)
        fig.tight_layout()
        fig.savefig(path)
        plt.close(fig)
    return True


def _overlay_figure(sc, shown, colours, markers, path: Path) -> None:
    ref = sc.reference["traj"]
    t_ref, x_ref = _dense(ref, "x")
    _, u_ref = _dense(ref, "u")
    u_max = float(sc.rows["u_max"].iloc[0]) if "u_max" in sc.rows else np.nan
    n_x, n_u = x_ref.shape[1], u_ref.shape[1]
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(2, max(n_x, n_u + 1), figsize=(10.0, 6.6), squeeze=False)
        for i in range(n_x):
            axes[0][i].plot(t_ref, np.degrees(x_ref[:, i]), color="k", lw=1.6)
            axes[0][i].set_title(f"state {i + 1} (deg)", fontsize=9)
        for i in range(n_u):
            axes[1][i].plot(t_ref, u_ref[:, i], color="k", lw=1.6, label="reference")
            if data._finite(u_max):
                for s in (-1, 1):
                    axes[1][i].axhline(s * u_max, color="0.5", ls=":", lw=0.9)
            axes[1][i].set_title(f"control {i + 1} (rad/s)", fontsize=9)
        dev = axes[1][n_u]
        for _, r in shown.iterrows():
            t, x = _dense(r["traj"], "x")
            _, u = _dense(r["traj"], "u")
            if t is None:
                continue
            c, m = colours[r["kind"]], markers[r["kind"]]
            every = max(1, len(t) // 12)
            for i in range(min(n_x, x.shape[1])):
                axes[0][i].plot(t, np.degrees(x[:, i]), color=c, lw=0.9, marker=m, markevery=every, ms=3.5)
            for i in range(min(n_u, u.shape[1])):
                axes[1][i].plot(
                    t, u[:, i], color=c, lw=0.9, marker=m, markevery=every, ms=3.5, label=cmp._point_label(r)
                )
            xr = np.column_stack([np.interp(t, t_ref, x_ref[:, i]) for i in range(n_x)])
            dev.semilogy(
                t, np.maximum(np.max(np.abs(x - xr), axis=1), 1e-16), color=c, lw=0.9, marker=m, markevery=every, ms=3.5
            )
        dev.set_title("max |x - x_ref| (rad)", fontsize=9)
        for ax in axes[1]:
            ax.set_xlabel("t (s)")
        handles, names = axes[1][0].get_legend_handles_labels()
        fig.legend(handles, names, loc="lower center", ncol=4)
        for ax in [*axes[0][n_x:], *axes[1][n_u + 1 :]]:
            ax.axis("off")
        fig.suptitle(sc.label, fontsize=9)
        rows_of_legend = -(-len(names) // 4)
        fig.tight_layout(rect=(0, 0.035 * rows_of_legend + 0.01, 1, 1))
        fig.savefig(path)
        plt.close(fig)


def trajectories_section(scenarios, colours, markers, figdir: Path) -> Section:
    paragraphs = [
        "For each method its most accurate verified case (the most accurate converged one where none verified), "
        "against the reference: its states, controls and the largest state deviation from the reference on the "
        "dense grid, and, for the methods that estimate a costate from the NLP multipliers, that costate at its "
        "nodes against the reference's (the indirect solution's exact costate where the reference is indirect). "
        "The costate error in the tables is the largest of these differences."
    ]
    figures = []
    for sc in scenarios:
        if sc.reference is None or _dense(sc.reference["traj"], "x")[0] is None:
            paragraphs.append(f"{sc.label}: no reference trajectory to compare with.")
            continue
        shown = _shown_cases(sc)
        if shown.empty:
            continue
        fig_id = f"fig-overlay-{sc.slug}"
        path = figdir / f"{fig_id}.png"
        _overlay_figure(sc, shown, colours, markers, path)
        figures.append(
            Figure(
                path,
                f"States and controls against the reference (black), {sc.label}; bottom right: "
                "the largest state deviation from the reference.",
                fig_id,
            )
        )
        fig_id = f"fig-costate-{sc.slug}"
        path = figdir / f"{fig_id}.png"
        if _costate_figure(sc, shown, colours, markers, path):
            figures.append(
                Figure(
                    path,
                    f"Costate estimates at the nodes against the reference's costate (black line), {sc.label}.",
                    fig_id,
                )
            )
        else:
            paragraphs.append(f"{sc.label}: the reference or the shown cases carry no costate.")
    return Section("trajectories", "Trajectories and costates against the reference", paragraphs, figures=figures)


# ---------------------------------------------------------------- robustness


def robustness_section(scenarios) -> Section:
    records, classes = [], []
    for sc in scenarios:
        for _, r in sc.robust.iterrows():
            records.append(
                {
                    "scenario": sc.label,
                    "method and mesh": data._case_name(r),
                    "perturbed starts": cmp._count(r["n_starts"]),
                    "converged": f"{r['success_rate']:.0%}" if data._finite(r["success_rate"]) else None,
                    "verified": f"{r['verified_rate']:.0%}" if data._finite(r["verified_rate"]) else None,
                    "distinct verified optima": cmp._count(r.get("distinct_optima")),
                    "kept: cost error": _short(r["err"]) if r["verified"] else "none verified",
                }
            )
            classes.append("" if data._finite(r["verified_rate"]) and r["verified_rate"] == 1 else "warn")
    n = int(max((sc.robust["n_starts"].max() for sc in scenarios if not sc.robust.empty), default=0))
    text = (
        "Each configuration below is solved from the straight-line guess and from "
        f"{n if n else 'K'} perturbed starts (studies/starts.py: the straight line plus a random smooth bump "
        "in each state, seeded by the case, with matching controls). Converged and verified: the shares of the "
        "perturbed starts that did; distinct verified optima: how many different verified costs all its "
        "starts found (more than one: local optima); kept: the best verified start's cost error against the "
        "reference. Shaded: some perturbed start did not verify."
    )
    if not records:
        return Section(
            "robustness",
            "Robustness to the initial guess",
            [text, "This study has no robustness cases (groups with multistart > 0)."],
        )
    return Section(
        "robustness",
        "Robustness to the initial guess",
        [text],
        tables=[
            table_html(
                pd.DataFrame(records),
                caption="Success and verification from perturbed starts",
                table_id="table-robustness",
                row_classes=classes,
            )
        ],
    )
