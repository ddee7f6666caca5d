"""Fewer numpy calls in the jets' fit (issue #3), each path against its plain
reference: the cached end-condition indices of the batched fit, the knots with breaks
merged as Python floats."""
import random
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
from scipy.interpolate import BSpline  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad_polarfill.freecad import jet_fit  # noqa: E402

K = FIT_DEGREE = jet_fit.FIT_DEGREE


def _plain_ends(n, sizes):
    """The end conditions' indices as :meth:`jet_fit._Batch.fit` computed them inline."""
    off = np.concatenate([[0], np.cumsum(n)])
    first, last, size = off[:-1], off[1:] - 1, int(off[-1])
    d = np.arange(1, K + 1)
    ab = np.arange((K + 1) * size).reshape(K + 1, size)          # flat index of each entry
    after, before = first[:, None] + d, last[:, None] - d
    band = np.stack([ab[K - d, after], ab[K - d, last[:, None]]])
    ends = np.concatenate([first, last])[:, None]
    marks = np.full(ab.shape, -1.0)
    marks[K - d, ends] = 0.0
    inside = ends + d < size
    marks[np.broadcast_to(K - d, inside.shape)[inside], (ends + d)[inside]] = 0.0
    marks[K, ends[:, 0]] = 1.0
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    rows = np.concatenate([starts, starts + np.array(sizes) - 1])
    return after, before, band, ends[:, 0], rows, marks


@pytest.mark.parametrize("seed", range(6))
def test_end_layout_is_the_inline_indexing(seed):
    """Random coefficient counts and sample sizes: the cached indices are the inline ones,
    the band entries they set (and their values) the same, read-only, and cached."""
    rnd = random.Random(seed)
    sides = rnd.randint(1, 8)
    n = tuple(rnd.randint(K + 3, 80) for _ in range(sides))
    sizes = tuple(2 * rnd.randint(6, 200) + 1 for _ in range(sides))
    got = jet_fit._end_layout(n, sizes)
    after, before, band, coef, rows, marks = _plain_ends(n, sizes)
    for a, b in ((got.after, after), (got.before, before), (got.band, band),
                 (got.coef, coef), (got.rows, rows)):
        assert a.shape == b.shape and np.array_equal(a, b)
        assert not a.flags.writeable
    mine = np.full(marks.size, -1.0)
    mine[got.put] = got.values
    assert np.array_equal(mine, marks.ravel())
    assert jet_fit._end_layout(n, sizes) is got


def _plain_with_breaks(simple, breaks):
    """:func:`jet_fit._with_breaks` as it was, in numpy throughout."""
    bx = np.array([b for b, _ in breaks])
    ext = np.concatenate([[0.0], simple, [1.0]])
    spacing = ext[1:] - ext[:-1]
    gap = 0.25 * np.minimum(spacing[:-1], spacing[1:])
    keep = np.abs(simple[:, None] - bx[None, :]).min(axis=1, initial=np.inf) > gap
    inner = np.sort(np.concatenate((simple[keep], bx.repeat([K - max(c, 0) for _, c in breaks]))))
    return np.concatenate([np.zeros(K + 1), inner, np.ones(K + 1)])


@pytest.mark.parametrize("seed", range(20))
def test_breaks_merged_as_floats_are_the_numpy_knots(seed):
    """Random breaks (some next to a uniform knot, some on one, continuities -1 .. 4):
    the same knot vector, bit for bit, as the numpy merge; no breaks: the uniform knots,
    a new array each call."""
    rnd = random.Random(seed)
    spans = rnd.randint(2, 20)
    simple = np.linspace(0.0, 1.0, spans + 1)[1:-1]
    breaks = []
    for _ in range(rnd.randint(1, 9)):
        x = rnd.random() if rnd.random() < 0.6 else float(rnd.choice(list(simple) or [0.5]))
        x = min(max(x + rnd.choice([0.0, 1e-3, -1e-3, 0.2 / spans]), 1e-6), 1 - 1e-6)
        breaks.append((x, rnd.randint(-1, 4)))
    got = jet_fit._fit_knots(spans, breaks)
    want = _plain_with_breaks(simple, breaks)
    assert got.dtype == want.dtype and np.array_equal(got, want)
    assert np.array_equal(got.view(np.int64), want.view(np.int64))
    plain = jet_fit._fit_knots(spans, [])
    assert np.array_equal(plain, np.concatenate([np.zeros(K + 1), simple, np.ones(K + 1)]))
    assert plain is not jet_fit._fit_knots(spans, []) and plain.flags.writeable


def test_nan_break_keeps_numpy_comparisons():
    """A NaN break (never made by the samplers) takes the numpy path: the knots of the
    numpy merge (every simple knot dropped, NaN comparisons being false)."""
    simple = np.linspace(0.0, 1.0, 7)[1:-1]
    breaks = [(float("nan"), 2), (0.4, 0)]
    got = jet_fit._with_breaks(simple, breaks)
    assert np.array_equal(got, _plain_with_breaks(simple, breaks), equal_nan=True)


@pytest.mark.parametrize("seed", range(4))
def test_grid_rows_are_the_design_rows(seed):
    """The lean design rows of a grid (:func:`jet_fit._design_rows` through
    :func:`nurbs.deboor.design_rows`) are ``BSpline.design_matrix``'s (values and first
    indices), and a strided parameter array gives the same rows."""
    rng = np.random.default_rng(seed)
    knots = jet_fit._fit_knots(int(rng.integers(3, 20)), [(float(rng.uniform(0.1, 0.9)), 1)])
    z = jet_fit._grid(knots)
    ref = BSpline.design_matrix(z, knots, FIT_DEGREE)
    want = (ref.data.reshape(-1, FIT_DEGREE + 1), ref.indices[::FIT_DEGREE + 1])
    got = jet_fit._design_rows(z, knots)
    assert all(np.array_equal(a, b) for a, b in zip(got, want))
    strided = np.repeat(z, 2)[::2]
    assert all(np.array_equal(a, b) for a, b in zip(jet_fit._design_rows(strided, knots), want))


@pytest.mark.parametrize("seed", range(4))
def test_check_errors_are_the_per_offset_sums(seed):
    """The fit's check errors and coefficients on random samples: the residuals summed
    offset by offset (j = 0 .. k, one gather each, as before), bit for bit."""
    rng = np.random.default_rng(seed)
    knots = [jet_fit._fit_knots(int(rng.integers(4, 16)), []) for _ in range(3)]
    xs = [jet_fit._grid(kn) for kn in knots]
    ys = [rng.normal(size=(x.size, 9)) for x in xs]
    batch = jet_fit._Batch(knots)
    coefs, errs = batch.fit(xs, ys)
    for kn, x, y, c, e in zip(knots, xs, ys, coefs, errs):
        check = np.zeros(x.size, dtype=bool)               # CHECK_SUBSTEPS of each interval
        check[:-1].reshape(-1, 12)[:, list(jet_fit.CHECK_SUBSTEPS)] = True
        data, base = jet_fit._design_rows(x[check], kn)
        res = -y[check]
        for j in range(K + 1):
            res += data[:, j:j + 1] * c.take(base + j, axis=0)
        r = res.reshape(-1, 3, 3)
        assert np.array_equal(e, np.sqrt(np.einsum("mij,mij->mi", r, r)))
