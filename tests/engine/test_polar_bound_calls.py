"""Second round of the boundary side's call-lean code (issue #4): the same numbers.

Each rewritten expression (ufunc reduces for ndarray.max / sum / any / all,
array methods for np.argsort / np.repeat / np.searchsorted, cached index and
factorial tables, preallocated masks instead of np.concatenate, the box
diagonal without np.linalg.norm, the unstacked Newton step of the smoothstep
inverse, a kept value instead of lru_cache) is compared bit for bit with the
numpy expression it replaces, on seeded random data, or the whole function
with a transcription of its former body.
"""
import numpy as np
import pytest

from freecad_polarfill.methods.polar import breaks, fill, join, space


def _old_values(knots, degree, poles, t, nu=0):
    from scipy.interpolate import BSpline
    m = space.n_ctrl(knots, degree)
    c = np.asarray(poles, float)[np.arange(m + degree) % m]
    return BSpline(knots, c, degree, extrapolate=False)(np.asarray(t, float), nu)


@pytest.mark.parametrize("degree,shape", [(3, (2,)), (6, (9,)), (6, ()), (3, (2, 3))])
def test_values_match_bspline_with_the_cached_wrap(degree, shape):
    rng = np.random.default_rng(41 + degree)
    brk = np.concatenate([[0.0], np.sort(rng.uniform(0.05, 0.95, 6))])
    knots = space.periodic_knots(brk, np.full(7, 2), degree)
    m = space.n_ctrl(knots, degree)
    poles = rng.normal(size=(m,) + shape)
    t = rng.uniform(0, 1, 23)
    for nu in range(degree + 1):
        got = space.values(knots, degree, poles, t, nu)
        want = _old_values(knots, degree, poles, t, nu)
        assert got.shape == (t.size,) + shape
        assert np.array_equal(got, want.reshape(got.shape))
    assert not space._wrap_index(m, degree).flags.writeable
    assert np.array_equal(space._wrap_index(m, degree), np.arange(m + degree) % m)


def test_grouped_rows_reduce_like_any_sum_all():
    rng = np.random.default_rng(3)
    for trial in range(20):
        runs = rng.integers(1, 5, size=rng.integers(1, 6))
        q = int(rng.integers(1, 4))
        cols = np.repeat(np.repeat(np.arange(runs.size)[:, None], 3, axis=1), q, axis=0)
        if trial % 3 == 0 and cols.shape[0] > 1:          # break the runs
            cols[-1] = cols[0]
        B = rng.normal(size=(cols.shape[0], 3))
        k = cols.shape[0]
        S = int((cols[1:] != cols[:-1]).any(axis=1).sum()) + 1
        qq = k // S
        ok = qq * S == k and (cols.reshape(S, qq, -1) == cols[::qq, None]).all()
        got = space._grouped_rows(B, cols)
        assert (got is not None) == bool(ok)
        if ok:
            assert np.array_equal(got[0], B.reshape(S, qq, -1)) and np.array_equal(got[1], cols[::qq])
    assert space._grouped_rows(np.zeros((0, 7)), np.zeros((0, 7), int)) is None


def test_factorials_and_tiny():
    for p in (3, 6, 9):
        want = np.cumprod(np.concatenate(([1.0], np.arange(1.0, p + 1))))
        assert np.array_equal(breaks._factorials(p), want)
        assert not breaks._factorials(p).flags.writeable
    assert breaks._TINY == np.finfo(float).tiny == space.TINY


def test_merge_and_knots_from_pieces_keep_their_numbers():
    rng = np.random.default_rng(17)
    u = np.concatenate([rng.uniform(0, 1, 30), [0.3, 0.3 + 1e-10, 1 - 1e-12, 0.0]])
    mult = rng.integers(1, 6, u.size)
    got_u, got_m = breaks.merge(u, mult)
    # the former body: np.argsort and np.concatenate
    v = np.mod(u, 1.0)
    v[v > 1 - breaks.MERGE_TOL] = 0.0
    order = np.argsort(v, kind="stable")
    v, mm = v[order], mult[order]
    new = np.concatenate(([True], v[1:] - v[:-1] > breaks.MERGE_TOL))
    assert np.array_equal(got_u, v[new])
    assert np.array_equal(got_m, np.maximum.reduceat(mm, new.nonzero()[0]))
    pieces = rng.integers(1, 5, got_u.size)
    kn = breaks.knots_from_pieces(got_u, got_m, pieces)
    first = np.repeat(np.cumsum(pieces) - pieces, pieces)
    local = np.arange(first.size) - first
    i = np.repeat(np.arange(got_u.size), pieces)
    ends = np.append(got_u[1:], 1.0)
    brk = got_u[i] + (ends - got_u)[i] * local / pieces[i]
    mlt = np.where(local == 0, got_m[i], 1)
    assert np.array_equal(kn, space.periodic_knots(brk, mlt, 6))
    # periodic_knots' repeat is np.repeat's
    base = np.repeat(brk, mlt)
    assert np.array_equal(kn[6:6 + base.size], base)


def test_smoothstep_inverse_is_the_stacked_newton():
    rng = np.random.default_rng(23)
    y = np.concatenate([rng.uniform(-0.1, 1.1, 200), [0.0, 1.0, 0.5]])
    yc = np.minimum(np.maximum(y, 0.0), 1.0)
    s = np.interp(yc, breaks._H_TABLE, breaks._S_TABLE)
    for _ in range(3):
        h = join.smoothstep(s, 1)
        s = np.where(h[1] > 1e-8, s - (h[0] - yc) / np.maximum(h[1], 1e-8), s)
    want = np.minimum(np.maximum(s, 0.0), 1.0)
    got = breaks.smoothstep_inverse(y)
    assert np.array_equal(got, want)
    assert np.abs(join.smoothstep(got)[0] - yc).max() < 1e-12


def test_reductions_and_norm_replacements():
    rng = np.random.default_rng(29)
    a = rng.normal(size=(99, 3))
    box = np.maximum.reduce(a, axis=0) - np.minimum.reduce(a, axis=0)
    assert float(np.sqrt(box.dot(box))) == float(np.linalg.norm(a.max(axis=0) - a.min(axis=0)))
    b = np.abs(rng.normal(size=(40, 3, 3)))
    assert np.array_equal(np.maximum.reduce(b, axis=2), b.max(axis=2))
    assert np.maximum.reduce(b[:, 0], axis=None) == b[:, 0].max()
    m = b[:, 0] > 0.5
    assert np.array_equal(np.add.reduce(m, axis=1), m.sum(axis=1))
    assert np.add.reduce(m, axis=1).dtype == m.sum(axis=1).dtype
    x = -b[:, 0]
    assert np.array_equal(x.argsort(axis=1, kind="stable"), np.argsort(x, axis=1, kind="stable"))
    length = rng.uniform(0.1, 2.0, 5)
    br = np.empty(6)
    br[0], br[1:] = 0.0, length[::-1].cumsum() / np.add.reduce(length)
    assert np.array_equal(br, np.concatenate([[0.0], np.cumsum(length[::-1]) / length.sum()]))


def test_once_computes_on_first_call_only():
    calls = []

    def f():
        calls.append(1)
        return (np.arange(3), "x")
    g = fill._once(f)
    assert calls == []
    first = g()
    assert g() is first and g()[1] == "x" and calls == [1]


def test_tolerance_magnitudes_match_the_concatenated_form():
    rng = np.random.default_rng(31)
    for sets in (2, 3):
        vals = rng.normal(size=(sets, 4, 3, 9))
        mag_old = np.abs(vals).reshape(sets, 4, -1).max(axis=2).min(axis=1)
        mag_old = np.concatenate((mag_old, [np.inf] * (3 - sets)))
        mag = np.full(3, np.inf)
        mag[:sets] = np.minimum.reduce(np.maximum.reduce(np.abs(vals).reshape(sets, 4, -1),
                                                         axis=2), axis=1)
        assert np.array_equal(mag, mag_old)


def test_cyclic_free_order_and_padded_rows_keep_their_numbers():
    rng = np.random.default_rng(37)
    for m in (9, 14, 30):
        for f in (0, 3, 6):
            fixed = np.sort(rng.choice(m, f, replace=False)) if f else np.zeros(0, int)
            isfree = np.ones(m, bool)
            isfree[fixed] = False
            after = (~isfree[:-1] & isfree[1:]).nonzero()[0]
            start = after[0] + 1 if after.size else 0
            order = np.concatenate((np.arange(start, m), np.arange(start)))
            assert np.array_equal(space._cyclic_free_order(m, fixed), order[isfree[order]])
    knots = space.periodic_knots(np.array([0.0, 0.2, 0.45, 0.7]), np.array([4, 1, 2, 1]), 6)
    for t in (space.sample_params(knots, 6, 9), fill.fit_params(knots)):
        B, cols = space.design_rows(knots, 6, t)
        Bp, cp, valid = space._padded_rows(B, cols)
        c0 = cols[:, 0]
        first = np.concatenate(([True], c0[1:] != c0[:-1])).nonzero()[0]
        assert np.array_equal(cp, cols[first])
        got = Bp.reshape(-1, 7) if valid is None else Bp[valid]
        assert np.array_equal(got, B)


def test_interleaved_is_cached_read_only():
    order, pos = space.interleaved(11)
    assert space.interleaved(11)[0] is order
    assert not order.flags.writeable and not pos.flags.writeable
    assert np.array_equal(pos[order], np.arange(11))
    assert order.tolist() == [0, 10, 1, 9, 2, 8, 3, 7, 4, 6, 5]


def test_reach_is_the_two_prefix_scans():
    rng = np.random.default_rng(43)
    for r in (1, 2, 5, 17):
        for _ in range(30):
            seed, step = rng.random(r) < 0.3, rng.random(r) < 0.6
            idx = np.arange(2 * r)
            last_seed = np.maximum.accumulate(np.where(np.concatenate((seed, seed)), idx, -1))
            blocked = np.maximum.accumulate(np.where(np.concatenate((step, step)), -1, idx))
            want = last_seed[r:] > blocked[r - 1:-1]
            got = fill._reach(seed, step)
            assert got.dtype == bool and np.array_equal(got, want)
            # and by walking: p is reached when a seed reaches it through allowed steps
            walk = seed.copy()
            for _ in range(r):
                walk = walk | (np.roll(walk, 1) & np.roll(step, 1))
            assert np.array_equal(got, walk)


def test_side_of_is_the_smoothstep_map():
    class _H:
        n = 4
    bnd = join.Boundary.__new__(join.Boundary)
    bnd.hole = _H()
    bnd.breaks = np.array([0.0, 0.2, 0.45, 0.8, 1.0])
    u = np.concatenate([np.random.default_rng(47).uniform(-0.5, 1.5, 300), bnd.breaks])
    k, t = bnd.side_of(u)
    uu = np.mod(u, 1.0)
    j = np.minimum(np.maximum(bnd.breaks.searchsorted(uu, side="right") - 1, 0), 3)
    s = (uu - bnd.breaks[j]) / (bnd.breaks[1:] - bnd.breaks[:-1])[j]
    assert np.array_equal(k, 3 - j)
    assert np.array_equal(t, 1 - join.smoothstep(s)[0])
