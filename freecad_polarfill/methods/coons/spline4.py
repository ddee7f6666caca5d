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
import numpy as np
from scipy.interpolate import BSpline

from ...nurbs import Curve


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
        pts = np.asarray(points, dtype=float)
        self.degree = int(degree)
        self.knots = np.asarray(knots, dtype=float)
        self._pts = np.ascontiguousarray(pts[:, None] if pts.ndim == 1 else pts)
        self.periodic = False
        self.rational = False
        self._bs = None
        self._at = {}
        self._ends = None            # bcross.end_data, computed once

    @classmethod
    def from_homogeneous(cls, degree, knots, cpw, rational=None, periodic=False):
        """An ordinary (checked) :class:`Curve`."""
        return Curve.from_homogeneous(degree, knots, cpw, rational, periodic)

    @property
    def cpw(self):
        """Homogeneous poles ``(P, 1)``, shape (n, d + 1)."""
        return np.concatenate([self._pts, np.ones((self._pts.shape[0], 1))], axis=1)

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
        t = np.atleast_1d(np.asarray(t, dtype=float))
        s = self.spline()
        out = np.zeros((t.size, n + 1, self.dim))
        for k in range(min(n, self.degree) + 1):
            out[:, k] = s(t, nu=k)
        return out

    def at(self, t, n=0):
        """Value and derivatives at one float ``t``, shape (n + 1, d), computed once per (t, n).

        The returned array is shared: do not modify it.
        """
        key = (t, n)
        out = self._at.get(key)
        if out is None:
            s = self.spline()
            out = np.zeros((n + 1, self.dim))
            for k in range(min(n, self.degree) + 1):
                out[k] = s(t, nu=k)
            self._at[key] = out
        return out

    def __call__(self, t):
        """Points, shape (m, d)."""
        return self.spline()(np.atleast_1d(np.asarray(t, dtype=float)))

    def homogeneous_derivatives(self, t, n=0):
        """Shape (m, n + 1, d + 1): the derivatives and the weight's (1, 0, ...)."""
        e = self.evaluate(t, n)
        w = np.zeros(e.shape[:2] + (1,))
        w[:, 0] = 1.0
        return np.concatenate([e, w], axis=2)


def spline(curve):
    """A non-rational Curve as a :class:`Spline` (itself if it is one)."""
    if isinstance(curve, Spline):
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
    k = int(np.searchsorted(U, u, side="right")) - 1
    k = min(k, U.size - p - 2)
    lo, hi = U[k - p + 1:k + 1], U[k + 1:k + p + 1]
    a = ((u - lo) / (hi - lo))[:, None]
    Q = np.concatenate([P[:k - p + 1], a * P[k - p + 1:k + 1] + (1.0 - a) * P[k - p:k], P[k:]])
    return np.concatenate([U[:k + 1], [u], U[k + 1:]]), Q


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
    for _ in range(p - int(np.count_nonzero(U == t))):
        U, P = insert(p, U, P, t)
    k = int(np.searchsorted(U, t, side="right")) - 1          # last index of t
    a, b = U[0], U[-1]
    ul = np.r_[U[:k + 1], t]
    ur = np.r_[t, U[k - p + 1:]]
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
