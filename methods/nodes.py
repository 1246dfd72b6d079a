"""Quadrature nodes and weights on [-1, 1]: the LGL, LG, LGR and CGL families.

The pseudospectral transcriptions in :mod:`methods` differ only in their node
data: which points carry the state polynomial (the *support*) and at which of
them the dynamics are collocated. This module supplies that data for four
families, all on the reference interval ``tau`` in [-1, 1] with ascending
points:

========  ==========================================  ==========================
function  points                                      quadrature exact to degree
========  ==========================================  ==========================
`lgl`     Legendre-Gauss-Lobatto, both ends           2n - 3
`lg`      Legendre-Gauss, interior only               2n - 1
`lgr`     Legendre-Gauss-Radau, -1 but not +1         2n - 2
`cgl`     Chebyshev-Gauss-Lobatto, both ends          n - 1 (Clenshaw-Curtis)
========  ==========================================  ==========================

The Lagrange interpolation and differentiation matrices on these (or any
distinct) support points are in :mod:`methods.interpolation`.

Roots come from :mod:`numpy.polynomial` (companion-matrix eigenvalues). At
n = 81 the LGL roots agree with 40-digit references to 3e-15 and are used as
they are; the LGR roots (8.5e-15) get one Newton step because their weights
are sensitive to node errors near +1 (see `lgr`).

References
----------
.. [1] F. Fahroo and I. M. Ross, "Costate estimation by a Legendre
   pseudospectral method", J. Guidance, Control, and Dynamics 24(2),
   270-277, 2001.
.. [2] D. A. Benson, G. T. Huntington, T. P. Thorvaldsen and A. V. Rao,
   "Direct trajectory optimization and costate estimation via an orthogonal
   collocation method", J. Guidance, Control, and Dynamics 29(6),
   1435-1440, 2006.
.. [3] D. Garg, M. Patterson, W. W. Hager, A. V. Rao, D. A. Benson and
   G. T. Huntington, "A unified framework for the numerical solution of
   optimal control problems using pseudospectral methods", Automatica 46(11),
   1843-1851, 2010.
.. [4] L. N. Trefethen, "Spectral Methods in MATLAB", SIAM, 2000.
"""

from __future__ import annotations

import numbers

import numpy as np
from numpy.polynomial import chebyshev, legendre

__all__ = [
    "lgl",
    "lg",
    "lgr",
    "cgl",
]


def _check_count(n, minimum: int, family: str) -> int:
    # bool is an Integral subclass, but lgl(True) is a bug, not a request for
    # one point.
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < minimum:
        raise ValueError(f"`n` must be an integer >= {minimum} for {family}, got {n!r}")
    return int(n)


def _legendre_basis(degree: int) -> np.ndarray:
    coefficients = np.zeros(degree + 1)
    coefficients[degree] = 1.0
    return coefficients


def lgl(n: int) -> tuple[np.ndarray, np.ndarray]:
    r"""Legendre-Gauss-Lobatto points and quadrature weights.

    Parameters
    ----------
    n : int
        Number of points, ``n >= 2``. With ``N = n - 1`` the points carry a
        polynomial of degree ``N``.

    Returns
    -------
    tau : ndarray, shape (n,)
        Ascending points: -1, the ``N - 1`` roots of :math:`P_N'`, and +1.
        Exactly antisymmetric, ``tau[i] == -tau[n - 1 - i]``.
    w : ndarray, shape (n,)
        Quadrature weights, positive, summing to 2.

    Raises
    ------
    ValueError
        If `n` is not an integer >= 2.

    Notes
    -----
    With :math:`P_N` the Legendre polynomial of degree :math:`N = n - 1`,

    .. math::

        (1 - \tau^2) P_N'(\tau) = 0, \qquad
        w_i = \frac{2}{N (N + 1) P_N(\tau_i)^2},

    and :math:`\sum_i w_i f(\tau_i) = \int_{-1}^{1} f(\tau)\,d\tau` for every
    polynomial :math:`f` of degree :math:`\le 2N - 1 = 2n - 3`.

    The weight formula evaluates :math:`P_N` at its own extrema, where it is
    stationary, so a root error :math:`\delta` perturbs the weights only by
    :math:`O(\delta^2)`.

    References
    ----------
    .. [1] F. Fahroo and I. M. Ross, "Costate estimation by a Legendre
       pseudospectral method", J. Guidance, Control, and Dynamics 24(2),
       270-277, 2001.

    Examples
    --------
    >>> tau, w = lgl(4)
    >>> np.allclose(tau, [-1, -np.sqrt(5) / 5, np.sqrt(5) / 5, 1])
    True
    >>> np.allclose(w, [1 / 6, 5 / 6, 5 / 6, 1 / 6])
    True
    """
    n = _check_count(n, 2, "LGL")
    N = n - 1
    p_N = _legendre_basis(N)
    interior = np.sort(legendre.legroots(legendre.legder(p_N)))
    tau = np.concatenate(([-1.0], interior, [1.0]))
    # The eigenvalue solver does not return exactly mirrored roots; averaging
    # with the mirror image restores the symmetry of the exact node set (and
    # makes the middle node exactly 0 for odd n) without losing accuracy.
    tau = (tau - tau[::-1]) / 2
    w = 2.0 / (N * (N + 1) * legendre.legval(tau, p_N) ** 2)
    return tau, w


def lg(n: int) -> tuple[np.ndarray, np.ndarray]:
    r"""Legendre-Gauss points and quadrature weights.

    Parameters
    ----------
    n : int
        Number of points, ``n >= 1``.

    Returns
    -------
    tau : ndarray, shape (n,)
        Ascending roots of :math:`P_n`, all strictly inside (-1, 1).
    w : ndarray, shape (n,)
        Quadrature weights, positive, summing to 2.

    Raises
    ------
    ValueError
        If `n` is not an integer >= 1.

    Notes
    -----
    .. math::

        P_n(\tau_i) = 0, \qquad
        w_i = \frac{2}{(1 - \tau_i^2) P_n'(\tau_i)^2},

    exact for polynomials of degree :math:`\le 2n - 1`. This is
    :func:`numpy.polynomial.legendre.leggauss`, which already refines the
    roots by one Newton step and symmetrises them.

    In the Gauss pseudospectral method the state is supported on the
    ``n`` points plus the initial point -1, and the dynamics are collocated
    at the ``n`` Gauss points only.

    References
    ----------
    .. [1] D. A. Benson, G. T. Huntington, T. P. Thorvaldsen and A. V. Rao,
       "Direct trajectory optimization and costate estimation via an
       orthogonal collocation method", J. Guidance, Control, and Dynamics
       29(6), 1435-1440, 2006.
    .. [2] D. Garg et al., "A unified framework for the numerical solution of
       optimal control problems using pseudospectral methods", Automatica
       46(11), 1843-1851, 2010.
    """
    n = _check_count(n, 1, "LG")
    return legendre.leggauss(n)


def lgr(n: int) -> tuple[np.ndarray, np.ndarray]:
    r"""Legendre-Gauss-Radau points (including -1) and quadrature weights.

    Parameters
    ----------
    n : int
        Number of points, ``n >= 1``.

    Returns
    -------
    tau : ndarray, shape (n,)
        Ascending roots of :math:`P_{n-1} + P_n`; ``tau[0] == -1`` exactly
        and every other point lies in (-1, 1). +1 is not a point.
    w : ndarray, shape (n,)
        Quadrature weights, positive, summing to 2.

    Raises
    ------
    ValueError
        If `n` is not an integer >= 1.

    Notes
    -----
    .. math::

        P_{n-1}(\tau_i) + P_n(\tau_i) = 0, \qquad
        w_0 = \frac{2}{n^2}, \qquad
        w_i = \frac{1 - \tau_i}{n^2 P_{n-1}(\tau_i)^2}, \quad i \ge 1,

    exact for polynomials of degree :math:`\le 2n - 2`.

    The interior points are the Gauss points of the weight :math:`1 + \tau`,
    whose orthogonal polynomials are the Jacobi polynomials
    :math:`P_k^{(0,1)} = (P_k + P_{k+1}) / (1 + \tau)` with
    :math:`\int_{-1}^{1} (1 + \tau) (P_k^{(0,1)})^2 d\tau = 2 / (k + 1)`.
    Their Christoffel numbers give the same interior weights in the form
    that is computed,

    .. math::

        w_i = \frac{1 + \tau_i}
                   {\sum_{k=0}^{n-2} \frac{k+1}{2}
                    \bigl(P_k(\tau_i) + P_{k+1}(\tau_i)\bigr)^2},
        \quad i \ge 1,

    because it is far less sensitive to rounding in :math:`\tau_i` near +1.
    The roots are refined by one Newton step on :math:`P_{n-1} + P_n`.

    In the Radau pseudospectral method the state is supported on the ``n``
    points plus the final point +1, and the dynamics are collocated at the
    ``n`` Radau points only.

    References
    ----------
    .. [1] D. Garg et al., "A unified framework for the numerical solution of
       optimal control problems using pseudospectral methods", Automatica
       46(11), 1843-1851, 2010.
    """
    n = _check_count(n, 1, "LGR")
    radau = np.zeros(n + 1)
    radau[n - 1 :] = 1.0
    # -1 is an exact root (P_k(-1) = (-1)^k), which the eigenvalue solver
    # returns only to ~1e-15; it is replaced by the exact value because
    # callers test tau[0] == -1 to find the initial point.
    roots = np.sort(legendre.legroots(radau))[1:]
    # The other roots are off by up to 8.5e-15 at n = 81, and the weights
    # amplify a node error near +1 by ~n^2; one Newton step brings them to
    # ~1e-16 (measured against 40-digit references).
    interior = roots - legendre.legval(roots, radau) / legendre.legval(roots, legendre.legder(radau))
    tau = np.concatenate(([-1.0], interior))
    # The closed form (1 - tau) / (n^2 P_{n-1}^2) varies fast near +1, which
    # turns a 1-ulp node error into a 3e-12 weight error at n = 81; the
    # Christoffel sum below is the same number but varies slowly in tau
    # (2e-14 at n = 81).
    legendre_values = legendre.legvander(interior, n - 1)
    # Column k is (1 + tau) P_k^{(0,1)}(tau) = P_k(tau) + P_{k+1}(tau).
    scaled_jacobi = legendre_values[:, :-1] + legendre_values[:, 1:]
    k = np.arange(n - 1)
    w = np.empty(n)
    w[0] = 2.0 / n**2
    w[1:] = (1.0 + interior) / (scaled_jacobi**2 @ ((k + 1) / 2.0))
    return tau, w


def cgl(n: int) -> tuple[np.ndarray, np.ndarray]:
    r"""Chebyshev-Gauss-Lobatto points and Clenshaw-Curtis weights.

    Parameters
    ----------
    n : int
        Number of points, ``n >= 2``.

    Returns
    -------
    tau : ndarray, shape (n,)
        Ascending extrema of :math:`T_N`, ``N = n - 1``:
        :math:`\tau_k = -\cos(\pi k / N)`, from -1 to +1. Exactly
        antisymmetric.
    w : ndarray, shape (n,)
        Clenshaw-Curtis weights for :math:`\int_{-1}^{1} f(\tau)\,d\tau`
        (weight function 1), positive, summing to 2.

    Raises
    ------
    ValueError
        If `n` is not an integer >= 2.

    Notes
    -----
    With :math:`\theta_j = \pi j / N` (the weights are symmetric, so the
    ordering does not matter),

    .. math::

        w_j = \frac{c_j}{N} \Bigl[ 1 - \sum_{k=1}^{\lfloor N/2 \rfloor}
              \frac{b_k}{4k^2 - 1} \cos(2 k \theta_j) \Bigr],

    with :math:`c_0 = c_N = 1`, otherwise :math:`c_j = 2`, and
    :math:`b_{N/2} = 1` for even :math:`N`, otherwise :math:`b_k = 2`. The
    end weights reduce to :math:`1/(N^2 - 1)` for even and :math:`1/N^2` for
    odd :math:`N`. The rule integrates every polynomial of degree
    :math:`\le n - 1` exactly; for odd ``n`` (even ``N``) symmetry also makes
    it exact at degree ``n``.

    References
    ----------
    .. [1] L. N. Trefethen, "Spectral Methods in MATLAB", SIAM, 2000,
       Ch. 6 (``cheb``) and Ch. 12 (``clencurt``).
    """
    n = _check_count(n, 2, "CGL")
    N = n - 1
    tau = chebyshev.chebpts2(n)
    # chebpts2 evaluates cos at linspace points, so cos(pi/2) comes out as
    # 6e-17 rather than 0; mirroring restores exact antisymmetry.
    tau = (tau - tau[::-1]) / 2
    j = np.arange(n)
    k = np.arange(1, N // 2 + 1)
    b = np.full(k.size, 2.0)
    if N % 2 == 0:
        b[-1] = 1.0
    # cos(2 pi k j / N) is periodic in k*j with period N; reducing the integer
    # product first keeps the argument below 2 pi, so the cosine is accurate
    # to eps instead of eps * k * j.
    phase = 2.0 * np.pi * (np.outer(j, k) % N) / N
    c = np.full(n, 2.0)
    c[[0, -1]] = 1.0
    w = c / N * (1.0 - np.cos(phase) @ (b / (4.0 * k**2 - 1.0)))
    return tau, w
