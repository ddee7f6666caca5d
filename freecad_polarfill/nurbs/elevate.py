"""Exact degree elevation of NURBS curves.

The three steps of NURBS Book A5.9 (DegreeElevateCurve), each done in one
vectorised piece on homogeneous poles:

1. Bézier decomposition: knot insertion (A5.1) until every interior break has
   multiplicity p + 1, so that segment ``s`` owns poles ``s(p+1) .. s(p+1)+p``.
2. Bézier degree elevation of every segment by the matrix of NURBS Book
   eq. (5.36): ``Q_i = sum_j C(p, j) C(t, i - j) / C(p + t, i) P_j``.
3. Knot removal back to multiplicity ``s_i + t`` at every break: the
   elevated curve lies in the target space, so its poles ``X`` solve
   ``M X = Q`` exactly, ``M`` being the knot-insertion matrix from the
   target knots to the Bézier knots (A5.1 applied to identity poles).

A periodic curve is elevated through its clamped form (``periodic.to_open``)
and converted back with the seam continuity it had (``to_periodic``).
"""
import numpy as np
from scipy.special import comb

from ..errors import KernelError
from .knots import _clamp_open, _refine_open, _tol, breaks_and_mults


def bezier_elevation_matrix(p, t):
    """Matrix E with elevated Bézier poles ``Q = E @ P`` (NURBS Book eq. 5.36).

    Returns
    -------
    ndarray, shape (p + t + 1, p + 1)
    """
    i = np.arange(p + t + 1)[:, None]
    j = np.arange(p + 1)[None, :]
    e = comb(p, j) * comb(t, i - j) / comb(p + t, i)
    return np.where((i - j >= 0) & (i - j <= t), e, 0.0)


def _elevate_open(U, P, p, t):
    """Elevate a clamped open B-spline by ``t``.

    Parameters
    ----------
    U : ndarray, shape (N + p + 1,), clamped
    P : ndarray, shape (N, D)

    Returns
    -------
    Uh : ndarray, shape (Nh + p + t + 1,)
    Ph : ndarray, shape (Nh, D)
    """
    br, mu = breaks_and_mults(U, _tol(U))
    inner, imu = br[1:-1], mu[1:-1]
    Ub, Pb = _refine_open(U, P, p, np.repeat(inner, p + 1 - imu))
    segs = Pb.reshape(len(br) - 1, p + 1, P.shape[1])
    Q = np.einsum("ij,sjd->sid", bezier_elevation_matrix(p, t), segs)
    Q = Q.reshape(-1, P.shape[1])
    ph = p + t
    Uh = np.concatenate([np.full(ph + 1, br[0]), np.repeat(inner, imu + t),
                         np.full(ph + 1, br[-1])])
    n = Uh.size - ph - 1
    _, M = _refine_open(Uh, np.eye(n), ph, np.repeat(inner, ph + 1 - imu - t))
    return Uh, np.linalg.lstsq(M, Q, rcond=None)[0]


def elevate_degree(curve, times=1):
    """The same curve with degree ``p + times`` (exact, NURBS Book A5.9).

    Every interior knot multiplicity grows by ``times``; an open curve comes
    back clamped, a periodic one periodic with the same seam continuity.

    Parameters
    ----------
    curve : Curve
    times : int >= 0

    Returns
    -------
    Curve
    """
    if int(times) != times or times < 0:
        raise KernelError(f"elevate_degree: times must be an integer >= 0, got {times!r}")
    times = int(times)
    if times == 0:
        return curve.copy()
    from .curve import Curve
    p = curve.degree
    U, P = _clamp_open(curve.knots, curve.unwrapped_cpw(), p)
    Uh, Ph = _elevate_open(U, P, p, times)
    out = Curve.from_homogeneous(p + times, Uh, Ph, curve.rational, False)
    if not curve.periodic:
        return out
    from .periodic import seam_continuity, to_periodic
    return to_periodic(out, continuity=seam_continuity(curve))
