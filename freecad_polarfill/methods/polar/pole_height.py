"""Pole, normal and curvatures from a height polynomial fitted to the boundary jets.

Where a hole was cut from one smooth surface that is no quadric (a bumpy
B-spline), that surface is, over the hole's mean tangent plane, a graph
``z = F(x, y)``.  The boundary samples give ``F = z_i``, through the
neighbours' normals ``grad F = (s_x, s_y)_i``, and through their second
fundamental forms (the normal parts of ``C''``, ``D'`` and ``E`` of the jets
are ``II(C', C')``, ``II(C', D)``, ``II(D, D)``)

    ``a_h^T Hess F b_h / sqrt(1 + |grad F|^2) = II(a, b)``

(``a_h`` the plane components of a tangent vector ``a``, the slope factor
taken from the neighbour's normal): linear least squares in the coefficients
of a polynomial of total degree ``DEGREE``.  On the benchmark's bumpy hole
(B-spline bumps) the fit stays within 2e-3 of the true surface inside the
hole, the degree-4 fit of :func:`fill._height_pole` within 4e-2; without the
second-order rows a degree-6 fit is under-determined inside (saddle hole:
8e-3 against 1.3e-3 with them).  The pole is the graph
point over the boundary centroid, its normal the graph normal there, and the
second fundamental form in the frame ``(X, Y)`` of that normal

    ``II(X, Y) = [X.X0, X.Y0] Hess F [Y.X0, Y.Y0]^T / sqrt(1 + |grad F|^2)``

(the graph ``S(x, y) = c + x X0 + y Y0 + F N0`` has ``S_x = X0 + F_x N0``, so
a tangent vector's graph coordinates are its X0, Y0 components).  The field
also gives the signed distance used by :func:`quadric.follow` to bring the
cap's free radial row onto it.
"""
from math import comb

import numpy as np

from .construct import frame

#: Total degree of the height polynomial.
DEGREE = 6
#: Smallest cosine between a neighbour normal and the mean normal: a steeper boundary
#: is no graph over the mean plane (the slopes grow without bound).
MIN_COS = 0.5
#: Largest RMS residual of the fitted heights (x hole size) of a usable height field.
HEIGHT_RTOL = 1e-3
#: Largest RMS residual of the fitted slopes (radians, roughly) of a usable height field.
SLOPE_RTOL = 1e-2
#: Fewest boundary samples per coefficient of the polynomial.
MIN_SAMPLES = 3
#: Weight of the second-order rows (normal curvatures x the coordinate scale) against
#: the slope rows.
SECOND_WEIGHT = 0.3


def second_order(jets, k, t):
    """Second-order boundary data at side k[i], parameter t[i] (the samples of the pole fit).

    Parameters
    ----------
    jets : join.HoleJets
    k, t : ndarray (s,), side indices and side parameters

    Returns
    -------
    (C' (s, 3), D (s, 3), II(C', C') (s,), II(C', D) (s,), II(D, D) (s,) or None
    without E), the normal parts of C'', D' and E along ``C' x D``.
    """
    (_, C1, C2), (D, D1), E = jets.jets(k, t)
    n = np.cross(C1, D)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return (C1, D, np.sum(C2 * n, axis=1), np.sum(D1 * n, axis=1),
            np.sum(E * n, axis=1) if jets.has_e else None)


def _exponents(deg):
    """Exponents (i, j), i + j <= deg, shape (k, 2); (0, 0), (0, 1), ... (1, 0) ..."""
    return np.array([(i, j) for i in range(deg + 1) for j in range(deg + 1 - i)])


def _monomials(x, y, ex, dx=0, dy=0):
    """Partial ``d^(dx+dy) / dx^dx dy^dy`` of every monomial, shape (len(x), k)."""
    i, j = ex[:, 0], ex[:, 1]
    ci = np.ones(len(ex))
    cj = np.ones(len(ex))
    for r in range(dx):
        ci = ci * np.maximum(i - r, 0)
    for r in range(dy):
        cj = cj * np.maximum(j - r, 0)
    return ci * cj * x[:, None] ** np.maximum(i - dx, 0) * y[:, None] ** np.maximum(j - dy, 0)


def _powers(x, deg):
    """``x[:, None] ** arange(deg + 1)`` by repeated products, shape (len(x), deg + 1)."""
    out = np.empty((len(x), deg + 1))
    out[:, 0] = 1.0
    for k in range(1, deg + 1):
        out[:, k] = out[:, k - 1] * x
    return out


def _differentiate(A, times, axis):
    """Coefficient matrix (deg + 1, deg + 1) of a polynomial ``sum A[i, j] x^i y^j``
    differentiated ``times`` times in x (axis 0) or y (axis 1)."""
    for _ in range(times):
        k = np.arange(A.shape[axis], dtype=float)
        A = np.roll(A * (k[:, None] if axis == 0 else k[None, :]), -1, axis=axis)
        if axis == 0:
            A[-1, :] = 0.0
        else:
            A[:, -1] = 0.0
    return A


class HeightField:
    """``z = F(x, y)`` over the frame ``(X0, Y0, N0)`` at ``c``, coordinates scaled by ``rho``.

    Parameters
    ----------
    c, X0, Y0, N0 : ndarray (3,), origin and orthonormal frame
    rho : float, coordinate scale (model units)
    coef : ndarray (k,), coefficients of the monomials :func:`_exponents` (scaled units)
    residual : (float, float), RMS height residual (x hole size) and RMS slope residual
    size : float, hole size
    """

    def __init__(self, c, X0, Y0, N0, rho, coef, residual, size):
        self.c, self.X0, self.Y0, self.N0 = c, X0, Y0, N0
        self.rho, self.coef, self.residual, self.size = rho, coef, residual, size
        self.ex = _exponents(int(round((np.sqrt(8 * len(coef) + 1) - 3) / 2)))

    def local(self, P):
        """Scaled frame coordinates of points P (..., 3), shape (..., 3)."""
        return (np.asarray(P, float) - self.c) @ np.stack([self.X0, self.Y0, self.N0], axis=1) \
            / self.rho

    def partials(self, x, y, order=1):
        """F and its partials up to ``order`` at scaled (x, y) (k,): list of (k,) arrays
        ``[F, F_x, F_y, F_xx, F_xy, F_yy, ...]`` (scaled units).

        With the coefficients as a matrix ``A[i, j]`` of ``x^i y^j``, a partial
        is ``sum_ij A'[i, j] x^i y^j = rowsum((Xp @ A') * Yp)`` for the power
        tables ``Xp[:, i] = x^i``, ``Yp[:, j] = y^j`` (built by repeated
        products): a few (k, deg + 1) products instead of one power per monomial.
        """
        deg = int(self.ex.max())
        A = np.zeros((deg + 1, deg + 1))
        A[self.ex[:, 0], self.ex[:, 1]] = self.coef
        Xp, Yp = _powers(np.asarray(x, float), deg), _powers(np.asarray(y, float), deg)
        out = []
        for o in range(order + 1):
            for dy in range(o + 1):
                D = _differentiate(_differentiate(A, o - dy, 0), dy, 1)
                out.append(np.sum((Xp @ D) * Yp, axis=1))
        return out

    def distance(self, P):
        """Signed first-order distance of points P (..., 3) from the graph and the unit
        graph normal at their foot over the plane, shapes (...) and (..., 3).

        ``d = (z - F(x, y)) / sqrt(1 + |grad F|^2)`` (model units), positive on the N0 side.
        """
        q = self.local(P)
        shp = q.shape[:-1]
        x, y, z = (a.ravel() for a in np.moveaxis(q, -1, 0))
        F, Fx, Fy = self.partials(x, y, 1)
        g = np.sqrt(1 + Fx * Fx + Fy * Fy)
        n = (np.outer(-Fx, self.X0) + np.outer(-Fy, self.Y0) + np.outer(np.ones_like(Fx), self.N0))
        return (self.rho * (z - F) / g).reshape(shp), (n / g[:, None]).reshape(shp + (3,))

    def pole(self):
        """Pole O (3,), unit normal N (3,) and (L, M, R) in ``frame(N)`` over the origin."""
        o = np.zeros(1)
        F, Fx, Fy, Fxx, Fxy, Fyy = (float(a[0]) for a in self.partials(o, o, 2))
        N = self.N0 - Fx * self.X0 - Fy * self.Y0
        g = np.linalg.norm(N)
        N = N / g
        X, Y, N = frame(N)
        Q = np.array([[X @ self.X0, X @ self.Y0], [Y @ self.X0, Y @ self.Y0]])
        H = Q @ np.array([[Fxx, Fxy], [Fxy, Fyy]]) @ Q.T / g / self.rho    # model units
        O = self.c + self.rho * F * self.N0
        return O, N, (float(H[0, 0]), float(H[0, 1]), float(H[1, 1]))


def _second_rows(second, frame3, rho, x, y, ex, slope):
    """Rows and right-hand sides (3 k, c), (3 k,) of the second-order conditions.

    Each row is ``(a_h / |a|)^T Hess' (b_h / |b|) / g = rho II(a, b) / (|a| |b|)``
    (``Hess'`` the Hessian in the scaled coordinates, g the slope factor).
    """
    C1, D, iicc, iicd, iidd = second
    hxx, hxy, hyy = (_monomials(x, y, ex, 2, 0), _monomials(x, y, ex, 1, 1),
                     _monomials(x, y, ex, 0, 2))
    rows, rhs = [], []
    for a, b, ii in ((C1, C1, iicc), (C1, D, iicd), (D, D, iidd)):
        if ii is None:
            continue
        la, lb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
        ah, bh = (a @ frame3)[:, :2] / la[:, None], (b @ frame3)[:, :2] / lb[:, None]
        w = SECOND_WEIGHT / slope
        rows.append(w[:, None] * (hxx * (ah[:, 0] * bh[:, 0])[:, None]
                                  + hxy * (ah[:, 0] * bh[:, 1] + ah[:, 1] * bh[:, 0])[:, None]
                                  + hyy * (ah[:, 1] * bh[:, 1])[:, None]))
        rhs.append(SECOND_WEIGHT * rho * ii / (la * lb))
    return rows, rhs


def fit_height(pts, nrm, size, deg=DEGREE, second=None):
    """Least-squares height polynomial through the boundary points, tangent planes and
    (when given) the neighbours' second fundamental forms.

    Parameters
    ----------
    pts, nrm : ndarray (k, 3), boundary points and unit neighbour normals
    size : float, hole size
    deg : int, total degree
    second : tuple, optional, :func:`second_order` at the same samples

    Returns
    -------
    HeightField, or None when the boundary is no graph over its mean plane
    (``MIN_COS``), too few samples, or the fit misses the data (``HEIGHT_RTOL``,
    ``SLOPE_RTOL``).
    """
    ex = _exponents(deg)
    N0 = nrm.sum(axis=0)
    if len(pts) < MIN_SAMPLES * len(ex) or np.linalg.norm(N0) < 1e-9 * len(nrm):
        return None
    N0 = N0 / np.linalg.norm(N0)
    if np.any(nrm @ N0 < MIN_COS):
        return None
    X0, Y0, N0 = frame(N0)
    c = pts.mean(axis=0)
    q = (pts - c) @ np.stack([X0, Y0, N0], axis=1)
    rho = max(float(np.linalg.norm(q[:, :2], axis=1).max()), 1e-300)
    x, y, z = (q / rho).T
    nz = nrm @ N0
    sx, sy = -(nrm @ X0) / nz, -(nrm @ Y0) / nz
    rows = [_monomials(x, y, ex), _monomials(x, y, ex, 1), _monomials(x, y, ex, 0, 1)]
    rhs = [z, sx, sy]
    if second is not None:
        more = _second_rows(second, np.stack([X0, Y0, N0], axis=1), rho, x, y, ex,
                            np.sqrt(1 + sx * sx + sy * sy))
        rows, rhs = rows + more[0], rhs + more[1]
    A, b = np.vstack(rows), np.concatenate(rhs)
    coef = np.linalg.lstsq(A, b, rcond=None)[0]
    r = (A[:3 * len(z)] @ coef - b[:3 * len(z)]).reshape(3, -1)
    hres = float(np.sqrt(np.mean(r[0] ** 2))) * rho / size
    sres = float(np.sqrt(np.mean(r[1:] ** 2)))
    if hres > HEIGHT_RTOL or sres > SLOPE_RTOL:
        return None
    return HeightField(c, X0, Y0, N0, rho, coef, (hres, sres), size)


def fit_pole(pts, nrm, size, second):
    """Pole data from :func:`fit_height`, in the form of :func:`quadric.fit_pole`.

    ``second``: :func:`second_order` at the samples (required: without it a
    degree-6 field is poorly determined inside the hole).

    Returns
    -------
    (O (3,), N (3,), (L, M, R), residual (RMS height residual x size), HeightField)
    or None (no usable height field).
    """
    field = fit_height(pts, nrm, size, second=second)
    if field is None:
        return None
    O, N, lmr = field.pole()
    return O, N, lmr, field.residual[0], field


#: Radial Taylor orders (along the pole normal) at which :func:`match_pole` puts the
#: cap's radial curves on the height field.  (3, 4): bumpy hole truth 1.9e-3, pole
#: spread 0.14/4e-3/4e-4 (~v: the field's own curvature gradient); (4,) alone keeps
#: the zero cubic term: spread 0.21/2.3e-4/2.4e-6 (~v^2) but truth 8.4e-3.
MATCH_ORDERS = (3, 4)


def _taylor(rows, order):
    """Taylor coefficients ``S^(k)(0) / k!``, k = 0..order, of radial Bezier rows (m, q+1, d).

    ``S^(k)(0) / k! = C(q, k) Delta^k R_0`` (forward differences of the rows).
    """
    q = rows.shape[1] - 1
    out, d = [rows[:, 0]], rows[:, :order + 1]
    for k in range(1, order + 1):
        d = d[:, 1:] - d[:, :-1]
        out.append(comb(q, k) * d[:, 0])
    return np.stack(out, axis=1)                                  # (m, order + 1, d)


def _mul(a, b):
    """Truncated product of power series a, b (m, K) in v."""
    K = a.shape[1]
    out = np.zeros_like(a)
    for i in range(K):
        out[:, i:] += a[:, i:i + 1] * b[:, :K - i]
    return out


def _implicit_series(field, taylor):
    """Series (m, K) in v of ``Phi(S(v)) = z - F(x, y)`` (scaled) along every radial curve."""
    q = taylor.copy()
    q[:, 0] -= field.c
    q = q @ np.stack([field.X0, field.Y0, field.N0], axis=1) / field.rho    # (m, K, 3)
    x, y, z = q[..., 0], q[..., 1], q[..., 2]
    deg = int(field.ex.max())
    one = np.zeros_like(x)
    one[:, 0] = 1.0
    px, py = [one], [one]
    for _ in range(deg):
        px.append(_mul(px[-1], x))
        py.append(_mul(py[-1], y))
    F = sum(c * _mul(px[i], py[j]) for (i, j), c in zip(field.ex, field.coef))
    return z - F


def match_pole(rows, field, N, orders=MATCH_ORDERS):
    """Move the normal part of radial rows ``k`` (k in ``orders``) so that the radial
    curves lie on the height field to order ``v^k`` at the pole.

    The cap is G2 at the pole with the field's pole, normal and (L, M, R)
    (:meth:`HeightField.pole`), so ``Phi(S(v)) = z - F(x, y)`` starts at
    ``v^3``; row k (k >= 3) adds ``C(q, k) delta v^k N + O(v^(k+1))`` to
    ``S(v)`` and so ``delta C(q, k) grad Phi(P0) . N`` to the ``v^k`` coefficient
    of ``Phi``.  Orders 3 and 4 (the default) give the cap the field's cubic
    and quartic terms at the pole (forms by construction, so the pole stays
    G2 and the ring curvature spread is O(v), the field's curvature gradient,
    instead of the zero normal third derivative of :func:`hermite.pole_third`
    that bends the cap away from a surface with a cubic term); order 4 alone
    keeps that zero and still makes the quartic term a form (spread O(v^2)).

    Parameters
    ----------
    rows : ndarray (m, q + 1, 4), non-rational radial Bezier rows (q >= 2 max(orders))
    field : HeightField
    N : ndarray (3,), the pole's unit normal

    Returns
    -------
    rows (m, q + 1, 4), a new array
    """
    rows = rows.copy()
    q = rows.shape[1] - 1
    o = np.zeros(1)
    _, Fx, Fy = (float(a[0]) for a in field.partials(o, o, 1))
    gn = (field.N0 - Fx * field.X0 - Fy * field.Y0) @ N / field.rho      # grad Phi(P0) . N
    for k in sorted(orders):
        phi = _implicit_series(field, _taylor(rows[..., :3], k))[:, k]
        rows[:, k, :3] -= np.outer(phi / (comb(q, k) * gn), N)
    return rows
