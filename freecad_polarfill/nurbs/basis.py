"""B-spline basis functions, vectorised over parameters.

Implements The NURBS Book (Piegl & Tiller, 2nd ed.) A2.1 (FindSpan) and
A2.3 (DersBasisFuns) for arrays of parameters at once, without a Python
loop over the parameters.
"""
from math import comb

import numpy as np


def find_span(knots, degree, t, n_ctrl):
    """Knot span index of every parameter (NURBS Book A2.1, vectorised).

    Parameters
    ----------
    knots : ndarray, shape (n_ctrl + degree + 1,)
    degree : int
    t : ndarray, shape (m,)
        Parameters inside ``[knots[degree], knots[n_ctrl]]``.
    n_ctrl : int
        Number of control points.

    Returns
    -------
    ndarray of int, shape (m,)
        ``span`` with ``knots[span] <= t < knots[span + 1]``, clipped to
        ``[degree, n_ctrl - 1]`` so that the right end of the domain falls into
        the last non-empty span.
    """
    span = np.searchsorted(knots, t, side="right") - 1
    span = np.clip(span, degree, n_ctrl - 1)
    # step back over empty spans at the right end (t == last knot)
    while True:
        empty = knots[span] == knots[span + 1]
        back = empty & (span > degree)
        if not back.any():
            return span
        span = np.where(back, span - 1, span)


def basis_derivatives(knots, degree, span, t, n):
    """Non-zero basis functions and their derivatives (NURBS Book A2.3).

    Parameters
    ----------
    knots : ndarray, shape (k,)
    degree : int
    span : ndarray of int, shape (m,)
    t : ndarray, shape (m,)
    n : int
        Highest derivative wanted (any n >= 0; derivatives above ``degree``
        are zero).

    Returns
    -------
    ndarray, shape (m, n + 1, degree + 1)
        ``ders[i, k, j]`` is the k-th derivative of
        ``N_{span[i] - degree + j, degree}`` at ``t[i]``.
    """
    if not isinstance(n, (int, np.integer)) or n < 0:
        from ..errors import KernelError
        raise KernelError(f"derivative order n must be an integer >= 0, got {n!r}")
    p = degree
    m = t.shape[0]
    ndu = np.zeros((p + 1, p + 1, m))
    ndu[0, 0] = 1.0
    left = np.zeros((p + 1, m))
    right = np.zeros((p + 1, m))
    for j in range(1, p + 1):
        left[j] = t - knots[span + 1 - j]
        right[j] = knots[span + j] - t
        saved = np.zeros(m)
        for r in range(j):
            ndu[j, r] = right[r + 1] + left[j - r]          # lower triangle: knot differences
            temp = ndu[r, j - 1] / ndu[j, r]
            ndu[r, j] = saved + right[r + 1] * temp
            saved = left[j - r] * temp
        ndu[j, j] = saved
    ders = np.zeros((n + 1, p + 1, m))
    ders[0] = ndu[:, p]
    a = np.zeros((2, p + 1, m))
    for r in range(p + 1):
        s1, s2 = 0, 1
        a[:] = 0.0
        a[0, 0] = 1.0
        for k in range(1, min(n, p) + 1):
            d = np.zeros(m)
            rk, pk = r - k, p - k
            if r >= k:
                a[s2, 0] = a[s1, 0] / ndu[pk + 1, rk]
                d = a[s2, 0] * ndu[rk, pk]
            j1 = 1 if rk >= -1 else -rk
            j2 = k - 1 if r - 1 <= pk else p - r
            for j in range(j1, j2 + 1):
                a[s2, j] = (a[s1, j] - a[s1, j - 1]) / ndu[pk + 1, rk + j]
                d = d + a[s2, j] * ndu[rk + j, pk]
            if r <= pk:
                a[s2, k] = -a[s1, k - 1] / ndu[pk + 1, r]
                d = d + a[s2, k] * ndu[r, pk]
            ders[k, r] = d
            s1, s2 = s2, s1
    factor = float(p)
    for k in range(1, min(n, p) + 1):
        ders[k] *= factor
        factor *= p - k
    return np.moveaxis(ders, 2, 0)


def rational_derivatives(hders):
    """Derivatives of the projection of a homogeneous curve (NURBS Book A4.2).

    Parameters
    ----------
    hders : ndarray, shape (m, n + 1, d + 1)
        Derivatives of the homogeneous curve ``(w x, w)``.

    Returns
    -------
    ndarray, shape (m, n + 1, d)
        Derivatives of ``x``, exact for any order.
    """
    aders = hders[..., :-1]
    wders = hders[..., -1]
    n = hders.shape[1] - 1
    out = np.empty_like(aders)
    for k in range(n + 1):
        v = aders[:, k].copy()
        for i in range(1, k + 1):
            v -= comb(k, i) * wders[:, i, None] * out[:, k - i]
        out[:, k] = v / wders[:, 0, None]
    return out


def bernstein(q, v):
    """Bernstein polynomials of degree q, ``C(q, i) v^i (1 - v)^(q - i)``
    (NURBS Book eq. 1.8), at the parameters v.

    Parameters
    ----------
    q : int
    v : ndarray (m,)

    Returns
    -------
    ndarray (q + 1, m)
    """
    return np.array([comb(q, i) * v ** i * (1 - v) ** (q - i) for i in range(q + 1)])
