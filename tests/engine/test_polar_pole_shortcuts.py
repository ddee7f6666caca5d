"""Shortcuts of the pole side against the longer computations they replace (seeded).

* :func:`quartic._guard` skips its whole-period check where the first programme holds
  nothing, and :func:`quartic._largest_scale` computes roots only where a point can
  limit the scale: the results are those of the full computations.
* :func:`pole_height.match_pole` takes orders 3 and 4 from one Taylor series (the
  order-4 coefficient corrected for row 3's move): the rows of two expansions, to
  rounding.
* :func:`conditions.fit_lmr` by corrected semi-normal equations: the pseudo-inverse's
  L, M, R to rounding, and the pseudo-inverse itself where the normal matrix is singular.
"""
from math import comb

import numpy as np
import pytest

from freecad_polarfill.methods.polar import fill as polar_fill, pole_height, quartic
from freecad_polarfill.methods.polar.conditions import fit_lmr

from polar_cases import sphere_ngon


# -- quartic: the guard and its scale ---------------------------------------------------
def _scale_reference(lin, quad, floor):
    """:func:`quartic._largest_scale` on every point (the roots of all of them, no
    pre-selection of the points that can limit the scale)."""
    return quartic._smallest_root(np.ravel(lin), np.ravel(quad), 1.0 - floor)


def test_smallest_root_solves_the_quadratics():
    """The helper's roots are roots: f(s) = c + s lin + s^2 quad is 0 at the result on
    some point and positive below it on every point (seeded random quadratics)."""
    rng = np.random.default_rng(7)
    lin, quad = rng.normal(size=200), rng.normal(size=200)
    quad[:10] = 0.0
    c = 0.6
    s = quartic._smallest_root(lin, quad, c)
    assert 0 < s < 1
    f = lambda x: c + x * lin + x * x * quad          # noqa: E731
    assert np.abs(f(s)).min() < 1e-12
    assert (f(np.linspace(0, s, 50)[:-1, None]) > 0).all()


@pytest.mark.parametrize("seed", range(6))
def test_largest_scale_equals_the_roots_of_every_point(seed):
    rng = np.random.default_rng(seed)
    shape = (300, 12)
    lin = rng.normal(scale=10 ** rng.uniform(-2, 1), size=shape)
    quad = rng.normal(scale=10 ** rng.uniform(-2, 1), size=shape)
    quad[rng.random(shape) < 0.05] = 0.0                  # linear points
    lin[rng.random(shape) < 0.02] = 0.0
    for floor in (quartic.TURN / 2, 0.3, 0.9):
        assert quartic._largest_scale(lin, quad, floor) == _scale_reference(lin, quad, floor)
    # a grid that keeps far above the floor: 1 without any root computed
    assert quartic._largest_scale(np.abs(lin) * 0.01, np.abs(quad) * 0.01, 0.05) == 1.0
    # one point right at the margin still counts
    lin2, quad2 = np.zeros(5), np.zeros(5)
    lin2[2] = -(1 - 0.05) * (1 + 1e-12)
    assert quartic._largest_scale(lin2, quad2, 0.05) == _scale_reference(lin2, quad2, 0.05) < 1


def test_guard_that_holds_nothing_skips_the_whole_period_check(monkeypatch):
    """Every cap flagged by the screen (SAFE above 1): on a sphere the fine grid holds
    nothing, so the whole-period check is not run and the rows are the unguarded ones."""
    hole = sphere_ngon(5, phase=0.3)
    (S0,), _ = polar_fill.fill(hole)
    calls = []
    whole = quartic._whole_check
    monkeypatch.setattr(quartic, "_whole_check", lambda *a: calls.append(1) or whole(*a))
    guards = []
    guard = quartic._guard
    monkeypatch.setattr(quartic, "_guard", lambda *a: guards.append(1) or guard(*a))
    monkeypatch.setattr(quartic, "SAFE", 1.01)
    (S1,), _ = polar_fill.fill(hole)
    assert guards == [1] and calls == []
    assert np.array_equal(S0.cpw, S1.cpw)


def test_guard_that_holds_checks_the_whole_period(monkeypatch):
    """Where the programme moves lambda (the seeded ruling of the extrusion sheet) the
    whole-period check still runs, and it sees no point below TURN / 2 afterwards."""
    from test_polar_quartic_jacobian import _greville, _quartic_input, _refine, extrusion_hole
    rows, knots, X, Y, N, H, corners = _quartic_input(extrusion_hole())
    T = np.stack([X, Y], axis=1)
    hq = np.linalg.norm(((6 * (rows[:, 1, :3] - rows[:, 0, :3])) @ T) @ H, axis=1)
    u_star = _greville(knots, len(rows))[np.argmin(hq)]          # q1 along the ruling
    rows, knots = _refine(rows, knots, u_star)
    monkeypatch.setattr(quartic, "LIMIT", np.inf)
    du = (_greville(knots, len(rows)) - u_star + 0.5) % 1 - 0.5
    rows = rows.copy()
    rows[:, 4, :3] += (0.08 * np.abs(rows[:, 4, :3] @ N).max()
                       * np.exp(-(du / 0.01) ** 2))[:, None] * N[None]
    lows = []
    whole = quartic._whole_check

    def spy(*a):
        out = whole(*a)
        lows.append(out[0].min())
        return out
    monkeypatch.setattr(quartic, "_whole_check", spy)
    programme = quartic._programme
    moved = []

    def prog(grid, gT, x0, *a):
        out = programme(grid, gT, x0, *a)
        moved.append(out[0] is not x0)
        return out
    monkeypatch.setattr(quartic, "_programme", prog)
    quartic.smooth_pole_quartic(rows, knots, X, Y, N, H, corners)
    assert moved and moved[0] and lows
    assert lows[-1] >= quartic.TURN / 2 - 1e-3


# -- pole_height: orders 3 and 4 from one series -----------------------------------------
def _match_two_expansions(rows, field, N, orders=(3, 4)):
    """match_pole as two expansions: row 3 moved, then the series of order 4 again."""
    rows = rows.copy()
    q = rows.shape[1] - 1
    _, Fx, Fy = field.origin()[:3]
    gn = (field.N0 - Fx * field.X0 - Fy * field.Y0) @ N / field.rho
    for k in orders:
        phi = pole_height._implicit_top(field, pole_height._taylor(rows[..., :3], k))
        rows[:, k, :3] -= np.outer(phi / (comb(q, k) * gn), N)
    return rows


def _pole_rows(rng, field, m=36, q=8):
    """Radial rows of degree q starting at the field's pole, tangent to it there."""
    O, N, _ = field.pole()
    X = np.cross(N, rng.normal(size=3))
    X /= np.linalg.norm(X)
    Y = np.cross(N, X)
    ang = np.sort(rng.uniform(0, 2 * np.pi, m))
    d = np.outer(np.cos(ang), X) + np.outer(np.sin(ang), Y)
    rows = np.ones((m, q + 1, 4))
    rows[:, :, :3] = O + 0.05 * np.arange(q + 1)[None, :, None] * d[:, None] \
        + 0.01 * rng.normal(size=(m, q + 1, 3)) * (np.arange(q + 1) >= 2)[None, :, None]
    return rows, N


@pytest.mark.parametrize("seed", range(4))
def test_match_pole_pair_equals_two_expansions(seed):
    rng = np.random.default_rng(40 + seed)
    ex = pole_height._exponents(6)
    X0, Y0, N0 = np.linalg.qr(rng.normal(size=(3, 3)))[0].T
    field = pole_height.HeightField(rng.normal(size=3), X0, Y0, N0, 1.3,
                                    rng.normal(size=len(ex)) * 0.3, (0.0, 0.0), 4.0)
    rows, N = _pole_rows(rng, field)
    got = pole_height.match_pole(rows, field, N)
    want = _match_two_expansions(rows, field, N)
    move = np.abs(want - rows).max()
    assert move > 1e-3                                    # the rows did move
    assert np.abs(got - want).max() <= 1e-12 * max(move, 1.0)
    assert np.array_equal(np.delete(got, [3, 4], axis=1), np.delete(rows, [3, 4], axis=1))
    # other orders take the loop: unchanged definition
    assert np.array_equal(pole_height.match_pole(rows, field, N, (4,)),
                          _match_two_expansions(rows, field, N, (4,)))
    # rows that do not share their start: the two expansions
    off = rows.copy()
    off[1:, 0, :3] += 1e-3
    assert np.array_equal(pole_height.match_pole(off, field, N),
                          _match_two_expansions(off, field, N))


# -- conditions: L, M, R -------------------------------------------------------------------
@pytest.mark.parametrize("k", [12, 300, 3300])
def test_fit_lmr_equals_the_pseudo_inverse(k):
    rng = np.random.default_rng(k)
    th = rng.uniform(0, 2 * np.pi, k)
    a, b = np.cos(th) * rng.uniform(0.5, 2.0, k), np.sin(th) * rng.uniform(0.5, 2.0, k)
    s = 0.7 * a * a - 0.2 * a * b + 1.9 * b * b + 1e-3 * rng.normal(size=k)
    A = np.column_stack([a * a, 2 * a * b, b * b])
    ref = np.linalg.pinv(A) @ s
    lmr, res = fit_lmr(a, b, s)
    assert np.abs(np.array(lmr) - ref).max() <= 1e-13 * np.abs(ref).max()
    assert np.abs(res - (s - A @ np.array(lmr))).max() == 0.0
    # all directions along one axis: A^T A singular, the pseudo-inverse's minimum-norm L, M, R
    z = np.zeros(k)
    lmr0, _ = fit_lmr(a, z, 2.0 * a * a)
    assert np.allclose(lmr0, np.linalg.pinv(np.column_stack([a * a, z, z])) @ (2.0 * a * a),
                       rtol=0, atol=1e-12)

