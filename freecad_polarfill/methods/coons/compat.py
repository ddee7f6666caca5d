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
derivatives are averaged (step 1); each cross derivative ``X`` of degree p on
``U`` gets ``V_1 = V_0 + (u_{p+1} - u_0) / p T`` (and mirrored at t = 1), so
``X'(0) = T`` (eq. 13).  The 3D angle between the tangent planes built with
the new and the exact field is measured along the changed spans; while it
exceeds the budget a knot is inserted at ``u_0 + Delta`` with
``Delta = Delta_old * min(1/2, 0.9 budget / angle)`` (the linear model behind
Yang's ``Delta u_s``, Box I, whose printed form is garbled), then ``V_1`` is
set again.
"""
import numpy as np

from ...errors import FillError
from .splines import (angle_deg, at, bezier, c0_knots, combine, corner_term, hodograph,
                      plane_normals)

#: Knot insertions allowed per curve end before giving up.
MAX_TWIST_KNOTS = 40
#: |mu_0| below this (relative) means a flat (180 degree) corner.
FLAT_RTOL = 1e-5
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
    """Averaged homogeneous twist of two end derivatives (§7.2 step 1)."""
    return 0.5 * (np.asarray(x) + np.asarray(y))


def _deviation(edge, ref, cur, t):
    return float(angle_deg(plane_normals(edge, ref, t), plane_normals(edge, cur, t)).max())


def _impose_start(edge, ref, X, T, budget):
    inserted = []
    p = X.degree
    for _ in range(MAX_TWIST_KNOTS + 1):
        U = X.knots
        delta = U[p + 1] - U[0]
        P = X.points.copy()
        P[1] = P[0] + delta / p * T
        new = X.with_cpw(np.concatenate([P, np.ones((P.shape[0], 1))], axis=1))
        t = np.linspace(0.0, U[p + 2], TWIST_SAMPLES)[1:]
        angle = _deviation(edge, ref, new, t)
        if angle <= budget:
            return new, inserted, angle
        if len(inserted) == MAX_TWIST_KNOTS:
            break
        d = delta * min(0.5, 0.9 * budget / angle)
        X = X.insert_knot(U[0] + d)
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
