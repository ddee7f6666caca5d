"""Engine continuity metrics: pole spread, weights, boundary deviation against jets."""
import math

import numpy as np
import pytest

from freecad_polarfill import analysis
from freecad_polarfill.errors import PolarFillError
from freecad_polarfill.nurbs import Curve, Surface

R = 3.0
EPS = np.finfo(float).eps


def _rounding(r):
    """Rounding floor of curvature on a ring at distance r from a pole: K and H divide
    by det I ~ r^2, so relative errors of order eps / r^2 are all one can ask."""
    return 100 * EPS / r ** 2
S2 = math.sqrt(0.5)
CIRCLE_KNOTS = [0, 0, 0, .25, .25, .5, .5, .75, .75, 1, 1, 1]
CIRCLE_XY = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]],
                     float)
CIRCLE_W = np.array([1, S2, 1, S2, 1, S2, 1, S2, 1])


def _hemisphere():
    """Exact rational upper hemisphere: the quarter-circle profile (pole -> equator)
    revolved by the 9-point circle (NURBS Book §8.5).  u: around, v: pole (v=0) to equator."""
    rho, z = np.array([0.0, R, R]), np.array([R, R, 0.0])
    wv = np.array([1.0, S2, 1.0])
    pts = np.empty((9, 3, 3))
    pts[..., 0] = CIRCLE_XY[:, None, 0] * rho
    pts[..., 1] = CIRCLE_XY[:, None, 1] * rho
    pts[..., 2] = z
    return Surface(2, 2, CIRCLE_KNOTS, [0, 0, 0, 1, 1, 1], pts, CIRCLE_W[:, None] * wv)


def _equator_jets():
    """Jets of the sphere below the equator, S(t, s) = R (cos s c(t), sin s): C, D = S_s, E = S_ss."""
    pts = np.column_stack([R * CIRCLE_XY, np.zeros(9)])
    C = Curve(2, CIRCLE_KNOTS, pts, CIRCLE_W)
    D = Curve(1, [0, 0, 1, 1], [[0, 0, R], [0, 0, R]])
    E = Curve(2, CIRCLE_KNOTS, -pts, CIRCLE_W)
    return C, D, E


def _with_points(surface, f):
    """The surface with every Cartesian control point mapped by f (weights kept)."""
    return Surface(surface.degree_u, surface.degree_v, surface.knots_u, surface.knots_v,
                   f(surface.points), surface.weights)


def _random_polar(seed):
    """Periodic-u, degree (3, 5) polar surface: pole, planar first ring, random second ring."""
    rng = np.random.default_rng(seed)
    m, p = 8, 3
    ku = np.arange(-p, m + p + 1) / m
    ang = 2 * np.pi * np.arange(m) / m
    ring = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(m)])
    pts = np.empty((m, 6, 3))
    pts[:, 0] = 0.0
    pts[:, 1] = 0.2 * ring
    pts[:, 2] = 0.4 * ring + [0, 0, 1] * rng.uniform(-0.2, 0.2, (m, 1))
    for j in range(3, 6):
        pts[:, j] = 0.2 * j * ring + rng.uniform(-0.1, 0.1, (m, 3))
    return Surface(p, 5, ku, [0] * 6 + [1] * 6, pts, periodic_u=True)


# -- pole ------------------------------------------------------------------------
def test_exact_sphere_pole_spread_at_rounding_level():
    s = _hemisphere()
    assert analysis.find_pole(s) == "v0"
    ps = analysis.pole_spread(s, side=None)
    assert ps["side"] == "v0"
    np.testing.assert_allclose(ps["pole"], [0, 0, R], atol=1e-15)
    for r in analysis.POLE_RINGS:
        ring = ps["rings"][r]
        # scale = |H| + sqrt(H^2 - K): at an umbilic the sqrt costs sqrt(eps)
        assert ring["scale"] == pytest.approx(1 / R, rel=1e-6)
        assert ring["K_mean"] == pytest.approx(1 / R ** 2, rel=_rounding(r))
        assert abs(ring["H_mean"]) == pytest.approx(1 / R, rel=_rounding(r))
        assert ps["spread_rel"][r] < _rounding(r)


def test_pole_found_at_any_side():
    s = _hemisphere()
    # transpose the net and reverse the profile: the pole becomes the row u = 1
    pts = s.points.transpose(1, 0, 2)[::-1]
    w = s.weights.T[::-1]
    t = Surface(2, 2, [0, 0, 0, 1, 1, 1], CIRCLE_KNOTS, pts, w)
    assert analysis.find_pole(t) == "u1"
    ps = analysis.pole_spread(t, side="u1", directions=32)
    for r in analysis.POLE_RINGS:
        assert ps["spread_rel"][r] < _rounding(r)
    assert ps["rings"][1e-2]["scale"] == pytest.approx(1 / R, rel=1e-6)


def test_random_second_ring_is_not_g2_at_pole():
    s = _random_polar(seed=7)
    assert analysis.find_pole(s) == "v0"
    ps = analysis.pole_spread(s)
    spreads = [ps["spread_rel"][r] for r in analysis.POLE_RINGS]
    assert min(spreads) > 0.05
    # the spread tends to a non-zero limit, it does not go to 0 with r
    assert spreads[-1] > 0.5 * spreads[0]
    assert spreads[-1] == pytest.approx(spreads[-2], rel=0.05)


def test_pole_spread_rejects_a_side_without_pole():
    s = _hemisphere()
    with pytest.raises(PolarFillError, match="side v1.*use side='v0'"):
        analysis.pole_spread(s, side="v1")
    with pytest.raises(PolarFillError, match="not a side"):
        analysis.pole_spread(s, side="w0")
    flat = Surface(1, 1, [0, 0, 1, 1], [0, 0, 1, 1],
                   np.array([[[0, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 0]]], float))
    assert analysis.find_pole(flat) is None
    with pytest.raises(PolarFillError, match="no pole"):
        analysis.pole_spread(flat, side=None)


def test_min_weight():
    s = _hemisphere()
    assert analysis.min_weight([s]) == pytest.approx(0.5, rel=1e-15)
    assert analysis.min_weight([_random_polar(1), s]) == pytest.approx(0.5, rel=1e-15)
    assert analysis.min_weight(_random_polar(1)) == 1.0
    with pytest.raises(PolarFillError):
        analysis.min_weight([])


# -- boundary deviation against jets ---------------------------------------------
def test_exact_cap_matches_the_jets():
    C, D, E = _equator_jets()
    dev = analysis.boundary_deviation(_hemisphere(), "v1", C, D, E, samples=101)
    assert dev["g0_max"] < 1e-12
    assert dev["g1_max_deg"] < 1e-9
    assert dev["g2_max_rel"] < 1e-9 and dev["g2_mid80_max_rel"] < 1e-9
    assert dev["singular"] == 0 and dev["samples"] == 101
    assert dev["size"] == pytest.approx(2 * R * math.sqrt(2), rel=1e-9)


def test_stretched_cap_fails_g2_only():
    """Scaling z by 1.5 makes a spheroid: same rim and tangent planes, meridian curvature
    a / c^2 = 1 / (2.25 R) instead of 1 / R."""
    C, D, E = _equator_jets()
    cap = _with_points(_hemisphere(), lambda p: p * [1, 1, 1.5])
    dev = analysis.boundary_deviation(cap, "v1", C, D, E)
    assert dev["g0_max"] < 1e-12 and dev["g1_max_deg"] < 1e-9
    assert dev["g2_max_rel"] == pytest.approx(1 - 1 / 2.25, rel=1e-9)


def test_sheared_cap_fails_g1():
    """x += 0.3 z keeps the rim; the meridian tangent at (R, 0, 0) tilts by atan(0.3)."""
    C, D, E = _equator_jets()
    cap = _with_points(_hemisphere(), lambda p: p + 0.3 * p[..., 2:3] * [1, 0, 0])
    dev = analysis.boundary_deviation(cap, "v1", C, D, E)
    assert dev["g0_max"] < 1e-12
    assert dev["g1_max_deg"] == pytest.approx(math.degrees(math.atan(0.3)), rel=1e-9)
    # at t = 1/4, (0, R, 0), the rim tangent is along x: the shear tilts within the plane
    assert dev["g1_deg"][25] < 1e-9
    assert dev["g1_deg"][50] == pytest.approx(dev["g1_max_deg"], rel=1e-9)   # (-R, 0, 0)


def test_lifted_cap_fails_g0_and_no_e_skips_g2():
    C, D, _ = _equator_jets()
    cap = _with_points(_hemisphere(), lambda p: p + [0, 0, 0.1])
    dev = analysis.boundary_deviation(cap, "v1", C, D)
    assert dev["g0_max"] == pytest.approx(0.1, rel=1e-6)
    assert dev["g2_max_rel"] is None


def test_normal_curvature_and_angle_helpers():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(5, 3))
    b = a + 1e-9 * rng.normal(size=(5, 3))
    ang = analysis.angle_deg(a, b)
    assert np.all(ang > 0) and np.all(ang < 1e-6)
    assert analysis.angle_deg(a, -a) == pytest.approx(np.full(5, 180.0))
    s = _hemisphere()
    u, v = rng.uniform(0.05, 0.95, 5), rng.uniform(0.05, 0.95, 5)
    ders = s.derivatives(u, v, 2)
    n = analysis.unit_normal(ders)
    k = analysis.normal_curvature(ders, n, rng.normal(size=(5, 3)))
    outward = np.sign(np.einsum("ij,ij->i", n, ders[:, 0, 0]))
    np.testing.assert_allclose(k * outward, -1 / R, rtol=1e-10)
    np.testing.assert_allclose(analysis.g2_relative([1.0, 0.0], [2.0, 0.0], 4.0), [0.5, 0.0])


# -- closest points (projected Newton) --------------------------------------------
def _sphere_points(rng, m, zmin, zmax, dr):
    """m points at radius R + U(-dr, dr) with z / |p| in [zmin, zmax]."""
    z = rng.uniform(zmin, zmax, m)
    a = rng.uniform(0, 2 * np.pi, m)
    d = np.column_stack([np.sqrt(1 - z * z) * np.cos(a), np.sqrt(1 - z * z) * np.sin(a), z])
    return d * (R + rng.uniform(-dr, dr, m))[:, None]


def test_closest_points_on_the_cap_are_radial():
    s = _hemisphere()
    p = _sphere_points(np.random.default_rng(11), 200, 0.05, 0.95, 0.5)
    uv, ok = analysis.closest_points(s, p, analysis.grid_start(s, p, n=(17, 9)), tol=1e-12)
    assert ok.all()
    foot = s.evaluate(uv[:, 0], uv[:, 1])
    np.testing.assert_allclose(foot, R * p / np.linalg.norm(p, axis=1, keepdims=True),
                               atol=1e-10)


def test_closest_points_clamp_to_the_rim():
    """Below the equator the nearest point of the upper hemisphere is on the rim."""
    s = _hemisphere()
    p = _sphere_points(np.random.default_rng(12), 50, -0.9, -0.1, 0.5)
    uv, ok = analysis.closest_points(s, p, analysis.grid_start(s, p), tol=1e-12)
    assert ok.all()
    np.testing.assert_allclose(uv[:, 1], 1.0, atol=0)
    rho = np.linalg.norm(p[:, :2], axis=1)
    want = np.hypot(rho - R, p[:, 2])
    got = np.linalg.norm(s.evaluate(uv[:, 0], uv[:, 1]) - p, axis=1)
    np.testing.assert_allclose(got, want, rtol=1e-12)


def test_pole_start_is_not_converged_but_cell_centres_are():
    """The pole is stationary for every point (S_u = 0 there): a start on it must not
    be reported converged; the cell-centre grid starts off it."""
    s = _hemisphere()
    # azimuth 0 (u = 0) and pi/2 (u = 1/4), started on the pole at the opposite azimuth,
    # where the distance grows along v: the pole is then held and a stationary point
    p = np.array([[0.8, 0.0, 2.85], [0.0, 0.6, 2.9]])
    _, ok = analysis.closest_points(s, p, np.array([[0.5, 0.0], [0.75, 0.0]]), tol=1e-12)
    assert not ok.any()
    uv, ok = analysis.closest_points(s, p, analysis.grid_start(s, p, centres=True), tol=1e-12)
    assert ok.all()
    got = np.linalg.norm(s.evaluate(uv[:, 0], uv[:, 1]) - p, axis=1)
    np.testing.assert_allclose(got, np.abs(np.linalg.norm(p, axis=1) - R), rtol=1e-10)


def test_grid_start_is_the_nearest_grid_point():
    s = _random_polar(seed=5)
    rng = np.random.default_rng(13)
    p = rng.uniform(-1, 1, (30, 3))
    uv = analysis.grid_start(s, p, box=(0.0, 1.0, 0.2, 0.8), n=(9, 7))
    gu, gv = np.meshgrid(np.linspace(0, 1, 9), np.linspace(0.2, 0.8, 7), indexing="ij")
    q = s.evaluate(gu.ravel(), gv.ravel())
    best = np.argmin(np.linalg.norm(p[:, None] - q[None], axis=2), axis=1)
    np.testing.assert_allclose(uv, np.column_stack([gu.ravel(), gv.ravel()])[best], atol=0)


def test_translated_is_exact_and_rational():
    s = _hemisphere()
    t = analysis.translated(s, [1.0, -2.0, 0.5])
    rng = np.random.default_rng(14)
    u, v = rng.uniform(0, 1, 20), rng.uniform(0, 1, 20)
    np.testing.assert_allclose(t.evaluate(u, v), s.evaluate(u, v) + [1.0, -2.0, 0.5],
                               atol=1e-14)
    np.testing.assert_allclose(t.derivatives(u, v, 2)[:, 1:], s.derivatives(u, v, 2)[:, 1:],
                               atol=1e-12)
    assert t.rational and np.array_equal(t.weights, s.weights)


# -- the split modules ---------------------------------------------------------
def test_rings_around_is_pole_spread_at_any_pole_side():
    base = _random_polar(seed=3)
    for side, f in (("v0", lambda p: p), ("u1", lambda p: np.transpose(p, (1, 0, 2))[::-1])):
        s = base if side == "v0" else Surface(5, 3, [0] * 6 + [1] * 6, base.knots_u,
                                              f(base.points), periodic_v=True)
        ps = analysis.pole_spread(s, None)
        assert ps["side"] == side
        rings, rel = analysis.rings_around(s, side, analysis.side_row(s.points, side)[0],
                                           analysis.net_size(s))
        assert rings == ps["rings"] and rel == ps["spread_rel"]
        assert max(rel.values()) > 1e-3          # random second ring: not G2 at the pole


def test_bad_side_names_the_side_everywhere():
    s = _hemisphere()
    C, D, E = _equator_jets()
    for call in (lambda: analysis.check_side("w1"),
                 lambda: analysis.ring_parameters("w1", 1e-2, (0, 1), (0, 1), 8, True),
                 lambda: analysis.pole_spread(s, "w1"),
                 lambda: analysis.boundary_deviation(s, "w1", C, D, E)):
        with pytest.raises(PolarFillError, match="side='w1'.*u0, u1, v0, v1"):
            call()


def test_jacobian_ratio_is_the_singular_value_ratio():
    rng = np.random.default_rng(21)
    jac = rng.normal(size=(40, 3, 2))
    jac[:5, :, 1] = jac[:5, :, 0] * 3.0          # rank one: a singular point
    ders = np.zeros((40, 3, 3, 3))
    ders[:, 1, 0], ders[:, 0, 1] = jac[:, :, 0], jac[:, :, 1]
    sv = np.linalg.svd(jac, compute_uv=False)
    ratio = analysis.jacobian_ratio(ders)
    np.testing.assert_allclose(ratio[5:], sv[5:, 1] / sv[5:, 0], rtol=1e-10)
    assert np.all(ratio[:5] < 1e-7)


def test_former_names_stay_importable():
    import freecad_polarfill.analysis_boundary as boundary
    import freecad_polarfill.analysis_geometry as geometry
    import freecad_polarfill.analysis_pole as pole
    import freecad_polarfill.analysis_project as proj
    for mod in (boundary, geometry, pole, proj):
        for name in dir(mod):
            obj = getattr(mod, name)
            if callable(obj) and getattr(obj, "__module__", "") == mod.__name__ \
                    and not name.startswith("_"):
                assert getattr(analysis, name) is obj, name
    assert analysis._box is proj.parameter_box and analysis._cart is geometry.net_points
    assert analysis.POLE_RINGS == (1e-2, 1e-3, 1e-4)
