"""Truth distance: how far a fill strays from the surface its hole was cut out of.

Each fill face is sampled on a ``grid x grid`` grid of its ``ParameterRange``
(points inside the face only, ``Face.isPartOfDomain``); distances by kernel
projection (:class:`KernelFace`), OCC where that fails.
"""
import numpy as np

from ..nurbs.tolerances import VERTEX_RTOL
from .metrics_kernel import KernelFace, _kernel_faces
from .metrics_part import surface_jet_points

#: Grid resolution (per direction) of the ``truth`` sampling of each fill face.
TRUTH_GRID = 21


def _is_natural(face, probes=5):
    """True if the face is its whole parameter box: one wire whose edges' pcurves all
    run along the box's sides (then no point of the box needs ``isPartOfDomain``)."""
    box = np.array(face.ParameterRange, float)
    tol = VERTEX_RTOL * max(float(np.ptp(box[:2])), float(np.ptp(box[2:])))
    if len(face.Wires) != 1:
        return False
    for e in face.Edges:
        pc = face.curveOnSurface(e)
        if pc is None:
            return False
        q = np.array([[p.x, p.y] for p in (pc[0].value(t) for t in
                                           np.linspace(pc[1], pc[2], probes))])
        on = (np.abs(q[:, :1] - box[:2]) <= tol).any(1) | (np.abs(q[:, 1:] - box[2:]) <= tol).any(1)
        if not on.all():
            return False
    return True


def _grid_points(face, kface, grid):
    """Points (m, 3) of a ``grid x grid`` parameter grid of a face, inside its domain."""
    u0, u1, v0, v1 = face.ParameterRange
    uu, vv = (g.ravel() for g in np.meshgrid(np.linspace(u0, u1, grid), np.linspace(v0, v1, grid),
                                             indexing="ij"))
    if not _is_natural(face):
        inside = np.array([face.isPartOfDomain(u, v) for u, v in zip(uu, vv)], bool)
        uu, vv = uu[inside], vv[inside]
    if kface.surface is not None and kface.same:
        return kface.surface.evaluate(uu, vv)
    return surface_jet_points(face.Surface, np.column_stack([uu, vv]))


def _distance_to_surface(surf, pts, size):
    """Distance (m,) of points to a Part surface (untrimmed): kernel Newton, else OCC."""
    import FreeCAD
    import Part
    try:
        kf = KernelFace(Part.Face(surf))
    except Exception:  # an unbounded surface (plane): no face, no NURBS form
        kf = None
    if kf is None:
        d, ok = np.full(len(pts), np.inf), np.zeros(len(pts), bool)
    else:
        d, _, _, ok, _ = kf.project(pts, size)
    for i in np.flatnonzero(~ok):
        p = FreeCAD.Vector(*pts[i])
        d[i] = (surf.value(*surf.parameter(p)) - p).Length
    return d


def _distance_to_shape(shape, pts, size):
    """Distance (m,) of points to a shape's faces: kernel Newton on each face's surface,
    accepted where the foot is inside that face, else ``distToShape``."""
    import FreeCAD
    import Part
    best, foot_ok = np.full(len(pts), np.inf), np.zeros(len(pts), bool)
    for kf in _kernel_faces(shape.Faces, {}):
        d, ders, _, ok, uv = kf.project(pts, size)
        better = ok & (d < best)
        if not better.any():
            continue
        uv = kf.part_uv(ders[better, 0, 0], uv[better])
        inside = np.array([kf.face.isPartOfDomain(u, v) for u, v in uv], bool)
        sel = np.flatnonzero(better)
        best[sel], foot_ok[sel] = d[better], inside
    for i in np.flatnonzero(~foot_ok):
        best[i] = shape.distToShape(Part.Vertex(FreeCAD.Vector(*pts[i])))[0]
    return best


def truth_distance(faces, truth, grid=TRUTH_GRID, kfaces=None, size=None):
    """Max distance of the fill faces from a known surface (Part surface, face or shape).

    Each fill face is sampled on a ``grid x grid`` grid of its ``ParameterRange``
    (points inside the face only); distances by kernel projection (OCC fallback).
    """
    kfaces = kfaces or _kernel_faces(faces, {})
    pts = np.concatenate([_grid_points(f, kf, grid) for f, kf in zip(faces, kfaces)] +
                         [np.zeros((0, 3))])
    if len(pts) == 0:
        return 0.0
    if size is None:
        size = float(np.linalg.norm(np.ptp(pts, axis=0)))
    d = _distance_to_shape(truth, pts, size) if hasattr(truth, "distToShape") \
        else _distance_to_surface(truth, pts, size)
    return float(np.max(d))
