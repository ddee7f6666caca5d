"""Polar caps that must not fold (issue #4 quality, the fold metric of 0f36a37).

The hole of ``bench/cases.py::conic_hole`` in closed form: a cylinder cut by a
square prism turned 45 degrees, four ellipse arcs meeting at axial and
circumferential corners.  Before the joint quartic fit (quartic.py) row 3 of
the cap ran backwards next to every corner and the cap folded there (the
sampled Jacobian changed sign for |u - u_c| < ~0.004 at v = 0.85-0.92).
"""
import numpy as np
import pytest

from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.methods.polar import fill as polar_fill, quartic, space, star

from polar_cases import interp, sphere_ngon

R_CYL, HALF = 8.0, 3.0 * np.sqrt(2.0)        # bench conic_hole: r 8, prism radius 3 sqrt 2


def _conic_side(t0, t1, sy, sz, k):
    """Side on the cylinder r = R_CYL (x < 0) and the plane ``sy y + sz z = HALF``.

    Neighbour S(theta, z) = (R cos theta, R sin theta, z); the transversal curve
    moves (theta, z) by s (a, b) with D = n x T |D| (n the outward normal), so
    E = -R a^2 n (a = D . e_theta / R).
    """
    def theta(t):
        return t0 + (t1 - t0) * t

    def c(t):
        th = theta(t)
        y = R_CYL * np.sin(th)
        return np.c_[R_CYL * np.cos(th), y, (HALF - sy * y) / sz]

    def d(t):
        th = theta(t)
        dc = (t1 - t0) * np.c_[-R_CYL * np.sin(th), R_CYL * np.cos(th),
                               -sy * R_CYL * np.cos(th) / sz]
        n = np.c_[np.cos(th), np.sin(th), np.zeros_like(th)]
        T = dc / np.linalg.norm(dc, axis=1, keepdims=True)
        return HALF * np.cross(n, T)

    def e(t):
        th = theta(t)
        n = np.c_[np.cos(th), np.sin(th), np.zeros_like(th)]
        eth = np.c_[-np.sin(th), np.cos(th), np.zeros_like(th)]
        a = np.sum(d(t) * eth, axis=1) / R_CYL
        return -R_CYL * (a * a)[:, None] * n

    return Side(interp(c, 121), interp(d, 121), interp(e, 121), name=f"ellipse{k}")


def conic_hole():
    """The four ellipse arcs, counter-clockwise seen from outside (C' x D along +n)."""
    tc = np.arcsin(HALF / R_CYL)
    # corners (theta): y = +HALF (z = 0), y = 0 (z = -HALF), y = -HALF, y = 0 (z = +HALF)
    signs = [(1, -1), (-1, -1), (-1, 1), (1, 1)]
    ths = [(np.pi - tc, np.pi), (np.pi, np.pi + tc), (np.pi + tc, np.pi), (np.pi, np.pi - tc)]
    return Hole([_conic_side(a, b, sy, sz, k) for k, ((a, b), (sy, sz)) in
                 enumerate(zip(ths, signs))])


def jacobian_sign(S, normal_of, nu=3000, v=(0.5, 0.7, 0.8, 0.85, 0.9, 0.92, 0.95, 0.98)):
    """min over samples of ``(S_u x S_v) . n / (|S_u| |S_v|)``, n = normal_of(points)."""
    u = (np.arange(nu) + 0.5) / nu
    U, V = np.meshgrid(u, np.asarray(v, float), indexing="ij")
    d = S.derivatives(U.ravel(), V.ravel(), 1)
    su, sv = d[:, 1, 0], d[:, 0, 1]
    n = normal_of(d[:, 0, 0])
    j = np.einsum("kd,kd->k", np.cross(su, sv), n)
    return float((j / (np.linalg.norm(su, axis=1) * np.linalg.norm(sv, axis=1))).min())


def _cylinder_normal(p):
    """Outward unit normal of the cylinder at (nearly) its points p (k, 3)."""
    r = np.c_[p[:, 0], p[:, 1], np.zeros(len(p))]
    return r / np.linalg.norm(r, axis=1, keepdims=True)


def test_conic_hole_is_counter_clockwise_with_inward_d():
    hole = conic_hole()
    t = np.linspace(0.05, 0.95, 7)
    mid = np.mean([s.C(np.array([0.5]))[0] for s in hole.sides], axis=0)
    for k, s in enumerate(hole.sides):
        c, d = s.C(t), s.D(t)
        assert np.all(np.sum(d * (mid - c), axis=1) > 0), k
        nxt = hole.sides[(k + 1) % 4]
        assert np.allclose(s.C(np.array([1.0])), nxt.C(np.array([0.0])), atol=1e-9)


def test_conic_cap_does_not_fold_next_to_its_corners():
    """The sampled Jacobian keeps its sign over the whole cap (before: -1 at v 0.8-0.92
    next to each corner), and the pole still converges (joint fit: better than before)."""
    hole = conic_hole()
    (S,), rep = polar_fill.fill(hole)
    assert jacobian_sign(S, _cylinder_normal) > 0.3
    assert S.weights.min() > 0
    res_before, res_after = rep["pole_quartic_residual"]
    assert res_after < 0.05 * res_before


def test_conic_cap_without_quartic_does_not_fold():
    """The radial Hermite alone (no quartic correction) does not fold either: the fold
    came from the correction, not from the boundary or pole data."""
    hole = conic_hole()
    (S,), rep = polar_fill.fill(hole, pole_quartic=False)
    assert jacobian_sign(S, _cylinder_normal) > 0.3
    assert rep["pole_quartic_residual"] is None


def test_joint_form_keeps_sphere_fit_and_is_scale_free():
    """On a sphere (H q1 never 0) lambda can absorb any form: the form stays the one
    fitted alone and the result is the same at 1e-3 of the size to 1e-11."""
    (S0,), r0 = polar_fill.fill(sphere_ngon(5, phase=0.3))
    (S1,), r1 = polar_fill.fill(sphere_ngon(5, r=2e-3, phase=0.3))
    assert np.abs(S1.points / 1e-3 - S0.points).max() < 1e-10
    before, after = r0["pole_quartic_residual"]
    assert after < before / 1e3


def test_star_poles_makes_a_turning_back_polygon_monotone():
    """Seeded: a circle's 24 poles with two angles pushed back; the fixed polygon turns
    one way with the minimal step, the radii are kept, a monotone polygon is returned
    as is."""
    rng = np.random.default_rng(7)
    m = 24
    th = 2 * np.pi * np.arange(m) / m + rng.uniform(-0.02, 0.02, m)
    th[10] = th[9] - 0.03
    th[11] = th[10] - 0.01                                      # two steps backwards
    r = rng.uniform(0.8, 1.2, m)
    ab = np.c_[r * np.cos(th), r * np.sin(th)]
    out, back = star.star_poles(ab)
    assert back == 2
    a = np.arctan2(out[:, 1], out[:, 0])
    step = np.angle(np.exp(1j * (np.roll(a, -1) - a)))
    assert step.min() >= star.STAR_GAP * 2 * np.pi / m * (1 - 1e-9)
    assert np.allclose(np.hypot(out[:, 0], out[:, 1]), r)
    assert np.isclose(step.sum(), 2 * np.pi)
    ok = np.c_[np.cos(2 * np.pi * np.arange(m) / m), np.sin(2 * np.pi * np.arange(m) / m)]
    same, b0 = star.star_poles(ok)
    assert same is ok and b0 == 0
    # the cubic curve of the fixed poles turns one way (variation diminishing)
    knots = space.periodic_knots(np.arange(m) / m, np.ones(m, int), 3)
    t = np.linspace(0, 1, 4001)[:-1]
    for P, monotone in ((ab, False), (out, True)):
        c = space.values(knots, 3, P, t)
        d = space.values(knots, 3, P, t, 1)
        cross = c[:, 0] * d[:, 1] - c[:, 1] * d[:, 0]
        assert (cross.min() > 0) == monotone


def test_fairing_rows_integrate_the_squared_derivative():
    """|F x|^2 is int |x'|^2 du (exact Gauss quadrature of a degree-10 integrand)."""
    rng = np.random.default_rng(3)
    brk = np.sort(np.concatenate([[0.0], rng.uniform(0, 1, 9)]))
    knots = space.periodic_knots(brk, np.ones(brk.size, int) * 2, 6)
    m = space.n_ctrl(knots, 6)
    x = rng.normal(size=m)
    F, cols = space.fairing_rows(knots, 6, 1)
    got = np.sum(np.einsum("kj,kj->k", F, x[cols]) ** 2)
    t = np.linspace(0, 1, 200001)
    want = np.trapz(space.values(knots, 6, x[:, None], t, 1)[:, 0] ** 2, t)
    assert got == pytest.approx(want, rel=1e-6)


def test_corner_speed_row_is_what_it_claims():
    """quartic._corner_rows: j3_0 + c . lambda equals the speed of the corrected row 3."""
    hole = conic_hole()
    rng = np.random.default_rng(5)
    captured = {}
    orig = quartic.smooth_pole_quartic

    def spy(rows, knots, X, Y, N, H, corners=()):
        captured.update(rows=rows, knots=knots, corners=np.asarray(corners), X=X, Y=Y, H=H)
        return orig(rows, knots, X, Y, N, H, corners)

    quartic.smooth_pole_quartic = spy
    try:
        polar_fill.fill(hole)
    finally:
        quartic.smooth_pole_quartic = orig
    rows, knots, cu = captured["rows"], captured["knots"], captured["corners"]
    T = np.stack([captured["X"], captured["Y"]], axis=1)
    d1 = 6 * (rows[:, 1, :3] - rows[:, 0, :3])
    gT = ((d1 @ T) @ captured["H"]) @ T.T
    cr, cc, need, _ = quartic._corner_rows(rows, knots, cu, gT)
    lam = rng.normal(size=rows.shape[0])
    moved = rows.copy()
    moved[:, 3, :3] += lam[:, None] * gT / 120
    _, _, need2, _ = quartic._corner_rows(moved, knots, cu, gT)
    # need = CORNER_SPEED j2 - j3; moving row 3 changes j3 by c . lambda, j2 not at all
    assert np.allclose(need - need2, np.einsum("rj,rj->r", cr, lam[cc]), rtol=1e-9, atol=1e-12)
    assert cr.shape[0] == 4


def test_faired_fit_does_not_jump_across_a_tiny_span():
    """Seeded: a degree-6 fit (3 Gauss points a span, as quadric.follow) of a smooth
    function on breaks with a C0 pair 1e-4 apart.  Without the roughness rows the
    poles there are nearly free and the fit's derivative jumps by orders of magnitude
    (the bumpy cap's 42 deg ripple); with them it stays near the function's."""
    rng = np.random.default_rng(11)
    brk = np.array([0.0, 0.2, 0.4, 0.6, 0.6001, 0.8])
    knots = space.periodic_knots(brk, np.array([2, 2, 2, 6, 6, 2]), 6)
    m = space.n_ctrl(knots, 6)
    t = space.sample_params(knots, 6, 3)
    B, cols = space.design_rows(knots, 6, t)
    y = np.sin(2 * np.pi * t) + 1e-6 * rng.normal(size=t.size)
    tt = np.linspace(0.59, 0.61, 2001)
    slope = 2 * np.pi
    plain = space.cyclic_lsq(B, cols, y, m, 1e-12)
    fair = space.faired_lsq(B, cols, y, m, knots, 6, 1e-6, 1e-12)
    d_plain = np.abs(space.values(knots, 6, plain[:, None], tt, 1)).max()
    d_fair = np.abs(space.values(knots, 6, fair[:, None], tt, 1)).max()
    assert d_plain > 10 * slope
    assert d_fair < 1.5 * slope
    near = space.values(knots, 6, fair[:, None], tt)[:, 0]
    assert np.abs(near - np.sin(2 * np.pi * tt)).max() < 1e-3
    assert np.abs(space.spline_values(B, cols, fair[:, None])[:, 0] - y).max() < 1e-3


def _corner_ratios(hole, speed):
    """j3 / j2 at the corners of the corrected rows, with CORNER_SPEED = speed."""
    out = {}
    orig, keep = quartic.smooth_pole_quartic, quartic.CORNER_SPEED

    def spy(rows, knots, X, Y, N, H, corners=()):
        new, res = orig(rows, knots, X, Y, N, H, corners)
        T = np.stack([X, Y], axis=1)
        gT = (((6 * (rows[:, 1, :3] - rows[:, 0, :3])) @ T) @ H) @ T.T
        for key, r in (("before", rows), ("after", new)):
            _, _, need, _ = quartic._corner_rows(r, knots, corners, gT)
            quartic.CORNER_SPEED += 1.0
            _, _, need1, _ = quartic._corner_rows(r, knots, corners, gT)
            quartic.CORNER_SPEED -= 1.0
            out[key] = quartic.CORNER_SPEED - need / (need1 - need)
        return new, res

    quartic.smooth_pole_quartic, quartic.CORNER_SPEED = spy, speed
    try:
        (S,), rep = polar_fill.fill(hole)
    finally:
        quartic.smooth_pole_quartic, quartic.CORNER_SPEED = orig, keep
    return out, S


def test_corner_rows_hold_row_3_at_the_target_speed():
    """With a target above what the joint fit leaves at the circumferential corners of
    the conic hole (0.91; the axial ones, where H q1 = 0 and the correction cannot act,
    keep the Hermite's 0.6), the weighted corner rows bring them up to it (to 2 %)
    and the cap still does not fold."""
    hole = conic_hole()
    free, _ = _corner_ratios(hole, -1.0)               # no corner row active
    assert np.allclose(free["before"], 0.6, atol=0.02)
    axial = np.abs(free["after"] - 0.6) < 1e-6
    assert axial.sum() == 2 and np.all(free["after"][~axial] < 0.95)
    held, S = _corner_ratios(hole, 1.0)
    assert np.all(held["after"][~axial] > 0.98)
    assert np.allclose(held["after"][axial], 0.6, atol=1e-6)
    assert jacobian_sign(S, _cylinder_normal) > 0.3
