"""Coons fill, Yang 2006 §6 step 7 (l_s / l_e keep the weights next to the inner curves
positive), the end residuals of the inner cross derivatives, the central normal of a
tube end (§4) and flat corners where the boundary's curvature jumps.  No FreeCAD."""
import numpy as np
import pytest

from freecad_polarfill.errors import FillError
from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.methods import get
from freecad_polarfill.methods.coons import cross
from freecad_polarfill.methods.coons.boundary import Half, split_halves
from freecad_polarfill.methods.coons.center import centre
from freecad_polarfill.methods.coons.cross import inner_cross
from freecad_polarfill.methods.coons.inner import inner_curves
from freecad_polarfill.methods.coons.prepare import curvature_jumps, prepare
from freecad_polarfill.methods.coons.spline4 import spline
from freecad_polarfill.methods.coons.splines import angle_deg, at, plane_normals
from freecad_polarfill.nurbs import Curve, reparam

from coons_cases import hyperplane_residual, sphere_hole

T = np.linspace(0.0, 1.0, 41)


def _steps(hole):
    data = prepare(hole)
    out, inn = split_halves(data)
    cen = centre(data)
    ci, _ = inner_curves(cen, data)
    return data, out, inn, cen, ci


def _reweighted(out, k, alpha):
    """out[k] with its half Möbius-reparameterized (same points, same midpoint weight):
    the homogeneous tangent at the midpoint gets a large weight derivative."""
    h = out[k].edge
    C = Curve.from_homogeneous(h.degree, h.knots, spline(h).points, rational=True)
    M = reparam.mobius(C, alpha)
    M = reparam.scale_weights(M, spline(h).points[-1, 3] / M.cpw[-1, -1])
    new = list(out)
    new[k] = Half(spline(Curve(M.degree, M.knots, M.cpw)), out[k].field, out[k].side)
    return new


def _sv_weights(ci, x):
    """Weights of the poles of CI - X / 3 (the Coons pole row next to the inner curve)."""
    Q = cross._ELEV[(3, x.degree)] @ spline(ci).points             # degree elevation
    return Q[:, 3] - spline(x).points[:, 3] / 3.0


@pytest.fixture(scope="module")
def heavy():
    """A sphere hole whose first half has E4(CL'(1)) = 1.63 at the midpoint (condition (2)
    still holds: w - E4 / 3 = 0.37 > 0)."""
    data, out, inn, cen, ci = _steps(sphere_hole(4, jitter=0.2, seed=3))
    out = _reweighted(out, 0, 0.9)
    return out, inn, cen, ci


def test_unscaled_field_has_a_negative_weight_and_the_ratio_removes_it(heavy):
    out, inn, cen, ci = heavy
    e = at(out[0].edge, 1.0, 1)
    assert e[1, 3] == pytest.approx(1.628, abs=1e-3) and e[0, 3] - e[1, 3] / 3 > 0.3
    xa1, xb1 = inner_cross(ci, out, inn, cen, ratio=1.0)
    assert min(_sv_weights(ci[0], xa1[0]).min(), _sv_weights(ci[0], xb1[0]).min()) < -0.8
    info = {}
    xa, xb = inner_cross(ci, out, inn, cen, info)
    lam = info["ratios"][0]
    assert 2.0 < lam < 2.4 and info["ratios"][1:] == [1.0, 1.0, 1.0]
    w = np.r_[_sv_weights(ci[0], xa[0]), _sv_weights(ci[0], xb[0])]
    margin = cross.WEIGHT_MARGIN * min(spline(ci[0]).points[[0, 3], 3])
    assert w.min() >= margin * (1 - 1e-9) and w.min() == pytest.approx(margin, rel=1e-6)
    assert info["sv_weight_min"] == pytest.approx(min(
        min(_sv_weights(c, x).min() for c, x in zip(ci, xs)) for xs in (xa, xb)))
    # the closest such ratio to 1: a little less and a weight is below the margin
    xa2, xb2 = inner_cross(ci, out, inn, cen, ratio=0.98 * lam)
    assert min(_sv_weights(ci[0], xa2[0]).min(), _sv_weights(ci[0], xb2[0]).min()) < margin


def test_scaled_fields_keep_g1_along_the_inner_curve_and_exact_ends(heavy):
    """Matrix (12) stays singular for the scaled fields; the end vectors are unchanged."""
    out, inn, cen, ci = heavy
    xa, xb = inner_cross(ci, out, inn, cen)
    xa1, xb1 = inner_cross(ci, out, inn, cen, ratio=1.0)
    n = len(ci)
    assert hyperplane_residual(ci, xa, xb, T) < 1e-12
    for j in range(n):
        for x, x1 in ((xa[j], xa1[j]), (xb[j], xb1[j])):
            assert np.allclose(at(x, 0.0)[0], at(x1, 0.0)[0], atol=1e-13)
            assert np.allclose(at(x, 1.0)[0], at(x1, 1.0)[0], atol=1e-13)
        na, nb = plane_normals(ci[j], xa[j], T[1:]), plane_normals(ci[j], xb[j], T[1:])
        assert angle_deg(na, -nb).max() < 1e-8
    assert np.allclose(at(xa[0], 0.0)[0], at(out[0].edge, 1.0, 1)[1], atol=1e-13)
    # the scaled field differs from the unscaled one in the middle
    assert np.abs(xa[0](T) - xa1[0](T)).max() > 1e-2


def test_ordinary_holes_need_no_scaling():
    data, out, inn, cen, ci = _steps(sphere_hole(5, jitter=0.3, seed=7))
    info = {}
    xa, xb = inner_cross(ci, out, inn, cen, info)
    assert info["ratios"] == [1.0] * 5 and info["sv_weight_min"] > 0.5
    assert info["end_residual_max"] < 1e-13


def _tilted_inn(inn, k, angle):
    """inn[k] with its midpoint tangent turned by ``angle`` (rad) out of the tangent plane."""
    h = spline(inn[k].edge)
    P = h.points.copy()
    d = P[-1, :3] - P[-2, :3]
    n = P[-1, :3] / np.linalg.norm(P[-1, :3])          # the sphere's normal there
    P[-2, :3] -= angle * np.linalg.norm(d) * n
    new = list(inn)
    new[k] = Half(spline(Curve(h.degree, h.knots, P)), inn[k].field, inn[k].side)
    return new


def test_midpoint_kink_from_a_joined_side_is_absorbed_exactly():
    """A side joined from two edges at its midpoint: the halves' tangents there agree only
    to the jets' fit error (1e-8 on a torus seam).  The ends stay exact, the inner edge's
    G1 is off by about that angle, and a real kink raises a FillError naming the curve."""
    data, out, inn, cen, ci = _steps(sphere_hole(4, jitter=0.2, seed=3))
    bad = _tilted_inn(inn, 1, 1e-8)
    info = {}
    xa, xb = inner_cross(ci, out, bad, cen, info)
    assert 1e-9 < info["end_residual_max"] < 1e-7
    assert np.allclose(at(xb[0], 0.0)[0], at(bad[1].edge, 1.0, 1)[1], atol=1e-14)
    na, nb = plane_normals(ci[0], xa[0], T[1:]), plane_normals(ci[0], xb[0], T[1:])
    assert angle_deg(na, -nb).max() < 1e-5
    with pytest.raises(FillError, match="midpoint of inner curve 0"):
        inner_cross(ci, out, _tilted_inn(inn, 1, 1e-3), cen)


def _wall_hole(curve):
    """One closed side on a vertical wall: D = +z (the wall continues upwards)."""
    D = Curve(curve.degree, curve.knots, np.tile([0.0, 0.0, 1.0], (curve.n_ctrl, 1)))
    return Hole([Side(curve, D, None, name="Rim")])


def _circle():
    s = np.sqrt(0.5)
    pts = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1],
                    [1, 0]], float)
    w = np.array([1, s, 1, s, 1, s, 1, s, 1])
    knots = np.r_[0, 0, 0, .25, .25, .5, .5, .75, .75, 1, 1, 1]
    return Curve(2, knots, np.c_[pts, np.zeros(9)], w)


def _circle_and_ellipse():
    """Upper unit half circle then lower half ellipse (semi-axes 1, 0.5): closed, C1 in
    3D, curvature 1 on one side of (+-1, 0) and 4 on the other."""
    s = np.sqrt(0.5)
    pts = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -.5], [0, -.5],
                    [1, -.5], [1, 0]], float)
    w = np.array([1, s, 1, s, 1, s, 1, s, 1])
    knots = np.r_[0, 0, 0, .25, .25, .5, .5, .75, .75, 1, 1, 1]
    return Curve(2, knots, np.c_[pts, np.zeros(9)], w)


def _wall_normal(p):
    n = np.c_[p[:, 0], p[:, 1], np.zeros(len(p))]
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def test_tube_end_centre_normal_from_the_boundary():
    """Neighbour normals horizontal (they cancel): the central normal is the boundary's
    plane normal, oriented by the loop (counter-clockwise about +z), and the centre is
    kept where the cross derivatives lead (above the rim), so the cap is a dome."""
    hole = _wall_hole(_circle())
    data = prepare(hole)
    cen = centre(data)
    assert np.allclose(cen.normal, [0, 0, 1], atol=1e-12)
    assert cen.point[2] > 0.3 and np.linalg.norm(cen.point[:2]) < 0.05
    surfs, rep = get("coons")(hole, angular_tolerance=0.1, measure=True)
    assert rep["engine_g0_max"] < 1e-12
    assert rep["engine_g1_boundary_max_deg"] <= 0.1 and rep["g1_inner_max_deg"] <= 0.1
    assert rep["min_weight"] > 0
    # the reversed loop gets the reversed normal
    rev = Curve.from_homogeneous(2, 1 - _circle().knots[::-1], _circle().cpw[::-1], True)
    assert np.allclose(centre(prepare(_wall_hole(rev))).normal, [0, 0, -1], atol=1e-12)


def test_flat_corner_at_a_curvature_jump_is_moved(monkeypatch):
    """The rim's start (1, 0) is a curvature jump (1 -> 4): split at t = 0, 1/3, 2/3 one
    patch corner sits on it and no twist keeps the tangent planes there (§7.2 gave up on
    the capsule and the tube end); the loop is re-cut away from both jumps instead."""
    from freecad_polarfill.methods.coons import prepare as prep
    hole = _wall_hole(_circle_and_ellipse())
    data = prepare(hole)
    assert curvature_jumps(data, hole.size()) == []
    assert [s.name for s in data] == [f"Rim part {i}/3" for i in (1, 2, 3)]
    surfs, rep = get("coons")(hole, angular_tolerance=0.1, measure=True)
    assert rep["engine_g0_max"] < 1e-12
    assert rep["engine_g1_boundary_max_deg"] <= 0.1 and rep["g1_inner_max_deg"] <= 0.1
    assert rep["min_weight"] > 0
    # without the move the jump is a patch corner: no twist keeps the planes next
    # to it, so the twist is confined to a short stretch there and reported
    monkeypatch.setattr(prep, "move_flat_corners", lambda sides, size, flat=None: sides)
    assert curvature_jumps(prepare(hole), hole.size()) == [0]
    _, bad = get("coons")(hole, angular_tolerance=0.1, measure=True)
    (unmet,) = bad["twist_unmet"]
    assert unmet["deviation_deg"] > 30
