"""Method: the interface every method implements.

A method is a small class: a registry ``name``, its options (declared as data,
:mod:`methods.options`, and validated in ``__init__``) and ``solve(ocp, guess=None) ->
Solution``. The base class does validation, timing, verification and status, so a
method file holds only its transcription. Direct methods share the machinery of
:class:`methods.direct.DirectMethod`.
"""

from __future__ import annotations

import time
import warnings
from typing import Any, ClassVar

from . import size
from .guess import Guess
from .ocp import OCP
from .options import COMMON_OPTIONS
from .solution import Solution
from .verification import verify

__all__ = ["Method"]


class _Renamed:
    """The old name of a class attribute: read on the class or an instance, it warns
    FutureWarning and gives the new one's value (a property would not work on the class)."""

    def __init__(self, new: str) -> None:
        self.new = new

    def __set_name__(self, owner: type, old: str) -> None:
        self.old = old

    def __get__(self, obj: object, owner: type) -> Any:
        warnings.warn(
            f"Method.{self.old} is renamed Method.{self.new}; read {owner.__name__}.{self.new}",
            FutureWarning,
            stacklevel=2,
        )
        return getattr(owner, self.new)


class Method:
    """Base class of all methods.

    Subclasses set ``name`` (the registry key), extend ``options`` (a dict of
    :class:`~methods.options.Option`) and implement ``_solve(ocp, guess) -> Solution`` (without
    verification; :meth:`solve` adds it and the timing).

    Parameters
    ----------
    **options
        Values for the names in ``options``; unknown names raise ``ValueError``
        listing the valid ones.
    """

    name: ClassVar[str] = ""
    options: ClassVar[dict] = COMMON_OPTIONS
    #: Former option names -> their names now; an old name still works, with a FutureWarning.
    renamed_options: ClassVar[dict[str, str]] = {}

    # Capabilities, read by the reports, the command line and the tests, so a newly
    # registered method is ranked, documented and tested by what it declares here.
    #: Convergence rank, the trust a reference is chosen by (higher first): 5 the
    #: indirect method (optimality conditions to solve_bvp's tolerance), 4 the
    #: pseudospectral methods (spectral for smooth solutions), 3 fourth-order local
    #: schemes, 2 second-order ones, 0 (the default) unknown.
    rank: ClassVar[int] = 0
    #: The old name of :attr:`rank`; reading it warns FutureWarning.
    order = _Renamed("rank")
    #: Whether :attr:`Solution.costate` is an estimate (else it is None).
    has_costate: ClassVar[bool] = False
    #: Whether the method sizes its own mesh (as ``solve_bvp`` does), so the size of a
    #: solution's mesh is a result, not the ``nodes`` option.
    own_mesh: ClassVar[bool] = False
    #: Whether the method offers ``mesh="adaptive"`` (the options of
    #: :func:`~methods.options.mesh_options`; tests/test_contract.py checks the two agree).
    adaptive_mesh: ClassVar[bool] = False

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        # A subclass that still declares ``order = N`` is ranked N (unless it declares
        # ``rank`` too), with a FutureWarning, and reading its ``order`` warns as on any other method.
        old = vars(cls).get("order")
        if old is not None and not isinstance(old, _Renamed):
            warnings.warn(f"{cls.__name__} declares `order`, renamed `rank`", FutureWarning, stacklevel=2)
            if "rank" not in vars(cls):
                cls.rank = old
            del cls.order

    def __init__(self, **options):
        # A former name is mapped to its new one (with a FutureWarning) before any check or solve.
        for old, new in self.renamed_options.items():
            if old in options:
                if new in options:
                    raise ValueError(
                        f"options `{old}` and `{new}` are both given: `{old}` is the former name of `{new}`, "
                        f"give `{new}` only"
                    )
                warnings.warn(
                    f"option `{old}` of method {self.name!r} is renamed `{new}`; `{old}` will be removed",
                    FutureWarning,
                    stacklevel=3,
                )
                options[new] = options.pop(old)
        unknown = sorted(set(options) - set(self.options))
        if unknown:
            raise ValueError(
                f"unknown option(s) {unknown} for method {self.name!r}; valid options: {sorted(self.options)}"
            )
        self.opts = {}
        for key, spec in self.options.items():
            value = options.get(key, spec.default)
            self.opts[key] = value if value is None and key not in options else spec.validate(key, value)

    #: Options that act after the solve (or choose between solvers of one NLP), so
    #: they are not part of :attr:`structure_options`.
    solve_time_options: ClassVar[frozenset] = frozenset({"verify", "verify_tol", "deviation_tol", "verify_integrator"})

    @property
    def structure_options(self) -> tuple:
        """The options a built NLP depends on, as a hashable key."""
        return tuple(sorted((k, repr(v)) for k, v in self.opts.items() if k not in self.solve_time_options))

    def solve(self, ocp: OCP, guess: Guess | Solution | tuple | list | dict | None = None) -> Solution:
        """Solve ``ocp`` and verify the result independently.

        Parameters
        ----------
        ocp : OCP
        guess : Guess, Solution, tuple of callables ``(x(t), u(t))``, dict, or None
            Initial guess; see :class:`Guess`. Default: straight lines between the
            boundary values for the states, controls that best fit their slope
            (:meth:`Guess.straight_line`).

        Returns
        -------
        Solution
            Non-convergence is ``success=False`` with the solver's status, never an
            exception.

        Raises
        ------
        ValueError
            A problem larger than :data:`methods.size.LIMITS` (its unknowns or its
            estimated memory), before any work.
        """
        if not isinstance(ocp, OCP):
            raise ValueError(
                f"`ocp` must be a methods.OCP, got {type(ocp).__name__} (a MultiPhaseOCP is solved "
                "by methods.solve with a direct method)"
            )
        size.check(self, ocp.n_x, ocp.n_u)  # before any work: a million nodes is refused at once
        guess = Guess.from_user(ocp, guess)
        sol = self._solve(ocp, guess)
        sol.stats.setdefault("method", self.name)
        sol.stats["options"] = {k: v for k, v in self.opts.items() if v is not None}
        if self.opts["verify"] and sol.verification is None:  # (an adaptive mesh verified its last solve)
            self._verify(sol)
        return sol

    def _verify(self, sol: Solution):
        """Verify ``sol`` with this method's options; sets ``sol.verification`` and
        ``stats["verify_time_s"]`` and returns the verification."""
        t0 = time.perf_counter()
        sol.verification = verify(
            sol,
            tol=self.opts["verify_tol"],
            deviation_tol=self.opts["deviation_tol"],
            integrator=self.opts["verify_integrator"],
        )
        sol.stats["verify_time_s"] = time.perf_counter() - t0
        return sol.verification

    def _solve(self, ocp: OCP, guess: "Guess") -> Solution:
        raise NotImplementedError
