"""The pole side's second round of fewer calls, against the definitions (seeded).

* :func:`quartic._grid_poles` takes the poles of S_v and S_u at the grid's v from one
  product with ``[6 D b5 | b6]`` (:func:`quartic._radial_weights`): the Bernstein sums
  of the rows (and of their differences) to rounding, and the screen's J / J0 with them.
* :func:`quartic._pair_products` with the caller's span grouping: the same numbers as
  without it (and as the einsum over the gathered poles).
* :func:`pole_ring.second_ring_moves` (projected before it evaluates) still restores
  Shi's eq. (8) after a tangential slide of the first ring.
"""
import numpy as np
import pytest

from freecad_polarfill.methods.polar import pole_ring, quartic, space
from freecad_polarfill.methods.polar.conditions import fit_lmr
from freecad_polarfill.methods.polar.space import periodic_knots
from freecad_polarfill.nurbs.basis import bernstein


def _knots(rng, n=40):
    brk = np.r_[0, np.sort(rng.uniform(0, 1, n)), 1]
    return periodic_knots(brk, np.r_[1, rng.integers(1, 3, n), 1], 6)


@pytest.mark.parametrize("seed", range(5))
def test_grid_poles_are_the_bernstein_sums_of_the_rows(seed):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(20, 300))
    rows = rng.normal(size=(m, 7, 4)) * 10 ** rng.uniform(-1, 2)
    more = rng.normal(size=(m, 3))
    for v in (quartic.SCREEN_V, quartic.JACOBIAN_V):
        pv, pu, nv, b3, c5 = quartic._grid_poles(rows, v, more)
        b6, b5 = bernstein(6, np.asarray(v)), bernstein(5, np.asarray(v))
        R = rows[:, :, :3]
        su = np.einsum("mid,iv->mdv", R, b6).reshape(m, -1)                 # sum b6_i R_i
        sv = 6 * np.einsum("mid,iv->mdv", R[:, 1:] - R[:, :-1], b5).reshape(m, -1)
        scale = np.abs(R).max()
        assert nv == len(v) and pv.shape == pu.shape == (m, 3 * nv + 3)
        assert np.abs(pu[:, :3 * nv] - su).max() <= 1e-14 * scale
        assert np.abs(pv[:, :3 * nv] - sv).max() <= 1e-13 * scale
        assert np.array_equal(pv[:, 3 * nv:], more) and np.array_equal(pu[:, 3 * nv:], more)
        assert np.array_equal(b3, b6[3]) and np.allclose(c5, 6 * (b5[2] - b5[3]), 0, 1e-15)
    # without ``more``: the same columns, nothing appended
    pv1, pu1 = quartic._grid_poles(rows, quartic.SCREEN_V, more)[:2]
    pv0, pu0 = quartic._grid_poles(rows, quartic.SCREEN_V)[:2]
    k = 3 * len(quartic.SCREEN_V)
    assert pv0.shape == pu0.shape == (m, k)
    assert np.array_equal(pv0, pv1[:, :k]) and np.array_equal(pu0, pu1[:, :k])


@pytest.mark.parametrize("seed", range(4))
def test_screen_turn_from_the_new_grid_matches_the_definition(seed):
    """J / J0 of the screen (:func:`quartic._turn`) on the grid built from the new poles
    and from the rows' Bernstein sums: equal to 1e-12 (a decision against SAFE only)."""
    rng = np.random.default_rng(10 + seed)
    knots = _knots(rng)
    m = space.n_ctrl(knots, 6)
    th = np.linspace(0, 2 * np.pi, m, endpoint=False)
    ring = np.stack([np.cos(th), np.sin(th), np.zeros(m)], axis=1)
    v = np.linspace(0, 1, 7)
    rows = np.ones((m, 7, 4))
    rows[:, :, :3] = ring[:, None, :] * v[None, :, None] + rng.normal(size=(m, 7, 3)) * 0.02
    lg = rng.normal(size=(m, 3)) * 0.05
    t = quartic._check_params(knots, quartic.SCREEN_POINTS)[0]
    grid, dr, dr1 = quartic._jacobian_grid(rows, knots, t, quartic.SCREEN_V, lg)
    b6, b5 = bernstein(6, np.asarray(quartic.SCREEN_V)), bernstein(5, np.asarray(quartic.SCREEN_V))
    R = rows[:, :, :3]
    su = space.values(knots, 6, np.einsum("mid,iv->mdv", R, b6).reshape(m, -1), t, 1)
    sv = space.values(knots, 6, 6 * np.einsum("mid,iv->mdv", R[:, 1:] - R[:, :-1], b5)
                      .reshape(m, -1), t)
    ref = dict(grid, su=su.reshape(len(t), 3, -1), sv=sv.reshape(len(t), 3, -1))
    got, want = quartic._turn(grid, dr, dr1), quartic._turn(ref, dr, dr1)
    assert np.abs(got - want).max() <= 1e-12 and np.ptp(want) > 1e-3


@pytest.mark.parametrize("per_span", [3, 4, 6])
def test_pair_products_with_the_callers_grouping(per_span):
    rng = np.random.default_rng(per_span)
    knots = _knots(rng)
    m = space.n_ctrl(knots, 6)
    t = space.sample_params(knots, 6, per_span)
    B, cols = space.design_rows(knots, 6, t)
    grp = space._grouped_rows(B, cols)
    assert grp is not None
    a, g = rng.normal(size=(t.size, 2)), rng.normal(size=(m, 2))
    ref = np.einsum("kd,kjd->kj", a, g[cols])
    assert np.array_equal(quartic._pair_products(B, cols, a, g, grp),
                          quartic._pair_products(B, cols, a, g))
    assert np.array_equal(quartic._pair_products(B, cols, a, g, None), ref)


def test_second_ring_moves_restore_eq8_after_a_slide():
    """A tangential slide of the first ring (1e-9 of its radius, pole by pole) changes
    eq. (8)'s residual (old rows' L, M, R); the second ring's moves take that change
    out, to 1 % (the rest is what the u-space cannot represent), while the residual the
    old rows had themselves is treated alike with and without the slide."""
    rng = np.random.default_rng(3)
    knots = periodic_knots(np.linspace(0, 1, 41), np.ones(41, int), 6)
    m = space.n_ctrl(knots, 6)
    N = pole_ring.representable_normal([0.02, -0.01, 1.0])
    X, Y = pole_ring._frame(N)
    th = 2 * np.pi * (np.arange(m) + 0.5) / m
    O = np.array([2.0, -3.0, 7.0])
    a, b = 0.3 * np.cos(th), 0.2 * np.sin(th)
    q = 6
    old = np.ones((m, 7, 4))
    old[:, 0, :3] = O
    old[:, 1, :3] = O + (np.outer(a, X) + np.outer(b, Y)) / q
    dvv = np.outer(0.7 * a * a + 0.2 * a * b - 0.4 * b * b, N)
    old[:, 2, :3] = dvv / (q * (q - 1)) + 2 * old[:, 1, :3] - O
    old[:, 3:, :3] = old[:, 2:3, :3]
    move = (rng.normal(size=(m, 2)) * 1e-9 * 0.3) @ np.stack([X, Y])
    new = old.copy()
    new[:, 1, :3] += move
    new[:, 2, :3] += 2 * move
    t = space.sample_params(knots, 6, 8)
    B, cols = space.design_rows(knots, 6, t)

    def eq8(rows):                     # eq. (8) residual at t, with the old rows' L, M, R
        dv = q * space.spline_values(B, cols, rows[:, 1, :3] - O)
        s = q * (q - 1) * space.spline_values(B, cols, rows[:, 2, :3] - 2 * rows[:, 1, :3] + O)
        return dv @ X, dv @ Y, s @ N
    (L, M, R), _ = fit_lmr(*eq8(old))

    def residual(rows):
        al, be, s = eq8(rows)
        return L * al * al + 2 * M * al * be + R * be * be - s

    def fixed(rows):
        out = rows.copy()
        out[:, 2, :3] += np.outer(pole_ring.second_ring_moves(old, rows, N, knots, 6), N)
        return out
    change = np.abs(residual(new) - residual(old)).max()
    assert change > 1e-11
    assert np.abs(residual(fixed(new)) - residual(fixed(old))).max() <= 1e-2 * change
