"""Per-face figures of a fill: the smallest weight, the pole spread of a polar face, folds."""
import numpy as np

from .. import analysis
from .metrics_kernel import KernelFace

POLE_RINGS = analysis.POLE_RINGS


def _bspline(face):
    s = face.Surface
    return s if hasattr(s, "getWeights") and hasattr(s, "getPoles") else None


def min_weight(faces):
    """Smallest weight over the faces' B-spline surfaces (None if none is B-spline)."""
    ws = [np.min(np.asarray(s.getWeights(), float))
          for s in (_bspline(f) for f in faces) if s is not None]
    return float(min(ws)) if ws else None


def face_pole_spread(face, rings=POLE_RINGS, directions=64, kface=None):
    """Pole spread (see :func:`analysis.pole_spread`) of a Part face, or None if no pole.

    Curvatures from the kernel form's exact partials (``kface``, a
    :class:`KernelFace` of ``face``, built if not given); length scale the
    face's bounding-box diagonal.

    Returns
    -------
    dict or None
        ``side``, ``rings`` {r: :func:`analysis.ring_spread` dict}, ``spread_rel``
        {r: max(K_spread_rel, H_spread_rel)}.
    """
    if _bspline(face) is None:
        return None
    surf = (kface or KernelFace(face)).surface
    if surf is None:
        return None
    side = analysis.pole_side(surf.points)
    if side is None:
        return None
    pole = analysis.side_row(surf.points, side)[0]
    out = {"side": side}
    out["rings"], out["spread_rel"] = analysis.rings_around(
        surf, side, pole, float(face.BoundBox.DiagonalLength), rings, directions)
    return out


#: Samples per knot span and direction of the fold check, and the per-direction bounds.
FOLD_PER_SPAN, FOLD_MIN, FOLD_MAX = 4, 32, 1024


def _fold_params(knots, lo, hi):
    """Open-interval sample parameters (m,) on [lo, hi]: FOLD_PER_SPAN per knot span."""
    k = np.unique(np.asarray(knots, float))
    spans = int(np.count_nonzero((k[1:] > lo) & (k[:-1] < hi)))
    m = int(np.clip(FOLD_PER_SPAN * spans, FOLD_MIN, FOLD_MAX))
    return lo + (np.arange(m) + 0.5) / m * (hi - lo)


def fold_angle(face, kface=None):
    """Largest turn (degrees) of the unit normal between neighbouring samples of a face.

    A fair surface turns its normal by a few degrees between samples a quarter
    of a knot span apart; a fold (the parameterisation reverses, ``S_u x S_v``
    flips) or an internal crease shows as a turn near 180 or tens of degrees.
    Samples fill the open parameter box (the boundary rows, a polar cap's pole
    row and singular corners are not sampled); pairs where a sample's
    ``|S_u x S_v|`` is under ``JACOBIAN_RTOL`` of ``|S_u| |S_v|`` (a singular
    point, the normal undefined) are skipped.

    Returns
    -------
    dict or None
        ``fold_max_deg`` and its ``fold_uv`` (kernel parameters of the first
        sample of the pair), or None without a kernel form.
    """
    from ..nurbs.tolerances import JACOBIAN_RTOL
    kf = kface or KernelFace(face)
    surf = kf.surface
    if surf is None:
        return None
    lo, hi, _ = analysis.parameter_box(surf, kf.box)
    us = _fold_params(surf.knots_u, lo[0], hi[0])
    vs = _fold_params(surf.knots_v, lo[1], hi[1])
    U, V = np.meshgrid(us, vs, indexing="ij")
    d = surf.derivatives(U.ravel(), V.ravel(), 1)
    su, sv = d[:, 1, 0], d[:, 0, 1]
    n = np.cross(su, sv)
    ln = np.linalg.norm(n, axis=1)
    ok = ln > JACOBIAN_RTOL * np.linalg.norm(su, axis=1) * np.linalg.norm(sv, axis=1)
    n = (n / np.where(ok, ln, 1.0)[:, None]).reshape(len(us), len(vs), 3)
    ok = ok.reshape(len(us), len(vs))
    best, where = 0.0, None
    for a, b, good in ((n[:-1], n[1:], ok[:-1] & ok[1:]), (n[:, :-1], n[:, 1:], ok[:, :-1] & ok[:, 1:])):
        ang = np.degrees(np.arccos(np.clip(np.einsum("...k,...k->...", a, b), -1.0, 1.0)))
        ang[~good] = 0.0
        i = np.unravel_index(np.argmax(ang), ang.shape)
        if ang[i] > best:
            best, where = float(ang[i]), (float(us[i[0]]), float(vs[i[1]]))
    return {"fold_max_deg": best, "fold_uv": where}
