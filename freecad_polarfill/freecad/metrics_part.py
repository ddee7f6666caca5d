"""Part-side sampling for the metrics: hole checks, edge samples, OCC point queries.

Per-point loops (Part has no array API): these are the fallbacks of the
kernel measuring in :mod:`.metrics_kernel`, and the edge samples every metric
starts from (``Edge.valueAt`` / ``tangentAt``, uniform in the edge parameter).
"""
import numpy as np

from ..errors import HoleError, PolarFillError
from ..nurbs.tolerances import VERTEX_RTOL


def _vec(p):
    return np.array([p.x, p.y, p.z], dtype=float)


def _as_faces(faces):
    """A list of Part.Face from a face, a shape or a list of either."""
    if hasattr(faces, "Faces") and not isinstance(faces, (list, tuple)):
        faces = faces.Faces
    out = []
    for f in faces:
        out.extend(f.Faces if hasattr(f, "Faces") else [f])
    if not out:
        raise PolarFillError("continuity() got no fill faces; pass the faces of the fill")
    return out


def _check_hole(hole):
    """The hole as a list of (Part.Edge, Part.Face) pairs; HoleError naming the bad pair."""
    try:
        pairs = [(p[0], p[1]) for p in hole]
    except (TypeError, IndexError):
        raise HoleError("the hole must be a list of (Part.Edge, Part.Face) pairs")
    if not pairs:
        raise HoleError("the hole has no edges; select the edges or faces around a hole")
    for i, (e, f) in enumerate(pairs):
        if not hasattr(e, "valueAt") or not hasattr(f, "normalAt"):
            raise HoleError(f"hole pair {i} is not (Part.Edge, Part.Face); "
                            "give each boundary edge with its neighbour face")
    return pairs


def _name(sub, shapes, prefix, fallback):
    """``"Edge3"``-style name of ``sub`` in ``shapes`` (isSame), else ``fallback``."""
    for k, s in enumerate(shapes or []):
        if s.isSame(sub):
            return f"{prefix}{k + 1}"
    return fallback


def hole_size(pairs):
    """Bounding-box diagonal of the hole's edges (the metrics' length scale)."""
    import Part
    return float(Part.Compound([e for e, _ in pairs]).BoundBox.DiagonalLength)


def edge_samples(edge, n):
    """Parameters, points (n, 3) and unit tangents (n, 3) of an edge, uniform in t."""
    a, b = edge.ParameterRange
    t = np.linspace(a, b, n)
    pts = np.array([_vec(edge.valueAt(x)) for x in t])
    tan = np.array([_vec(edge.tangentAt(x)) for x in t])
    tan /= np.maximum(np.linalg.norm(tan, axis=1, keepdims=True), 1e-300)
    return t, pts, tan


def surface_jet(surf, uv):
    """Partials of a Part surface at parameters ``uv`` (m, 2).

    Returns
    -------
    ndarray, shape (m, 3, 3, 3)
        ``[:, k, l]`` = d^{k+l} S / du^k dv^l for k + l <= 2 (others zero), the
        layout of the kernel's ``Surface.derivatives(u, v, 2)``.
    """
    out = np.zeros((len(uv), 3, 3, 3))
    import Part
    if isinstance(surf, Part.OffsetSurface):    # OCC's getDN is wrong in u (jet_offset)
        from .jet_offset import offset_partials
        jet = offset_partials(surf, uv)
        for j, (k, l) in enumerate(((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2))):
            out[:, k, l] = jet[:, j]
        return out
    for i, (u, v) in enumerate(uv):
        out[i, 0, 0] = _vec(surf.value(u, v))
        for k, l in ((1, 0), (0, 1), (2, 0), (1, 1), (0, 2)):
            out[i, k, l] = _vec(surf.getDN(u, v, k, l))
    return out


def surface_jet_points(surf, uv):
    """Points of a Part surface at ``uv`` (m, 2) -> (m, 3)."""
    return np.array([_vec(surf.value(u, v)) for u, v in uv])


def face_normals(face, uv):
    """Oriented unit normals ``face.normalAt`` at ``uv`` (m, 2) -> (m, 3) (NaN on failure)."""
    out = np.full((len(uv), 3), np.nan)
    for i, (u, v) in enumerate(uv):
        try:
            out[i] = _vec(face.normalAt(u, v))
        except Exception:  # singular point where OCC cannot define a normal
            pass
    return out


def _clamp_uv(face, uv):
    u0, u1, v0, v1 = face.ParameterRange
    surf = face.Surface
    u, v = uv
    if not surf.isUPeriodic():
        u = min(max(u, u0), u1)
    if not surf.isVPeriodic():
        v = min(max(v, v0), v1)
    return u, v


def _nearest_on_face(face, p):
    """(distance, (u, v)) of the point of ``face`` nearest to ``p`` (a Vector)."""
    try:
        u, v = _clamp_uv(face, face.Surface.parameter(p))
        return float((face.Surface.value(u, v) - p).Length), (u, v)
    except Exception:
        import Part
        d, sol, _ = Part.Vertex(p).distToShape(face)
        q = sol[0][1]
        return float(d), face.Surface.parameter(q)


def nearest_on_faces(faces, pts):
    """Nearest fill face, its (u, v) and the distance for each point (OCC only).

    Returns
    -------
    idx : ndarray of int, shape (m,)
    uv : ndarray, shape (m, 2)
    dist : ndarray, shape (m,)
    """
    import FreeCAD
    m = len(pts)
    idx, uv, dist = np.zeros(m, int), np.zeros((m, 2)), np.full(m, np.inf)
    for i, p in enumerate(pts):
        vp = FreeCAD.Vector(*p)
        for j, f in enumerate(faces):
            d, q = _nearest_on_face(f, vp)
            if d < dist[i]:
                idx[i], uv[i], dist[i] = j, q, d
    return idx, uv, dist


def neighbour_uv(face, edge, t, pts, size):
    """Neighbour parameters (m, 2) of the edge samples.

    Projection of each sample onto the neighbour's surface (exact for points on
    it); where that fails or lands off the edge (more than ``VERTEX_RTOL * size``),
    the edge's pcurve on the face (``face.curveOnSurface``) is used instead.
    """
    import FreeCAD
    uv = np.zeros((len(pts), 2))
    bad = np.zeros(len(pts), bool)
    for i, p in enumerate(pts):
        try:
            uv[i] = face.Surface.parameter(FreeCAD.Vector(*p))
        except Exception:
            bad[i] = True
    back = surface_jet_points(face.Surface, uv)
    bad |= np.linalg.norm(back - pts, axis=1) > VERTEX_RTOL * size
    if bad.any():
        pc = face.curveOnSurface(edge)
        if pc is None:
            raise HoleError("a hole edge does not lie on its neighbour face; pair each "
                            "boundary edge with the face it bounds")
        uv[bad] = [[q.x, q.y] for q in (pc[0].value(x) for x in t[bad])]
    return uv
