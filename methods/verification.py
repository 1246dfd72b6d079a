"""Verify a solution independently: re-integrate its applied control and judge the result.

:func:`verify` compares the re-integration with the solution's own states, cost,
boundary values, invariants and bounds; :class:`Verification` holds the figures and
the verdict.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from .reintegrate import INTEGRATORS, ReintegrationError, _mapped, reintegrate

if TYPE_CHECKING:
    from .solution import Solution

__all__ = ["Verification", "verify"]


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
