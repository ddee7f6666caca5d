"""The short-axis maxima of nurbs.lean, the flat elevation, the LAPACK entry points
and the span grouping on the first column give the numbers of the numpy code they replace,
bit for bit."""
import numpy as np

from freecad_polarfill.methods.polar import space
from freecad_polarfill.nurbs import lean


def _data(rng, k, d):
    # magnitudes over 10 decades (an order of operations would show in the last bits)
    return rng.normal(size=(k, d)) * 10.0 ** rng.integers(-5, 6, size=(k, d))


def test_maxima_are_numpys_reduce_and_propagate_nan():
    rng = np.random.default_rng(8)
    for d in (1, 2, 3, 5):
        a = _data(rng, 300, d)
        a3 = rng.normal(size=(d, 17, 3))
        assert np.array_equal(lean.max_last(a), np.maximum.reduce(a, axis=1))
        assert np.array_equal(lean.max_first(a.T), np.maximum.reduce(a.T, axis=0))
        assert np.array_equal(lean.max_first(a3), np.maximum.reduce(a3, axis=0))
        assert np.array_equal(lean.max_last(a3.transpose(1, 2, 0)),
                              np.maximum.reduce(a3.transpose(1, 2, 0), axis=2))
    a = rng.normal(size=(5, 3))
    a[2, 1] = np.nan
    got, want = lean.max_last(a), np.maximum.reduce(a, axis=1)
    assert np.isnan(got[2]) and np.array_equal(got, want, equal_nan=True)
    # new arrays: writing to the result leaves the input alone
    out = lean.max_first(a)
    out[:] = 0.0
    assert not (a == 0.0).all(axis=0).any()


def _full_row_grouping(B, cols):
    """The full-row run search (the rows compared in every column)."""
    k = cols.shape[0]
    S = int((cols[1:] != cols[:-1]).any(axis=1).sum()) + 1
    q = k // S
    if q * S != k or not (cols.reshape(S, q, -1) == cols[::q, None]).all():
        return None
    return B.reshape(S, q, -1), cols[::q]


def test_grouped_rows_on_the_first_column_match_the_full_rows():
    rng = np.random.default_rng(9)
    for trial in range(12):
        r = int(rng.integers(3, 12))
        brk = np.sort(rng.uniform(0.0, 1.0, r))
        brk[0] = 0.0
        mult = rng.integers(1, 7, r)
        knots = space.periodic_knots(brk, mult, 6)
        per = int(rng.integers(1, 9))
        t = space.sample_params(knots, 6, per)
        if trial % 3 == 2:                      # uneven runs: one point moved
            t = np.sort(np.append(t[1:], 0.5 * (t[-1] + 1.0)))
        B, cols = space.design_rows(knots, 6, t)
        got, want = space._grouped_rows(B, cols), _full_row_grouping(B, cols)
        assert (got is None) == (want is None)
        if got is not None:
            assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
            assert got[0].shape == (t.size // per, per, 7)


def _elevate_reference(rows, q):
    """Farin's eq. 6.3 on the (m, k + 1, d) layout, step by step (the former loop)."""
    while rows.shape[1] - 1 < q:
        n = rows.shape[1]
        i = (np.arange(1, n) / n)[None, :, None]
        out = np.empty((rows.shape[0], n + 1) + rows.shape[2:])
        out[:, 0], out[:, n] = rows[:, 0], rows[:, n - 1]
        out[:, 1:n] = i * rows[:, :-1] + (1 - i) * rows[:, 1:]
        rows = out
    return rows


def test_elevate_v_on_flat_rows_is_the_stepwise_elevation_bit_for_bit():
    from freecad_polarfill.methods.polar import hermite
    rng = np.random.default_rng(10)
    for m, k, d, q in ((393, 6, 4, 8), (140, 5, 4, 6), (7, 6, 3, 7), (1, 2, 4, 9), (30, 6, 4, 6)):
        rows = _data(rng, m * (k + 1), d).reshape(m, k + 1, d)
        got, want = hermite.elevate_v(rows, q), _elevate_reference(rows, q)
        assert got.shape == (m, q + 1, d) and np.array_equal(got, want)
    rows = rng.normal(size=(20, 7, 4))[:, :, :3]                   # a strided view
    assert np.array_equal(hermite.elevate_v(rows, 8), _elevate_reference(rows, 8))
    assert hermite.elevate_v(rows, 6) is rows                      # nothing to raise


def test_solve_and_eigvalsh_entry_points_are_numpys_bit_for_bit():
    from freecad_polarfill.methods.polar import construct
    rng = np.random.default_rng(12)
    for r, k in ((4, 16), (1, 3), (6, 9)):
        a, b = rng.normal(size=(r, 3, 3)), rng.normal(size=(r, 3, k))
        assert np.array_equal(construct.solve(a, b), np.linalg.solve(a, b))
    a = rng.normal(size=(3, 3))
    assert np.array_equal(construct.solve(a, a[:, :1]), np.linalg.solve(a, a[:, :1]))
    b1 = rng.normal(size=3)                    # a vector right-hand side: numpy's own path
    assert np.array_equal(construct.solve(a, b1), np.linalg.solve(a, b1))
    sing = np.zeros((2, 3, 3))
    sing[0] = np.eye(3)
    try:
        construct.solve(sing, np.ones((2, 3, 1)))
    except np.linalg.LinAlgError:
        pass
    else:
        raise AssertionError("a singular system must raise LinAlgError, as np.linalg.solve")
    for _ in range(20):
        L, M, R = rng.normal(size=3) * 10.0 ** rng.integers(-4, 3)
        H = np.array([[L, M], [M, R]])
        assert np.array_equal(construct.eigvalsh(H), np.linalg.eigvalsh([[L, M], [M, R]]))


def test_lsq_dense_is_the_dense_lstsq_bit_for_bit():
    rng = np.random.default_rng(13)
    knots = space.periodic_knots(np.arange(6) / 6, np.full(6, 2), 3)
    t = space.sample_params(knots, 3, 12)
    vals = rng.normal(size=(t.size, 3))
    rows, cols = space.design_rows(knots, 3, t)
    m = space.n_ctrl(knots, 3)
    A = np.zeros((t.size, m))
    np.add.at(A, (np.arange(t.size)[:, None], cols), rows)
    assert np.array_equal(space.lsq_dense(knots, 3, t, vals), np.linalg.lstsq(A, vals, rcond=None)[0])


def test_dot3_cm_is_the_row_major_einsum_bit_for_bit():
    from freecad_polarfill.nurbs.lean import dot3_cm
    rng = np.random.default_rng(17)
    a, b = _data(rng, 500, 3), _data(rng, 500, 3)
    assert np.array_equal(dot3_cm(np.ascontiguousarray(a.T), np.ascontiguousarray(b.T)),
                          np.einsum("md,md->m", a, b))
    a3, b3 = a.reshape(5, 100, 3), b.reshape(5, 100, 3)
    assert np.array_equal(dot3_cm(a3.transpose(2, 0, 1), b3.transpose(2, 0, 1)),
                          np.einsum("kmd,kmd->km", a3, b3))
