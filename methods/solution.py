"""What every method returns: :class:`Solution`, and its independent :class:`Verification`."""

from __future__ import annotations

import collections
import dataclasses
import functools
import html
import math
import os
from pathlib import Path
from typing import Callable

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from . import solution_file
from .ocp import NumericFunction
from .outcome import Outcome, outcome_of
from .solution_file import ProblemInfo

__all__ = [
    "Solution",
    "Verification",
    "verify",
    "reintegrate",
    "ReintegrationError",
    "INTEGRATORS",
    "clear_integrator_cache",
]

#: The default rows of :meth:`Solution.plot` (states, controls, costate).
PLOT_KINDS = ("x", "u", "costate")
#: Tolerances of the re-integration, relative and absolute (both integrators).
REINTEGRATION_TOL = 1e-10

#: The re-integrators :func:`verify` offers: CasADi's CVODES (compiled, the default)
#: and ``scipy.integrate.solve_ivp``'s DOP853 (Python, one control evaluation per stage).
INTEGRATORS = ("cvodes", "scipy")

#: The CVODES path feeds each piece's control to the integrator as a Chebyshev series
#: fitted through the interpolant; it is used only where that series reproduces
#: ``control_at`` on the comparison grid within this, relative to ``max(1, |u|)``
#: (exact polynomials agree to round-off, about 1e-13). Elsewhere the piece falls back
#: to scipy.
CONTROL_FIT_TOL = 1e-10


@dataclasses.dataclass
class Verification:
    """An independent check of a solution by re-integrating its own control.

    Attributes
    ----------
    terminal_error : float
        ``max_i |x_reint(t_f) - x(t_f)|``: the re-integrated final state against the
        method's final state (state units, e.g. rad).
    boundary_error : float
        ``max_i |x_reint(t_f) - x_final|`` over the fixed entries of ``x_final``
        (0 when none is fixed).
    max_state_deviation : float
        Largest ``|x_reint(t) - state_at(t)|`` over the nodes and a dense grid.
    cost_reintegrated : float
        The objective recomputed along the re-integration (adaptive quadrature of the
        running cost as an extra state, plus the terminal cost).
    cost_error : float
        ``|cost_reintegrated - cost| / max(1, |cost|)``.
    invariant_drift : dict of str to float
        Largest ``|residual|`` of each of the OCP's invariants along the
        re-integration (for the hopper ``angular_momentum``: ``max |mu(t) - P0|`` in
        kg m^2/s, computed from the absolute link velocities).
    path_violation : float
        Largest ``max(0, -g(t))`` of the path constraints along the re-integration,
        with the applied control (units of ``g``, absolute).
    state_bound_violation : float
        Largest excursion of the re-integrated state outside ``x_bounds``, each divided
        by ``max(1, |bound|)``: absolute for bounds up to 1 in magnitude, relative to
        the bound above.
    control_overshoot : float
        Largest excursion of the method's own ``control_at`` outside ``u_bounds`` on
        the dense grid, divided by ``max(1, |bound|)`` (reported, not gated: the
        re-integration applies the clipped control, so what an overshoot costs shows in
        the terminal, boundary, deviation and cost figures).
    tol : float
        The tolerance of the terminal and boundary errors, the cost error, the
        invariants' drift, the path violation and the state-bound violation.
    deviation_tol : float
        The tolerance of ``max_state_deviation``. It is separate because between
        nodes an interpolant is less accurate than at them, most where a saturated
        control has a kink, while what a plan must get right is where it ends and
        what it costs.
    passed : bool
        All gated figures are within their tolerances and the integrator succeeded.
    message : str
        What failed, or ``"ok"``.
    reintegration : str
        Which integrator re-integrated: ``"cvodes"``, ``"scipy"``, or ``"cvodes+scipy"``
        where some pieces' controls are not polynomials CVODES can be fed exactly (see
        :func:`reintegrate`).
    """

    terminal_error: float
    boundary_error: float
    max_state_deviation: float
    cost_reintegrated: float
    cost_error: float
    invariant_drift: dict
    path_violation: float
    state_bound_violation: float
    control_overshoot: float
    tol: float
    deviation_tol: float
    passed: bool
    message: str
    reintegration: str = "scipy"

    def as_dict(self) -> dict:
        """Flat dict of the figures (invariants as ``drift_<name>``)."""
        d = dataclasses.asdict(self)
        drift = d.pop("invariant_drift")
        d.update({f"drift_{k}": v for k, v in drift.items()})
        return d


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
        (one :class:`methods.refinement.MeshStep` per solve, as a dict),
        ``mesh_outcome`` (a :class:`methods.refinement.MeshOutcome` value),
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

    def state_at(self, t):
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

    def control_at(self, t):
        """The method's own control interpolant (shapes as :meth:`state_at`)."""
        return _evaluate(self.control_interpolant, t, self.t_final, self.t_initial)

    def summary(self) -> str:
        """A few lines for a terminal: status, cost, verification, timing."""
        v = self.verification
        lines = [
            f"method        {self.method}  ({_options_text(self.stats.get('options', {}))})",
            f"status        {self.status}  (success={self.success}, verified={self.verified})",
            f"cost J        {self.cost:.10g}",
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
            ("converged", self.success),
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

    def to_dataframe(self, dense=False):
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

    def to_pandas(self, dense=False):
        """:meth:`to_dataframe`, under the name python-control's results use."""
        return self.to_dataframe(dense)

    def plot(self, ax=None, which=PLOT_KINDS):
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
    def from_arrays(cls, arrays) -> "Solution":
        """The Solution of :meth:`as_arrays`'s arrays (a dict or an open npz file).

        Its ``ocp`` is None (``problem`` keeps the names and bounds); its
        ``state_at`` and ``control_at`` are the resampled interpolants, equal to the
        original's at the nodes and breakpoints and, between them, within about
        ``meta["fit_error"]`` (relative to max(1, |value|); 1e-16 to 1e-13 for the
        methods' interpolants).

        Raises
        ------
        ValueError
            Arrays that are not a saved Solution, or of a newer format version.
        """
        fields = solution_file.read(arrays)
        v = fields.pop("verification")
        return cls(**fields, verification=None if v is None else Verification(**v))

    def save(self, path) -> Path:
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
    def load(cls, path) -> "Solution":
        """Read a solution written by :meth:`save`.

        Its ``cost``, ``status``, ``stats``, ``verification``, nodes, costate and
        extras equal the saved solution's, and so do ``state_at`` and
        ``control_at`` to rounding (:meth:`from_arrays`). ``ocp`` is None, so it
        cannot be verified again, but it serves as a guess, a table or a plot.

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


def verify(
    sol: Solution, tol: float = 1e-6, deviation_tol: float = 1e-4, dense: int = 40, integrator: str = "cvodes"
) -> Verification:
    """Re-integrate the dynamics with the control an actuator would apply, and compare.

    Parameters
    ----------
    sol : Solution
        Its ``control_at``, clipped to the OCP's ``u_bounds`` (the applied control),
        drives the re-integration; ``breakpoints`` (segment or interval boundaries,
        where the control may jump) split the integration so the integrator never
        steps across a discontinuity.
    tol : float
        Tolerance of the terminal, boundary, cost, invariant, path and state-bound
        figures (see :class:`Verification` for each one's scale).
    deviation_tol : float
        Tolerance of the largest state deviation (state units).
    dense : int
        Comparison points per piece between breakpoints, at least; three more are
        added between each pair of the method's nodes, so the bounds are checked
        between nodes too.
    integrator : {"cvodes", "scipy"}
        ``"cvodes"`` (default): CasADi's CVODES, compiled, on each piece between
        breakpoints with the control as a polynomial (:func:`reintegrate`);
        ``"scipy"``: ``scipy.integrate.solve_ivp``'s DOP853, which calls
        ``control_at`` at every stage. Both at rtol = atol = 1e-10.

    Returns
    -------
    Verification

    Raises
    ------
    ValueError
        ``sol`` has no OCP (one read by :meth:`Solution.load`).

    Notes
    -----
    The augmented system ``[dx/dt, dJ/dt] = [f(t, x, u(t)), L(t, x, u(t))]`` is
    integrated piece by piece from the method's initial state (at ``sol.t_initial``:
    0, or a phase's start), so the cost is
    recomputed by adaptive quadrature. A polynomial control (the pseudospectral
    family, Hermite-Simpson) can overshoot its bound between nodes where the optimal
    control saturates; clipping it changes the trajectory, and the solution then
    verifies only if the change stays within the tolerances. Segment breaks at the
    switching times, which ``mesh="adaptive"`` places, remove the overshoot.
    """
    if integrator not in INTEGRATORS:
        raise ValueError(f"`integrator` must be one of {INTEGRATORS}, got {integrator!r}")
    ocp = sol.ocp
    if ocp is None:
        raise ValueError("`sol` has no OCP (a loaded Solution keeps none), so it cannot be re-integrated")
    fns = ocp.functions()
    p = ocp.parameter_vector
    n_x = ocp.n_x
    tf = sol.t_final
    ulo, uhi = (np.asarray(b, dtype=float) for b in ocp.u_bounds)

    t0 = sol.t_initial  # a later phase of a multi-phase problem starts after 0
    bps = np.unique(np.concatenate([[t0, tf], np.asarray(sol.breakpoints if sol.breakpoints is not None else [])]))
    bps = bps[(bps >= t0) & (bps <= tf)]
    pieces = [
        (a, b, _comparison_grid(a, b, sol.t, dense)) for a, b in zip(bps[:-1], bps[1:]) if b - a > 1e-14 * max(1.0, tf)
    ]
    why = "" if pieces else "re-integration produced no points"
    t_check, x_check, used = [], [], set()
    if pieces:
        try:
            t_check, x_check, used = reintegrate(sol, np.concatenate([sol.x[0], [0.0]]), pieces, integrator)
        except ReintegrationError as exc:
            why = f"re-integration failed: {exc}"
    reintegration = "+".join(k for k in INTEGRATORS if k in used) or integrator
    if why:
        nan = math.nan
        return Verification(
            nan,
            nan,
            nan,
            nan,
            nan,
            {k: nan for k in fns.invariants},
            nan,
            nan,
            nan,
            tol,
            deviation_tol,
            False,
            why,
            reintegration,
        )

    tt = np.concatenate(t_check)
    zz = np.vstack(x_check)
    xx = zz[:, :n_x]
    u_own = sol.control_at(tt)
    uu = np.clip(u_own, ulo, uhi)
    x_end = zz[-1, :n_x]
    terminal_error = float(np.max(np.abs(x_end - sol.x[-1])))
    fixed = [i for i, v in enumerate(ocp.x_final) if v is not None]
    boundary_error = float(max((abs(x_end[i] - ocp.x_final[i]) for i in fixed), default=0.0))
    deviation = float(np.max(np.abs(xx - sol.state_at(tt))))
    cost_re = float(zz[-1, n_x] + float(fns.M(tf, x_end, p)))
    cost_error = abs(cost_re - sol.cost) / max(1.0, abs(sol.cost)) if math.isfinite(sol.cost) else math.inf

    def along(fn):
        # A mapped function evaluates at all points in one call.
        return np.asarray(
            _mapped(fn, tt.size)(
                tt,
                xx.T,
                np.atleast_2d(uu.T) if ocp.n_u else np.zeros((0, tt.size)),
                np.repeat(p[:, None], tt.size, axis=1),
            )
        )

    drift = {k: float(np.max(np.abs(along(fn)))) for k, fn in fns.invariants.items()}
    path_violation = float(max(0.0, -np.min(along(fns.g)))) if fns.n_g else 0.0
    xlo, xhi = (np.asarray(b, dtype=float) for b in ocp.x_bounds)
    state_bound_violation = _bound_excursion(xx, xlo, xhi)
    overshoot = _bound_excursion(u_own, ulo, uhi) if ocp.n_u else 0.0

    gated = {
        "terminal error": (terminal_error, tol),
        "boundary error": (boundary_error, tol),
        "state deviation": (deviation, deviation_tol),
        "cost error": (cost_error, tol),
        "path violation": (path_violation, tol),
        "state bound violation": (state_bound_violation, tol),
        **{f"{k} drift": (d, tol) for k, d in drift.items()},
    }
    failed = [f"{k} {v:.2e} > {lim:.0e}" for k, (v, lim) in gated.items() if not v <= lim]
    return Verification(
        terminal_error=terminal_error,
        boundary_error=boundary_error,
        max_state_deviation=deviation,
        cost_reintegrated=cost_re,
        cost_error=cost_error,
        invariant_drift=drift,
        path_violation=path_violation,
        state_bound_violation=state_bound_violation,
        control_overshoot=overshoot,
        tol=tol,
        deviation_tol=deviation_tol,
        passed=not failed,
        message="ok" if not failed else "failed: " + "; ".join(failed),
        reintegration=reintegration,
    )


class ReintegrationError(RuntimeError):
    """The re-integration of a piece failed (the integrator's own message)."""


def reintegrate(
    sol: Solution, z0, pieces, integrator: str = "cvodes", tol: float = REINTEGRATION_TOL, with_cost: bool = True
):
    """Integrate ``sol``'s dynamics with its applied control over consecutive pieces.

    Parameters
    ----------
    sol : Solution
        Its ``control_at`` clipped to ``u_bounds`` is the control.
    z0 : array_like
        State at the first piece's start (``n_x`` values, plus the running cost's
        integral so far when ``with_cost``).
    pieces : list of (a, b, t_eval)
        Consecutive intervals ``[a, b]`` (s), each free of breakpoints inside, so
        the control is smooth on it (where it jumps at ``b``, its left limit is
        applied), and increasing output times ``t_eval`` from ``a`` to ``b``
        included. Each piece starts from the previous one's end state.
    integrator : {"cvodes", "scipy"}
    tol : float
        Relative and absolute tolerance.
    with_cost : bool
        Integrate the running cost as an extra state.

    Returns
    -------
    t : list of ndarray
        Per piece, the output times (``t_eval``; for CVODES, whose output grid is
        normalised to ``[0, 1]``, to within 1e-12 of the piece's length).
    z : list of ndarray
        Per piece, the states at those times, shape (len(t_eval), len(z0)).
    used : set of str
        The integrators that ran: ``"cvodes"``, ``"scipy"`` (asked for, or a
        piece's control is not a polynomial CVODES can be fed exactly).

    Raises
    ------
    ReintegrationError
        An integrator failed or produced non-finite values.

    Notes
    -----
    CVODES (Adams, functional iteration: the flight dynamics are not stiff) runs in
    normalised time ``tau = (t - a) / (b - a)`` with ``dz/dtau = (b - a) [f, L]``; the
    control is ``clip(sum_k c_k T_k(2 tau - 1), u_lo, u_hi)``, a Chebyshev series whose
    coefficients ``c_k`` interpolate ``control_at`` at ``d + 1`` Chebyshev points, ``d``
    one less than the method's nodes in ``[a, b]`` (every method's control on a piece
    is a polynomial of at most that degree). The series is used only where it
    reproduces ``control_at`` on ``t_eval`` inside the piece within
    :data:`CONTROL_FIT_TOL`, so the integrator sees the solution's own interpolant, not
    an approximation of it; other pieces go to scipy. The coefficients, the piece, the
    bounds and the OCP's parameters are integrator parameters, so one compiled
    integrator serves every piece with the same normalised output grid and degree
    (consecutive ones in one call), across solves of one OCP structure
    (:func:`clear_integrator_cache`).
    """
    ocp = sol.ocp
    z = np.asarray(z0, dtype=float)
    plan = _cvodes_plan(sol, pieces) if integrator == "cvodes" else [None] * len(pieces)
    out_t, out_z, used = [], [], set()
    i = 0
    while i < len(pieces):
        if plan[i] is None:
            a, b, t_eval = pieces[i]
            t, zz = _scipy_piece(sol, z, a, b, np.asarray(t_eval, dtype=float), tol, with_cost)
            out_t.append(t)
            out_z.append(zz)
            used.add("scipy")
            z, i = zz[-1], i + 1
            continue
        key = plan[i][0]
        j = i + 1
        while j < len(pieces) and plan[j] is not None and plan[j][0] == key:
            j += 1
        F = _cvodes(ocp, key, tol, with_cost, j - i)
        try:
            zf = np.asarray(F(z, np.column_stack([plan[k][1] for k in range(i, j)])))
        except RuntimeError as exc:
            raise ReintegrationError(f"CVODES: {str(exc).strip().splitlines()[-1][:200]}") from None
        if not np.all(np.isfinite(zf)):
            raise ReintegrationError("CVODES produced non-finite states")
        m = len(key[1])
        for k in range(i, j):
            a, h = pieces[k][0], pieces[k][1] - pieces[k][0]
            zk = np.vstack([z, zf[:, (k - i) * m : (k - i + 1) * m].T])
            out_t.append(a + np.concatenate([[0.0], key[1]]) * h)
            out_z.append(zk)
            z = zk[-1]
        used.add("cvodes")
        i = j
    return out_t, out_z, used


def _scipy_piece(sol, z0, a, b, t_eval, tol, with_cost):
    """One piece of :func:`reintegrate` by ``solve_ivp`` (DOP853)."""
    ocp = sol.ocp
    fns = ocp.functions()
    fn = NumericFunction(fns.fL if with_cost else fns.f)
    p = ocp.parameter_vector
    ulo, uhi = (np.asarray(v, dtype=float) for v in ocp.u_bounds)
    end = np.nextafter(b, a)

    def rhs(t, z):
        # The control's left limit at the piece's end: DOP853's last stage sits on the
        # breakpoint, where a jumping control already holds the next piece's value.
        return fn(t, z[: ocp.n_x], np.clip(sol.control_at(min(t, end)), ulo, uhi), p)

    try:
        r = solve_ivp(rhs, (a, b), z0, method="DOP853", t_eval=t_eval, rtol=tol, atol=tol)
    except Exception as exc:  # a control interpolant that produced NaN, say
        raise ReintegrationError(str(exc)) from None
    if not r.success or not np.all(np.isfinite(r.y)):
        raise ReintegrationError(r.message)
    return r.t, r.y.T


def _cvodes_plan(sol: Solution, pieces) -> list:
    """Per piece, ``((degree, tau_out), parameters)`` of its CVODES call, or None
    where the Chebyshev series does not reproduce the control (see
    :func:`reintegrate`). One ``control_at`` call serves every piece, and the pieces
    of one degree are fitted and checked together."""
    ocp = sol.ocp
    n_u, n = ocp.n_u, len(pieces)
    nodes = np.sort(np.asarray(sol.t, dtype=float))
    a = np.array([pc[0] for pc in pieces], dtype=float)
    b = np.array([pc[1] for pc in pieces], dtype=float)
    h = b - a
    degrees = np.maximum(0, np.searchsorted(nodes, b, side="right") - np.searchsorted(nodes, a, side="left") - 1)
    grids = [np.asarray(pc[2], dtype=float) for pc in pieces]
    coefs = [np.zeros((d + 1, 0)) for d in degrees]
    good = np.ones(n, dtype=bool)
    if n_u:
        samples = [a[k] + (_chebyshev_points(int(degrees[k])) + 1) / 2 * h[k] for k in range(n)]
        inner = [g[1:-1] for g in grids]
        with np.errstate(all="ignore"):
            values = sol.control_at(np.concatenate(samples + inner))
        cut = np.cumsum([x.size for x in samples] + [x.size for x in inner])[:-1]
        parts = np.split(values, cut)
        for d in np.unique(degrees):
            ks = np.flatnonzero(degrees == d)
            d = int(d)
            S = np.stack([parts[k] for k in ks])  # (G, d + 1, n_u)
            C = np.einsum("ij,gjn->gin", _chebyshev_inverse(d), S)  # (G, d + 1, n_u)
            counts = np.array([inner[k].size for k in ks])
            pid = np.repeat(np.arange(ks.size), counts)
            t_in = np.concatenate([inner[k] for k in ks])
            own = np.concatenate([parts[n + k] for k in ks]) if t_in.size else np.zeros((0, n_u))
            with np.errstate(all="ignore"):
                x = np.clip(2 * (t_in - a[ks][pid]) / h[ks][pid] - 1, -1.0, 1.0)
                V = np.cos(np.arccos(x)[:, None] * np.arange(d + 1))  # T_j(x), (M, d + 1)
                err = np.abs(np.einsum("mj,mjn->mn", V, C[pid]) - own).max(axis=1, initial=0.0)
                worst = np.zeros(ks.size)
                np.maximum.at(worst, pid, err)
                scale = np.maximum(1.0, np.abs(S).max(axis=(1, 2)))
            ok = np.isfinite(C).all(axis=(1, 2)) & (worst <= CONTROL_FIT_TOL * scale)
            good[ks] = ok
            for g, k in enumerate(ks):
                coefs[k] = C[g]
    tail = np.concatenate(
        [np.asarray(ocp.u_bounds[0], dtype=float), np.asarray(ocp.u_bounds[1], dtype=float), ocp.parameter_vector]
    )
    plan = []
    for k in range(n):
        if not good[k]:
            plan.append(None)
            continue
        tau = np.round((grids[k][1:] - a[k]) / h[k], 12)
        tau[-1] = 1.0
        plan.append(((int(degrees[k]), tuple(tau)), np.concatenate([coefs[k].ravel(), [a[k], h[k]], tail])))
    return plan


@functools.lru_cache(maxsize=None)
def _chebyshev_points(d: int) -> np.ndarray:
    """The ``d + 1`` Chebyshev points of the first kind on [-1, 1]."""
    return np.cos(np.pi * (np.arange(d + 1) + 0.5) / (d + 1))


@functools.lru_cache(maxsize=None)
def _chebyshev_inverse(d: int) -> np.ndarray:
    """Values at :func:`_chebyshev_points` to Chebyshev coefficients (degree ``d``)."""
    return np.linalg.inv(np.polynomial.chebyshev.chebvander(_chebyshev_points(d), d))


#: Compiled re-integrators by (OCP structure, degree and normalised output grid,
#: tolerance, with cost, pieces a call), least recently used first out.
_INTEGRATOR_CACHE: "collections.OrderedDict[tuple, tuple]" = collections.OrderedDict()
_INTEGRATOR_CACHE_SIZE = 256


def clear_integrator_cache() -> None:
    """Empty the cache of compiled CVODES re-integrators."""
    _INTEGRATOR_CACHE.clear()


def _cvodes(ocp, piece_key: tuple, tol: float, with_cost: bool, count: int) -> ca.Function:
    """``F(z0, par) -> z``: ``count`` consecutive pieces of :func:`reintegrate` in one
    call (``par`` one column a piece; ``z`` the states at every piece's ``tau_out``,
    side by side), built once per key."""
    key = (ocp.structure_key, piece_key, tol, with_cost, count)
    hit = _INTEGRATOR_CACHE.get(key)
    if hit is not None:
        _INTEGRATOR_CACHE.move_to_end(key)
        return hit[1]
    degree, tau_out = piece_key
    if count > 1:
        one = _cvodes(ocp, piece_key, tol, with_cost, 1)
        z0, pp = ca.MX.sym("z0", one.size1_in(0)), ca.MX.sym("par", one.size1_in(1))
        zs = one(z0, pp)
        step = ca.Function("step", [z0, pp], [zs[:, -1], zs])
        F = step.mapaccum("pieces", count)
        z0, pp = ca.MX.sym("z0", one.size1_in(0)), ca.MX.sym("par", one.size1_in(1), count)
        F = ca.Function("pieces", [z0, pp], [F(z0, pp)[1]])
    else:
        fns = ocp.functions()
        n_x, n_u = ocp.n_x, ocp.n_u
        tau, a, h = ca.SX.sym("tau"), ca.SX.sym("a"), ca.SX.sym("h")
        z = ca.SX.sym("z", n_x + (1 if with_cost else 0))
        c = ca.SX.sym("c", n_u * (degree + 1))
        lo, hi, p = ca.SX.sym("lo", n_u), ca.SX.sym("hi", n_u), ca.SX.sym("p", len(ocp.parameters))
        s = 2 * tau - 1
        T = [ca.SX(1.0), s]
        for _ in range(2, degree + 1):
            T.append(2 * s * T[-1] - T[-2])
        # c holds the (degree + 1, n_u) coefficients row by row: column-major (n_u, degree + 1).
        u = (
            ca.fmin(ca.fmax(ca.reshape(c, n_u, degree + 1) @ ca.vertcat(*T[: degree + 1]), lo), hi)
            if n_u
            else ca.SX(0, 1)
        )
        rhs = (fns.fL if with_cost else fns.f)(a + h * tau, z[:n_x], u, p)
        par = ca.vertcat(c, a, h, lo, hi, p)
        intg = ca.integrator(
            "reintegrate",
            "cvodes",
            {"x": z, "t": tau, "p": par, "ode": h * rhs},
            0.0,
            list(tau_out),
            {
                "abstol": tol,
                "reltol": tol,
                "linear_multistep_method": "adams",
                "nonlinear_solver_iteration": "functional",
                "disable_internal_warnings": True,
            },
        )
        z0, pp = ca.MX.sym("z0", z.shape[0]), ca.MX.sym("par", par.shape[0])
        F = ca.Function("piece", [z0, pp], [intg(x0=z0, p=pp)["xf"]])
    _INTEGRATOR_CACHE[key] = (ocp.functions(), F)  # keeps the OCP, so the ids in the key, alive
    if len(_INTEGRATOR_CACHE) > _INTEGRATOR_CACHE_SIZE:
        _INTEGRATOR_CACHE.popitem(last=False)
    return F


#: ``fn.map(n)`` by ``(id(fn), n)`` (building a map costs more than evaluating it);
#: the value keeps ``fn`` alive, so its id is not reused.
_MAP_CACHE: "collections.OrderedDict[tuple, tuple]" = collections.OrderedDict()


def _mapped(fn: ca.Function, n: int) -> ca.Function:
    key = (id(fn), n)
    hit = _MAP_CACHE.get(key)
    if hit is None:
        hit = _MAP_CACHE[key] = (fn, fn.map(n))
        if len(_MAP_CACHE) > _INTEGRATOR_CACHE_SIZE:
            _MAP_CACHE.popitem(last=False)
    else:
        _MAP_CACHE.move_to_end(key)
    return hit[1]


def _comparison_grid(a: float, b: float, nodes: np.ndarray, dense: int) -> np.ndarray:
    """Times in [a, b] where the re-integration is compared with the solution: an even
    grid of ``dense + 2`` points, the method's nodes inside, and three points between
    each pair of those nodes (where an interpolant overshoots, if it does)."""
    inside = nodes[(nodes >= a) & (nodes <= b)]
    knots = np.unique(np.concatenate([[a, b], inside]))
    between = (knots[:-1, None] + np.diff(knots)[:, None] * np.array([0.25, 0.5, 0.75])).ravel()
    return np.unique(np.concatenate([np.linspace(a, b, dense + 2), knots, between]))


def _bound_excursion(values: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """Largest ``max(lo - v, v - hi, 0)`` over rows and columns, each column's divided
    by ``max(1, |bound|)`` (infinite bounds never bind)."""
    with np.errstate(invalid="ignore"):
        below = np.where(np.isfinite(lo), (lo - values) / np.maximum(1.0, np.abs(lo)), 0.0)
        above = np.where(np.isfinite(hi), (values - hi) / np.maximum(1.0, np.abs(hi)), 0.0)
    return float(max(0.0, np.max(below, initial=0.0), np.max(above, initial=0.0)))
