"""Central point and normal with homogeneous weight (Yang 2006 §4, Piegl step 2).

From the side midpoints ``C_k = C_k(1/2)`` (weights ``w_k``) and the 3D
directions ``V_k`` of the cross derivatives there (eq. 6-7; for the field
``(A, 0)`` the 3D derivative is ``A / w``), scaled to
``|V_k| = (arc(C_{k-1}) + arc(C_{k+1})) / 8``:
``Q_k = C_k + V_k``, ``C~ = mean(Q_k)``, ``C`` = projection of ``C~`` onto the
least-squares plane of the ``C_k``, whose unit normal is the central normal
``N_f`` (oriented like the neighbours' normals).  The central weight is the
mean of the ``w_k``; the homogeneous normal is ``(N_f, 0)``.
"""
from dataclasses import dataclass

import numpy as np

from ...errors import FillError
from ...nurbs.lean import row_norms
from .spline4 import Spline, evaluate_many
from .splines import at, cross3, to3

#: Samples per side for the arc lengths of §4.
ARC_SAMPLES = 257
#: |N . sum of neighbour normals| below this (relative) means they cancel out.
ORIENT_RTOL = 1e-3


@dataclass
class Centre:
    """Central data.

    Attributes
    ----------
    point : ndarray (3,)
    normal : ndarray (3,)
        Unit normal of the least-squares plane of the midpoints.
    weight : float
    mids : ndarray (n, 3)
        Side midpoints ``C_k(1/2)``.
    mid_weights : ndarray (n,)
    tangents : ndarray (n, 3)
        Unit 3D cross-derivative directions at the midpoints (``T_s^u`` of §5).
    fields : ndarray (n, 4), optional
        The sides' fields ``F(1/2)`` (4D), reused by :func:`inner.inner_curves`.
    """
    point: np.ndarray
    normal: np.ndarray
    weight: float
    mids: np.ndarray
    mid_weights: np.ndarray
    tangents: np.ndarray
    fields: np.ndarray = None


def _samples(curve4, m=ARC_SAMPLES):
    """3D points (m, 3) of a 4D homogeneous curve at m uniform parameters."""
    a, b = curve4.domain
    p = curve4(np.linspace(a, b, m))
    return p[:, :3] / p[:, 3:]


def _loop_normal(loop):
    """Best-fit plane normal (3,) of the boundary points, along the loop's area vector.

    ``loop`` (m, 3): the sides' samples in loop order.  The area vector
    ``A = 1/2 sum p_i x p_{i+1}`` (about the mean point) is the plane normal
    the loop turns around counter-clockwise; for a hole whose neighbours'
    normals ``C' x D`` are defined (``D`` into the hole) the loop turns
    counter-clockwise about them, so this is the same orientation where both
    exist.  Returns None when the loop encloses no area (|A| tiny).
    """
    q = loop - loop.mean(axis=0)
    area = 0.5 * np.cross(q, np.roll(q, -1, axis=0)).sum(axis=0)
    normal = np.linalg.svd(q, full_matrices=False)[2][-1]
    scale = np.sum(np.linalg.norm(np.diff(loop, axis=0), axis=1)) ** 2
    if abs(np.dot(normal, area)) <= ORIENT_RTOL * scale:
        return None
    return normal if np.dot(normal, area) > 0.0 else -normal


def _orient(normal, side_normals, loop):
    """The central normal, oriented like the neighbours' normals at the midpoints.

    Where those cancel out (a tube end: every neighbour normal is
    perpendicular to the hole's plane) they say nothing about the hole's
    plane; the normal then comes from the boundary itself
    (:func:`_loop_normal`).  Returns (normal, whether the fallback was used).
    """
    orient = side_normals.sum(axis=0)
    if abs(np.dot(normal, orient)) >= ORIENT_RTOL * np.linalg.norm(side_normals, axis=1).sum():
        return (normal if np.dot(normal, orient) > 0.0 else -normal), False
    fallback = _loop_normal(loop)
    if fallback is None:
        raise FillError("the neighbours' normals at the side midpoints cancel out and the"
                        " boundary encloses no area: the hole has no consistent"
                        " orientation; check the side order")
    return fallback, True


def _side_data(sides):
    """``C^w`` and ``C^w'`` (n, 2, 4) and ``F`` (n, 4) at t = 1/2, and the 3D samples of
    every ``C^w`` (array (n, ARC_SAMPLES, 3), or a list of (ARC_SAMPLES, 3)).

    The same values as :func:`splines.at` and :func:`_samples` side by side, from
    shared scipy evaluations (:func:`spline4.evaluate_many`) where the curves are
    :class:`Spline` (the parameter 1/2 is sample ARC_SAMPLES // 2, exactly).
    """
    m = ARC_SAMPLES
    if all(getattr(s, "samples", None) is not None and s.samples.of(s) for s in sides):
        return _kept_data([s.samples for s in sides])
    curves = [c for s in sides for c in (s.Cw, s.Fw)]
    if m % 2 == 0 or not all(isinstance(c, Spline) and c.domain == (0.0, 1.0) for c in curves):
        cw = np.array([at(s.Cw, 0.5, 1) for s in sides])
        fw = np.array([at(s.Fw, 0.5)[0] for s in sides])
        return cw, fw, [_samples(s.Cw) for s in sides]
    t = np.linspace(0.0, 1.0, m)
    half = np.array([0.5])
    if all(c.degree == f.degree and c.knots.tobytes() == f.knots.tobytes()
           for c, f in zip(curves[0::2], curves[1::2])):       # F beside C^w: no extra call
        vals = evaluate_many(curves, t)
        h, fw = np.stack(vals[0::2]), np.stack(vals[1::2])[:, m // 2]
    else:                       # F only at t = 1/2 (sample m // 2 of t: the same number)
        h = np.stack(evaluate_many(curves[0::2], t))                     # (n, m, 4)
        fw = np.concatenate(evaluate_many(curves[1::2], half))
    d1 = evaluate_many(curves[0::2], half, nu=1)
    cw = np.stack([h[:, m // 2], np.concatenate(d1)], axis=1)
    return cw, fw, h[..., :3] / h[..., 3:]


def _kept_data(kept):
    """:func:`_side_data` from the samples :func:`prepare.prepare` kept (a list of
    ``prepare.SideSamples``, one per side): the same parameters, so the same numbers."""
    n = len(kept)
    h = np.empty((n, ARC_SAMPLES, 4))
    cw, fw = np.empty((n, 2, 4)), np.empty((n, 4))
    for i, k in enumerate(kept):
        h[i], cw[i, 1], fw[i] = k.values, k.d1_mid, k.f_mid
    cw[:, 0] = h[:, ARC_SAMPLES // 2]
    return cw, fw, h[..., :3] / h[..., 3:]


def centre(sides, project=True):
    """Central point, normal and weight of a hole (list of SideData).

    Parameters
    ----------
    sides : list of SideData
    project : bool
        True: Yang/Piegl's central point, ``C~`` projected onto the
        least-squares plane of the midpoints.  False: ``C~`` itself (not in
        the paper): on convex caps the projection pulls the centre below the
        surface the hole was cut from (a box-corner octant: by 0.18 R).

    Returns
    -------
    Centre
    """
    cw, fw, pts = _side_data(sides)
    w = cw[:, 0, 3]
    mids = cw[:, 0, :3] / w[:, None]
    v = to3(cw[:, 0], fw)
    tang = v / row_norms(v, keepdims=True)
    if isinstance(pts, np.ndarray):
        d = pts[:, 1:] - pts[:, :-1]                                  # np.diff
        arcs = row_norms(d).sum(axis=1)
    else:
        arcs = np.array([np.linalg.norm(np.diff(p, axis=0), axis=1).sum() for p in pts])
    n = arcs.size
    length = (arcs[np.arange(-1, n - 1)] + arcs[np.arange(1, n + 1) % n]) / 8.0
    q = mids + tang * length[:, None]
    mean = mids.mean(axis=0)
    side_normals = cross3(to3(cw[:, 0], cw[:, 1]), v)
    normal = np.linalg.svd(mids - mean)[2][-1]
    loop = pts[:, :-1].reshape(-1, 3) if isinstance(pts, np.ndarray) else \
        np.concatenate([p[:-1] for p in pts])
    normal, walls = _orient(normal, side_normals, loop)
    qm = q.mean(axis=0)
    # neighbours standing on the hole's plane (a tube end): the cross derivatives leave
    # the plane, so C~ is kept where they lead (projected, the inner curves would turn back)
    point = qm - (qm - mean).dot(normal) * normal if project and not walls else qm
    return Centre(point, normal, float(w.mean()), mids, w, tang, fw)
