"""Polar caps whose D_v runs along a flat principal direction (issue #8, cone hole).

A round hole in a cone, one closed side starting where the chord from the pole
runs along the cone's ruling (``H q1 ~ 0`` there): the pole quartic's correction
``lambda H q1`` used to turn row 3 backwards next to u = 0 and the cap folded
(Jacobian -1 at v 0.2 - 0.56).  The Jacobian guard of :func:`quartic._guard`
holds it (it replaced the rows at the fit points of 2d9fecb, which measured
row 3 against the boundary's B_v and missed the extrusion sheet's fold,
test_polar_quartic_jacobian.py).  The cone here is the
FreeCAD case's (r 4 -> 2 over 6, cut by a unit cylinder along y at z = 3) with
analytic data; it did not fold before either (the FreeCAD hole's 180-span
boundary fit did), so the tests below are guards and checks of the rows.
"""
import numpy as np

from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.methods.polar import fill as polar_fill, quartic

from polar_cases import interp
from test_polar_fold import jacobian_sign

R0, SLOPE, ZC = 4.0, 1.0 / 3.0, 3.0      # cone r(z) = R0 - SLOPE z; hole: x^2 + (z - ZC)^2 = 1


def _radius(z):
    return R0 - SLOPE * z


def cone_normal(p):
    """Outward unit normal of the cone at (nearly) its points p (k, 3)."""
    th = np.arctan2(p[:, 1], p[:, 0])
    n = np.c_[np.cos(th), np.sin(th), np.full(len(p), SLOPE)]
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def cone_hole(width=1.0):
    """The cone's cut by the cylinder x^2 + (z - 3)^2 = 1 (y > 0), starting at its top
    (the chord from the middle runs along the ruling); D inward, |D| = width, E the
    normal curvature along D of the cone (parallel curvature cos(beta) / r)."""
    def c(t):
        phi = 2 * np.pi * t
        x, z = np.sin(phi), ZC + np.cos(phi)
        return np.c_[x, np.sqrt(_radius(z) ** 2 - x ** 2), z]

    def tangent(t, h=1e-6):
        return (c(t + h) - c(t - h)) / (2 * h)

    def d(t):
        p = c(t)
        T = tangent(t)
        T /= np.linalg.norm(T, axis=1, keepdims=True)
        return width * np.cross(cone_normal(p), T)

    def e(t):
        p = c(t)
        th = np.arctan2(p[:, 1], p[:, 0])
        eth = np.c_[-np.sin(th), np.cos(th), np.zeros_like(th)]
        r = np.hypot(p[:, 0], p[:, 1])
        k = 1 / np.sqrt(1 + SLOPE ** 2) / r
        a = np.sum(d(t) * eth, axis=1)
        return -(k * a * a)[:, None] * cone_normal(p)

    return Hole([Side(interp(c, 241), interp(d, 241), interp(e, 241), name="cone_cut")])


def test_cone_hole_is_counter_clockwise_with_inward_d():
    hole = cone_hole()
    s = hole.sides[0]
    t = np.linspace(0.02, 0.98, 9)
    mid = np.array([0.0, _radius(ZC), ZC])
    assert np.all(np.sum(s.D(t) * (mid - s.C(t)), axis=1) > 0)
    assert np.allclose(s.C(np.array([0.0])), s.C(np.array([1.0])), atol=1e-9)


def test_cone_cap_does_not_fold_along_the_ruling():
    """Sampled Jacobian positive on rings v 0.1 - 0.9 and the pole quartic still lowers
    its residual (a guard: this smooth cone cap did not fold before either; the
    FreeCAD cone hole of tests/freecad/test_robustness_faces.py did)."""
    (S,), rep = polar_fill.fill(cone_hole())
    assert jacobian_sign(S, cone_normal, v=np.linspace(0.1, 0.9, 17)) > 0.3
    before, after = rep["pole_quartic_residual"]
    assert after < 0.9 * before


def test_hold_rows_only_where_row_3_runs_back():
    """Without H q1 ~ 0 (a sphere's cap) the active set adds nothing: same rows bit for bit."""
    from polar_cases import sphere_ngon
    hole = sphere_ngon(5)
    (S1,), _ = polar_fill.fill(hole)
    passes, quartic.HOLD_PASSES = quartic.HOLD_PASSES, 0
    try:
        (S0,), _ = polar_fill.fill(hole)
    finally:
        quartic.HOLD_PASSES = passes
    assert np.array_equal(S0.cpw, S1.cpw)


def test_basis_rows_equal_basis_at():
    """space.basis_rows (vectorised A2.3) gives basis_at's columns and derivatives."""
    from freecad_polarfill.methods.polar import space
    rng = np.random.default_rng(8)
    (S,), _ = polar_fill.fill(cone_hole())
    knots = S.knots_u
    t = np.sort(rng.uniform(0, 1, 40))
    c0, d0 = space.basis_at(knots, 6, t, 1)
    c1, d1 = space.basis_rows(knots, 6, t, 1)
    assert np.array_equal(c0, c1)
    assert np.allclose(d0, d1, rtol=1e-10, atol=1e-9 * np.abs(d0).max())


def test_fit_point_rows_hold_row_3_forward_on_a_ruling():
    """After the correction no fit point has row 3 running backwards against row 2
    (j3 >= 0 with the boundary's B_v) on the cone cap."""
    from freecad_polarfill.methods.polar import space
    cap = {}
    orig = quartic.smooth_pole_quartic

    def spy(rows, knots, *a, **k):
        out = orig(rows, knots, *a, **k)
        cap.update(rows=rows, out=out[0], knots=knots)
        return out
    polar_fill.quartic.smooth_pole_quartic = spy
    try:
        polar_fill.fill(cone_hole())
    finally:
        polar_fill.quartic.smooth_pole_quartic = orig
    knots = cap["knots"]
    t = space.sample_params(knots, 6, quartic.POINTS)
    cols, ders = space.basis_rows(knots, 6, t, 1)
    r2, r3 = (np.einsum("kj,kjd->kd", ders[:, 1], cap[w][cols, j, :3])
              for w, j in (("rows", 2), ("out", 3)))
    R = cap["rows"][:, :, :3]
    bv = np.einsum("kj,kjd->kd", ders[:, 0], 6 * (R[cols, 6] - R[cols, 5]))
    n2 = np.cross(r2, bv)
    j2 = np.linalg.norm(n2, axis=1)
    j3 = np.einsum("kd,kd->k", np.cross(r3, bv), n2 / j2[:, None])
    assert (j3 / j2).min() > 0
