"""The method comparison's figures: cost error against nodes and against solve time, with the Pareto front."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.lines import Line2D

from .comparison_data import ScenarioCases, case_name, finite, point_label, sorted_rows
from .document import Figure, Section
from .figures import STYLE
from .formatting import ACCURACY_TARGETS, exp_text, targets_text

__all__ = ["method_colours", "method_markers", "convergence_section", "pareto_section"]

#: Height (fraction of the axes) where failed cases are drawn, below every solved point.
_FAILED_Y = 0.03


def method_colours(rows: pd.DataFrame) -> dict:
    """A colour per method (and integrator, the ``kind`` column), in the order of :func:`sorted_rows`."""
    order = list(dict.fromkeys(sorted_rows(rows)["kind"]))
    cmap = plt.get_cmap("tab10")
    return {m: cmap(i % 10) for i, m in enumerate(order)}


#: Marker shapes, one per method, so that methods are told apart without colour.
_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "p", "h", "*")


def method_markers(rows: pd.DataFrame) -> dict:
    """A marker shape per method (and integrator, the ``kind`` column), in the order of :func:`sorted_rows`."""
    order = list(dict.fromkeys(sorted_rows(rows)["kind"]))
    return {m: _MARKERS[i % len(_MARKERS)] for i, m in enumerate(order)}


def _mesh_style(label: str) -> str:
    """Line style of a configuration's mesh: solid one polynomial (or a uniform local
    mesh), dashed 2, dash-dot 4, dotted 8 or more segments; adaptive cases as points."""
    last = label.split()[-1]
    if last == "adaptive":
        return "none"
    if last.startswith("h") and last[1:].isdigit():
        k = int(last[1:])
        return "--" if k <= 2 else "-." if k <= 4 else ":"
    return "-"


def _targets(ax) -> None:
    for target in ACCURACY_TARGETS:
        ax.axhline(target, color="0.5", ls=":", lw=0.9)
        ax.annotate(
            exp_text(target),
            (1.0, target),
            xycoords=("axes fraction", "data"),
            xytext=(2, 0),
            textcoords="offset points",
            va="center",
            fontsize=7,
            color="0.4",
        )


def _marker_legend(ax, colours: dict, methods, markers: dict | None = None, meshes: bool = False) -> None:
    markers = markers or {}
    handles = [Line2D([], [], color=colours[m], marker=markers.get(m, "o"), ls="", label=m) for m in methods]
    if meshes:
        handles += [
            Line2D([], [], color="0.3", ls=ls, label=name)
            for ls, name in (("-", "p / uniform"), ("--", "h2"), ("-.", "h4"), (":", "h8"))
        ]
        handles.append(Line2D([], [], color="0.3", marker="o", ms=8, ls="", label="adaptive (large)"))
    handles += [
        Line2D([], [], color="k", marker="o", ls="", label="verified"),
        Line2D([], [], color="k", marker="o", mfc="none", ls="", label="not verified"),
        Line2D([], [], color="k", marker="x", ls="", label="did not converge"),
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.06, 1.0))


def _points(ax, x, y, colour, verified, marker="o", ms=5) -> None:
    """Verified points filled, unverified ones hollow."""
    v = np.asarray(verified, dtype=bool)
    ax.plot(np.asarray(x)[v], np.asarray(y)[v], marker, color=colour, ms=ms, ls="none")
    ax.plot(np.asarray(x)[~v], np.asarray(y)[~v], marker, mfc="white", mec=colour, ms=ms, ls="none")


def _failed_points(ax, x, colour) -> None:
    # y in axes coordinates: below every solved point whatever the error range.
    ax.plot(
        x,
        np.full(len(x), _FAILED_Y),
        "x",
        color=colour,
        ms=6,
        mew=1.5,
        transform=ax.get_xaxis_transform(),
        clip_on=False,
    )


def _drawable(rows: pd.DataFrame):
    """Converged non-reference points with a positive error, and failed cases."""
    solved = rows[~rows["failed"] & ~rows["is_reference"] & (rows["err"] > 0)]
    return solved, rows[rows["failed"]]


def _no_data(ax, text) -> None:
    ax.set_yscale("log")
    ax.set_ylim(1e-10, 1.0)
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="0.4")


def _node_ticks(ax, nodes) -> None:
    ticks = sorted({int(n) for n in nodes if finite(n) and n > 0})
    if ticks:
        ax.set_xscale("log", base=2)
        ax.set_xticks(ticks)
        ax.set_xticklabels([str(t) for t in ticks])
        ax.minorticks_off()


def _convergence_figure(sc: ScenarioCases, colours: dict, markers: dict, path: Path) -> int:
    """Cost error against all nodes of the mesh, one line per method and mesh; returns
    how many cases could not be drawn."""
    rows = sc.rows
    solved, failed = _drawable(rows)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(7.6, 4.4))
        for label, g in solved.groupby("label", sort=False):
            g = g[np.isfinite(g["total_nodes"])].sort_values("total_nodes")
            method, style = g["kind"].iloc[0] if len(g) else "", _mesh_style(label)
            if g.empty:
                continue
            if style != "none":
                ax.plot(g["total_nodes"], g["err"], ls=style, color=colours[method], lw=1)
            _points(
                ax,
                g["total_nodes"],
                g["err"],
                colours[method],
                g["verified"],
                markers[method],
                ms=8 if style == "none" else 5,
            )
        if solved.empty:
            _no_data(ax, "no cost errors to draw" if sc.reference is not None else "no reference: no cost errors")
        else:
            ax.set_yscale("log")
            _targets(ax)
        for method, g in failed.groupby("kind", sort=False):
            _failed_points(ax, g["total_nodes"][np.isfinite(g["total_nodes"])], colours[method])
        # Ticks at the fixed meshes' sizes: the adaptive ones fall anywhere.
        _node_ticks(ax, pd.concat([solved["total_nodes"][solved["mesh"] != "adaptive"], failed["total_nodes"]]))
        ax.set_xlabel("nodes of the whole mesh (collocation points, mesh intervals or shooting intervals)")
        _finish_error_figure(fig, ax, sc, colours, [solved, failed], path, markers, meshes=True)
    return int((~np.isfinite(solved["total_nodes"])).sum() + (~np.isfinite(failed["total_nodes"])).sum())


def _finish_error_figure(
    fig, ax, sc: ScenarioCases, colours: dict, frames: list, path: Path, markers=None, meshes: bool = False
) -> None:
    """The cost-error axis label, the scenario's title, the legend of the methods drawn
    in ``frames``; then write the figure to ``path`` and free it."""
    ax.set_ylabel("relative cost error |J - J_ref| / max(1, |J_ref|)")
    ax.set_title(f"{sc.label}\nreference: {_short_reference(sc)}", fontsize=9)
    _marker_legend(ax, colours, list(dict.fromkeys(pd.concat(frames)["kind"])), markers, meshes)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _short_reference(sc: ScenarioCases) -> str:
    if sc.reference is None:
        return "none"
    verified = "" if sc.reference["verified"] else ", NOT verified"
    return f"{case_name(sc.reference)}{verified}, J = {sc.reference['cost']:.9g} rad^2/s"


def _pareto_front(points: pd.DataFrame) -> pd.DataFrame:
    """The verified points no other verified point beats in both time and error."""
    ok = points[points["verified"] & np.isfinite(points["t_med"])].sort_values(["t_med", "err"])
    best, keep = np.inf, []
    for idx, r in ok.iterrows():
        if r["err"] < best:
            best = r["err"]
            keep.append(idx)
    return ok.loc[keep]


def _pareto_figure(sc: ScenarioCases, colours: dict, markers: dict, path: Path) -> tuple[int, pd.DataFrame]:
    """Cost error against median solve time; returns the undrawable count and the front."""
    rows = sc.rows
    solved, failed = _drawable(rows)
    timed = solved[np.isfinite(solved["t_med"])]
    front = _pareto_front(timed)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(7.2, 3.8))
        for method, g in timed.groupby("kind", sort=False):
            _points(ax, g["t_med"], g["err"], colours[method], g["verified"], markers[method])
        if timed.empty:
            _no_data(ax, "no cost errors to draw" if sc.reference is not None else "no reference: no cost errors")
        else:
            ax.set_yscale("log")
            _targets(ax)
        if not front.empty:
            ax.step(front["t_med"], front["err"], where="post", color="k", lw=1.2, zorder=1)
            ax.plot(front["t_med"], front["err"], "o", ms=9, mfc="none", mec="k", mew=1.2)
            for k, (_, r) in enumerate(front.iterrows()):
                # Alternately above and below: neighbours on the front are often close in time.
                ax.annotate(
                    point_label(r),
                    (r["t_med"], r["err"]),
                    xytext=(7, 5 if k % 2 == 0 else -5),
                    textcoords="offset points",
                    va="center",
                    fontsize=7,
                )
        for method, g in failed.groupby("kind", sort=False):
            _failed_points(ax, g["t_med"][np.isfinite(g["t_med"])], colours[method])
        ref = sc.reference
        if ref is not None and finite(ref["t_med"]):
            ax.axvline(ref["t_med"], color="0.3", ls="--", lw=0.9)
            ax.annotate(
                f"reference ({ref['method']})",
                (ref["t_med"], 0.97),
                xycoords=("data", "axes fraction"),
                xytext=(-3, 0),
                textcoords="offset points",
                rotation=90,
                ha="right",
                va="top",
                fontsize=7,
            )
        ax.set_xscale("log")
        ax.set_xlabel("median solve time (s)")
        _finish_error_figure(fig, ax, sc, colours, [timed, failed], path, markers)
    undrawn = int(len(solved) - len(timed) + (~np.isfinite(failed["t_med"])).sum())
    return undrawn, front


def _undrawn_note(n: int) -> str:
    return f" {n} case{'s' if n != 1 else ''} without a node count or solve time could not be placed." if n else ""


def convergence_section(scenarios: list[ScenarioCases], colours: dict, markers: dict, figdir: Path) -> Section:
    """Cost error against the mesh's nodes, a figure per scenario written to ``figdir``."""
    figures = []
    for sc in scenarios:
        fig_id = f"fig-convergence-{sc.slug}"
        path = figdir / f"{fig_id}.png"
        undrawn = _convergence_figure(sc, colours, markers, path)
        figures.append(
            Figure(
                path,
                (
                    f"Cost error against nodes, {sc.label}. Filled: verified; hollow: converged but not verified; "
                    f"x at the bottom: did not converge (no cost). Dotted lines: the accuracies {targets_text()}. The "
                    f"reference ({_short_reference(sc)}) has no error by definition and is not drawn."
                    + _undrawn_note(undrawn)
                ),
                fig_id,
            )
        )
    text = (
        "Relative cost error against the number of nodes of the whole mesh for each method and mesh (log "
        "scales), one figure per scenario: colour and marker shape name the method, the line style its mesh. "
        "The node counts of different families are not the same unit: a pseudospectral node is a "
        "collocation point, a trapezoid or Hermite-Simpson node a mesh interval, a multiple-shooting node "
        "a shooting interval."
    )
    return Section("convergence", "Convergence with the number of nodes", [text], figures=figures)


def pareto_section(scenarios: list[ScenarioCases], colours: dict, markers: dict, figdir: Path) -> Section:
    """Cost error against solve time with the Pareto front, a figure per scenario written to ``figdir``."""
    figures, paragraphs = (
        [],
        [
            "Relative cost error against median solve time (log-log), one figure per scenario. The black step "
            "line joins the Pareto-optimal verified cases: no other verified case is both faster and more "
            "accurate. Unverified cases are drawn hollow and never join the front."
        ],
    )
    if any((sc.rows["method"] == "indirect").any() for sc in scenarios):
        paragraphs.append(
            "The indirect method's time is that of solve_bvp alone; its direct warm start is not included."
        )
    for sc in scenarios:
        fig_id = f"fig-pareto-{sc.slug}"
        path = figdir / f"{fig_id}.png"
        undrawn, front = _pareto_figure(sc, colours, markers, path)
        listed = ", ".join(f"{point_label(r)} ({r['t_med']:.3g} s, {r['err']:.1e})" for _, r in front.iterrows())
        paragraphs.append(
            f"{sc.label}: Pareto front "
            + (listed if listed else "empty (no verified case with an error and a time)")
            + "."
        )
        figures.append(
            Figure(
                path,
                (
                    f"Accuracy against solve time, {sc.label}. Filled: verified; hollow: not verified; "
                    "x at the bottom: did not converge; rings and step line: the Pareto front; "
                    "dashed: the reference's solve time." + _undrawn_note(undrawn)
                ),
                fig_id,
            )
        )
    return Section("pareto", "Accuracy against solve time", paragraphs, figures=figures)
