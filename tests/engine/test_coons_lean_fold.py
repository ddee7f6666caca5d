"""Coons fills that folded along an inner curve (issue #8): side fields leaning along the side.

A round hole split unevenly into three arcs (three flat corners) whose fields
carry a large tangential part ``g(t) C'(t)`` (same tangent planes): the
boundary cross derivatives shear along the sides, the patch next to the long
side overshoots the inner curve from its midpoint and the parameterisation
reverses in a strip along it (S_u points back; the torus, cylinder seam,
revolved sheet and capsule junction holes of tests/freecad/test_robustness_faces
folded this way, their fields leaning 2.2 .. 5.1 times their smallest normal
part).  :func:`tangential.cancel_tangential` now also cancels a *large*
tangential part (:data:`tangential.TANGENTIAL_LEAN`), not only a fast one.
No FreeCAD.
"""
import numpy as np
import pytest

from coons_cases import arc, sphere_field
from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.methods.coons import tangential
from freecad_polarfill.methods.coons.fill import fill
from freecad_polarfill.methods.coons.prepare import prepare
from freecad_polarfill.methods.coons.splines import angle_deg, plane_normals
from freecad_polarfill.nurbs import Curve, make_compatible
from freecad_polarfill.nurbs.product import product
from freecad_polarfill.nurbs.tolerances import PROMISE_FOLD_DEG

EPS = 0.1


def _hodograph(C):
    """Derivative of a non-rational spline (NURBS Book eq. 3.8)."""
    p, U = C.degree, C.knots
    steps = (U[p + 1:-1] - U[1:-p - 1])[:, None]
    return Curve(p - 1, U[1:-1], p * np.diff(C.points, axis=0) / steps)


def leaning_circle(angles_deg, g, polar_deg=40.0):
    """Small circle of the unit sphere in arcs from ``angles_deg`` (flat corners), the
    exact sphere field of each arc plus ``g(t) C'(t)``, ``g = 4 g t (1 - t)``.

    ``D = N / w^2`` and ``C' = (X' w - X w') / w^2``: the sum is ``(N + g (X' w - X w')) / w^2``,
    exact (products by :func:`nurbs.product.product`).
    """
    th = np.radians(polar_deg)
    phi = np.radians(np.asarray(angles_deg, float))
    q = np.stack([np.sin(th) * np.cos(phi), np.sin(th) * np.sin(phi),
                  np.full(phi.size, np.cos(th))], 1)
    bump = Curve(2, [0, 0, 0, 1, 1, 1], np.array([[0.0], [2.0 * g], [0.0]]))
    sides = []
    for k in range(phi.size):
        C = arc(q[k], q[(k + 1) % phi.size], np.array([0.0, 0.0, np.cos(th)]))
        D = sphere_field(C)
        X, w = Curve(C.degree, C.knots, C.cpw[:, :3]), Curve(C.degree, C.knots, C.cpw[:, 3:])
        a = product(bump, product(_hodograph(X), w))
        b = product(bump, product(X, _hodograph(w)))
        N, W = Curve(D.degree, D.knots, D.cpw[:, :3]), Curve(D.degree, D.knots, D.cpw[:, 3:])
        N, a, b, W = make_compatible([N, a, b, W])
        cpw = np.concatenate([N.points + a.points - b.points, W.points], axis=1)
        sides.append(Side(C, Curve.from_homogeneous(N.degree, N.knots, cpw, rational=True), None,
                          name=f"Edge{k + 1}"))
    return Hole(sides)


def fold_deg(surfs, per_span=4):
    """Largest turn (deg) of the unit normal between neighbouring interior samples
    (``per_span`` per knot span, the rule of freecad/metrics_faces.fold_angle)."""
    def params(knots):
        k = np.unique(knots)
        t = np.concatenate([np.linspace(a, b, per_span + 1)[:-1] for a, b in zip(k[:-1], k[1:])])
        return t[1:]
    worst = 0.0
    for S in surfs:
        us, vs = params(S.knots_u), params(S.knots_v)
        U, V = np.meshgrid(us, vs, indexing="ij")
        d = S.derivatives(U.ravel(), V.ravel(), 1)
        n = np.cross(d[:, 1, 0], d[:, 0, 1]).reshape(us.size, vs.size, 3)
        worst = max(worst, float(angle_deg(n[:-1], n[1:]).max()),
                    float(angle_deg(n[:, :-1], n[:, 1:]).max()))
    return worst


CASES = [((0.0, 170.0, 265.0), 4.0), ((0.0, 120.0, 240.0), 6.0)]


@pytest.mark.parametrize("angles, g", CASES)
def test_leaning_fields_do_not_fold(angles, g):
    """With the lean test the fill neither folds nor loses G1; without cancelling it
    folds (> PROMISE_FOLD_DEG, measured 125 and 146 deg), as it did before the test."""
    hole = leaning_circle(angles, g)
    surfs, rep = fill(hole, angular_tolerance=EPS, measure=True)
    assert rep["singular_corners"] == [0, 1, 2]
    assert fold_deg(surfs) < 0.5 * PROMISE_FOLD_DEG
    assert rep["engine_g1_max_deg"] <= EPS
    assert rep["engine_g1_inside_max_deg"] <= EPS
    assert rep["engine_g0_max"] <= 1e-8
    assert rep["min_weight"] > 0.0
    folded, _ = fill(hole, angular_tolerance=EPS, cancel_tangential=False)
    assert fold_deg(folded) > PROMISE_FOLD_DEG


def test_lean_cancels_large_slow_tangential_part_and_keeps_planes():
    """The leaning fields change slowly (rate under TANGENTIAL_RATE: the old test kept
    them) but lean far over TANGENTIAL_LEAN; cancelled they are perpendicular to the
    side, in the same tangent planes."""
    hole = leaning_circle(*CASES[0])
    raw = prepare(hole, cancel_tangential=False)
    new = prepare(hole)
    t = np.linspace(0.0, 1.0, 101)
    for a, b in zip(raw, new):
        assert tangential.tangential_rate(a.Cw, a.Fw) < tangential.TANGENTIAL_RATE
        assert tangential.tangential_lean(a.Cw, a.Fw) > 2.0 * tangential.TANGENTIAL_LEAN
        assert b.straightened
        assert tangential.tangential_lean(b.Cw, b.Fw) < 1e-6
        assert angle_deg(plane_normals(a.Cw, a.Fw, t), plane_normals(b.Cw, b.Fw, t)).max() < 1e-6


def test_plain_fields_are_not_cancelled():
    """The sphere field of the same arcs is perpendicular to them: lean 0, unchanged."""
    hole = leaning_circle(CASES[0][0], 0.0)
    for s in prepare(hole):
        assert not s.straightened
        assert tangential.tangential_lean(s.Cw, s.Fw) < 1e-9


@pytest.mark.parametrize("make", [lambda: leaning_circle(*CASES[0]),
                                  lambda: scaled_circle((0.0, 170.0, 265.0), 10.0)])
def test_batched_measures_are_the_single_ones(make):
    pairs = [(s.Cw, s.Fw) for s in prepare(make(), cancel_tangential=False)]
    rates, leans, spreads = tangential.tangential_measures(pairs)
    np.testing.assert_array_equal(rates, tangential.tangential_rates(pairs))
    for got, f in ((leans, tangential.tangential_lean), (spreads, tangential.size_spread)):
        np.testing.assert_allclose(got, [f(H, F, tangential.MEASURE_SAMPLES) for H, F in pairs],
                                   rtol=1e-9, atol=1e-12)


def scaled_circle(angles_deg, c):
    """:func:`leaning_circle` without lean, each field multiplied by the quadratic
    ``1 + c t^2`` (ends 1 and ``1 + c``: the field's size varies ``1 + c`` times)."""
    base = leaning_circle(angles_deg, 0.0)
    factor = Curve(2, [0, 0, 0, 1, 1, 1], np.array([[1.0], [1.0], [1.0 + c]]))
    sides = []
    for s in base.sides:
        D = s.D
        N, W = Curve(D.degree, D.knots, D.cpw[:, :3]), Curve(D.degree, D.knots, D.cpw[:, 3:])
        N, W = make_compatible([product(factor, N), W])
        sides.append(Side(s.C, Curve.from_homogeneous(N.degree, N.knots,
                                                      np.concatenate([N.points, W.points], 1),
                                                      rational=True), None, name=s.name))
    return Hole(sides)


def _size_ratio(H, F):
    return tangential.size_spread(H, F)


@pytest.mark.parametrize("c", [3.0, 10.0])
def test_even_size_keeps_planes_and_evens_the_field(c):
    """A field whose size varies ~1 + c times (over SIZE_RATIO; prepare's end weights
    reparameterize the side a little) is rescaled by a positive factor: the same tangent
    planes, its size within 1.5x along the side (c = 0.5: kept)."""
    t = np.linspace(0.0, 1.0, 101)
    for s in prepare(scaled_circle((0.0, 170.0, 265.0), c), cancel_tangential=False):
        assert _size_ratio(s.Cw, s.Fw) > max(tangential.SIZE_RATIO, 0.9 * (1.0 + c))
        new, changed = tangential.even_size(s.Cw, s.Fw)
        assert changed
        assert _size_ratio(s.Cw, new) < 1.5
        assert angle_deg(plane_normals(s.Cw, s.Fw, t), plane_normals(s.Cw, new, t)).max() < 1e-6
        assert np.all(np.einsum("ij,ij->i", plane_normals(s.Cw, s.Fw, t),
                                plane_normals(s.Cw, new, t)) > 0.0)      # s > 0: same side
    for s in prepare(scaled_circle((0.0, 170.0, 265.0), 0.5), cancel_tangential=False):
        assert _size_ratio(s.Cw, s.Fw) < tangential.SIZE_RATIO
        same, changed = tangential.even_size(s.Cw, s.Fw)
        assert not changed and same is s.Fw


def test_evened_fields_fill_within_epsilon():
    """The rescaled hole fills G1 within epsilon, positive weights, no fold."""
    surfs, rep = fill(scaled_circle((0.0, 170.0, 265.0), 10.0), angular_tolerance=EPS,
                      measure=True)
    assert fold_deg(surfs) < 0.5 * PROMISE_FOLD_DEG
    assert rep["engine_g1_max_deg"] <= EPS and rep["engine_g1_inside_max_deg"] <= EPS
    assert rep["engine_g0_max"] <= 1e-8 and rep["min_weight"] > 0.0
