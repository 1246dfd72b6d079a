"""Planar kinematics of the hopper, relative to the hip A (model.md, "Geometry").

Every formula is written once, on CasADi SX symbols, and wrapped in a
``casadi.Function`` built once per :class:`~hopmodel.params.HopperParams`. The
public functions call it on whatever they are given: CasADi symbols (SX or MX)
give CasADi expressions, for building NLPs; numbers give numpy arrays, a single
posture ``(3,)`` or a batch ``(N, 3)``.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from .params import HopperParams

__all__ = ["link_angles", "positions", "com", "toe", "toe_rel_com", "POINT_NAMES"]

#: Keys of :func:`positions`: link centroids p1, p2, p3, ankle K, toe F.
POINT_NAMES = ("p1", "p2", "K", "p3", "F")


def _is_symbolic(a) -> bool:
    if isinstance(a, (ca.SX, ca.MX)):
        return True
    return isinstance(a, (list, tuple)) and any(isinstance(e, (ca.SX, ca.MX)) for e in a)


def _evaluate(fn: ca.Function, *args) -> tuple:
    """Call ``fn`` on symbols or numbers; always return a tuple of its outputs.

    Symbolic arguments return CasADi expressions. Numeric arguments return numpy
    arrays: a vector output of length m is ``(m,)`` for single inputs and ``(N, m)``
    when any input is a batch ``(N, n)``; scalar outputs are ``float`` or ``(N,)``.
    """
    if any(_is_symbolic(a) for a in args):
        args = [ca.vertcat(*a) if isinstance(a, (list, tuple)) else a for a in args]
        out = fn(*args)
        return out if isinstance(out, tuple) else (out,)

    arrays = []
    batch = None
    for i, a in enumerate(args):
        n = fn.size1_in(i)
        arr = np.array(a, dtype=float)
        # A CasADi DM or numpy column holding one vector is that vector, not a batch.
        if arr.ndim == 2 and ((arr.shape == (n, 1) and n > 1) or (isinstance(a, ca.DM) and a.is_vector())):
            arr = arr.ravel()
        if arr.ndim > 2 or arr.shape[-1:] not in ((n,), ()) or (arr.ndim == 0 and n != 1):
            raise ValueError(f"`{fn.name_in(i)}` must have shape ({n},) or (N, {n}), got {arr.shape}")
        if arr.ndim == 2:
            if batch is not None and arr.shape[0] != batch:
                raise ValueError(f"`{fn.name_in(i)}` has {arr.shape[0]} rows, another input has {batch}")
            batch = arr.shape[0]
        arrays.append(arr)
    # A (n, N) input to a Function of (n, 1) inputs evaluates it N times (CasADi's
    # implicit map); (n, 1) inputs are shared by all N evaluations.
    dms = [ca.DM(a.T) if a.ndim == 2 else ca.DM(a.reshape(-1, 1)) for a in arrays]
    out = fn(*dms)
    out = out if isinstance(out, tuple) else (out,)
    result = []
    for o in out:
        arr = np.array(o, dtype=float)
        if batch is None:
            arr = arr.ravel()
            result.append(float(arr[0]) if arr.size == 1 else arr)
        else:
            arr = arr.T
            result.append(arr[:, 0].copy() if arr.shape[1] == 1 else arr)
    return tuple(result)


def _e(a):
    """Unit vector at angle ``a`` from +x, counter-clockwise."""
    return ca.vertcat(ca.cos(a), ca.sin(a))


def _link_angle_expressions(x):
    """Absolute angles ``(th1, th2, th3)`` in rad from ``x = [th1, th12, th23]`` (CasADi)."""
    th1 = x[0]
    th2 = th1 - x[1]
    th3 = th2 - x[2]
    return th1, th2, th3


def _point_expressions(x, params: HopperParams) -> dict:
    """Points p1, p2, K, p3, F and the centre of mass G relative to A, as CasADi expressions."""
    th1, th2, th3 = _link_angle_expressions(x)
    p1 = params.lS1 * _e(th1)
    # The leg and foot hang from their proximal joints, so they point along -e(th).
    p2 = -params.lS2 * _e(th2)
    K = -params.l2 * _e(th2)
    p3 = K - params.lS3 * _e(th3)
    F = K - params.l3 * _e(th3)
    G = (params.m1 * p1 + params.m2 * p2 + params.m3 * p3) / params.total_mass
    return {"p1": p1, "p2": p2, "K": K, "p3": p3, "F": F, "G": G}


@functools.lru_cache(maxsize=None)
def _angles_function() -> ca.Function:
    x = ca.SX.sym("x", 3)
    return ca.Function("link_angles", [x], [ca.vertcat(*_link_angle_expressions(x))], ["x"], ["th"])


@functools.lru_cache(maxsize=None)
def _points_function(params: HopperParams) -> ca.Function:
    x = ca.SX.sym("x", 3)
    pts = _point_expressions(x, params)
    names = list(POINT_NAMES) + ["G", "F_rel_G"]
    outs = [pts[k] for k in POINT_NAMES] + [pts["G"], pts["F"] - pts["G"]]
    return ca.Function("points", [x], outs, ["x"], names)


def _params(params: HopperParams | None) -> HopperParams:
    if params is None:
        return HopperParams()
    if not isinstance(params, HopperParams):
        raise ValueError(f"`params` must be a HopperParams, got {type(params).__name__}")
    return params


def link_angles(x):
    """Absolute link angles ``[th1, th2, th3]`` in rad.

    Parameters
    ----------
    x : array_like, shape (3,) or (N, 3), or CasADi SX/MX 3-vector
        Generalised coordinates ``[th1, th12, th23]`` in rad.

    Returns
    -------
    ndarray, shape (3,) or (N, 3), or CasADi 3-vector

    Notes
    -----
    ``th2 = th1 - th12``, ``th3 = th2 - th23``; all counter-clockwise from +x.
    """
    return _evaluate(_angles_function(), x)[0]


def positions(x, params: HopperParams | None = None) -> dict:
    """Link centroids, ankle and toe relative to the hip A.

    Parameters
    ----------
    x : array_like, shape (3,) or (N, 3), or CasADi SX/MX 3-vector
        ``[th1, th12, th23]`` in rad.
    params : HopperParams, optional
        Default: the paper's Table 1.

    Returns
    -------
    dict
        Keys ``"p1"``, ``"p2"``, ``"K"``, ``"p3"``, ``"F"``; each a position in m,
        shape (2,) or (N, 2) for numbers, a CasADi 2-vector for symbols.

    Notes
    -----
    With ``e(a) = (cos a, sin a)``::

        p1 = lS1 e(th1),  p2 = -lS2 e(th2),  K = -l2 e(th2),
        p3 = K - lS3 e(th3),  F = K - l3 e(th3)
    """
    out = _evaluate(_points_function(_params(params)), x)
    return dict(zip(POINT_NAMES, out[: len(POINT_NAMES)]))


def com(x, params: HopperParams | None = None):
    """Total centre of mass G relative to the hip, in m.

    ``G = (m1 p1 + m2 p2 + m3 p3) / (m1 + m2 + m3)``; shape (2,), (N, 2) or a
    CasADi 2-vector, as for :func:`positions`.
    """
    return _evaluate(_points_function(_params(params)), x)[5]


def toe(x, params: HopperParams | None = None):
    """Toe (foot tip) F relative to the hip, in m; shapes as for :func:`positions`."""
    return _evaluate(_points_function(_params(params)), x)[4]


def toe_rel_com(x, params: HopperParams | None = None):
    """Toe relative to the centre of mass, ``F - G``, in m; shapes as for :func:`positions`.

    Posture alone fixes it, which is what ties the joint motion to the ballistic
    flight of G (toe height ``h = y_G + (F - G)_y``).
    """
    return _evaluate(_points_function(_params(params)), x)[6]
