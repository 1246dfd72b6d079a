"""The generic optimal control problem every method solves.

An :class:`OCP` holds the problem's callables (dynamics, costs, path constraints)
and its numbers (boundary values, bounds, times, parameter values). The callables
define the *structure* of the problem; the numbers can change between solves
without rebuilding anything (:meth:`OCP.replace`), which is what makes build-once
sweeps possible.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from .cache import LRUCache

if TYPE_CHECKING:
    from typing import Any

    from numpy.typing import ArrayLike

__all__ = ["OCP", "OCPFunctions", "NumericFunction"]

_INF = float("inf")


def _vector(value, n: int, field: str, *, allow_none: bool, allow_inf: bool) -> tuple:
    """Validate a length-``n`` sequence of numbers (``None`` entries where allowed)."""
    if value is None:
        if allow_none:
            return (None,) * n
        raise ValueError(f"`{field}` is required")
    if np.isscalar(value):
        raise ValueError(f"`{field}` must be a sequence of length {n}, got a scalar")
    items = list(np.asarray(value, dtype=object).ravel()) if isinstance(value, np.ndarray) else list(value)
    if len(items) != n:
        raise ValueError(f"`{field}` must have length {n}, got {len(items)}")
    out = []
    for i, item in enumerate(items):
        if item is None:
            if not allow_none:
                raise ValueError(f"`{field}[{i}]` must be a number, got None")
            out.append(None)
            continue
        try:
            v = float(item)
        except (TypeError, ValueError):
            raise ValueError(f"`{field}[{i}]` must be a number, got {item!r}") from None
        if math.isnan(v) or (math.isinf(v) and not allow_inf):
            raise ValueError(f"`{field}[{i}]` must be finite, got {v}")
        out.append(v)
    return tuple(out)


def _bounds(value, n: int, field: str) -> tuple[tuple, tuple]:
    """Validate a ``(lower, upper)`` pair of length-``n`` sequences; None means unbounded."""
    if value is None:
        return (-_INF,) * n, (_INF,) * n
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise ValueError(f"`{field}` must be a pair (lower, upper)")
    lo = _vector(value[0], n, f"{field}[0]", allow_none=False, allow_inf=True)
    hi = _vector(value[1], n, f"{field}[1]", allow_none=False, allow_inf=True)
    for i, (a, b) in enumerate(zip(lo, hi)):
        if a == _INF or b == -_INF:  # no value satisfies it: CasADi's "Ill-posed problem detected"
            raise ValueError(
                f"`{field}`: at index {i} the lower bound is {a} and the upper {b}; an infinite "
                "bound must be -inf below or +inf above"
            )
        if a > b:
            raise ValueError(f"`{field}`: lower bound {a} > upper bound {b} at index {i}")
    return lo, hi


def _positive_time(value, field: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"`{field}` must be a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"`{field}` must be a positive finite time in s, got {value!r}")
    return v


def _names(value, n: int, field: str, prefix: str) -> tuple[str, ...]:
    if value is None:
        return tuple(f"{prefix}{i}" for i in range(n))
    names = tuple(str(s) for s in value)
    if len(names) != n:
        raise ValueError(f"`{field}` must have length {n}, got {len(names)}")
    return names


@dataclasses.dataclass(frozen=True, eq=False)
class OCP:
    """A continuous-time optimal control problem on ``t in [0, t_final]``.

    Minimise ``terminal_cost(t_f, x(t_f)) + integral_0^t_f running_cost(t, x, u) dt``
    subject to ``dx/dt = dynamics(t, x, u)``, the boundary values, the bounds and
    ``path_constraints(t, x, u) >= 0``.

    Parameters
    ----------
    n_x, n_u : int
        Number of states and controls (``n_u`` may be 0).
    dynamics : callable
        ``dynamics(t, x, u) -> dx/dt`` (column vector of length ``n_x``), written with
        CasADi operations (``ca.sin``, ``ca.vertcat``, ...) so that it accepts symbols.
    running_cost : callable, optional
        Lagrange term ``L(t, x, u)`` (scalar).
    terminal_cost : callable, optional
        Mayer term ``M(t_f, x_f)`` (scalar). A minimum-time problem is
        ``terminal_cost=lambda tf, xf: tf``.
    t_final : float or None
        Fixed final time in s, or ``None`` for a free final time.
    x_initial, x_final : sequence of float or None
        Boundary values; ``None`` (the whole vector or one entry) leaves it free.
    u_bounds, x_bounds : (lower, upper), optional
        Box bounds; ``inf`` entries are unbounded.
    path_constraints : callable, optional
        ``g(t, x, u) -> column vector``, required to be ``>= 0`` along the trajectory.
    state_names, control_names : sequence of str, optional
        Names for tables and plots.
    state_units, control_units : sequence of str, optional
        Units of each state and control for plots (``"rad"``, ``"rad/s"``, ``"m"``,
        ...; default none given). Plots show a state or control in ``"rad"`` or
        ``"rad/s"`` in degrees (``"deg"``, ``"deg/s"``); values stay SI everywhere else.
    t_final_bounds : (float, float), optional
        Required when ``t_final`` is None: bounds on the final time in s.
    t_final_guess : float, optional
        Initial guess of a free final time (default: the midpoint of the bounds).
    parameters : dict of str to float, optional
        Named problem parameters. When given, every callable takes a fourth (Mayer:
        third) argument ``p``, a dict from name to value. Methods keep parameters
        symbolic in the NLP, so changing them (:meth:`replace`) re-solves without
        rebuilding.
    invariants : dict of str to callable, optional
        ``residual(t, x, u[, p])`` that is zero along every exact trajectory, such
        as a conserved quantity minus its initial value. Verification reports the
        largest residual along the re-integrated trajectory.
    name : str, optional
        A label for reports.

    Raises
    ------
    ValueError
        Wrong lengths, NaN or infinite boundary values, lower > upper, non-positive
        or missing times, or a non-callable where a callable is required; the
        message names the field.

    Notes
    -----
    Everything is in SI units, angles in radians. The initial time is 0.
    """

    n_x: int
    n_u: int
    dynamics: Callable
    running_cost: Callable | None = None
    terminal_cost: Callable | None = None
    t_final: float | None = 1.0
    x_initial: Sequence | None = None
    x_final: Sequence | None = None
    u_bounds: tuple | None = None
    x_bounds: tuple | None = None
    path_constraints: Callable | None = None
    state_names: Sequence[str] | None = None
    control_names: Sequence[str] | None = None
    state_units: Sequence[str] | None = None
    control_units: Sequence[str] | None = None
    t_final_bounds: tuple | None = None
    t_final_guess: float | None = None
    parameters: Mapping[str, float] | None = None
    invariants: Mapping[str, Callable] | None = None
    name: str | None = None

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731  (frozen dataclass)
        for field, minimum in (("n_x", 1), ("n_u", 0)):
            v = getattr(self, field)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < minimum:
                raise ValueError(f"`{field}` must be an integer >= {minimum}, got {v!r}")
            set_(field, int(v))
        n_x, n_u = self.n_x, self.n_u
        if not callable(self.dynamics):
            raise ValueError("`dynamics` must be callable: dynamics(t, x, u) -> dx/dt")
        for field in ("running_cost", "terminal_cost", "path_constraints"):
            if getattr(self, field) is not None and not callable(getattr(self, field)):
                raise ValueError(f"`{field}` must be callable or None")
        if self.running_cost is None and self.terminal_cost is None:
            raise ValueError("`running_cost` and `terminal_cost` are both None: the problem has no objective")

        if self.t_final is None:
            if self.t_final_bounds is None:
                raise ValueError("`t_final_bounds` is required when `t_final` is None (free final time)")
            if len(self.t_final_bounds) != 2:
                raise ValueError("`t_final_bounds` must be a pair (lower, upper) in s")
            lo = _positive_time(self.t_final_bounds[0], "t_final_bounds[0]")
            hi = _positive_time(self.t_final_bounds[1], "t_final_bounds[1]")
            if lo > hi:
                raise ValueError(f"`t_final_bounds`: lower bound {lo} > upper bound {hi}")
            set_("t_final_bounds", (lo, hi))
            if self.t_final_guess is None:
                set_("t_final_guess", 0.5 * (lo + hi))
            else:
                g = _positive_time(self.t_final_guess, "t_final_guess")
                if not lo <= g <= hi:
                    raise ValueError(f"`t_final_guess` = {g} lies outside `t_final_bounds` = {(lo, hi)}")
                set_("t_final_guess", g)
        else:
            set_("t_final", _positive_time(self.t_final, "t_final"))
            set_("t_final_bounds", None)
            set_("t_final_guess", None)

        set_("x_initial", _vector(self.x_initial, n_x, "x_initial", allow_none=True, allow_inf=False))
        set_("x_final", _vector(self.x_final, n_x, "x_final", allow_none=True, allow_inf=False))
        set_("u_bounds", _bounds(self.u_bounds, n_u, "u_bounds"))
        set_("x_bounds", _bounds(self.x_bounds, n_x, "x_bounds"))
        for field in ("x_initial", "x_final"):
            for i, v in enumerate(getattr(self, field)):
                lo, hi = self.x_bounds[0][i], self.x_bounds[1][i]
                if v is not None and not lo <= v <= hi:
                    raise ValueError(f"`{field}[{i}]` = {v} lies outside `x_bounds` [{lo}, {hi}]")
        set_("state_names", _names(self.state_names, n_x, "state_names", "x"))
        set_("control_names", _names(self.control_names, n_u, "control_names", "u"))
        for field, n in (("state_units", n_x), ("control_units", n_u)):
            units = getattr(self, field)
            if units is not None:
                units = tuple(units) if not isinstance(units, str) else None
                if units is None or len(units) != n or not all(isinstance(s, str) for s in units):
                    raise ValueError(f"`{field}` must be {n} strings (one a component), got {getattr(self, field)!r}")
            set_(field, units)

        params = dict(self.parameters or {})
        for k, v in params.items():
            if not isinstance(k, str) or not k:
                raise ValueError(f"`parameters` keys must be non-empty strings, got {k!r}")
            try:
                fv = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"`parameters[{k!r}]` must be a number, got {v!r}") from None
            if not math.isfinite(fv):
                raise ValueError(f"`parameters[{k!r}]` must be finite, got {v!r}")
            params[k] = fv
        set_("parameters", params)
        invariants = dict(self.invariants or {})
        for k, fn in invariants.items():
            if not callable(fn):
                raise ValueError(f"`invariants[{k!r}]` must be callable")
        set_("invariants", invariants)

    # -- values that may change between solves without rebuilding -------------------

    def replace(self, **changes: Any) -> OCP:
        """Return a validated copy with some fields changed.

        Changing only numbers (boundary values, bounds, times, parameter values)
        keeps :attr:`structure_key`, so a method re-solves the copy with the NLP it
        already built. ``parameters`` may name a subset; the others keep their values.

        Raises
        ------
        ValueError
            For an unknown field or parameter name, or invalid values.
        """
        valid = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - valid)
        if unknown:
            raise ValueError(f"unknown OCP field(s) {unknown}; valid fields: {sorted(valid)}")
        if "parameters" in changes:
            new = dict(changes["parameters"] or {})
            bad = sorted(set(new) - set(self.parameters))
            if bad:
                raise ValueError(f"unknown parameter(s) {bad}; this OCP has {sorted(self.parameters)}")
            changes["parameters"] = {**self.parameters, **new}
        if changes.get("t_final", self.t_final) is not None and "t_final" in changes:
            changes.setdefault("t_final_bounds", None)
            changes.setdefault("t_final_guess", None)
        return dataclasses.replace(self, **changes)

    @property
    def free_final_time(self) -> bool:
        """True when the final time is a decision variable."""
        return self.t_final is None

    @property
    def structure_key(self) -> tuple:
        """What a built NLP depends on: the callables (by identity), sizes and flags.

        Two OCPs with equal keys differ only in numbers, so one transcription serves both.
        """
        return (
            self.n_x,
            self.n_u,
            self.free_final_time,
            id(self.dynamics),
            id(self.running_cost),
            id(self.terminal_cost),
            id(self.path_constraints),
            tuple(self.parameters),
            tuple((k, id(f)) for k, f in self.invariants.items()),
        )

    @property
    def parameter_vector(self) -> np.ndarray:
        """Parameter values in declaration order."""
        return np.array(list(self.parameters.values()), dtype=float)

    # -- calling the user's functions uniformly --------------------------------------

    def _args(self, p):
        return (p,) if self.parameters else ()

    def f(
        self,
        t: ca.SX | ca.MX | ArrayLike,
        x: ca.SX | ca.MX | ArrayLike,
        u: ca.SX | ca.MX | ArrayLike,
        p: Mapping[str, Any] | None = None,
    ) -> ca.SX | ca.MX | ArrayLike:
        """``dynamics`` called with or without the parameter dict, as declared."""
        return self.dynamics(t, x, u, *self._args(p))

    def L(
        self,
        t: ca.SX | ca.MX | ArrayLike,
        x: ca.SX | ca.MX | ArrayLike,
        u: ca.SX | ca.MX | ArrayLike,
        p: Mapping[str, Any] | None = None,
    ) -> ca.SX | ca.MX | ArrayLike:
        """The running cost (0 when absent)."""
        return 0 if self.running_cost is None else self.running_cost(t, x, u, *self._args(p))

    def M(
        self, tf: ca.SX | ca.MX | ArrayLike, xf: ca.SX | ca.MX | ArrayLike, p: Mapping[str, Any] | None = None
    ) -> ca.SX | ca.MX | ArrayLike:
        """The terminal cost (0 when absent)."""
        return 0 if self.terminal_cost is None else self.terminal_cost(tf, xf, *self._args(p))

    def g(
        self,
        t: ca.SX | ca.MX | ArrayLike,
        x: ca.SX | ca.MX | ArrayLike,
        u: ca.SX | ca.MX | ArrayLike,
        p: Mapping[str, Any] | None = None,
    ) -> ca.SX | ca.MX | ArrayLike:
        """Path constraints as a column vector (empty when absent)."""
        if self.path_constraints is None:
            return ca.SX(0, 1)
        return self.path_constraints(t, x, u, *self._args(p))

    def functions(self) -> "OCPFunctions":
        """CasADi functions of the problem, built once per :attr:`structure_key`."""
        key = self.structure_key
        fns = _FUNCTION_CACHE.get(key)
        if fns is None:
            fns = OCPFunctions(self)
            _FUNCTION_CACHE.put(key, fns)
        return fns


class OCPFunctions:
    """The OCP's callables traced once into CasADi SX functions.

    Attributes
    ----------
    f : casadi.Function
        ``f(t, x, u, p) -> dx/dt``.
    L : casadi.Function
        ``L(t, x, u, p) -> running cost``.
    M : casadi.Function
        ``M(tf, xf, p) -> terminal cost``.
    g : casadi.Function
        ``g(t, x, u, p) -> path constraint vector`` (``>= 0``).
    fL : casadi.Function
        ``fL(t, x, u, p) -> [dx/dt; L]`` in one call (Python-side calls dominate
        the cost of re-integration).
    f_u : casadi.Function
        ``f_u(t, x, u, p) -> df/du``, shape (n_x, n_u).
    invariants : dict of str to casadi.Function
        ``h(t, x, u, p) -> residual``.
    n_g : int
        Number of path constraints.
    """

    def __init__(self, ocp: OCP):
        # Keeping the OCP alive keeps the ids in its structure key from being reused.
        self._owner = ocp
        t = ca.SX.sym("t")
        x = ca.SX.sym("x", ocp.n_x)
        u = ca.SX.sym("u", ocp.n_u)
        p = ca.SX.sym("p", len(ocp.parameters))
        pd = {k: p[i] for i, k in enumerate(ocp.parameters)}
        args, names = [t, x, u, p], ["t", "x", "u", "p"]

        def trace(field, expr, shape_rows=None):
            try:
                e = ca.SX(expr) if not isinstance(expr, ca.SX) else expr
            except Exception as exc:  # the user's callable returned something CasADi cannot hold
                raise ValueError(f"`{field}` must return CasADi-compatible values: {exc}") from exc
            if e.is_row() and not e.is_column():
                e = e.T
            if shape_rows is not None and e.shape != (shape_rows, 1):
                raise ValueError(f"`{field}` must return a vector of length {shape_rows}, got shape {e.shape}")
            if shape_rows is None and not e.is_column():
                raise ValueError(f"`{field}` must return a column vector, got shape {e.shape}")
            return e

        def call(field, fn, *a):
            try:
                return fn(*a)
            except ValueError:
                raise
            except Exception as exc:
                raise ValueError(
                    f"`{field}` failed on CasADi symbols ({type(exc).__name__}: {exc}); "
                    "write it with casadi operations (ca.sin, ca.vertcat, ...)"
                ) from exc

        fx = trace("dynamics", call("dynamics", ocp.f, t, x, u, pd), ocp.n_x)
        Lx = trace("running_cost", call("running_cost", ocp.L, t, x, u, pd), 1)
        tf = ca.SX.sym("tf")
        Mx = trace("terminal_cost", call("terminal_cost", ocp.M, tf, x, pd), 1)
        gx = trace("path_constraints", call("path_constraints", ocp.g, t, x, u, pd))
        self.n_g = gx.shape[0]
        self.f = ca.Function("f", args, [fx], names, ["xdot"])
        self.L = ca.Function("L", args, [Lx], names, ["L"])
        self.M = ca.Function("M", [tf, x, p], [Mx], ["tf", "x", "p"], ["M"])
        self.g = ca.Function("g", args, [gx], names, ["g"])
        self.fL = ca.Function("fL", args, [ca.vertcat(fx, Lx)], names, ["xdot_L"])
        self.f_u = ca.Function("f_u", args, [ca.jacobian(fx, u)], names, ["df_du"])
        self.invariants = {
            k: ca.Function(
                f"inv_{k}",
                args,
                [trace(f"invariants[{k!r}]", call(f"invariants[{k!r}]", fn, t, x, u, *ocp._args(pd)), 1)],
                names,
                ["r"],
            )
            for k, fn in ocp.invariants.items()
        }


class NumericFunction:
    """A CasADi function called with numbers through its buffer interface.

    An ordinary call from Python converts every argument and result (about 100 us
    here); the buffer skips that (about 2 us remain), which matters where a solver
    calls the model once per step: re-integration, SLSQP's finite differences.

    Parameters
    ----------
    fn : casadi.Function
        Called with as many array-likes as it has inputs; returns its first output
        as a flat ndarray (a copy).
    """

    def __init__(self, fn: ca.Function):
        if not fn.sparsity_out(0).is_dense():
            # The buffer holds the output's nonzeros only; a structural zero (a
            # constant 0 in the dynamics, say) would shift every later entry.
            args = fn.mx_in()
            fn = ca.Function(fn.name(), args, [ca.densify(fn(*args)[0] if fn.n_out() > 1 else fn(*args))])
        self._buffer, self._eval = fn.buffer()
        self._args = [np.zeros(fn.numel_in(i)) for i in range(fn.n_in())]
        self._out = np.zeros(fn.numel_out(0))
        for i, a in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(a))
        self._buffer.set_res(0, memoryview(self._out))

    def __call__(self, *args) -> np.ndarray:
        for buf, a in zip(self._args, args):
            try:
                buf[:] = a  # a flat array or a scalar: no copy through ravel
            except ValueError:
                buf[:] = np.ravel(a)
        self._eval()
        return self._out.copy()


# Least-recently-used: sweeps reuse a handful of structures, a long session may create many.
_FUNCTION_CACHE = LRUCache(64)


def clear_function_cache() -> None:
    """Empty the cache of traced :class:`OCPFunctions` (see :meth:`OCP.functions`)."""
    _FUNCTION_CACHE.clear()
