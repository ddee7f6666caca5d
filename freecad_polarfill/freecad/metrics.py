"""Continuity metrics of any Part faces against the neighbours of a hole.

The definitions are DESIGN.md "Quality metrics", the same as the engine's
:mod:`freecad_polarfill.analysis` (which this module reuses for the maths):

* **G0**: distance from each edge sample to the nearest fill *surface*, each
  fill face's surface taken over the face's parameter box (``ParameterRange``).
  Not the distance to the trimmed topological face: a ``Surface::Filling``
  face is bounded by the hole edges themselves, so that distance is zero by
  construction.  The nearest point is OCC's projection onto the surface
  (``Surface.parameter``), parameters clamped to the box, falling back to
  ``Vertex.distToShape`` where the projection fails.
* **G1**: angle (degrees) between the fill normal and the neighbour normal, both
  from ``Face.normalAt`` (so face orientation counts).  *Orientation rule*: the
  sign of each fill face's normal is decided **once per face**, by the majority
  of ``sign(n_fill . n_neighbour)`` over all hole-edge samples that fall on that
  face; the face is then compared with that one sign everywhere.  A face whose
  orientation is simply reversed (as ``Surface::Filling`` may give) is listed in
  ``reversed`` and measured normally; a patch that folds back along part of an
  edge shows angles near 180 degrees there (no ``abs`` is taken).
* **G2** (Pegna-Wolter): ``T`` the unit edge tangent, ``N`` the neighbour
  normal, ``w = N x T``; the normal curvatures of both surfaces in direction
  ``w`` (fill: ``w`` projected into its tangent plane) come from ``getDN``
  partials and the fundamental forms; ``g2_rel = |k_fill - k_nb| /
  max(|k_nb|, 1/size)`` with ``size`` the bounding-box diagonal of the hole
  edges.
"""
import numpy as np

from .. import analysis
from ..errors import HoleError, PolarFillError
from ..nurbs.tolerances import VERTEX_RTOL

#: Fraction of ``size`` under which an edge of one fill face counts as lying on
#: another (loose on purpose: a gap between patches is measured, not hidden).
INNER_EDGE_RTOL = 1e-2
#: Grid resolution (per direction) of the ``truth`` sampling of each fill face.
TRUTH_GRID = 21
POLE_RINGS = analysis.POLE_RINGS


# -- small Part helpers (per-point loops: Part has no array API) -------------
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
    for i, (u, v) in enumerate(uv):
        out[i, 0, 0] = _vec(surf.value(u, v))
        for k, l in ((1, 0), (0, 1), (2, 0), (1, 1), (0, 2)):
            out[i, k, l] = _vec(surf.getDN(u, v, k, l))
    return out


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
    """Nearest fill face, its (u, v) and the distance for each point.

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


def surface_jet_points(surf, uv):
    """Points of a Part surface at ``uv`` (m, 2) -> (m, 3)."""
    return np.array([_vec(surf.value(u, v)) for u, v in uv])


# -- per-edge measurement ----------------------------------------------------
def _measure_edge(edge, nb_face, faces, n, size):
    """Raw per-sample data of one hole edge (orientation not yet decided)."""
    t, pts, tan = edge_samples(edge, n)
    nb_uv = neighbour_uv(nb_face, edge, t, pts, size)
    n_nb = face_normals(nb_face, nb_uv)
    jet_nb = surface_jet(nb_face.Surface, nb_uv)
    idx, uv, dist = nearest_on_faces(faces, pts)
    n_fill = np.full((n, 3), np.nan)
    jet_fill = np.zeros((n, 3, 3, 3))
    for j, f in enumerate(faces):
        sel = idx == j
        if sel.any():
            n_fill[sel] = face_normals(f, uv[sel])
            jet_fill[sel] = surface_jet(f.Surface, uv[sel])
    a, b = edge.ParameterRange
    mid = (t >= a + 0.1 * (b - a)) & (t <= b - 0.1 * (b - a))
    return dict(t=t, tan=tan, n_nb=n_nb, jet_nb=jet_nb, idx=idx, g0=dist,
                n_fill=n_fill, jet_fill=jet_fill, mid=mid)


def _orientation_signs(raw, n_faces):
    """+1/-1 per fill face by the majority of sign(n_fill . n_nb) (module docstring)."""
    votes = np.zeros(n_faces)
    for r in raw:
        dots = np.einsum("ij,ij->i", r["n_fill"], r["n_nb"])
        ok = np.isfinite(dots)
        np.add.at(votes, r["idx"][ok], np.sign(dots[ok]))
    return np.where(votes < 0, -1.0, 1.0)


def _edge_metrics(r, signs, size):
    """G0/G1/G2 per sample of one edge, given the fill faces' orientation signs."""
    nf = r["n_fill"] * signs[r["idx"]][:, None]
    g1 = analysis.angle_deg(nf, r["n_nb"])
    w = np.cross(r["n_nb"], r["tan"])
    k_nb = analysis.normal_curvature(r["jet_nb"], r["n_nb"], w)
    k_fill = analysis.normal_curvature(r["jet_fill"], nf, w)
    g2 = analysis.g2_relative(k_fill, k_nb, size)
    return r["g0"], g1, g2


def _nanmax(x):
    x = np.asarray(x, float)
    return float(np.nanmax(x)) if np.isfinite(x).any() else float("nan")


# -- the other figures -------------------------------------------------------
def _bspline(face):
    s = face.Surface
    return s if hasattr(s, "getWeights") and hasattr(s, "getPoles") else None


def min_weight(faces):
    """Smallest weight over the faces' B-spline surfaces (None if none is B-spline)."""
    ws = [np.min(np.asarray(s.getWeights(), float))
          for s in (_bspline(f) for f in faces) if s is not None]
    return float(min(ws)) if ws else None


def face_pole_spread(face, rings=POLE_RINGS, directions=64):
    """Pole spread (see :func:`analysis.pole_spread`) of a Part face, or None if no pole."""
    surf = _bspline(face)
    if surf is None:
        return None
    size = float(face.BoundBox.DiagonalLength)
    side = analysis.pole_side([[_vec(p) for p in row] for row in surf.getPoles()])
    if side is None:
        return None
    u0, u1, v0, v1 = surf.bounds()
    per = surf.isVPeriodic() if side[0] == "u" else surf.isUPeriodic()
    out = {"side": side, "rings": {}}
    for r in rings:
        uv = analysis.ring_parameters(side, r, (u0, u1), (v0, v1), directions, per)
        out["rings"][r] = analysis.ring_spread(surface_jet(surf, uv), size)
    out["spread_rel"] = {r: max(d["K_spread_rel"], d["H_spread_rel"])
                         for r, d in out["rings"].items()}
    return out


def inner_edges(faces, signs, samples, size):
    """G0/G1 between adjacent fill faces along the edges they share (geometrically)."""
    import FreeCAD
    import Part
    result = []
    for i, fi in enumerate(faces):
        for e in fi.Edges:
            if e.Degenerated or e.Length <= INNER_EDGE_RTOL * size:
                continue
            a, b = e.ParameterRange
            probes = [FreeCAD.Vector(*_vec(e.valueAt(a + s * (b - a)))) for s in (.25, .5, .75)]
            for j in range(i + 1, len(faces)):
                if max(Part.Vertex(p).distToShape(faces[j])[0] for p in probes) > INNER_EDGE_RTOL * size:
                    continue
                t, pts, _ = edge_samples(e, samples)
                uv_i = np.array([fi.Surface.parameter(FreeCAD.Vector(*p)) for p in pts])
                _, uv_j, d = nearest_on_faces([faces[j]], pts)
                ni = face_normals(fi, uv_i) * signs[i]
                nj = face_normals(faces[j], uv_j) * signs[j]
                g1 = analysis.angle_deg(ni, nj)
                result.append(dict(faces=(i, j), g0_max=_nanmax(d), g1_max_deg=_nanmax(g1),
                                   samples=samples))
    return result


def truth_distance(faces, truth, grid=TRUTH_GRID):
    """Max distance of the fill faces from a known surface (Part surface, face or shape)."""
    import FreeCAD
    import Part
    shape = truth if hasattr(truth, "distToShape") else None
    best = 0.0
    for f in faces:
        u0, u1, v0, v1 = f.ParameterRange
        for u in np.linspace(u0, u1, grid):
            for v in np.linspace(v0, v1, grid):
                if not f.isPartOfDomain(u, v):
                    continue
                p = f.Surface.value(u, v)
                if shape is not None:
                    d = shape.distToShape(Part.Vertex(p))[0]
                else:
                    d = (truth.value(*truth.parameter(p)) - p).Length
                best = max(best, float(d))
    return best


# -- the one entry point -----------------------------------------------------
def continuity(faces, hole, samples=101, truth=None, shape=None):
    """Continuity figures of ``faces`` filling ``hole`` (DESIGN.md "Quality metrics").

    Parameters
    ----------
    faces : Part.Face, Part.Shape or list of them
        The fill (ours or ``Surface::Filling``'s), trimmed or not.
    hole : list of (Part.Edge, Part.Face)
        Each boundary edge with its neighbour face, any order.
    samples : int
        Samples per edge (>= 101 recommended; at least 3).
    truth : Part surface, face or shape, optional
        The surface the hole was cut from; gives ``truth_max``.
    shape : Part.Shape, optional
        The neighbours' shape, used only to name edges and faces ("Edge3").

    Returns
    -------
    dict
        ``g0_max``, ``g1_max_deg``, ``g2_max_rel``, ``g2_mid80_max_rel``,
        ``edges`` (per edge: name, face, g0_max, g1_max_deg, g2_max_rel,
        g2_mid80_max_rel, samples), ``size``, ``min_weight``, ``pole_spread``
        (per fill face index with a pole), ``pole_spread_rel`` (max over faces,
        per ring), ``inner_edges``, ``g0_inner_max``, ``g1_inner_max_deg``,
        ``valid``, ``reversed`` (fill faces whose normals were flipped),
        ``truth_max`` (None without truth).
    """
    faces = _as_faces(faces)
    pairs = _check_hole(hole)
    samples = int(samples)
    if samples < 3:
        raise PolarFillError(f"samples={samples} is too few; use 101 or more")
    size = hole_size(pairs)
    raw = [_measure_edge(e, f, faces, samples, size) for e, f in pairs]
    signs = _orientation_signs(raw, len(faces))
    edges = []
    for k, ((e, f), r) in enumerate(zip(pairs, raw)):
        g0, g1, g2 = _edge_metrics(r, signs, size)
        edges.append(dict(
            name=_name(e, shape.Edges if shape is not None else None, "Edge", k),
            face=_name(f, shape.Faces if shape is not None else None, "Face", k),
            g0_max=_nanmax(g0), g1_max_deg=_nanmax(g1), g2_max_rel=_nanmax(g2),
            g2_mid80_max_rel=_nanmax(g2[r["mid"]]), samples=samples,
            singular=int(np.count_nonzero(~np.isfinite(g2)))))
    poles = {i: ps for i, ps in enumerate(face_pole_spread(f) for f in faces) if ps}
    inner = inner_edges(faces, signs, samples, size) if len(faces) > 1 else []
    pole_rel = {r: max(p["spread_rel"][r] for p in poles.values()) for r in POLE_RINGS} \
        if poles else None
    return dict(
        g0_max=max(d["g0_max"] for d in edges),
        g1_max_deg=_nanmax([d["g1_max_deg"] for d in edges]),
        g2_max_rel=_nanmax([d["g2_max_rel"] for d in edges]),
        g2_mid80_max_rel=_nanmax([d["g2_mid80_max_rel"] for d in edges]),
        edges=edges, size=size, min_weight=min_weight(faces),
        pole_spread=poles, pole_spread_rel=pole_rel, inner_edges=inner,
        g0_inner_max=max((d["g0_max"] for d in inner), default=None),
        g1_inner_max_deg=max((d["g1_max_deg"] for d in inner), default=None),
        valid=all(f.isValid() for f in faces),
        reversed=[i for i, s in enumerate(signs) if s < 0],
        truth_max=truth_distance(faces, truth) if truth is not None else None)
