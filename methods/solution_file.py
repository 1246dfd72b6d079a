"""The file format of a saved :class:`~methods.solution.Solution`: arrays plus one JSON text.

A solution is a few arrays (nodes, states, controls, costate) plus two callables, the
method's state and control interpolants, and an OCP made of callables. Neither kind of
callable can be written to a file without pickling code, so:

- the interpolants are **resampled** (:class:`PiecewiseChebyshev`): between the
  method's breakpoints each is replaced by a Chebyshev interpolant of the smallest
  degree in :data:`DEGREES` that reproduces it within :data:`FIT_TOL`, and where none
  does (a C1 spline over one piece, say) the piece is split at the method's nodes and
  fitted again. Every interpolant the methods build is a polynomial, or a smooth
  function, between consecutive nodes, so the fit agrees with the original to
  rounding (the error reached at check points inside each piece is recorded as
  ``fit_error``). At the nodes and
  breakpoints themselves the original's values are stored and returned exactly, so a
  control that jumps at a breakpoint keeps the side the method gives it.
- of the OCP only what tables and plots need is kept (:class:`ProblemInfo`: names,
  bounds); a loaded solution has ``ocp = None``.

Everything else (status, cost, stats, verification, extras) is one JSON text, with
arrays and tuples tagged so that they come back as arrays and tuples. Nothing is
pickled: :func:`numpy.load` reads the file with ``allow_pickle=False``.

Members: ``meta`` (the JSON text, a 0-d string array), ``t``, ``x``, ``u``, ``costate``
and ``breakpoints`` (when the solution has them), ``knots``, and per interpolant
(``state_``, ``control_``) ``edges``, ``sizes``, ``values`` and ``knot_values``
(:class:`PiecewiseChebyshev`).

A :class:`~methods.phases.MultiPhaseSolution` is one file too (format version 2): each
phase's members as above under ``phase<i>_`` (what saving that phase alone writes), and
the whole's ``meta`` (with ``phases``: ``count``, ``phase_times``, ``link_errors``),
``t``, ``x``, ``u``, ``costate`` and ``breakpoints``; its interpolants are not resampled
again but read back as the loaded phases' (a boundary time belongs to the later phase,
as in the solve's). A phase of a multi-phase solution keeps its start ``t_initial`` in
``meta`` (version 2 as well). A file that needs neither is written as version 1, as
before version 2 existed.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from .ocp import OCP
    from .solution import Solution

__all__ = [
    "FORMAT",
    "PHASE_PREFIX",
    "PiecewiseChebyshev",
    "ProblemInfo",
    "write",
    "read",
    "encode",
    "decode",
    "json_default",
]

#: Name and newest version of the format, stored in every file. Version 2 added
#: multi-phase solutions and a phase's ``t_initial``; a file that has neither is
#: written as version 1 (:data:`PLAIN_VERSION`), which older hopstudy reads too.
FORMAT = {"format": "hopstudy-solution", "format_version": 2}
#: The version of a file of one solution starting at t = 0.
PLAIN_VERSION = 1
#: The members of phase ``i`` of a multi-phase file start with ``PHASE_PREFIX.format(i)``.
PHASE_PREFIX = "phase{}_"
#: Points per piece tried, in order, when resampling an interpolant.
DEGREES = (4, 8, 16, 32, 64, 128)
#: A fit is accepted when it reproduces the interpolant within this, relative to
#: max(1, the largest value on the piece).
FIT_TOL = 1e-13
#: Where, in [-1, 1], a fit is checked against the interpolant: off every Chebyshev
#: point set of :data:`DEGREES` (irrational-looking fractions).
_CHECK = np.array([-0.9137, -0.5281, -0.0733, 0.3771, 0.8313])


@dataclasses.dataclass(frozen=True)
class ProblemInfo:
    """What a :class:`~methods.solution.Solution` keeps of its OCP for tables, plots
    and files (the OCP itself is callables, which are not saved).

    Attributes
    ----------
    name : str or None
    state_names, control_names : tuple of str
    x_bounds, u_bounds : (tuple of float, tuple of float)
        Lower and upper bounds (``inf`` where unbounded), in the states' and
        controls' units.
    has_path_constraints : bool
    state_units, control_units : tuple of str or None
        The OCP's units, for plots (None where it gives none).
    """

    name: str | None
    state_names: tuple
    control_names: tuple
    x_bounds: tuple
    u_bounds: tuple
    has_path_constraints: bool
    state_units: tuple | None = None
    control_units: tuple | None = None

    @classmethod
    def of(cls, ocp: OCP) -> ProblemInfo:
        return cls(
            name=ocp.name,
            state_names=tuple(ocp.state_names),
            control_names=tuple(ocp.control_names),
            x_bounds=_bound_pair(ocp.x_bounds),
            u_bounds=_bound_pair(ocp.u_bounds),
            has_path_constraints=ocp.path_constraints is not None,
            state_units=getattr(ocp, "state_units", None),
            control_units=getattr(ocp, "control_units", None),
        )

    @classmethod
    def from_dict(cls, d: dict) -> "ProblemInfo":
        return cls(
            name=d["name"],
            state_names=tuple(d["state_names"]),
            control_names=tuple(d["control_names"]),
            x_bounds=_bound_pair(d["x_bounds"]),
            u_bounds=_bound_pair(d["u_bounds"]),
            has_path_constraints=bool(d["has_path_constraints"]),
            # files written before units were kept have none
            state_units=_units(d.get("state_units")),
            control_units=_units(d.get("control_units")),
        )


def _units(units):
    return None if units is None else tuple(str(u) for u in units)


def _bound_pair(bounds) -> tuple:
    return tuple(tuple(float(v) for v in side) for side in bounds)


class PiecewiseChebyshev:
    """A vector function of time: one Chebyshev interpolant per piece, exact at knots.

    Parameters
    ----------
    edges : ndarray, shape (P + 1,)
        Piece boundaries in s, increasing.
    sizes : ndarray of int, shape (P,)
        Interpolation points per piece (Chebyshev points of the first kind, which
        exclude the ends, so a function that jumps at an edge is fitted from inside).
    values : ndarray, shape (sum(sizes), n)
        The function at those points, piece after piece.
    knots : ndarray, shape (K,)
        Times (s) where the function's own values are kept: the method's nodes and
        breakpoints.
    knot_values : ndarray, shape (K, n)
    """

    def __init__(self, edges, sizes, values, knots, knot_values):
        self.edges = np.asarray(edges, dtype=float)
        self.sizes = np.asarray(sizes, dtype=np.int64)
        self.values = np.asarray(values, dtype=float)
        self.knots = np.asarray(knots, dtype=float)
        self.knot_values = np.asarray(knot_values, dtype=float)
        self._starts = np.concatenate([[0], np.cumsum(self.sizes)])

    def __call__(self, t) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        n = self.values.shape[1]
        out = np.empty((t.size, n))
        piece = np.clip(np.searchsorted(self.edges, t, side="right") - 1, 0, self.sizes.size - 1)
        for m in np.unique(self.sizes[piece]):
            sel = np.flatnonzero(self.sizes[piece] == m)
            p = piece[sel]
            a, b = self.edges[p], self.edges[p + 1]
            s = 2.0 * (t[sel] - a) / (b - a) - 1.0
            block = self.values[self._starts[p][:, None] + np.arange(m)]  # (Q, m, n)
            out[sel] = _barycentric(s, block, m)
        k = np.clip(np.searchsorted(self.knots, t), 0, self.knots.size - 1)
        exact = self.knots[k] == t
        out[exact] = self.knot_values[k[exact]]
        return out

    def arrays(self, prefix: str) -> dict:
        return {
            f"{prefix}edges": self.edges,
            f"{prefix}sizes": self.sizes,
            f"{prefix}values": self.values,
            f"{prefix}knot_values": self.knot_values,
        }

    @classmethod
    def from_arrays(cls, z: Mapping[str, np.ndarray], prefix: str, knots: ArrayLike) -> PiecewiseChebyshev:
        return cls(z[f"{prefix}edges"], z[f"{prefix}sizes"], z[f"{prefix}values"], knots, z[f"{prefix}knot_values"])

    @classmethod
    def fit(
        cls, fn: Callable[[np.ndarray], np.ndarray], edges: ArrayLike, knots: ArrayLike, n: int
    ) -> tuple[PiecewiseChebyshev, float]:
        """Resample ``fn`` (``t -> (len(t), n)``) on the pieces between ``edges``.

        Returns the fit and the largest error reached at the check points, relative
        to max(1, the largest value on the piece); pieces no degree of
        :data:`DEGREES` fits within :data:`FIT_TOL` are split at the ``knots`` inside
        them and fitted again.
        """
        knots = np.unique(np.concatenate([knots, edges]))
        fitted, failed = _fit_pieces(fn, np.asarray(edges, dtype=float), n)
        if failed:
            fitted = [f for f in fitted if not f[3] > FIT_TOL]
            for a, b in failed:
                inside = knots[(knots >= a) & (knots <= b)]
                fitted += _fit_pieces(fn, inside, n)[0]
        fitted.sort(key=lambda f: f[0])
        edges_out = np.array([f[0] for f in fitted] + [fitted[-1][1]])
        sizes = np.array([f[2].shape[0] for f in fitted])
        values = np.vstack([f[2] for f in fitted])
        error = max(f[3] for f in fitted)
        return cls(edges_out, sizes, values, knots, np.asarray(fn(knots), dtype=float).reshape(knots.size, n)), error


def _chebyshev(m: int):
    """Chebyshev points of the first kind on [-1, 1] and their barycentric weights."""
    theta = (2 * np.arange(m) + 1) * np.pi / (2 * m)
    return np.cos(theta), (-1.0) ** np.arange(m) * np.sin(theta)


def _barycentric(s: np.ndarray, block: np.ndarray, m: int) -> np.ndarray:
    """Each row's interpolant (values ``block[q]`` at the m points) at ``s[q]``."""
    xj, wj = _chebyshev(m)
    d = s[:, None] - xj[None, :]
    hit = d == 0.0
    d[hit] = 1.0
    r = wj / d
    out = np.einsum("qm,qmn->qn", r, block) / r.sum(axis=1)[:, None]
    rows, cols = np.nonzero(hit)
    out[rows] = block[rows, cols]
    return out


def _fit_pieces(fn, edges: np.ndarray, n: int):
    """Fit every piece between ``edges`` with the fewest points of :data:`DEGREES`.

    Returns ``([(a, b, values, error)], [(a, b) of pieces no degree fitted])``; a
    piece that no degree fits is returned with its largest fit and error too.
    """
    a, b = edges[:-1], edges[1:]
    keep = b - a > 1e-13 * max(1.0, edges[-1])
    a, b = a[keep], b[keep]
    if a.size == 0:
        return [], []

    def at(s, i):  # points s in [-1, 1] of pieces i -> values (len(i), len(s), n)
        tt = a[i, None] + (b - a)[i, None] * (s[None, :] + 1.0) / 2.0
        return np.asarray(fn(tt.ravel()), dtype=float).reshape(len(i), s.size, n)

    # One call for the checks and the first degree: some interpolants integrate per call.
    first = at(np.concatenate([_CHECK, _chebyshev(DEGREES[0])[0]]), np.arange(a.size))
    checks = first[:, : _CHECK.size]
    done: dict[int, tuple] = {}
    for m in DEGREES:
        todo = np.array([i for i in range(a.size) if i not in done or done[i][3] > FIT_TOL], dtype=int)
        if todo.size == 0:
            break
        vals = first[todo, _CHECK.size :] if m == DEGREES[0] else at(_chebyshev(m)[0], todo)
        fit = _barycentric(np.tile(_CHECK, todo.size), np.repeat(vals, _CHECK.size, axis=0), m)
        fit = fit.reshape(todo.size, _CHECK.size, n)
        scale = np.maximum(1.0, np.max(np.abs(np.concatenate([vals, checks[todo]], axis=1)), axis=(1, 2), initial=0.0))
        err = np.max(np.abs(fit - checks[todo]), axis=(1, 2), initial=0.0) / scale
        for i, v, e in zip(todo, vals, err):
            e = float(e) if math.isfinite(e) else math.inf
            if i not in done or e < done[i][3]:
                done[i] = (float(a[i]), float(b[i]), v, e)
    fitted = [done[i] for i in range(a.size)]
    return fitted, [(f[0], f[1]) for f in fitted if f[3] > FIT_TOL]


def write(sol: Solution) -> dict:
    """The arrays of :meth:`Solution.as_arrays <methods.solution.Solution.as_arrays>`
    (of a :class:`~methods.phases.MultiPhaseSolution` too: one with ``phase_times``)."""
    if getattr(sol, "phase_times", None) is not None:
        return _write_phases(sol)
    t0 = float(sol.t_initial)
    knots = np.unique(np.concatenate([sol.t, [t0, sol.t_final]]))
    edges = np.unique(
        np.concatenate([[t0, sol.t_final], [] if sol.breakpoints is None else np.asarray(sol.breakpoints)])
    )
    edges = edges[(edges >= t0) & (edges <= sol.t_final)]
    state, state_error = PiecewiseChebyshev.fit(sol.state_at, edges, knots, sol.x.shape[1])
    control, control_error = PiecewiseChebyshev.fit(sol.control_at, edges, knots, sol.u.shape[1])
    meta = _meta(
        sol,
        FORMAT["format_version"] if t0 != 0.0 else PLAIN_VERSION,
        fit_error={"state": state_error, "control": control_error},
    )
    if t0 != 0.0:
        meta["t_initial"] = t0
    arrays = {
        "meta": np.array(json.dumps(encode(meta))),
        "t": sol.t,
        "x": sol.x,
        "u": sol.u,
        "knots": state.knots,
        **state.arrays("state_"),
        **control.arrays("control_"),
    }
    return {**arrays, **_optional(sol)}


def _write_phases(sol) -> dict:
    """A multi-phase solution's arrays: every phase's own (:func:`write`) under
    :data:`PHASE_PREFIX`, and the whole's meta and nodes."""
    arrays, fit_error = {}, {"state": 0.0, "control": 0.0}
    for i, ph in enumerate(sol.phases):
        one = write(ph)
        arrays.update({PHASE_PREFIX.format(i) + k: v for k, v in one.items()})
        for k, e in json.loads(str(one["meta"][()]))["fit_error"].items():
            fit_error[k] = max(fit_error[k], e)
    meta = _meta(sol, FORMAT["format_version"], fit_error=fit_error)
    meta["phases"] = {
        "count": len(sol.phases),
        "phase_times": [float(v) for v in sol.phase_times],
        "link_errors": [float(e) for e in sol.link_errors],
    }
    whole = {"meta": np.array(json.dumps(encode(meta))), "t": sol.t, "x": sol.x, "u": sol.u}
    return {**arrays, **whole, **_optional(sol)}


def _meta(sol, version: int, **more) -> dict:
    """The JSON fields every solution file has (``more`` before the extras, where a
    file of one solution has always kept its ``fit_error``)."""
    dropped = [k for k, v in sol.extras.items() if k == "nlp_point" or not _plain(v)]
    return {
        **FORMAT,
        "format_version": version,
        "success": sol.success,
        "status": sol.status,
        "cost": sol.cost,
        "t_final": sol.t_final,
        "method": sol.method,
        "stats": sol.stats,
        "verification": None if sol.verification is None else dataclasses.asdict(sol.verification),
        "problem": dataclasses.asdict(sol.problem),
        **more,
        "extras": {k: v for k, v in sol.extras.items() if k not in dropped},
        "extras_not_saved": dropped,
    }


def _optional(sol) -> dict:
    out = {}
    if sol.costate is not None:
        out["costate"] = sol.costate
    if sol.breakpoints is not None:
        out["breakpoints"] = np.asarray(sol.breakpoints, dtype=float)
    return out


def read(arrays: Mapping[str, np.ndarray]) -> dict:
    """The Solution's fields from :func:`write`'s arrays (``verification`` as a dict).

    Of a multi-phase file, also ``phases`` (each phase's fields, read as a file of
    its own), ``phase_times`` and ``link_errors``; its ``state_interpolant`` and
    ``control_interpolant`` are None (the phases' make them).

    Raises
    ------
    ValueError
        Arrays that are not a saved Solution, or of a newer format version.
    """
    if "meta" not in arrays:
        raise ValueError("not a saved hopstudy Solution: no `meta` member")
    meta = decode(json.loads(str(arrays["meta"][()])))
    if meta.get("format") != FORMAT["format"]:
        raise ValueError(f"not a saved hopstudy Solution: format {meta.get('format')!r}")
    if meta["format_version"] > FORMAT["format_version"]:
        raise ValueError(
            f"a Solution saved in format version {meta['format_version']}, newer than this "
            f"hopstudy's {FORMAT['format_version']}: upgrade hopstudy to read it"
        )
    fields = dict(
        success=meta["success"],
        status=meta["status"],
        cost=meta["cost"],
        t=np.asarray(arrays["t"]),
        x=np.asarray(arrays["x"]),
        u=np.asarray(arrays["u"]),
        t_final=meta["t_final"],
        costate=np.asarray(arrays["costate"]) if "costate" in arrays else None,
        stats=meta["stats"],
        method=meta["method"],
        ocp=None,
        state_interpolant=None,
        control_interpolant=None,
        breakpoints=np.asarray(arrays["breakpoints"]) if "breakpoints" in arrays else None,
        verification=meta["verification"],
        extras=meta["extras"],
        problem=ProblemInfo.from_dict(meta["problem"]),
        t_initial=float(meta.get("t_initial", 0.0)),
    )
    if "phases" in meta:
        prefixes = [PHASE_PREFIX.format(i) for i in range(meta["phases"]["count"])]
        fields.update(
            phases=[read({k[len(p) :]: v for k, v in arrays.items() if k.startswith(p)}) for p in prefixes],
            phase_times=np.asarray(meta["phases"]["phase_times"], dtype=float),
            link_errors=list(meta["phases"]["link_errors"]),
        )
    else:
        knots = arrays["knots"]
        fields.update(
            state_interpolant=PiecewiseChebyshev.from_arrays(arrays, "state_", knots),
            control_interpolant=PiecewiseChebyshev.from_arrays(arrays, "control_", knots),
        )
    return fields


def _plain(value) -> bool:
    """Whether ``value`` is data a file can hold (see :func:`encode`)."""
    try:
        encode(value)
    except TypeError:
        return False
    return True


# -- plain data <-> JSON ------------------------------------------------------------


def json_default(o: Any) -> Any:
    """The ``default`` of :func:`json.dumps` for records (the study store's, the CLI's
    ``--json``): numpy scalars as Python numbers and booleans (``np.bool_(True)`` is
    ``true``, not ``"True"``), arrays as lists, anything else as its ``str``. Untagged,
    unlike :func:`encode`: for rows read as JSON, not for round trips."""
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def encode(value: Any) -> Any:
    """``value`` as JSON-ready data: arrays and tuples tagged, numpy scalars as Python
    numbers. Raises TypeError for anything else (a callable, a dict with non-str keys)."""
    if isinstance(value, (bool, str)) or value is None:
        return value
    if isinstance(value, (int, float)):
        return value
    if isinstance(value, (np.bool_, np.integer, np.floating)):
        return value.item()
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "biuf":
            raise TypeError(f"an array of dtype {value.dtype} is not saved")
        return {"__ndarray__": value.tolist(), "dtype": value.dtype.str, "shape": list(value.shape)}
    if isinstance(value, tuple):
        return {"__tuple__": [encode(v) for v in value]}
    if isinstance(value, list):
        return [encode(v) for v in value]
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            raise TypeError("a dict with keys that are not strings is not saved")
        return {k: encode(v) for k, v in value.items()}
    raise TypeError(f"a {type(value).__name__} is not saved")


def decode(value: Any) -> Any:
    """The inverse of :func:`encode`."""
    if isinstance(value, list):
        return [decode(v) for v in value]
    if isinstance(value, dict):
        if "__ndarray__" in value:
            return np.array(value["__ndarray__"], dtype=np.dtype(value["dtype"])).reshape(value["shape"])
        if "__tuple__" in value:
            return tuple(decode(v) for v in value["__tuple__"])
        return {k: decode(v) for k, v in value.items()}
    return value
