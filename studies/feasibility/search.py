"""The machinery the feasibility searches share: options and defaults, argument checks, solve records.

Both searches (:mod:`.bound`, :mod:`.window`) resolve a method's options with the
defaults of :data:`SEGMENTED_DEFAULTS` or :data:`OTHER_DEFAULTS` (the package Notes of
:mod:`studies.feasibility`), check their counts and seed before any solve, record each
solve as :func:`_check` does and keep the best verified one (:func:`_best`).
"""

from __future__ import annotations

import math
import numbers

import methods
from methods import Solution

__all__ = ["SEGMENTED_DEFAULTS", "OTHER_DEFAULTS"]

#: Discretisation defaults for methods with a ``segments`` option (:mod:`studies.feasibility` Notes).
SEGMENTED_DEFAULTS = {"nodes": 10, "segments": 16}
#: Discretisation defaults for the other methods.
OTHER_DEFAULTS = {"nodes": 40}


def _resolve_options(method, nodes, options: dict) -> tuple[str, dict]:
    """Validate the method and its options before any work; fill in the defaults."""
    cls = methods.get_method(method)  # ValueError listing the methods for an unknown name
    if not issubclass(cls, methods.DirectMethod):
        raise ValueError(f"`method` must be a direct method (one NLP per problem), got {cls.name!r}")
    if nodes is not None and (isinstance(nodes, bool) or not isinstance(nodes, numbers.Integral) or nodes < 2):
        raise ValueError(f"`nodes` must be an integer >= 2, got {nodes!r}")
    if "guess" in options:
        raise ValueError("`guess` is not an option here: the analyses build their own initial guesses")
    segmented = "segments" in cls.options
    defaults = SEGMENTED_DEFAULTS if segmented else OTHER_DEFAULTS
    opts = {**{k: v for k, v in defaults.items() if k != "nodes"}, **options}
    opts["nodes"] = int(nodes) if nodes is not None else defaults["nodes"]
    cls(**opts)  # unknown or invalid option -> ValueError now, not after a first solve
    return cls.name, opts


def _energy_options(name: str, opts: dict) -> dict:
    """The options of the energy-optimal solves that confirm an extreme: an adaptive
    mesh, from the analysis's own, where the method has one and the caller chose no
    mesh. Their controls saturate, and on a fixed mesh the polynomial overshoots the
    bound between nodes, so the clipped control misses the end state (methods.mesh);
    the extremal solves themselves keep the given mesh. (A coarser start fails: at
    P0 = -0.01 the 2.8 s flight on 4 x 10 nodes is declared infeasible.)"""
    cls = methods.get_method(name)
    if "mesh" not in cls.options or "mesh" in opts:
        return opts
    # Breaks placed at the switches, not free knots: these flights lie next to a
    # feasibility limit, where the arcs come and go between solves and free knots settle
    # late (the seed at 1 % above its bound, lgl from 16 x 10: 68 s against 10 s).
    return {
        **opts,
        "mesh": "adaptive",
        **({"knots": "fixed"} if "knots" in cls.options and "knots" not in opts else {}),
    }


def _check(sol: Solution | None) -> dict:
    """The scalar record of one solve (for evidence and statuses)."""
    if sol is None:
        return {
            "success": False,
            "verified": False,
            "status": "not solved",
            "message": "not solved",
            "cost": None,
            "t_final": None,
        }
    v = sol.verification
    return {
        "success": bool(sol.success),
        "verified": bool(sol.verified),
        "status": str(sol.status),
        "message": v.message if v is not None else "not verified",
        "cost": _num(sol.cost),
        "t_final": _num(sol.t_final),
    }


def _num(v) -> float | None:
    return float(v) if v is not None and math.isfinite(float(v)) else None


def _flat(prefix: str, d: dict) -> dict:
    return {f"{prefix}_{k}": v for k, v in d.items() if isinstance(v, (bool, int, float, str, type(None)))}


def _positive_finite(name, value) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"`{name}` must be a positive finite number, got {value!r}")
    return float(value)


def _search_count(value, default: int) -> int:
    """``global_search`` as a number of starts (True: ``default``, False: none)."""
    if isinstance(value, bool):
        return default if value else 0
    if not isinstance(value, numbers.Integral) or value < 0:
        raise ValueError(f"`global_search` must be true, false or an integer >= 0, got {value!r}")
    return int(value)


def _multistart_count(value) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
        raise ValueError(f"`multistart` must be an integer >= 0, got {value!r}")
    return int(value)


def _seed(value) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
        raise ValueError(f"`seed` must be an integer >= 0, got {value!r}")
    return int(value)


def _best(sols, key):
    """The verified solution with the smallest ``key``, or None."""
    good = [s for s in sols if s.verified]
    return min(good, key=key) if good else None
