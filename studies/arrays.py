"""The arrays a case stores: written from its solution, read back as a neighbour's warm start.

Beside its record's row, a case keeps its trajectory: the solution's nodes, a dense
sample for reports (with the toe's height) and the Solution itself
(:meth:`methods.Solution.as_arrays`, under :data:`SOLUTION_PREFIX`). A chain's case
can start from a stored neighbour's arrays (:class:`StoredStart`).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from methods import Solution

__all__ = ["StoredStart", "DENSE_POINTS", "SOLUTION_PREFIX"]

#: Points of the dense trajectory sample kept for reports.
DENSE_POINTS = 201
#: Prefix of the stored case's Solution (:meth:`methods.Solution.as_arrays`) among its
#: trajectory arrays (after ``min_``/``max_`` for a flight-time window).
SOLUTION_PREFIX = "solution_"


@dataclasses.dataclass(frozen=True)
class StoredStart:
    """A chain's warm start from a stored case: plain arrays, so that it pickles to a
    pool worker or a Dask worker, and becomes a guess only there (:meth:`guess`).

    Attributes
    ----------
    arrays : dict of str to numpy.ndarray
        The stored case's Solution (:meth:`methods.Solution.as_arrays`: nodes, mesh,
        resampled interpolants) when its record has one, else its dense samples
        ``t_dense`` (s), ``x_dense``, ``u_dense`` (records of older versions).
    """

    arrays: dict

    @classmethod
    def of(cls, traj: dict | None) -> "StoredStart | None":
        """The start kept in a case's stored arrays (:meth:`Store.trajectory`), or None."""
        if not traj:
            return None
        sol = {k[len(SOLUTION_PREFIX) :]: v for k, v in traj.items() if k.startswith(SOLUTION_PREFIX)}
        if sol:
            return cls(sol)
        if "t_dense" in traj:
            return cls({k: traj[k] for k in ("t_dense", "x_dense", "u_dense")})
        return None

    def guess(self) -> Solution | dict:
        """A :class:`methods.Solution` (ocp None) or, from dense samples, a dict
        ``{"x": x(t), "u": u(t), "T": horizon}`` for :func:`_as_guess`."""
        if "t_dense" not in self.arrays:
            from methods import Solution

            return Solution.from_arrays(self.arrays)
        t = self.arrays["t_dense"]

        def make(values):  # on [0, T]; np.interp holds the end values outside it
            return lambda tq: np.column_stack(
                [np.interp(np.asarray(tq, dtype=float), t, values[:, i]) for i in range(values.shape[1])]
            )

        return {"x": make(self.arrays["x_dense"]), "u": make(self.arrays["u_dense"]), "T": float(t[-1])}


def _as_guess(prev, ocp):
    """Turn the previous case's result (a Solution, or a :class:`StoredStart`) into a
    ``guess`` for ``ocp``."""
    if prev is None:
        return None
    if isinstance(prev, StoredStart):
        prev = prev.guess()
    if isinstance(prev, dict):  # from stored dense samples
        from methods.guess import rescale_time

        T_new = ocp.t_final if ocp.t_final is not None else prev["T"]
        return {
            "x": rescale_time(prev["x"], prev["T"], T_new),
            "u": rescale_time(prev["u"], prev["T"], T_new),
            **({"t_final": prev["T"]} if ocp.t_final is None else {}),
        }
    return prev


def _toe(sc, t, x, T):
    import hopmodel

    return hopmodel.toe_height_from_states(sc, t, x, T)


def _trajectory(sc, sol) -> dict:
    td = np.linspace(0.0, sol.t_final, DENSE_POINTS)
    xd = sol.state_at(td)
    out = {
        "t": sol.t,
        "x": sol.x,
        "u": sol.u,
        "t_dense": td,
        "x_dense": xd,
        "u_dense": sol.control_at(td),
        "toe_dense": _toe(sc, td, xd, sol.t_final),
    }
    if sol.costate is not None:
        out["costate"] = sol.costate
    return {**out, **_solution_arrays(sol)}


def _solution_arrays(sol) -> dict:
    return {SOLUTION_PREFIX + k: v for k, v in sol.as_arrays().items()}
