"""Boundary (Yang 2006 §7.1) and twist (§7.2) compatibility in 4D.

Boundary compatibility.  Along a half ``H`` (corner at t = 0, midpoint at
t = 1) with field ``F = (A, 0)`` the patch's cross derivative must equal the
neighbouring edges' homogeneous derivatives at both ends.  Yang scales ``D``
by a linear ``f(t)`` (magnitudes); in 4D the end vectors also differ from
``F`` by multiples of ``H'`` and ``H`` (tangential part and weight), so

    D~(t) = mu(t) F(t) + lambda(t) H'(t) + nu(t) H(t)  [+ R_0 (1 - t) + R_1 t],

``mu, lambda, nu`` linear and fitted exactly at the ends.  The first three
terms keep the neighbour's tangent plane for every t (``mu > 0`` required);
At a flat corner (180 degrees, from splitting a 1- or 2-sided hole) ``mu_0 = 0``:
the patch corner is a singular point, the tangent planes are kept for t > 0.
``R_0, R_1`` are the residuals of the fits, non-zero only where the two
neighbours' tangent planes disagree at a corner (reported, unavoidable).

Twist compatibility.  At each patch corner the two cross derivatives' end
derivatives are averaged (step 1; weighted, see :func:`average_twist`); each cross derivative ``X`` of degree p on
``U`` gets ``V_1 = V_0 + (u_{p+1} - u_0) / p T`` (and mirrored at t = 1), so
``X'(0) = T`` (eq. 13).  The 3D angle between the tangent planes built with
the new and the exact field is measured along the changed spans; while it
exceeds the budget a knot is inserted at ``u_0 + Delta`` with
``Delta = Delta_old * min(1/2, 0.9 budget / angle)`` (the linear model behind
Yang's ``Delta u_s``, Box I, whose printed form is garbled), then ``V_1`` is
set again.
"""
import numpy as np
from scipy.interpolate import BSpline

from ...errors import FillError
from ...nurbs import Curve
from .splines import (angle_deg, at, bezier, c0_knots, combine, corner_term, hodograph,
                      to3)

#: Knot insertions allowed per curve end before giving up.
MAX_TWIST_KNOTS = 40
#: |mu_0| below this (relative) means a flat (180 degree) corner.
FLAT_RTOL = 1e-5
#: Squared twist size under which a twist counts as zero (weights of the average).
TINY = 1e-300
#: Samples per changed interval for the angular deviation.
TWIST_SAMPLES = 49


def _fit(basis, target):
    M = np.stack(basis, axis=1)
    c, *_ = np.linalg.lstsq(M, target, rcond=None)
    return c, target - M @ c


def boundary_cross(half, start, end, name="corner"):
    """Cross derivative along a half, boundary compatible at both ends (§7.1).

    Parameters
    ----------
    half : Half
    start, end : ndarray (4,)
        Homogeneous vectors required at t = 0 (corner) and t = 1 (midpoint).
    name : str
        For messages.

    Returns
    -------
    Curve
        4D cross derivative ``D~``.
    float
        Relative residual at the corner (0 when the tangent planes agree).
    """
    H, F = half.edge, half.field
    dH = hodograph(H)
    b0 = [at(F, 0.0)[0], at(dH, 0.0)[0], at(H, 0.0)[0]]
    b1 = [at(F, 1.0)[0], at(dH, 1.0)[0], at(H, 1.0)[0]]
    c0, r0 = _fit(b0, start)
    c1, r1 = _fit(b1, end)
    flat = FLAT_RTOL * np.linalg.norm(start) / np.linalg.norm(b0[0])
    if -flat < c0[0] <= flat:
        c0[0] = 0.0                  # flat corner (a split 1- or 2-sided hole): singular
    if c0[0] < 0.0 or c1[0] <= 0.0:
        raise FillError(f"{name}: the sides meet at a reflex (> 180 degree) or inverted"
                        " angle, which a Coons patch cannot fill; split the side there"
                        " or fill with method='polar'")
    if c0_knots(H).size:         # H' jumps at a C0 knot: confine the tangential term
        terms = [((c0[0], c1[0]), F), (None, corner_term(H, dH, c0[1])),
                 ((c0[2], c1[2]), H)]
        r1 = r1 + c1[1] * b1[1]
    else:
        terms = [((c0[0], c1[0]), F), ((c0[1], c1[1]), dH), ((c0[2], c1[2]), H)]
    if np.linalg.norm(r0) + np.linalg.norm(r1) > 0.0:
        terms.append((None, bezier([r0, r1])))
    return combine(terms), float(np.linalg.norm(r0) / np.linalg.norm(start))


def average_twist(x, y):
    """Averaged homogeneous twist of two end derivatives (§7.2 step 1), shape (4,).

    Weighted by ``1 / |x|^2`` and ``1 / |y|^2``: Yang's plain mean when the
    two have equal size.  A field whose own end derivative is large varies fast
    there anyway, so pinning it to another twist over a short span changes it
    little; the smooth field is kept nearly as it is.  (With the plain mean a
    fitted jet whose cross derivative turns fast at a corner, |x| ~ 60 |y| on a
    random B-spline sheet, forced that fast turn onto the other field and
    folded the patch next to the corner.)
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    wx, wy = 1.0 / max(float(x @ x), TINY), 1.0 / max(float(y @ y), TINY)
    return (wx * x + wy * y) / (wx + wy)


def _cross(a, b):
    """Row-wise cross products of (m, 3) arrays (cheaper than np.cross for small m)."""
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
                     a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


class _Planes:
    """Unit 3D normals ``C' x X`` along one edge for varying cross fields X."""

    def __init__(self, edge, ref):
        self.edge = BSpline(edge.knots, edge.points, edge.degree)
        self.ref = BSpline(ref.knots, ref.points, ref.degree)

    def _unit(self, e0, e1, x):
        n = _cross(to3(e0, e1), to3(e0, x))
        return n / np.sqrt(np.sum(n * n, axis=1))[:, None]

    def deviation(self, p, U, P, t):
        """Largest angle (degrees) between the planes of the field ``(p, U, P)`` and ``ref``."""
        e0, e1 = self.edge(t), self.edge(t, nu=1)
        a = self._unit(e0, e1, self.ref(t))
        b = self._unit(e0, e1, BSpline(U, P, p)(t))
        return float(np.degrees(np.arctan2(np.sqrt(np.sum(_cross(a, b) ** 2, axis=1)),
                                           np.sum(a * b, axis=1))).max())


def _insert(p, U, P, u):
    """One knot ``u`` inserted into an open B-spline (Boehm; NURBS Book A5.1, r = 1)."""
    k = int(np.searchsorted(U, u, side="right")) - 1
    i = np.arange(k - p + 1, k + 1)
    a = ((u - U[i]) / (U[i + p] - U[i]))[:, None]
    Q = np.concatenate([P[:k - p + 1], a * P[i] + (1.0 - a) * P[i - 1], P[k:]])
    return np.insert(U, k + 1, u), Q


def _impose_start(edge, ref, X, T, budget):
    inserted = []
    p, U, P = X.degree, X.knots, X.points
    planes = _Planes(edge, ref)
    for _ in range(MAX_TWIST_KNOTS + 1):
        delta = U[p + 1] - U[0]
        Q = P.copy()
        Q[1] = Q[0] + delta / p * T
        t = np.linspace(0.0, U[p + 2], TWIST_SAMPLES)[1:]
        angle = planes.deviation(p, U, Q, t)
        if angle <= budget:
            return Curve(p, U, Q), inserted, angle
        if len(inserted) == MAX_TWIST_KNOTS:
            break
        d = delta * min(0.5, 0.9 * budget / angle)
        U, P = _insert(p, U, P, U[0] + d)
        inserted.append(d)
    raise FillError(f"twist compatibility: {MAX_TWIST_KNOTS} knots did not bring the"
                    f" angular deviation under {budget:.3g} deg; raise angular_tolerance")


def impose_twists(edge, X, t0, t1, budget):
    """Cross derivative with end derivatives ``t0``, ``t1`` within an angle budget (§7.2).

    Parameters
    ----------
    edge : Curve
        4D edge curve the field is attached to.
    X : Curve
        4D cross derivative (in the edge's exact tangent planes).
    t0, t1 : ndarray (4,)
        Averaged twists wanted at t = 0 and t = 1.
    budget : float
        Largest 3D angle (degrees) between the new and the exact tangent planes.

    Returns
    -------
    Curve
    dict
        ``knots`` inserted (distances from the ends), ``angle`` reached per end.
    """
    if X.n_ctrl < 4:
        X = X.insert_knot(0.5)
    new, k0, a0 = _impose_start(edge, X, X, t0, budget)
    rev, k1, a1 = _impose_start(edge.reverse(), X.reverse(), new.reverse(), -t1, budget)
    return rev.reverse(), {"knots": k0 + k1, "angle": (a0, a1)}
