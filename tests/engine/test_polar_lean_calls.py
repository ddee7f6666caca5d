"""The boundary side's call-lean helpers give the very numbers of the numpy calls they replace.

Each helper (row norms, stacked jet indices, span grouping, smoothstep series,
power tops, corner pole selection) is compared bit for bit with the generic
numpy expression it stands for, on seeded random data.
"""
import numpy as np

from freecad_polarfill.methods.polar import construct, fill, join, predict, space


def _old_grouped_rows(B, cols):
    first = np.flatnonzero(np.concatenate(([True], np.any(cols[1:] != cols[:-1], axis=1))))
    q = cols.shape[0] // max(first.size, 1)
    if q * first.size != cols.shape[0] or np.any(first != q * np.arange(first.size)):
        return None
    return B.reshape(first.size, q, -1), cols[::q]


def test_norms_and_row_dots_are_numpys_bit_for_bit():
    rng = np.random.default_rng(11)
    a, b = rng.normal(size=(57, 3)), rng.normal(size=(57, 3))
    assert np.array_equal(construct.row_norms(a), np.linalg.norm(a, axis=1))
    assert np.array_equal(construct.row_norms(a, keepdims=True), np.linalg.norm(a, axis=1, keepdims=True))
    assert np.array_equal(join._rdot(a, b), (a * b).sum(1))
    assert np.array_equal(join._unit(a), a / np.linalg.norm(a, axis=-1, keepdims=True))


def test_stacked_indices_are_the_concatenated_sets():
    k, t = np.array([2, 0, 1, 1]), np.array([0.1, 0.7, 0.25, 1.0])
    for sets in (2, 3):
        kk, tt = join._stacked(k, t, sets, 3)
        assert np.array_equal(kk, np.concatenate([k + i * 3 for i in range(sets)]))
        assert np.array_equal(tt, np.tile(t, sets))
        assert kk.dtype.kind == "i"


def test_grouped_rows_match_the_run_search():
    knots = space.periodic_knots(np.array([0.0, 0.2, 0.45, 0.7]), np.array([4, 1, 1, 1]), 6)
    t = space.sample_params(knots, 6, 9)
    B, cols = space.design_rows(knots, 6, t)
    new, old = space._grouped_rows(B, cols), _old_grouped_rows(B, cols)
    assert new is not None and old is not None
    assert all(np.array_equal(x, y) for x, y in zip(new, old))
    assert new[0].shape == (cols.shape[0] // 9, 9, 7)
    # uneven runs (the first point moved into the last span): no grouping
    t2 = np.sort(np.append(t[1:], 0.99))
    B2, cols2 = space.design_rows(knots, 6, t2)
    assert space._grouped_rows(B2, cols2) is None and _old_grouped_rows(B2, cols2) is None


def test_smoothstep_series_and_power_tops_keep_their_products():
    rng = np.random.default_rng(5)
    s, scale = rng.uniform(0, 1, 13), rng.uniform(0.1, 3.0, 13)
    y = predict.smoothstep_series(s, scale)
    r = 1 - s
    ref = np.zeros((8, s.size))
    ref[1:6] = [30 * s * s * r * r, 30 * s * r * (1 - 2 * s), 10 * (1 - 6 * s * r),
                30 * s - 15, np.full(s.size, 6.0)]
    ref[1:6] *= -np.cumprod(np.tile(1.0 / scale, (5, 1)), axis=0)
    assert np.array_equal(y, ref)
    # x^7 of y^k against a direct polynomial power
    tops = predict.power_tops(y)
    for i in range(3):
        p = np.polynomial.Polynomial(y[:, i])
        assert np.allclose([(p ** k).coef[7] if (p ** k).degree() >= 7 else 0.0
                            for k in range(8)], tops[:, i], rtol=1e-12, atol=1e-300)


def test_corner_fixed_selects_like_take_along_axis():
    knots = space.periodic_knots(np.array([0.0, 1 / 3, 2 / 3]), np.array([4, 4, 4]), 6)
    cu = np.array([0.0, 1 / 3, 2 / 3])
    rng = np.random.default_rng(2)
    ders = rng.normal(size=(3, 3, 9))
    idx, vals = fill._corner_fixed(knots, cu, ders)
    cols, loc = space.basis_at(knots, 6, cu, 2)
    q = int((np.abs(loc[:, 0]) > 1e-13).sum(axis=1).max())
    order = np.argsort(-np.abs(loc[:, 0]), axis=1, kind="stable")[:, :q]
    ref_idx = np.take_along_axis(cols, order, axis=1)
    ref_loc = np.take_along_axis(loc, order[:, None, :].repeat(3, axis=1), axis=2)
    assert q == 3
    assert np.array_equal(idx, ref_idx.ravel())
    assert np.array_equal(vals, np.linalg.solve(ref_loc, ders).reshape(-1, 9))


def test_round_hole_fit_by_cyclic_normal_equations_matches_the_sparse_fit():
    # fit_boundary's n = 1 branch: design rows + cyclic_lsq + spline_values instead of
    # the sparse collocation matrix and splu (same least-squares problem)
    brk = np.sort(np.append(np.arange(22) / 22, 0.31))         # a 4-fold knot at 0.31
    knots = space.periodic_knots(brk, np.where(brk == 0.31, 4, 1), 6)
    t = fill.fit_params(knots)
    rng = np.random.default_rng(7)
    u = 2 * np.pi * t
    vals = np.column_stack([np.cos(u), np.sin(2 * u), u * (1 - t)])
    vals += 1e-3 * rng.normal(size=vals.shape)
    B, cols = space.design_rows(knots, 6, t)
    m = space.n_ctrl(knots, 6)
    poles = space.cyclic_lsq(B, cols, vals, m)
    A = space.collocation(knots, 6, t)[0]
    ref = space.fit_fixed(knots, 6, t, vals, A=A)
    assert poles.shape == ref.shape == (m, 3)
    assert np.abs(poles - ref).max() <= 1e-10 * np.abs(ref).max()
    assert np.abs(space.spline_values(B, cols, poles) - A @ poles).max() <= 1e-13
