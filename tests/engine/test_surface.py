"""Tensor-product Surface: partials, direction operations, periodic storage,
differential geometry, speed."""
import time

import numpy as np
import pytest
from scipy.interpolate import BSpline

from freecad_polarfill.errors import KernelError
from freecad_polarfill.nurbs import Surface
from freecad_polarfill.nurbs import differential as dg

RTOL = 1e-12


def random_knots(rng, degree, n, a=0.0, b=1.0):
    inner = np.sort(rng.uniform(a, b, n - degree - 1))
    if inner.size >= 3 and degree >= 2:
        inner[2] = inner[1]
    return np.r_[[a] * (degree + 1), inner, [b] * (degree + 1)]


def periodic_knots(rng, degree, m, a, T):
    base = np.r_[0.0, np.sort(rng.uniform(0, T, m - 1))]
    i = np.arange(m + 2 * degree + 1) - degree
    return a + base[i % m] + np.floor_divide(i, m) * T


def random_surface(rng, p, q, nu, nv, rational):
    ku, kv = random_knots(rng, p, nu, -1.0, 2.0), random_knots(rng, q, nv, 0.5, 1.5)
    w = rng.uniform(0.3, 3.0, (nu, nv)) if rational else None
    return Surface(p, q, ku, kv, rng.normal(size=(nu, nv, 3)), w)


def scipy_basis(knots, degree, n, t, k):
    """Basis function k-th derivatives (len(t), n) from scipy (independent of ours)."""
    if k > degree:
        return np.zeros((t.size, n))
    return BSpline(knots, np.eye(n), degree, extrapolate=False)(t, nu=k)


def tensor(s, u, v, k, l, coef):
    """sum_ij N_i^(k)(u) N_j^(l)(v) coef_ij by scipy, shape (m, D)."""
    nu, nv = s.shape
    Bu = scipy_basis(s.knots_u, s.degree_u, nu, u, k)
    Bv = scipy_basis(s.knots_v, s.degree_v, nv, v, l)
    return np.einsum("mi,mj,ijd->md", Bu, Bv, coef)


def rel_err(x, y):
    return np.abs(x - y).max() / max(np.abs(y).max(), 1e-300)


def params(rng, s, m=60):
    (a, b), (c, d) = s.domain_u, s.domain_v
    # interior points and the domain corners (right ends use the last span)
    u = np.r_[rng.uniform(a, b, m), a, b, a, b]
    v = np.r_[rng.uniform(c, d, m), c, c, d, d]
    return u, v


@pytest.mark.parametrize("p,q", [(1, 1), (2, 3), (3, 2), (5, 4)])
def test_nonrational_partials_match_scipy(p, q):
    rng = np.random.default_rng(10 * p + q)
    s = random_surface(rng, p, q, p + 5, q + 4, rational=False)
    u, v = params(rng, s)
    u, v = u[:-4], v[:-4]                      # scipy's extrapolate=False is NaN at b
    d = s.derivatives(u, v, 3)
    assert d.shape == (u.size, 4, 4, 3)
    for k in range(4):
        for l in range(4 - k):
            assert rel_err(d[:, k, l], tensor(s, u, v, k, l, s.points)) < RTOL, (k, l)
    assert np.all(d[:, 2, 2] == 0) and np.all(d[:, 3, 1] == 0)
    assert rel_err(s(u, v), tensor(s, u, v, 0, 0, s.points)) < RTOL


@pytest.mark.parametrize("p,q", [(2, 2), (3, 2), (5, 5)])
def test_rational_partials_by_quotient_rule(p, q):
    rng = np.random.default_rng(7 + 10 * p + q)
    s = random_surface(rng, p, q, p + 4, q + 5, rational=True)
    u, v = params(rng, s)
    u, v = u[:-4], v[:-4]
    A = {(k, l): tensor(s, u, v, k, l, s.cpw[..., :3]) for k in range(3) for l in range(3)}
    W = {(k, l): tensor(s, u, v, k, l, s.cpw[..., 3:])[:, 0:1]
         for k in range(3) for l in range(3)}
    S = A[0, 0] / W[0, 0]
    Su = (A[1, 0] - W[1, 0] * S) / W[0, 0]
    Sv = (A[0, 1] - W[0, 1] * S) / W[0, 0]
    Suu = (A[2, 0] - 2 * W[1, 0] * Su - W[2, 0] * S) / W[0, 0]
    Svv = (A[0, 2] - 2 * W[0, 1] * Sv - W[0, 2] * S) / W[0, 0]
    Suv = (A[1, 1] - W[1, 0] * Sv - W[0, 1] * Su - W[1, 1] * S) / W[0, 0]
    d = s.derivatives(u, v, 2)
    for (k, l), ref in {(0, 0): S, (1, 0): Su, (0, 1): Sv, (2, 0): Suu, (0, 2): Svv,
                        (1, 1): Suv}.items():
        assert rel_err(d[:, k, l], ref) < 1e-11, (k, l)
    assert np.all(d[:, 1, 2] == 0) and np.all(d[:, 2, 2] == 0)


def test_rational_third_order_consistent_with_iso_curves():
    """d^3 S/du^3 and d^3 S/du^2dv from the u-iso curves' exact curve derivatives."""
    rng = np.random.default_rng(11)
    s = random_surface(rng, 4, 3, 7, 6, rational=True)
    u, v = params(rng, s, 12)
    d = s.derivatives(u, v, 3)
    for i in range(u.size):
        cv = s.iso_curve(v[i], "v").evaluate([u[i]], 3)[0]      # curve in u
        cu = s.iso_curve(u[i], "u").evaluate([v[i]], 3)[0]      # curve in v
        assert np.abs(d[i, :, 0] - cv).max() < 1e-11 * np.abs(cv).max()
        assert np.abs(d[i, 0, :] - cu).max() < 1e-11 * np.abs(cu).max()


@pytest.mark.parametrize("direction", ["u", "v"])
def test_knot_insertion_and_refinement_keep_surface(direction):
    rng = np.random.default_rng(12)
    s = random_surface(rng, 3, 2, 6, 5, rational=True)
    a, b = s.domain_u if direction == "u" else s.domain_v
    t = a + 0.37 * (b - a)
    s2 = s.insert_knot(t, 2, direction=direction)
    s3 = s.refine([a + 0.1 * (b - a), a + 0.6 * (b - a)], direction=direction)
    assert s2.shape[0 if direction == "u" else 1] == s.shape[0 if direction == "u" else 1] + 2
    u, v = params(rng, s)
    d = s.derivatives(u, v, 2)
    for other in (s2, s3):
        assert other.rational and other.degree_u == 3 and other.degree_v == 2
        assert np.abs(other.derivatives(u, v, 2) - d).max() < 1e-10 * np.abs(d).max()


@pytest.mark.parametrize("direction", ["u", "v"])
def test_degree_elevation_keeps_surface(direction):
    pytest.importorskip("freecad_polarfill.nurbs.elevate")
    rng = np.random.default_rng(13)
    s = random_surface(rng, 2, 3, 5, 6, rational=True)
    e = s.elevate_degree(2, direction=direction)
    assert (e.degree_u, e.degree_v) == ((4, 3) if direction == "u" else (2, 5))
    u, v = params(rng, s)
    d = s.derivatives(u, v, 2)
    assert np.abs(e.derivatives(u, v, 2) - d).max() < 1e-10 * np.abs(d).max()


def periodic_surface(rng, rational):
    p, q, m, nv = 3, 2, 7, 5
    ku = periodic_knots(rng, p, m, 0.5, 2.0)
    kv = random_knots(rng, q, nv)
    w = rng.uniform(0.5, 2.0, (m, nv)) if rational else None
    return Surface(p, q, ku, kv, rng.normal(size=(m, nv, 3)), w, periodic_u=True)


@pytest.mark.parametrize("rational", [False, True])
def test_periodic_u_surface(rational):
    rng = np.random.default_rng(14 + rational)
    s = periodic_surface(rng, rational)
    assert s.periodic_u and not s.periodic_v and s.domain_u == pytest.approx((0.5, 2.5))
    u = rng.uniform(-1.0, 5.0, 40)
    v = rng.uniform(0.0, 1.0, 40)
    d = s.derivatives(u, v, 2)
    # periodic: same value and partials one period away
    assert np.abs(s.derivatives(u + 2.0, v, 2) - d).max() < 1e-11 * np.abs(d).max()
    # against the unwrapped open net evaluated by scipy on the unwrapped knots
    q = s.unwrapped_cpw()
    uw = 0.5 + np.mod(u - 0.5, 2.0)
    for k, l in [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1)]:
        Bu = BSpline(s.knots_u, np.eye(q.shape[0]), 3)(uw, nu=k)
        Bv = scipy_basis(s.knots_v, 2, 5, v, l)
        if not rational:
            assert rel_err(d[:, k, l], np.einsum("mi,mj,ijd->md", Bu, Bv, q[..., :3])) \
                < RTOL, (k, l)
    # iso curves in both directions agree with the surface
    for i in range(5):
        cu = s.iso_curve(u[i], "u")
        cv = s.iso_curve(v[i], "v")
        assert cv.periodic and not cu.periodic
        assert np.abs(cv.evaluate([u[i]], 2)[0] - d[i, :, 0]).max() < 1e-11 * np.abs(d).max()
        assert np.abs(cu.evaluate([v[i]], 2)[0] - d[i, 0, :]).max() < 1e-11 * np.abs(d).max()
    # knot insertion in the periodic direction keeps the surface
    s2 = s.insert_knot(1.234, 1, "u")
    assert s2.periodic_u and s2.shape == (8, 5)
    assert np.abs(s2.derivatives(u, v, 2) - d).max() < 1e-10 * np.abs(d).max()
    # and so does degree elevation in the periodic direction
    e = s.elevate_degree(1, "u")
    assert e.periodic_u and e.degree_u == 4
    assert np.abs(e.derivatives(u, v, 2) - d).max() < 1e-10 * np.abs(d).max()


@pytest.mark.parametrize("periodic", [False, True])
def test_reverse_and_swap(periodic):
    rng = np.random.default_rng(15)
    s = periodic_surface(rng, True) if periodic else random_surface(rng, 3, 2, 6, 5, True)
    (a, b), (c, d) = s.domain_u, s.domain_v
    u, v = params(rng, s, 30)
    ru, rv, sw = s.reverse("u"), s.reverse("v"), s.swap_uv()
    assert ru.domain_u == (a, b) and rv.domain_v == (c, d) and ru.periodic_u == periodic
    assert np.abs(ru(a + b - u, v) - s(u, v)).max() < 1e-12 * 10
    assert np.abs(rv(u, c + d - v) - s(u, v)).max() < 1e-12 * 10
    assert np.abs(sw(v, u) - s(u, v)).max() < 1e-14 * 10
    du, dr = s.derivatives(u, v, 1), ru.derivatives(a + b - u, v, 1)
    assert np.abs(dr[:, 1, 0] + du[:, 1, 0]).max() < 1e-10 * np.abs(du).max()


def paraboloid():
    """z = (x^2 + y^2) / 2 on [-1, 1]^2 as a biquadratic Bezier patch (exact)."""
    x = np.array([-1.0, 0.0, 1.0])
    a = np.array([0.5, -0.5, 0.5])
    X, Y = np.meshgrid(x, x, indexing="ij")
    Z = a[:, None] + a[None, :]
    k = [0, 0, 0, 1, 1, 1]
    return Surface(2, 2, k, k, np.stack([X, Y, Z], axis=-1))


def test_differential_geometry_of_a_paraboloid():
    rng = np.random.default_rng(16)
    s = paraboloid()
    u, v = rng.uniform(0, 1, 50), rng.uniform(0, 1, 50)
    x, y = 2 * u - 1, 2 * v - 1
    assert np.abs(s(u, v)[:, 2] - (x * x + y * y) / 2).max() < 1e-14
    d = s.derivatives(u, v, 2)
    g = 1 + x * x + y * y
    K, H = dg.curvatures(d)
    assert np.abs(K - 1 / g ** 2).max() < 1e-13
    assert np.abs(H - (2 + x * x + y * y) / (2 * g ** 1.5)).max() < 1e-13
    n = dg.normal(d)
    assert np.abs(n - np.c_[-x, -y, np.ones_like(x)] / np.sqrt(g)[:, None]).max() < 1e-14
    k1, k2 = dg.principal_curvatures(d)
    assert np.abs(k1 * k2 - K).max() < 1e-13 and np.abs(k1 + k2 - 2 * H).max() < 1e-13
    # normal curvature at the apex is 1 in every direction; off the apex Euler's bounds
    d0 = s.derivatives([0.5] * 3, [0.5] * 3, 2)
    dirs = np.array([[1.0, 0, 0], [1.0, 1.0, 0], [0.3, -2.0, 5.0]])
    assert np.abs(dg.normal_curvature(d0, dirs) - 1).max() < 1e-14
    kn = dg.normal_curvature(d, rng.normal(size=(50, 3)))
    assert np.all(kn <= k1 + 1e-12) and np.all(kn >= k2 - 1e-12)


def test_normal_curvature_of_a_rational_cylinder():
    """Quarter circle of radius R (rational quadratic) swept along z."""
    R = 2.5
    pts = np.array([[R, 0], [R, R], [0, R]])
    w = np.array([1, np.sqrt(0.5), 1])
    P = np.zeros((3, 2, 3))
    P[:, :, :2] = pts[:, None]
    P[:, 1, 2] = 3.0
    k = [0, 0, 0, 1, 1, 1]
    s = Surface(2, 1, k, [0, 0, 1, 1], P, np.repeat(w[:, None], 2, axis=1))
    u = np.linspace(0, 1, 11)
    v = np.linspace(0, 1, 11)[::-1]
    pts3 = s(u, v)
    assert np.abs(np.hypot(pts3[:, 0], pts3[:, 1]) - R).max() < 1e-14
    d = s.derivatives(u, v, 2)
    K, H = dg.curvatures(d)
    assert np.abs(K).max() < 1e-14 and np.abs(np.abs(H) - 1 / (2 * R)).max() < 1e-14
    E, F, G, L, M, N = dg.fundamental_forms(d)
    assert np.abs(F).max() < 1e-14 and np.abs(M).max() < 1e-14 and np.abs(N).max() < 1e-14
    tangent = np.c_[-pts3[:, 1], pts3[:, 0], np.zeros(11)]
    assert np.abs(np.abs(dg.normal_curvature(d, tangent)) - 1 / R).max() < 1e-13
    assert np.abs(dg.normal_curvature(d, [0, 0, 1.0])).max() < 1e-14


def test_iso_curve_and_properties():
    rng = np.random.default_rng(17)
    s = random_surface(rng, 3, 2, 6, 5, rational=True)
    c = s.iso_curve(0.7, "u")
    assert c.degree == 2 and c.rational and np.array_equal(c.knots, s.knots_v)
    t = np.linspace(0.5, 1.5, 9)
    assert np.abs(c(t) - s(np.full(9, 0.7), t)).max() < 1e-13
    assert s.weights.shape == (6, 5) and s.points.shape == (6, 5, 3)
    assert np.allclose(s.points * s.weights[..., None], s.cpw[..., :3], rtol=1e-15)
    h = Surface.from_homogeneous(3, 2, s.knots_u, s.knots_v, s.cpw)
    assert h.rational and np.array_equal(h(t, t), s(t, t))


def test_bad_input():
    k = [0, 0, 1, 1]
    with pytest.raises(KernelError, match="knot"):
        Surface(1, 1, [0, 0, 0.5, 1, 1], k, np.zeros((2, 2, 3)))
    with pytest.raises(KernelError, match="weight"):
        Surface(1, 1, k, k, np.zeros((2, 2, 3)), np.ones((2, 3)))
    with pytest.raises(KernelError, match="weights must be finite and positive"):
        Surface(1, 1, k, k, np.zeros((2, 2, 3)), -np.ones((2, 2)))
    with pytest.raises(KernelError, match="direction"):
        Surface(1, 1, k, k, np.zeros((2, 2, 3))).iso_curve(0.5, "w")


def test_speed_100k_points_degree5_rational():
    """10^5 points, degree 5 x 5 rational, 12 x 12 poles, all partials to order 2."""
    rng = np.random.default_rng(18)
    s = random_surface(rng, 5, 5, 12, 12, rational=True)
    (a, b), (c, d) = s.domain_u, s.domain_v
    u, v = rng.uniform(a, b, 100_000), rng.uniform(c, d, 100_000)
    s.derivatives(u[:100], v[:100], 2)
    best = np.inf
    for _ in range(2):
        t0 = time.perf_counter()
        out = s.derivatives(u, v, 2)
        best = min(best, time.perf_counter() - t0)
    print(f"\nSurface.derivatives: 1e5 points, degree 5 rational, n=2: {best:.3f} s")
    assert out.shape == (100_000, 3, 3, 3) and np.all(np.isfinite(out))
    assert best < 1.5          # target 0.5 s on an idle 2-core machine


@pytest.mark.parametrize("shapes", [((7, 3), (7, 3)), ((4, 5, 3), (3,)), ((1, 3), (6, 3))])
def test_cross_is_numpys_cross_bit_for_bit(shapes):
    """differential.cross (one preallocated output) equals np.cross exactly, broadcasting."""
    rng = np.random.default_rng(11)
    a, b = (rng.standard_normal(s) for s in shapes)
    got = dg.cross(a, b)
    want = np.cross(a, b)
    assert got.shape == want.shape and got.dtype == want.dtype
    assert np.array_equal(got, want)
