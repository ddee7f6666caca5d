"""Yang 2006 §2-§8 step by step: each step's stated condition, checked numerically."""
import numpy as np
import pytest

from freecad_polarfill.methods.coons.boundary import weight_margins
from freecad_polarfill.methods.coons.compat import average_twist, boundary_cross, impose_twists
from freecad_polarfill.methods.coons.fill import corner_data
from freecad_polarfill.methods.coons.inner import solve_alpha, _rational_cubic
from freecad_polarfill.methods.coons.patch import coons_patch
from freecad_polarfill.methods.coons.splines import angle_deg, at, plane_normals, to3
from freecad_polarfill.nurbs import reparam

from coons_cases import front_half, hyperplane_residual, mobius_sphere_hole

T = np.linspace(0.0, 1.0, 41)


@pytest.fixture(scope="module")
def steps():
    hole = mobius_sphere_hole(5)
    return (hole.sides,) + front_half(hole)


def test_prepare_unit_end_weights_same_geometry(steps):
    sides, data = steps[0], steps[1]
    for s, d in zip(sides, data):
        w = d.Cw.points[:, 3]
        assert w[0] == pytest.approx(1, abs=1e-13) and w[-1] == pytest.approx(1, abs=1e-13)
        p = d.Cw(T)
        q = s.C(reparam.mobius_parameter(d.alpha, T))
        assert np.abs(p[:, :3] / p[:, 3:] - q).max() < 1e-13
        # the field spans the neighbour's tangent plane (normal = sphere normal)
        n = plane_normals(d.Cw, d.Fw, T[1:-1])
        assert angle_deg(n, q[1:-1]).max() < 1e-9


def test_halves_meet_consistently(steps):
    out, inn = steps[2], steps[3]
    n = len(out)
    for k in range(n):
        assert np.abs(at(out[k].edge, 0.0) - at(inn[k].edge, 0.0)).max() < 1e-14   # eq. 1
        d_out = at(out[k].edge, 1.0, 1)
        d_in = at(inn[(k + 1) % n].edge, 1.0, 1)
        assert np.abs(d_out[0] - d_in[0]).max() < 1e-14
        assert np.abs(d_out[1] + d_in[1]).max() < 1e-12        # opposite at the midpoint
    assert weight_margins(out).min() > 0 and weight_margins(inn).min() > 0  # condition 2


def test_alpha_equal_speed_and_closed_form():
    rng = np.random.default_rng(3)
    for _ in range(5):
        p0, p3 = rng.normal(size=3), rng.normal(size=3)
        ts, te = rng.normal(size=3), rng.normal(size=3)
        ts, te = ts / np.linalg.norm(ts), te / np.linalg.norm(te)
        for w0, w3, wt in ((1.0, 1.0, 0.0), (0.8, 1.3, 0.2)):
            a = solve_alpha(p0, p3, ts, te, w0, w3, wt)
            c = _rational_cubic(p0, p3, ts, te, w0, w3, wt, a)
            sp = np.linalg.norm(c.evaluate(np.array([0, 0.5, 1.0]), 1)[:, 1], axis=1)
            assert np.allclose(sp, a, rtol=1e-10)
        # weights 1: the quadratic of eq. 10 (re-derived)
        s, d = ts + te, p3 - p0
        roots = np.roots([16 - s @ s, 12 * d @ s, -36 * d @ d])
        assert solve_alpha(p0, p3, ts, te) == pytest.approx(roots.max(), rel=1e-10)


def test_centre_in_plane_and_inner_curve_ends(steps):
    data, cen, ci, alphas = steps[1], steps[4], steps[5], steps[6]
    assert abs(np.linalg.norm(cen.normal) - 1) < 1e-14
    assert abs((cen.point - cen.mids.mean(axis=0)) @ cen.normal) < 1e-13
    assert cen.weight == pytest.approx(cen.mid_weights.mean())
    for k, c in enumerate(ci):
        e = at(c, 0.0, 1)
        assert np.abs(e[0, :3] / e[0, 3] - cen.mids[k]).max() < 1e-13
        v = to3(e[0], e[1])
        assert np.linalg.norm(v) == pytest.approx(alphas[k], rel=1e-12)
        assert angle_deg(v / np.linalg.norm(v), cen.tangents[k]) < 1e-9
        end = at(c, 1.0, 1)
        assert np.abs(end[0, :3] / end[0, 3] - cen.point).max() < 1e-13
        assert abs(to3(end[0], end[1]) @ cen.normal) < 1e-12     # in the central plane


def test_inner_cross_derivatives_span_one_hyperplane(steps):
    """Matrix (12): det |X_a X_b CI' CI| = 0 along every inner curve; ends exact."""
    out, inn, ci, xa, xb = steps[2], steps[3], steps[5], steps[7], steps[8]
    n = len(ci)
    assert hyperplane_residual(ci, xa, xb, T) < 1e-12
    for j in range(n):
        assert np.allclose(at(xa[j], 0.0)[0], at(out[j].edge, 1.0, 1)[1], atol=1e-13)
        assert np.allclose(at(xb[j], 0.0)[0], at(inn[(j + 1) % n].edge, 1.0, 1)[1],
                           atol=1e-13)
        assert np.allclose(at(xa[j], 1.0)[0], at(ci[j - 1], 1.0, 1)[1], atol=1e-12)
        assert np.allclose(at(xb[j], 1.0)[0], at(ci[(j + 1) % n], 1.0, 1)[1], atol=1e-12)
        # the two patches lie on opposite sides: opposite normals C' x X
        na, nb = plane_normals(ci[j], xa[j], T[1:]), plane_normals(ci[j], xb[j], T[1:])
        assert angle_deg(na, -nb).max() < 1e-8


def test_boundary_and_twist_compatibility(steps):
    data, out, inn, ci = steps[1], steps[2], steps[3], steps[5]
    k = 2
    start, end = at(inn[k].edge, 0.0, 1)[1], at(ci[k], 0.0, 1)[1]
    dl, res = boundary_cross(out[k], start, end)
    assert res < 1e-12                                   # sphere: planes agree at corners
    assert np.allclose(at(dl, 0.0)[0], start, atol=1e-13)
    assert np.allclose(at(dl, 1.0)[0], end, atol=1e-13)
    # §7.1 keeps the neighbour's tangent plane all along
    t = T[1:-1]
    assert angle_deg(plane_normals(out[k].edge, dl, t),
                     plane_normals(out[k].edge, out[k].field, t)).max() < 1e-9
    # §7.2: the averaged twists are imposed exactly, within the angle budget
    nrm = plane_normals(out[k].edge, dl, np.array([0.0, 1.0]))
    d0, d1 = at(dl, 0.0, 1)[1], at(dl, 1.0, 1)[1]
    t0 = average_twist(d0, d0 + np.linalg.norm(d0) * np.r_[nrm[0], 0.0])   # off the plane
    t1 = 0.7 * d1 - 0.3 * np.linalg.norm(d1) * np.r_[nrm[1], 0.0]
    for budget in (0.5, 0.05, 0.005):
        new, info = impose_twists(out[k].edge, dl, t0, t1, budget)
        assert np.allclose(at(new, 0.0, 1), np.stack([start, t0]), atol=1e-10)
        assert np.allclose(at(new, 1.0, 1), np.stack([end, t1]), atol=1e-10)
        tt = np.unique(np.r_[np.geomspace(1e-7, 1, 300), 1 - np.geomspace(1e-7, 1, 300)])
        dev = angle_deg(plane_normals(out[k].edge, new, tt[1:-1]),
                        plane_normals(out[k].edge, dl, tt[1:-1])).max()
        assert dev <= budget * 1.0001
        if budget < 0.5:
            assert len(info["knots"]) >= 1 and min(info["knots"]) > 0


def test_lin_coons_patch_interpolates_homogeneous_data(steps):
    """S^w and its cross derivatives equal the given 4D data on all four edges."""
    out, inn, ci, xa, xb = steps[2], steps[3], steps[5], steps[7], steps[8]
    k = 1
    cd = corner_data(k, out, inn, ci, xa, xb, 0.05)
    S, info = coons_patch(*cd.curves(), cd.twists)
    cip, cik, dl, dr, d1, f1 = cd.C1, cd.E1, cd.D0, cd.F0, cd.D1, cd.F1
    assert cd.info["twists_restricted"] == []                 # eq. 15 holds on the sphere
    z, o = np.zeros_like(T), np.ones_like(T)
    h = lambda u, v: S.homogeneous_derivatives(u, v, 1)                    # noqa: E731
    for u, v, edge, cross, du in ((T, z, out[k].edge, dl, False), (T, o, cip, d1, False),
                                  (z, T, inn[k].edge, dr, True), (o, T, cik, f1, True)):
        H = h(u, v)
        assert np.abs(H[:, 0, 0] - edge(T)).max() < 1e-12
        got = H[:, 1, 0] if du else H[:, 0, 1]
        assert np.abs(got - cross(T)).max() < 1e-10
    assert S.weights.min() > 0
