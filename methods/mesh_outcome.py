"""The adaptive mesh loop's record: how it ended, its message, and one row per solve.

:class:`MeshOutcome` is ``stats["mesh_outcome"]``, :func:`mesh_message` writes
``stats["mesh_status"]``, and each row of ``stats["mesh_history"]`` is a
:class:`MeshStep` (the loops: :func:`methods.refinement.refine_adaptively` and the
multi-phase one in :mod:`methods.phase_solve`).
"""

from __future__ import annotations

import dataclasses
import enum
import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .mesh import Mesh
    from .refinement import Estimate

__all__ = ["MeshOutcome", "MESSAGES", "MeshStep", "mesh_message"]


class MeshOutcome(enum.Enum):
    """How an adaptive mesh loop ended."""

    CONVERGED = "converged"
    UNVERIFIED_AT_LIMIT = "converged-unverified"
    NLP_FAILED = "nlp-failed"
    ITERATION_LIMIT = "iteration-limit"
    STALLED = "stalled"
    NODE_LIMIT = "node-limit"


#: One message per outcome (``str.format`` fields from the last :class:`MeshStep` and
#: the loop's target); ``stats["mesh_status"]`` is the formatted message.
MESSAGES = {
    MeshOutcome.CONVERGED: "converged: max error estimate {max_error:.2e} <= mesh_tol {mesh_tol:.0e}{tightened}, "
    "switch residual {switch_residual:.1e}, verified, at iteration {iteration}",
    MeshOutcome.UNVERIFIED_AT_LIMIT: "not verified: the mesh meets mesh_tol {mesh_tol:.0e}{tightened} (max error "
    "estimate {max_error:.2e}) but its solution failed verification, and "
    "max_mesh_iterations is spent, at iteration {iteration}",
    MeshOutcome.NLP_FAILED: "stopped: the NLP failed on mesh iteration {iteration} ({status})",
    MeshOutcome.ITERATION_LIMIT: "not converged after {iteration} refinements (max_mesh_iterations): max error "
    "estimate {max_error:.2e} (mesh_tol {mesh_tol:.0e}{tightened}), switch residual "
    "{switch_residual:.1e}",
    MeshOutcome.STALLED: "stalled at iteration {iteration}: the refinement returns the same mesh; max error "
    "estimate {max_error:.2e} (mesh_tol {mesh_tol:.0e}), switch residual {switch_residual:.1e}",
    MeshOutcome.NODE_LIMIT: "stopped at iteration {iteration}: the next mesh has {next_nodes} nodes, more than "
    "mesh_max_total_nodes {node_limit}; max error estimate {max_error:.2e} (mesh_tol "
    "{mesh_tol:.0e}{tightened}), switch residual {switch_residual:.1e}",
}


@dataclasses.dataclass
class MeshStep:
    """One solve of the adaptive loop: a row of ``stats["mesh_history"]``.

    Attributes
    ----------
    iteration : int
        0 for the first solve.
    mesh : dict
        The mesh solved (:meth:`Mesh.as_dict`; free knots at their brackets' estimates).
    segments, total_nodes : int
    max_error : float
        Largest segment error estimate (dimensionless; NaN when the NLP failed).
    errors : list of float
        Per segment.
    success : bool
        The NLP converged.
    ipopt_iterations : int or None
    time_s : float
        Wall time of the solve and its estimate, s.
    switch_residual : float or None
        Distance (fraction of t_f) from the worst-served switch to its knot: 0 when every
        switch lies inside a free knot's bracket, which the NLP then places exactly.
    knots : list of float
        Where the NLP put the free knots (fractions of t_f).
    switches : list of float
        The switch times (s) the solve shows, from its start (a phase's, in a
        multi-phase problem).
    cost_error : float or None
        The relative cost error estimate (:attr:`methods.refinement.Estimate.cost_error`;
        None where it is not estimated).
    verified : bool or None
        Set when the mesh met its tolerances and its solution was verified.
    verification : str or None
        That verification's message.
    """

    iteration: int
    mesh: dict
    segments: int
    total_nodes: int
    max_error: float
    errors: list
    success: bool
    ipopt_iterations: int | None
    time_s: float
    switch_residual: float | None = None
    knots: list = dataclasses.field(default_factory=list)
    switches: list = dataclasses.field(default_factory=list)
    cost_error: float | None = None
    verified: bool | None = None
    verification: str | None = None

    def as_dict(self) -> dict:
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}

    @classmethod
    def of(
        cls,
        iteration: int,
        mesh: Mesh,
        est: Estimate | None,
        success: bool,
        ipopt_iterations: int | None,
        time_s: float,
        knots: list,
    ) -> MeshStep:
        """The row of one solve on ``mesh`` with its estimate (None when the NLP failed)."""
        return cls(
            iteration,
            mesh.as_dict(),
            mesh.segments,
            mesh.total_nodes,
            est.worst if est else math.nan,
            [float(e) for e in est.errors] if est else [],
            bool(success),
            ipopt_iterations,
            time_s,
            est.residual if est else None,
            [float(v) for v in knots],
            est.switches if est else [],
            est.cost_error if est else None,
        )


def mesh_message(
    outcome: MeshOutcome,
    step: MeshStep,
    *,
    tol: float,
    target: float,
    why: str,
    status: str,
    next_nodes: int | None,
    node_limit: int | None,
) -> str:
    """``stats["mesh_status"]``: the outcome's message (:data:`MESSAGES`) formatted from the
    last :class:`MeshStep`, the option ``mesh_tol`` and the target the loop ended at (with
    ``why`` it was tightened, when it was)."""
    tightened = f" (tightened to {target:.0e}: {why})" if target < tol else ""
    return MESSAGES[outcome].format(
        **{**dataclasses.asdict(step), "switch_residual": step.switch_residual or 0.0},
        mesh_tol=tol,
        tightened=tightened,
        status=status,
        next_nodes=next_nodes,
        node_limit=node_limit,
    )
