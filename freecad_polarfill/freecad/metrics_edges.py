"""G0/G1/G2 per hole edge and G0/G1 along inner edges between fill faces.

*Orientation rule*: the sign of each fill face's normal is decided **once per
face**, by the majority of ``sign(n_fill . n_neighbour)`` over all hole-edge
samples that fall on that face; the face is then compared with that one sign
everywhere.  G2 (Pegna-Wolter): ``w = N x T``, normal curvatures of both
surfaces in direction ``w`` from the exact second partials
(:func:`analysis.normal_curvature`), ``g2_rel`` by :func:`analysis.g2_relative`.
"""
import numpy as np

from .. import analysis
from ..nurbs.tolerances import CORNER_JACOBIAN_RTOL
from .metrics_kernel import _kernel_faces, nearest_fill
from .metrics_part import _vec, edge_samples

#: Fraction of ``size`` under which an edge of one fill face counts as lying on
#: another (loose on purpose: a gap between patches is measured, not hidden).
INNER_EDGE_RTOL = 1e-2


def _measure_edges(pairs, kfill, n, size, cache):
    """Raw per-sample data of each hole edge (orientation not yet decided).

    Returns a list (one per pair) of dicts of per-sample arrays: ``t`` (n,),
    ``tan``, ``n_nb``, ``n_fill`` (n, 3), ``jet_nb``, ``jet_fill`` (n, 3, 3, 3),
    ``idx`` (nearest fill face), ``g0`` (n,), ``mid`` (bool, the middle 80 %).
    """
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
    """G0, G1 (degrees), G2 (relative) per sample, each (n,), of one edge's raw data,
    given the fill faces' orientation signs.

    G1 and G2 are NaN (a ``singular`` sample) at an edge end where the fill's
    parameterisation is (nearly) singular: a polar cap's corner is a singular
    point by construction (DESIGN.md), and a sample there that the G0 error
    puts a little off it has a Jacobian ratio r of ~1e-5, where an error e of
    the construction in S_uu . n reaches the normal curvature as e / r^2.  With
    the corner's quintic speed the ratio stays under CORNER_JACOBIAN_RTOL only
    within ~1e-6 of the side length of the corner (h ~ 10 s^3, r ~ 30 s^2), so
    no sample but the corner itself is dropped.
    """
    nf = r["n_fill"] * signs[r["idx"]][:, None]
    g1 = analysis.angle_deg(nf, r["n_nb"])
    w = np.cross(r["n_nb"], r["tan"])
    k_nb = analysis.normal_curvature(r["jet_nb"], r["n_nb"], w)
    k_fill = analysis.normal_curvature(r["jet_fill"], nf, w)
    g2 = analysis.g2_relative(k_fill, k_nb, size)
    corner = np.zeros(len(g1), bool)
    corner[[0, -1]] = True
    corner &= analysis.jacobian_ratio(r["jet_fill"]) < CORNER_JACOBIAN_RTOL
    g1[corner] = g2[corner] = np.nan
    return r["g0"], g1, g2


def _touches(probes, face, tol):
    """True if every probe (FreeCAD.Vector) is within ``tol`` of ``face`` (box test first)."""
    import Part
    box = face.BoundBox
    box.enlarge(tol)
    if not all(box.isInside(p) for p in probes):
        return False
    return max(Part.Vertex(p).distToShape(face)[0] for p in probes) <= tol


def shared_edges(faces, samples, size):
    """Edges of fill face i lying on fill face j > i (geometrically, within
    ``INNER_EDGE_RTOL * size``), as a list of (i, j, points (samples, 3))."""
    import FreeCAD
    tol = INNER_EDGE_RTOL * size
    shared = []
    for i, fi in enumerate(faces):
        for e in fi.Edges:
            if e.Degenerated or e.Length <= tol:
                continue
            a, b = e.ParameterRange
            probes = [FreeCAD.Vector(*_vec(e.valueAt(a + s * (b - a)))) for s in (.25, .5, .75)]
            for j in range(i + 1, len(faces)):
                if _touches(probes, faces[j], tol):
                    shared.append((i, j, edge_samples(e, samples)[1]))
    return shared


def inner_edges(faces, signs, samples, size, kfaces=None):
    """G0/G1 between adjacent fill faces along the edges they share (:func:`shared_edges`).

    The samples of all shared edges are measured together, one
    :meth:`KernelFace.nearest` call per fill face.  G0 is the distance of
    face i's edge samples to face j, G1 the angle of the two oriented normals.

    Returns a list of dicts ``faces`` (i, j), ``g0_max``, ``g1_max_deg``, ``samples``.
    """
    kfaces = kfaces or _kernel_faces(faces, {})
    shared = shared_edges(faces, samples, size)
    if not shared:
        return []
    pts = np.concatenate([p for _, _, p in shared])
    side_i = np.repeat([i for i, _, _ in shared], samples)
    side_j = np.repeat([j for _, j, _ in shared], samples)
    dist, n_i, n_j = np.empty(len(pts)), np.empty((len(pts), 3)), np.empty((len(pts), 3))
    for f in np.union1d(side_i, side_j):
        sel = np.flatnonzero((side_i == f) | (side_j == f))
        d, _, nrm = kfaces[f].nearest(pts[sel], size)
        on_i, on_j = side_i[sel] == f, side_j[sel] == f
        n_i[sel[on_i]] = nrm[on_i] * signs[f]
        n_j[sel[on_j]], dist[sel[on_j]] = nrm[on_j] * signs[f], d[on_j]
    g1 = analysis.angle_deg(n_i, n_j)
    return [dict(faces=(i, j), g0_max=analysis.nanmax(dist[k * samples:(k + 1) * samples]),
                 g1_max_deg=analysis.nanmax(g1[k * samples:(k + 1) * samples]), samples=samples)
            for k, (i, j, _) in enumerate(shared)]
