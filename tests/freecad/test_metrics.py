"""Continuity metrics on Part faces: agreement with brute force, exact caps, failures."""
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)

import math  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402
import Part  # noqa: E402
from FreeCAD import Vector as V  # noqa: E402

from freecad_polarfill import analysis  # noqa: E402
from freecad_polarfill.errors import PolarFillError  # noqa: E402
from freecad_polarfill.freecad import metrics  # noqa: E402

R = 10.0
HALF = 4.0                      # half-width of the square / radius of the round hole
Z_B = math.sqrt(R * R - HALF * HALF)   # height of the round hole's rim


def _sphere_face():
    return Part.makeSphere(R).Faces[0]


def _hole_pairs(holed, radius):
    """(edge, face) pairs of the hole: the rim edges (circles not of radius R)."""
    nb = holed.Faces[0]
    return [(e, nb) for e in nb.Edges
            if not e.Degenerated and abs(e.Curve.Radius - radius) > 1e-9]


@pytest.fixture(scope="module")
def square():
    """Sphere with a 4-gon hole (box cut) at the top, the cap and the hole pairs."""
    box = Part.makeBox(2 * HALF, 2 * HALF, 2 * R, V(-HALF, -HALF, 0))
    holed = _sphere_face().cut(box)
    cap = _sphere_face().common(box)
    return holed, cap, _hole_pairs(holed, R)


@pytest.fixture(scope="module")
def round_hole():
    """Sphere with a round hole of radius HALF at the top."""
    cyl = Part.makeCylinder(HALF, 2 * R, V(0, 0, 0), V(0, 0, 1))
    holed = _sphere_face().cut(cyl)
    cap = _sphere_face().common(cyl)
    return holed, cap, _hole_pairs(holed, R)


@pytest.fixture(scope="module")
def filling(square):
    """FreeCAD's Surface::Filling of the square hole, G1 to the sphere."""
    holed, _, pairs = square
    doc = FreeCAD.newDocument("metrics_filling")
    feat = doc.addObject("Part::Feature", "Holed")
    feat.Shape = holed
    idx = [k for k, e in enumerate(holed.Edges) if any(e.isSame(h) for h, _ in pairs)]
    fill = doc.addObject("Surface::Filling", "Fill")
    fill.BoundaryEdges = [(feat, f"Edge{k + 1}") for k in idx]
    fill.BoundaryFaces = ["Face1"] * len(idx)
    fill.BoundaryOrder = [1] * len(idx)          # 1 = G1 in 0.20.2
    doc.recompute()
    shape = fill.Shape.copy()
    FreeCAD.closeDocument(doc.Name)
    assert shape.isValid() and len(shape.Faces) == 1
    return shape.Faces


# -- brute force: separate, simple code for the same definitions ---------------
def _unit(v):
    return v / np.linalg.norm(v)


def _np(v):
    return np.array([v.x, v.y, v.z])


def _normal(face, q):
    """Unit normal of a face at a point on it, from the cross product of partials."""
    u, v = face.Surface.parameter(q)
    n = _unit(np.cross(_np(face.Surface.getDN(u, v, 1, 0)), _np(face.Surface.getDN(u, v, 0, 1))))
    return -n if face.Orientation == "Reversed" else n


def _fd_curvature(surf, q, n, w, h):
    """Normal curvature in direction w by central differences of projected points."""
    wt = _unit(w - np.dot(w, n) * n)
    ks = []
    for s in (h, -h):
        x = surf.value(*surf.parameter(q + FreeCAD.Vector(*(s * wt))))
        d = _np(x - q)
        ks.append(2 * np.dot(d, n) / np.dot(d, wt) ** 2)
    return 0.5 * (ks[0] + ks[1])


def _brute(faces, pairs, samples=101):
    face = faces[0]
    # the surface over the face's parameter box (a Filling face's own edges are the
    # hole edges, so the distance to the trimmed face itself is zero by construction)
    box = face.Surface.toShape(*face.ParameterRange)
    size = Part.Compound([e for e, _ in pairs]).BoundBox.DiagonalLength
    rows = []
    for e, nb in pairs:
        a, b = e.ParameterRange
        for t in np.linspace(a, b, samples):
            p = e.valueAt(t)
            d, sol, _ = Part.Vertex(p).distToShape(box)
            q = sol[0][1]
            n_nb, n_f = _normal(nb, p), _normal(face, q)
            dt = 1e-6 * (b - a)
            tan = _unit(_np(e.valueAt(min(t + dt, b)) - e.valueAt(max(t - dt, a))))
            rows.append((d, n_nb, n_f, tan, p, q))
    sign = 1.0 if sum(np.sign(np.dot(r[1], r[2])) for r in rows) >= 0 else -1.0
    g0, g1, g2 = [], [], []
    for d, n_nb, n_f, tan, p, q in rows:
        n_f = sign * n_f
        g0.append(d)
        g1.append(math.degrees(math.atan2(np.linalg.norm(np.cross(n_f, n_nb)), np.dot(n_f, n_nb))))
        w = np.cross(n_nb, tan)
        k_nb = _fd_curvature(pairs[0][1].Surface, p, n_nb, w, 2e-3 * size)
        k_f = _fd_curvature(face.Surface, q, n_f, w, 2e-3 * size)
        g2.append(abs(k_f - k_nb) / max(abs(k_nb), 1 / size))
    return max(g0), max(g1), max(g2)


# -- (1) Surface::Filling: the metric agrees with brute force -------------------
def test_filling_agrees_with_brute_force(square, filling):
    holed, _, pairs = square
    rep = metrics.continuity(filling, pairs, shape=holed)
    g0, g1, g2 = _brute(filling, pairs)
    assert rep["g0_max"] > 1e-7 and rep["g1_max_deg"] > 1e-3 and rep["g2_max_rel"] > 1e-3
    assert rep["g0_max"] == pytest.approx(g0, rel=1e-2)
    assert rep["g1_max_deg"] == pytest.approx(g1, rel=1e-2)
    assert rep["g2_max_rel"] == pytest.approx(g2, rel=1e-2)
    assert len(rep["edges"]) == len(pairs) == 5
    assert {d["face"] for d in rep["edges"]} == {"Face1"}
    assert all(d["name"].startswith("Edge") and d["samples"] == 101 for d in rep["edges"])
    assert rep["valid"] is True and rep["min_weight"] == pytest.approx(1.0)
    # hole bounding box: [-4, 4]^2 in x, y; z from the corners' to the edge midpoints' height
    dz = Z_B - math.sqrt(R * R - 2 * HALF * HALF)
    assert rep["size"] == pytest.approx(math.sqrt(2 * (2 * HALF) ** 2 + dz * dz), rel=1e-6)


# -- (2) exact spherical caps: rounding level ---------------------------------
@pytest.mark.parametrize("case", ["square", "round_hole"])
def test_exact_cap_is_g2(case, request):
    holed, cap, pairs = request.getfixturevalue(case)
    rep = metrics.continuity(cap.Faces, pairs, truth=_sphere_face().Surface, samples=121)
    assert rep["g0_max"] < 1e-7
    assert rep["g1_max_deg"] < 1e-5
    assert rep["g2_max_rel"] < 1e-5 and rep["g2_mid80_max_rel"] < 1e-5
    assert rep["truth_max"] < 1e-7
    assert rep["reversed"] == [] and rep["valid"] is True
    assert rep["min_weight"] is None            # a Part.Sphere, not a B-spline
    assert all(d["samples"] == 121 for d in rep["edges"])


def test_truth_of_filling_is_measured(square, filling):
    _, _, pairs = square
    rep = metrics.continuity(filling, pairs, truth=_sphere_face(), samples=21)
    # the plate is not a sphere: a measurable but small deviation
    assert 1e-5 < rep["truth_max"] < 1e-1


# -- (3) the metric can fail ----------------------------------------------------
def test_displaced_cap_shows_the_gap(round_hole):
    _, cap, pairs = round_hole
    moved = cap.Faces[0].copy()
    moved.translate(V(0, 0, 0.3))
    rep = metrics.continuity([moved], pairs)
    # nearest point of the raised cap to the old rim is its own rim, 0.3 above
    assert rep["g0_max"] == pytest.approx(0.3, rel=1e-6)


def test_mirrored_cap_shows_angle_and_curvature(round_hole):
    _, cap, pairs = round_hole
    dent = cap.Faces[0].mirror(V(0, 0, Z_B), V(0, 0, 1))
    rep = metrics.continuity(dent.Faces, pairs)
    assert rep["g0_max"] < 1e-7
    # tangent planes differ by twice the rim's polar angle
    assert rep["g1_max_deg"] == pytest.approx(2 * math.degrees(math.asin(HALF / R)), rel=1e-6)
    # normal curvature +1/R against -1/R: |2/R| / (1/R)
    assert rep["g2_max_rel"] == pytest.approx(2.0, rel=1e-6)


def test_reversed_face_is_flagged_not_hidden(round_hole):
    _, cap, pairs = round_hole
    rev = cap.Faces[0].reversed()
    rep = metrics.continuity([rev], pairs)
    assert rep["reversed"] == [0]
    assert rep["g1_max_deg"] < 1e-5 and rep["g2_max_rel"] < 1e-5


# -- inner edges, pole spread, bad input ---------------------------------------
def _split_cap(cap, lift=0.0):
    half = Part.makeBox(2 * R, 4 * R, 4 * R, V(0, -2 * R, -2 * R))
    a, b = cap.Faces[0].common(half).Faces[0], cap.Faces[0].cut(half).Faces[0]
    if lift:
        b = b.copy()
        b.translate(V(0, 0, lift))
    return [a, b]


def test_inner_edges_between_patches(round_hole):
    _, cap, pairs = round_hole
    rep = metrics.continuity(_split_cap(cap), pairs, samples=41)
    assert len(rep["inner_edges"]) >= 1
    assert all(d["faces"] == (0, 1) for d in rep["inner_edges"])
    assert rep["g0_inner_max"] < 1e-7 and rep["g1_inner_max_deg"] < 1e-5
    assert rep["g1_max_deg"] < 1e-5
    lifted = metrics.continuity(_split_cap(cap, lift=0.02), pairs, samples=41)
    assert len(lifted["inner_edges"]) == len(rep["inner_edges"])
    assert 0.01 < lifted["g0_inner_max"] <= 0.02 + 1e-9


def test_pole_spread_of_nurbs_sphere():
    face = Part.makeSphere(R).toNurbs().Faces[0]
    assert face.Surface.TypeId == "Part::GeomBSplineSurface"
    ps = metrics.face_pole_spread(face)
    assert ps is not None and ps["side"] in ("u0", "u1", "v0", "v1")
    for r in metrics.POLE_RINGS:
        ring = ps["rings"][r]
        assert ring["scale"] == pytest.approx(1 / R, rel=1e-6)
        assert ps["spread_rel"][r] < 1e-6


def test_bad_input_raises():
    with pytest.raises(PolarFillError, match="pairs"):
        metrics.continuity([_sphere_face()], [_sphere_face()])
    with pytest.raises(PolarFillError, match="no edges"):
        metrics.continuity([_sphere_face()], [])


# -- the vectorised kernel path: agreement with OCC, no fallbacks, speed ---------
def test_kernel_path_needs_no_occ_fallback(square, round_hole, filling):
    holed, cap, pairs = square
    for faces, hole in ((filling, pairs), (cap.Faces, pairs), (round_hole[1].Faces, round_hole[2]),
                        (_split_cap(round_hole[1]), round_hole[2])):
        rep = metrics.continuity(faces, hole, samples=41)
        assert rep["occ_fallbacks"] == 0


def test_kernel_projection_matches_occ_on_bspline_and_analytic(square, filling):
    """KernelFace.nearest (Newton on the exact NURBS form) against OCC's projection
    (Surface.parameter) with getDN partials and normalAt, on seeded points near the faces."""
    rng = np.random.default_rng(21)
    holed, cap, pairs = square
    for face in (filling[0], cap.Faces[0]):
        kf = metrics.KernelFace(face)
        assert kf.surface is not None and kf.same == (face.Surface.TypeId ==
                                                    "Part::GeomBSplineSurface")
        u0, u1, v0, v1 = face.ParameterRange
        uv = np.column_stack([rng.uniform(u0, u1, 25), rng.uniform(v0, v1, 25)])
        base = metrics.surface_jet_points(face.Surface, uv)
        pts = base + 0.05 * rng.normal(size=base.shape)
        d, ders, nrm = kf.nearest(pts, 2 * R)
        occ = [metrics._nearest_on_face(face, FreeCAD.Vector(*p)) for p in pts]
        occ_d, occ_uv = np.array([o[0] for o in occ]), np.array([o[1] for o in occ])
        # OCC projects on the whole surface and clamps afterwards; Newton minimises on
        # the box: never farther, and the same where OCC's foot is inside the box
        assert np.all(d <= occ_d + 1e-12)
        inside = ((occ_uv[:, 0] > u0) & (occ_uv[:, 0] < u1) & (occ_uv[:, 1] > v0)
                  & (occ_uv[:, 1] < v1))
        assert inside.sum() >= 15
        np.testing.assert_allclose(d[inside], occ_d[inside], rtol=1e-7, atol=1e-12)
        d, ders, nrm, occ_uv = d[inside], ders[inside], nrm[inside], occ_uv[inside]
        np.testing.assert_allclose(nrm, metrics.face_normals(face, occ_uv), atol=1e-7)
        # curvature is parameterisation-free: compare in a seeded tangent direction
        w = rng.normal(size=(len(d), 3))
        k_kernel = metrics.analysis.normal_curvature(ders, nrm, w)
        k_occ = metrics.analysis.normal_curvature(metrics.surface_jet(face.Surface, occ_uv),
                                                  nrm, w)
        np.testing.assert_allclose(k_kernel, k_occ, rtol=1e-6, atol=1e-9)
        assert kf.fallbacks == 0


def test_continuity_is_fast(filling, square):
    """5 edges x 101 samples on a Filling face: was ~12 s with per-point OCC projections."""
    import time
    t0 = time.perf_counter()
    rep = metrics.continuity(filling, square[2])
    assert time.perf_counter() - t0 < 3.0
    assert rep["occ_fallbacks"] == 0


def test_pole_spread_uses_the_pole_centred_net():
    """Pole far from the origin: without centring, rounding of the large coincident
    poles (times large basis derivatives) dominates the r = 1e-4 ring."""
    face = Part.makeSphere(R, V(300.0, -200.0, 100.0)).toNurbs().Faces[0]
    ps = metrics.face_pole_spread(face)
    for r in metrics.POLE_RINGS:
        assert ps["rings"][r]["scale"] == pytest.approx(1 / R, rel=1e-6)
        assert ps["spread_rel"][r] < 1e-10      # uncentred: ~3e-8 at r = 1e-4


def test_jacobian_ratio_flags_singular_parameterisation():
    """A sample where |S_u| << |S_v| (a polar cap's corner) is singular; a regular one is not."""
    import numpy as np
    from freecad_polarfill.freecad.metrics import jacobian_ratio
    ders = np.zeros((3, 3, 3, 3))
    ders[:, 1, 0] = [[2e-6, 0, 0], [1, 0, 0], [1, 1, 0]]
    ders[:, 0, 1] = [[0, 4, 0], [0, 2, 0], [1, 1 + 1e-9, 0]]
    r = jacobian_ratio(ders)
    assert r[0] < 1e-6 and abs(r[1] - 0.5) < 1e-12 and r[2] < 1e-8


def _three_patches(cap):
    """The round cap cut into three faces by two planes x = -2 and x = 2."""
    left = Part.makeBox(4 * R, 4 * R, 4 * R, V(-4 * R - 2.0, -2 * R, -2 * R))
    right = Part.makeBox(4 * R, 4 * R, 4 * R, V(2.0, -2 * R, -2 * R))
    face = cap.Faces[0]
    return [face.common(left).Faces[0], face.cut(left).cut(right).Faces[0],
            face.common(right).Faces[0]]


def test_inner_edges_batched_equal_one_pair_at_a_time(round_hole):
    _, cap, pairs = round_hole
    faces = _three_patches(cap)
    size = metrics.hole_size(pairs)
    kf = metrics._kernel_faces(faces, {})
    signs = np.array([1.0, -1.0, 1.0])
    shared = metrics.shared_edges(faces, 31, size)
    assert sorted((i, j) for i, j, _ in shared) == [(0, 1), (1, 2)]
    inner = metrics.inner_edges(faces, signs, 31, size, kf)
    for d, (i, j, pts) in zip(inner, shared):
        dist, _, nj = kf[j].nearest(pts, size)
        g1 = analysis.angle_deg(kf[i].nearest(pts, size)[2] * signs[i], nj * signs[j])
        assert d["faces"] == (i, j) and d["samples"] == 31
        assert d["g0_max"] == np.max(dist) and d["g1_max_deg"] == np.max(g1)
        assert d["g0_max"] < 1e-7 and abs(d["g1_max_deg"] - 180.0) < 1e-5   # sign -1 on face 1


def test_former_metrics_names_stay_importable():
    from freecad_polarfill.freecad import (metrics_edges, metrics_faces, metrics_kernel,
                                           metrics_part, metrics_truth)
    for mod in (metrics_edges, metrics_faces, metrics_kernel, metrics_part, metrics_truth):
        for name, obj in vars(mod).items():
            if callable(obj) and getattr(obj, "__module__", "") == mod.__name__:
                assert getattr(metrics, name) is obj, name
    assert metrics.jacobian_ratio is analysis.jacobian_ratio
    assert metrics.POLE_RINGS == analysis.POLE_RINGS and metrics.analysis is analysis


def _bench_hole(name):
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).parents[2] / "bench"))
    import cases
    case = next(c for c in cases.all_cases() if c[0] == name)
    from freecad_polarfill import api
    return api.find_holes(case[1])[0]


def test_polar_corner_samples_are_singular_not_measured():
    """A polar cap's corners are singular points (DESIGN.md): the end samples of
    each edge are skipped there, and only they; G2 holds up to them."""
    from freecad_polarfill import api
    hole = _bench_hole("conic_hole")
    r = api.fill_hole(hole, method="polar")
    rep = api.continuity(r.faces, hole)
    assert [e["singular"] for e in rep["edges"]] == [2, 2, 2, 2]
    assert rep["g2_max_rel"] < 1e-3 and rep["g1_max_deg"] < 1e-4


def test_projection_that_leaves_its_start_basin_is_not_trusted():
    """Newton that ends farther from a point than its start node is rejected
    (then OCC measures the point): the mixed creased hole's polar cap at 41
    samples per edge once reported G0 = 0.97 there for a point on the cap."""
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
    import _robust_checks as rc
    import test_robustness_faces as trf
    from freecad_polarfill import api
    hole = rc.inner_hole(trf.cylinder_revolution_cone())
    r = api.fill_hole(hole, method="polar")
    rep = api.continuity(r.faces, hole, samples=41)
    assert rep["g0_max"] < 1e-7 * rep["size"]
    kf = metrics.KernelFace(r.faces[0])
    pts = np.concatenate([metrics.edge_samples(e, 41)[1] for e, _ in hole])
    dist, _, _, ok, _ = kf.project(pts, rep["size"])
    assert np.all(dist[ok] < 1e-7 * rep["size"])
