"""The paper report's Figures 2-4: posture, joint angles and controls of the seed's nearest feasible variants."""

from __future__ import annotations

import math
from pathlib import Path

from ..document import Figure, Section
from ..figures import STYLE, joint_angle_axes, joint_rate_axes, posture_animation, stick_figure_axes
from .data import PAPER_BODY_DEG, angle_ranges, finest_variant, saturated_nodes
from .original import paper_box
from .plotting import save_figure
from .study import Study, num, p0_value
from .text import missing_text, umax_text

# pyplot after ..figures, which selects the file-only backend first.
import matplotlib.pyplot as plt  # noqa: E402,I001

__all__ = ["posture_section"]


def _variant_figure(st: Study, gid: str, name: str, figdir: Path, sec: Section) -> None:
    chosen = finest_variant(st, gid)
    rows = st.group(gid)
    if rows.empty:
        sec.paragraphs.append(missing_text(gid, f"the variant {name}"))
        return
    if chosen is None:
        sec.paragraphs.append(f"{name}: no row of group {gid} verified, so no trajectory is drawn as if solved.")
        return
    row, traj, sc = chosen
    T = float(traj["t_dense"][-1])
    r, ra = angle_ranges(traj), angle_ranges(traj, absolute=True)
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(11, 4.6))
        gs = fig.add_gridspec(2, 2, width_ratios=[1.0, 1.25])
        ax_x, ax_s = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[:, 1])
        ax_u = fig.add_subplot(gs[1, 0], sharex=ax_x)
        ax_x.axhspan(
            *PAPER_BODY_DEG,
            color="tab:blue",
            alpha=0.12,
            label=f"paper: body {PAPER_BODY_DEG[0]:g} to {PAPER_BODY_DEG[1]:g} deg",
        )
        joint_angle_axes(ax_x, traj["t_dense"], traj["x_dense"], traj["t"], traj["x"])
        ax_x.set_title("joint angles (Fig. 3 analogue)")
        joint_rate_axes(ax_u, traj["t_dense"], traj["u_dense"], sc.u_max, traj["t"], traj["u"])
        ax_u.set_title("joint rates = controls (Fig. 4 analogue)")
        stick_figure_axes(ax_s, sc, traj["t_dense"], traj["x_dense"], T)
        ax_s.set_title("posture over the flight (Fig. 2 analogue)")
        fig.suptitle(
            f"{name} ({row['case']}): T = {T:g} s, P0 = {p0_value(row['P0']):g} kg m$^2$/s, "
            f"u_max = {umax_text(sc.u_max)}, J = {num(row['cost']):.5g} rad$^2$/s, verified"
        )
        path = save_figure(fig, figdir / f"fig-{name}.png")
    sec.figures.append(
        Figure(
            path,
            f"{name}: joint angles (deg; docs/model.md's convention), joint rates with the "
            "bounds "
            f"+-{umax_text(sc.u_max)} (dashed), and postures every T/8 with the ballistic "
            f"centre-of-mass path, the toe path and the ground; from the stored {row['case']} "
            "solution (dots: nodes). Shaded: the paper's body range.",
            f"fig-{name}",
            original="" if sec.figures else paper_box("2-4"),
        )
    )
    sat = saturated_nodes(traj, sc.u_max) if math.isfinite(sc.u_max) else [0, 0]

    def ranges(rr):
        return ", ".join(f"{n} {v[0]:.1f} to {v[1]:.1f} deg (width {v[2]:.1f})" for n, v in rr.items())

    sec.paragraphs.append(
        f"{name}, from {row['case']} ({len(traj['t'])} nodes, J = {num(row['cost']):.6g} rad^2/s): {ranges(r)}; "
        f"in absolute link angles {ranges({k: v for k, v in ra.items() if 'th1' not in k})}. Nodes at the bound: "
        f"hip {sat[0]}, ankle {sat[1]} of {len(traj['t'])}. Lowest toe height inside the flight "
        f"{1000 * num(row.get('toe_min_m')):.2f} mm."
    )
    gif = figdir / f"{name}.gif"
    posture_animation(sc, traj["t_dense"], traj["x_dense"], T, gif, frames=40, title=name)
    sec.links.append((f"Animation of the posture over the flight: {name} (GIF)", f"{figdir.name}/{gif.name}"))


def posture_section(st: Study, figdir: Path) -> Section:
    """Figures 2-4 redrawn for each nearest feasible variant into ``figdir``, with an animation of its posture."""
    sec = Section("figures-2-4", "Figures 2-4: posture, joint angles and controls of the nearest feasible variants")
    gids = st.variant_groups()
    sec.paragraphs.append(
        f"Figures 2-4 are redrawn for the {len(gids)} nearest feasible variant(s) of the seed (its feasibility is "
        "in the feasibility section) from their stored dense trajectories (the finest verified lgl row of each "
        "group); a variant solved at the model's -P0 stands in for the paper's seed under the printed sign of "
        "Eq. (4) (reading p0-as-printed). Angles drawn are docs/model.md's: th1 the absolute body angle, "
        "th12 = th1 - th2 the hip, th23 = th2 - th3 the ankle, counter-clockwise from the forward horizontal. The "
        "paper does not state the convention of its Fig. 3, so the claims also read it in absolute link angles "
        "th2 = th1 - th12, th3 = th2 - th23 (reading absolute-angles); each variant's ranges are given in both."
    )
    for gid in gids:
        _variant_figure(st, gid, st.variant_name(gid), figdir, sec)
    return sec
