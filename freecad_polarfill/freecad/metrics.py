"""Continuity metrics of any Part faces against the neighbours of a hole.

The definitions are DESIGN.md "Quality metrics", the same as the engine's
:mod:`freecad_polarfill.analysis` (which this module reuses for the maths):

* **G0**: distance from each edge sample to the nearest fill *surface*, each
  fill face's surface taken over the face's parameter box (``ParameterRange``).
  Not the distance to the trimmed topological face: a ``Surface::Filling``
  face is bounded by the hole edges themselves, so that distance is zero by
  construction.
* **G1**: angle (degrees) between the fill normal and the neighbour normal, both
  oriented like ``Face.normalAt`` (so face orientation counts).  *Orientation rule*: the
  sign of each fill face's normal is decided **once per face**, by the majority
  of ``sign(n_fill . n_neighbour)`` over all hole-edge samples that fall on that
  face; the face is then compared with that one sign everywhere.  A face whose
  orientation is simply reversed (as ``Surface::Filling`` may give) is listed in
  ``reversed`` and measured normally; a patch that folds back along part of an
  edge shows angles near 180 degrees there (no ``abs`` is taken).
* **G2** (Pegna-Wolter): ``T`` the unit edge tangent, ``N`` the neighbour
  normal, ``w = N x T``; the normal curvatures of both surfaces in direction
  ``w`` (fill: ``w`` projected into its tangent plane) come from the exact
  second partials and the fundamental forms; ``g2_rel = |k_fill - k_nb| /
  max(|k_nb|, 1/size)`` with ``size`` the bounding-box diagonal of the hole
  edges.

Evaluation (vectorised): every fill face and every neighbour face is
converted once to its exact kernel NURBS form (:class:`KernelFace`:
``convert.surface_from_part``, via ``to_bspline_surface`` for analytic
surfaces, whose NURBS parameterisation differs from OCC's, so neighbours are
located by projection too).  Closest points: nearest point of a coarse
parameter grid, then projected Newton on the kernel surface, clamped to the
box (:func:`analysis.closest_points`); partials to order 2 from
``Surface.derivatives``.  OCC (``Surface.parameter``, ``getDN``, ``normalAt``,
``distToShape``, the edge's pcurve on its face) is used only where Newton does
not converge, where a neighbour's projection lands off the edge sample, or
for faces without a NURBS form.  Edge samples come from ``Edge.valueAt`` /
``tangentAt`` (cheap), truth grids are filtered by ``Face.isPartOfDomain``.
"""
import numpy as np

from .. import analysis
from ..errors import HoleError, PolarFillError
from ..nurbs.tolerances import DERIVATIVE_RTOL, JACOBIAN_RTOL, PROJECT_RTOL, VERTEX_RTOL

#: Fraction of ``size`` under which an edge of one fill face counts as lying on
#: another (loose on purpose: a gap between patches is measured, not hidden).
INNER_EDGE_RTOL = 1e-2
#: Grid resolution (per direction) of the ``truth`` sampling of each fill face.
TRUTH_GRID = 21
POLE_RINGS = analysis.POLE_RINGS
#: Bounds of the start grid (points per direction) of the Newton projection;
#: within them the grid has 2 n + 1 points for n control points.
START_GRID_MIN, START_GRID_MAX = 17, 97
#: Probes per direction voting the sign of a kernel face's normal vs ``normalAt``.
SIGN_PROBES = 3


# -- small Part helpers (per-point loops: Part has no array API; fallbacks) ---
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


# -- kernel NURBS form of a Part face (vectorised measuring) -------------------
class KernelFace:
    """A Part face with its exact kernel NURBS form, for vectorised measuring.

    Attributes
    ----------
    face : Part.Face
    surface : nurbs.Surface or None
        ``convert.surface_from_part`` of the face's B-spline surface, or of
        ``to_bspline_surface(surface, face.ParameterRange)`` for other surfaces
        (same geometry, other parameterisation); None if that conversion fails
        (every point then takes the OCC path).
    box : tuple (u0, u1, v0, v1) or None
        Kernel parameter box (the face's ``ParameterRange``; None: the domain).
    same : bool
        Kernel parameters are the Part ones (B-spline faces).
    sign : float
        +1 or -1 such that ``sign * S_u x S_v`` points like ``face.normalAt``.
    grid : (int, int)
        Start grid of the projection (:func:`analysis.grid_start`).
    """

    def __init__(self, face):
        from . import convert
        import Part
        self.face, self.surface, self.box, self.same, self.sign = face, None, None, True, 1.0
        self.fallbacks = 0      # points measured by OCC instead (a diagnostic)
        s = face.Surface
        try:
            if isinstance(s, Part.BSplineSurface):
                self.surface, self.box = convert.surface_from_part(s), tuple(face.ParameterRange)
            else:
                bs = convert.to_bspline_surface(s, _period_box(face))
                self.surface, self.same = convert.surface_from_part(bs), False
        except Exception:  # infinite bounds or an OCC conversion failure: the Part path
            self.surface = None
            return
        self.scale = analysis.partial_scale(self.surface)    # typical |S_u|, |S_v|
        nu, nv = self.surface.cpw.shape[:2]
        self.grid = tuple(int(np.clip(2 * n + 1, START_GRID_MIN, START_GRID_MAX)) for n in (nu, nv))
        self.sign = self._sign()

    def part_uv(self, pts, uv):
        """Part parameters (m, 2) of points (m, 3) at kernel parameters uv (m, 2)."""
        if self.same:
            return uv
        import FreeCAD
        return np.array([self.face.Surface.parameter(FreeCAD.Vector(*p)) for p in pts])

    def _sign(self):
        """Sign of ``face.normalAt`` relative to the kernel normal, voted on a few probes."""
        lo, hi, _ = analysis._box(self.surface, self.box)
        s = (np.arange(SIGN_PROBES) + 0.5) / SIGN_PROBES
        uv = np.column_stack([g.ravel() for g in np.meshgrid(lo[0] + s * (hi[0] - lo[0]),
                                                             lo[1] + s * (hi[1] - lo[1]))])
        d = self.surface.derivatives(uv[:, 0], uv[:, 1], 1)
        nk = analysis.unit_normal(d)
        nk[~(np.linalg.norm(d[:, [1, 0], [0, 1]], axis=2) > DERIVATIVE_RTOL * self.scale).all(1)] \
            = np.nan
        npart = face_normals(self.face, self.part_uv(d[:, 0, 0], uv))
        dots = np.einsum("ij,ij->i", nk, npart)
        ok = np.isfinite(dots)
        if not ok.any():
            return -1.0 if self.face.Orientation == "Reversed" else 1.0
        return -1.0 if np.sum(np.sign(dots[ok])) < 0 else 1.0

    def project(self, pts, size):
        """Kernel closest points, without fallback.

        Returns
        -------
        dist : ndarray, shape (m,)
        ders : ndarray, shape (m, 3, 3, 3)
            Partials at the closest points (kernel parameterisation).
        normals : ndarray, shape (m, 3)
            Unit normals oriented like ``face.normalAt``.
        ok : ndarray of bool, shape (m,)
            Newton converged (False everywhere without a kernel surface).
        uv : ndarray, shape (m, 2)
            Kernel parameters of the closest points.
        """
        m = len(pts)
        if self.surface is None:
            return (np.full(m, np.inf), np.zeros((m, 3, 3, 3)), np.full((m, 3), np.nan),
                    np.zeros(m, bool), np.zeros((m, 2)))
        uv0 = analysis.grid_start(self.surface, pts, self.box, self.grid)
        uv, ok = analysis.closest_points(self.surface, pts, uv0, self.box, PROJECT_RTOL * size)
        if not ok.all():   # e.g. stalled at a pole: again from the grid's cell centres
            bad = np.flatnonzero(~ok)
            uv0 = analysis.grid_start(self.surface, pts[bad], self.box, self.grid, centres=True)
            uv[bad], ok[bad] = analysis.closest_points(self.surface, pts[bad], uv0, self.box,
                                                       PROJECT_RTOL * size)
        ders = self.surface.derivatives(uv[:, 0], uv[:, 1], 2)
        dist = np.linalg.norm(ders[:, 0, 0] - pts, axis=1)
        return dist, ders, self.normals(ders), ok, uv

    def normals(self, ders):
        """Unit normals (m, 3) oriented like ``face.normalAt``; NaN where a first
        partial vanishes (``|S_u| <= DERIVATIVE_RTOL * scale``), as OCC refuses them."""
        nrm = analysis.unit_normal(ders) * self.sign
        flat = np.linalg.norm(ders[:, [1, 0], [0, 1]], axis=2) <= DERIVATIVE_RTOL * self.scale
        nrm[flat.any(axis=1) | (jacobian_ratio(ders) < JACOBIAN_RTOL)] = np.nan
        return nrm

    def nearest(self, pts, size):
        """:meth:`project`, with OCC's projection (``_nearest_on_face``) where Newton fails."""
        import FreeCAD
        dist, ders, nrm, ok, _ = self.project(pts, size)
        self.fallbacks += int(np.count_nonzero(~ok))
        for i in np.flatnonzero(~ok):
            dist[i], uv = _nearest_on_face(self.face, FreeCAD.Vector(*pts[i]))
            ders[i] = surface_jet(self.face.Surface, [uv])[0]
            nrm[i] = face_normals(self.face, [uv])[0]
        return dist, ders, nrm

    def on_face(self, edge, t, pts, size):
        """Partials (m, 3, 3, 3) and oriented normals (m, 3) at edge samples lying on the face.

        Kernel projection; where it fails or lands off the point (more than
        ``VERTEX_RTOL * size``) the Part path of :func:`neighbour_uv`.
        """
        dist, ders, nrm, ok, _ = self.project(pts, size)
        bad = ~ok | ~(dist <= VERTEX_RTOL * size)
        self.fallbacks += int(np.count_nonzero(bad))
        if bad.any():
            uv = neighbour_uv(self.face, edge, t[bad], pts[bad], size)
            ders[bad] = surface_jet(self.face.Surface, uv)
            nrm[bad] = face_normals(self.face, uv)
        return ders, nrm


def _period_box(face):
    """The face's ``ParameterRange``, widened to the full period in periodic directions
    (where the measure never clamps, as ``_clamp_uv``)."""
    s, box = face.Surface, list(face.ParameterRange)
    for k, periodic in ((0, s.isUPeriodic()), (1, s.isVPeriodic())):
        if periodic:
            box[2 * k:2 * k + 2] = s.bounds()[2 * k:2 * k + 2]
    return box


def _kernel_faces(faces, cache):
    """KernelFace of each face, reusing ``cache`` (dict) for faces seen before."""
    out = []
    for f in faces:
        key = (f.hashCode(), f.Orientation)
        if key not in cache:
            cache[key] = KernelFace(f)
        out.append(cache[key])
    return out


def nearest_fill(kfaces, pts, size):
    """Nearest fill face, distance, partials and oriented normals for each point.

    Returns
    -------
    idx : ndarray of int, shape (m,)
    dist : ndarray, shape (m,)
    ders : ndarray, shape (m, 3, 3, 3)
    normals : ndarray, shape (m, 3)
    """
    m = len(pts)
    idx, dist = np.zeros(m, int), np.full(m, np.inf)
    ders, nrm = np.zeros((m, 3, 3, 3)), np.full((m, 3), np.nan)
    for j, kf in enumerate(kfaces):
        d, jet, n = kf.nearest(pts, size)
        better = d < dist
        idx[better], dist[better], ders[better], nrm[better] = j, d[better], jet[better], n[better]
    return idx, dist, ders, nrm


# -- per-edge measurement ----------------------------------------------------
def _measure_edges(pairs, kfill, n, size, cache):
    """Raw per-sample data of each hole edge (orientation not yet decided)."""
    samples = [edge_samples(e, n) for e, _ in pairs]
    idx, dist, jet_fill, n_fill = nearest_fill(kfill, np.concatenate([s[1] for s in samples]),
                                               size)
    raw = []
    for k, ((e, f), (t, pts, tan)) in enumerate(zip(pairs, samples)):
        jet_nb, n_nb = _kernel_faces([f], cache)[0].on_face(e, t, pts, size)
        a, b = e.ParameterRange
        mid = (t >= a + 0.1 * (b - a)) & (t <= b - 0.1 * (b - a))
        sl = slice(k * n, (k + 1) * n)
        raw.append(dict(t=t, tan=tan, n_nb=n_nb, jet_nb=jet_nb, idx=idx[sl], g0=dist[sl],
                        n_fill=n_fill[sl], jet_fill=jet_fill[sl], mid=mid))
    return raw


def _measure_edge(edge, nb_face, faces, n, size):
    """Raw per-sample data of one hole edge (kept for bench/charts.py)."""
    cache = {}
    return _measure_edges([(edge, nb_face)], _kernel_faces(faces, cache), n, size, cache)[0]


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


def face_pole_spread(face, rings=POLE_RINGS, directions=64, kface=None):
    """Pole spread (see :func:`analysis.pole_spread`) of a Part face, or None if no pole.

    Curvatures from the kernel form's exact partials (``kface``, a
    :class:`KernelFace` of ``face``, built if not given); length scale the
    face's bounding-box diagonal.
    """
    if _bspline(face) is None:
        return None
    surf = (kface or KernelFace(face)).surface
    if surf is None:
        return None
    size = float(face.BoundBox.DiagonalLength)
    side = analysis.pole_side(surf.points)
    if side is None:
        return None
    per = surf.periodic_v if side[0] == "u" else surf.periodic_u
    pts = surf.points
    pole = {"u0": pts[0], "u1": pts[-1], "v0": pts[:, 0], "v1": pts[:, -1]}[side][0]
    local = analysis.translated(surf, -pole)      # pole at the origin: no cancellation
    out = {"side": side, "rings": {}}
    for r in rings:
        uv = analysis.ring_parameters(side, r, surf.domain_u, surf.domain_v, directions, per)
        out["rings"][r] = analysis.ring_spread(local.derivatives(uv[:, 0], uv[:, 1], 2), size)
    out["spread_rel"] = {r: max(d["K_spread_rel"], d["H_spread_rel"])
                         for r, d in out["rings"].items()}
    return out


def _touches(probes, face, tol):
    """True if every probe (FreeCAD.Vector) is within ``tol`` of ``face`` (box test first)."""
    import Part
    box = face.BoundBox
    box.enlarge(tol)
    if not all(box.isInside(p) for p in probes):
        return False
    return max(Part.Vertex(p).distToShape(face)[0] for p in probes) <= tol


def inner_edges(faces, signs, samples, size, kfaces=None):
    """G0/G1 between adjacent fill faces along the edges they share (geometrically)."""
    import FreeCAD
    kfaces = kfaces or _kernel_faces(faces, {})
    tol = INNER_EDGE_RTOL * size
    result = []
    for i, fi in enumerate(faces):
        for e in fi.Edges:
            if e.Degenerated or e.Length <= tol:
                continue
            a, b = e.ParameterRange
            probes = [FreeCAD.Vector(*_vec(e.valueAt(a + s * (b - a)))) for s in (.25, .5, .75)]
            for j in range(i + 1, len(faces)):
                if not _touches(probes, faces[j], tol):
                    continue
                _, pts, _ = edge_samples(e, samples)
                ni = kfaces[i].nearest(pts, size)[2] * signs[i]
                d, _, nj = kfaces[j].nearest(pts, size)
                g1 = analysis.angle_deg(ni, nj * signs[j])
                result.append(dict(faces=(i, j), g0_max=_nanmax(d), g1_max_deg=_nanmax(g1),
                                   samples=samples))
    return result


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
    e, f, g = (np.einsum("ij,ij->i", a, b) for a, b in ((su, su), (su, sv), (sv, sv)))
    tr, det = e + g, np.maximum(e * g - f * f, 0.0)
    disc = np.sqrt(np.maximum(tr * tr / 4 - det, 0.0))
    lmax, lmin = tr / 2 + disc, np.maximum(tr / 2 - disc, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(lmax > 0, np.sqrt(lmin / lmax), 0.0)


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
        ``truth_max`` (None without truth), ``occ_fallbacks`` (edge samples
        measured by OCC because the kernel projection failed; a diagnostic).
    """
    faces = _as_faces(faces)
    pairs = _check_hole(hole)
    samples = int(samples)
    if samples < 3:
        raise PolarFillError(f"samples={samples} is too few; use 101 or more")
    size = hole_size(pairs)
    cache = {}
    kfill = _kernel_faces(faces, cache)
    raw = _measure_edges(pairs, kfill, samples, size, cache)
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
    poles = {i: ps for i, ps in enumerate(face_pole_spread(f, kface=kf)
                                          for f, kf in zip(faces, kfill)) if ps}
    inner = inner_edges(faces, signs, samples, size, kfill) if len(faces) > 1 else []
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
        truth_max=truth_distance(faces, truth, kfaces=kfill, size=size)
        if truth is not None else None,
        occ_fallbacks=sum(kf.fallbacks for kf in cache.values()))
