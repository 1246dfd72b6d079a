"""Benchmark optimal control problems with known optima: one home for them.

A :class:`Problem` is an :class:`methods.OCP` with its optimal cost derived by hand or
cited, how exactly that optimum is known, and tags for what makes it hard. The suite
study (``studies/suite.toml``) solves every problem with every method that can
express it; the tests (``tests/test_problems.py``) check every optimum independently.

>>> import problems
>>> p = problems.get("double-integrator")
>>> p.optimum, p.features
(12.0, ('lq', 'smooth'))

``problems`` sits at the model layer beside :mod:`hopmodel`: it may import
:mod:`methods` and :mod:`hopmodel`; :mod:`studies` and above may import it, the methods
may not. A user's own problem needs no change here: a study file names it as
``"module:function"`` (:func:`load`), a function returning a :class:`Problem`.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
from typing import Callable

from methods import OCP, MultiPhaseOCP

__all__ = ["Problem", "FEATURES", "available", "get", "load", "register"]

#: The feature tags a problem may carry, and what each means.
FEATURES = {
    "lq": "linear dynamics, quadratic cost",
    "smooth": "smooth optimal control, no active inequality",
    "bang-bang": "the optimal control switches between its bounds",
    "control-constraint": "a control bound is active on an arc",
    "state-constraint": "a state bound is active on an arc (junctions)",
    "singular-arc": "an arc on which H is independent of u (the control is singular)",
    "free-final-time": "the final time is a decision variable",
    "multi-phase": "several phases joined by linkage conditions",
    "nonlinear": "nonlinear dynamics",
    "unstable": "open-loop unstable dynamics",
    "mayer": "terminal cost only",
    "hopper": "the three-link hopper of hopmodel",
}


@dataclasses.dataclass(frozen=True)
class Problem:
    """A benchmark problem: an OCP with its known optimum.

    Attributes
    ----------
    name : str
        Registry name, e.g. ``"bryson-denham"``.
    ocp : methods.OCP or methods.MultiPhaseOCP
        The problem (SI units where it has any; most are nondimensional).
    optimum : float or None
        The optimal cost J* of ``ocp`` (as :attr:`methods.Solution.cost` reports it,
        so a maximisation carries its minus sign); ``None`` where none is known.
    reference : str
        Where J* comes from: the derivation (summarised; the factory's docstring has it
        in full) or the citation.
    tolerance : float
        How exactly J* is known, relative: the true optimum lies within
        ``tolerance * max(1, |optimum|)`` of ``optimum``. 1e-12 for a closed form
        evaluated in floating point; larger for a cited table or two numerical methods.
    features : tuple of str
        Tags from :data:`FEATURES`.
    guess : dict or None
        A ``guess`` for :func:`methods.solve` where the straight line is a poor start;
        ``None`` otherwise.
    switches : dict
        Named event times of the optimum in s (switches, junctions, the final time of a
        free-time problem), where known: the free-knot tests place knots on them.
    known : object or None
        Optimal trajectories where known in closed form (:class:`problems.classic.Known`).
    """

    name: str
    ocp: OCP
    optimum: float | None
    reference: str
    tolerance: float
    features: tuple[str, ...]
    guess: dict | None = None
    switches: dict = dataclasses.field(default_factory=dict)
    known: object = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"`name` must be a non-empty string, got {self.name!r}")
        if not isinstance(self.ocp, (OCP, MultiPhaseOCP)):
            raise ValueError(f"`ocp` must be a methods.OCP or MultiPhaseOCP, got {type(self.ocp).__name__}")
        if self.optimum is not None and not (isinstance(self.optimum, (int, float)) and math.isfinite(self.optimum)):
            raise ValueError(f"`optimum` must be a finite number or None, got {self.optimum!r}")
        if not (isinstance(self.tolerance, (int, float)) and self.tolerance > 0):
            raise ValueError(f"`tolerance` must be a positive number, got {self.tolerance!r}")
        if not isinstance(self.reference, str) or not self.reference:
            raise ValueError("`reference` must say where the optimum comes from")
        unknown = sorted(set(self.features) - set(FEATURES))
        if unknown:
            raise ValueError(f"`features` has unknown tag(s) {unknown}; valid: {sorted(FEATURES)}")
        if self.guess is not None and not isinstance(self.guess, dict):
            raise ValueError("`guess` must be a dict with keys 'x', 'u', 't_final', or None")
        object.__setattr__(self, "features", tuple(self.features))

    def gap(self, cost: float) -> float:
        """``|cost - optimum| / max(1, |optimum|)``: the relative gap to J* (NaN without one)."""
        if self.optimum is None or cost is None or not math.isfinite(cost):
            return math.nan
        return abs(cost - self.optimum) / max(1.0, abs(self.optimum))


#: name -> factory returning a Problem; filled by problems.suite.
_REGISTRY: dict[str, Callable[[], Problem]] = {}


def register(name: str):
    """Decorator: add a factory ``() -> Problem`` to the registry under ``name``."""

    def deco(fn):
        _REGISTRY[name] = fn
        return fn

    return deco


def available() -> list[str]:
    """Names of the registered problems, in the suite's order (simple first)."""
    return list(_REGISTRY)


def get(name: str) -> Problem:
    """The registered problem ``name``, or a user's ``"module:function"`` (:func:`load`).

    Raises
    ------
    ValueError
        For an unknown name, listing the valid ones.
    """
    if isinstance(name, str) and ":" in name:
        return load(name)
    if name not in _REGISTRY:
        raise ValueError(f"unknown problem {name!r}; available problems: {available()}")
    return _REGISTRY[name]()


def load(spec: str) -> Problem:
    """A user's problem: ``"package.module:function"``, the function called with no
    arguments and returning a :class:`Problem`.

    Raises
    ------
    ValueError
        If ``spec`` is not ``module:function``, the module or function is missing, or the
        function returns something other than a Problem.
    """
    if not isinstance(spec, str) or spec.count(":") != 1 or not all(spec.split(":")):
        raise ValueError(f"problem {spec!r} must be 'module:function'")
    mod_name, fn_name = spec.split(":")
    try:
        mod = importlib.import_module(mod_name)
    except ImportError as exc:
        raise ValueError(f"problem {spec!r}: cannot import module {mod_name!r} ({exc})") from None
    fn = getattr(mod, fn_name, None)
    if not callable(fn):
        raise ValueError(f"problem {spec!r}: module {mod_name!r} has no function {fn_name!r}")
    out = fn()
    if not isinstance(out, Problem):
        raise ValueError(f"problem {spec!r} returned {type(out).__name__}, not a problems.Problem")
    return out


from . import suite as _suite  # noqa: E402,F401  (registers the problems)
