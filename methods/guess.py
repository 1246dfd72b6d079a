"""Guesses: an initial guess in any accepted form, as functions of time.

:meth:`Guess.from_user` turns what a caller gives ``solve`` (a Solution, a pair of
callables, a dict or None) into one :class:`Guess`; :func:`rescale_time` maps a guess of
one horizon onto another.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Callable

import numpy as np

from .ocp import OCP
from .solution import Solution

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["Guess"]


@dataclasses.dataclass
class Guess:
    """An initial guess as functions of time.

    Attributes
    ----------
    x : callable
        ``x(t) -> (len(t), n_x)`` for an array of times in s.
    u : callable
        ``u(t) -> (len(t), n_u)``.
    t_final : float
        Guess of the final time (the fixed one when it is fixed).
    solution : Solution or None
        The earlier solution the guess came from, if any (``indirect`` reuses its
        costate).
    """

    x: Callable
    u: Callable
    t_final: float
    solution: Solution | None = None

    @classmethod
    def from_user(cls, ocp: OCP, guess: Guess | Solution | tuple | list | dict | None) -> Guess:
        """Accept a Solution, ``(x_fn, u_fn)``, ``{"x":, "u":, "t_final":}`` or None."""
        t_final = ocp.t_final if ocp.t_final is not None else ocp.t_final_guess
        line_x, zero_u = cls.straight_line(ocp, t_final)
        if guess is None:
            return cls(line_x, zero_u, t_final)
        if isinstance(guess, Guess):
            return guess
        if isinstance(guess, Solution):
            tf_g = guess.t_final
            if ocp.t_final is None:
                lo, hi = ocp.t_final_bounds
                t_final = min(max(tf_g, lo), hi)
            # A guess from another horizon still spans [0, t_final].
            return cls(
                rescale_time(guess.state_at, tf_g, t_final),
                rescale_time(guess.control_at, tf_g, t_final),
                t_final,
                guess,
            )
        if isinstance(guess, dict):
            unknown = sorted(set(guess) - {"x", "u", "t_final"})
            if unknown:
                raise ValueError(f"`guess` has unknown key(s) {unknown}; valid: ['t_final', 'u', 'x']")
            xf, uf = guess.get("x"), guess.get("u")
            if "t_final" in guess and ocp.t_final is None:
                t_final = float(guess["t_final"])
        elif isinstance(guess, (tuple, list)) and len(guess) == 2:
            xf, uf = guess
        else:
            raise ValueError(
                "`guess` must be a Solution, a pair of callables (x(t), u(t)), "
                "a dict with keys 'x', 'u', 't_final', or None"
            )
        for label, fn in (("x", xf), ("u", uf)):
            if fn is not None and not callable(fn):
                raise ValueError(f"`guess` {label} must be callable")
        return cls(
            _vectorised(xf, ocp.n_x, "x") if xf else line_x, _vectorised(uf, ocp.n_u, "u") if uf else zero_u, t_final
        )

    @staticmethod
    def straight_line(ocp: OCP, t_final: float) -> tuple[Callable, Callable]:
        """States on the straight line between the boundary values; controls that
        best reproduce its slope.

        A free boundary entry takes the other end's value (0 when both are free).
        The controls are one Gauss-Newton step from ``u = 0`` on
        ``min_u |f(t, x_line(t), u) - dx_line/dt|``, exact for control-affine
        dynamics: a guess whose controls contradict its states costs IPOPT many
        short steps. Everything is clipped into the bounds.
        """
        x0 = np.array(
            [a if a is not None else (b if b is not None else 0.0) for a, b in zip(ocp.x_initial, ocp.x_final)]
        )
        x1 = np.array(
            [b if b is not None else (a if a is not None else 0.0) for a, b in zip(ocp.x_initial, ocp.x_final)]
        )
        xlo, xhi = (np.asarray(v, dtype=float) for v in ocp.x_bounds)
        ulo, uhi = (np.asarray(v, dtype=float) for v in ocp.u_bounds)
        u0 = np.clip(np.zeros(ocp.n_u), ulo, uhi)
        slope = (x1 - x0) / t_final
        fns, p = ocp.functions(), ocp.parameter_vector

        def x(t: ArrayLike) -> np.ndarray:
            s = np.atleast_1d(np.asarray(t, dtype=float))[:, None] / t_final
            return np.clip(x0 + s * (x1 - x0), xlo, xhi)

        def u(t: ArrayLike) -> np.ndarray:
            ts = np.atleast_1d(np.asarray(t, dtype=float))
            out = np.tile(u0, (ts.size, 1))
            if not ocp.n_u:
                return out
            for k, (tk, xk) in enumerate(zip(ts, x(ts))):
                B = np.asarray(fns.f_u(tk, xk, u0, p)).reshape(ocp.n_x, ocp.n_u)
                r = slope - np.asarray(fns.f(tk, xk, u0, p)).ravel()
                out[k] = u0 + np.linalg.lstsq(B, r, rcond=None)[0]
            return np.clip(out, ulo, uhi)

        return x, u


def rescale_time(fn: Callable, t_from: float, t_to: float) -> Callable:
    """A function of time on ``[0, t_from]`` stretched onto ``[0, t_to]`` (times in s).

    Returns ``t -> fn(t * t_from / t_to)`` (``fn`` itself when the horizons agree), so a
    guess or a stored trajectory of one flight time starts a problem of another at
    the same fraction of its horizon.
    """
    if t_to == t_from:
        return fn
    k = t_from / t_to
    return lambda t: fn(np.asarray(t, dtype=float) * k)


def _vectorised(fn, n, label):
    """Wrap a user's ``fn(t)`` (scalar or vectorised) to return ``(len(t), n)``."""

    def wrapped(t: ArrayLike) -> np.ndarray:
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        try:
            out = np.asarray(fn(ts), dtype=float)
            if out.shape == (ts.size, n) or (out.shape == (n, ts.size) and n != ts.size):
                return out if out.shape == (ts.size, n) else out.T
        except Exception:  # not vectorised: fall back to one call per time
            pass
        out = np.array([np.asarray(fn(ti), dtype=float).ravel() for ti in ts])
        if out.shape != (ts.size, n):
            raise ValueError(f"`guess` {label}(t) must return {n} values per time, got shape {out.shape[1:]}")
        return out

    return wrapped
