"""Meshes of the direct transcriptions, and the refinement step that makes the next mesh from a solve.

A :class:`Mesh` splits the normalised horizon ``[0, 1]`` into segments at
``breaks`` and gives each segment a number of ``nodes``: collocation points for the
pseudospectral family, equal intervals for trapezoid and Hermite-Simpson.

:func:`refine` is the refinement step behind ``mesh="adaptive"`` (driven by
:meth:`methods.direct.DirectMethod.solve`):

1. **Error estimate** (:func:`segment_errors`). Each segment is re-integrated from
   the solution's state at its first point with the applied control (the control
   interpolant clipped to its bounds) by verification's re-integrator
   (:func:`methods.reintegrate.reintegrate`: CVODES, or scipy's DOP853), and compared
   with the solution's state interpolant on a dense grid:
   ``e_k = max |x_reint - x| / (1 + max |x|)`` over the segment's points and states.
   This is the estimate of Patterson, Hager & Rao [1] with the integration done by
   an adaptive integrator instead of a higher-degree quadrature, so it serves every
   method family and sees what clipping an overshooting control costs.
2. **Switch placement** (:func:`methods.switches.switch_times`, :func:`place_switches`).
   Where a control enters or leaves a bound, a polynomial segment spanning the kink
   converges only algebraically; with a break at the switch each side is smooth.
   Switches are located between the nodes where a control's activity changes, and a
   break is put there (or the nearest break moved there), at every iteration, since
   the switch moves as the mesh improves.
3. **Degree or split** (ph rule of [1]). A segment with ``e_k > tol`` needs about
   ``P = ceil(log(e_k / tol) / log(N_k))`` more points. Pseudospectral: if
   ``N_k + P <= max_nodes`` the degree rises (p), else the segment is split into
   ``max(ceil((N_k + P) / min_nodes), 2)`` equal parts of ``min_nodes`` points (h).
   Local collocation (order ``r``): ``e_k`` is divided by the segment's width (a
   fraction of the final time), so that the errors of many short intervals add up to
   at most ``tol``, and the segment's intervals grow by the factor
   ``(e_k / tol)^(1 / r)``, at most fourfold.

References
----------
.. [1] M. A. Patterson, W. W. Hager, A. V. Rao, "A ph mesh refinement method for
   optimal control", Optimal Control Applications and Methods 36(4), 398-421, 2015.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import TYPE_CHECKING, Callable, Iterable, Sequence

import numpy as np

from .reintegrate import ReintegrationError, reintegrate

if TYPE_CHECKING:
    from typing import Any

    from .solution import Solution

__all__ = ["Mesh", "segment_errors", "switch_residual", "place_switches", "refine"]


#: Relative and absolute tolerance of the per-segment re-integration.
ESTIMATE_TOL = 1e-11

#: A refined segment aims at mesh_tol / REFINE_MARGIN: the error model behind the
#: ph and h rules is only asymptotic, and aiming at the tolerance itself left most
#: segments just above it, one more solve (and NLP build) each time; a sweep's
#: neighbour starting from this mesh then usually meets the tolerance at once.
REFINE_MARGIN = 10.0


@dataclasses.dataclass(frozen=True)
class Mesh:
    """Segment breaks on ``[0, 1]`` and the number of nodes of each segment.

    Attributes
    ----------
    breaks : tuple of float
        Strictly increasing, from 0.0 to 1.0 (fractions of the final time).
    nodes : tuple of int
        One count per segment: collocation points (pseudospectral) or intervals
        (local collocation).
    """

    breaks: tuple
    nodes: tuple
    #: One entry per interior break: None for a hard knot (a fixed time), or the
    #: bracket ``(lo, hi)`` (fractions of the final time) within which the NLP places a
    #: free knot, with ``breaks`` holding its estimate. Empty: every knot is hard.
    knots: tuple = ()
    #: Empty, or one entry per segment with one value per control: +1 (-1) fixes the
    #: control to its upper (lower) bound on that segment, 0 leaves it free (an arc
    #: known to be saturated, :func:`methods.switches.saturated_arcs`).
    bound_arcs: tuple = ()
    #: The same for the states: +1 (-1) holds a state on its upper (lower) bound over
    #: the segment (a state-constrained arc, :func:`methods.switches.state_arcs`).
    state_arcs: tuple = ()

    def __post_init__(self):
        if self.state_arcs and len(self.state_arcs) != len(self.nodes):
            raise ValueError(f"option `state_arcs` has {len(self.state_arcs)} entries for {len(self.nodes)} segments")
        if not any(any(r) for r in self.state_arcs):
            object.__setattr__(self, "state_arcs", ())
        if self.bound_arcs and len(self.bound_arcs) != len(self.nodes):
            raise ValueError(f"option `bound_arcs` has {len(self.bound_arcs)} entries for {len(self.nodes)} segments")
        if not any(any(r) for r in self.bound_arcs):
            object.__setattr__(self, "bound_arcs", ())
        if self.knots and len(self.knots) != len(self.breaks) - 2:
            raise ValueError(f"option `knots` has {len(self.knots)} entries for {len(self.breaks) - 2} interior breaks")
        if not any(k is not None for k in self.knots):
            object.__setattr__(self, "knots", ())
        for j, k in enumerate(self.knots):
            if k is not None and not (self.breaks[j] <= k[0] <= self.breaks[j + 1] <= k[1] <= self.breaks[j + 2]):
                raise ValueError(
                    f"option `knots`: the bracket {list(k)} of break {j + 1} must hold its estimate "
                    f"{self.breaks[j + 1]} and lie within its neighbours"
                )

    @property
    def free(self) -> list[int]:
        """Indices into ``breaks`` of the free knots."""
        return [j + 1 for j, k in enumerate(self.knots) if k is not None]

    def with_free_knots(self, which: Iterable[int] | None = None) -> "Mesh":
        """This mesh with the interior breaks ``which`` (indices into ``breaks``; None:
        all) free, each bracketed by the midpoints to its neighbours."""
        b = self.breaks
        which = range(1, len(b) - 1) if which is None else which
        knots = list(self.knots) if self.knots else [None] * (len(b) - 2)
        for j in which:
            knots[j - 1] = (0.5 * (b[j - 1] + b[j]), 0.5 * (b[j] + b[j + 1]))
        return Mesh(self.breaks, self.nodes, tuple(knots), self.bound_arcs, self.state_arcs)

    @property
    def segments(self) -> int:
        return len(self.nodes)

    @property
    def total_nodes(self) -> int:
        return int(sum(self.nodes))

    @property
    def widths(self) -> np.ndarray:
        return np.diff(self.breaks)

    @classmethod
    def from_options(cls, nodes: int | Sequence[int], segments: int | Sequence[float], min_nodes: int) -> "Mesh":
        """The mesh that options ``nodes`` and ``segments`` describe.

        Parameters
        ----------
        nodes : int or sequence of int
            Nodes of every segment, or one count per segment.
        segments : int or sequence of float
            A number of equal segments, or the breaks in ``[0, 1]`` (from 0 to 1,
            strictly increasing).
        min_nodes : int
            The smallest admissible count.

        Raises
        ------
        ValueError
            Naming the option: counts below ``min_nodes``, breaks that do not run
            from 0 to 1 or do not increase, or a list of counts whose length is not
            the number of segments.
        """
        if isinstance(segments, numbers.Integral) and not isinstance(segments, bool):
            breaks = np.linspace(0.0, 1.0, int(segments) + 1)
            if not isinstance(nodes, numbers.Integral) and segments == 1:
                breaks = np.linspace(0.0, 1.0, len(nodes) + 1)  # segments left at its default
        else:
            breaks = np.asarray(segments, dtype=float)
        if (
            breaks.ndim != 1
            or breaks.size < 2
            or not np.all(np.isfinite(breaks))
            or breaks[0] != 0.0
            or breaks[-1] != 1.0
            or np.any(np.diff(breaks) <= 0)
        ):
            raise ValueError(
                "option `segments` must be an integer >= 1 or breakpoints in [0, 1] "
                f"from 0 to 1, strictly increasing; got {segments!r}"
            )
        K = breaks.size - 1
        counts = [nodes] * K if isinstance(nodes, numbers.Integral) else list(nodes)
        if len(counts) != K:
            raise ValueError(f"option `nodes` has {len(counts)} entries for {K} segments")
        for n in counts:
            if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < min_nodes:
                raise ValueError(f"option `nodes` must be integers >= {min_nodes}, got {nodes!r}")
        return cls(tuple(float(b) for b in breaks), tuple(int(n) for n in counts))

    def interval_grid(self) -> np.ndarray:
        """The grid of a local scheme: each segment cut into ``nodes`` equal intervals
        (fractions of the final time, from 0 to 1)."""
        pieces = [np.linspace(a, b, n + 1)[:-1] for a, b, n in zip(self.breaks[:-1], self.breaks[1:], self.nodes)]
        return np.concatenate(pieces + [[1.0]])

    def as_dict(self) -> dict:
        d = {"breaks": list(self.breaks), "nodes": list(self.nodes)}
        if self.knots:
            d["knots"] = [None if k is None else list(k) for k in self.knots]
        if self.bound_arcs:
            d["bound_arcs"] = [list(r) for r in self.bound_arcs]
        if self.state_arcs:
            d["state_arcs"] = [list(r) for r in self.state_arcs]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Mesh":
        """The inverse of :meth:`as_dict`."""
        knots = tuple(None if k is None else tuple(k) for k in d.get("knots") or ())
        return cls(
            tuple(d["breaks"]),
            tuple(d["nodes"]),
            knots,
            tuple(tuple(r) for r in d.get("bound_arcs") or ()),
            tuple(tuple(r) for r in d.get("state_arcs") or ()),
        )


def count_or_list(minimum: int) -> Callable[[object], bool]:
    """An Option check: an integer >= ``minimum``, or a non-empty list of numbers
    (checked in full by :meth:`Mesh.from_options`)."""

    def check(v: Any) -> bool:
        if isinstance(v, (list, tuple)):
            return len(v) > 0 and all(isinstance(e, numbers.Real) and not isinstance(e, bool) for e in v)
        return v >= minimum

    return check


def segment_errors(sol: Solution, mesh: Mesh, integrator: str = "cvodes") -> np.ndarray:
    """Relative state error of each segment of ``mesh`` (step 1 of the module notes).

    Parameters
    ----------
    sol : Solution
        Solved on ``mesh``.
    mesh : Mesh
    integrator : {"cvodes", "scipy"}
        The re-integrator (:func:`methods.reintegrate.reintegrate`).

    Returns
    -------
    ndarray, shape (mesh.segments,)
        ``e_k``, dimensionless; ``inf`` where the re-integration failed.
    """
    t0 = sol.t_initial  # a phase of a multi-phase problem spans [t0, t_final]
    tf = sol.t_final - t0
    inner = np.asarray(sol.breakpoints if sol.breakpoints is not None else [], dtype=float)
    errors = np.empty(mesh.segments)
    for k, (a, b) in enumerate(zip(t0 + np.asarray(mesh.breaks[:-1]) * tf, t0 + np.asarray(mesh.breaks[1:]) * tf)):
        # The method's own breakpoints inside the segment (a local method's intervals),
        # where its control may have a kink: the integrator restarts there.
        cuts = np.unique(np.concatenate([[a, b], inner[(inner > a) & (inner < b)]]))
        pieces = [(c0, c1, np.linspace(c0, c1, 12)) for c0, c1 in zip(cuts[:-1], cuts[1:])]
        try:
            ts, zs, _ = reintegrate(sol, sol.state_at(a), pieces, integrator, ESTIMATE_TOL, with_cost=False)
        except ReintegrationError:
            errors[k] = math.inf
            continue
        x_re = np.vstack(zs)
        x_own = sol.state_at(np.concatenate(ts))
        errors[k] = float(np.max(np.abs(x_re - x_own))) / (1.0 + float(np.max(np.abs(x_own))))
    return errors


def switch_residual(mesh: Mesh, switches: Sequence[float], t_final: float) -> float:
    """How far the breaks are from the switches a solve on ``mesh`` found: the largest
    distance (fraction of the final time) from a switch to the break serving it (the
    nearest, within a quarter of its segments); infinite when a switch has none."""
    breaks = np.asarray(mesh.breaks)
    worst = 0.0
    for ts in switches:
        s = ts / t_final
        j = int(np.argmin(np.abs(breaks - s)))
        room = min(breaks[j] - breaks[j - 1], breaks[j + 1] - breaks[j]) if 0 < j < breaks.size - 1 else 0.0
        d = abs(breaks[j] - s)
        worst = max(worst, d if d <= 0.25 * room else math.inf)
    return worst


def place_switches(
    mesh: Mesh, switches: Sequence[float], t_final: float, default_nodes: int | None, min_width: float = 1e-6
) -> Mesh:
    """``mesh`` with a break at every switch (s).

    The nearest break moves to the switch when it lies within a quarter of its
    neighbouring segments and no earlier switch took it (two close switches are two
    breaks); otherwise the segment containing the switch splits there,
    each part with ``default_nodes`` (None: the segment's own count). Breaks closer
    than ``min_width`` (a fraction of the final time) to a switch stay as they are.
    """
    breaks = list(mesh.breaks)
    nodes = list(mesh.nodes)
    moved = set()  # breaks already put at a switch: another switch nearby splits instead
    for ts in switches:
        s = ts / t_final
        if not min_width < s < 1.0 - min_width:
            continue
        j = int(np.argmin([abs(b - s) for b in breaks]))
        if 0 < j < len(breaks) - 1 and breaks[j] not in moved:
            room = min(breaks[j] - breaks[j - 1], breaks[j + 1] - breaks[j])
            if abs(breaks[j] - s) <= 0.25 * room:
                if s - breaks[j - 1] > min_width and breaks[j + 1] - s > min_width:
                    breaks[j] = s
                    moved.add(s)
                continue
        if abs(breaks[j] - s) <= min_width:
            continue
        k = int(np.searchsorted(breaks, s) - 1)
        breaks.insert(k + 1, s)
        nodes.insert(k + 1, nodes[k] if default_nodes is None else default_nodes)
        moved.add(s)
    return Mesh(tuple(breaks), tuple(nodes))


def refine(
    mesh: Mesh, errors: Sequence[float] | np.ndarray, tol: float, *, min_nodes: int, max_nodes: int, order: int | None
) -> Mesh:
    """The next mesh from the segment errors (step 3 of the module notes).

    Parameters
    ----------
    mesh : Mesh
    errors : array_like
        ``e_k`` per segment (:func:`segment_errors`).
    tol : float
        The target ``mesh_tol``.
    min_nodes, max_nodes : int
        Pseudospectral degree range per segment (``mesh_min_nodes``, ``mesh_max_nodes``).
    order : int or None
        None for the pseudospectral (ph) rule; the local scheme's order (2
        trapezoid, 3 Hermite-Simpson) for the h rule.
    """
    breaks, nodes = [mesh.breaks[0]], []
    for k, (n, e) in enumerate(zip(mesh.nodes, errors)):
        a, b = mesh.breaks[k], mesh.breaks[k + 1]
        if e <= tol:
            nodes.append(n)
            breaks.append(b)
            continue
        ratio = REFINE_MARGIN * e / tol if math.isfinite(e) else 1e6
        if order is not None:
            # The error per unit time of an order-r scheme falls like h^r.
            nodes.append(min(4 * n, max(n + 1, math.ceil(n * ratio ** (1.0 / order)))))
            breaks.append(b)
            continue
        P = max(1, math.ceil(math.log(ratio) / math.log(max(n, 2))))
        if n + P <= max_nodes:
            nodes.append(n + P)
            breaks.append(b)
        else:
            parts = max(math.ceil((n + P) / min_nodes), 2)
            for i in range(1, parts + 1):
                nodes.append(min_nodes)
                breaks.append(b if i == parts else a + (b - a) * i / parts)
    return Mesh(tuple(breaks), tuple(nodes))
