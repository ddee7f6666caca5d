"""Conversion between periodic curves and clamped closed open curves.

``to_open`` clamps the unwrapped form of a periodic curve at both ends of its
domain (knot insertion, NURBS Book A5.1).  ``to_periodic`` is the inverse:
exact knot removal at the seam.  Instead of the sequential removal loop of
NURBS Book A5.8 it solves the same relation in one step: the clamped form of
a periodic curve is linear in its periodic poles, ``Q = M X`` with ``M`` the
knot-insertion matrix (``to_open`` applied to identity poles); the periodic
poles are the least-squares solution ``X`` and the removal is exact when the
residual ``|M X - Q|`` vanishes (to ``POINT_TOL`` relative to the poles),
which is A5.8's removability test for all seam knots at once.
"""
import numpy as np

from ..errors import KernelError
from .knots import (_clamp_open, _periodic_insert, _periodic_knots, _tol, clamp,
                    period_multiplicity)
from .tolerances import POINT_TOL


def to_open(curve):
    """Clamped open curve on the same domain with the same geometry.

    Parameters
    ----------
    curve : Curve
        Periodic (an open curve is returned in clamped form).

    Returns
    -------
    Curve
        Knots with end multiplicity p + 1, ``n_ctrl + p + 1 - s`` poles for a
        periodic curve whose seam knot has multiplicity ``s``.
    """
    return clamp(curve)


def canonical(curve):
    """Periodic curve stored with ``K[p]`` the first knot of the seam's run."""
    if not curve.periodic:
        return curve.copy()
    U, P = _periodic_insert(curve.knots, curve.cpw, curve.degree, [])
    from .curve import Curve
    return Curve.from_homogeneous(curve.degree, U, P, curve.rational, True)


def seam_continuity(curve):
    """Continuity order ``p - s`` at the seam of a periodic curve (s: multiplicity)."""
    return curve.degree - period_multiplicity(curve, curve.domain[0])


def _periodic_matrix(one_period, p, period):
    """Periodic knots and the matrix M with clamped poles = M @ periodic poles.

    Returns
    -------
    K : ndarray, shape (m + 2p + 1,)
    U : ndarray, shape (N + p + 1,)
        Knots of the clamped form.
    M : ndarray, shape (N, m)
    """
    m = len(one_period)
    K = _periodic_knots(one_period, p, period)
    eye = np.eye(m)[np.arange(m + p) % m]
    U, M = _clamp_open(K, eye, p)
    return K, U, M


def _try_seam(U, Q, p, k, scale):
    """Periodic (knots, poles) joining C^k at the seam, or None if not exact."""
    a, b = U[p], U[-p - 1]
    one = np.concatenate([np.full(p - k, a), U[p + 1:-p - 1]])
    if one.size < p:
        return None
    K, Uo, M = _periodic_matrix(one, p, b - a)
    if Uo.size != U.size or np.max(np.abs(Uo - U)) > _tol(U):
        return None
    X = np.linalg.lstsq(M, Q, rcond=None)[0]
    if np.max(np.abs(M @ X - Q)) > POINT_TOL * scale:
        return None
    return K, X


def to_periodic(curve, continuity=None):
    """Periodic form of a closed curve whose ends join with C^k.

    Parameters
    ----------
    curve : Curve
        Open curve with ``C(a) = C(b)`` (a periodic curve is returned as is).
    continuity : int, optional
        ``k`` in ``0 .. p - 1``: the seam knot gets multiplicity ``p - k``.
        Default: the highest ``k`` for which the homogeneous curve's ends
        join with C^k to ``POINT_TOL``.

    Returns
    -------
    Curve
        Periodic, same degree, domain and geometry.

    Raises
    ------
    KernelError
        If the ends do not meet, or do not join with the requested C^k.
    """
    if curve.periodic:
        return curve.copy()
    p = curve.degree
    if continuity is not None and (int(continuity) != continuity
                                   or not 0 <= continuity <= p - 1):
        raise KernelError(f"to_periodic: continuity must be an integer in 0 .. {p - 1}"
                          f" for degree {p}, got {continuity!r}")
    op = clamp(curve)
    scale = max(1.0, float(np.max(np.abs(op.cpw))))
    orders = range(p - 1, -1, -1) if continuity is None else [int(continuity)]
    for k in orders:
        found = _try_seam(op.knots, op.cpw, p, k, scale)
        if found is not None:
            from .curve import Curve
            return Curve.from_homogeneous(p, found[0], found[1], curve.rational, True)
    gap = float(np.linalg.norm(curve(curve.domain[0])[0] - curve(curve.domain[1])[0]))
    want = f"C^{continuity}" if continuity is not None else "C^0"
    raise KernelError(
        f"to_periodic: the curve's ends (gap {gap:.3g}) do not join with {want}"
        " (or it has too few control points for that seam); close the curve,"
        " lower the continuity, or refine it first")
