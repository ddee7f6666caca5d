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
from .spline4 import Spline, insert, spline
from .splines import at, bezier, c0_knots, combine, corner_term, hodograph

#: Knot insertions allowed per curve end before giving up.
MAX_TWIST_KNOTS = 40
#: |mu_0| below this (relative) means a flat (180 degree) corner.
FLAT_RTOL = 1e-5
#: Squared twist size under which a twist counts as zero (weights of the average).
TINY = 1e-300
#: Samples per changed interval for the angular deviation.
TWIST_SAMPLES = 49
_GRID = np.linspace(0.0, 1.0, TWIST_SAMPLES)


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


class _Planes:
    """Angles between the 3D tangent planes ``span(C', X)`` along one edge for varying X."""

    def __init__(self, edge):
        self.edge = spline(edge).spline()

    def deviation(self, p, U, PR, t):
        """Largest angle (degrees) between the planes of a field and of the exact one.

        ``PR`` (n, 8): the new field's poles and, beside them, the exact field
        refined onto the same knots ``U`` (one scipy evaluation for both).
        With ``T = C'``, ``A`` (exact) and ``B`` (new) in 3D (:func:`to3`),
        the normals ``T x A`` and ``T x B`` satisfy
        ``(T x A) x (T x B) = det(T, A, B) T`` and
        ``(T x A) . (T x B) = |T|^2 A.B - (T.A)(T.B)`` (Lagrange), so the angle
        is ``atan2(|T| |det|, |T|^2 A.B - (T.A)(T.B))`` without normalising.
        """
        e0, e1 = self.edge(t), self.edge(t, nu=1)                            # (m, 4)
        f = BSpline.construct_fast(U, PR, p)(t)                              # (m, 8)
        x = e0[:, :3] / e0[:, 3:]
        # to3 up to the common positive factor 1 / w (which leaves the angle alone)
        T, B, A = ((v[:, :3] - v[:, 3:] * x).T for v in (e1, f[:, :4], f[:, 4:]))
        det = ((T[1] * A[2] - T[2] * A[1]) * B[0] + (T[2] * A[0] - T[0] * A[2]) * B[1]
               + (T[0] * A[1] - T[1] * A[0]) * B[2])
        tt, ta, tb, ab = (np.einsum("km,km->m", *uv) for uv in ((T, T), (T, A), (T, B), (A, B)))
        return float(np.degrees(np.arctan2(np.sqrt(tt) * np.abs(det), tt * ab - ta * tb)).max())


def _impose_end(planes, p, U, PR, T, budget, end):
    """Set the pole next to one end so that ``X'(end) = T``; insert knots within budget.

    ``end`` 0 (t = 0, eq. 13: ``V_1 = V_0 + (u_{p+1} - u_0) / p T``) or 1
    (mirrored: ``V_{n-2} = V_{n-1} - (u_n+p - u_{n-1}) / p T``); the knot
    ``u_0 + Delta`` (or ``u_end - Delta``) is inserted while the angle exceeds
    the budget.  ``PR`` (n, 8) holds the field (first 4 columns) and the exact
    field on the same knots (last 4; both get every insertion).
    Returns (U, PR, inserted distances, angle).
    """
    inserted = []
    for _ in range(MAX_TWIST_KNOTS + 1):
        Q = PR.copy()
        if end == 0:
            delta = U[p + 1] - U[0]
            Q[1, :4] = Q[0, :4] + delta / p * T
            t = U[0] + (U[p + 2] - U[0]) * _GRID[1:]
        else:
            delta = U[-1] - U[-p - 2]
            Q[-2, :4] = Q[-1, :4] - delta / p * T
            t = U[-1] - (U[-1] - U[-p - 3]) * _GRID[1:]
        angle = planes.deviation(p, U, Q, t)
        if angle <= budget:
            return U, Q, inserted, angle
        if len(inserted) == MAX_TWIST_KNOTS:
            break
        d = delta * min(0.5, 0.9 * budget / angle)
        U, PR = insert(p, U, PR, U[0] + d if end == 0 else U[-1] - d)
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
    X = spline(X)
    p, U, P = X.degree, X.knots, X.points
    if X.n_ctrl < 4:
        U, P = insert(p, U, P, 0.5 * (U[0] + U[-1]))
    planes = _Planes(edge)
    PR = np.concatenate([P, P], axis=1)
    U, PR, k0, a0 = _impose_end(planes, p, U, PR, t0, budget, 0)
    U, PR, k1, a1 = _impose_end(planes, p, U, PR, t1, budget, 1)
    return Spline(p, U, PR[:, :4]), {"knots": k0 + k1, "angle": (a0, a1)}
