"""Kernel NURBS form of a Part face, for vectorised closest points and partials.

Every fill face and every neighbour face is converted once to its exact
kernel NURBS form (``convert.surface_from_part``, via ``to_bspline_surface``
for analytic surfaces, whose NURBS parameterisation differs from OCC's).
Closest points: nearest point of a coarse parameter grid, then projected
Newton on the kernel surface, clamped to the box
(:func:`analysis.closest_points`); partials to order 2 from
``Surface.derivatives``.  OCC (:mod:`.metrics_part`) only where Newton does
not converge or for faces without a NURBS form.
"""
import numpy as np

from .. import analysis
from ..nurbs.tolerances import DERIVATIVE_RTOL, JACOBIAN_RTOL, PROJECT_RTOL, VERTEX_RTOL
from .metrics_part import _nearest_on_face, face_normals, neighbour_uv, surface_jet

#: Bounds of the start grid (points per direction) of the Newton projection;
#: within them the grid has 2 n + 1 points for n control points.
START_GRID_MIN, START_GRID_MAX = 17, 97
#: Probes per direction voting the sign of a kernel face's normal vs ``normalAt``.
SIGN_PROBES = 3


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
    exact : bool
        The kernel form is the surface itself; False for ``Part.OffsetSurface``,
        whose ``toNurbs`` is an approximation (its normal curvature off by ~1e-2
        relative on the offset sheet of test_offset_partials): :meth:`on_face`
        then measures on the Part surface (exact partials, ``jet_offset``).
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
        self.exact = not isinstance(s, Part.OffsetSurface)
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
        lo, hi, _ = analysis.parameter_box(self.surface, self.box)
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
        uv, ders, dist, ok = self._newton(pts, size, centres=False)
        if not ok.all():   # e.g. stalled at a pole: again from the grid's cell centres
            bad = np.flatnonzero(~ok)
            uv[bad], ders[bad], dist[bad], ok[bad] = self._newton(pts[bad], size, centres=True)
        return dist, ders, self.normals(ders), ok, uv

    def _newton(self, pts, size, centres):
        """Newton from the nearest start-grid node (or cell centre), with the partials there.

        A run that converges to a stationary point farther from the point than
        its start node (it left the start's basin, e.g. through the singular
        corner of a polar cap) has not found the closest point: ``ok`` is
        False there, like for a run that did not converge.

        Returns
        -------
        uv : ndarray, shape (m, 2)
        ders : ndarray, shape (m, 3, 3, 3), partials to order 2 at uv
        dist : ndarray, shape (m,), distance of each point from S(uv)
        ok : ndarray of bool, shape (m,)
        """
        uv0 = analysis.grid_start(self.surface, pts, self.box, self.grid, centres=centres)
        d0 = np.linalg.norm(self.surface.derivatives(uv0[:, 0], uv0[:, 1], 0)[:, 0, 0] - pts,
                            axis=1)
        uv, ok = analysis.closest_points(self.surface, pts, uv0, self.box, PROJECT_RTOL * size)
        ders = self.surface.derivatives(uv[:, 0], uv[:, 1], 2)
        dist = np.linalg.norm(ders[:, 0, 0] - pts, axis=1)
        return uv, ders, dist, ok & (dist <= d0 + PROJECT_RTOL * size)

    def normals(self, ders):
        """Unit normals (m, 3) oriented like ``face.normalAt``; NaN where a first
        partial vanishes (``|S_u| <= DERIVATIVE_RTOL * scale``), as OCC refuses them."""
        nrm = analysis.unit_normal(ders) * self.sign
        flat = np.linalg.norm(ders[:, [1, 0], [0, 1]], axis=2) <= DERIVATIVE_RTOL * self.scale
        nrm[flat.any(axis=1) | (analysis.jacobian_ratio(ders) < JACOBIAN_RTOL)] = np.nan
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
        # a singular point of the parameterisation is one whichever path found it
        fell = ~ok & (analysis.jacobian_ratio(ders) < JACOBIAN_RTOL)
        nrm[fell] = np.nan
        return dist, ders, nrm

    def on_face(self, edge, t, pts, size):
        """Partials (m, 3, 3, 3) and oriented normals (m, 3) at edge samples lying on the face.

        Kernel projection; where it fails or lands off the point (more than
        ``VERTEX_RTOL * size``) the Part path of :func:`neighbour_uv`; everywhere
        the Part path for a face whose kernel form is not exact (``exact``).
        """
        if not self.exact:
            uv = neighbour_uv(self.face, edge, t, pts, size)
            return surface_jet(self.face.Surface, uv), face_normals(self.face, uv)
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
