"""Plots of any :class:`~methods.solution.Solution`: states, controls and costates against t.

Figures are made with :class:`matplotlib.figure.Figure` directly, not pyplot: no
window, no global figure list, so it works the same in a script, a notebook (which
shows a returned Figure) and on a machine with no display.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

if TYPE_CHECKING:
    from collections.abc import Sequence

    from .solution import Solution

__all__ = ["KINDS", "plot_solution"]

#: The rows :func:`plot_solution` can draw, and their axis labels.
KINDS = {"x": "states", "u": "controls", "costate": "costates"}
#: Evenly spaced times of the dense curves (the nodes are added to them).
DENSE_POINTS = 401


def plot_solution(
    sol: Solution,
    ax: Axes | Sequence[Axes] | None = None,
    which: str | Sequence[str] = ("x", "u", "costate"),
    explicit: bool = True,
) -> Figure:
    """Plot a solution against t (s): one row of axes per kind in ``which``.

    A state or control whose unit (``OCP.state_units``, ``control_units``) is rad or
    rad/s is drawn in deg or deg/s, as the reports show the hopper; the axis names the
    unit where the row's components share one. Each state and control is a curve of
    :meth:`~methods.solution.Solution.state_at`
    or :meth:`~methods.solution.Solution.control_at` on a dense grid, labelled with
    its name in the OCP, with the method's nodes marked in the same colour and its
    finite bounds (``x_bounds``, ``u_bounds``) as dashed lines. The costate, known at
    the nodes only, is drawn through them (labels ``lambda_<state name>``).

    Parameters
    ----------
    sol : Solution
    ax : matplotlib Axes or sequence of Axes, optional
        Where to draw: one Axes per kind (a single Axes for one kind). Default: a new
        Figure.
    which : str or sequence of str
        Kinds among ``"x"`` (states), ``"u"`` (controls) and ``"costate"``, one row
        each, in this order.
    explicit : bool
        Whether the caller chose ``which``. When it did not, a costate row is left
        out for a method that yields no costate, and a control row for an OCP
        without controls; when it did, asking for them is an error.

    Returns
    -------
    matplotlib.figure.Figure
        The new Figure, or the one ``ax`` belongs to.

    Raises
    ------
    ValueError
        An unknown or repeated kind in ``which`` (naming the valid ones), a costate
        asked for of a method without one, controls of an OCP without any, or an
        ``ax`` that does not hold one Axes per kind.
    """
    kinds = (which,) if isinstance(which, str) else tuple(which)
    unknown = [k for k in kinds if k not in KINDS]
    if unknown or not kinds or len(set(kinds)) != len(kinds):
        raise ValueError(f"`which` must name distinct kinds among {list(KINDS)}, got {list(kinds)}")
    missing = {"costate": sol.costate is None, "u": len(sol.control_names) == 0, "x": False}
    if explicit:
        if "costate" in kinds and missing["costate"]:
            raise ValueError(f"`which` asks for the costate, but method {sol.method!r} yields no costate estimate")
        if "u" in kinds and missing["u"]:
            raise ValueError("`which` asks for the controls, but the OCP has none")
    kinds = tuple(k for k in kinds if not missing[k])

    if ax is None:
        fig = Figure(figsize=(7.0, 2.3 * len(kinds) + 0.4), layout="constrained")
        axes = list(fig.subplots(len(kinds), 1, sharex=True, squeeze=False)[:, 0])
    else:
        axes = [ax] if isinstance(ax, Axes) else list(np.ravel(np.asarray(ax, dtype=object)))
        if len(axes) != len(kinds) or not all(isinstance(a, Axes) for a in axes):
            raise ValueError(
                f"`ax` must hold {len(kinds)} matplotlib Axes, one for each of {list(kinds)}; got {len(axes)} item(s)"
            )
        fig = axes[0].figure

    td = np.unique(np.concatenate([np.linspace(0.0, sol.t_final, DENSE_POINTS), sol.t]))
    info = sol.problem
    for a, kind in zip(axes, kinds):
        label = KINDS[kind]
        if kind == "x":
            scale, unit = _display(getattr(info, "state_units", None), len(sol.state_names))
            _curves(
                a, sol.state_names, td, sol.state_at(td) * scale, sol.t, sol.x * scale, _scaled(info.x_bounds, scale)
            )
        elif kind == "u":
            scale, unit = _display(getattr(info, "control_units", None), len(sol.control_names))
            _curves(
                a,
                sol.control_names,
                td,
                sol.control_at(td) * scale,
                sol.t,
                np.asarray(sol.u, dtype=float).reshape(len(sol.t), -1) * scale,
                _scaled(info.u_bounds, scale),
            )
        else:
            unit = None
            for name, lam in zip(sol.state_names, sol.costate.T):
                a.plot(sol.t, lam, "o-", ms=3, lw=1.0, label=f"lambda_{name}")
        a.set_ylabel(label if unit is None else f"{label} ({unit})")
        a.grid(True, alpha=0.3)
        a.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("t (s)")
    verdict = "verified" if sol.verified else ("converged, not verified" if sol.success else "not converged")
    axes[0].set_title(f"{sol.method}: J = {sol.cost:.6g}, {verdict}", fontsize="medium")
    return fig


#: Units shown in other units on plots: SI unit -> (factor, shown unit).
DISPLAY_UNITS = {"rad": (180.0 / np.pi, "deg"), "rad/s": (180.0 / np.pi, "deg/s")}


def _display(units, n):
    """The factor of each column (array of ``n``) and the axis's unit (None unless all
    columns share one): an angle in rad is shown in deg, a rate in rad/s in deg/s."""
    if not units:
        return np.ones(n), None
    shown = [DISPLAY_UNITS.get(u, (1.0, u)) for u in units]
    names = {u for _, u in shown}
    return np.array([f for f, _ in shown]), (names.pop() if len(names) == 1 else None)


def _scaled(bounds, scale):
    lo, hi = bounds
    return tuple(np.asarray(side, dtype=float) * scale for side in (lo, hi))


def _curves(ax: Axes, names, td, dense, t_nodes, nodes, bounds) -> None:
    """One labelled dense curve per column, its nodes marked, its finite bounds dashed.

    Node markers and bounds carry labels starting with ``_`` (matplotlib keeps them
    out of the legend), naming the column they belong to."""
    lo, hi = bounds
    for i, name in enumerate(names):
        (line,) = ax.plot(td, dense[:, i], lw=1.4, label=name)
        colour = line.get_color()
        ax.plot(t_nodes, nodes[:, i], "o", ms=3, color=colour, label=f"_nodes {name}")
        for side, b in (("lower", lo[i]), ("upper", hi[i])):
            if np.isfinite(b):
                ax.axhline(b, ls="--", lw=0.9, color=colour, label=f"_{side} bound {name}")
