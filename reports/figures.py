"""Figures of hopper solutions, in one visual style.

Every function takes solved data and a path and writes one image; nothing here
solves anything.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # files only: reports are built on machines with no display

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import hopmodel  # noqa: E402

__all__ = ["STYLE", "solution_figure", "stick_figure_axes"]

#: Shared matplotlib settings for every hopstudy figure.
STYLE = {
    "figure.dpi": 110,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 9,
    "legend.fontsize": 8,
    "legend.frameon": False,
}

_JOINT_LABELS = [r"$\theta_1$ body", r"$\theta_{12}$ hip", r"$\theta_{23}$ ankle"]
_RATE_LABELS = [r"$u_1$ hip", r"$u_2$ ankle"]


def stick_figure_axes(ax, scenario, sol, count: int = 9):
    """Draw postures over the flight, the ballistic centre-of-mass path and the ground.

    Parameters
    ----------
    ax : matplotlib Axes
    scenario : hopmodel.Scenario
        Supplies the take-off conditions for the ballistic path.
    sol : methods.Solution
        Its ``state_at`` gives the postures.
    count : int
        Number of postures drawn, evenly spaced in time.
    """
    T = sol.t_final
    t = np.linspace(0.0, T, count)
    x = sol.state_at(t)
    hip = hopmodel.com_trajectory(scenario, t, T) - hopmodel.com(x, scenario.params)
    pts = hopmodel.positions(x, scenario.params)
    th1 = x[:, 0]
    body_tip = hip + scenario.params.l1 * np.stack([np.cos(th1), np.sin(th1)], axis=1)
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, count))
    for k in range(count):
        chain = np.array([body_tip[k], hip[k], hip[k] + pts["K"][k], hip[k] + pts["F"][k]])
        ax.plot(chain[:, 0], chain[:, 1], "-o", color=colours[k], ms=2.5, lw=1.6,
                label=f"t = {t[k]:.2f} s" if k in (0, count - 1) else None)
    tt = np.linspace(0.0, T, 200)
    G = hopmodel.com_trajectory(scenario, tt, T)
    ax.plot(G[:, 0], G[:, 1], "--", color="0.4", lw=1, label="centre of mass")
    toe = hopmodel.toe_position_from_states(scenario, tt, sol.state_at(tt), T)
    ax.plot(toe[:, 0], toe[:, 1], ":", color="tab:red", lw=1, label="toe")
    ax.axhline(0.0, color="k", lw=1.2)
    ax.axhspan(-0.03, 0.0, color="0.85", zorder=0)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper left")


def solution_figure(sol, scenario, path, title: str | None = None):
    """Joint angles, joint rates with their bounds, and the posture sequence.

    Parameters
    ----------
    sol : methods.Solution
        A hopper solution (states ``[th1, th12, th23]`` in rad, controls in rad/s).
    scenario : hopmodel.Scenario
    path : str or Path
        Image file to write (format from the suffix, e.g. ``.png``).
    title : str, optional
        Figure title; default names the method and says whether the solution
        verified (an unverified one is marked as such).
    """
    T = sol.t_final
    tt = np.linspace(0.0, T, 400)
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(11, 4.2))
        gs = fig.add_gridspec(2, 2, width_ratios=[1.0, 1.3])
        ax_x = fig.add_subplot(gs[0, 0])
        ax_u = fig.add_subplot(gs[1, 0], sharex=ax_x)
        ax_s = fig.add_subplot(gs[:, 1])
        xs = np.degrees(sol.state_at(tt))
        for i, lab in enumerate(_JOINT_LABELS):
            line, = ax_x.plot(tt, xs[:, i], label=lab)
            ax_x.plot(sol.t, np.degrees(sol.x[:, i]), ".", ms=3, color=line.get_color())
        ax_x.set_ylabel("angle (deg)")
        ax_x.legend(loc="best", ncol=3)
        us = sol.control_at(tt)
        for i, lab in enumerate(_RATE_LABELS):
            line, = ax_u.plot(tt, us[:, i], label=lab)
            ax_u.plot(sol.t, sol.u[:, i], ".", ms=3, color=line.get_color())
        if np.isfinite(scenario.u_max):
            for s in (-1, 1):
                ax_u.axhline(s * scenario.u_max, color="k", ls="--", lw=0.8)
        ax_u.set_xlabel("t (s)")
        ax_u.set_ylabel("joint rate (rad/s)")
        ax_u.legend(loc="best", ncol=2)
        stick_figure_axes(ax_s, scenario, sol)
        state = "verified" if sol.verified else ("converged, NOT verified" if sol.success
                                                  else f"NOT converged ({sol.status})")
        fig.suptitle(title or f"{sol.method}: J = {sol.cost:.4g} rad$^2$/s, T = {T:.3g} s, {state}")
        fig.tight_layout()
        fig.savefig(path)
        plt.close(fig)
