"""Differential geometry on derivative arrays: normals, curvatures, angles, G2.

The pointwise formulas of DESIGN.md "Quality metrics", vectorised over samples.
Normal curvature in a tangent direction ``a = a1 S_u + a2 S_v`` is
``II(a, a) / I(a, a)`` (do Carmo §3-2; the fundamental forms E, F, G and
L, M, N from the partials).  No FreeCAD here.
"""
import numpy as np

from .nurbs import differential
from .nurbs.tolerances import SINGULAR_RTOL


def partials(ders):
    """S_u, S_v, S_uu, S_uv, S_vv, each (m, 3), from an (m, 3, 3, 3) derivative array."""
    return ders[:, 1, 0], ders[:, 0, 1], ders[:, 2, 0], ders[:, 1, 1], ders[:, 0, 2]


def rowdot(a, b):
    """Row-wise dot product of (m, d) arrays, shape (m,)."""
    return np.einsum("ij,ij->i", a, b)


def net_points(surface):
    """Cartesian control points (..., d) of a kernel surface or curve (``cpw`` divided out)."""
    cpw = np.asarray(surface.cpw, float)
    return cpw[..., :-1] / cpw[..., -1:]


def net_size(surface):
    """Bounding-box diagonal of the control net (the analysis' length scale)."""
    pts = net_points(surface)
    pts = pts.reshape(-1, pts.shape[-1])
    return float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))


def unit_normal(ders):
    """Unit normal ``S_u x S_v / |.|``, shape (m, 3); NaN at singular points."""
    su, sv = ders[:, 1, 0], ders[:, 0, 1]
    n = np.cross(su, sv)
    ln = np.linalg.norm(n, axis=1)
    scale = np.linalg.norm(su, axis=1) * np.linalg.norm(sv, axis=1)
    bad = ln ** 2 <= SINGULAR_RTOL * scale ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        n = n / ln[:, None]
    n[bad | (scale == 0)] = np.nan
    return n


def curvatures(ders):
    """Gaussian and mean curvature (K, H), each shape (m,): :func:`nurbs.differential.curvatures`."""
    return differential.curvatures(ders)


def normal_curvature(ders, normal, w):
    """Normal curvature of a surface in tangent direction ``w``.

    Parameters
    ----------
    ders : ndarray, shape (m, 3, 3, 3)
        Partials as from ``Surface.derivatives(u, v, 2)``.
    normal : ndarray, shape (m, 3)
        Unit normal giving the sign of the curvature.
    w : ndarray, shape (m, 3)
        Direction; its part in the tangent plane (orthogonal to ``normal``) is used.

    Returns
    -------
    ndarray, shape (m,)
        ``II(a, a) / I(a, a)`` with ``a`` the tangent-plane coordinates of ``w``
        (NaN where the parameterisation is singular).
    """
    su, sv, suu, suv, svv = partials(ders)
    wt = w - rowdot(w, normal)[:, None] * normal
    e, f, g = (rowdot(a, b) for a, b in ((su, su), (su, sv), (sv, sv)))
    bu, bv = rowdot(su, wt), rowdot(sv, wt)
    det = e * g - f * f
    bad = ~(det > SINGULAR_RTOL * e * g) | ~np.isfinite(det)
    with np.errstate(invalid="ignore", divide="ignore"):
        a1, a2 = (g * bu - f * bv) / det, (e * bv - f * bu) / det
        l, m, n = (rowdot(x, normal) for x in (suu, suv, svv))
        k = (a1 * a1 * l + 2 * a1 * a2 * m + a2 * a2 * n) / (
            a1 * a1 * e + 2 * a1 * a2 * f + a2 * a2 * g)
    k[bad] = np.nan
    return k


def angle_deg(a, b):
    """Angle in degrees between row vectors, ``atan2(|a x b|, a . b)`` (accurate near 0).

    Parameters
    ----------
    a, b : ndarray, shape (m, 3)

    Returns
    -------
    ndarray, shape (m,)
        In [0, 180]; NaN where either vector is NaN.
    """
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), rowdot(a, b)))


def g2_relative(k_fill, k_nb, size):
    """``|k_fill - k_nb| / max(|k_nb|, 1/size)`` (DESIGN.md G2), elementwise."""
    k_nb = np.asarray(k_nb, float)
    return np.abs(np.asarray(k_fill, float) - k_nb) / np.maximum(np.abs(k_nb), 1.0 / size)


def jacobian_ratio(ders):
    """sigma_min / sigma_max of the Jacobian [S_u S_v] at each sample, shape (m,).

    Where it is tiny the point is (numerically) a singular point of the
    parameterisation -- the corners and the pole of a polar cap -- and the
    normal and the normal curvature there are limits that the partials cannot
    give: a curvature computed from them carries a relative rounding error of
    about eps / ratio^2.  Such samples are counted as ``singular`` and left
    out of the maxima, like the points where a partial vanishes exactly.
    """
    su, sv = ders[:, 1, 0], ders[:, 0, 1]
    e, f, g = (rowdot(a, b) for a, b in ((su, su), (su, sv), (sv, sv)))
    tr, det = e + g, np.maximum(e * g - f * f, 0.0)
    disc = np.sqrt(np.maximum(tr * tr / 4 - det, 0.0))
    lmax, lmin = tr / 2 + disc, np.maximum(tr / 2 - disc, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(lmax > 0, np.sqrt(lmin / lmax), 0.0)


def nanmax(x):
    """Largest finite-or-inf entry of ``x`` as a float, ignoring NaN; NaN if none is finite."""
    x = np.asarray(x, float)
    return float(np.nanmax(x)) if np.isfinite(x).any() else float("nan")
