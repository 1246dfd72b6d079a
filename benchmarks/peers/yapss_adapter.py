"""The YAPSS adapter: LG, LGR, LGL on equal segments, solved by :mod:`.yapss_script` here or in its interpreter."""

from __future__ import annotations

import numpy as np

from . import protocol
from .interpolants import PiecewiseLagrange, peer_solution
from .interpreters import peer_answer
from .protocol import hopper_rhs
from .settings import TOL, _scheme_and_segments


def run_yapss(kind, sc, ocp, intervals, repeats):
    scheme, K = _scheme_and_segments(kind)
    n = intervals // K
    pr = {
        "F": protocol.tape(hopper_rhs(ocp)),
        "x0": list(map(float, sc.x0)),
        "xT": list(map(float, sc.xT)),
        "T": float(sc.T),
        "u_max": float(sc.u_max),
        "scheme": scheme,
        "segments": K,
        "points": n,
        "tol": TOL,
        "repeats": repeats,
    }
    ans = peer_answer("yapss", pr)
    t, x, tc, uc = (np.asarray(ans[k], dtype=float) for k in ("t", "x", "t_c", "u_c"))
    # Each segment's support points (YAPSS's layout): LGL shares the segment ends; LGR
    # collocates the start, not the end; LG neither (its end state comes by quadrature).
    stride, count = {"LGL": (n - 1, n), "LGR": (n, n + 1), "LG": (n + 1, n + 1)}[scheme]
    x_seg = [(t[k * stride : k * stride + count], x[k * stride : k * stride + count]) for k in range(K)]
    mc = n - 1 if scheme == "LGL" else n
    u_seg = [(tc[k * mc : k * mc + n], uc[k * mc : k * mc + n]) for k in range(K)]
    breaks = np.linspace(0.0, float(sc.T), K + 1)
    control = PiecewiseLagrange(u_seg, ends=breaks[1:])
    u = control(t)
    own = np.isin(t, tc)  # where a state node is a control node, the tool's own value
    u[own] = uc[np.searchsorted(tc, t[own])]
    ps = peer_solution(
        ocp,
        f"yapss:{kind}",
        t,
        x,
        u,
        ans["cost"],
        ans["ipopt_status"] == 0,
        ans["message"],
        PiecewiseLagrange(x_seg),
        control,
        breaks,
    )
    return {
        "build_s": None,
        "first_call_s": ans["first_s"],
        "times": ans["times"],
        "solver_s": None,
        "iterations": None,
        "nodes": t.size,
        "note": f"{scheme.lower()}, {K} x {n} collocation points, derivatives 'auto' (CasADi), IPOPT "
        "through YAPSS's own binding; solve_s includes the NLP build, which every solve() repeats; "
        f"YAPSS {ans['yapss']}, Python {ans['python']}, CasADi {ans['casadi']}",
    }, ps
