"""The method comparison's sections drawn from the trajectories: the solutions against the reference.

Why one polynomial stalls on a bounded control (the plateau), and what the states,
controls and costates of each method's best case look like against the reference's.
Every curve comes from the study's stored trajectories
(:class:`reports.comparison_data.ScenarioCases`); nothing is solved here.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from . import comparison_data as data
from .document import Figure, Section
from .figures import STYLE
from .formatting import error_text

__all__ = ["plateau_section", "trajectories_section"]

#: A control counts as saturated where it is within this fraction of its bound.
SATURATION_REL = 1e-3


# ---------------------------------------------------------------- the plateau


def _saturation(ref_traj, u_max: float):
    """Per control: the share of the flight on its bound and the number of saturated arcs."""
    t, u = data.dense_samples(ref_traj, "u")
    if t is None or not data.finite(u_max):
        return None
    on = np.abs(u) >= u_max * (1 - SATURATION_REL)
    arcs = [int(np.sum(np.diff(np.concatenate([[0], on[:, i].astype(int), [0]])) == 1)) for i in range(u.shape[1])]
    return [float(on[:, i].mean()) for i in range(u.shape[1])], arcs


def _mesh_family(r: pd.Series) -> str:
    return (
        "adaptive"
        if r["mesh"] == "adaptive"
        else ("one polynomial" if not (data.finite(r["segments"]) and r["segments"] > 1) else "equal segments")
    )


def _plateau_figure(sc, ps: pd.DataFrame, path: Path) -> None:
    families = {"one polynomial": ("o", "-"), "equal segments": ("s", "--"), "adaptive": ("D", "none")}
    u_max = float(sc.rows["u_max"].iloc[0])
    t_ref, u_ref = data.dense_samples(sc.reference["traj"], "u")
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
                t, u = data.dense_samples(case["traj"], "u")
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
                    label=f"{fam}: {data.point_label(case)}",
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


def plateau_section(scenarios: list[data.ScenarioCases], figdir: Path) -> Section:
    """Why one polynomial stalls on a bounded control, per bounded scenario (figures to ``figdir``)."""
    paragraphs = [
        "Where the joint-rate bound is active the optimal control is continuous but has corners where it enters "
        "and leaves the bound. One global polynomial cannot follow a corner: it overshoots between its nodes, "
        "the clipped control then misses the end state, and its cost error stops falling with more nodes (a "
        "plateau). Mesh breaks at or near the corners make every segment smooth again. The data of each bounded "
        "scenario, across every pseudospectral method:"
    ]
    figures = []
    for sc in scenarios:
        if sc.reference is None or "u_max" not in sc.rows or not data.finite(sc.rows["u_max"].iloc[0]):
            continue
        sat = _saturation(sc.reference["traj"], float(sc.rows["u_max"].iloc[0]))
        ps = sc.rows[sc.rows["method"].map(data.is_pseudospectral).astype(bool) & ~sc.rows["is_reference"]].copy()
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
            piece = f"{fam}: best verified {error_text(best['err']) if best is not None else 'none'}"
            if best is not None:
                piece += f" ({data.case_name(best)})"
            if best_any is not None and (best is None or best_any["err"] < best["err"]):
                piece += f", best converged {error_text(best_any['err'])} ({data.case_name(best_any)}, not verified)"
            if fam == "one polynomial":
                ladder = g[~g["failed"]].sort_values("err").groupby("total_nodes").head(1).sort_values("total_nodes")
                piece += "; best error at " + ", ".join(
                    f"{int(n)} nodes {error_text(e)}" for n, e in zip(ladder["total_nodes"], ladder["err"])
                )
                over = pd.to_numeric(data.column(ladder, "control_overshoot"), errors="coerce")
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
    with_costate = [r for _, r in shown.iterrows() if data.has_costate(r["traj"])]
    if not data.has_costate(ref) or not with_costate:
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
                        label=f"{data.point_label(r)} (error {error_text(r['costate_err'])})",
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
    t_ref, x_ref = data.dense_samples(ref, "x")
    _, u_ref = data.dense_samples(ref, "u")
    u_max = float(sc.rows["u_max"].iloc[0]) if "u_max" in sc.rows else np.nan
    n_x, n_u = x_ref.shape[1], u_ref.shape[1]
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(2, max(n_x, n_u + 1), figsize=(10.0, 6.6), squeeze=False)
        for i in range(n_x):
            axes[0][i].plot(t_ref, np.degrees(x_ref[:, i]), color="k", lw=1.6)
            axes[0][i].set_title(f"state {i + 1} (deg)", fontsize=9)
        for i in range(n_u):
            axes[1][i].plot(t_ref, u_ref[:, i], color="k", lw=1.6, label="reference")
            if data.finite(u_max):
                for s in (-1, 1):
                    axes[1][i].axhline(s * u_max, color="0.5", ls=":", lw=0.9)
            axes[1][i].set_title(f"control {i + 1} (rad/s)", fontsize=9)
        dev = axes[1][n_u]
        for _, r in shown.iterrows():
            t, x = data.dense_samples(r["traj"], "x")
            _, u = data.dense_samples(r["traj"], "u")
            if t is None:
                continue
            c, m = colours[r["kind"]], markers[r["kind"]]
            every = max(1, len(t) // 12)
            for i in range(min(n_x, x.shape[1])):
                axes[0][i].plot(t, np.degrees(x[:, i]), color=c, lw=0.9, marker=m, markevery=every, ms=3.5)
            for i in range(min(n_u, u.shape[1])):
                axes[1][i].plot(
                    t, u[:, i], color=c, lw=0.9, marker=m, markevery=every, ms=3.5, label=data.point_label(r)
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


def trajectories_section(scenarios: list[data.ScenarioCases], colours: dict, markers: dict, figdir: Path) -> Section:
    """Each method's best case against the reference: states, controls, costates (figures to ``figdir``)."""
    paragraphs = [
        "For each method its most accurate verified case (the most accurate converged one where none verified), "
        "against the reference: its states, controls and the largest state deviation from the reference on the "
        "dense grid, and, for the methods that estimate a costate from the NLP multipliers, that costate at its "
        "nodes against the reference's (the indirect solution's exact costate where the reference is indirect). "
        "The costate error in the tables is the largest of these differences."
    ]
    figures = []
    for sc in scenarios:
        if sc.reference is None or data.dense_samples(sc.reference["traj"], "x")[0] is None:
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
