"""Problems made of phases (:class:`MultiPhaseOCP`) and their solutions (:class:`MultiPhaseSolution`).

A phase is an :class:`~methods.ocp.OCP` whose ``t_final`` is its *duration* (fixed,
or free within ``t_final_bounds``). The phases follow one another: phase ``i``
starts when phase ``i - 1`` ends, and its dynamics, costs and path constraints see
absolute time. Links tie the end of one phase to the start of the next (by
default, the state is continuous). Any direct method solves the problem as one NLP
(:func:`methods.phase_solve.solve_phases`, which ``methods.solve`` calls; the NLP is
built in :mod:`methods.phase_nlp`).

This is what GPOPS-II calls phases with linkage constraints, dymos trajectories
of phases with linkages, rockit stages.

References
----------
.. [1] M. A. Patterson, A. V. Rao, "GPOPS-II: A MATLAB software for solving
   multiple-phase optimal control problems using hp-adaptive Gaussian quadrature
   collocation methods and sparse nonlinear programming", ACM Trans. Math.
   Software 41(1), 2014.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from .ocp import OCP
from .solution import Solution
from .verification import Verification

__all__ = ["MultiPhaseOCP", "MultiPhaseSolution", "Endpoint"]


@dataclasses.dataclass(frozen=True)
class Endpoint:
    """One end of a phase, as a link function sees it.

    Attributes
    ----------
    t : casadi symbol
        Absolute time in s.
    x : casadi symbol, (n_x, 1)
        The state there.
    u : casadi symbol, (n_u, 1)
        The control there (where a scheme does not collocate the end, its control
        polynomial's value there).
    """

    t: object
    x: object
    u: object


def continuity(end: Endpoint, start: Endpoint, p: Mapping[str, object]) -> object:
    """The default link: the state is continuous, ``x(start) - x(end) = 0``."""
    return start.x - end.x


@dataclasses.dataclass(frozen=True, eq=False)
class MultiPhaseOCP:
    """An optimal control problem made of consecutive phases.

    Minimise the sum over the phases of their objectives subject to each phase's
    dynamics, bounds and path constraints, and to the links between consecutive
    phases. Phase ``i`` spans ``[t_i, t_i + T_i]`` in absolute time, where
    ``t_0 = 0``, ``t_{i+1} = t_i + T_i`` and ``T_i`` is phase ``i``'s ``t_final``
    (its duration). Time is continuous across every boundary.

    Parameters
    ----------
    phases : sequence of OCP
        At least one. All have the same ``n_x`` and ``n_u`` (so the trajectory is
        one array). Each phase's callables see absolute time; its
        ``terminal_cost(tf, xf)`` gets the absolute time of the phase's end (so the
        last phase's ``lambda tf, xf: tf`` is the total time). Its ``x_initial`` and
        ``x_final`` pin its own ends; leave the linked ends free (None).
    links : sequence of (int, callable), optional
        Replaces the default links (the state continuous at every boundary). Entry
        ``(i, fn)`` adds the constraint ``fn(end, start, p) = 0`` between the end
        of phase ``i`` and the start of phase ``i + 1``: ``end`` and ``start`` are
        :class:`Endpoint` (``.t``, ``.x``, ``.u`` as CasADi symbols), ``p`` a dict
        from parameter name to symbol (empty without parameters); it returns a
        scalar or column vector of residuals. A boundary may carry several entries,
        or none (then only time is continuous there).
    parameters : dict of str to float, optional
        Parameters shared by every phase: when given, every phase's callables take
        them as their ``p`` argument (a phase declares no parameters of its own, or
        exactly these names; the values given here win). They stay symbolic in the
        NLP, so :meth:`replace` with new values re-solves without rebuilding.
    name : str, optional
        A label for reports.

    Raises
    ------
    ValueError
        Naming the field: no phases, a phase that is not an OCP, phases of
        different sizes, a phase with other parameters, a link whose index is not a
        boundary or whose function is not callable or does not return a CasADi
        column vector, a parameter that is not a finite number.

    Notes
    -----
    A minimum-time problem with a bang-bang control is one phase per arc, each of
    free duration, with the control fixed on each arc by its ``u_bounds``: the NLP
    then places the switches itself, to solver precision (what free knots give a
    pseudospectral method, phases give the local schemes as well).
    """

    phases: Sequence[OCP]
    links: Sequence | None = None
    parameters: Mapping[str, float] | None = None
    name: str | None = None

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731  (frozen dataclass)
        phases = self.phases
        if isinstance(phases, OCP) or not isinstance(phases, (list, tuple)) or not phases:
            raise ValueError("`phases` must be a non-empty list of methods.OCP")
        for i, ph in enumerate(phases):
            if not isinstance(ph, OCP):
                raise ValueError(f"`phases[{i}]` must be a methods.OCP, got {type(ph).__name__}")
            if (ph.n_x, ph.n_u) != (phases[0].n_x, phases[0].n_u):
                raise ValueError(
                    f"`phases[{i}]` has n_x={ph.n_x}, n_u={ph.n_u}; `phases[0]` has "
                    f"n_x={phases[0].n_x}, n_u={phases[0].n_u}: all phases must have the same sizes"
                )
        params = {}
        for k, v in dict(self.parameters or {}).items():
            if not isinstance(k, str) or not k:
                raise ValueError(f"`parameters` keys must be non-empty strings, got {k!r}")
            try:
                params[k] = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"`parameters[{k!r}]` must be a number, got {v!r}") from None
            if not math.isfinite(params[k]):
                raise ValueError(f"`parameters[{k!r}]` must be finite, got {v!r}")
        set_("parameters", params)
        shared = []
        for i, ph in enumerate(phases):
            if ph.parameters and set(ph.parameters) != set(params):
                raise ValueError(
                    f"`phases[{i}].parameters` {sorted(ph.parameters)} must be empty or the shared "
                    f"`parameters` {sorted(params)}"
                )
            # The same callables, so the same structure: only the values change.
            shared.append(dataclasses.replace(ph, parameters=dict(params)) if params or ph.parameters else ph)
        set_("phases", tuple(shared))
        n = len(phases)
        if self.links is None:
            links = tuple((i, continuity) for i in range(n - 1))
        else:
            if not isinstance(self.links, (list, tuple)):
                raise ValueError("`links` must be a list of (i, fn) pairs or None")
            links = []
            for j, item in enumerate(self.links):
                if not isinstance(item, (list, tuple)) or len(item) != 2:
                    raise ValueError(f"`links[{j}]` must be a pair (i, fn)")
                i, fn = item
                if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < n - 1:
                    raise ValueError(
                        f"`links[{j}]`: the phase index must be an integer in [0, {n - 2}] "
                        f"(the end of phase i meets the start of phase i + 1), got {i!r}"
                    )
                if not callable(fn):
                    raise ValueError(f"`links[{j}]`: the link function must be callable: fn(end, start, p)")
                links.append((int(i), fn))
            links = tuple(links)
        set_("links", links)
        if self.name is not None and not isinstance(self.name, str):
            raise ValueError(f"`name` must be a string or None, got {self.name!r}")
        set_("_link_functions", tuple(self._trace(j, fn) for j, (_, fn) in enumerate(links)))

    def _trace(self, j: int, fn: Callable) -> ca.Function:
        """Link ``j`` as ``F(t_e, x_e, u_e, t_s, x_s, u_s, p) -> residual`` (SX, traced once)."""
        ph = self.phases[0]
        args = [
            ca.SX.sym(n, k)
            for n, k in (
                ("t_end", 1),
                ("x_end", ph.n_x),
                ("u_end", ph.n_u),
                ("t_start", 1),
                ("x_start", ph.n_x),
                ("u_start", ph.n_u),
            )
        ]
        p = ca.SX.sym("p", len(self.parameters))
        try:
            r = fn(Endpoint(*args[:3]), Endpoint(*args[3:]), {k: p[i] for i, k in enumerate(self.parameters)})
            r = ca.SX(r) if not isinstance(r, ca.SX) else r
        except Exception as exc:
            raise ValueError(
                f"`links[{j}]` failed on CasADi symbols ({type(exc).__name__}: {exc}); it must "
                "return a scalar or column vector written with casadi operations"
            ) from exc
        if r.is_row() and not r.is_column():
            r = r.T
        if not r.is_column() or r.numel() == 0:
            raise ValueError(f"`links[{j}]` must return a non-empty column vector, got shape {r.shape}")
        return ca.Function(f"link_{j}", [*args, p], [r])

    @property
    def n_phases(self) -> int:
        return len(self.phases)

    @property
    def structure_key(self) -> tuple:
        """What a built NLP depends on: each phase's structure and the links' callables."""
        return (tuple(ph.structure_key for ph in self.phases), tuple((i, id(fn)) for i, fn in self.links))

    @property
    def parameter_vector(self) -> np.ndarray:
        return np.array(list(self.parameters.values()), dtype=float)

    def replace(self, **changes: object) -> "MultiPhaseOCP":
        """A validated copy with some fields changed; ``parameters`` may name a subset
        (the others keep their values). New numbers keep :attr:`structure_key`, so
        the built NLP is re-solved.

        Raises
        ------
        ValueError
            An unknown field or parameter name, or invalid values.
        """
        valid = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - valid)
        if unknown:
            raise ValueError(f"unknown MultiPhaseOCP field(s) {unknown}; valid fields: {sorted(valid)}")
        if "parameters" in changes:
            new = dict(changes["parameters"] or {})
            bad = sorted(set(new) - set(self.parameters))
            if bad:
                raise ValueError(f"unknown parameter(s) {bad}; this MultiPhaseOCP has {sorted(self.parameters)}")
            changes["parameters"] = {**self.parameters, **new}
        return dataclasses.replace(self, **changes)


@dataclasses.dataclass(repr=False)
class MultiPhaseSolution(Solution):
    """The result of a multi-phase solve: a :class:`Solution` over the whole horizon,
    plus one per phase.

    Attributes
    ----------
    phases : list of Solution
        One per phase, on its own nodes in absolute time (``t_initial`` is the
        phase's start, ``t_final`` its end), with its own cost (its running cost's
        quadrature plus its terminal cost), its costate where the method has one, and
        its own verification (the phase re-integrated from its first state with its
        applied control, clipped to its ``u_bounds``).
    phase_times : ndarray, shape (n_phases + 1,)
        The boundaries in s, from 0 to ``t_final``.
    link_errors : list of float
        Per entry of the problem's links, the largest ``|residual|`` at the NLP's
        phase endpoints (states, and applied controls clipped to their bounds).
    t, x, u : ndarray
        The phases' nodes concatenated; every boundary appears twice (the end of one
        phase, then the start of the next), so a jump in the state shows.
    costate : ndarray or None
        The phases' costates concatenated when every phase has one.
    cost : float
        The NLP's objective: the sum of the phases' costs.
    success, status : bool, str
        The solver's, for the one NLP.
    verification : Verification
        The phases' verifications combined: each figure the largest over the phases
        (``cost_reintegrated`` their sum, ``cost_error`` against ``cost``);
        ``passed`` only when every phase passed and every link error is within
        ``verify_tol``.
    stats : dict
        As for one phase (one build, one solve); ``verify_time_s`` covers every phase
        and link. With ``mesh="adaptive"`` (each phase refined by its method's rule,
        :func:`methods.phase_solve._solve_adaptive`): ``mesh`` (one mesh dict per
        phase), ``mesh_history`` (one row per solve: ``iteration``, ``success``,
        ``phases`` with one :class:`methods.mesh_outcome.MeshStep` dict per phase, None
        for a fixed one, and ``verified`` and ``verification`` where the whole was
        checked), ``mesh_outcome`` (a :class:`methods.mesh_outcome.MeshOutcome` value),
        ``mesh_status`` (its message, naming the worst phase), ``mesh_converged`` and
        ``mesh_time_s``.
    ocp : MultiPhaseOCP
        The problem; ``problem`` (names, bounds) is the first phase's.

    Notes
    -----
    ``state_at`` and ``control_at`` take absolute times over ``[0, t_final]``; a
    boundary time belongs to the later phase (to the last at ``t_final``).

    :meth:`save` writes every phase and the fields above to one npz file;
    :meth:`Solution.load <methods.solution.Solution.load>` (or :meth:`load`) reads it
    back as a MultiPhaseSolution with ``ocp`` None, each phase as loading that phase's
    own file would give it, and ``state_at``/``control_at`` the loaded phases' (the
    same convention at a boundary).
    """

    phases: list = dataclasses.field(default_factory=list)
    phase_times: np.ndarray = None
    link_errors: list = dataclasses.field(default_factory=list)

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray]) -> "MultiPhaseSolution":
        """The MultiPhaseSolution of :meth:`as_arrays`'s arrays (format:
        :mod:`methods.solution_file`).

        Raises
        ------
        ValueError
            Arrays that are not a saved MultiPhaseSolution (a one-phase Solution's are
            read by :meth:`Solution.from_arrays <methods.solution.Solution.from_arrays>`),
            or of a newer format version.
        """
        sol = Solution.from_arrays(arrays)
        if not isinstance(sol, MultiPhaseSolution):
            raise ValueError("a saved Solution of one phase, not a MultiPhaseSolution: read it with Solution.load")
        return sol

    @classmethod
    def _of_fields(cls, fields: dict) -> "MultiPhaseSolution":
        """The solution of :func:`methods.solution_file.read`'s fields of a multi-phase
        file: each phase a loaded Solution, the whole's interpolants theirs."""
        from .phase_nlp import _Across  # the solve's: a boundary time goes to the later phase

        fields = dict(fields)
        phases = [Solution._of_fields(f) for f in fields.pop("phases")]
        v = fields.pop("verification")
        times = fields["phase_times"]
        fields.update(
            state_interpolant=_Across(phases, times, "state_at"),
            control_interpolant=_Across(phases, times, "control_at"),
        )
        return cls(**fields, phases=phases, verification=None if v is None else Verification(**v))

    def __repr__(self) -> str:
        return (
            f"MultiPhaseSolution(method={self.method!r}, phases={len(self.phases)}, success={self.success}, "
            f"verified={self.verified}, cost={self.cost:.10g}, t_final={self.t_final:.6g} s, "
            f"max_error={self.max_error():.2e})"
        )
