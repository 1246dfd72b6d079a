"""What every method returns: :class:`Solution`, the same fields for every method."""

from __future__ import annotations

import dataclasses
import html
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from . import solution_file
from .outcome import Outcome, outcome_of
from .solution_file import ProblemInfo
from .verification import Verification

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["Solution"]

#: The default rows of :meth:`Solution.plot` (states, controls, costate).
PLOT_KINDS = ("x", "u", "costate")


@dataclasses.dataclass
class Solution:
    """The result of a solve, the same fields for every method.

    Attributes
    ----------
    success : bool
        The solver reports convergence to its tolerance.
    status : str
        The solver's own status text (e.g. IPOPT's ``Infeasible_Problem_Detected``),
        for people; programs read :attr:`outcome`.
    cost : float
        Objective value J of the discretised problem.
    t : ndarray, shape (K,)
        The method's own nodes in s.
    x : ndarray, shape (K, n_x)
        States at the nodes.
    u : ndarray, shape (K, n_u)
        Controls at the nodes (where a scheme defines no control at a node, such as the
        non-collocated end of LG or LGR, the value of its own control interpolant).
    t_final : float
        Final time in s (fixed or solved for).
    costate : ndarray, shape (K, n_x), or None
        Costate estimate at the nodes where the method yields one, else None.
    stats : dict
        ``solve_time_s`` (the solver call only), ``build_time_s`` (0 when a built NLP
        was reused), ``graph`` (a direct method's NLP graph, "mx" or "sx"),
        ``verify_time_s``, ``iterations``, ``n_variables``, ``n_constraints``,
        ``method`` and ``options``, and where available the solver's own time
        ``solver_time_s``. With ``mesh="adaptive"`` (:mod:`methods.refinement`):
        ``mesh`` (the final mesh as a dict: ``breaks``, fractions of ``t_final``, with
        each free knot where the NLP put it; ``nodes`` per segment; ``knots``, each
        interior break's bracket or None for a fixed one; ``bound_arcs`` and
        ``state_arcs``, the control and state arcs held on a bound), ``mesh_history``
        (one :class:`methods.mesh_outcome.MeshStep` per solve, as a dict),
        ``mesh_outcome`` (a :class:`methods.mesh_outcome.MeshOutcome` value),
        ``mesh_status`` (its message), ``mesh_converged`` (the outcome is
        "converged", which includes a verified solution: only such a mesh is handed
        to a sweep's neighbour) and ``mesh_time_s``.
    verification : Verification or None
        The independent check; None only when verification was switched off.
    method : str
        The registry name of the method.
    extras : dict
        Method-specific results, documented by each method.
    ocp : OCP or None
        The problem that was solved; None for a solution read by :meth:`load`.
    problem : ProblemInfo
        What tables, plots and files keep of the OCP (names, bounds); taken from
        ``ocp`` when not given.
    t_initial : float
        Start time in s: 0, except for a phase of a multi-phase problem
        (:class:`methods.MultiPhaseSolution`), which spans ``[t_initial, t_final]``
        in absolute time.

    Notes
    -----
    For people rather than programs: :meth:`plot` (a matplotlib Figure),
    :meth:`to_dataframe` (a pandas DataFrame), :meth:`save` and :meth:`load`, and a
    short ``repr`` (a small table in a notebook).
    """

    success: bool
    status: str
    cost: float
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    t_final: float
    costate: np.ndarray | None
    stats: dict
    method: str
    ocp: object
    state_interpolant: Callable = dataclasses.field(repr=False)
    control_interpolant: Callable = dataclasses.field(repr=False)
    breakpoints: np.ndarray = dataclasses.field(default=None, repr=False)
    verification: Verification | None = None
    extras: dict = dataclasses.field(default_factory=dict, repr=False)
    problem: ProblemInfo | None = dataclasses.field(default=None, repr=False)
    t_initial: float = 0.0

    def __post_init__(self):
        if self.problem is None:
            if self.ocp is None:
                raise ValueError("`problem` is required when `ocp` is None")
            self.problem = ProblemInfo.of(self.ocp)

    @property
    def state_names(self) -> tuple:
        """The OCP's state names (``x0, x1, ...`` unless it named them)."""
        return self.problem.state_names

    @property
    def control_names(self) -> tuple:
        """The OCP's control names (``u0, u1, ...`` unless it named them)."""
        return self.problem.control_names

    @property
    def verified(self) -> bool:
        """``success`` and the verification passed."""
        return bool(self.success and self.verification is not None and self.verification.passed)

    def state_at(self, t: ArrayLike) -> np.ndarray:
        """The method's own state interpolant.

        Parameters
        ----------
        t : float or array_like, s

        Returns
        -------
        ndarray
            Shape (n_x,) for a scalar ``t``, (len(t), n_x) otherwise.
        """
        return _evaluate(self.state_interpolant, t, self.t_final, self.t_initial)

    def control_at(self, t: ArrayLike) -> np.ndarray:
        """The method's own control interpolant (shapes as :meth:`state_at`)."""
        return _evaluate(self.control_interpolant, t, self.t_final, self.t_initial)

    def summary(self) -> str:
        """A few lines for a terminal: status, cost, verification, timing.

        Where the solver did not converge, the cost is marked as its last iterate's: it is
        no result."""
        v = self.verification
        last_iterate = "" if self.success else "  (last iterate, not a result)"
        lines = [
            f"method        {self.method}  ({_options_text(self.stats.get('options', {}))})",
            f"status        {self.status}  (success={self.success}, verified={self.verified})",
            f"cost J        {self.cost:.10g}{last_iterate}",
            f"t_final       {self.t_final:.6g} s",
        ]
        if v is not None:
            lines += [
                f"verification  {v.message}",
                f"  terminal error        {v.terminal_error:.3e}",
                f"  boundary error        {v.boundary_error:.3e}",
                f"  max state deviation   {v.max_state_deviation:.3e}",
                f"  cost re-integrated    {v.cost_reintegrated:.10g}  (rel. error {v.cost_error:.3e})",
            ]
            lines += [f"  drift {k:<16s} {d:.3e}" for k, d in v.invariant_drift.items()]
            if self.problem.has_path_constraints:
                lines.append(f"  path violation        {v.path_violation:.3e}")
            lines += [
                f"  state bound violation {v.state_bound_violation:.3e}",
                f"  control overshoot     {v.control_overshoot:.3e}  (of control_at; the applied control is clipped)",
            ]
        s = self.stats
        lines.append(
            f"time          build {s.get('build_time_s', 0):.3f} s, solve {s.get('solve_time_s', 0):.3f} s, "
            f"verify {s.get('verify_time_s', 0):.3f} s, {s.get('iterations', '?')} iterations, "
            f"{s.get('n_variables', '?')} variables, {s.get('n_constraints', '?')} constraints"
        )
        return "\n".join(lines)

    # -- for people: repr, tables, plots, files -------------------------------------

    def max_error(self) -> float:
        """The largest gated figure of the verification (terminal, boundary, cost,
        state deviation, path, state bound, invariant drift; each on its own scale,
        see :class:`Verification`), NaN without a verification."""
        v = self.verification
        if v is None:
            return math.nan
        figures = [
            v.terminal_error,
            v.boundary_error,
            v.cost_error,
            v.max_state_deviation,
            v.path_violation,
            v.state_bound_violation,
            *v.invariant_drift.values(),
        ]
        return float(max(figures, key=lambda e: math.inf if math.isnan(e) else e))

    @property
    def outcome(self) -> Outcome:
        """How the solver ended, as data (:func:`methods.outcome.outcome_of` of
        :attr:`status` and :attr:`success`); whether the answer holds is :attr:`verified`."""
        return outcome_of(self.status, self.success)

    def __repr__(self) -> str:
        status = "" if self.success else f", status={_short(self.status)!r}"
        return (
            f"Solution(method={self.method!r}, success={self.success}, verified={self.verified}, "
            f"cost={self.cost:.10g}, t_final={self.t_final:.6g} s, nodes={len(self.t)}, "
            f"max_error={self.max_error():.2e}{status})"
        )

    def _repr_html_(self) -> str:
        v = self.verification
        rows = [
            ("method", self.method),
            ("status", self.status),
            ("success", self.success),
            ("verified", self.verified),
            ("cost J", f"{self.cost:.10g}"),
            ("t_final", f"{self.t_final:.6g} s"),
            ("nodes", len(self.t)),
            ("states", ", ".join(self.state_names)),
            ("controls", ", ".join(self.control_names) or "none"),
            ("verification", v.message if v is not None else "not run"),
            ("max error", f"{self.max_error():.2e}"),
            ("solve time", f"{self.stats.get('solve_time_s', math.nan):.3g} s"),
        ]
        body = "".join(
            f"<tr><th style='text-align:left'>{html.escape(k)}</th><td style='text-align:left'>"
            f"{html.escape(str(val))}</td></tr>"
            for k, val in rows
        )
        return f"<table><caption>Solution</caption>{body}</table>"

    def to_dataframe(self, dense: bool | int = False) -> pd.DataFrame:
        """The trajectory as a table: ``t`` (s), then one column per state, control and
        costate (``lambda_<state name>``), named as in the OCP.

        Parameters
        ----------
        dense : bool or int
            False: the method's nodes and its values there (``t``, ``x``, ``u``,
            ``costate``). True: 201 evenly spaced times over ``[0, t_final]``, or that
            many for an int >= 2, sampled from :meth:`state_at` and :meth:`control_at`;
            the costate, known at the nodes only, is interpolated linearly between them.

        Returns
        -------
        pandas.DataFrame
            float64 columns; no costate columns for a method that yields none.

        Raises
        ------
        ValueError
            ``dense`` neither a bool nor an int >= 2, or names that clash.
        """
        import pandas as pd

        if isinstance(dense, bool):
            points = 201 if dense else 0
        elif isinstance(dense, (int, np.integer)) and dense >= 2:
            points = int(dense)
        else:
            raise ValueError(f"`dense` must be a bool or an int >= 2 (points), got {dense!r}")
        if points:
            t = np.linspace(0.0, self.t_final, points)
            x, u = self.state_at(t), self.control_at(t)
            lam = (
                None
                if self.costate is None
                else np.column_stack([np.interp(t, self.t, self.costate[:, i]) for i in range(self.costate.shape[1])])
            )
        else:
            t, x, u, lam = self.t, self.x, self.u, self.costate
        columns = {"t": t}
        columns.update(zip(self.state_names, np.asarray(x, dtype=float).T))
        columns.update(zip(self.control_names, np.asarray(u, dtype=float).reshape(len(t), -1).T))
        if lam is not None:
            columns.update(zip((f"lambda_{n}" for n in self.state_names), np.asarray(lam, dtype=float).T))
        names = [
            "t",
            *self.state_names,
            *self.control_names,
            *((f"lambda_{n}" for n in self.state_names) if lam is not None else ()),
        ]
        if len(set(names)) != len(names):
            clash = sorted({n for n in names if names.count(n) > 1})
            raise ValueError(f"column names clash: {clash}; give the OCP distinct `state_names` and `control_names`")
        return pd.DataFrame(columns)

    def to_pandas(self, dense: bool | int = False) -> pd.DataFrame:
        """:meth:`to_dataframe`, under the name python-control's results use."""
        return self.to_dataframe(dense)

    def plot(self, ax: Axes | Sequence[Axes] | None = None, which: str | Sequence[str] = PLOT_KINDS) -> Figure:
        """Plot the trajectory against t (s) and return the matplotlib Figure.

        One row of axes per kind in ``which`` (``"x"``, ``"u"``, ``"costate"``):
        named curves of :meth:`state_at` and :meth:`control_at`, the nodes marked,
        the bounds dashed. By default the costate row is left out for a method
        without a costate; asked for by name, it is a ValueError. ``ax`` draws on
        given Axes, one per kind. Details: :func:`methods.plotting.plot_solution`.
        """
        from .plotting import plot_solution

        return plot_solution(self, ax=ax, which=which, explicit=which is not PLOT_KINDS)

    def as_arrays(self) -> dict:
        """The solution as named arrays, the content of :meth:`save`'s file: the
        nodes, the interpolants resampled, and a JSON text ``meta`` with the rest
        (format: :mod:`methods.solution_file`).

        Extras that are not plain data (numbers, strings, lists, dicts, arrays) are
        left out, and so is ``nlp_point`` (a warm start for an NLP built in this
        process); ``meta["extras_not_saved"]`` names them.
        """
        return solution_file.write(self)

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray]) -> "Solution":
        """The Solution of :meth:`as_arrays`'s arrays (a dict or an open npz file).

        Its ``ocp`` is None (``problem`` keeps the names and bounds); its
        ``state_at`` and ``control_at`` are the resampled interpolants, equal to the
        original's at the nodes and breakpoints and, between them, within about
        ``meta["fit_error"]`` (relative to max(1, |value|); 1e-16 to 1e-13 for the
        methods' interpolants).

        The arrays of a :class:`~methods.phases.MultiPhaseSolution` give one
        (:meth:`MultiPhaseSolution.from_arrays <methods.phases.MultiPhaseSolution.from_arrays>`).

        Raises
        ------
        ValueError
            Arrays that are not a saved Solution, or of a newer format version.
        """
        fields = solution_file.read(arrays)
        if "phases" in fields:
            from .phases import MultiPhaseSolution

            return MultiPhaseSolution._of_fields(fields)
        return cls._of_fields(fields)

    @classmethod
    def _of_fields(cls, fields: dict) -> "Solution":
        """The Solution of :func:`methods.solution_file.read`'s fields of one solution."""
        fields = dict(fields)
        v = fields.pop("verification")
        return cls(**fields, verification=None if v is None else Verification(**v))

    def save(self, path: str | os.PathLike) -> Path:
        """Write the solution to one ``.npz`` file (no pickled objects): see
        :meth:`as_arrays` for what it holds and :meth:`load` for reading it back.

        Parameters
        ----------
        path : str or path-like
            The file, written as given (conventionally ending in ``.npz``).

        Returns
        -------
        Path

        Raises
        ------
        FileNotFoundError
            The folder of ``path`` does not exist.
        IsADirectoryError
            ``path`` is a folder.
        """
        path = Path(os.fspath(path))
        if path.is_dir():
            raise IsADirectoryError(f"cannot save the solution to {path}: it is a folder")
        if not path.parent.is_dir():
            raise FileNotFoundError(f"cannot save the solution to {path}: folder {path.parent} does not exist")
        arrays = self.as_arrays()
        with open(path, "wb") as f:
            np.savez_compressed(f, **arrays)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Solution":
        """Read a solution written by :meth:`save`.

        Its ``cost``, ``status``, ``stats``, ``verification``, nodes, costate and
        extras equal the saved solution's, and so do ``state_at`` and
        ``control_at`` to rounding (:meth:`from_arrays`). ``ocp`` is None, so it
        cannot be verified again, but it serves as a guess, a table or a plot. A
        saved :class:`~methods.phases.MultiPhaseSolution` loads as one.

        Raises
        ------
        FileNotFoundError
            No file at ``path``.
        ValueError
            The file is not a saved Solution (not an npz, or without its metadata).
        """
        path = Path(os.fspath(path))
        if not path.is_file():
            raise FileNotFoundError(f"no saved solution at {path}")
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        except Exception as exc:  # not an npz: BadZipFile, a pickle, a truncated member, ...
            raise ValueError(f"{path} is not a saved Solution: {type(exc).__name__}: {exc}") from None
        try:
            return cls.from_arrays(arrays)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None


def _short(text: str, limit: int = 60) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _options_text(options: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in options.items())


def _evaluate(fn, t, t_final, t_initial=0.0):
    scalar = np.ndim(t) == 0
    slack = 1e-12 * max(1.0, t_final)
    outside = (
        f"`t` must lie in [0, t_final] = [0, {t_final}] s"
        if t_initial == 0.0
        else f"`t` must lie in [t_initial, t_final] = [{t_initial}, {t_final}] s"
    )
    point = getattr(fn, "point", None)
    if scalar and point is not None:  # re-integration's case: one time per call
        tt = float(t)
        if not t_initial - slack <= tt <= t_final + slack:
            raise ValueError(outside)
        return point(min(max(tt, t_initial), t_final))
    ts = np.atleast_1d(np.asarray(t, dtype=float))
    lo, hi = ts.min(initial=t_initial), ts.max(initial=t_initial)
    if not (t_initial - slack <= lo and hi <= t_final + slack):
        raise ValueError(outside)
    if lo < t_initial or hi > t_final:
        ts = np.clip(ts, t_initial, t_final)
    out = np.asarray(fn(ts), dtype=float).reshape(ts.size, -1)
    return out[0] if scalar else out
