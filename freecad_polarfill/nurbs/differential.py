"""Differential geometry of a surface from its partial derivatives.

Every function takes ``ders``, the array of shape ``(m, >=3, >=3, 3)`` returned
by ``Surface.derivatives(u, v, 2)`` (``ders[:, k, l]`` = d^{k+l}S/du^k dv^l),
and works on all m points at once.  Formulas: do Carmo §3-3; NURBS Book is
silent here.  Where the parameterization is singular (``S_u x S_v = 0``, e.g. a
polar pole) the results are NaN.
"""
import numpy as np


def cross(a, b):
    """``a x b`` over the last axis (3,) of broadcasting arrays (``np.cross``
    without its generic axis handling: the same products and differences,
    ``a1 b2 - a2 b1``, ...)."""
    if type(a) is np.ndarray and type(b) is np.ndarray and a.dtype == b.dtype == np.float64:
        dtype = np.float64                  # the common case: no conversion, no type resolution
    else:
        a, b = np.asarray(a), np.asarray(b)
        dtype = np.result_type(a, b)
    shape = a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape)
    out = np.empty(shape, dtype)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def _parts(ders):
    d = np.asarray(ders, dtype=float)
    return d[:, 1, 0], d[:, 0, 1], d[:, 2, 0], d[:, 1, 1], d[:, 0, 2]


def normal(ders):
    """Unit normal ``S_u x S_v / |S_u x S_v|``, shape (m, 3) (NaN where singular)."""
    su, sv = _parts(ders)[:2]
    n = np.cross(su, sv)
    with np.errstate(invalid="ignore", divide="ignore"):
        return n / np.linalg.norm(n, axis=1, keepdims=True)


def fundamental_forms(ders):
    """Coefficients of the first and second fundamental forms.

    Returns
    -------
    E, F, G, L, M, N : ndarray, each shape (m,)
        ``E = S_u.S_u``, ``F = S_u.S_v``, ``G = S_v.S_v``,
        ``L = S_uu.n``, ``M = S_uv.n``, ``N = S_vv.n``.
    """
    su, sv, suu, suv, svv = _parts(ders)
    n = normal(ders)
    dot = lambda a, b: np.einsum("mi,mi->m", a, b)  # noqa: E731
    return (dot(su, su), dot(su, sv), dot(sv, sv), dot(suu, n), dot(suv, n), dot(svv, n))


def curvatures(ders):
    """Gaussian and mean curvature.

    Returns
    -------
    K, H : ndarray, each shape (m,)
        ``K = (LN - M^2) / (EG - F^2)``, ``H = (EN - 2FM + GL) / (2 (EG - F^2))``
        (H > 0 where the surface bends towards ``n``).
    """
    E, F, G, L, M, N = fundamental_forms(ders)
    det = E * G - F * F
    with np.errstate(invalid="ignore", divide="ignore"):
        return (L * N - M * M) / det, (E * N - 2 * F * M + G * L) / (2 * det)


def principal_curvatures(ders):
    """Principal curvatures ``k1 >= k2``, each shape (m,): ``H +- sqrt(H^2 - K)``."""
    K, H = curvatures(ders)
    r = np.sqrt(np.maximum(H * H - K, 0.0))
    return H + r, H - r


def normal_curvature(ders, direction):
    """Normal curvature ``II(w, w) / I(w, w)`` in tangent directions ``w``.

    Parameters
    ----------
    ders : ndarray, shape (m, >=3, >=3, 3)
    direction : array_like, shape (m, 3) or (3,)
        Directions in space; the part normal to the surface is ignored
        (``w`` is projected onto the tangent plane: ``w = a S_u + b S_v`` by the
        normal equations ``[[E, F], [F, G]] (a, b) = (w.S_u, w.S_v)``).

    Returns
    -------
    ndarray, shape (m,)
        ``(L a^2 + 2 M a b + N b^2) / (E a^2 + 2 F a b + G b^2)``.
    """
    su, sv = _parts(ders)[:2]
    E, F, G, L, M, N = fundamental_forms(ders)
    w = np.broadcast_to(np.asarray(direction, dtype=float), su.shape)
    ru, rv = np.einsum("mi,mi->m", w, su), np.einsum("mi,mi->m", w, sv)
    det = E * G - F * F
    with np.errstate(invalid="ignore", divide="ignore"):
        a, b = (G * ru - F * rv) / det, (E * rv - F * ru) / det
        return (L * a * a + 2 * M * a * b + N * b * b) / (E * a * a + 2 * F * a * b + G * b * b)
