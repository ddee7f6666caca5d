"""The pole quartic's correction never turns the cap's Jacobian (issue #8, extrusion sheet).

Where the pole's D_v runs along a nearly flat principal direction (``H q1 ~ 0``:
the ruling of an extruded sheet) the correction ``lambda H q1`` of
:mod:`quartic` moves F4 by ``|H q1|^2 lambda / 6`` only, so lambda grows like
``6 r / |H q1|^2`` for a non-form residual r there, and ``dR_3`` becomes a
narrow spike.  On the FreeCAD extrusion-sheet hole (a few 4e-4 u-spans at the
ruling) its u-derivative turned ``S_u`` backwards in the middle of the cap
(Jacobian -0.13 at v 0.26 - 0.48, 349 samples), which the old no-fold rows,
measured against the boundary's B_v (41 deg away from S_v there), did not see.
The analytic sheet below has the same ruling; the tiny spans and a non-form
residual there are put in by knot insertion and a seeded bump of row 4, and the
global cut ``LIMIT`` (which let the FreeCAD correction reach 11x the local
S_vvv) is switched off so that only the Jacobian rows guard the cap.
"""
from math import comb

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.methods.polar import fill as polar_fill, quartic, space

from polar_cases import interp

SHEET = CubicSpline([0, 2, 4, 6, 8], [0, 0.8, 0.1, 0.9, 0.3])   # y = f(x), extruded along z


def _normal(p):
    n = np.c_[-SHEET(p[:, 0], 1), np.ones(len(p)), np.zeros(len(p))]
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def _side(a, b, width, k):
    """Straight in (x, z) from a to b, lifted onto the sheet; D = width n x T, E its
    normal curvature part (II(D, D) = D_x^2 f'' n_y)."""
    def c(t):
        xz = a[None] + t[:, None] * (b - a)[None]
        return np.c_[xz[:, 0], SHEET(xz[:, 0]), xz[:, 1]]

    def d(t):
        p = c(t)
        dx, dz = b - a
        T = np.c_[np.full(len(t), dx), SHEET(p[:, 0], 1) * dx, np.full(len(t), dz)]
        return width * np.cross(_normal(p), T / np.linalg.norm(T, axis=1, keepdims=True))

    def e(t):
        p, D = c(t), d(t)
        n = _normal(p)
        return (D[:, 0] ** 2 * SHEET(p[:, 0], 2) * n[:, 1])[:, None] * n

    return Side(interp(c, 121), interp(d, 121), interp(e, 121), name=f"side{k}")


def extrusion_hole(width=1.77):
    """The robustness table's extrusion_sheet hole in closed form: a square of
    circumradius 1.2 turned by 0.3 rad about y, centred at x = 4, z = 3."""
    ph = 0.3 + 2 * np.pi * np.arange(4) / 4
    V = np.c_[4.0 + 1.2 * np.cos(ph), 3.0 - 1.2 * np.sin(ph)]
    return Hole([_side(V[k], V[(k + 1) % 4], width, k) for k in range(4)])


def _quartic_input(hole):
    """The arguments fill() passes to smooth_pole_quartic (without the follow step, which
    comes after it and, on a height field, replaces its fourth-order term: fill may then
    skip the correction)."""
    got = {}
    orig = quartic.smooth_pole_quartic

    def spy(*args, **kw):
        got["args"] = args
        return orig(*args, **kw)
    polar_fill.quartic.smooth_pole_quartic = spy
    try:
        polar_fill.fill(hole, follow_quadric=False)
    finally:
        polar_fill.quartic.smooth_pole_quartic = orig
    return got["args"]


def _refine(rows, knots, u0, n=10, h=4.2e-4):
    """The same rows in the space with n extra simple breaks h apart around u0."""
    brk, mult = space.sorted_unique(knots[6:-6], return_counts=True)
    new = u0 + h * (np.arange(n) - n / 2)
    new = new[np.min(np.abs(new[:, None] - brk[None]), axis=1) > h / 4]
    b2 = np.concatenate([brk[:-1], new])
    m2 = np.concatenate([mult[:-1], np.ones(new.size, int)])
    o = np.argsort(b2)
    k2 = space.periodic_knots(b2[o], m2[o], 6)
    t = space.sample_params(k2, 6, 8)
    vals = space.values(knots, 6, rows.reshape(len(rows), -1), t)
    return space.represent_samples(k2, 6, t, vals).reshape(-1, 7, 4), k2


def _greville(knots, m):
    return np.array([knots[i + 1:i + 7].mean() for i in range(m)]) % 1


def relative_jacobian(before, after, knots, nu=4000, v=np.linspace(0.05, 0.95, 19)):
    """min over a (u, v) grid of ``(S_u x S_v) . n0 / |S_u x S_v|_0`` of the radial
    family ``after`` against ``before`` (n0 its unit normal): 1 where nothing moved,
    below 0 where the correction turned the cap."""
    u = (np.arange(nu) + 0.5) / nu
    b6 = np.array([[comb(6, i) * x ** i * (1 - x) ** (6 - i) for i in range(7)] for x in v])
    b5 = np.array([[comb(5, i) * x ** i * (1 - x) ** (5 - i) for i in range(6)] for x in v])

    def su_sv(rows):
        R = rows[:, :, :3]
        P = np.stack([space.values(knots, 6, R[:, i], u) for i in range(7)], axis=1)
        D = np.stack([space.values(knots, 6, R[:, i], u, 1) for i in range(7)], axis=1)
        return (np.einsum("vi,kid->kvd", b6, D),
                6 * np.einsum("vi,kid->kvd", b5, np.diff(P, axis=1)))
    n0 = np.cross(*su_sv(before))
    j0 = np.linalg.norm(n0, axis=2)
    j = np.einsum("kvd,kvd->kv", np.cross(*su_sv(after)), n0) / j0 ** 2
    return float(j.min())


@pytest.fixture(scope="module")
def ruling_case():
    rows, knots, X, Y, N, H, corners = _quartic_input(extrusion_hole())
    T = np.stack([X, Y], axis=1)
    hq = np.linalg.norm(((6 * (rows[:, 1, :3] - rows[:, 0, :3])) @ T) @ H, axis=1)
    u_star = _greville(knots, len(rows))[np.argmin(hq)]          # q1 along the ruling
    rows, knots = _refine(rows, knots, u_star)
    return rows, knots, X, Y, N, H, corners, u_star


def test_the_sheet_has_a_ruling_at_the_pole(ruling_case):
    """H is nearly singular (|k_min| < 2 % of k_max) and q1 passes along its flat direction."""
    rows, knots, X, Y, N, H, corners, u_star = ruling_case
    k = np.linalg.eigvalsh(H)
    assert abs(k).min() < 0.02 * abs(k).max()
    T = np.stack([X, Y], axis=1)
    hq = np.linalg.norm(((6 * (rows[:, 1, :3] - rows[:, 0, :3])) @ T) @ H, axis=1)
    assert hq.min() < 0.05 * np.median(hq)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_correction_does_not_turn_the_jacobian_at_a_ruling(ruling_case, seed, monkeypatch):
    """Seeded bumps of row 4 at the ruling (a non-form F4 residual where H q1 ~ 0):
    the corrected radial family keeps the uncorrected one's orientation everywhere
    (before the Jacobian guard: -2.3 .. -4.9; with it 0.14 .. 0.18), and the correction
    still lowers the non-form residual."""
    rows, knots, X, Y, N, H, corners, u_star = ruling_case
    monkeypatch.setattr(quartic, "LIMIT", np.inf)
    rng = np.random.default_rng(seed)
    amp, width = rng.uniform(0.05, 0.1), rng.uniform(0.008, 0.012)
    du = (_greville(knots, len(rows)) - u_star + 0.5) % 1 - 0.5
    bumped = rows.copy()
    bumped[:, 4, :3] += (amp * np.abs(rows[:, 4, :3] @ N).max()
                         * np.exp(-(du / width) ** 2))[:, None] * N[None]
    out, (before, after) = quartic.smooth_pole_quartic(bumped, knots, X, Y, N, H, corners)
    assert relative_jacobian(bumped, out, knots) > 0.1
    assert after < before


def _random_rows(rng, m=40):
    """Seeded degree-6 radial rows (m, 7, 4) of a fair-ish cap on uniform breaks
    (a disc of radius 1 in z = 0 plus noise) and its knot vector."""
    knots = space.periodic_knots(np.arange(m) / m, np.ones(m, int), 6)
    th = 2 * np.pi * (np.arange(m) + 3.5) / m
    v = np.arange(7) / 6
    rows = np.zeros((m, 7, 4))
    rows[..., 0] = v[None] * np.cos(th)[:, None]
    rows[..., 1] = v[None] * np.sin(th)[:, None]
    rows[..., :3] += 0.02 * rng.normal(size=(m, 7, 3))
    rows[..., 3] = 1.0
    return rows, knots


def test_turn_is_the_corrected_jacobian_over_the_uncorrected():
    """quartic._turn (Lagrange identities, dot products only) equals
    ((S_u + b3 dR_3') x (S_v + c5 dR_3)) . nu / J0 from cross products, and the
    rows of _jacobian_rows are its gradient in lambda (central differences)."""
    rng = np.random.default_rng(21)
    rows, knots = _random_rows(rng)
    m = len(rows)
    gT = rng.normal(size=(m, 3))
    lam = rng.normal(size=m)
    t, _ = quartic._check_params(knots, 2)
    v = (0.2, 0.5, 0.8)
    grid = quartic._jacobian_grid(rows, knots, t, v)[0]
    dr, dr1 = quartic._correction(grid, lam, gT, knots)
    got = quartic._turn(grid, dr, dr1)
    su0, sv0 = grid["su"].transpose(0, 2, 1), grid["sv"].transpose(0, 2, 1)   # (k, nv, 3)
    n0 = np.cross(su0, sv0)
    su = su0 + grid["b3"][None, :, None] * dr1[:, None]
    sv = sv0 + grid["c5"][None, :, None] * dr[:, None]
    want = np.einsum("kvd,kvd->kv", np.cross(su, sv), n0) / np.einsum("kvd,kvd->kv", n0, n0)
    assert np.allclose(got, want, rtol=1e-10, atol=1e-12)
    idx = rng.choice(got.size, 12, replace=False)
    A, cols, J = quartic._jacobian_rows(grid, dr, dr1, gT, knots, idx)
    assert np.allclose(J, got.ravel()[idx], rtol=1e-10, atol=1e-12)
    h = 1e-6
    for j in range(3):
        e = np.zeros(m)
        e[cols[j]] = rng.normal(size=7)
        up = quartic._turn(grid, *quartic._correction(grid, lam + h * e, gT, knots))
        dn = quartic._turn(grid, *quartic._correction(grid, lam - h * e, gT, knots))
        fd = (up.ravel()[idx[j]] - dn.ravel()[idx[j]]) / (2 * h)
        assert fd == pytest.approx(A[j] @ e[cols[j]], rel=1e-5, abs=1e-9)


def test_check_params_see_both_sides_of_a_c0_break():
    """A break of multiplicity 6 (S_u jumps there) is checked from both sides; simple
    breaks once; every span gets its Gauss points."""
    brk = np.array([0.0, 0.2, 0.45, 0.7])
    knots = space.periodic_knots(brk, np.array([1, 6, 1, 1]), 6)
    t, span = quartic._check_params(knots, 2)
    assert t.size == 4 * 3 + 1 and span.max() == 3
    assert np.any(np.isclose(t, 0.2 - 1e-9 * 0.2, rtol=0, atol=1e-12))
    assert np.sum(np.isclose(t, 0.2, rtol=0, atol=1e-8)) == 2
    t1, _ = quartic._check_params(knots, 2, np.array([False, False, True, False]))
    assert np.all((t1 >= 0.45) & (t1 < 0.7))


def test_caps_that_keep_their_jacobian_skip_the_guard(monkeypatch):
    """A sphere's cap (H q1 never 0) passes the coarse check: the guard is not run and the
    rows are those of the fit alone."""
    from polar_cases import sphere_ngon

    def no_guard(*a, **k):
        raise AssertionError("guard run on a cap that keeps its Jacobian")
    monkeypatch.setattr(quartic, "_guard", no_guard)
    (S,), rep = polar_fill.fill(sphere_ngon(5, phase=0.3))
    before, after = rep["pole_quartic_residual"]
    assert after < before / 1e3


def test_guard_holds_the_fine_grid(ruling_case, monkeypatch):
    """After the programme no fine-grid point turns below CORNER_SPEED - 1e-3 (the
    linearisation's error), on the seeded ruling case of the test above."""
    rows, knots, X, Y, N, H, corners, u_star = ruling_case
    monkeypatch.setattr(quartic, "LIMIT", np.inf)
    du = (_greville(knots, len(rows)) - u_star + 0.5) % 1 - 0.5
    bumped = rows.copy()
    bumped[:, 4, :3] += (0.08 * np.abs(rows[:, 4, :3] @ N).max()
                         * np.exp(-(du / 0.01) ** 2))[:, None] * N[None]
    out, _ = quartic.smooth_pole_quartic(bumped, knots, X, Y, N, H, corners)
    t, _ = quartic._check_params(knots, quartic.CHECK_POINTS)
    grid = quartic._jacobian_grid(bumped, knots, t, quartic.JACOBIAN_V)[0]
    d = (out[:, 3, :3] - bumped[:, 3, :3]) * 120                      # lambda T g per pole
    lg = d / 120
    dr, dr1 = space.values(knots, 6, lg, t), space.values(knots, 6, lg, t, 1)
    assert quartic._turn(grid, dr, dr1).min() > min(quartic.TURN, quartic.CORNER_SPEED) - 1e-3
