"""Light non-rational splines for the Coons hot path (raw arrays, no re-checks).

Every homogeneous quantity of the Coons construction is a non-rational
spline of dimension 4 built by this package's own exact steps (collocation in
a known space, Boehm insertion, splitting), so the kernel's input checks
(:class:`~freecad_polarfill.nurbs.Curve` validates knots, weights and
shapes on every construction) are pure overhead there.  :class:`Spline` is a
:class:`Curve` built straight from ``(degree, knots, points)``; its scipy
evaluator (``BSpline.construct_fast``, de Boor, NURBS Book A3.1 on the
homogeneous coordinates) is built once.  All other Curve operations (split,
insert_knot, reverse, ...) work on it and return ordinary Curves.
"""
import math

import numpy as np
from scipy.interpolate import BSpline

from ...nurbs import Curve, deboor
from ...nurbs.lean import einsum, pinv  # noqa: F401 (spline4.*: used by the coons modules)

#: scipy's compiled de Boor, float specialization (nurbs.deboor), or None
_EVALUATE = deboor.evaluate_spline


def evaluate_raw(knots, coef, degree, x, nu=0, out=None):
    """The nu-th derivative of a spline at the points x, shape (m, d) (NURBS Book A3.1).

    Calls scipy's compiled de Boor (``_bspl.evaluate_spline``, its float
    specialization, :mod:`nurbs.deboor`) with the arguments ``BSpline.__call__``
    passes it (extrapolating), so the numbers are those of
    ``BSpline.construct_fast(knots, coef, degree)(x, nu)`` bit for bit,
    without its Python-level argument handling; where the private routine does
    not exist it is that call.  An order above the degree is 0 (never asked of
    scipy: scipy 1.10 corrupts the heap there).

    Parameters
    ----------
    knots : ndarray (n + degree + 1,), C-contiguous float
    coef : ndarray (n, d), C-contiguous float
    degree : int
    x : ndarray (m,), C-contiguous float
    nu : int
    out : ndarray (m, d), C-contiguous float, optional
        Written in place and returned.
    """
    if out is None:
        out = np.empty((x.size, coef.shape[1]))
    if nu > degree:
        out[...] = 0.0
    elif _EVALUATE is None:  # pragma: no cover - other scipy versions
        out[...] = BSpline.construct_fast(knots, coef, degree)(x, nu=nu)
    else:
        _EVALUATE(knots, coef, degree, x, nu, True, out)
    return out


def vnorm(v):
    """Euclidean length of a 1-D float vector (d,), as a float.

    ``np.linalg.norm(v)`` computes ``sqrt(v.dot(v))`` for such a vector; this is
    that, bit for bit, without its argument dispatch.
    """
    return math.sqrt(v.dot(v))


def evaluate_bs(knots, coef, degree, x, nu=0):
    """``BSpline.construct_fast(knots, coef, degree)(x, nu)`` for 2-D ``coef``, bit for bit.

    The contiguity and dtype conversions ``BSpline.__call__`` makes, then
    :func:`evaluate_raw` (de Boor, NURBS Book A3.1) without the rest of its
    Python-level handling.

    Parameters
    ----------
    knots : ndarray (n + degree + 1,)
    coef : ndarray (n, d)
    degree : int
    x : array_like (m,)
    nu : int

    Returns
    -------
    ndarray (m, d)
    """
    # each conversion only where it would not return its argument itself (no call)
    if not (knots.__class__ is np.ndarray and knots.dtype == _F8 and knots.flags.c_contiguous
            and knots.ndim):
        knots = np.ascontiguousarray(knots, dtype=float)
    if not (coef.__class__ is np.ndarray and coef.dtype == _F8 and coef.flags.c_contiguous
            and coef.ndim):
        coef = np.ascontiguousarray(coef, dtype=float)
    if not (x.__class__ is np.ndarray and x.dtype == _F8 and x.flags.c_contiguous
            and x.ndim == 1):
        x = np.ascontiguousarray(x, dtype=float).ravel()
    return evaluate_raw(knots, coef, degree if degree.__class__ is int else int(degree), x, nu)


_F8 = np.dtype(float)


class Spline(Curve):
    """Non-rational clamped spline from trusted arrays.

    Parameters
    ----------
    degree : int
    knots : ndarray, shape (n + degree + 1,)
        Clamped, non-decreasing (not checked).
    points : ndarray, shape (n, d)
    """

    def __init__(self, degree, knots, points):
        pts = points if points.__class__ is np.ndarray and points.dtype == _F8 else \
            np.asarray(points, dtype=float)
        self.degree = int(degree)
        self.knots = knots if knots.__class__ is np.ndarray and knots.dtype == _F8 else \
            np.asarray(knots, dtype=float)
        pts = pts[:, None] if pts.ndim == 1 else pts
        self._pts = pts if pts.flags.c_contiguous else np.ascontiguousarray(pts)
        self.periodic = False
        self.rational = False
        self._bs = None
        self._at = {}
        self._ends = None            # ends(), computed once
        self._c0 = None              # splines.c0_knots, computed once

    @classmethod
    def from_homogeneous(cls, degree, knots, cpw, rational=None, periodic=False):
        """An ordinary (checked) :class:`Curve`."""
        return Curve.from_homogeneous(degree, knots, cpw, rational, periodic)

    @property
    def cpw(self):
        """Homogeneous poles ``(P, 1)``, shape (n, d + 1)."""
        P = self._pts
        out = np.empty((P.shape[0], P.shape[1] + 1))
        out[:, :-1], out[:, -1] = P, 1.0
        return out

    @property
    def points(self):
        """Poles, shape (n, d) (not a copy: do not modify)."""
        return self._pts

    @property
    def dim(self):
        return self._pts.shape[1]

    @property
    def n_ctrl(self):
        return self._pts.shape[0]

    def spline(self):
        """scipy's ``BSpline`` of the poles (built once)."""
        if self._bs is None:
            self._bs = BSpline.construct_fast(self.knots, self._pts, self.degree)
        return self._bs

    def evaluate(self, t, n=0):
        """Point and derivatives up to n, shape (m, n + 1, d); orders above the degree are 0."""
        t = np.ascontiguousarray(t, dtype=float).ravel()
        U = self._contiguous_knots()
        out = np.zeros((t.size, n + 1, self.dim))
        for k in range(min(n, self.degree) + 1):
            out[:, k] = evaluate_raw(U, self._pts, self.degree, t, k)
        return out

    def _contiguous_knots(self):
        """The knots as scipy's de Boor takes them (C-contiguous float, as ``BSpline``
        keeps them)."""
        U = self.knots
        return U if U.flags.c_contiguous and U.dtype == float else np.ascontiguousarray(U, float)

    def at(self, t, n=0):
        """Value and derivatives at one float ``t``, shape (n + 1, d), computed once per (t, n).

        The returned array is shared: do not modify it.
        """
        key = (t, n)
        out = self._at.get(key)
        if out is None:
            out = self._at[key] = self._end(t, n) if n <= 1 else None
        if out is None:
            x, U = np.array([t], dtype=float), self._contiguous_knots()
            out = np.zeros((n + 1, self.dim))
            for k in range(min(n, self.degree) + 1):
                out[k] = evaluate_raw(U, self._pts, self.degree, x, k)[0]
            self._at[key] = out
        return out

    def _end(self, t, n):
        """Value (and first derivative, n = 1) at a clamped end from the poles, or None.

        ``C(u_0) = P_0``, ``C'(u_0) = p / (u_{p+1} - u_0) (P_1 - P_0)`` and mirrored
        (NURBS Book eq. 3.7, :meth:`ends`), exact where scipy's de Boor rounds;
        shape (n + 1, d).
        """
        p, U = self.degree, self.knots
        if t == U[p] and U[0] == U[p]:
            return self.ends()[0, :n + 1]
        if t == U[-p - 1] and U[-1] == U[-p - 1]:
            return self.ends()[1, :n + 1]
        return None

    def ends(self):
        """``[[C(0), C'(0)], [C(1), C'(1)]]`` (2, 2, d) of the clamped spline from its poles
        (NURBS Book eq. 3.7), computed once (do not modify)."""
        e = self._ends
        if e is None:
            p, U, P = self.degree, self.knots, self._pts
            e = self._ends = np.empty((2, 2, P.shape[1]))
            e[0, 0], e[1, 0] = P[0], P[-1]
            if P.shape[0] < 2:
                e[:, 1] = 0.0
            else:
                e[0, 1] = p / (U[p + 1] - U[0]) * (P[1] - P[0])
                e[1, 1] = p / (U[-1] - U[-p - 2]) * (P[-1] - P[-2])
        return e

    def __call__(self, t):
        """Points, shape (m, d) (scipy's de Boor called directly, :func:`evaluate_raw`)."""
        t = np.asarray(t, dtype=float)
        t = t.reshape(1) if t.ndim == 0 else t         # np.atleast_1d
        v = evaluate_raw(self._contiguous_knots(), self._pts, self.degree,
                         np.ascontiguousarray(t.ravel()))
        return v if t.ndim == 1 else v.reshape(t.shape + (self.dim,))

    def homogeneous_derivatives(self, t, n=0):
        """Shape (m, n + 1, d + 1): the derivatives and the weight's (1, 0, ...)."""
        e = self.evaluate(t, n)
        w = np.zeros(e.shape[:2] + (1,))
        w[:, 0] = 1.0
        return np.concatenate([e, w], axis=2)


def evaluate_many(curves, t, nu=0):
    """The nu-th derivative of several Splines at the same parameters, list of (m, d_i).

    Curves with the same degree and knots share one scipy evaluation (de Boor,
    NURBS Book A3.1; their poles side by side): scipy combines every column
    with the same basis values, so each curve gets exactly its own result.
    Orders above a degree are 0 (scipy is never asked for them).
    """
    t = np.asarray(t, dtype=float)
    t = t.reshape(1) if t.ndim == 0 else t             # np.atleast_1d
    tr = np.ascontiguousarray(t.ravel())
    out = [None] * len(curves)
    for idx in knot_groups(curves):
        c0 = curves[idx[0]]
        if nu > c0.degree:
            for i in idx:
                out[i] = np.zeros((t.size, curves[i].dim))
        elif len(idx) == 1:
            out[idx[0]] = evaluate_raw(c0._contiguous_knots(), c0.points, c0.degree, tr, nu)
        else:
            points, cols = side_by_side(curves, idx)
            v = evaluate_raw(np.ascontiguousarray(c0.knots, dtype=float), points,
                             c0.degree, tr, nu)
            for i, c in zip(idx, cols):
                out[i] = v[:, c]
    return out


def knot_groups(curves):
    """Indices of the curves grouped by (degree, knots), each group in input order.

    Returns
    -------
    list of list of int
    """
    groups = {}
    for i, c in enumerate(curves):
        key = (c.degree, c.knots.tobytes())
        if key in groups:
            groups[key].append(i)
        else:
            groups[key] = [i]
    return list(groups.values())


def side_by_side(curves, idx):
    """Poles of ``curves[i]`` (i in idx, same degree and knots) side by side, and each
    curve's column slice: ``(ndarray (n, sum of dims), list of slice)``."""
    cols, a = [], 0
    for i in idx:
        b = a + curves[i].dim
        cols.append(slice(a, b))
        a = b
    return np.concatenate([curves[i].points for i in idx], axis=1), cols


def spline(curve):
    """A non-rational Curve as a :class:`Spline` (itself if it is one)."""
    if curve.__class__ is Spline or isinstance(curve, Spline):     # the first: no call
        return curve
    return Spline(curve.degree, curve.knots, curve.cpw[:, :-1])


def insert(p, U, P, u):
    """One knot ``u`` inserted into an open B-spline (Boehm; NURBS Book A5.1, r = 1).

    Parameters
    ----------
    p : int
    U : ndarray (n + p + 1,)
    P : ndarray (n, d)
    u : float
        Inside the domain.

    Returns
    -------
    U2 : ndarray (n + p + 2,)
    P2 : ndarray (n + 1, d)
    """
    k = int(U.searchsorted(u, side="right")) - 1
    return _insert_in_span(p, U, P, u, min(k, U.size - p - 2))


def _insert_in_span(p, U, P, u, k):
    """Knot ``u`` inserted once into span k (``U[k] <= u <= U[k + 1]``): A5.1, r = 1."""
    lo, hi = U[k - p + 1:k + 1], U[k + 1:k + p + 1]
    a = ((u - lo) / (hi - lo))[:, None]
    Q = np.empty((P.shape[0] + 1,) + P.shape[1:])
    Q[:k - p + 1], Q[k + 1:] = P[:k - p + 1], P[k:]
    Q[k - p + 1:k + 1] = a * P[k - p + 1:k + 1] + (1.0 - a) * P[k - p:k]
    U2 = np.empty(U.size + 1)
    U2[:k + 1], U2[k + 1], U2[k + 2:] = U[:k + 1], u, U[k + 1:]
    return U2, Q


def insert_end(p, U, P, u, end):
    """:func:`insert` of a knot into the first (``end`` 0) or last (1) span of a clamped spline.

    The span is known (``U[p] <= u < U[p + 1]``, or ``U[-p - 2] <= u <= U[-1]``), so
    the search of :func:`insert` is skipped: the same arithmetic (NURBS Book A5.1,
    r = 1), the same numbers.

    Parameters
    ----------
    p : int
    U : ndarray (n + p + 1,), clamped
    P : ndarray (n, d)
    u : float
    end : {0, 1}

    Returns
    -------
    U2 : ndarray (n + p + 2,)
    P2 : ndarray (n + 1, d)
    """
    return _insert_in_span(p, U, P, u, p if end == 0 else U.size - p - 2)


def insert_times(p, U, P, u, r):
    """Knot ``u`` inserted r times (NURBS Book A5.1): :func:`insert` repeated, in one pass.

    The same arithmetic as r calls of :func:`insert` (factor
    ``(u - u_lo) / (u_hi - u_lo)`` from the knots the repeated insertion sees,
    new pole ``a P_i + (1 - a) P_(i-1)``) on a window of ``p + r + 1`` poles,
    so the same poles, without rebuilding both arrays at every insertion.

    Parameters
    ----------
    p : int
    U : ndarray (n + p + 1,)
    P : ndarray (n, d)
    u : float
        Inside the domain, not a knot of full multiplicity.
    r : int
        >= 0.

    Returns
    -------
    U2 : ndarray (n + p + 1 + r,)
    P2 : ndarray (n + r, d)
    """
    k = int(U.searchsorted(u, side="right")) - 1
    if r <= 0 or k > U.size - p - 2 or k < p:
        for _ in range(max(r, 0)):
            U, P = insert(p, U, P, u)
        return U, P
    U2 = np.empty(U.size + r)
    U2[:k + 1], U2[k + 1:k + 1 + r], U2[k + 1 + r:] = U[:k + 1], float(u), U[k + 1:]
    hi = U2[k + r + 1:k + r + p + 1]              # the same knots at every insertion
    lo = U2[k - p + 1 + np.arange(r)[:, None] + np.arange(p)]            # (r, p): step j
    a = ((u - lo) / (hi - lo))[:, :, None]
    b = 1.0 - a
    W = np.empty((p + r + 1, P.shape[1]))
    W[:p + 1] = P[k - p:k + 1]
    for j in range(1, r + 1):
        W[p + j] = W[p + j - 1]
        W[j:p + j] = a[j - 1] * W[j:p + j] + b[j - 1] * W[j - 1:p + j - 1]
    out = np.empty((P.shape[0] + r,) + P.shape[1:])          # [P[:k - p], W, P[k + 1:]]
    out[:k - p], out[k - p:k + r + 1], out[k + r + 1:] = P[:k - p], W, P[k + 1:]
    return U2, out


def split_unit(curve, t):
    """Both pieces of an open spline at interior ``t``, each mapped onto [0, 1].

    Knot ``t`` is raised to multiplicity p by Boehm insertion (NURBS Book
    A5.1, repeated; splitting as in NURBS Book §5.3), then the poles are cut.

    Parameters
    ----------
    curve : Curve
        Non-rational, on [0, 1] (its homogeneous poles are used as they are).
    t : float

    Returns
    -------
    left, right : Spline
        ``left(s) = curve(t s)``, ``right(s) = curve(t + (1 - t) s)``.
    """
    p, U = curve.degree, curve.knots
    P = curve.points if isinstance(curve, Spline) else curve.cpw[:, :-1]
    U, P = insert_times(p, U, P, t, p - (U == t).nonzero()[0].size)
    k = int(U.searchsorted(t, side="right")) - 1          # last index of t
    a, b = U[0], U[-1]
    ul = np.empty(k + 2)
    ul[:k + 1], ul[k + 1] = U[:k + 1], t
    ur = np.empty(U.size - k + p)
    ur[0], ur[1:] = t, U[k - p + 1:]
    ul = (ul - a) / (t - a)
    ur = (ur - t) / (b - t)
    for v in (ul, ur):
        v[:p + 1], v[-p - 1:] = 0.0, 1.0
    return Spline(p, ul, P[:k - p + 1]), Spline(p, ur, P[k - p:])


def reversed_unit(s):
    """``s(1 - t)`` of a Spline on [0, 1]."""
    U = 1.0 - s.knots[::-1]
    p = s.degree
    U[:p + 1], U[-p - 1:] = 0.0, 1.0
    return Spline(p, U, s.points[::-1].copy())
