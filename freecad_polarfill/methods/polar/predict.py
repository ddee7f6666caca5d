"""A priori error of the degree-6 boundary fit of B_o: spans per piece before any fit.

The boundary fit (:func:`fill.fit_boundary`) refines every piece between two
data breaks until its residual meets the tolerance.  Its first guess of spans
comes from here: the error of a least-squares spline of degree p with spans of
width w on a smooth function f is about ``K |f^(p+1)| w^(p+1) / (p+1)!``
(de Boor, *A Practical Guide to Splines*, ch. XII; NURBS Book §9.4.1: knots
placed from the data's derivative of order p + 1), so a piece of u-length L
needs ``ceil(L / w)`` spans with ``K |a_7| w^7 = tol``, ``a_7 = f^(7) / 7!``.

The boundary point ``B_o(u) = C(t)`` with ``t = 1 - h(s)``, s the side's own
u-parameter (u = u_j + L_j s) and h the quintic smoothstep (:mod:`join`), is
known exactly: C's Taylor coefficients at t come from the jets' Taylor tables
(:meth:`taylor.TaylorSet.taylor`), the smoothstep's from its closed form, and
``a_7`` of the composition ``C(t0 + y(x))``, ``y(x) = t(u0 + x) - t0`` a
quintic in x without constant term, by truncated power-series arithmetic
(Faa di Bruno's formula in closed form; a rational C through the series
quotient of its homogeneous coefficients).  Near a corner the
smoothstep's third and fourth derivatives (60 and -360 at s = 0) make
``a_7 ~ 150 C''(t0) / L^7``, which is why corner pieces need the most spans.

Only B_o is predicted (it sets the spans in most cases; B_v and B_vv, built
from the jets through the non-polynomial mu and lambda, are left to the fit's
residual check and its refinement).
"""
import numpy as np

#: Order of the predicted derivative (the fit's degree + 1).
ORDER = 7


def series_quotient(a, w):
    """Power series ``a / w``: a (n, d, m), w (n, m) with w[0] != 0, truncated, (n, d, m)."""
    c = np.empty_like(a)
    c[0] = a[0] / w[0]
    for k in range(1, a.shape[0]):          # the convolution sum of order k in one product
        c[k] = (a[k] - np.einsum("jm,jdm->dm", w[1:k + 1], c[k - 1::-1])) / w[0]
    return c


def power_tops(y):
    """Coefficients of x^7 in y^k, k = 0..7, for ``y = sum_{i=1..5} y_i x^i``: shape (8, m).

    Closed form (Faa di Bruno): the compositions of 7 into k parts of sizes 1..5.
    ``y`` (8, m) with y[0] = 0 (and y[6] = y[7] = 0: a quintic smoothstep).
    """
    y1, y2, y3, y4, y5 = y[1], y[2], y[3], y[4], y[5]
    y1s = y1 * y1
    out = np.zeros((8,) + np.shape(y1))
    out[2] = 2 * (y2 * y5 + y3 * y4)
    out[3] = 3 * y1s * y5 + 6 * y1 * y2 * y4 + 3 * y1 * y3 * y3 + 3 * y2 * y2 * y3
    out[4] = 4 * y1s * y1 * y4 + 12 * y1s * y2 * y3 + 4 * y1 * y2 * y2 * y2
    out[5] = 5 * y1s * y1s * y3 + 10 * y1s * y1 * y2 * y2
    out[6] = 6 * y1s * y1s * y1 * y2
    out[7] = y1s * y1s * y1s * y1
    return out


def compose_top(F, y):
    """Coefficient of x^7 of ``F(t0 + y(x))``: F (8, d, m) Taylor coefficients in y, (d, m)."""
    return np.einsum("kdm,km->dm", F, power_tops(y))


def smoothstep_series(s, scale, n=ORDER + 1):
    """Coefficients of ``y(x) = t(s + x / scale) - t(s)``, ``t = 1 - h``: shape (n, m).

    ``h(s + sigma) - h(s) = sum_i h^(i)(s) / i! sigma^i`` with the closed-form
    derivatives of ``h = 10 s^3 - 15 s^4 + 6 s^5``.
    """
    s = np.asarray(s, float)
    y = np.zeros((n, s.size))
    r = 1 - s
    y[1:6] = [30 * s * s * r * r, 30 * s * r * (1 - 2 * s), 10 * (1 - 6 * s * r),
              30 * s - 15, np.full(s.size, 6.0)]
    w = 1.0 / np.asarray(scale, float)
    p = w                                       # scale^-i (np.cumprod's products, in order)
    for i in range(1, 6):
        y[i] *= -p
        p = p * w
    return y


def bo_top(bnd, u):
    """``|B_o^(7)(u)| / 7!`` (model units per u^7) at u (k,), for a hole of n > 1 sides.

    Parameters
    ----------
    bnd : join.Boundary
    u : ndarray (k,), away from the corners' exact parameters

    Returns
    -------
    ndarray (k,)
    """
    u = np.asarray(u, float)
    k, t = bnd.side_of(u)
    n = bnd.hole.n
    j = n - 1 - k
    L = (bnd.breaks[1:] - bnd.breaks[:-1])[j]
    s = (u - bnd.breaks[j]) / L
    ts = bnd.jets.set
    # homogeneous (a non-rational set: the Cartesian rows alone); 0 above the degree
    tc = np.zeros((ORDER + 1, 4 if ts.rational else 3, u.size))
    tc[:min(ORDER, ts.degree) + 1] = ts.taylor(k, t, min(ORDER, ts.degree), cartesian=True)
    F = series_quotient(tc[:, :3], tc[:, 3]) if ts.rational else tc
    top = compose_top(F, smoothstep_series(s, L))               # (3, k)
    return np.sqrt(np.add.reduce(top * top, axis=0))            # np.sum's reduce


def spans_needed(bnd, u, tol, pieces, samples=8, const=1.0, corners_only=False):
    """Spans the pieces need for B_o to meet ``tol`` (model units).

    ``samples`` midpoints of each piece give ``max |a_7|``, and the piece's
    width w per span solves ``const |a_7| w^7 = tol``.  With ``corners_only``
    only the pieces that start or end at a corner are looked at (there the
    smoothstep sets the spans), the others keep ``pieces``.

    Parameters
    ----------
    bnd : join.Boundary (n > 1)
    u : ndarray (r,), sorted breaks, u[0] = 0
    tol : ndarray (r,), absolute B_o tolerance per piece
    pieces : ndarray of int (r,), the spans otherwise (kept where not at a corner)

    Returns
    -------
    ndarray of int (r,), >= 1
    """
    ends = np.empty(u.size)
    ends[:-1], ends[-1:] = u[1:], 1.0
    length = ends - u
    if corners_only:               # pieces starting or ending at a corner (np.isin's test)
        cu = bnd.breaks[:-1].round(12)
        at = ((u.round(12)[:, None] == cu).any(axis=1)
              | ((ends % 1.0).round(12)[:, None] == cu).any(axis=1)).nonzero()[0]
    else:
        at = np.arange(u.size)
    x = u[at, None] + length[at, None] * ((np.arange(samples) + 0.5) / samples)[None]
    top = bo_top(bnd, x.ravel()).reshape(at.size, samples).max(axis=1)
    w = (tol[at] / np.maximum(const * top, 1e-300)) ** (1.0 / ORDER)
    out = np.array(pieces, int)
    out[at] = np.maximum(1, np.ceil(length[at] / w - 1e-9))
    return out
