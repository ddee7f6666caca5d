"""The second ring's eq. (8) projection on design rows handed in (seeded).

:func:`pole_ring.second_ring_moves` evaluates the u-space at ``p + 2`` Gauss points a
span unless the caller hands it design rows grouped by span (``groups``: the boundary
fit's own, 7 Gauss points a span, :func:`fill.fit_boundary`).  Given its own rows it must
give the same moves bit for bit; given 7 points a span (any ``r >= p + 1`` fixes every
span's poles, multiple knots included) it must restore eq. (8) as well as its own rows do.
"""
import numpy as np
import pytest

from freecad_polarfill.methods.polar import pole_ring, space
from freecad_polarfill.methods.polar.space import periodic_knots


def _knots(rng, spans):
    """Breaks (r,) in [0, 1) and degree-6 periodic knots on them, 4-fold (the space holds
    the products of C2 cubics on the breaks) or 6-fold (C0), as the ellipsoid hole's
    boundary fit has them."""
    brk = np.concatenate([[0.0], np.sort(rng.uniform(0.01, 0.99, spans - 1))])
    return brk, periodic_knots(brk, rng.choice([4, 4, 4, 6], size=brk.size), 6)


def _rows(rng, brk, knots, N, O, form):
    """Rows (m, 7, 4) meeting eq. (8) (form in pole_ring._frame(N)) as splines: alpha, beta
    cubic splines on the breaks, ``D_vv . N`` their form, all represented in the degree-6
    space (as fill's D_v and its products are); and a copy whose first ring slid
    tangentially by ~1e-9 of its radius, pole by pole (the second by twice that)."""
    X, Y = pole_ring._frame(N)
    k3 = periodic_knots(brk, np.ones(brk.size, int), 3)
    th = 2 * np.pi * (np.arange(space.n_ctrl(k3, 3)) + 0.5) / space.n_ctrl(k3, 3)
    ab3 = np.stack([0.3 * np.cos(th), 0.2 * np.sin(th)], axis=1)
    t = space.sample_params(knots, 6)
    a, b = space.values(k3, 3, ab3, t).T
    L, M, R = form
    dv = space.represent_samples(knots, 6, t, np.outer(a, X) + np.outer(b, Y))
    dvvn = space.represent_samples(knots, 6, t, (L * a * a + 2 * M * a * b + R * b * b)[:, None])
    m = dv.shape[0]
    old = np.ones((m, 7, 4))
    old[:, 0, :3] = O
    old[:, 1, :3] = O + dv / 6
    old[:, 2, :3] = dvvn * N / 30 + 2 * old[:, 1, :3] - O
    old[:, 3:, :3] = old[:, 2:3, :3]
    move = (rng.normal(size=(m, 2)) * 0.3e-9) @ np.stack([X, Y])
    new = old.copy()
    new[:, 1, :3] += move
    new[:, 2, :3] += 2 * move
    return old, new


def _eq8(rows, knots, N, O, form):
    """Largest eq. (8) residual of rows (m, 7, 4) at 14 Gauss points a span (the check
    of conditions.u_samples, finer than either fit)."""
    X, Y = pole_ring._frame(N)
    B, cols = space.design_rows(knots, 6, space.sample_params(knots, 6, 14))
    dv = 6 * space.spline_values(B, cols, rows[:, 1, :3] - O)
    sv = 30 * space.spline_values(B, cols, rows[:, 2, :3] - 2 * rows[:, 1, :3] + O)
    al, be = dv @ X, dv @ Y
    L, M, R = form
    return float(np.abs(L * al * al + 2 * M * al * be + R * be * be - sv @ N).max())


@pytest.mark.parametrize("seed", range(3))
def test_second_ring_moves_on_handed_in_rows(seed):
    rng = np.random.default_rng(700 + seed)
    brk, knots = _knots(rng, int(rng.integers(20, 60)))
    N = pole_ring.representable_normal(rng.normal(size=3))
    X, Y = pole_ring._frame(N)
    form = (0.7, 0.1, -0.4)
    H = (np.array([[0.7, 0.1], [0.1, -0.4]]), X, Y)
    O = rng.uniform(-10, 10, 3)
    old, new = _rows(rng, brk, knots, N, O, form)
    own = pole_ring.second_ring_moves(old, new, N, knots, 6, H)
    # the default's own rows, handed in: the same moves, bit for bit
    B8, c8 = space.design_rows(knots, 6, space.sample_params(knots, 6, 8))
    same = pole_ring.second_ring_moves(old, new, N, knots, 6, H,
                                       groups=space._grouped_rows(B8, c8))
    assert np.array_equal(same, own)
    # 7 Gauss points a span (the boundary fit's): eq. (8) restored as well
    B7, c7 = space.design_rows(knots, 6, space.sample_params(knots, 6, 7))
    g7 = space._grouped_rows(B7, c7)
    assert g7[0].shape[1] == 7
    seven = pole_ring.second_ring_moves(old, new, N, knots, 6, H, groups=g7)

    def fixed(moves):
        out = new.copy()
        out[:, 2, :3] += np.outer(moves, N)
        return out
    before = _eq8(new, knots, N, O, form)
    after_own, after_seven = (_eq8(fixed(x), knots, N, O, form) for x in (own, seven))
    print("eq. 8 residual: slid", before, "own rows", after_own, "7 a span", after_seven)
    assert after_seven <= 0.01 * before and after_seven <= 2 * after_own
    assert np.abs(seven - own).max() <= 0.05 * np.abs(own).max()


def test_g2_first_ring_hands_the_rows_on(monkeypatch):
    """g2_first_ring passes ``groups`` to second_ring_moves untouched (and the first ring's
    snap does not depend on it)."""
    rng = np.random.default_rng(710)
    brk, knots = _knots(rng, 30)
    N = pole_ring.representable_normal([3.7e-4, -2e-4, 1.0])     # off an axis: a slide
    O = np.array([0.3, -0.2, 12.0])
    old = _rows(rng, brk, knots, N, O, (0.7, 0.1, -0.4))[0]
    B7, c7 = space.design_rows(knots, 6, space.sample_params(knots, 6, 7))
    g7 = space._grouped_rows(B7, c7)
    seen = []
    real = pole_ring.second_ring_moves
    monkeypatch.setattr(pole_ring, "second_ring_moves",
                        lambda *a, **k: seen.append(a[6] if len(a) > 6 else k.get("groups"))
                        or real(*a, **k))
    out = pole_ring.g2_first_ring(old, N, knots, 6, groups=g7)[0]
    ref = pole_ring.g2_first_ring(old, N, knots, 6)[0]
    assert len(seen) == 2 and seen[0] is g7 and seen[1] is None
    assert np.array_equal(out[:, 1], ref[:, 1]) and not np.array_equal(out[:, 2], ref[:, 2])
    own = np.abs(ref[:, 2] - old[:, 2]).max()                    # the second ring's moves
    assert 0 < np.abs(out[:, 2] - ref[:, 2]).max() <= 0.05 * own
