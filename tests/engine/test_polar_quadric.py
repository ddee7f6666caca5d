"""Pole, normal and curvatures from an implicit quadric (polar.quadric), and a cap
that follows it: holes cut from an exact ellipsoid (an affine image of a sphere hole)."""
import numpy as np
import pytest

from freecad_polarfill.methods import get
from freecad_polarfill.methods.polar import fill as polar_fill
from freecad_polarfill.methods.polar import quadric
from freecad_polarfill.nurbs.surface import Surface

from polar_cases import edge_metrics, ellipsoid_ngon, mapped_hole, pole_spread, sphere_ngon, \
    sphere_round

AXES = np.array([6.0, 3.0, 2.0])
#: Polar angle of the hole's corners on the sphere that is mapped onto the ellipsoid.
THETA = 0.9


def _hole(n, phase=0.0):
    return ellipsoid_ngon(n, axes=AXES, theta=THETA, phase=phase)


def _fit(hole):
    pts, nrm = polar_fill._samples(hole)
    O, N, _ = polar_fill.estimate_pole(hole)
    return quadric.fit_pole(pts, nrm, O, N, hole.size()), O


def _at_pole(S, pole):
    """The cap translated so that its pole is the origin."""
    cpw = S.cpw.copy()
    cpw[..., :3] -= pole
    return Surface.from_homogeneous(S.degree_u, S.degree_v, S.knots_u, S.knots_v, cpw,
                                    rational=False, periodic_u=True)


def _ellipsoid_distance(S, m=(161, 41)):
    """Max first-order distance |Q| / |grad Q| of the cap from the ellipsoid AXES."""
    u, v = np.meshgrid(np.linspace(0, 1, m[0]), np.linspace(0, 1, m[1]))
    P = S.evaluate(u.ravel(), v.ravel())
    Q = ((P / AXES) ** 2).sum(axis=1) - 1
    return np.abs(Q / np.linalg.norm(2 * P / AXES ** 2, axis=1)).max()


def test_quadric_pole_on_ellipsoid_vertex():
    """Square hole symmetric about the x and y planes: the pole is the vertex
    (0, 0, c), the normal +z, the principal curvatures -c / a^2, -c / b^2."""
    res, O_arc = _fit(_hole(4))
    assert res is not None
    O, N, (L, M, R), resid, _ = res
    a, b, c = AXES
    assert np.linalg.norm(O - [0, 0, c]) < 1e-8 and abs(N @ [0, 0, 1] - 1) < 1e-12
    k = np.sort(np.linalg.eigvalsh([[L, M], [M, R]]))
    assert np.allclose(k, np.sort([-c / a ** 2, -c / b ** 2]), rtol=1e-7, atol=0)
    assert resid < 1e-9
    # the circle-arc estimate (exact on a sphere only) is off the ellipsoid
    assert np.linalg.norm(O_arc - [0, 0, c]) > 1e3 * np.linalg.norm(O - [0, 0, c])


@pytest.mark.parametrize("n", [3, 5])
def test_quadric_pole_lies_on_ellipsoid(n):
    """Asymmetric holes: the pole is on the ellipsoid with the ellipsoid's normal there."""
    (O, N, *_), _ = _fit(_hole(n, phase=0.3))
    g = 2 * O / AXES ** 2
    assert abs(((O / AXES) ** 2).sum() - 1) < 1e-9
    assert np.linalg.norm(np.cross(N, g / np.linalg.norm(g))) < 1e-9 and N @ g > 0


def test_quadric_rejects_round_and_non_quadric_holes():
    """A circle lies on sphere + lambda plane^2 (no unique quadric); a bent sphere on none."""
    assert _fit(sphere_round())[0] is None
    eps = 0.05

    def F(x):
        return x + eps * np.c_[x[:, 0] ** 2 * x[:, 1], np.zeros(len(x)), np.zeros(len(x))]

    def J(x):
        out = np.broadcast_to(np.eye(3), (len(x), 3, 3)).copy()
        out[:, 0, 0] += eps * 2 * x[:, 0] * x[:, 1]
        out[:, 0, 1] += eps * x[:, 0] ** 2
        return out
    bent = mapped_hole(sphere_ngon(5, phase=0.3), F, J)
    assert _fit(bent)[0] is None
    # still filled: by the circle-arc pole, or (once fill passes the second-order data
    # to quadric.fit_pole) by the height field of polar.pole_height, degree 8
    (S,), rep = get("polar")(bent, continuity=1)
    assert (rep["quadric_residual"] is None and S.degree_v == 6) or S.degree_v == 8


@pytest.mark.parametrize("n", [4, 5])
def test_cap_follows_ellipsoid(n):
    hole = _hole(n, phase=0.3 * (n != 4))
    (S,), rep = get("polar")(hole)
    (S6,), rep6 = get("polar")(hole, follow_quadric=False)
    (S0,), _ = get("polar")(hole, implicit_quadric=False)
    d, d6, d0 = (_ellipsoid_distance(s) for s in (S, S6, S0))
    print(n, "distance: follow", d, "quadric pole", d6, "arc pole", d0)
    size = hole.size()
    assert d < d6 / 2 and d6 < d0 and d < 1e-3 * size
    assert S.degree_v == 8 and rep["degrees"] == (6, 8)
    before, after = rep["quadric_distance"]
    assert after < before / 2
    # boundary and pole untouched by the follow step: G0-G2 and the pole figures
    g0, g1, _ = edge_metrics(S, hole, rep["pole"], trim=0.01)
    assert g0 <= 1e-7 and g1 <= 2e-3
    assert edge_metrics(S, hole, rep["pole"], trim=0.1)[2] <= 1e-3
    assert np.allclose(S(np.linspace(0, 1, 50), np.ones(50)), S6(np.linspace(0, 1, 50),
                                                                  np.ones(50)), atol=1e-12)
    # rows 0-4 kept: the pole's curvature rings about as without the follow step (both caps
    # moved to the origin first: no rounding of |P0| in the ring curvatures)
    sp, sp6 = pole_spread(_at_pole(S, rep["pole"])), pole_spread(_at_pole(S6, rep6["pole"]))
    print("pole spread", sp, sp6)
    # ~ v^2 from 1e-2 to 1e-3, then the float floor (~1e-6 with the corner pieces' spans)
    assert sp[0] < 1e-3 and sp[0] > 30 * sp[1] and max(sp[1], sp[2]) < 1e-5
    assert sp[0] < 1.2 * sp6[0] and sp[1] < 1.2 * sp6[1]      # row 5 moves O(v^5) terms only
    assert S.weights.min() > 0


@pytest.mark.parametrize("n, phase", [(3, 0.3), (5, 0.1), (6, 0.0)])
def test_foot_point_pole_is_the_arc_pole_on_a_sphere(n, phase):
    """fill passes the first estimate lazily: on a sphere the pole is the boundary
    centroid's foot point (the line from the centre through the centroid), which is the
    circle-arc pole on the estimate's line, so the estimate is never computed."""
    hole = mapped_hole(sphere_ngon(n, r=2.0, theta=0.6, phase=phase),
                       lambda x: x + [0.3, -0.2, 4.0])
    pts, nrm = polar_fill._samples(hole)
    O, N, _ = polar_fill.estimate_pole(hole)
    calls = []
    lazy = quadric.fit_pole(pts, nrm, lambda: calls.append(1) or (O, N), None, hole.size())
    line = quadric.fit_pole(pts, nrm, O, N, hole.size())
    assert not calls and lazy is not None and line is not None
    centre = np.array([0.3, -0.2, 4.0])
    c = pts.mean(axis=0)
    assert np.linalg.norm(lazy[0] - line[0]) < 1e-12 * hole.size()
    assert np.linalg.norm(lazy[1] - line[1]) < 1e-12
    # on the sphere, the normal there, and its normal line passes through the centroid
    assert abs(np.linalg.norm(lazy[0] - centre) - 2.0) < 1e-10      # the fitted quadric's
    assert np.linalg.norm(np.cross(lazy[1], c - lazy[0])) < 1e-12 * hole.size()
    assert np.allclose(lazy[2], line[2], rtol=0, atol=1e-11)


def test_foot_point_on_the_ellipsoid_and_the_estimate_as_fallback(monkeypatch):
    """Off a sphere the foot point still lies on the quadric with its normal line through
    the centroid; where it is out of reach the lazy estimate is asked for instead."""
    hole = _hole(5, phase=0.3)
    pts, nrm = polar_fill._samples(hole)
    O, N, _ = polar_fill.estimate_pole(hole)
    calls = []
    est = lambda: calls.append(1) or (O, N)          # noqa: E731
    P, Nq, *_ = quadric.fit_pole(pts, nrm, est, None, hole.size())
    g = 2 * P / AXES ** 2
    c = pts.mean(axis=0)
    assert not calls and abs(((P / AXES) ** 2).sum() - 1) < 1e-9
    assert np.linalg.norm(np.cross(Nq, g / np.linalg.norm(g))) < 1e-9
    assert np.linalg.norm(np.cross(Nq, c - P)) < 1e-9 * hole.size()
    # the estimate's line gives a pole nearby (not the same point off a sphere)
    Pl = quadric.fit_pole(pts, nrm, O, N, hole.size())[0]
    print("foot point - estimate line", np.linalg.norm(P - Pl) / hole.size())
    assert np.linalg.norm(P - Pl) < 1e-3 * hole.size()
    monkeypatch.setattr(quadric, "FOOT_REACH", 1e-6)
    P2 = quadric.fit_pole(pts, nrm, est, None, hole.size())[0]
    assert calls == [1] and np.linalg.norm(P2 - Pl) < 1e-12 * hole.size()
    assert quadric.fit_pole(pts, nrm, None, None, hole.size()) is None


@pytest.mark.parametrize("n", [4, 5])
def test_follow_measures_the_distance_twice_and_after_is_the_surface_s(n, monkeypatch):
    """follow evaluates the quadric's distance at the samples twice: the check (reused by
    the step) and, without normals, the held cap's distance after the step, which is the
    returned rows' own distance at the same samples to rounding."""
    hole = _hole(n, phase=0.3 * (n != 4))
    captured = {}
    real = quadric.follow

    def spy(rows, quad, knots):
        captured.update(rows=rows, quad=quad, knots=knots)
        return real(rows, quad, knots)
    monkeypatch.setattr(quadric, "follow", spy)
    get("polar")(hole)
    monkeypatch.undo()
    dist, _ = quadric._distance_function(captured["quad"])
    count = []
    monkeypatch.setattr(quadric, "_distance_function",
                        lambda q: (lambda P, normals=True:
                                   count.append(normals) or dist(P, normals), _))
    rows, before, after = quadric.follow(captured["rows"], captured["quad"], captured["knots"])
    monkeypatch.undo()
    assert count == [True, False] and rows.shape[1] == 9 and after < before / 2
    # a fresh evaluation of the returned rows at the same samples
    from freecad_polarfill.methods.polar import space
    from math import comb
    knots = captured["knots"]
    t = space.sample_params(knots, 6, quadric.FOLLOW_PER_SPAN)
    B, cols = space.design_rows(knots, 6, t)
    v = quadric.FOLLOW_V
    Bv = np.array([comb(8, i) * v ** i * (1 - v) ** (8 - i) for i in range(9)]).T
    P = np.einsum("kj,kjrd->krd", B, np.einsum("ri,mid->mrd", Bv, rows[..., :3])[cols])
    fresh = float(np.abs(dist(P, False)[0]).max())
    print(n, "after", after, "fresh", fresh)
    assert abs(after - fresh) <= 1e-9 * fresh
