"""Spline spaces of the Coons construction, and exact changes of space by collocation.

Every linear step of Yang 2006 §6-§8 (sums of products of a linear factor and
a 4D spline, making boundary data compatible, raising the bicubic blends to the
patch's space) produces a spline that lies *exactly* in a known space
``S(p, U)``: degree ``p``, clamped knots ``U``.  Its poles are then the
solution of the collocation system at the Greville abscissae of ``S(p, U)``
(Schoenberg-Whitney holds there for interior multiplicities <= p, de Boor,
*A Practical Guide to Splines*, XIII), which reproduces the spline up to
round-off.  This replaces chains of degree elevations (NURBS Book A5.9),
knot refinements (A5.4) and symbolic products (Piegl & Tiller 1997) by one
solve per space, shared by all curves of that space.

Knots of different curves closer than ``KNOT_TOL`` relative to the domain are
one knot (round-off of Möbius maps and splits).
"""
import numpy as np
from scipy.interpolate import BSpline
from scipy.linalg import lu_factor, lu_solve
from scipy.sparse.linalg import splu

from ...nurbs.tolerances import KNOT_TOL
from .spline4 import Spline, spline

#: Above this many poles the collocation system is solved as a sparse (banded) one.
DENSE_MAX = 160
#: Spaces (and merged spaces) kept for reuse; the caches are cleared when full.
CACHE_MAX = 512
_SPACES, _MERGED = {}, {}


def _collocation(t, U, p):
    """Dense collocation matrix ``N_j,p(t_i)``, shape (len(t), n): the identity's spline at t."""
    n = U.size - p - 1
    return BSpline.construct_fast(U, np.eye(n), p)(t)


def greville(p, U):
    """Greville abscissae ``(u_{i+1} + ... + u_{i+p}) / p`` of a clamped space, shape (n,).

    From the cumulative sums of the knots (one pass); clipped to the domain.
    """
    n = U.size - p - 1
    if p == 0:
        return U[:-1].copy()
    c = np.cumsum(U)
    g = (c[p:p + n] - c[:n]) / p
    np.minimum(np.maximum(g, U[p], out=g), U[n], out=g)
    return g


def clear_caches():
    """Forget the spaces of earlier fills (each fill builds its own, once)."""
    _SPACES.clear()
    _MERGED.clear()


def space_of(degree, knots):
    """The :class:`Space` of ``(degree, knots)``, built once and reused (factored matrix)."""
    U = np.asarray(knots, dtype=float)
    key = (int(degree), U.tobytes())
    sp = _SPACES.get(key)
    if sp is None:
        if len(_SPACES) >= CACHE_MAX:
            _SPACES.clear()
        sp = _SPACES[key] = Space(degree, U)
    return sp


class Space:
    """A clamped spline space ``S(p, U)`` with its factored Greville collocation matrix.

    Parameters
    ----------
    degree : int
    knots : ndarray, shape (n + p + 1,)
        Clamped.
    """

    def __init__(self, degree, knots):
        self.degree, self.knots = int(degree), np.asarray(knots, dtype=float)
        p, U = self.degree, self.knots
        self.n = U.size - p - 1
        self.greville = greville(p, U)
        if self.n > DENSE_MAX:
            B = BSpline.design_matrix(self.greville, U, p)
            self._lu, self._dense = splu(B.tocsc()), False
        else:
            self._lu, self._dense = lu_factor(_collocation(self.greville, U, p),
                                              check_finite=False), True
        self._from = {}

    def solve(self, values):
        """Poles, shape (n, d), of the spline of this space with ``values`` at the Greville points."""
        if self._dense:
            return lu_solve(self._lu, values, check_finite=False)
        return self._lu.solve(values)

    def curve(self, values):
        """The non-rational :class:`Spline` interpolating ``values`` (n, d)."""
        return Spline(self.degree, self.knots, self.solve(values))

    def matrix_from(self, degree, knots):
        """``R`` (n, m) with poles_here = R @ poles_there for a subspace ``S(degree, knots)``."""
        key = (int(degree), np.asarray(knots, float).tobytes())
        R = self._from.get(key)
        if R is None:
            R = self._from[key] = self.solve(_collocation(self.greville,
                                                          np.asarray(knots, float), degree))
        return R


def merged_space(curves, degree=None, extra=0):
    """The smallest clamped space holding every curve (after ``extra`` orders more).

    Parameters
    ----------
    curves : sequence of Curve
        Open, on one domain.
    degree : int, optional
        Lower bound on the degree.
    extra : int or sequence of int
        Per curve, how much its degree and knot multiplicities are raised
        (1 for a product with a linear factor).

    Returns
    -------
    Space
        Degree ``P = max(p_i + e_i)``; at every interior break the
        multiplicity is the largest ``m_i + P - p_i`` (degree elevation keeps
        the continuity, NURBS Book §5.5), capped at ``P``.
    """
    extra = [extra] * len(curves) if np.ndim(extra) == 0 else [int(e) for e in extra]
    key = (tuple((c.degree, c.knots.tobytes()) for c in curves), tuple(extra), degree)
    sp = _MERGED.get(key)
    if sp is None:
        if len(_MERGED) >= CACHE_MAX:
            _MERGED.clear()
        sp = _MERGED[key] = space_of(*_merged_knots(curves, degree, extra))
    return sp


def _breaks(inner, tol):
    """Start indices of the groups of knots closer than ``tol`` in sorted ``inner``."""
    start = np.empty(inner.size, bool)
    start[0] = True
    np.greater(inner[1:] - inner[:-1], tol, out=start[1:])
    return np.flatnonzero(start)


def _merged_knots(curves, degree, extra):
    """Degree and knots of :func:`merged_space`."""
    P = max([c.degree + e for c, e in zip(curves, extra)] + [degree or 0])
    U0 = curves[0].knots
    a, b = float(U0[curves[0].degree]), float(U0[-curves[0].degree - 1])
    tol = KNOT_TOL * max(1.0, abs(a), abs(b), b - a)
    vals, mults = [], []
    for c in curves:
        p, U = c.degree, c.knots
        inner = U[p + 1:U.size - p - 1]
        if inner.size:
            i = _breaks(inner, tol)
            vals.append(inner[i])
            mults.append(np.diff(np.append(i, inner.size)) + (P - p))   # continuity kept
    if not vals:
        return P, np.concatenate([np.full(P + 1, a), np.full(P + 1, b)])
    v, m = np.concatenate(vals), np.concatenate(mults)
    if len(vals) > 1:
        order = np.argsort(v, kind="stable")
        v, m = v[order], m[order]
    i = _breaks(v, tol)
    mult = np.minimum(np.maximum.reduceat(m, i), P)
    return P, np.concatenate([np.full(P + 1, a), np.repeat(v[i], mult), np.full(P + 1, b)])


def compatible(curves, degree=None):
    """Curves in one common space (same degree and knots), geometry unchanged.

    Parameters
    ----------
    curves : sequence of Curve
        4D non-rational (homogeneous) curves on one domain.
    degree : int, optional
        Lower bound on the common degree.

    Returns
    -------
    Space, list of Curve
    """
    sp = merged_space(curves, degree)
    vals = np.concatenate([spline(c)(sp.greville) for c in curves], axis=1)
    P = sp.solve(vals)
    d = np.cumsum([0] + [c.dim for c in curves])
    return sp, [Spline(sp.degree, sp.knots, P[:, d[i]:d[i + 1]]) for i in range(len(curves))]


def combine(terms):
    """Exact sum of ``f_i(t) * curve_i(t)``, ``f_i`` linear (or 1), as one Curve.

    Parameters
    ----------
    terms : list of (tuple (f0, f1) or None, Curve)
        Factor ``(1 - t) f0 + t f1`` on the domain (None = 1) and a curve; all
        curves open on one domain, one dimension.

    Returns
    -------
    Curve
        In the merged space of the products (degree + 1 and multiplicities
        + 1 for a linear factor), by collocation.
    """
    terms = [(f, c) for f, c in terms if f is None or abs(f[0]) + abs(f[1]) > 0.0]
    curves = [c for _, c in terms]
    sp = merged_space(curves, extra=[0 if f is None or f[0] == f[1] else 1
                                     for f, _ in terms])
    a, b = curves[0].domain
    s = (sp.greville - a) / (b - a)
    vals = 0.0
    for f, c in terms:
        x = spline(c)(sp.greville)
        vals = vals + (x if f is None else ((1.0 - s) * f[0] + s * f[1])[:, None] * x)
    return sp.curve(vals)
