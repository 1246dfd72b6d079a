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
from .reintegrate import INTEGRATORS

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

    The constructors :meth:`choice`, :meth:`integer` and :meth:`number` build the check
    and its requirement from the allowed values, so a declaration is one line:

    >>> Option.integer(3000, "iteration limit", min=1).validate("max_iter", 0)
    Traceback (most recent call last):
        ...
    ValueError: option `max_iter` must be an integer >= 1, got 0
    """

    default: Any
    kind: Any
    check: Callable | None = None
    requirement: str = ""
    doc: str = ""

    @classmethod
    def choice(cls, values: tuple[str, ...], default: str, doc: str) -> Option:
        """A string option whose value is one of ``values`` (named in the error message)."""
        return cls(default, str, lambda v: v in values, "one of " + ", ".join(f'"{v}"' for v in values), doc)

    @classmethod
    def flag(cls, default: bool, doc: str) -> Option:
        """A boolean option: True or False."""
        return cls(default, bool, None, "True or False", doc)

    @classmethod
    def integer(cls, default: int, doc: str, *, min: int) -> Option:
        """An integer option of at least ``min``."""
        return cls(default, int, lambda v: v >= min, f"an integer >= {min}", doc)

    @classmethod
    def number(cls, default: float, doc: str, *, min: float, max: float | None = None, open: bool = False) -> Option:
        """A number option (ints are accepted) of at least ``min`` and, if given, at most ``max``.

        ``open=True`` excludes the ends: strictly greater than ``min`` (and less than
        ``max``). The error message says "a number in (0, 1)", "a positive number" (open
        from 0), "a number > 1", "a number >= 0" or "a number in [0, 1]".
        """
        if max is not None:
            requirement = f"a number in ({min}, {max})" if open else f"a number in [{min}, {max}]"
        elif open:
            requirement = "a positive number" if min == 0 else f"a number > {min}"
        else:
            requirement = f"a number >= {min}"

        def check(v: float) -> bool:
            above = v > min if open else v >= min
            return above and (max is None or (v < max if open else v <= max))

        return cls(default, float, check, requirement, doc)

    def validate(self, name: str, value: Any) -> Any:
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
    "tol": Option.number(1e-8, "solver tolerance (IPOPT `tol`)", min=0, max=1, open=True),
    "max_iter": Option.integer(3000, "iteration limit", min=1),
    "verify_tol": Option.number(
        1e-6,
        "verification tolerance: terminal and boundary error (state units), "
        "relative cost error, invariant drift, path violation",
        min=0,
        open=True,
    ),
    "deviation_tol": Option.number(
        1e-4,
        "verification tolerance of the largest state deviation between nodes (state units)",
        min=0,
        open=True,
    ),
    "verify": Option.flag(True, "re-integrate and check the solution"),
    "verify_integrator": Option.choice(
        INTEGRATORS, "cvodes", "verification's re-integrator: CasADi's CVODES (compiled) or scipy's DOP853"
    ),
    "verbose": Option.flag(False, "print the solver's iterations"),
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
        "mesh": Option.choice(
            MESH_MODES,
            "auto",
            '"adaptive": refine the mesh from the one above until every segment\'s '
            "relative error estimate is below mesh_tol, with a free knot at every switch; "
            '"fixed": solve exactly that mesh; "auto" (the default, for solve() and the '
            'command line alike): "adaptive" from the default mesh when neither `nodes` nor '
            '`segments` is given, so a bounded problem verifies, else "fixed"',
        ),
        "mesh_tol": Option.number(
            1e-7, "adaptive mesh: target of each segment's relative state error estimate", min=0, max=1, open=True
        ),
        "mesh_cost_tol": Option(
            1e-9,
            (float, int, type(None)),
            lambda v: v is None or 0 < v < 1,
            "None or a number in (0, 1)",
            "adaptive mesh, free knots, lgl and cgl: target of the relative cost error "
            "estimate, the cost the control loses to the optimal one (methods.optimality); "
            "None: the state errors alone decide",
        ),
        "max_mesh_iterations": Option.integer(10, "adaptive mesh: refinements after the first solve, at most", min=0),
        "mesh_min_nodes": Option.integer(6, "adaptive mesh: nodes of a segment made by splitting", min=min_nodes),
        "mesh_max_nodes": Option.integer(
            20, "adaptive mesh (pseudospectral): the highest degree before a segment splits", min=min_nodes
        ),
        "mesh_max_total_nodes": Option(
            None,
            (int, type(None)),
            lambda v: v is None or v >= 1,
            "None or an integer >= 1",
            "adaptive mesh: the loop stops (outcome node-limit) rather than solve a "
            "mesh with more nodes in all; None (the default): no limit",
        ),
        "mesh_from_guess": Option.flag(
            True,
            "adaptive mesh: when the guess is a converged adaptive solution of the same method "
            "(a sweep's neighbour), the first refinement is the guess's final mesh",
        ),
    }


#: Values of the option ``mesh``.
MESH_MODES = ("auto", "fixed", "adaptive")

#: Options that only steer the adaptive mesh, not one NLP.
MESH_STEERING = frozenset(
    {
        "mesh",
        "mesh_tol",
        "mesh_cost_tol",
        "max_mesh_iterations",
        "mesh_min_nodes",
        "mesh_max_nodes",
        "mesh_max_total_nodes",
        "mesh_from_guess",
    }
)
