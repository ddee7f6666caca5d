"""4D vector splines for the homogeneous Coons construction.

Every homogeneous quantity of Yang 2006 (boundary curves ``C^w``, cross
derivatives ``D^w``, inner curves and their cross derivatives) is held here as a
*non-rational* :class:`~freecad_polarfill.nurbs.Curve` of dimension 4 whose
points are the homogeneous coordinates ``(w x, w)``.  The kernel's linear
operations (knot insertion, splitting, reversal, degree elevation,
:func:`~freecad_polarfill.nurbs.product.product`, and the collocation
changes of space of :mod:`.space`) then act on them exactly,
also on vectors whose fourth coordinate is zero or negative.
"""
import weakref

import numpy as np
from scipy.interpolate import BSpline

from ...nurbs import Curve
from ...nurbs.differential import cross as cross3  # also for center.py, cross.py, merge.py
from ...nurbs.knots import breaks_and_mults
from ...nurbs.lean import row_norms
from . import space as _space
from .spline4 import Spline, spline


def h4(curve):
    """The homogeneous curve ``C^w`` of a 3D Curve as a non-rational 4D Curve."""
    return Spline(curve.degree, curve.knots, curve.cpw)


def field4(curve):
    """The 4D field ``(A, 0)``, ``A`` the homogeneous numerator of a 3D Curve ``D``.

    ``A = w_D D`` is a positive multiple of ``D``, so at a point ``C^w`` the
    3-space ``span(C^w, C^w', (A, 0))`` is the tangent plane spanned by ``C'``
    and ``D``.
    """
    pts = np.concatenate([curve.cpw[:, :3], np.zeros((curve.n_ctrl, 1))], axis=1)
    return Spline(curve.degree, curve.knots, pts)


def hodograph(curve):
    """Derivative curve of a non-rational clamped Curve (NURBS Book eq. 3.4).

    Returns
    -------
    Curve
        Degree ``p - 1`` on ``U[1:-1]``, poles ``p (P_{i+1} - P_i) / (u_{i+p+1} - u_{i+1})``.
        A curve of degree 1 is first elevated to degree 2 (result degree 1).
    """
    if curve.degree == 1:
        curve = curve.elevate_degree(1)
    p, U, P = curve.degree, curve.knots, spline(curve).points
    den = U[p + 1:p + P.shape[0]] - U[1:P.shape[0]]
    pos = den > 0
    if pos.all():
        Q = p * (P[1:] - P[:-1]) / den[:, None]
    else:                       # zero spans (a knot of multiplicity p + 1): pole 0
        Q = np.zeros((P.shape[0] - 1, P.shape[1]))
        Q[pos] = p * (P[1:] - P[:-1])[pos] / den[pos, None]
    return Spline(p - 1, U[1:-1], Q)


#: Knots closer than this are one knot when looking for C0 knots.
C0_TOL = 1e-10


def c0_knots(curve, tol=C0_TOL):
    """Interior knot values where a curve is only C0 (multiplicity >= degree).

    Knots closer than ``tol`` are one knot; its value is the group's first knot
    itself (a rounded value would add a sliver span next to the real knot).
    """
    cached = getattr(curve, "_c0", None) if tol == C0_TOL else None
    if cached is not None:
        return cached
    out = _c0_knots(curve, tol)
    if tol == C0_TOL and isinstance(curve, Spline):
        curve._c0 = out                  # a Spline's knots are not changed: kept
    return out


def _c0_knots(curve, tol):
    """:func:`c0_knots` computed from the knots."""
    p, U = curve.degree, curve.knots
    inner = U[p + 1:-p - 1]
    if not inner.size:
        return np.array([])
    start = np.empty(inner.size, bool)
    start[0] = True
    np.greater(inner[1:] - inner[:-1], tol, out=start[1:])
    i = start.nonzero()[0]                     # group starts; sizes by slicing (no bincount)
    cnt = np.empty(i.size, int)
    cnt[:-1] = i[1:] - i[:-1]
    cnt[-1] = inner.size - i[-1]
    return inner[i][cnt >= p]


#: Order to which the corner term's factor vanishes at the C0 knot (2: the term has the
#: degree p + 1 of the other terms of :func:`compat.boundary_cross`, no degree growth).
CORNER_ORDER = 2


def corner_term(curve, deriv, lam0):
    """``lam0 (1 - t/k)^r C'(t)`` on [0, k], 0 beyond, as an exact spline (r = CORNER_ORDER).

    ``k`` is the first C0 knot of ``curve`` (degree p), where ``C'`` jumps; the
    factor vanishes there to order r, so the term is C^(r-1) at ``k``, more
    than the patch's C0 there (``k`` is a C0 knot of the edge).  With r = 2 the
    term has degree p + 1, the degree of ``mu F`` (an earlier r = p + 1 doubled
    the degree of the cross derivative and of the patch).  The term lies in the
    space of degree ``p - 1 + r`` on ``C'``'s breaks in (0, k) (multiplicity
    + r, as for a product with a degree-r polynomial), its poles from collocation
    there (:mod:`.space`, exact), continued by zero beyond ``k`` (multiplicity
    p at ``k``).

    Parameters
    ----------
    curve : Curve
        Clamped, non-rational, on [0, 1], with a C0 interior knot.
    deriv : Curve
        Its hodograph.
    lam0 : float

    Returns
    -------
    Curve
    """
    p, r = curve.degree, CORNER_ORDER
    k = float(c0_knots(curve)[0])
    D = p - 1 + r
    q, U = deriv.degree, deriv.knots
    tol = C0_TOL
    br, m = breaks_and_mults(U[q + 1:U.size - q - 1], tol)
    keep = br < k - tol
    mult = np.minimum(m[keep] + r, D)
    left = np.r_[np.zeros(D + 1), np.repeat(br[keep] / k, mult), np.ones(D + 1)]
    sp = _space.space_of(D, left)
    g = sp.greville
    vals = (lam0 * (1.0 - g) ** r)[:, None] * spline(deriv)(k * g)
    P = sp.solve(vals)
    P[-1] = 0.0                                   # the factor's zero at k, exactly
    knots = np.r_[left[:-(D + 1)] * k, np.full(p, k), np.ones(D + 1)]
    pts = np.concatenate([P, np.zeros((p, P.shape[1]))])
    return Spline(D, knots, pts)


#: Relative 4D residual of ``H'(k+) = a H'(k-) + b H(k)`` up to which a C0 knot of an edge
#: is a tangent (G1) join for :func:`tangent_field` (the residual, carried by a term
#: decaying over the next piece, tilts the tangent plane by about this many radians
#: times |H'| / |D|); above it the join is a crease and :func:`corner_term` is used.
G1_JOIN_RTOL = 1e-7


def _one_sided(curve, deriv, k, tol=C0_TOL):
    """``C'(k-)``, ``C'(k+)`` and ``C(k)`` at a C0 knot k, from the hodograph's poles.

    At a knot of multiplicity p (``u_{j+1} = ... = u_{j+p} = k``) the curve passes
    through ``P_j`` and its hodograph (NURBS Book eq. 3.4) has ``Q_{j-1} = C'(k-)``
    and ``Q_j = C'(k+)``.  None when the knot's copies are not exactly equal.
    """
    p, U = curve.degree, curve.knots
    j = int(np.searchsorted(U, k - tol, side="left")) - 1
    if not np.all(U[j + 1:j + p + 1] == U[j + 1]) or abs(U[j + 1] - k) > tol:
        return None
    Q = spline(deriv).points
    return Q[j - 1], Q[j], spline(curve).points[j]


def tangent_field(curve, deriv):
    """A continuous tangent field ``G`` of an edge with G1 C0 knots, or None at a crease.

    ``H'`` jumps at a C0 knot ``k_i`` of ``H`` (a side joined from edges).  Where
    the join is tangent in 3D, ``H'(k+) = a H'(k-) + b H(k)`` (4D, ``a > 0``), and

        G = a_i H' + b_i H + r_i (1 - s_i)   on [k_i, k_i+1],  s_i = (t - k_i) / (k_i+1 - k_i),

    with ``a_0 = 1, b_0 = r_0 = 0`` and ``(a_i, b_i)`` the least-squares fit of
    ``G(k_i-)`` by ``[H'(k_i+), H(k_i)]`` (residual ``r_i``), is continuous and, up to
    ``r_i``, tangent: ``to3(H, H) = 0``, so ``G`` has the 3D direction of ``C'``.
    It lies exactly in degree p on ``H'``'s knots with multiplicities + 1 (capped at
    p: C0 at the ``k_i``), so collocation there (:mod:`.space`) represents it exactly.
    ``lambda G`` replaces the confined ``lambda H'`` of :func:`corner_term`, whose
    factor falls to 0 within the first piece: next to a corner that is a fast turn of
    the cross derivative (a 0.008 first piece gave ``|D'(0)| = 310`` against
    ``|D| = 1.3`` and a micro-fold of the patch after the twist was imposed).

    Parameters
    ----------
    curve : Spline
        The edge ``H`` (4D, clamped on [0, 1]) with C0 knots.
    deriv : Spline
        Its hodograph.

    Returns
    -------
    Spline or None
        ``G`` (4D); None when a join is not tangent (``a <= 0`` or relative
        residual above :data:`G1_JOIN_RTOL`).
    ndarray (2,)
        ``(a, b)`` of the last piece: ``G(1) = a H'(1) + b H(1)``.
    """
    ks = c0_knots(curve)
    coef, g = [(1.0, 0.0, np.zeros(4))], None
    for k in ks:
        ends = _one_sided(curve, deriv, k)
        if ends is None:
            return None, None
        left, right, point = ends
        a0, b0, _ = coef[-1]
        g = a0 * left + b0 * point
        M = np.stack([right, point], axis=1)
        (a, b), *_ = np.linalg.lstsq(M, g, rcond=None)
        r = g - M @ np.array([a, b])
        if not a > 0.0 or np.linalg.norm(r) > G1_JOIN_RTOL * np.linalg.norm(g):
            return None, None
        coef.append((float(a), float(b), r))
    sp = _space.merged_space([deriv], extra=1)
    t = sp.greville
    bounds = np.r_[0.0, ks, 1.0]
    idx = np.clip(np.searchsorted(ks, t, side="right"), 0, ks.size)
    a, b = (np.array([c[i] for c in coef]) for i in (0, 1))
    r = np.array([c[2] for c in coef])
    s = (t - bounds[idx]) / (bounds[idx + 1] - bounds[idx])
    vals = (a[idx, None] * spline(deriv)(t) + b[idx, None] * spline(curve)(t)
            + (1.0 - s)[:, None] * r[idx])
    return sp.curve(vals), np.array([a[-1], b[-1]])


def linear(f0, f1):
    """Scalar degree-1 Bézier ``(1 - t) f0 + t f1`` on [0, 1]."""
    return Spline(1, np.array([0.0, 0.0, 1.0, 1.0]), np.array([[f0], [f1]], dtype=float))


def bezier(points):
    """Bézier curve on [0, 1] with the given (k + 1, d) poles."""
    pts = np.asarray(points, dtype=float)
    k = pts.shape[0] - 1
    knots = np.zeros(2 * k + 2)
    knots[k + 1:] = 1.0
    return Spline(k, knots, pts)


def compatible(curves):
    """The curves in their smallest common space (:func:`space.compatible`)."""
    return _space.compatible(curves)[1]


def combine(terms):
    """Exact sum of ``coef_i(t) * curve_i(t)`` (:func:`space.combine`).

    Parameters
    ----------
    terms : list of (tuple (f0, f1) or None, Curve)
        Linear scalar factor (None = 1) and a 4D non-rational curve on [0, 1].

    Returns
    -------
    Curve
    """
    return _space.combine(terms)


_SPLINES = weakref.WeakKeyDictionary()


def _spline(curve):
    """scipy's compiled de Boor (``BSpline``) of a non-rational curve, built once per curve."""
    s = _SPLINES.get(curve)
    if s is None:
        s = _SPLINES[curve] = BSpline.construct_fast(      # a checked Curve: no re-checks
            curve.knots, np.ascontiguousarray(curve.cpw[:, :-1]), curve.degree)
    return s


def at(curve, t, n=0):
    """Values and derivatives of a 4D non-rational curve at scalar ``t``: shape (n + 1, 4).

    Orders above the degree are zero (scipy must not be asked for them).  On a
    :class:`Spline` the result is kept (the same ends are asked for many times).
    """
    if curve.rational:
        return curve.evaluate(np.array([float(t)]), n)[0]
    t = float(t)
    if isinstance(curve, Spline):
        return curve.at(t, n)
    s = _spline(curve)
    out = np.zeros((n + 1, curve.dim))
    for k in range(min(n, curve.degree) + 1):
        out[k] = s(t, nu=k)
    return out


def to3(point4, vec4):
    """3D vectors of 4D vectors at 4D points: ``(y - eta x) / w``.

    Parameters
    ----------
    point4, vec4 : ndarray, shape (..., 4)

    Returns
    -------
    ndarray, shape (..., 3)
        The derivative of the projection ``x = X / w`` along ``vec4``.
    """
    w = point4[..., 3:]
    x = point4[..., :3] / w
    return (vec4[..., :3] - vec4[..., 3:] * x) / w


def plane_normals(edge, cross, t):
    """Unit normals ``C' x X`` (3D) of an edge and a cross-derivative field.

    Parameters
    ----------
    edge, cross : Curve (4D, non-rational)
    t : ndarray, shape (m,)

    Returns
    -------
    ndarray, shape (m, 3)
    """
    e = edge.evaluate(t, 1)
    x = cross(t)
    n = cross3(to3(e[:, 0], e[:, 1]), to3(e[:, 0], x))
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def angle_deg(a, b):
    """Angles in degrees between rows of two vector arrays, shape (m,) (atan2: accurate near 0)."""
    c = cross3(a, b)          # np.linalg.norm / np.sum's own reductions, without dispatch
    return np.degrees(np.arctan2(row_norms(c),
                                 np.add.reduce(a * b, axis=-1)))
