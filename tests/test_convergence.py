"""Convergence orders on a problem with a non-polynomial solution.

``smooth_problem()``: ``x' = u``, ``J = int_0^1 (x^2 + u^2) dt``, ``x(0) = 1``:
``x* = cosh(1 - t)/cosh(1)``, ``J* = tanh(1)``. Analytic, so a pseudospectral
method should converge geometrically (spectrally) in the number of nodes, and a
local scheme algebraically, at its order, in the mesh width h. The observed order
is rockit's ``-log(e[1:]/e[:-1]) / log(2)`` for meshes that double.

Measured with these tests (error in J):

===============  =====================================================  ==========
method           errors                                                 order
===============  =====================================================  ==========
lgl              n = 3..8: 1.3e-3 7.1e-6 3.2e-8 6.8e-11 1.3e-13 (floor)  -2.3 dec/node
lg               4.3e-6 1.7e-8 4.3e-11 7.5e-14 (floor)                   -2.6 dec/node
lgr              7.0e-5 3.7e-7 1.1e-9 2.3e-12 (floor)                    -2.5 dec/node
cgl              n = 8, 16, 32: 1.9e-7 1.6e-9 2.1e-11                    algebraic (see below)
trapezoid        N = 10..80: 2.1e-3 5.4e-4 1.4e-4 3.5e-5                 1.94 1.97 1.99
hermite-simpson  1.5e-7 9.2e-9 5.7e-10 3.6e-11                           4.00 4.00 4.00
mult.-shooting   N = 5..40: 2.0e-3 4.9e-4 1.2e-4 3.1e-5                  2.00 2.00 2.00
===============  =====================================================  ==========
"""

from __future__ import annotations

import numpy as np
import pytest

import methods
from methods import solve
from problems.classic import smooth_problem

ALL = methods.available_methods()

#: Below this the error is IPOPT's tolerance and rounding, not the discretisation.
FLOOR = 1e-12


def order(e):
    """rockit's observed order for errors on meshes that halve h."""
    e = np.asarray(e, dtype=float)
    return -np.log(e[1:] / e[:-1]) / np.log(2)


@pytest.fixture(scope="module")
def smooth():
    return smooth_problem()


def cost_errors(problem, method, counts, **options):
    ocp, known = problem
    errs = []
    for n in counts:
        sol = solve(ocp, method=method, nodes=n, tol=1e-12, verify=False, **options)
        assert sol.success, (method, n, sol.status)
        errs.append(abs(sol.cost - known.cost))
    return np.array(errs)


@pytest.mark.parametrize(
    "method",
    [
        "lgl",
        "lg",
        "lgr",
        pytest.param(
            "cgl",
            marks=pytest.mark.xfail(
                strict=True,
                reason=(
                    "CGL collocation with Clenshaw-Curtis weights converges only algebraically here: "
                    "its KKT conditions discretise the costate equation with the weighted adjoint "
                    "-(w_i/w_j) D_ij, which for Clenshaw-Curtis weights is not a consistent "
                    "differentiation matrix (summation by parts fails), so the control error "
                    "oscillates and decays like N^-2 (2.9e-4 at N=20, 6.5e-5 at N=40); see the report"
                ),
            ),
        ),
    ],
)
def test_pseudospectral_error_falls_geometrically(smooth, method):
    counts = np.arange(3, 9)
    e = cost_errors(smooth, method, counts)
    above = e > FLOOR
    assert above.sum() >= 3, e  # enough points before the floor to fit a rate
    # log10 e against n: at least one decade per two nodes, i.e. slope <= -0.5 ...
    slope = np.polyfit(counts[above], np.log10(e[above]), 1)[0]
    assert slope < -0.5, (slope, e)
    # ... and each step on the way down is itself a drop (no plateau before the floor).
    ratio = e[2:][above[2:]] / e[:-2][above[2:]]
    assert np.all(ratio < 0.1), (ratio, e)
    # Geometric, not algebraic: the log-log slope keeps steepening.
    loglog = np.diff(np.log(e[above])) / np.diff(np.log(counts[above]))
    assert loglog[-1] < loglog[0], loglog
    # And it reaches the floor well before 10 nodes.
    assert e[-1] < 1e-10


def test_cgl_converges_algebraically(smooth):
    # What does hold for CGL (see the xfail above): the error falls with N, at least
    # like N^-4 in J (measured order 6.9 and 6.3 between 8, 16 and 32 nodes).
    counts = np.array([8, 16, 32])
    e = cost_errors(smooth, "cgl", counts)
    assert np.all(np.diff(e) < 0), e
    assert np.all(order(e) > 4), order(e)
    assert e[-1] < 1e-9


LOCAL = {
    # method: (mesh counts, window for the observed order), the scheme's order +- 0.2
    # (0.5 for the fourth-order scheme).
    "trapezoid": ((10, 20, 40, 80), (1.8, 2.2)),
    "hermite-simpson": ((10, 20, 40, 80), (3.5, 4.5)),
    # Piecewise-constant control: O(h) in u, O(h^2) in J (the cost is stationary in u).
    "multiple-shooting": ((5, 10, 20, 40), (1.8, 2.2)),
}


@pytest.mark.parametrize("method", list(LOCAL))
def test_local_scheme_order(smooth, method):
    if method not in ALL:
        pytest.skip(f"{method!r} is not registered yet")
    counts, (lo, hi) = LOCAL[method]
    e = cost_errors(smooth, method, counts)
    assert np.all(e > 1e-11), e  # all above the solver floor, so the fit means something
    p = order(e)
    assert np.all((lo <= p) & (p <= hi)), (p, e)
    # The same as a least-squares slope of log e against log h (h = 1/N).
    slope = np.polyfit(np.log(1.0 / np.asarray(counts)), np.log(e), 1)[0]
    assert lo <= slope <= hi, slope


@pytest.mark.parametrize("method", ["trapezoid", "hermite-simpson"])
def test_local_scheme_final_state_order(smooth, method):
    # The state at t = 1 (free, so it is a genuine output) converges at the same order.
    if method not in ALL:
        pytest.skip(f"{method!r} is not registered yet")
    ocp, known = smooth
    counts, (lo, hi) = LOCAL[method]
    xT = known.x(np.array([1.0]))[0, 0]
    e = [abs(solve(ocp, method=method, nodes=n, tol=1e-12, verify=False).x[-1, 0] - xT) for n in counts]
    p = order(e)
    assert np.all((lo <= p) & (p <= hi)), (p, e)


@pytest.mark.parametrize("family, consistent", [("lgl", True), ("cgl", False)])
def test_weighted_adjoint_consistency_explains_cgl(family, consistent):
    # A Lobatto transcription's KKT conditions (lam_i = -nu_i / w_i) discretise
    # lam' with the operator A_ji = -(w_i / w_j) D_ij. At interior nodes this is a
    # consistent derivative exactly when the quadrature integrates the products
    # p q' of the interpolants (summation by parts): true for LGL (degree 2n - 3),
    # false for Clenshaw-Curtis (degree n - 1). Checked on exp(tau).
    from methods import interpolation, nodes

    errs = []
    for n in (8, 16, 32):
        tau, w = getattr(nodes, family)(n)
        D = interpolation.differentiation_matrix(tau)
        A = -(D * w[:, None]).T / w[:, None]
        errs.append(np.max(np.abs((A @ np.exp(tau) - np.exp(tau))[1:-1])))
    if consistent:
        assert errs[-1] < 1e-9, errs
    else:
        # Decays only like 1/N (measured 6.9e-2, 2.6e-2, 1.1e-2).
        assert errs[-1] > 1e-3 and np.all(order(errs) < 2), errs
