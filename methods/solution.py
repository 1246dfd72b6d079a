"""What every method returns: :class:`Solution`, and its independent :class:`Verification`."""

from __future__ import annotations

import dataclasses
import html
import math
import os
from pathlib import Path
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from . import solution_file
from .ocp import NumericFunction
from .solution_file import ProblemInfo

__all__ = ["Solution", "Verification", "verify"]

#: The default rows of :meth:`Solution.plot` (states, controls, costate).
PLOT_KINDS = ("x", "u", "costate")
#: Tolerances of the re-integration (scipy.integrate.solve_ivp), relative and absolute.
REINTEGRATION_TOL = 1e-10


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
        The solver's own status text (e.g. IPOPT's ``Infeasible_Problem_Detected``).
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
        was reused), ``verify_time_s``, ``iterations``, ``n_variables``,
        ``n_constraints``, ``method`` and ``options``, and where available the
        solver's own time ``solver_time_s``.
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
        return _evaluate(self.state_interpolant, t, self.t_final)

    def control_at(self, t):
        """The method's own control interpolant (shapes as :meth:`state_at`)."""
        return _evaluate(self.control_interpolant, t, self.t_final)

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
            lines += [f"  state bound violation {v.state_bound_violation:.3e}",
                      f"  control overshoot     {v.control_overshoot:.3e}  (of control_at; the applied "
                      "control is clipped)"]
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
        figures = [v.terminal_error, v.boundary_error, v.cost_error, v.max_state_deviation, v.path_violation,
                   v.state_bound_violation, *v.invariant_drift.values()]
        return float(max(figures, key=lambda e: math.inf if math.isnan(e) else e))

    def __repr__(self) -> str:
        status = "" if self.success else f", status={_short(self.status)!r}"
        return (f"Solution(method={self.method!r}, converged={self.success}, verified={self.verified}, "
                f"cost={self.cost:.10g}, t_final={self.t_final:.6g} s, nodes={len(self.t)}, "
                f"max_error={self.max_error():.2e}{status})")

    def _repr_html_(self) -> str:
        v = self.verification
        rows = [("method", self.method), ("status", self.status), ("converged", self.success),
                ("verified", self.verified), ("cost J", f"{self.cost:.10g}"), ("t_final", f"{self.t_final:.6g} s"),
                ("nodes", len(self.t)), ("states", ", ".join(self.state_names)),
                ("controls", ", ".join(self.control_names) or "none"),
                ("verification", v.message if v is not None else "not run"),
                ("max error", f"{self.max_error():.2e}"),
                ("solve time", f"{self.stats.get('solve_time_s', math.nan):.3g} s")]
        body = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th><td style='text-align:left'>"
                       f"{html.escape(str(val))}</td></tr>" for k, val in rows)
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
            lam = None if self.costate is None else np.column_stack(
                [np.interp(t, self.t, self.costate[:, i]) for i in range(self.costate.shape[1])])
        else:
            t, x, u, lam = self.t, self.x, self.u, self.costate
        columns = {"t": t}
        columns.update(zip(self.state_names, np.asarray(x, dtype=float).T))
        columns.update(zip(self.control_names, np.asarray(u, dtype=float).reshape(len(t), -1).T))
        if lam is not None:
            columns.update(zip((f"lambda_{n}" for n in self.state_names), np.asarray(lam, dtype=float).T))
        names = ["t", *self.state_names, *self.control_names,
                 *((f"lambda_{n}" for n in self.state_names) if lam is not None else ())]
        if len(set(names)) != len(names):
            clash = sorted({n for n in names if names.count(n) > 1})
            raise ValueError(f"column names clash: {clash}; give the OCP distinct `state_names` and `control_names`")
        return pd.DataFrame(columns)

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
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _options_text(options: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in options.items())


def _evaluate(fn, t, t_final):
    scalar = np.ndim(t) == 0
    slack = 1e-12 * max(1.0, t_final)
    outside = f"`t` must lie in [0, t_final] = [0, {t_final}] s"
    point = getattr(fn, "point", None)
    if scalar and point is not None:  # re-integration's case: one time per call
        tt = float(t)
        if not -slack <= tt <= t_final + slack:
            raise ValueError(outside)
        return point(min(max(tt, 0.0), t_final))
    ts = np.atleast_1d(np.asarray(t, dtype=float))
    lo, hi = ts.min(initial=0.0), ts.max(initial=0.0)
    if not (-slack <= lo and hi <= t_final + slack):
        raise ValueError(outside)
    if lo < 0 or hi > t_final:
        ts = np.clip(ts, 0.0, t_final)
    out = np.asarray(fn(ts), dtype=float).reshape(ts.size, -1)
    return out[0] if scalar else out


def verify(sol: Solution, tol: float = 1e-6, deviation_tol: float = 1e-4, dense: int = 40) -> Verification:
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
    integrated by ``scipy.integrate.solve_ivp`` (DOP853, rtol = atol = 1e-10) from
    the method's initial state, so the cost is recomputed by adaptive quadrature.
    A polynomial control (the pseudospectral family, Hermite-Simpson) can overshoot
    its bound between nodes where the optimal control saturates; clipping it changes
    the trajectory, and the solution then verifies only if the change stays within
    the tolerances. Segment breaks at the switching times, which ``mesh="adaptive"``
    places, remove the overshoot.
    """
    ocp = sol.ocp
    if ocp is None:
        raise ValueError("`sol` has no OCP (a loaded Solution keeps none), so it cannot be re-integrated")
    fns = ocp.functions()
    p = ocp.parameter_vector
    n_x = ocp.n_x
    tf = sol.t_final
    fL = NumericFunction(fns.fL)
    ulo, uhi = (np.asarray(b, dtype=float) for b in ocp.u_bounds)

    def applied(t):
        return np.clip(sol.control_at(t), ulo, uhi)

    def rhs(t, z, end):
        # The control's left limit at the piece's end: DOP853's last stage sits on the
        # breakpoint, where a jumping control already holds the next piece's value.
        return fL(t, z[:n_x], applied(min(t, end)), p)

    bps = np.unique(np.concatenate([[0.0, tf], np.asarray(sol.breakpoints if sol.breakpoints is not None else [])]))
    bps = bps[(bps >= 0) & (bps <= tf)]
    z = np.concatenate([sol.x[0], [0.0]])
    ok, why = True, ""
    t_check, x_check = [], []
    for a, b in zip(bps[:-1], bps[1:]):
        if b - a <= 1e-14 * max(1.0, tf):
            continue
        t_eval = _comparison_grid(a, b, sol.t, dense)
        try:
            r = solve_ivp(rhs, (a, b), z, method="DOP853", t_eval=t_eval, args=(np.nextafter(b, a),),
                          rtol=REINTEGRATION_TOL, atol=REINTEGRATION_TOL)
        except Exception as exc:  # a control interpolant that produced NaN, say
            ok, why = False, f"re-integration failed: {exc}"
            break
        if not r.success or not np.all(np.isfinite(r.y)):
            ok, why = False, f"re-integration failed: {r.message}"
            break
        z = r.y[:, -1]
        t_check.append(r.t)
        x_check.append(r.y.T)
    if not ok or not t_check:
        nan = math.nan
        return Verification(nan, nan, nan, nan, nan, {k: nan for k in fns.invariants}, nan, nan, nan,
                            tol, deviation_tol, False, why or "re-integration produced no points")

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
        # map() evaluates a CasADi function at all points in one call.
        return np.asarray(fn.map(tt.size)(tt, xx.T, np.atleast_2d(uu.T) if ocp.n_u else np.zeros((0, tt.size)),
                                           np.repeat(p[:, None], tt.size, axis=1)))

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
        terminal_error=terminal_error, boundary_error=boundary_error, max_state_deviation=deviation,
        cost_reintegrated=cost_re, cost_error=cost_error, invariant_drift=drift,
        path_violation=path_violation, state_bound_violation=state_bound_violation,
        control_overshoot=overshoot, tol=tol, deviation_tol=deviation_tol,
        passed=not failed, message="ok" if not failed else "failed: " + "; ".join(failed),
    )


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
