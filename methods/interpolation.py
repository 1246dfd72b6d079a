"""Lagrange interpolation and differentiation matrices, in barycentric form, on any distinct points.

The pseudospectral transcriptions differentiate and evaluate their polynomials
through these matrices; the support points are usually a node family of
:mod:`methods.nodes`, but any distinct, finite points will do
(`barycentric_weights`, `interpolation_matrix`, `differentiation_matrix`).

References
----------
.. [1] J.-P. Berrut and L. N. Trefethen, "Barycentric Lagrange
   interpolation", SIAM Review 46(3), 501-517, 2004.
.. [2] F. Fahroo and I. M. Ross, "Costate estimation by a Legendre
   pseudospectral method", J. Guidance, Control, and Dynamics 24(2),
   270-277, 2001.
.. [3] L. N. Trefethen, "Spectral Methods in MATLAB", SIAM, 2000.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "barycentric_weights",
    "differentiation_matrix",
    "interpolation_matrix",
]


def _as_points(name: str, values, *, distinct: bool) -> np.ndarray:
    not_real = f"`{name}` must be a 1-D array of real numbers"
    try:
        points = np.asarray(values)
    except ValueError:  # ragged nested sequences
        raise ValueError(not_real) from None
    # Integer and float kinds only: complex values would lose their imaginary
    # part silently, and strings or objects are not points.
    if points.dtype.kind not in "iuf":
        raise ValueError(not_real)
    points = points.astype(float)
    if points.ndim != 1:
        raise ValueError(f"`{name}` must be 1-D, got shape {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError(f"`{name}` must contain only finite values")
    if distinct:
        if points.size == 0:
            raise ValueError(f"`{name}` must contain at least one point")
        ordered = np.sort(points)
        repeated = ordered[1:][np.diff(ordered) == 0]
        if repeated.size:
            raise ValueError(f"`{name}` points must be distinct, got {float(repeated[0])!r} more than once")
    return points


def barycentric_weights(tau: np.ndarray) -> np.ndarray:
    r"""Barycentric weights of the Lagrange basis on the points `tau`.

    Parameters
    ----------
    tau : array_like, shape (n,)
        Distinct, finite support points, in any order.

    Returns
    -------
    v : ndarray, shape (n,)
        :math:`v_j \propto 1 / \prod_{k \ne j} (\tau_j - \tau_k)`, scaled so
        that ``max(abs(v)) == 1``.

    Raises
    ------
    ValueError
        If `tau` is not 1-D, is empty, or has non-finite or repeated values.

    Notes
    -----
    Every formula that uses the weights is homogeneous in :math:`v`, so a
    common factor is free. Each factor of the product is multiplied by
    :math:`4 / (\tau_{max} - \tau_{min})` (the inverse logarithmic capacity
    of the interval) so that the product neither overflows nor underflows for
    well-distributed points, then the result is normalised.

    References
    ----------
    .. [1] J.-P. Berrut and L. N. Trefethen, "Barycentric Lagrange
       interpolation", SIAM Review 46(3), 501-517, 2004.
    """
    tau = _as_points("tau", tau, distinct=True)
    if tau.size == 1:
        return np.ones(1)
    capacity_scale = 4.0 / (tau.max() - tau.min())
    gaps = capacity_scale * (tau[:, None] - tau[None, :])
    np.fill_diagonal(gaps, 1.0)
    v = 1.0 / np.prod(gaps, axis=1)
    return v / np.abs(v).max()


def _match_support(support: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Index of the support point equal to each `at` point, or -1."""
    order = np.argsort(support)
    position = np.searchsorted(support, at, sorter=order)
    position = np.minimum(position, support.size - 1)
    candidate = order[position]
    return np.where(support[candidate] == at, candidate, -1)


def _off_support_terms(support: np.ndarray, v: np.ndarray, x: np.ndarray):
    """Barycentric quantities at points `x` that are not support points.

    Returns ``(nearest, gaps, ratio, ell)``: the index of the nearest support
    point, ``gaps[k, i] = x_k - tau_i``, ``ratio[k, i] = h_k / gaps[k, i]``
    with ``h_k = gaps[k, nearest[k]]``, and ``ell[k, i] = ell_i(x_k)``.
    """
    gaps = x[:, None] - support[None, :]
    nearest = np.argmin(np.abs(gaps), axis=1)
    h = gaps[np.arange(x.size), nearest]
    # The barycentric formulas are homogeneous in 1 / (x - tau_i); scaling
    # by the smallest gap h keeps every ratio in [-1, 1], so points within
    # ~1e-308 of a support point (where 1 / h overflows) still give finite,
    # correct rows.
    ratio = h[:, None] / gaps
    terms = v * ratio
    ell = terms / terms.sum(axis=1, keepdims=True)
    return nearest, gaps, ratio, ell


def interpolation_matrix(support: np.ndarray, at: np.ndarray) -> np.ndarray:
    r"""Matrix that evaluates the interpolant on `support` at the points `at`.

    Parameters
    ----------
    support : array_like, shape (n,)
        Distinct, finite interpolation points.
    at : array_like, shape (m,)
        Finite evaluation points, anywhere (extrapolation is allowed but
        ill-conditioned far outside the support).

    Returns
    -------
    L : ndarray, shape (m, n)
        ``L[k, j] = ell_j(at[k])``, with :math:`\ell_j` the Lagrange basis
        polynomial on `support`, so that ``L @ f`` evaluates the interpolant
        of values ``f`` at `at`. Rows where ``at[k]`` equals a support point
        are exact unit rows.

    Raises
    ------
    ValueError
        If `support` is not 1-D, empty, non-finite or not distinct, or if
        `at` is not 1-D or not finite.

    Notes
    -----
    The second (true) barycentric formula,

    .. math::

        \ell_j(x) = \frac{v_j / (x - \tau_j)}
                         {\sum_i v_i / (x - \tau_i)},

    which is forward stable for points close to, but not at, a support
    point.

    References
    ----------
    .. [1] J.-P. Berrut and L. N. Trefethen, "Barycentric Lagrange
       interpolation", SIAM Review 46(3), 501-517, 2004, Sec. 4.
    """
    support = _as_points("support", support, distinct=True)
    at = _as_points("at", at, distinct=False)
    v = barycentric_weights(support)
    match = _match_support(support, at)
    free = match < 0
    L = np.zeros((at.size, support.size))
    L[np.flatnonzero(~free), match[~free]] = 1.0
    L[free] = _off_support_terms(support, v, at[free])[3]
    return L


def differentiation_matrix(support: np.ndarray, at: np.ndarray | None = None) -> np.ndarray:
    r"""Matrix that differentiates the interpolant on `support` at `at`.

    Parameters
    ----------
    support : array_like, shape (n,)
        Distinct, finite interpolation points.
    at : array_like, shape (m,), optional
        Finite evaluation points. Default: `support` (square matrix). For the
        Gauss and Radau methods pass the collocation points, a subset of the
        support (e.g. ``support = [*lgr(n)[0], 1.0]``, ``at = lgr(n)[0]``).

    Returns
    -------
    D : ndarray, shape (m, n)
        ``D[k, j] = ell_j'(at[k])``, so that ``D @ f`` is the derivative of the
        interpolant of values ``f``; exact (to rounding) for every polynomial
        of degree ``<= n - 1``.

    Raises
    ------
    ValueError
        If `support` is not 1-D, empty, non-finite or not distinct, or if
        `at` is not 1-D or not finite.

    Notes
    -----
    For an evaluation point equal to the support point :math:`\tau_k`,

    .. math::

        D_{kj} = \frac{v_j / v_k}{\tau_k - \tau_j} \;(j \ne k), \qquad
        D_{kk} = -\sum_{j \ne k} D_{kj},

    the diagonal chosen so that each row annihilates constants exactly,
    which is more accurate than any closed-form diagonal. On the LGL points
    this is the closed form of [2]_,
    :math:`D_{kj} = P_N(\tau_k) / (P_N(\tau_j) (\tau_k - \tau_j))` off the
    diagonal, :math:`D_{00} = -N(N+1)/4`, :math:`D_{NN} = +N(N+1)/4` and 0
    elsewhere on the diagonal. (The hopper paper's Eq. (15) prints
    :math:`+N(N+1)/4` for both corners; :math:`D_{00}` is negative.)

    For an evaluation point :math:`x` that is not a support point, with
    :math:`\ell_j(x)` from the barycentric formula (Schneider and Werner's
    derivative, in [1]_ Sec. 9),

    .. math::

        \ell_j'(x) = \ell_j(x) \Bigl[ \sum_i \frac{\ell_i(x)}{x - \tau_i}
                     - \frac{1}{x - \tau_j} \Bigr],

    evaluated with every :math:`1/(x - \tau_i)` multiplied by the distance
    to the nearest support point :math:`\tau_m` (so nothing overflows however
    close :math:`x` is), and with :math:`\ell_m'(x)` taken as minus the sum of
    the other entries, because the formula itself loses
    :math:`\epsilon / |x - \tau_m|` there.

    References
    ----------
    .. [1] J.-P. Berrut and L. N. Trefethen, "Barycentric Lagrange
       interpolation", SIAM Review 46(3), 501-517, 2004, Sec. 9.
    .. [2] F. Fahroo and I. M. Ross, "Costate estimation by a Legendre
       pseudospectral method", J. Guidance, Control, and Dynamics 24(2),
       270-277, 2001.
    .. [3] L. N. Trefethen, "Spectral Methods in MATLAB", SIAM, 2000, Ch. 6.
    """
    support = _as_points("support", support, distinct=True)
    at = support if at is None else _as_points("at", at, distinct=False)
    v = barycentric_weights(support)
    match = _match_support(support, at)
    on_support = match >= 0
    D = np.zeros((at.size, support.size))

    rows = np.flatnonzero(on_support)
    k = match[on_support]
    gaps = support[k, None] - support[None, :]
    gaps[np.arange(k.size), k] = np.inf
    block = (v[None, :] / v[k, None]) / gaps
    block[np.arange(k.size), k] = -block.sum(axis=1)
    D[rows] = block

    nearest, gaps, ratio, ell = _off_support_terms(support, v, at[~on_support])
    # ell_j' = (ell_j / h) (h c - ratio_j) with h c = sum_i ell_i ratio_i,
    # and ell_j / h = v_j / (gaps_j sum_i v_i ratio_i) needs no division by
    # the possibly tiny h.
    h_c = (ell * ratio).sum(axis=1, keepdims=True)
    rows_off = np.arange(nearest.size)
    gaps[rows_off, nearest] = np.inf
    off = (v / gaps) / (v * ratio).sum(axis=1, keepdims=True) * (h_c - ratio)
    # The entry of the nearest support point tau_m would be a difference of
    # two terms ~1/(x - tau_m), accurate only to eps / |x - tau_m|; rows sum
    # to zero exactly in exact arithmetic, so it is recovered as minus the
    # sum of the other, accurate entries.
    off[rows_off, nearest] = -off.sum(axis=1)
    D[~on_support] = off
    return D
