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
from functools import lru_cache
from math import comb, factorial

import numpy as np

from .construct import cholesky, einsum, frame, norm, row_norms
from .taylor import _synthetic_division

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
    # component-major jets (C to the second derivative, D to the first, E none: the
    # Horner rows run on what is needed only, join.HoleJets.jets_cm)
    (_, C1, C2), (D, D1), E = jets.jets_cm(k, t)
    n = np.stack([C1[1] * D[2] - C1[2] * D[1], C1[2] * D[0] - C1[0] * D[2],
                  C1[0] * D[1] - C1[1] * D[0]])
    n /= np.sqrt(einsum("ij,ij->j", n, n))
    dot = lambda a: einsum("ij,ij->j", a, n)      # noqa: E731
    return C1.T, D.T, dot(C2), dot(D1), dot(E) if jets.has_e else None


@lru_cache(maxsize=None)
def _exponents_cached(deg):
    ex = np.array([(i, j) for i in range(deg + 1) for j in range(deg + 1 - i)])
    ex.setflags(write=False)
    return ex


def _exponents(deg):
    """Exponents (i, j), i + j <= deg, shape (k, 2); (0, 0), (0, 1), ... (1, 0) ...

    A read-only table, built once per degree.
    """
    return _exponents_cached(int(deg))


@lru_cache(maxsize=None)
def _falling(deg, d):
    """Falling factorials ``i (i - 1) ... (i - d + 1)`` (0 for i < d) and the powers
    ``max(i - d, 0)`` left, i = 0..deg: shapes (deg + 1,) float and int (read-only)."""
    i = np.arange(deg + 1)
    c = np.ones(deg + 1)
    for r in range(d):
        c = c * np.maximum(i - r, 0)
    out = (c, np.maximum(i - d, 0))
    for a in out:
        a.setflags(write=False)
    return out


def _design(Xp, Yp, ex, dx=0, dy=0):
    """Partial ``d^(dx+dy) / dx^dx dy^dy`` of every monomial ``x^i y^j`` of ``ex`` (k, 2)
    from the power tables ``Xp, Yp`` (s, deg + 1) of :func:`_powers`: shape (s, k).

    ``d^a/dx^a x^i = i!/(i-a)! x^(i-a)``: the falling factorials and the shifted
    powers are per-degree tables (:func:`_falling`), so a design matrix is two
    gathers and a product, no power per monomial.
    """
    deg = Xp.shape[1] - 1
    (ci, pi), (cj, pj) = _falling(deg, dx), _falling(deg, dy)
    i, j = ex[:, 0], ex[:, 1]
    return (ci[i] * cj[j]) * Xp[:, pi[i]] * Yp[:, pj[j]]


def _monomials(x, y, ex, dx=0, dy=0):
    """Partial ``d^(dx+dy) / dx^dx dy^dy`` of every monomial, shape (len(x), k)."""
    deg = int(ex.max())
    return _design(_powers(np.asarray(x, float), deg), _powers(np.asarray(y, float), deg),
                   ex, dx, dy)


def _power_rows(x, deg):
    """``x[None, :] ** arange(deg + 1)[:, None]`` by repeated products, shape (deg + 1, len(x))."""
    x = np.asarray(x, float)
    out = np.empty((deg + 1, x.size))
    out[0] = 1.0
    for k in range(1, deg + 1):
        np.multiply(out[k - 1], x, out=out[k])
    return out


def _powers(x, deg):
    """``x[:, None] ** arange(deg + 1)`` by repeated products, shape (len(x), deg + 1)."""
    return _power_rows(x, deg).T


@lru_cache(maxsize=None)
def _y_derivative_matrices(deg, order):
    """``(Dm^T)^b``, b = 0..order, stacked (order + 1, deg + 1, deg + 1), read-only.

    ``Dm[i, i + 1] = i + 1`` differentiates a coefficient matrix ``A[i, j]`` of
    ``x^i y^j`` in x from the left, ``A Dm^T`` in y (integer entries: exact).
    """
    Dm = np.diag(np.arange(1.0, deg + 1), 1)
    out = np.stack([np.linalg.matrix_power(Dm.T, b) for b in range(order + 1)])
    out.setflags(write=False)
    return out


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

    def _y_coefficients(self, order):
        """``A (Dm^T)^b``, b = 0..order, stacked as ((order + 1) (deg + 1), deg + 1): row
        ``b (deg + 1) + i`` holds the y-polynomial that multiplies ``x^i`` in
        ``d^b F / dy^b`` (:func:`_y_derivative_matrices`), built once per field and order."""
        cache = self.__dict__.setdefault("_ycoef", {})
        if order not in cache:
            deg = int(self.ex.max())
            A = np.zeros((deg + 1, deg + 1))
            A[self.ex[:, 0], self.ex[:, 1]] = self.coef
            cache[order] = (A @ _y_derivative_matrices(deg, order)).reshape(-1, deg + 1)
        return cache[order]

    def partials(self, x, y, order=1):
        """F and its partials up to ``order`` at scaled (x, y) (k,): array (n, k) of
        ``[F, F_x, F_y, F_xx, F_xy, F_yy, ...]`` (scaled units).

        With the coefficients as a matrix ``A[i, j]`` of ``x^i y^j``,
        ``d^b F / dy^b = sum_i c_ib(y) x^i`` with ``c_ib(y) = sum_j (A (Dm^T)^b)[i, j] y^j``
        (:meth:`_y_coefficients`: one ((order + 1)(deg + 1), deg + 1) x (deg + 1, k)
        product with the power table of y, :func:`_power_rows`), and the x-derivatives
        ``a!`` times the Taylor coefficients of that polynomial in x, by Horner's
        synthetic division (:func:`taylor._synthetic_division`).
        """
        deg = int(self.ex.max())
        x = np.asarray(x, float).ravel()
        C = (self._y_coefficients(order) @ _power_rows(y, deg)).reshape(order + 1, deg + 1, 1, -1)
        tay = [_synthetic_division(C[b], x, order - b)[:, 0] for b in range(order + 1)]
        return np.array([factorial(o - b) * tay[b][o - b]
                         for o in range(order + 1) for b in range(o + 1)])

    def distance(self, P, normals=True):
        """Signed first-order distance of points P (..., 3) from the graph and the unit
        graph normal at their foot over the plane, shapes (...) and (..., 3) (None
        without ``normals``).

        ``d = (z - F(x, y)) / sqrt(1 + |grad F|^2)`` (model units), positive on the N0 side;
        the normal is ``(-F_x X0 - F_y Y0 + N0) / sqrt(1 + |grad F|^2)``.
        """
        P = np.asarray(P, float)
        shp = P.shape[:-1]
        M, (x, y, z) = self._local(P)
        F, Fx, Fy = self.partials(x, y, 1)
        g = np.sqrt(1 + Fx * Fx + Fy * Fy)
        d = (self.rho * (z - F) / g).reshape(shp)
        if not normals:
            return d, None
        n = np.empty((Fx.size, 3))
        n[:, 0], n[:, 1], n[:, 2] = -Fx, -Fy, 1.0
        n = n @ M
        return d, (n / g[:, None]).reshape(shp + (3,))

    def _local(self, P):
        """The frame M (3, 3) (rows X0, Y0, N0) and the points P (..., 3) in it over rho:
        x, y, z (3, k)."""
        M = np.empty((3, 3))
        M[0], M[1], M[2] = self.X0, self.Y0, self.N0
        return M, M @ (P.reshape(-1, 3) - self.c).T / self.rho

    def offsets(self, P):
        """The signed distances of :meth:`distance` alone, shape (...) of points P (..., 3),
        equal to them to rounding (the sums are ordered differently).

        ``d = rho (z - F) / sqrt(1 + F_x^2 + F_y^2)`` with ``F = p(x)^T A p(y)``,
        ``F_x = p(x)^T (Dm A) p(y)``, ``F_y = p(x)^T (A Dm^T) p(y)`` (``p`` the power
        rows of :func:`_power_rows`, ``A[i, j]`` the coefficient of ``x^i y^j``, ``Dm``
        of :func:`_y_derivative_matrices`): one (3 (deg + 1), deg + 1) x (deg + 1, k)
        product and one contraction with the powers of x (:meth:`_xy_coefficients`), no
        synthetic division; 24 % fewer instructions than ``distance(P, False)`` at the
        saddle hole's 1410 follow samples (callgrind).
        """
        P = np.asarray(P, float)
        x, y, z = self._local(P)[1]
        K, deg = self._xy_coefficients()
        C = (K @ _power_rows(y, deg)).reshape(3, deg + 1, -1)           # (3, deg + 1, k)
        F, Fx, Fy = einsum("bik,ik->bk", C, _power_rows(x, deg))
        return (self.rho * (z - F) / np.sqrt(1 + Fx * Fx + Fy * Fy)).reshape(P.shape[:-1])

    def _xy_coefficients(self):
        """``[A; Dm A; A Dm^T]`` (3 (deg + 1), deg + 1) of :meth:`offsets` and deg, built
        once per field (read-only)."""
        if getattr(self, "_xy", None) is None:
            deg = int(self.ex.max())
            A = np.zeros((deg + 1, deg + 1))
            A[self.ex[:, 0], self.ex[:, 1]] = self.coef
            Dt = _y_derivative_matrices(deg, 1)[1]                      # Dm^T
            K = np.empty((3 * (deg + 1), deg + 1))
            K[:deg + 1], K[deg + 1:2 * deg + 2], K[2 * deg + 2:] = A, Dt.T @ A, A @ Dt
            K.setflags(write=False)
            self._xy = K, deg
        return self._xy

    def origin(self):
        """``F, F_x, F_y, F_xx, F_xy, F_yy`` at (0, 0) (scaled units): ``i! j!`` times the
        coefficient of ``x^i y^j`` (what :meth:`partials` gives there, without the powers)."""
        deg = int(self.ex.max())
        A = np.zeros((max(deg, 2) + 1,) * 2)
        A[self.ex[:, 0], self.ex[:, 1]] = self.coef
        return (float(A[0, 0]), float(A[1, 0]), float(A[0, 1]), 2.0 * A[2, 0], float(A[1, 1]),
                2.0 * A[0, 2])

    def pole(self):
        """Pole O (3,), unit normal N (3,) and (L, M, R) in ``frame(N)`` over the origin.

        Computed once per field (:func:`fit_pole` and :func:`quadric.follow` both ask).
        """
        if getattr(self, "_pole", None) is None:
            self._pole = self._pole_data()
        return self._pole

    def _pole_data(self):
        F, Fx, Fy, Fxx, Fxy, Fyy = self.origin()
        N = self.N0 - Fx * self.X0 - Fy * self.Y0
        g = norm(N)
        N = N / g
        X, Y, N = frame(N)
        Q = np.array([[X @ self.X0, X @ self.Y0], [Y @ self.X0, Y @ self.Y0]])
        H = Q @ np.array([[Fxx, Fxy], [Fxy, Fyy]]) @ Q.T / g / self.rho    # model units
        O = self.c + self.rho * F * self.N0
        return O, N, (float(H[0, 0]), float(H[0, 1]), float(H[1, 1]))


def _second_rows(second, frame3, rho, Xp, Yp, ex, slope):
    """Rows and right-hand sides (p s, k), (p s,) of the second-order conditions, p <= 3.

    Each row is ``(a_h / |a|)^T Hess' (b_h / |b|) / g = rho II(a, b) / (|a| |b|)``
    (``Hess'`` the Hessian in the scaled coordinates, g the slope factor) for the
    pairs ``(a, b) = (C', C'), (C', D), (D, D)`` (the last only with E), all pairs
    in one array expression.  ``Xp, Yp`` (s, deg + 1): power tables (:func:`_powers`).
    """
    C1, D, iicc, iicd, iidd = second
    pairs = [(C1, C1, iicc), (C1, D, iicd)] + ([(D, D, iidd)] if iidd is not None else [])
    a, b = _stack0([p[0] for p in pairs]), _stack0([p[1] for p in pairs])     # (p, s, 3)
    ii = _stack0([p[2] for p in pairs])                                       # (p, s)
    la, lb = row_norms(a), row_norms(b)
    ah, bh = (a @ frame3)[..., :2] / la[..., None], (b @ frame3)[..., :2] / lb[..., None]
    hxx, hxy, hyy = (_design(Xp, Yp, ex, 2, 0), _design(Xp, Yp, ex, 1, 1),
                     _design(Xp, Yp, ex, 0, 2))
    w = SECOND_WEIGHT / slope
    cxy = ah[..., 0] * bh[..., 1] + ah[..., 1] * bh[..., 0]
    rows = w[None, :, None] * (hxx * (ah[..., 0] * bh[..., 0])[..., None]
                               + hxy * cxy[..., None]
                               + hyy * (ah[..., 1] * bh[..., 1])[..., None])
    return rows.reshape(-1, len(ex)), (SECOND_WEIGHT * rho * ii / (la * lb)).ravel()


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
    if len(pts) < MIN_SAMPLES * len(ex) or norm(N0) < 1e-9 * len(nrm):
        return None
    N0 = N0 / norm(N0)
    if (nrm @ N0 < MIN_COS).any():
        return None
    X0, Y0, N0 = frame(N0)
    c = np.add.reduce(pts, axis=0) / len(pts)             # pts.mean(axis=0), bit for bit
    frame3 = np.empty((3, 3))
    frame3[:, 0], frame3[:, 1], frame3[:, 2] = X0, Y0, N0
    q = (pts - c) @ frame3
    rho = max(float(row_norms(q[:, :2]).max()), 1e-300)
    x, y, z = (q / rho).T
    nz = nrm @ N0
    sx, sy = -(nrm @ X0) / nz, -(nrm @ Y0) / nz
    Xp, Yp = _powers(x, deg), _powers(y, deg)
    rows = [_design(Xp, Yp, ex), _design(Xp, Yp, ex, 1), _design(Xp, Yp, ex, 0, 1)]
    rhs = [z, sx, sy]
    if second is not None:
        more = _second_rows(second, frame3, rho, Xp, Yp, ex,
                            np.sqrt(1 + sx * sx + sy * sy))
        rows, rhs = rows + [more[0]], rhs + [more[1]]
    A, b = np.concatenate(rows), np.concatenate(rhs)           # np.vstack of 2-D rows
    coef = _lstsq(A, b)
    r = (A[:3 * len(z)] @ coef - b[:3 * len(z)]).reshape(3, -1)
    hres = float(np.sqrt(np.add.reduce(r[0] ** 2, axis=None) / r[0].size)) * rho / size
    sres = float(np.sqrt(np.add.reduce(r[1:] ** 2, axis=None) / r[1:].size))   # np.mean's sums
    if hres > HEIGHT_RTOL or sres > SLOPE_RTOL:
        return None
    return HeightField(c, X0, Y0, N0, rho, coef, (hres, sres), size)


#: Largest condition number of ``A^T A`` (= cond(A)^2) for which :func:`_lstsq` keeps the
#: semi-normal equations: cond(A)^2 eps <= 2e-6, where one refinement step recovers the
#: accuracy of an orthogonal factorization.
LSTSQ_COND = 1e10
#: Largest refinement step of :func:`_lstsq` (relative to the solution) taken as settled.
LSTSQ_STEP = 1e-6


def _lstsq(A, b):
    """Least-squares solution of ``A x = b`` (A (k, n), k >> n, full column rank): the
    corrected semi-normal equations (Bjorck, *Numerical Methods for Least Squares
    Problems*, 2.5.4): Cholesky of ``A^T A``, then one refinement step on the
    residual, which brings the cond(A)^2 error of the normal equations back to the
    cond(A) of an orthogonal factorization while cond(A)^2 eps << 1 (the height
    fits of the bench holes: cond 65 .. 430, coefficients within 1e-11 of the SVD
    solution, in a third of its time: 0.2 ms against 0.53 .. 0.67).  Falls back to
    the SVD solution (``numpy.linalg.lstsq``) where ``A^T A`` is not numerically
    positive definite, is ill-conditioned (LAPACK's ``dpocon`` estimate of
    cond(A^T A) = cond(A)^2 above ``LSTSQ_COND``; a torus hole across its seam has
    cond(A) = 4e7), or the step does not settle (``LSTSQ_STEP``).
    """
    G = A.T @ A
    try:
        L = cholesky(G)
    except np.linalg.LinAlgError:
        return np.linalg.lstsq(A, b, rcond=None)[0]
    if _cond_estimate(L, G) > LSTSQ_COND:
        return np.linalg.lstsq(A, b, rcond=None)[0]

    def solve(r):                            # G x = r by the two triangular factors
        return _back(L.T, _forward(L, r))
    x = solve(A.T @ b)
    dx = solve(A.T @ (b - A @ x))
    if not np.isfinite(dx).all() or np.abs(dx).max() > LSTSQ_STEP * max(np.abs(x).max(), 1e-300):
        return np.linalg.lstsq(A, b, rcond=None)[0]
    return x + dx


def _cond_estimate(L, G):
    """1-norm condition estimate of the SPD matrix G from its Cholesky factor L (LAPACK
    ``dpocon``), or the squared spread of L's diagonal (a lower bound) without it."""
    try:
        from scipy.linalg import lapack
        rc, info = lapack.dpocon(np.ascontiguousarray(L.T), float(np.abs(G).sum(axis=0).max()))
        if info == 0 and rc > 0:
            return 1.0 / rc
    except (ImportError, AttributeError, TypeError, ValueError):
        pass
    d = np.abs(np.diag(L))
    return (d.max() / max(d.min(), 1e-300)) ** 2


def _forward(L, r):
    """``L^-1 r`` for lower-triangular L (n, n), r (n,)."""
    return _triangular(L, r, True)


def _back(U, r):
    """``U^-1 r`` for upper-triangular U (n, n), r (n,)."""
    return _triangular(U, r, False)


def _triangular(a, r, lower):
    """``scipy.linalg.solve_triangular(a, r, lower, check_finite=False)`` for float64 a
    (n, n), r (n,): its own LAPACK ``dtrtrs`` call (a C-ordered a as the transposed
    system), without the wrapper's checks."""
    from scipy.linalg.lapack import dtrtrs
    if a.flags.f_contiguous:
        x, info = dtrtrs(a, r, overwrite_b=False, lower=lower, trans=0, unitdiag=False)
    else:
        x, info = dtrtrs(a.T, r, overwrite_b=False, lower=not lower, trans=1, unitdiag=False)
    if info:
        raise np.linalg.LinAlgError(f"triangular solve failed (LAPACK dtrtrs info {info})")
    return x


def _stack0(arrs):
    """``np.stack(arrs)`` (len(arrs), ...) of equal-shaped arrays, filled in place."""
    out = np.empty((len(arrs),) + arrs[0].shape)
    for i, a in enumerate(arrs):
        out[i] = a
    return out


def _last_first(a):
    """``np.moveaxis(a, -1, 0)``: the same view, by one transpose."""
    return a.transpose((a.ndim - 1,) + tuple(range(a.ndim - 1)))


def _dot0(A, p):
    """``np.tensordot(A, p, axes=(0, 0))`` (j, ...) for A (i, j), p (i, ...): its own product."""
    return np.dot(A.T, p.reshape(p.shape[0], -1)).reshape(A.shape[1:] + p.shape[1:])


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

    ``S^(k)(0) / k! = C(q, k) Delta^k R_0 = C(q, k) sum_j (-1)^(k-j) C(k, j) (R_j - R_0)``
    (forward differences of the rows, k >= 1; :func:`_difference_matrix`): one product of
    the differences from the pole row, all rows at once.
    """
    m, _, dim = rows.shape
    K = order + 1
    out = np.empty((m, K, dim))
    out[:, 0] = rows[:, 0]
    if order:
        R = (rows[:, 1:K] - rows[:, :1]).transpose(1, 0, 2).reshape(order, -1)   # (order, m d)
        D = _difference_matrix(rows.shape[1] - 1, order)
        out[:, 1:] = (D @ R).reshape(order, m, dim).transpose(1, 0, 2)
    return out


@lru_cache(maxsize=None)
def _difference_matrix(q, order):
    """``C(q, k) (-1)^(k-j) C(k, j)``, k, j = 1..order, (order, order), read-only: the Taylor
    coefficients of a degree-q Bezier row from its rows' differences to the first."""
    D = np.array([[comb(q, k) * comb(k, j) * (-1) ** (k - j) if j <= k else 0
                   for j in range(1, order + 1)] for k in range(1, order + 1)], float)
    D.setflags(write=False)
    return D


@lru_cache(maxsize=None)
def _cauchy(K):
    """Cauchy-product table ``T[a K + b, c] = 1`` iff ``a + b = c`` (K K, K), read-only:
    the truncated product of two series is their outer product times T."""
    i = np.arange(K)
    T = (i[:, None, None] + i[None, :, None] == i[None, None, :]).astype(float)
    T = T.reshape(K * K, K)
    T.setflags(write=False)
    return T


def _mul(a, b):
    """Truncated product of power series a, b (..., K) in v: ``c_k = sum_{i+j=k} a_i b_j``.

    K shifted multiply-adds over the whole arrays (``c[i:] += a_i b[:K-i]``), with the
    series index first so that every product runs over the long axes (2 x 2 x 618
    series of 5 terms, a cap's pole: 0.10 ms, against 0.26 ms for the outer product
    times the Cauchy table :func:`_cauchy`, and 0.25 ms for the same sums along a last
    axis of K).
    """
    K = a.shape[-1]
    A = np.ascontiguousarray(_last_first(a))
    B = np.ascontiguousarray(_last_first(b))
    c = np.zeros((K,) + np.broadcast(A[0], B[0]).shape)        # np.broadcast_shapes of a, b's
    for i in range(K):
        c[i:] += A[i] * B[:K - i]
    return np.ascontiguousarray(c.transpose(tuple(range(1, c.ndim)) + (0,)))


def _series_powers(xy, deg):
    """Truncated powers ``xy^i``, i = 0..deg, of power series xy (..., K): (deg + 1, ..., K).

    By doubling: the powers ``b+1 .. 2b`` are the known ``1 .. b`` times ``xy^b``,
    one batched :func:`_mul` per doubling (3 products for degree 6, not 6).
    """
    p = np.zeros((deg + 1,) + xy.shape)
    p[0, ..., 0] = 1.0
    if deg == 0:
        return p
    p[1] = xy
    b = 1
    while b < deg:
        top = min(2 * b, deg)
        p[b + 1:top + 1] = _mul(p[1:top - b + 1], p[b][None])
        b = top
    return p


def _series_factors(field, taylor):
    """Scaled frame coordinates of radial Taylor series (m, K, 3), and the factors of
    ``F = sum_j G_j y^j`` along them: ``G_j = sum_i A[i, j] x^i`` and ``y^j`` as series,
    both (deg + 1, m, K) (:func:`_series_powers`, x and y at once)."""
    q = _frame_series(field, taylor)
    return (q,) + _power_factors(field, q)


def _power_factors(field, q):
    """``G_j`` and ``y^j`` (deg + 1, m, K) of :func:`_series_factors` for frame series q."""
    deg = int(field.ex.max())
    p = _series_powers(_last_first(q[..., :2]), deg)                       # (deg+1, 2, m, K)
    return _dot0(_coefficient_matrix(field), p[:, 0]), p[:, 1]


def _implicit_series(field, taylor):
    """Series (m, K) in v of ``Phi(S(v)) = z - F(x, y)`` (scaled) along every radial curve.

    The powers ``x^i, y^i`` (i <= deg) of the coordinate series are truncated
    products (:func:`_series_powers`); then, with the coefficient matrix
    ``A[i, j]``, ``F = sum_j (sum_i A[i, j] x^i) y^j``: one contraction over i
    and one Cauchy product summed over j (:func:`_cauchy`).
    """
    q, G, Y = _series_factors(field, taylor)
    K = q.shape[1]
    F = (G[..., :, None] * Y[..., None, :]).sum(axis=0).reshape(-1, K * K) @ _cauchy(K)
    return q[..., 2] - F


def _implicit_top(field, taylor):
    """The last coefficient (m,) of :func:`_implicit_series` (v^(K-1), K terms given):
    ``z_(K-1) - sum_j sum_a G_j,a y^j_(K-1-a)``, the Cauchy product's top term only.

    Radial curves that all start at one point (a cap's pole) take the shifted form
    (:func:`_implicit_top_at_pole`), others the powers of the whole coordinate series.
    """
    q = _frame_series(field, taylor)
    if _common_start(q):
        return _implicit_top_at_pole(field, q)
    G, Y = _power_factors(field, q)
    return q[:, -1, 2] - einsum("jma,jma->m", G, Y[..., ::-1])


def _common_start(q):
    """Whether frame series q (m, K, 3), K > 1, all start at one (x, y) (a cap's pole)."""
    return q.shape[1] > 1 and bool((q[:, 0, :2] == q[0, 0, :2]).all())


def _frame_series(field, taylor):
    """Scaled frame coordinates (m, K, 3) of radial Taylor series (m, K, 3) (model units)."""
    q = taylor.copy()
    q[:, 0] -= field.c
    M = np.empty((3, 3))
    M[:, 0], M[:, 1], M[:, 2] = field.X0, field.Y0, field.N0
    return (q.reshape(-1, 3) @ M).reshape(q.shape) / field.rho        # one 2-D product


def _coefficient_matrix(field):
    """Coefficients ``A[i, j]`` of ``x^i y^j`` (deg + 1, deg + 1) of the field's polynomial."""
    deg = int(field.ex.max())
    A = np.zeros((deg + 1, deg + 1))
    A[field.ex[:, 0], field.ex[:, 1]] = field.coef
    return A


@lru_cache(maxsize=None)
def _binomials(deg):
    """``C(i, a)`` (0 for a > i) and the exponents ``max(i - a, 0)``, (deg + 1, deg + 1)
    each, read-only."""
    i = np.arange(deg + 1)
    C = np.array([[comb(int(r), int(c)) for c in i] for r in i], float)
    e = np.maximum(i[:, None] - i[None, :], 0)
    for a in (C, e):
        a.setflags(write=False)
    return C, e


def _shift_matrix(x0, deg):
    """``S[i, a] = C(i, a) x0^(i - a)`` (i >= a), (deg + 1, deg + 1): ``(x0 + d)^i = sum_a
    S[i, a] d^a`` (binomial theorem), so ``S_x^T A S_y`` re-expands a polynomial at (x0, y0)."""
    C, e = _binomials(deg)
    return C * float(x0) ** e


def _implicit_top_at_pole(field, q, both=False):
    """:func:`_implicit_top` of series q (m, K, 3) (frame coordinates) sharing their start.

    With ``x = x0 + dx``, ``y = y0 + dy`` (dx, dy series without constant term) and the
    polynomial re-expanded at the start, ``F = sum A'[a, b] dx^a dy^b`` with
    ``A' = S_x^T A S_y`` (:func:`_shift_matrix`), only ``a + b <= K - 1`` reaches
    ``v^(K-1)``: the powers of the coordinate series to degree K - 1 (not the
    polynomial's degree), and ``A'`` cut to the terms that reach it.  ``both``: the
    coefficients of ``v^(K-2)`` and ``v^(K-1)`` (2, m) from the same powers (a term
    ``dx^a dy^b`` starts at ``v^(a + b)``, so the cut drops none that reach ``v^(K-2)``),
    and ``A'`` (the re-expanded coefficients at the start).
    """
    K = q.shape[1]
    k = K - 1
    deg = int(field.ex.max())
    x0, y0 = q[0, 0, :2]
    Ap0 = (_shift_matrix(x0, deg).T @ _coefficient_matrix(field) @ _shift_matrix(y0, deg))
    a = np.arange(min(k, deg) + 1)
    Ap = np.where(a[:, None] + a[None, :] <= k, Ap0[:a.size, :a.size], 0.0)
    d = _last_first(q[..., :2]).copy()                                       # (2, m, K)
    d[..., 0] = 0.0
    p = _series_powers(d, a.size - 1)                                        # (k' + 1, 2, m, K)
    G = _dot0(Ap, p[:, 0])                                                   # (k' + 1, m, K)
    top = q[:, -1, 2] - einsum("jma,jma->m", G, p[:, 1, ..., ::-1])
    if not both:
        return top
    below = q[:, -2, 2] - einsum("jma,jma->m", G[..., :-1], p[:, 1, ..., -2::-1])
    return _stack0([below, top]), Ap0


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
    Two consecutive orders come from one series (:func:`_match_pair`).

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
    _, Fx, Fy = field.origin()[:3]
    gn = (field.N0 - Fx * field.X0 - Fy * field.Y0) @ N / field.rho      # grad Phi(P0) . N
    ks = sorted(orders)
    if len(ks) == 2 and ks[1] == ks[0] + 1 and ks[0] >= 2 and field.ex.max() >= 2:
        return _match_pair(rows, field, N, ks[0], gn)
    return _match_each(rows, field, N, ks, gn)


def _match_each(rows, field, N, orders, gn):
    """:func:`match_pole` order by order (sorted ``orders``), one expansion each, in place."""
    q = rows.shape[1] - 1
    for k in orders:
        phi = _implicit_top(field, _taylor(rows[..., :3], k))
        rows[:, k, :3] -= (phi / (comb(q, k) * gn))[:, None] * N
    return rows


def _match_pair(rows, field, N, k, gn):
    """:func:`match_pole` for the orders k, k + 1 (k >= 2) from one Taylor series, in place.

    The ``v^k`` and ``v^(k+1)`` coefficients ``phi_k, phi_(k+1)`` of ``Phi(S(v))`` come
    from one series of order k + 1 (:func:`_implicit_top_at_pole` with ``both``).  Row k
    moves by ``-delta N``, ``delta = phi_k / (C(q, k) gn)`` (as :func:`match_pole`), which
    changes the Taylor coefficients of ``S`` by ``e_k = -C(q, k) delta N`` and
    ``e_(k+1) = (k + 1) C(q, k + 1) delta N`` (NURBS Book eq. 3.8 / :func:`_taylor`), and
    so ``phi_(k+1)`` by ``grad Phi . e_(k+1) + s_1^T Hess Phi e_k`` with ``s_1`` the
    first coefficient (``Phi(S + E) = Phi(S) + grad Phi(S(v)) . E + O(v^(2k))``, 2k > k + 1,
    and ``grad Phi(S(v)) = grad Phi(P0) + Hess Phi s_1 v + O(v^2)``; ``Hess Phi = -Hess F``
    in x, y; all in the scaled frame, gradient and Hessian from the coefficients
    re-expanded at the pole): what moving row k first and expanding again gives, in
    exact arithmetic (bench saddle and bumpy holes: rows within 1e-15 of that), without
    the second expansion.  Then row k + 1 moves by ``phi'_(k+1) / (C(q, k + 1) gn)``
    along ``-N``.  Rows that do not share their start take the two expansions.
    """
    q = rows.shape[1] - 1
    taylor = _taylor(rows[..., :3], k + 1)
    fq = _frame_series(field, taylor)
    if not _common_start(fq):
        return _match_each(rows, field, N, (k, k + 1), gn)
    (phi_k, phi_k1), Ap = _implicit_top_at_pole(field, fq, both=True)
    delta = phi_k / (comb(q, k) * gn)                                       # (m,)
    M = np.empty((3, 3))
    M[:, 0], M[:, 1], M[:, 2] = field.X0, field.Y0, field.N0
    nf = N @ M / field.rho                                                  # N in the frame, scaled
    hess = -np.array([[2.0 * Ap[2, 0], Ap[1, 1]], [Ap[1, 1], 2.0 * Ap[0, 2]]])
    grad = np.array([-Ap[1, 0], -Ap[0, 1], 1.0])
    s1h = fq[:, 1, :2] @ hess @ nf[:2]                                      # (m,)
    phi_k1 = phi_k1 + delta * ((k + 1) * comb(q, k + 1) * (grad @ nf) - comb(q, k) * s1h)
    rows[:, k, :3] -= delta[:, None] * N
    rows[:, k + 1, :3] -= (phi_k1 / (comb(q, k + 1) * gn))[:, None] * N
    return rows
