"""Figures of hopper solutions, in one visual style.

Every function takes solved data (a Solution or stored arrays): the ``*_axes``
functions draw on given Axes, the others write one image file. Nothing here
solves anything.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # files only: reports are built on machines with no display

import contextlib  # noqa: E402
import contextvars  # noqa: E402
import shutil  # noqa: E402
from pathlib import Path  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import hopmodel  # noqa: E402

__all__ = [
    "STYLE",
    "solution_figure",
    "stick_figure_axes",
    "posture_chains",
    "joint_angle_axes",
    "joint_rate_axes",
    "posture_animation",
    "figure_cache",
    "from_cache",
    "DIGEST_FILE",
]

#: The file in a report's figure folder that holds the digest of the data drawn there.
DIGEST_FILE = ".data-digest"

#: (folder of an earlier build's figures, the digest of this build's data), or None.
_CACHE: contextvars.ContextVar = contextvars.ContextVar("hopstudy_figure_cache", default=None)


@contextlib.contextmanager
def figure_cache(folder, digest: str):
    """Within the block, :func:`from_cache` copies a figure from ``folder`` (an earlier
    build's figures) instead of drawing it, when ``folder`` was drawn from data of the
    same ``digest`` (its :data:`DIGEST_FILE`): a warm re-render draws nothing."""
    folder = Path(folder)
    try:
        same = (folder / DIGEST_FILE).read_text().strip() == digest
    except OSError:
        same = False
    token = _CACHE.set(folder if same else None)
    try:
        yield
    finally:
        _CACHE.reset(token)


def from_cache(path) -> bool:
    """Copy ``path``'s file from the figure cache (:func:`figure_cache`); True when done."""
    folder = _CACHE.get()
    if folder is None:
        return False
    src = folder / Path(path).name
    if not src.is_file():
        return False
    shutil.copyfile(src, path)
    return True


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


def _sample(t, values, tq):
    """Columns of ``values`` (N, k) at times ``tq``, linearly interpolated."""
    values = np.asarray(values, dtype=float)
    return np.column_stack([np.interp(tq, t, values[:, i]) for i in range(values.shape[1])])


def posture_chains(scenario, t, x, T):
    """World coordinates of the link chain body tip - hip - ankle - toe, in m.

    Parameters
    ----------
    scenario : hopmodel.Scenario
        Supplies the take-off conditions of the ballistic centre-of-mass path.
    t : array_like, shape (N,)
        Times in s.
    x : array_like, shape (N, 3)
        States ``[th1, th12, th23]`` in rad at those times.
    T : float
        Flight time in s (sets the take-off velocity).

    Returns
    -------
    ndarray, shape (N, 4, 2)
        Per time: body tip, hip A, ankle K, toe F.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    # The hip is placed so that the centre of mass rides on its ballistic parabola.
    hip = hopmodel.com_trajectory(scenario, t, T) - hopmodel.com(x, scenario.params)
    pts = hopmodel.positions(x, scenario.params)
    th1 = x[:, 0]
    body_tip = hip + scenario.params.l1 * np.stack([np.cos(th1), np.sin(th1)], axis=1)
    return np.stack([body_tip, hip, hip + pts["K"], hip + pts["F"]], axis=1)


def _ground(ax):
    ax.axhline(0.0, color="k", lw=1.2)
    ax.axhspan(-0.03, 0.0, color="0.85", zorder=0)


def stick_figure_axes(ax, scenario, t, x, T, count: int = 9):
    """Draw postures over the flight, the ballistic centre-of-mass path and the ground.

    Parameters
    ----------
    ax : matplotlib Axes
    scenario : hopmodel.Scenario
        Supplies the take-off conditions for the ballistic path.
    t : array_like, shape (N,)
        Times in s covering ``[0, T]`` densely (the toe path is drawn through them).
    x : array_like, shape (N, 3)
        States ``[th1, th12, th23]`` in rad at ``t``.
    T : float
        Flight time in s.
    count : int
        Number of postures drawn, evenly spaced in time (interpolated in ``x``).
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    tk = np.linspace(0.0, T, count)
    chains = posture_chains(scenario, tk, _sample(t, x, tk), T)
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, count))
    for k in range(count):
        # The body drawn thick, so each posture reads as body - hip - leg - ankle - foot.
        ax.plot(chains[k, :2, 0], chains[k, :2, 1], "-", color=colours[k], lw=3.2, solid_capstyle="round")
        ax.plot(
            chains[k, 1:, 0],
            chains[k, 1:, 1],
            "-o",
            color=colours[k],
            ms=2.5,
            lw=1.4,
            label=f"t = {tk[k]:.2f} s" if k in (0, count - 1) else None,
        )
    G = hopmodel.com_trajectory(scenario, t, T)
    ax.plot(G[:, 0], G[:, 1], "--", color="0.4", lw=1, label="centre of mass")
    toe = hopmodel.toe_position_from_states(scenario, t, x, T)
    ax.plot(toe[:, 0], toe[:, 1], ":", color="tab:red", lw=1, label="toe")
    _ground(ax)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper left")


def _legend_room(ax, ncol: int) -> None:
    """Put the legend in a strip added above the curves, so it never hides them."""
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + 0.3 * (hi - lo))
    ax.legend(loc="upper left", ncol=ncol)


def joint_angle_axes(ax, t, x, t_nodes=None, x_nodes=None):
    """Joint angles in degrees against time; the nodes as dots where given.

    Parameters
    ----------
    ax : matplotlib Axes
    t : array_like, shape (N,)
        Times in s.
    x : array_like, shape (N, 3)
        States ``[th1, th12, th23]`` in rad.
    t_nodes, x_nodes : array_like, optional
        The method's nodes (s) and the states there (rad).
    """
    xs = np.degrees(np.asarray(x, dtype=float))
    for i, lab in enumerate(_JOINT_LABELS):
        (line,) = ax.plot(t, xs[:, i], label=lab)
        if t_nodes is not None:
            ax.plot(t_nodes, np.degrees(np.asarray(x_nodes)[:, i]), ".", ms=3, color=line.get_color())
    ax.set_xlabel("t (s)")
    ax.set_ylabel("angle (deg)")
    _legend_room(ax, ncol=4)


def joint_rate_axes(ax, t, u, u_max, t_nodes=None, u_nodes=None):
    """Joint rates (the controls) in rad/s against time, with the bounds ``+-u_max`` drawn.

    Parameters
    ----------
    ax : matplotlib Axes
    t : array_like, shape (N,)
        Times in s.
    u : array_like, shape (N, 2)
        Controls ``[u1, u2]`` in rad/s.
    u_max : float
        Bound in rad/s; ``inf`` draws none.
    t_nodes, u_nodes : array_like, optional
        The method's nodes (s) and the controls there (rad/s).
    """
    u = np.asarray(u, dtype=float)
    for i, lab in enumerate(_RATE_LABELS):
        (line,) = ax.plot(t, u[:, i], label=lab)
        if t_nodes is not None:
            ax.plot(t_nodes, np.asarray(u_nodes)[:, i], ".", ms=3, color=line.get_color())
    if np.isfinite(u_max):
        for s in (-1, 1):
            ax.axhline(s * u_max, color="k", ls="--", lw=0.8, label="bound $\\pm u_{max}$" if s > 0 else None)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("joint rate (rad/s)")
    _legend_room(ax, ncol=3)


def posture_animation(scenario, t, x, T, path, frames: int = 40, title: str = "", fps: int = 10):
    """An animated GIF of the posture over the flight, with the centre-of-mass path and the ground.

    Parameters
    ----------
    scenario : hopmodel.Scenario
    t, x, T
        As for :func:`stick_figure_axes` (s, rad, s).
    path : str or Path
        The ``.gif`` file to write.
    frames : int
        Postures shown, evenly spaced in time.
    title : str
        Figure title; the frame's time is appended.
    fps : int
        Frames per second of the animation.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    if from_cache(path):
        return
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    tk = np.linspace(0.0, T, frames)
    chains = posture_chains(scenario, tk, _sample(t, x, tk), T)
    G = hopmodel.com_trajectory(scenario, t, T)
    G_frames = hopmodel.com_trajectory(scenario, tk, T)
    toe = hopmodel.toe_position_from_states(scenario, t, x, T)
    everything = np.concatenate([chains.reshape(-1, 2), G, toe])
    lo, hi = everything.min(axis=0), everything.max(axis=0)
    pad = 0.05 * max(hi - lo)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6.0, 4.2), dpi=90)
        ax.plot(G[:, 0], G[:, 1], "--", color="0.4", lw=1, label="centre of mass")
        ax.plot(toe[:, 0], toe[:, 1], ":", color="tab:red", lw=1, label="toe")
        _ground(ax)
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(min(lo[1], 0.0) - pad, hi[1] + pad)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(loc="upper left")
        (body,) = ax.plot([], [], "-", color="tab:blue", lw=4, solid_capstyle="round")
        (chain,) = ax.plot([], [], "-o", color="tab:blue", ms=3, lw=2)
        (com,) = ax.plot([], [], "o", color="k", ms=4)
        ax.set_title(f"{title}  t = {0.0:.3f} s".strip())  # room for the frames' titles in the layout
        fig.tight_layout()

        def draw(k):
            body.set_data(chains[k, :2, 0], chains[k, :2, 1])
            chain.set_data(chains[k, 1:, 0], chains[k, 1:, 1])
            com.set_data([G_frames[k, 0]], [G_frames[k, 1]])
            ax.set_title(f"{title}  t = {tk[k]:.3f} s".strip())
            return body, chain, com

        FuncAnimation(fig, draw, frames=frames, blit=False).save(str(path), writer=PillowWriter(fps=fps))
        plt.close(fig)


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
    xs = sol.state_at(tt)
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(11, 4.2))
        gs = fig.add_gridspec(2, 2, width_ratios=[1.0, 1.3])
        ax_x = fig.add_subplot(gs[0, 0])
        ax_u = fig.add_subplot(gs[1, 0], sharex=ax_x)
        ax_s = fig.add_subplot(gs[:, 1])
        joint_angle_axes(ax_x, tt, xs, sol.t, sol.x)
        ax_x.set_xlabel("")
        joint_rate_axes(ax_u, tt, sol.control_at(tt), scenario.u_max, sol.t, sol.u)
        stick_figure_axes(ax_s, scenario, tt, xs, T)
        state = (
            "verified"
            if sol.verified
            else ("converged, NOT verified" if sol.success else f"NOT converged ({sol.status})")
        )
        fig.suptitle(title or f"{sol.method}: J = {sol.cost:.4g} rad$^2$/s, T = {T:.3g} s, {state}")
        fig.tight_layout()
        fig.savefig(path)
        plt.close(fig)
