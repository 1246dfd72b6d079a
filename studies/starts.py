"""Perturbed initial guesses for the searches that look for a better local optimum.

A local solver started from the straight line finds one local optimum; the sweeps
(:mod:`studies.case`) and the feasibility analyses (:mod:`studies.feasibility`)
also start it from perturbed guesses, drawn from a seeded generator so that a run is
reproducible. One generator serves both.
"""

from __future__ import annotations

import numpy as np

__all__ = ["perturbed_guess", "BUMPS"]

#: Sine modes of the state perturbation.
BUMPS = 3


def perturbed_guess(ocp, rng: np.random.Generator, t_final: float | None = None, amplitude: float = 1.0) -> dict:
    """The straight-line guess plus a random smooth bump that vanishes at both ends.

    Parameters
    ----------
    ocp : methods.OCP
    rng : numpy.random.Generator
        The seeded source of the bump's coefficients (``BUMPS`` sine modes a state,
        each normal with standard deviation ``amplitude``).
    t_final : float, optional
        Horizon of the guess in s; default ``ocp.t_final``, or ``ocp.t_final_guess``
        (then the midpoint of ``t_final_bounds``) for a free final time.
    amplitude : float
        Scale of the bump in the states' own units (rad for the hopper); default 1.

    Returns
    -------
    dict
        A ``guess`` for :func:`methods.solve`: ``x(t)``, ``u(t)`` and, for a free
        final time, ``t_final``. The controls are one Gauss-Newton step from ``u = 0``
        towards reproducing the perturbed states' slope (exact for control-affine
        dynamics such as the hopper's, whose controls are joint rates), clipped into
        ``u_bounds``: a guess whose controls contradict its states costs IPOPT many
        short steps.
    """
    from methods.guess import Guess

    tf = t_final if t_final is not None else ocp.t_final
    if tf is None:
        tf = ocp.t_final_guess if ocp.t_final_guess is not None else 0.5 * sum(ocp.t_final_bounds)
    tf = float(tf)
    line_x, _ = Guess.straight_line(ocp, tf)
    coef = rng.normal(scale=amplitude, size=(BUMPS, ocp.n_x))
    modes = np.arange(1, BUMPS + 1) * np.pi
    ulo, uhi = (np.asarray(v, dtype=float) for v in ocp.u_bounds)
    fns, p = ocp.functions(), ocp.parameter_vector
    x_line_slope = (line_x(tf)[0] - line_x(0.0)[0]) / tf

    def x(t):
        s = np.atleast_1d(np.asarray(t, dtype=float)) / tf
        return line_x(t) + np.sin(np.outer(s, modes)) @ coef

    def u(t):
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        xdot = x_line_slope + (np.cos(np.outer(ts / tf, modes)) * (modes / tf)) @ coef
        out = np.zeros((ts.size, ocp.n_u))
        u0 = np.clip(np.zeros(ocp.n_u), ulo, uhi)
        for k, (tk, xk) in enumerate(zip(ts, x(ts))):
            B = np.asarray(fns.f_u(tk, xk, u0, p)).reshape(ocp.n_x, ocp.n_u)
            r = xdot[k] - np.asarray(fns.f(tk, xk, u0, p)).ravel()
            out[k] = u0 + np.linalg.lstsq(B, r, rcond=None)[0]
        return np.clip(out, ulo, uhi)

    guess = {"x": x, "u": u}
    if ocp.t_final is None:
        guess["t_final"] = tf
    return guess
