"""Exact Part <-> kernel conversion: round trips, periodic storage, helpers."""
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)

import os  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402
import Part  # noqa: E402

sys.path.insert(0, os.path.dirname(__file__))
import _random_splines as rs  # noqa: E402

from freecad_polarfill.errors import KernelError  # noqa: E402
from freecad_polarfill.freecad import convert  # noqa: E402
from freecad_polarfill.nurbs import Curve  # noqa: E402

KINDS = [(p, per, rat) for p in range(1, 8) for per in (False, True) for rat in (False, True)]


def _ulps(a, b):
    """Distance of two float arrays in units of the last place of the larger."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return np.abs(a - b) / np.spacing(np.maximum(np.abs(a), np.abs(b)) + 1e-300)


def _poles(g):
    return np.array(convert._vec_array(g.getPoles()))


def _assert_same_curve_data(b1, b2, rational):
    assert b2.Degree == b1.Degree
    assert b2.isPeriodic() == b1.isPeriodic()
    assert b2.isRational() == b1.isRational()
    assert b2.getKnots() == b1.getKnots()
    assert b2.getMultiplicities() == b1.getMultiplicities()
    assert b2.getWeights() == b1.getWeights()
    if rational:       # (w x) / w: 1 ulp at most (module docstring)
        assert _ulps(_poles(b1), _poles(b2)).max() <= 1.0
    else:
        assert np.array_equal(_poles(b1), _poles(b2))


@pytest.mark.parametrize("degree,periodic,rational", KINDS)
def test_curve_round_trip_part_kernel_part(degree, periodic, rational):
    rng = np.random.default_rng(1000 + 4 * degree + 2 * periodic + rational)
    for _ in range(3):
        bc = rs.random_curve(rng, degree, periodic, rational)
        c = convert.curve_from_part(bc)
        assert (c.degree, c.periodic, c.rational, c.dim) == (degree, periodic, rational, 3)
        assert c.n_ctrl == bc.NbPoles
        assert c.domain == (bc.FirstParameter, bc.LastParameter)
        _assert_same_curve_data(bc, convert.curve_to_part(c), rational)


@pytest.mark.parametrize("degree,periodic,rational", KINDS)
def test_curve_round_trip_kernel_part_kernel(degree, periodic, rational):
    rng = np.random.default_rng(2000 + 4 * degree + 2 * periodic + rational)
    c = convert.curve_from_part(rs.random_curve(rng, degree, periodic, rational))
    c2 = convert.curve_from_part(convert.curve_to_part(c))
    assert (c2.degree, c2.periodic, c2.rational) == (c.degree, c.periodic, c.rational)
    assert np.array_equal(c2.knots, c.knots)
    assert np.array_equal(c2.cpw[:, 3], c.cpw[:, 3])
    if rational:
        assert _ulps(c2.cpw, c.cpw).max() <= 2.0
    else:
        assert np.array_equal(c2.cpw, c.cpw)


def test_periodic_knots_match_occ_knot_sequence_when_first_mult_is_one():
    # With m_0 = 1 OCC's KnotSequence is exactly the kernel's unwrapped vector.
    rng = np.random.default_rng(7)
    for degree in (2, 3, 5):
        knots, _ = rs.random_knots(rng, degree, True)
        mults = [1] * len(knots)
        n = len(knots) - 1
        if n < degree + 1:
            continue
        bc = Part.BSplineCurve()
        bc.buildFromPolesMultsKnots([FreeCAD.Vector(*p) for p in rng.normal(size=(n, 3)).tolist()],
                                    mults, knots, True, degree, None)
        c = convert.curve_from_part(bc)
        assert np.allclose(c.knots, bc.KnotSequence, rtol=0, atol=1e-13)
        assert c.knots.size == n + 2 * degree + 1


def test_periodic_first_span_is_not_empty():
    # t_p is the last copy of k_0 (module docstring of convert).
    rng = np.random.default_rng(8)
    for _ in range(10):
        degree = int(rng.integers(2, 6))
        bc = rs.random_curve(rng, degree, True, False)
        c = convert.curve_from_part(bc)
        p, m0 = degree, bc.getMultiplicities()[0]
        assert c.knots[p + 1] > c.knots[p]
        assert np.all(c.knots[p - m0 + 1:p + 1] == bc.getKnots()[0])
        assert c.knots[p + c.n_ctrl] == bc.getKnots()[-1]


def test_periodic_kernel_curve_with_empty_first_span_converts_with_rolled_poles():
    rng = np.random.default_rng(9)
    bc = Part.BSplineCurve()
    knots, mults, p = [0.4, 1.0, 2.2, 3.1, 4.0], [3, 1, 2, 1, 3], 3
    n = sum(mults) - 3
    bc.buildFromPolesMultsKnots([FreeCAD.Vector(*q) for q in rng.normal(size=(n, 3)).tolist()],
                                mults, knots, True, p, rng.uniform(0.5, 2, n).tolist())
    c = convert.curve_from_part(bc)
    period = c.period
    # shift the storage by one: t'_i = t_{i-1}, Q'_j = Q_{j-1}; t'_p == t'_{p+1}
    shifted_knots = np.concatenate([[c.knots[c.n_ctrl - 1] - period], c.knots[:-1]])
    shifted = Curve.from_homogeneous(p, shifted_knots, np.roll(c.cpw, 1, axis=0),
                                     True, True)
    assert shifted.knots[p] == shifted.knots[p + 1]
    t = np.linspace(0.4, 4.0, 37)
    assert np.abs(shifted(t) - c(t)).max() < 1e-12 * np.abs(c(t)).max()
    back = convert.curve_to_part(shifted)
    assert back.getKnots() == bc.getKnots()
    assert back.getMultiplicities() == bc.getMultiplicities()
    assert np.allclose(back.getWeights(), bc.getWeights(), rtol=1e-15, atol=0)
    assert _ulps(_poles(back), _poles(bc)).max() <= 1.0


def test_planar_curve_gets_z_zero_and_other_dimensions_raise():
    c2 = Curve(2, [0, 0, 0, 1, 1, 1], [[0, 0], [1, 2], [3, 1]], weights=[1, 0.5, 1])
    bc = convert.curve_to_part(c2)
    assert np.array_equal(_poles(bc)[:, 2], np.zeros(3))
    assert bc.value(0.3).distanceToPoint(FreeCAD.Vector(*c2([0.3])[0], 0)) < 1e-15
    c4 = Curve(1, [0, 0, 1, 1], [[0, 0, 0, 0], [1, 1, 1, 1]])
    with pytest.raises(KernelError, match="dimension 4"):
        convert.curve_to_part(c4)
    with pytest.raises(KernelError, match="Part.BSplineCurve"):
        convert.curve_from_part(Part.Circle())


def test_unclamped_open_curve_converts_exactly():
    rng = np.random.default_rng(11)
    bc = Part.BSplineCurve()
    knots = np.cumsum(rng.uniform(0.3, 1, 10)).tolist()
    bc.buildFromPolesMultsKnots([FreeCAD.Vector(*q) for q in rng.normal(size=(6, 3)).tolist()],
                                [1] * 10, knots, False, 3, None)
    c = convert.curve_from_part(bc)
    assert c.domain == (bc.FirstParameter, bc.LastParameter)
    t = np.linspace(*c.domain, 11)
    ref = np.array([tuple(bc.value(x)) for x in t])
    assert np.abs(c(t) - ref).max() < 1e-12 * np.abs(ref).max()
    _assert_same_curve_data(bc, convert.curve_to_part(c), False)


# -- to_bspline_curve / to_bspline_surface -------------------------------------
def test_to_bspline_curve_circle_arc_is_exact_and_keeps_end_parameters():
    circle = Part.Circle(FreeCAD.Vector(1, 2, 3), FreeCAD.Vector(0, 0, 1), 2.5)
    bc = convert.to_bspline_curve(circle, 0.3, 2.0)
    assert (bc.Degree, bc.isRational()) == (2, True)
    assert (bc.FirstParameter, bc.LastParameter) == (0.3, 2.0)
    c = convert.curve_from_part(bc)
    pts = c(np.linspace(0.3, 2.0, 201))
    r = np.linalg.norm(pts - [1, 2, 3], axis=1)
    assert np.abs(r - 2.5).max() < 1e-14 * 2.5 * 10
    assert np.abs(pts[:, 2] - 3).max() < 1e-14
    for t in (0.3, 2.0):
        assert np.linalg.norm(c([t])[0] - tuple(circle.value(t))) < 1e-14 * 10


def test_to_bspline_curve_full_circle_is_periodic_and_exact():
    circle = Part.Circle(FreeCAD.Vector(0, 0, 0), FreeCAD.Vector(0, 0, 1), 3.0)
    c = convert.curve_from_part(convert.to_bspline_curve(circle))
    assert c.periodic and c.rational and c.degree == 2
    t = np.linspace(*c.domain, 301)
    ders = c.evaluate(t, 2)
    assert np.abs(np.linalg.norm(ders[:, 0], axis=1) - 3.0).max() < 1e-13
    # curvature of a circle: |x' x x''| / |x'|^3 == 1 / r
    kappa = (np.linalg.norm(np.cross(ders[:, 1], ders[:, 2]), axis=1)
             / np.linalg.norm(ders[:, 1], axis=1) ** 3)
    assert np.abs(kappa - 1 / 3.0).max() < 1e-12


def test_to_bspline_curve_line_ellipse_and_bspline_segment():
    line = Part.Line(FreeCAD.Vector(0, 0, 0), FreeCAD.Vector(1, 2, 3))
    with pytest.raises(KernelError, match="infinite"):
        convert.to_bspline_curve(line)
    bl = convert.to_bspline_curve(line, -1.0, 2.0)
    for t in (-1.0, 0.5, 2.0):
        assert bl.value(t).distanceToPoint(line.value(t)) < 1e-14
    ell = Part.Ellipse(FreeCAD.Vector(0, 0, 0), 3.0, 1.0)
    c = convert.curve_from_part(convert.to_bspline_curve(ell, 0.2, 1.5))
    pts = c(np.linspace(0.2, 1.5, 101))
    assert np.abs((pts[:, 0] / 3.0) ** 2 + pts[:, 1] ** 2 - 1).max() < 1e-14 * 10
    rng = np.random.default_rng(12)
    src = rs.random_curve(rng, 4, False, True)
    a, b = src.FirstParameter, src.LastParameter
    seg = convert.to_bspline_curve(src, a + 0.25 * (b - a), a + 0.6 * (b - a))
    t = np.linspace(a + 0.25 * (b - a), a + 0.6 * (b - a), 13)
    ref = np.array([tuple(src.value(x)) for x in t])
    got = convert.curve_from_part(seg)(t)
    assert np.abs(got - ref).max() < 1e-12 * np.abs(ref).max()


def test_to_bspline_surface_quadrics_are_exact():
    cyl = Part.Cylinder()
    cyl.Radius = 2.0
    with pytest.raises(KernelError, match="infinite"):
        convert.to_bspline_surface(cyl)
    bs = convert.to_bspline_surface(cyl, (0.0, 2 * np.pi, -1.0, 2.0))
    assert bs.bounds() == pytest.approx((0.0, 2 * np.pi, -1.0, 2.0), abs=1e-15)
    uv = np.random.default_rng(13).uniform(0, 1, (50, 2)) * [2 * np.pi, 3.0] + [0, -1]
    pts = np.array([tuple(bs.value(u, v)) for u, v in uv])
    assert np.abs(np.hypot(pts[:, 0], pts[:, 1]) - 2.0).max() < 1e-14 * 10
    assert np.abs(pts[:, 2] - uv[:, 1]).max() < 1e-14 * 10
    sph = Part.Sphere()
    sph.Radius = 1.5
    bs = convert.to_bspline_surface(sph)
    u0, u1, v0, v1 = bs.bounds()
    uv = np.random.default_rng(14).uniform(0, 1, (50, 2)) * [u1 - u0, v1 - v0] + [u0, v0]
    pts = np.array([tuple(bs.value(u, v)) for u, v in uv])
    assert np.abs(np.linalg.norm(pts, axis=1) - 1.5).max() < 1e-14 * 10
    with pytest.raises(KernelError, match="Part surface"):
        convert.to_bspline_surface(Part.Circle())


# -- surfaces ------------------------------------------------------------------
SURFACE_KINDS = [(pu, pv, peru, perv, rat)
                 for pu, pv in ((1, 2), (3, 3), (5, 4), (7, 6))
                 for peru, perv in ((False, False), (True, False), (False, True), (True, True))
                 for rat in (False, True)]


def _assert_same_surface_data(b1, b2, rational):
    assert (b2.UDegree, b2.VDegree) == (b1.UDegree, b1.VDegree)
    assert (b2.isUPeriodic(), b2.isVPeriodic()) == (b1.isUPeriodic(), b1.isVPeriodic())
    assert (b2.isURational(), b2.isVRational()) == (b1.isURational(), b1.isVRational())
    assert b2.getUKnots() == b1.getUKnots() and b2.getVKnots() == b1.getVKnots()
    assert b2.getUMultiplicities() == b1.getUMultiplicities()
    assert b2.getVMultiplicities() == b1.getVMultiplicities()
    assert b2.getWeights() == b1.getWeights()
    if rational:
        assert _ulps(_poles(b1), _poles(b2)).max() <= 1.0
    else:
        assert np.array_equal(_poles(b1), _poles(b2))


@pytest.mark.parametrize("pu,pv,per_u,per_v,rational", SURFACE_KINDS)
def test_surface_round_trips(pu, pv, per_u, per_v, rational):
    rng = np.random.default_rng(6000 + 100 * pu + 10 * pv + 4 * per_u + 2 * per_v + rational)
    bs = rs.random_surface(rng, pu, pv, per_u, per_v, rational)
    s = convert.surface_from_part(bs)
    assert (s.degree_u, s.degree_v, s.periodic_u, s.periodic_v, s.rational) == \
        (pu, pv, per_u, per_v, rational)
    assert s.cpw.shape == (bs.NbUPoles, bs.NbVPoles, 4)
    assert s.domain_u + s.domain_v == tuple(bs.bounds())
    back = convert.surface_to_part(s)
    _assert_same_surface_data(bs, back, rational)
    s2 = convert.surface_from_part(back)
    assert np.array_equal(s2.knots_u, s.knots_u) and np.array_equal(s2.knots_v, s.knots_v)
    assert np.array_equal(s2.cpw[..., 3], s.cpw[..., 3])
    assert _ulps(s2.cpw, s.cpw).max() <= (2.0 if rational else 0.0)


def test_surface_pole_indexing_matches_occ():
    rng = np.random.default_rng(15)
    bs = rs.random_surface(rng, 3, 2, True, False, True)
    s = convert.surface_from_part(bs)
    i, j = 2, 1
    assert np.allclose(s.points[i, j], tuple(bs.getPole(i + 1, j + 1)), rtol=1e-15, atol=0)
    assert s.weights[i, j] == bs.getWeight(i + 1, j + 1)


def test_planar_surface_gets_z_zero_and_bad_input_raises():
    from freecad_polarfill.nurbs import Surface
    pts = np.array([[[0, 0], [0, 1]], [[1, 0], [1, 1.5]]], dtype=float)
    s = Surface(1, 1, [0, 0, 1, 1], [0, 0, 1, 1], pts)
    bs = convert.surface_to_part(s)
    assert np.array_equal(_poles(bs)[..., 2], np.zeros((2, 2)))
    assert bs.value(0.5, 0.5).distanceToPoint(FreeCAD.Vector(0.5, 0.625, 0)) < 1e-15
    with pytest.raises(KernelError, match="Part.BSplineSurface"):
        convert.surface_from_part(Part.Plane())
