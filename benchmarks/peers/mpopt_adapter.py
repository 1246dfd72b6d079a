"""The MPOPT adapter: LGR, LGL, LG and ph-adaptive, solved by :mod:`.mpopt_script` (in Python >= 3.12)."""

from __future__ import annotations

import sys

import numpy as np

from .interpolants import PiecewiseLagrange, _segments_from, peer_solution
from .interpreters import PEER_PYTHON, PeerSkipped, peer_answer
from .protocol import hopper_rhs
from .settings import TOL, _scheme_and_segments


#: MPOPT's ph-adaptive refinement: its residual target and iterations (its own
#: measure, a relative state residual at Gauss quadrature points).
MPOPT_MAX_RESIDUAL, MPOPT_MAX_ITER = 1e-6, 10


def run_mpopt(kind, sc, ocp, intervals, repeats):
    adaptive = {"max_residual": MPOPT_MAX_RESIDUAL, "max_iter": MPOPT_MAX_ITER} if kind == "ph-adaptive" else None
    scheme, K = _scheme_and_segments("LGR/4" if adaptive else kind)  # the refinement starts from LGR 4 x n/4
    pr = {
        "F": hopper_rhs(ocp).serialize(),
        "x0": list(map(float, sc.x0)),
        "xT": list(map(float, sc.xT)),
        "T": float(sc.T),
        "u_max": float(sc.u_max),
        "scheme": scheme,
        "segments": K,
        "degree": intervals // K,
        "tol": TOL,
        "repeats": repeats,
        "adaptive": adaptive,
    }
    if "mpopt" not in PEER_PYTHON and sys.version_info < (3, 12):
        raise PeerSkipped(
            f"MPOPT needs Python >= 3.12, this is {sys.version.split()[0]}: "
            "pass --python PATH to an interpreter with mpopt"
        )
    ans = peer_answer("mpopt", pr)
    t, x, u = (np.asarray(ans[k], dtype=float) for k in ("t", "x", "u"))
    # MPOPT's layout: segment j holds degree_j + 1 nodes and shares its ends with its
    # neighbours; states and controls are the Lagrange polynomials through them.
    starts = np.concatenate([[0], np.cumsum(ans["degrees"])])
    ends = [(a, b + 1) for a, b in zip(starts[:-1], starts[1:])]
    x_seg, u_seg = _segments_from(t, x, u, ends)
    ps = peer_solution(
        ocp,
        f"mpopt:{kind}",
        t,
        x,
        u,
        ans["cost"],
        ans["success"],
        ans["status"],
        PiecewiseLagrange(x_seg),
        PiecewiseLagrange(u_seg),
        t[starts],
    )
    mesh = (
        f"{len(ans['degrees'])} segments of degrees {ans['degrees']}" if adaptive else f"{K} x degree {intervals // K}"
    )
    note = (
        f"{scheme}, {mesh}, MPOPT's defaults (control bounds also at the midpoints, midu = 1); "
        f"Python {ans['python']}, CasADi {ans['casadi']}"
    )
    if adaptive:
        note = (
            f"mpopt_ph_adaptive from 4 x degree {intervals // 4}, max_residual {MPOPT_MAX_RESIDUAL:g}, "
            f"max_iter {MPOPT_MAX_ITER}; solve_s is the whole refinement; " + note
        )
    return {
        "build_s": ans["build_s"],
        "first_call_s": None,
        "times": ans["times"],
        "solver_s": ans["solver_s"],
        "iterations": ans["iterations"],
        "nodes": int(np.unique(t).size),
        "note": note,
    }, ps
