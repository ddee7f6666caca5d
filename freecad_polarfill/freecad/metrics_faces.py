"""Per-face figures of a fill: the smallest weight and the pole spread of a polar face."""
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
