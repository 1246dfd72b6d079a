"""Options: the declarations every method's options are checked against.

A method declares its options as data (:class:`Option`: default, type, the check its
value must pass), and :class:`methods.base.Method` validates the given values against
them in ``__init__``. Here are the options every method has (:data:`COMMON_OPTIONS`) and
those of a method with a mesh of segments (:func:`mesh_options`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable

import numpy as np

from .mesh import count_or_list
from .solution import INTEGRATORS

__all__ = ["Option"]


@dataclasses.dataclass(frozen=True)
class Option:
    """A method option: default, type and the check its value must pass.

    Attributes
    ----------
    default : object
        Value when the option is not given.
    kind : type or tuple of types
        Accepted types (ints are accepted for floats).
    check : callable or None
        ``check(value) -> bool``; False raises ``ValueError``.
    requirement : str
        What ``check`` demands, for the error message ("an integer >= 2").
    doc : str
        One line for ``--help`` and the docs.
    """

    default: Any
    kind: Any
    check: Callable | None = None
    requirement: str = ""
    doc: str = ""

    def validate(self, name: str, value):
        kinds = self.kind if isinstance(self.kind, tuple) else (self.kind,)
        if float in kinds and isinstance(value, (int, np.integer)) and not isinstance(value, bool):
            value = float(value)
        if int in kinds and isinstance(value, np.integer):
            value = int(value)
        if (isinstance(value, bool) and bool not in kinds) or not isinstance(value, kinds):
            raise ValueError(f"option `{name}` must be {self.requirement or kinds}, got {value!r}")
        if isinstance(value, float) and math.isnan(value):
            raise ValueError(f"option `{name}` must be {self.requirement or 'a number'}, got nan")
        if self.check is not None and not self.check(value):
            raise ValueError(f"option `{name}` must be {self.requirement}, got {value!r}")
        return value


COMMON_OPTIONS = {
    "tol": Option(1e-8, float, lambda v: 0 < v < 1, "a number in (0, 1)", "solver tolerance (IPOPT `tol`)"),
    "max_iter": Option(3000, int, lambda v: v >= 1, "an integer >= 1", "iteration limit"),
    "verify_tol": Option(
        1e-6,
        float,
        lambda v: v > 0,
        "a positive number",
        "verification tolerance: terminal and boundary error (state units), "
        "relative cost error, invariant drift, path violation",
    ),
    "deviation_tol": Option(
        1e-4,
        float,
        lambda v: v > 0,
        "a positive number",
        "verification tolerance of the largest state deviation between nodes (state units)",
    ),
    "verify": Option(True, bool, None, "True or False", "re-integrate and check the solution"),
    "verify_integrator": Option(
        "cvodes",
        str,
        lambda v: v in INTEGRATORS,
        'one of "cvodes", "scipy"',
        "verification's re-integrator: CasADi's CVODES (compiled) or scipy's DOP853",
    ),
    "verbose": Option(False, bool, None, "True or False", "print the solver's iterations"),
}


def mesh_options(min_nodes: int, default_nodes: int, nodes_doc: str) -> dict:
    """The mesh options of a method with segments (:mod:`methods.mesh`).

    Names follow GPOPS-II's mesh settings (tolerance, maximum iterations, points per
    interval between a minimum and a maximum) as dymos spells refinement options.
    """
    return {
        "nodes": Option(
            default_nodes,
            (int, list, tuple),
            count_or_list(min_nodes),
            f"an integer >= {min_nodes} or a list of them (one per segment)",
            f"{nodes_doc}, or one count per segment",
        ),
        "segments": Option(
            1,
            (int, list, tuple),
            count_or_list(1),
            "an integer >= 1 or a list of breakpoints in [0, 1]",
            "equal mesh segments, or their breakpoints as fractions of the final time",
        ),
        "mesh": Option(
            "auto",
            str,
            lambda v: v in MESH_MODES,
            'one of "auto", "fixed", "adaptive"',
            '"adaptive": refine the mesh from the one above until every segment\'s '
            "relative error estimate is below mesh_tol, with a free knot at every switch; "
            '"fixed": solve exactly that mesh; "auto" (the default, for solve() and the '
            'command line alike): "adaptive" from the default mesh when neither `nodes` nor '
            '`segments` is given, so a bounded problem verifies, else "fixed"',
        ),
        "mesh_tol": Option(
            1e-7,
            float,
            lambda v: 0 < v < 1,
            "a number in (0, 1)",
            "adaptive mesh: target of each segment's relative state error estimate",
        ),
        "max_mesh_iterations": Option(
            10, int, lambda v: v >= 0, "an integer >= 0", "adaptive mesh: refinements after the first solve, at most"
        ),
        "mesh_min_nodes": Option(
            6,
            int,
            lambda v: v >= min_nodes,
            f"an integer >= {min_nodes}",
            "adaptive mesh: nodes of a segment made by splitting",
        ),
        "mesh_max_nodes": Option(
            20,
            int,
            lambda v: v >= min_nodes,
            f"an integer >= {min_nodes}",
            "adaptive mesh (pseudospectral): the highest degree before a segment splits",
        ),
        "mesh_max_total_nodes": Option(
            None,
            (int, type(None)),
            lambda v: v is None or v >= 1,
            "None or an integer >= 1",
            "adaptive mesh: the loop stops (outcome node-limit) rather than solve a "
            "mesh with more nodes in all; None (the default): no limit",
        ),
        "mesh_from_guess": Option(
            True,
            bool,
            None,
            "True or False",
            "adaptive mesh: when the guess is a converged adaptive solution of the same method "
            "(a sweep's "
            "neighbour), the first refinement is the guess's final mesh",
        ),
    }


#: Values of the option ``mesh``.
MESH_MODES = ("auto", "fixed", "adaptive")

#: Options that only steer the adaptive mesh, not one NLP.
MESH_STEERING = frozenset(
    {
        "mesh",
        "mesh_tol",
        "max_mesh_iterations",
        "mesh_min_nodes",
        "mesh_max_nodes",
        "mesh_max_total_nodes",
        "mesh_from_guess",
    }
)
