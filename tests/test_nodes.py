"""Tests of methods.nodes and methods.interpolation against closed forms and exactness properties.

Nothing here is a snapshot of the module's own output: nodes and weights are
checked against closed forms for small n, against an independent library
(``scipy.special.roots_jacobi``) and, when mpmath is present, against
40-digit references; matrices against closed forms (the corrected LGL Eq. (15)
of the hopper paper, Trefethen's ``cheb``) and against exact derivatives of
polynomials.

Tolerances. Differentiation on n points has a condition number ~N^2
(N = n - 1), so errors are measured relative to N(N+1)/2 = max |P_N'| and
bounded by ``4 N^2 eps`` (1.4e-12 at N = 40). Measured at N = 40 over 200
random polynomials of exact degree N: LGL 7.0e-14, LG 4.9e-14, LGR 5.2e-14,
CGL 1.2e-13, off-support points 8.9e-15, i.e. 12-150 times inside the bound.
Against the closed forms at N = 40: corrected Eq. (15) 3.0e-11 absolute
(7.4e-14 of max |D| = N(N+1)/4), Trefethen's cheb 2.7e-12 absolute.
"""

import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import legendre
from scipy.special import roots_jacobi

from methods.interpolation import barycentric_weights, differentiation_matrix, interpolation_matrix
from methods.nodes import cgl, lg, lgl, lgr

EPS = np.finfo(float).eps
DEGREES = [5, 10, 40]  # N, the polynomial degree carried by the support
FAMILIES = ["lgl", "lg", "lgr", "cgl"]
# database=None: no example database is kept between runs; deadline=None: the
# first call of a parametrised case pays for building its matrix.
FAST = settings(max_examples=15, deadline=None, database=None)


def legendre_P(k, x):
    return legendre.legval(x, np.eye(k + 1)[k])


def d_tol(N):
    """Bound on differentiation error relative to N(N+1)/2; see module doc."""
    return 4 * N**2 * EPS


def support_and_collocation(family, N):
    """(support, at) for a degree-N state polynomial of each family.

    LGL and CGL collocate at all N + 1 support points; LG adds -1 to the
    N Gauss points, LGR adds +1 to the N Radau points, and both collocate
    only at their own N points (Benson 2006, Garg 2010).
    """
    if family == "lgl":
        tau, _ = lgl(N + 1)
        return tau, tau
    if family == "cgl":
        tau, _ = cgl(N + 1)
        return tau, tau
    if family == "lg":
        tau, _ = lg(N)
        return np.concatenate(([-1.0], tau)), tau
    tau, _ = lgr(N)
    return np.concatenate((tau, [1.0])), tau


_MATRICES = {}


def collocation_matrix(family, N):
    # Hypothesis calls the test body many times per case; the matrix depends
    # on (family, N) only.
    if (family, N) not in _MATRICES:
        support, at = support_and_collocation(family, N)
        _MATRICES[family, N] = support, at, differentiation_matrix(support, at)
    return _MATRICES[family, N]


def top_degree_coefficients(N):
    """Legendre coefficients in [-1, 1] with c_N = 1, so the degree is N."""
    return st.lists(st.floats(-1, 1), min_size=N, max_size=N).map(lambda c: np.array(c + [1.0]))


def random_polynomials(N, count=50, seed=0):
    """Legendre coefficients, one polynomial of exact degree N per column."""
    c = np.random.default_rng(seed).uniform(-1, 1, (N + 1, count))
    c[N] = 1.0
    return c


def values_and_derivatives(c, support, at):
    """Columns of polynomial values on `support` and derivatives at `at`."""
    return (
        legendre.legval(support, c).T,
        legendre.legval(at, legendre.legder(c, axis=0)).T,
    )


family_and_degree = st.tuples(st.sampled_from(FAMILIES), st.sampled_from(DEGREES))
points_in_interval = st.lists(st.floats(-1, 1), min_size=1, max_size=12).map(np.array)


# --------------------------------------------------------------------------
# Nodes and weights: closed forms
# --------------------------------------------------------------------------


def test_lgl_closed_forms():
    tau, w = lgl(4)
    s5 = math.sqrt(5) / 5
    np.testing.assert_allclose(tau, [-1, -s5, s5, 1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(w, [1 / 6, 5 / 6, 5 / 6, 1 / 6], rtol=1e-15)

    tau, w = lgl(5)
    s21 = math.sqrt(21) / 7
    np.testing.assert_allclose(tau, [-1, -s21, 0, s21, 1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(w, [1 / 10, 49 / 90, 32 / 45, 49 / 90, 1 / 10], rtol=1e-15)
    assert tau[2] == 0.0

    tau, w = lgl(2)
    np.testing.assert_array_equal(tau, [-1, 1])
    np.testing.assert_allclose(w, [1, 1], rtol=1e-15)


def test_lg_closed_forms():
    tau, w = lg(2)
    np.testing.assert_allclose(tau, [-1 / math.sqrt(3), 1 / math.sqrt(3)])
    np.testing.assert_allclose(w, [1, 1], rtol=1e-15)
    tau, w = lg(3)
    s = math.sqrt(3 / 5)
    np.testing.assert_allclose(tau, [-s, 0, s], rtol=0, atol=1e-15)
    np.testing.assert_allclose(w, [5 / 9, 8 / 9, 5 / 9], rtol=1e-15)


def test_lgr_closed_forms():
    tau, w = lgr(1)
    np.testing.assert_array_equal(tau, [-1])
    np.testing.assert_allclose(w, [2])
    tau, w = lgr(2)
    np.testing.assert_allclose(tau, [-1, 1 / 3], rtol=0, atol=1e-15)
    np.testing.assert_allclose(w, [1 / 2, 3 / 2], rtol=1e-15)
    # Three-point Radau rule (Abramowitz & Stegun 25.4.31).
    tau, w = lgr(3)
    s6 = math.sqrt(6)
    np.testing.assert_allclose(tau, [-1, (1 - s6) / 5, (1 + s6) / 5], rtol=0, atol=1e-15)
    np.testing.assert_allclose(w, [2 / 9, (16 + s6) / 18, (16 - s6) / 18], rtol=1e-14)


def test_cgl_closed_forms():
    tau, w = cgl(2)  # trapezoid rule
    np.testing.assert_array_equal(tau, [-1, 1])
    np.testing.assert_allclose(w, [1, 1], rtol=1e-15)
    tau, w = cgl(3)  # Simpson's rule
    np.testing.assert_array_equal(tau, [-1, 0, 1])
    np.testing.assert_allclose(w, [1 / 3, 4 / 3, 1 / 3], rtol=1e-15)
    tau, w = cgl(5)
    s2 = math.sqrt(2) / 2
    np.testing.assert_allclose(tau, [-1, -s2, 0, s2, 1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(w, np.array([1, 8, 12, 8, 1]) / 15, rtol=1e-14)
    for N in DEGREES:
        tau, _ = cgl(N + 1)
        k = np.arange(N + 1)
        np.testing.assert_allclose(tau, -np.cos(np.pi * k / N), rtol=0, atol=2 * EPS)


@pytest.mark.parametrize("N", DEGREES)
def test_lgl_and_lgr_match_gauss_jacobi(N):
    # Interior LGL points are the Gauss points of the weight 1 - tau^2 and
    # interior LGR points those of 1 + tau; their weights are the
    # Gauss-Jacobi ones divided by that weight. scipy computes these by an
    # independent algorithm (Golub-Welsch plus Newton).
    tau, w = lgl(N + 1)
    x, lam = roots_jacobi(N - 1, 1, 1)
    np.testing.assert_allclose(tau[1:-1], x, rtol=0, atol=1e-14)
    np.testing.assert_allclose(w[1:-1], lam / (1 - x**2), rtol=1e-12)

    tau, w = lgr(N)
    x, lam = roots_jacobi(N - 1, 0, 1)
    np.testing.assert_allclose(tau[1:], x, rtol=0, atol=1e-14)
    np.testing.assert_allclose(w[1:], lam / (1 + x), rtol=1e-12)


@pytest.mark.parametrize("n", [5, 10, 40])
def test_lgr_weights_match_the_radau_closed_form(n):
    # The module computes the same weights through a Christoffel sum; the
    # closed form w_i = (1 - tau_i) / (n^2 P_{n-1}(tau_i)^2) loses ~n^2 ulps
    # near +1, hence the looser tolerance.
    tau, w = lgr(n)
    assert w[0] == 2 / n**2
    closed = (1 - tau[1:]) / (n**2 * legendre_P(n - 1, tau[1:]) ** 2)
    np.testing.assert_allclose(w[1:], closed, rtol=1e-11)


def _mp_legendre(mp, k, x):
    """[P_0(x), ..., P_k(x)] by the three-term recurrence, in mpmath."""
    p = [mp.mpf(1), x]
    for m in range(1, k):
        p.append(((2 * m + 1) * x * p[m] - m * p[m - 1]) / (m + 1))
    return p


def test_n81_nodes_and_weights_to_1e_14_against_40_digits():
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 40
    n = 81
    N = n - 1
    # The points nearest the ends (where the weights are most sensitive)
    # and every tenth one in between keep the test fast.
    sample = sorted({*range(1, 7), *range(n - 7, n - 1), *range(1, n - 1, 10)})

    def newton(f, x0):
        x = mp.mpf(float(x0))
        for _ in range(2):  # quadratic convergence from ~1e-15
            value, slope = f(x)
            x -= value / slope
        return x

    def derivative(p, k, x):
        return k * (x * p[k] - p[k - 1]) / (x**2 - 1)

    def lobatto(x):  # P_N' and P_N'' from (1 - x^2) P'' = 2x P' - N(N+1) P
        p = _mp_legendre(mp, N, x)
        dp = derivative(p, N, x)
        return dp, (2 * x * dp - N * (N + 1) * p[N]) / (1 - x**2)

    def radau(x):
        p = _mp_legendre(mp, n, x)
        return p[n - 1] + p[n], derivative(p, n - 1, x) + derivative(p, n, x)

    tau, w = lgl(n)
    for i in sample:
        ref = newton(lobatto, tau[i])
        assert abs(tau[i] - float(ref)) < 1e-14
        w_ref = 2 / (N * (N + 1) * _mp_legendre(mp, N, ref)[N] ** 2)
        assert abs(w[i] / float(w_ref) - 1) < 1e-13

    tau, w = lgr(n)
    for i in sample:
        ref = newton(radau, tau[i])
        assert abs(tau[i] - float(ref)) < 1e-14
        w_ref = (1 - ref) / (n**2 * _mp_legendre(mp, n - 1, ref)[n - 1] ** 2)
        assert abs(w[i] / float(w_ref) - 1) < 1e-13


# --------------------------------------------------------------------------
# Nodes and weights: structure and quadrature exactness
# --------------------------------------------------------------------------

RULES = {"lgl": lgl, "lg": lg, "lgr": lgr, "cgl": cgl}


def exact_degree(family, n):
    return {"lgl": 2 * n - 3, "lg": 2 * n - 1, "lgr": 2 * n - 2, "cgl": n - 1}[family]


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("n", [2, 3, 6, 11, 41])
def test_points_are_ascending_in_the_interval_with_positive_weights(family, n):
    tau, w = RULES[family](n)
    assert tau.shape == w.shape == (n,)
    assert np.all(np.diff(tau) > 0)
    assert np.all(w > 0)
    assert abs(w.sum() - 2) < 1e-14
    assert -1 <= tau[0] and tau[-1] <= 1
    if family in ("lgl", "cgl"):
        assert tau[0] == -1 and tau[-1] == 1
        np.testing.assert_array_equal(tau, -tau[::-1])
        np.testing.assert_allclose(w, w[::-1], rtol=1e-14)
    if family == "lg":
        assert -1 < tau[0] and tau[-1] < 1
        np.testing.assert_array_equal(tau, -tau[::-1])
    if family == "lgr":
        assert tau[0] == -1 and tau[-1] < 1


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("N", DEGREES)
def test_quadrature_is_exact_to_its_degree_and_no_further(family, N):
    n = N + 1 if family in ("lgl", "cgl") else N
    tau, w = RULES[family](n)
    degree = exact_degree(family, n)
    # Legendre polynomials rather than monomials: |P_k| <= 1, so the rounding
    # error of the sum stays ~n eps at every degree, and the exact integral
    # is 2 for k = 0, else 0.
    integrals = w @ legendre.legvander(tau, degree + 2)
    exact = np.zeros(degree + 1)
    exact[0] = 2.0
    np.testing.assert_allclose(integrals[: degree + 1], exact, rtol=0, atol=1e-13)
    if family == "cgl":
        # Clenshaw-Curtis is symmetric, so it also integrates the odd
        # polynomial of degree n when n is odd; it fails at the next degree.
        if n % 2 == 1:
            assert abs(integrals[n]) < 1e-13
        first_failure = n if n % 2 == 0 else n + 1
        assert abs(integrals[first_failure]) > 1e-7
    else:
        assert abs(integrals[degree + 1]) > 1e-2


@pytest.mark.parametrize("family", ["lgl", "lg", "lgr"])
@pytest.mark.parametrize("N", [5, 10])
def test_quadrature_integrates_monomials(family, N):
    n = N + 1 if family == "lgl" else N
    tau, w = RULES[family](n)
    for d in range(exact_degree(family, n) + 1):
        exact = 2 / (d + 1) if d % 2 == 0 else 0.0
        assert abs(w @ tau**d - exact) < 1e-14, d


# --------------------------------------------------------------------------
# Barycentric weights
# --------------------------------------------------------------------------


@given(
    st.lists(st.floats(-3, 3), min_size=1, max_size=8, unique=True).filter(
        lambda p: len(p) < 2 or np.diff(np.sort(p)).min() > 1e-3
    )
)
@FAST
def test_barycentric_weights_follow_the_product_definition(points):
    tau = np.array(points)
    v = barycentric_weights(tau)
    raw = np.array([1 / np.prod(tau[j] - np.delete(tau, j)) for j in range(tau.size)])
    assert np.abs(v).max() == 1.0
    np.testing.assert_allclose(v, raw / np.abs(raw).max(), rtol=1e-12)


@pytest.mark.parametrize("n", [3, 12, 41])
def test_barycentric_weights_closed_forms(n):
    sign = (-1.0) ** (n - 1 - np.arange(n))  # ascending points
    # Chebyshev extrema: v_j = (-1)^j, halved at the ends (Berrut &
    # Trefethen 2004, Sec. 5).
    tau, _ = cgl(n)
    expected = sign.copy()
    expected[[0, -1]] /= 2
    np.testing.assert_allclose(barycentric_weights(tau), expected, atol=1e-13)
    # Legendre points: v_j ~ (-1)^j sqrt(w_j) for LGL and
    # (-1)^j sqrt((1 - tau_j^2) w_j) for LG (Wang, Huybrechs & Vandewalle,
    # Math. Comp. 83, 2014).
    tau, w = lgl(n)
    expected = sign * np.sqrt(w)
    np.testing.assert_allclose(barycentric_weights(tau), expected / np.abs(expected).max(), atol=1e-12)
    tau, w = lg(n)
    expected = sign * np.sqrt((1 - tau**2) * w)
    np.testing.assert_allclose(barycentric_weights(tau), expected / np.abs(expected).max(), atol=1e-12)


@pytest.mark.parametrize("scale", [1e3, 1e-3])
def test_barycentric_weights_survive_long_intervals(scale):
    # 300 points spread over [0, 2000] would overflow the raw product
    # (~1000^299) and over [0, 0.002] underflow it; the normalised weights
    # are invariant under affine maps.
    tau, _ = cgl(300)
    v = barycentric_weights(scale * (tau + 1))
    assert np.all(np.isfinite(v))
    np.testing.assert_allclose(v, barycentric_weights(tau), atol=1e-12)


# --------------------------------------------------------------------------
# Differentiation matrices
# --------------------------------------------------------------------------


@pytest.mark.parametrize("N", DEGREES)
def test_lgl_matrix_matches_corrected_eq15(N):
    tau, _ = lgl(N + 1)
    D = differentiation_matrix(tau)
    P = legendre_P(N, tau)
    gap = tau[:, None] - tau[None, :]
    np.fill_diagonal(gap, 1.0)
    closed = P[:, None] / P[None, :] / gap
    np.fill_diagonal(closed, 0.0)
    closed[0, 0] = -N * (N + 1) / 4
    closed[N, N] = N * (N + 1) / 4
    # Measured: 1.5e-14 (N=10), 7.4e-14 (N=40) relative to max |D| = N(N+1)/4.
    np.testing.assert_allclose(D, closed, rtol=0, atol=d_tol(N) * N * (N + 1) / 4)
    assert D[0, 0] < 0 < D[N, N]


@pytest.mark.parametrize("N", DEGREES)
def test_cgl_matrix_matches_trefethen_cheb(N):
    # Trefethen's cheb(N) closed form (Spectral Methods in MATLAB, Ch. 6), on
    # x_j = cos(j pi / N), which is *descending*.
    j = np.arange(N + 1)
    x = np.cos(np.pi * j / N)
    c = np.where((j == 0) | (j == N), 2.0, 1.0) * (-1.0) ** j
    gap = x[:, None] - x[None, :]
    np.fill_diagonal(gap, 1.0)
    cheb = (c[:, None] / c[None, :]) / gap
    cheb[j[1:-1], j[1:-1]] = -x[1:-1] / (2 * (1 - x[1:-1] ** 2))
    cheb[0, 0] = (2 * N**2 + 1) / 6
    cheb[N, N] = -(2 * N**2 + 1) / 6

    tau, _ = cgl(N + 1)
    D = differentiation_matrix(tau)
    # Reversing the points reverses rows and columns; the corner that was
    # +(2N^2 + 1)/6 at x = +1 is now the last one.
    np.testing.assert_allclose(D, cheb[::-1, ::-1], rtol=0, atol=d_tol(N) * (2 * N**2 + 1) / 6)
    assert D[0, 0] == pytest.approx(-(2 * N**2 + 1) / 6, rel=1e-13)
    assert D[N, N] == pytest.approx((2 * N**2 + 1) / 6, rel=1e-13)


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("N", DEGREES)
def test_collocation_matrix_shapes(family, N):
    support, at, D = collocation_matrix(family, N)
    assert D.shape == (at.size, support.size) == ((N + 1, N + 1) if family in ("lgl", "cgl") else (N, N + 1))
    np.testing.assert_allclose(D.sum(axis=1), 0, atol=d_tol(N) * N**2)


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("N", DEGREES)
def test_collocation_matrix_differentiates_degree_N_exactly(family, N):
    support, at, D = collocation_matrix(family, N)
    f, df = values_and_derivatives(random_polynomials(N), support, at)
    assert np.abs(D @ f - df).max() <= d_tol(N) * N * (N + 1) / 2


@given(family_and_degree, st.data())
@FAST
def test_collocation_matrix_differentiates_any_degree_N_polynomial(case, data):
    family, N = case
    support, at, D = collocation_matrix(family, N)
    c = data.draw(top_degree_coefficients(N))
    f, df = values_and_derivatives(c, support, at)
    assert np.abs(D @ f - df).max() <= d_tol(N) * N * (N + 1) / 2


@pytest.mark.parametrize("N", DEGREES)
def test_collocation_matrix_differentiates_each_legendre_polynomial(N):
    tau, _ = lgl(N + 1)
    D = differentiation_matrix(tau)
    for k in range(N + 1):
        c = np.eye(k + 1)[k]
        exact = legendre.legval(tau, legendre.legder(c))
        assert np.abs(D @ legendre_P(k, tau) - exact).max() <= d_tol(N) * max(1, k * (k + 1) / 2)


def test_default_at_is_the_support():
    tau, _ = lgr(7)
    np.testing.assert_array_equal(differentiation_matrix(tau), differentiation_matrix(tau, at=tau))


@given(st.sampled_from(DEGREES), points_in_interval, st.data())
@FAST
def test_matrix_off_the_support_differentiates_exactly(N, at, data):
    tau, _ = lgl(N + 1)
    c = data.draw(top_degree_coefficients(N))
    D = differentiation_matrix(tau, at)
    assert D.shape == (at.size, N + 1)
    f, df = values_and_derivatives(c, tau, at)
    assert np.abs(D @ f - df).max() <= d_tol(N) * N * (N + 1) / 2


@pytest.mark.parametrize("offset", [1e-6, 1e-10, 1e-14])
def test_matrix_just_off_a_support_point_stays_accurate(offset):
    # The general barycentric derivative loses eps/offset in the entry of
    # the nearest support point unless that entry is taken from the row sum;
    # at offset 1e-14 the naive formula is off by ~1e-3.
    N = 10
    tau, _ = lgl(N + 1)
    at = tau[:-1] + offset
    c = np.linspace(-1, 1, N + 1)
    error = np.abs(differentiation_matrix(tau, at) @ legendre.legval(tau, c) - legendre.legval(at, legendre.legder(c)))
    assert error.max() <= d_tol(N) * N * (N + 1) / 2


def test_points_within_underflow_distance_of_a_support_point():
    # Found by hypothesis: 1 / (5e-324 - 0) overflows, so without scaling by
    # the nearest gap these rows were inf / inf = nan.
    tau, _ = cgl(11)  # contains 0
    at = np.array([5e-324, -5e-324, 1e-300])
    f = tau**3 - tau
    np.testing.assert_allclose(interpolation_matrix(tau, at) @ f, 0, atol=1e-15)
    np.testing.assert_allclose(differentiation_matrix(tau, at) @ f, -1, rtol=0, atol=1e-13)


def test_matrix_with_mixed_rows_matches_the_separate_rows():
    tau, _ = lgr(9)
    support = np.concatenate((tau, [1.0]))
    on, off = tau[[2, 5]], np.array([0.123, -0.77])
    D = differentiation_matrix(support, np.array([off[0], on[0], off[1], on[1]]))
    np.testing.assert_array_equal(D[[1, 3]], differentiation_matrix(support, on))
    np.testing.assert_array_equal(D[[0, 2]], differentiation_matrix(support, off))


def test_single_point_support_is_constant():
    np.testing.assert_array_equal(differentiation_matrix([0.3], [0.3, 2.0]), 0)
    np.testing.assert_array_equal(interpolation_matrix([0.3], [0.3, 2.0]), 1)


def test_matrices_accept_unsorted_support():
    tau, _ = lgl(8)
    order = np.random.default_rng(0).permutation(8)
    at = np.array([-0.4, tau[3], 0.9])
    np.testing.assert_allclose(
        differentiation_matrix(tau[order], at),
        differentiation_matrix(tau, at)[:, order],
        atol=1e-13,
    )
    np.testing.assert_allclose(
        interpolation_matrix(tau[order], at),
        interpolation_matrix(tau, at)[:, order],
        atol=1e-15,
    )


# --------------------------------------------------------------------------
# Interpolation matrices
# --------------------------------------------------------------------------


@given(family_and_degree, points_in_interval, st.data())
@FAST
def test_interpolation_reproduces_degree_N_polynomials(case, at, data):
    family, N = case
    support, _ = support_and_collocation(family, N)
    c = data.draw(top_degree_coefficients(N))
    L = interpolation_matrix(support, at)
    # |c_k| <= 1 and |P_k| <= 1 bound the values by N + 1.
    np.testing.assert_allclose(
        L @ legendre.legval(support, c),
        legendre.legval(at, c),
        rtol=0,
        atol=100 * EPS * (N + 1),
    )


def test_interpolation_rows_on_support_points_are_unit_rows():
    tau, _ = lg(6)
    support = np.concatenate(([-1.0], tau))
    at = np.array([tau[3], 0.01, -1.0])
    L = interpolation_matrix(support, at)
    np.testing.assert_array_equal(L[0], np.eye(7)[4])
    np.testing.assert_array_equal(L[2], np.eye(7)[0])
    assert abs(L[1].sum() - 1) < 1e-15


# --------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "rule, minimum, family",
    [(lgl, 2, "LGL"), (lg, 1, "LG"), (lgr, 1, "LGR"), (cgl, 2, "CGL")],
)
@pytest.mark.parametrize("bad", ["too small", 2.0, True, "3", None])
def test_bad_point_counts_are_named(rule, minimum, family, bad):
    n = minimum - 1 if bad == "too small" else bad
    message = f"`n` must be an integer >= {minimum} for {family}, got {n!r}"
    with pytest.raises(ValueError, match=re.escape(message)):
        rule(n)


def test_numpy_integer_counts_are_accepted():
    tau, w = lgl(np.int64(4))
    np.testing.assert_allclose(w, [1 / 6, 5 / 6, 5 / 6, 1 / 6], rtol=1e-15)


@pytest.mark.parametrize(
    "support, message",
    [
        ([[0.0, 1.0], [2.0, 3.0]], "`support` must be 1-D, got shape (2, 2)"),
        (0.5, "`support` must be 1-D, got shape ()"),
        ([0.0, np.nan], "`support` must contain only finite values"),
        ([0.0, np.inf], "`support` must contain only finite values"),
        (
            [0.5, 0.0, 0.5],
            "`support` points must be distinct, got 0.5 more than once",
        ),
        ([], "`support` must contain at least one point"),
        ([0.0, 1j], "`support` must be a 1-D array of real numbers"),
        (["a", "b"], "`support` must be a 1-D array of real numbers"),
        ([0.0, None], "`support` must be a 1-D array of real numbers"),
        ([[0.0], [1.0, 2.0]], "`support` must be a 1-D array of real numbers"),
    ],
)
def test_bad_support_is_named(support, message):
    for call in (
        lambda: differentiation_matrix(support),
        lambda: differentiation_matrix(support, [0.25]),
        lambda: interpolation_matrix(support, [0.25]),
    ):
        with pytest.raises(ValueError, match=re.escape(message)):
            call()


def test_bad_barycentric_points_are_named():
    repeated = "`tau` points must be distinct, got 1.0 more than once"
    with pytest.raises(ValueError, match=re.escape(repeated)):
        barycentric_weights([1.0, 1.0])
    not_1d = "`tau` must be 1-D, got shape (1, 2)"
    with pytest.raises(ValueError, match=re.escape(not_1d)):
        barycentric_weights([[1.0, 2.0]])


@pytest.mark.parametrize(
    "at, message",
    [
        ([[0.0, 0.5]], "`at` must be 1-D, got shape (1, 2)"),
        (0.5, "`at` must be 1-D, got shape ()"),
        ([0.0, np.nan], "`at` must contain only finite values"),
        (["x"], "`at` must be a 1-D array of real numbers"),
    ],
)
def test_bad_evaluation_points_are_named(at, message):
    for function in (differentiation_matrix, interpolation_matrix):
        with pytest.raises(ValueError, match=re.escape(message)):
            function([-1.0, 0.0, 1.0], at)


def test_repeated_evaluation_points_are_allowed():
    D = differentiation_matrix([-1.0, 0.0, 1.0], [0.5, 0.5])
    np.testing.assert_array_equal(D[0], D[1])
