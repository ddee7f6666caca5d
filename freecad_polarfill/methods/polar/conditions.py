"""Conditions of G1 and G2 continuity at the pole (Shi 2013 §4).

Condition 1: G1 iff the pole and the first ring are coplanar.
Condition 2: G2 iff, with ``D_v = alpha X + beta Y``, there are scalars
L, M, R with ``D_vv . N = alpha^2 L + 2 alpha beta M + beta^2 R`` (eq. 5/8).
Eq. (9) checks (8) on the control points of a common spline space; here the
same finite check is made on ``2 (p_u + 1)`` points per knot span, which is
equivalent (a spline of that space vanishing at those points vanishes
identically) and also covers rational surfaces.
"""
import numpy as np

from ...errors import PolarFillError
from . import space
from .construct import inv

#: Relative residuals under which Conditions 1 and 2 count as met.
G1_RTOL = 1e-10
G2_RTOL = 1e-9


def to_pole_v0(surface):
    """The surface re-oriented so that its pole is the row v = 0, u periodic or closed.

    Returns
    -------
    (Surface, str) : the re-oriented surface and where the pole was
    ("v0", "v1", "u0" or "u1").
    """
    pts = surface.points
    scale = max(np.ptp(pts.reshape(-1, 3), axis=0).max(), np.finfo(float).tiny)  # relative: any scale
    for where in ("v0", "v1", "u0", "u1"):
        s = surface
        if where[0] == "u":
            s = s.swap_uv()
        if where[1] == "1":
            s = s.reverse("v")
        ring = s.points[:, 0]
        if np.ptp(ring, axis=0).max() <= 1e-12 * scale:
            return s, where
    raise PolarFillError("the surface has no pole: no boundary row of control points"
                         " collapses to one point; give a polar surface")


def from_pole_v0(surface, where):
    """Inverse of :func:`to_pole_v0`."""
    s = surface
    if where[1] == "1":
        s = s.reverse("v")
    if where[0] == "u":
        s = s.swap_uv()
    return s


def u_samples(surface):
    """Parameters in u: 2 (p_u + 1) Gauss points per non-empty knot span."""
    return space.sample_params(surface.knots_u, surface.degree_u, 2 * surface.degree_u + 2)


def pole_normal(P0, ring1):
    """Unit normal of the least-squares plane through the pole and the first ring.

    Returns
    -------
    N : ndarray (3,), residual : float (max distance of ring 1 from the plane,
    relative to its radius)
    """
    d = ring1 - P0
    _, _, vt = np.linalg.svd(d, full_matrices=False)
    N = vt[-1]
    if (np.cross(d, np.roll(d, -1, axis=0)) @ N).sum() < 0:     # orient like S_u x S_v
        N = -N
    rad = np.linalg.norm(d, axis=1).max()
    if rad == 0:
        raise PolarFillError("the first ring coincides with the pole (D_v = 0);"
                             " the pole is degenerate")
    return N, float(np.abs(d @ N).max() / rad)


#: Largest 1-norm condition of the 3 x 3 normal matrix of :func:`fit_lmr` (~ cond(A)^2)
#: for which its corrected semi-normal equations are kept (else the pseudo-inverse).
LMR_COND = 1e8


def fit_lmr(alpha, beta, dvvn):
    """Least-squares L, M, R of eq. (8) (Moore-Penrose), and the residual.

    ``A = [alpha^2, 2 alpha beta, beta^2]`` (k, 3): the corrected semi-normal
    equations (Bjorck, *Numerical Methods for Least Squares Problems*, 2.5.4: the
    3 x 3 ``A^T A`` inverted, one refinement step on the residual), which give the
    least-squares solution to the accuracy of an orthogonal factorization while
    ``cond(A)^2 eps << 1`` -- the radial directions of a polar cap turn once round
    the pole, so cond(A) is a few units (bench holes: L, M, R within 1e-15 of the
    pseudo-inverse's) -- at a fifth of the pseudo-inverse's cost on the thousands of
    points of :func:`pole_ring.second_ring_moves`.  The pseudo-inverse
    (``numpy.linalg.pinv``) where ``A^T A`` is singular or its 1-norm condition
    exceeds ``LMR_COND``.

    Parameters
    ----------
    alpha, beta, dvvn : ndarray, shape (k,)

    Returns
    -------
    (L, M, R), residual ndarray (k,)
    """
    A = np.empty((len(alpha), 3))
    A[:, 0], A[:, 1], A[:, 2] = alpha ** 2, 2 * alpha * beta, beta ** 2
    G = A.T @ A
    try:
        Gi = inv(G)
    except np.linalg.LinAlgError:
        Gi = None
    if Gi is None or not np.isfinite(Gi).all() \
            or np.abs(G).sum(axis=0).max() * np.abs(Gi).sum(axis=0).max() > LMR_COND:
        lmr = np.linalg.pinv(A) @ dvvn
        return tuple(float(x) for x in lmr), dvvn - A @ lmr
    lmr = Gi @ (A.T @ dvvn)
    lmr = lmr + Gi @ (A.T @ (dvvn - A @ lmr))        # one refinement step
    return tuple(float(x) for x in lmr), dvvn - A @ lmr


def pole_conditions(surface, normal=None):
    """Decide Conditions 1 and 2 at the pole of a polar surface.

    Parameters
    ----------
    surface : Surface
        Polar (one boundary row of poles collapsed), any side.
    normal : array_like, shape (3,), optional
        Use this pole normal instead of the fitted one.

    Returns
    -------
    dict
        ``g1``, ``g2`` (bool), ``g1_residual`` (ring-1 distance from the tangent
        plane / ring radius), ``g2_residual`` (max |eq. 8 residual| / |D_v|^2,
        curvature units), ``g2_rel`` (relative to the curvature scale),
        ``normal``, ``frame`` (X, Y), ``L``, ``M``, ``R``, ``principal``
        (k1, k2), ``pole``, ``where``.
    """
    s, where = to_pole_v0(surface)
    P0 = s.points[0, 0]
    N, g1_res = pole_normal(P0, s.points[:, 1])
    if normal is not None:
        N = np.asarray(normal, float) / np.linalg.norm(normal)
        d = s.points[:, 1] - P0
        g1_res = float(np.abs(d @ N).max() / np.linalg.norm(d, axis=1).max())
    u = u_samples(s)
    ders = s.derivatives(u, np.zeros_like(u), 2)
    dv, dvv = ders[:, 0, 1], ders[:, 0, 2]
    X = dv[np.argmax(np.linalg.norm(dv, axis=1))]
    X = X - (X @ N) * N
    X /= np.linalg.norm(X)
    Y = np.cross(N, X)
    a, b = dv @ X, dv @ Y
    (L, M, R), res = fit_lmr(a, b, dvv @ N)
    k2 = (a ** 2 + b ** 2)
    g2_res = float(np.abs(res / k2).max())
    princ = np.linalg.eigvalsh([[L, M], [M, R]])[::-1]
    size = np.ptp(s.points.reshape(-1, 3), axis=0).max()
    scale = max(np.abs(princ).max(), 1.0 / max(size, 1e-300))
    return {"g1": g1_res <= G1_RTOL, "g2": g1_res <= G1_RTOL and g2_res <= G2_RTOL * scale,
            "g1_residual": g1_res, "g2_residual": g2_res, "g2_rel": g2_res / scale,
            "normal": N, "frame": (X, Y), "L": L, "M": M, "R": R,
            "principal": tuple(float(k) for k in princ), "pole": P0, "where": where}
