"""Interchangeable optimal-control methods behind one :func:`solve`.

>>> import casadi as ca
>>> from methods import OCP, solve
>>> ocp = OCP(n_x=2, n_u=1, dynamics=lambda t, x, u: ca.vertcat(x[1], u[0]),
...           running_cost=lambda t, x, u: u[0] ** 2, t_final=1.0,
...           x_initial=[0, 0], x_final=[1, 0])
>>> sol = solve(ocp, method="lgl", nodes=20)
>>> round(sol.cost, 6), sol.verified
(12.0, True)
"""

from __future__ import annotations

__version__ = "0.5.0"

from typing import TYPE_CHECKING

from .base import Method
from .direct import DirectMethod
from .options import Option
from .collocation import HermiteSimpson, Trapezoid
from .indirect import Indirect
from .ocp import OCP
from .outcome import Outcome
from .python_control import PythonControl
from .phase_solve import solve_phases
from .phases import Endpoint, MultiPhaseOCP, MultiPhaseSolution
from .pseudospectral import CGL, LG, LGL, LGR
from .sensitivity import sensitivity
from .tracking import Tracker, tvlqr
from .shooting import MultipleShooting
from .solution import Solution
from .verification import Verification, verify

if TYPE_CHECKING:
    from collections.abc import Sequence
    from typing import Any

    from .guess import Guess

__all__ = [
    "OCP",
    "MultiPhaseOCP",
    "MultiPhaseSolution",
    "Endpoint",
    "Solution",
    "Verification",
    "Method",
    "DirectMethod",
    "Option",
    "Outcome",
    "METHODS",
    "available_methods",
    "clear_build_cache",
    "get_method",
    "register",
    "solve",
    "verify",
    "sensitivity",
    "tvlqr",
    "Tracker",
]

#: The registry: name -> Method subclass (``solve_ivp``'s ``METHODS`` in spirit).
METHODS: dict[str, type[Method]] = {}


def register(cls: type[Method]) -> type[Method]:
    """Add a :class:`Method` subclass to the registry under ``cls.name``."""
    if not (isinstance(cls, type) and issubclass(cls, Method)) or not cls.name:
        raise ValueError("`cls` must be a Method subclass with a non-empty `name`")
    METHODS[cls.name] = cls
    return cls


for _cls in (LGL, LG, LGR, CGL, Trapezoid, HermiteSimpson, MultipleShooting, Indirect, PythonControl):
    register(_cls)


def clear_build_cache() -> None:
    """Forget every built NLP, so the next solve builds again (:meth:`DirectMethod.clear_cache`)."""
    DirectMethod.clear_cache()


def available_methods() -> list[str]:
    """Names of the registered methods, sorted."""
    return sorted(METHODS)


def get_method(method: str | type[Method]) -> type[Method]:
    """The Method class for a registry name (or a Method subclass, returned as is).

    Raises
    ------
    ValueError
        For an unknown name, listing the valid ones.
    """
    if isinstance(method, type) and issubclass(method, Method):
        return method
    if isinstance(method, str) and method in METHODS:
        return METHODS[method]
    raise ValueError(f"unknown method {method!r}; available methods: {available_methods()}")


def solve(
    ocp: OCP | MultiPhaseOCP,
    method: str | type[Method] = "lgl",
    guess: Guess | Solution | Sequence | dict | None = None,
    **options: Any,
) -> Solution:
    """Solve an optimal control problem with a registered method.

    Parameters
    ----------
    ocp : OCP or MultiPhaseOCP
        The problem. A :class:`MultiPhaseOCP` is solved as one NLP by a direct
        method, each phase on its own mesh, and returns a
        :class:`MultiPhaseSolution` (see :func:`methods.phase_solve.solve_phases`, which
        also takes ``phase_options``, one dict of options per phase).
    method : str or Method subclass
        Registry name (see :func:`available_methods`), default ``"lgl"``.
    guess : Guess, Solution, (x(t), u(t)) callables, dict, sequence or None
        Initial guess (default: straight lines, controls at zero); for a
        MultiPhaseOCP a MultiPhaseSolution or one guess per phase.
    **options
        The method's options, e.g. ``nodes``, ``segments``, ``tol``, ``max_iter``.

    Returns
    -------
    Solution
        ``success`` says whether the solver converged, ``verified`` whether the
        independent re-integration agrees as well.

    Raises
    ------
    ValueError
        Unknown method or option, or an invalid value, before any work is done; a
        MultiPhaseOCP given to a method that is not direct (indirect, python-control).

    Notes
    -----
    A direct method builds its NLP once per problem structure and option set and
    re-solves it for every later call with the same structure, so a sweep that
    changes only numbers (``ocp.replace(...)``) pays the build once.
    """
    if isinstance(ocp, MultiPhaseOCP):
        return solve_phases(ocp, get_method(method), guess=guess, **options)
    return get_method(method)(**options).solve(ocp, guess=guess)
