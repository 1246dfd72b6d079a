"""The tools a peers run can solve and the settings they share: tolerance, repeats, iteration caps, columns.

The SLSQP cap (:data:`SLSQP_MAXITER`) is set per run: :mod:`.cli` lowers it to
:data:`QUICK_SLSQP_MAXITER` in a ``--quick`` worker, so the adapters read it from
this module when they run.
"""

from __future__ import annotations

HOPSTUDY_METHODS = ("lgl", "lgr", "lg", "cgl", "trapezoid", "hermite-simpson", "multiple-shooting")
#: Pseudospectral methods also on K equal segments of intervals / K nodes each
#: (``hopstudy:lgl/2``): the same number of nodes, a sparser KKT system.
HOPSTUDY_SEGMENTED = ("lgl/2", "lgr/2", "lgl/4", "lgr/4")
#: hopstudy's own mesh refinement (``mesh="adaptive"``) to ``ADAPTIVE_MESH_TOL``,
#: from the method's default mesh; ``/adaptive@1e-6`` to that ``mesh_tol`` instead
#: (a cheaper refinement, for the time-to-accuracy rows' 1e-6 target).
HOPSTUDY_ADAPTIVE = ("lgr/adaptive", "lgl/adaptive", "lgr/adaptive@1e-6", "lgl/adaptive@1e-6")
ADAPTIVE_MESH_TOL = 1e-8
#: YAPSS's three schemes and MPOPT's two that run, on 1, 2 and 4 equal segments
#: (``yapss:LGR/2``: 2 segments of intervals / 2 collocation points).
SEGMENTS = ("", "/2", "/4")
TOOLS = tuple(f"hopstudy:{m}" for m in HOPSTUDY_METHODS + HOPSTUDY_SEGMENTED + HOPSTUDY_ADAPTIVE) + (
    "rockit:MultipleShooting",
    "rockit:DirectCollocation",
    "pycollo:Radau",
    "dymos:GaussLobatto",
    "dymos:Radau",
    "python-control:collocation",
    *(f"yapss:{s}{k}" for s in ("LG", "LGR", "LGL") for k in SEGMENTS),
    *(f"mpopt:{s}{k}" for s in ("LGR", "LGL") for k in SEGMENTS),
    "mpopt:LG",
    "mpopt:ph-adaptive",
)
#: Repeats are capped for the slow SLSQP-based tools (minutes each otherwise) and
#: for the mesh refinements (a whole loop is one repeat).
MAX_REPEATS = {
    "dymos": 1,
    "python-control": 1,
    "mpopt:ph-adaptive": 1,
    **{f"hopstudy:{m}": 1 for m in HOPSTUDY_ADAPTIVE},
}
#: In --quick mode the SLSQP-based tools stop after this many iterations (CI only
#: shows that the adapters and the verification still run).
QUICK_SLSQP_MAXITER = 15
SLSQP_MAXITER = 3000
TOL = 1e-10
COLUMNS = [
    "scenario",
    "tool",
    "intervals",
    "nodes",
    "build_s",
    "solve_s",
    "solve_min_s",
    "solve_max_s",
    "repeats",
    "solver_s",
    "verify_s",
    "call_s",
    "ratio",
    "iterations",
    "cost",
    "cost_vs_reference",
    "cost_reintegrated",
    "cost_error",
    "terminal_error",
    "boundary_error",
    "verified",
    "success",
    "status",
    "note",
]
#: The reference optimum of each scenario: hopstudy's indirect method (the exact
#: multi-arc boundary-value problem, switching times as unknowns).
REFERENCE_METHOD = "indirect"


def _scheme_and_segments(kind):
    """``"LGR/2"`` -> ``("LGR", 2)``; no ``/K`` is one segment."""
    scheme, _, k = kind.partition("/")
    return scheme, int(k) if k else 1
