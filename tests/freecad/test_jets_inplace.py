"""Bit-for-bit rewrites of the jets' arithmetic (session h102): the in-place Horner scheme
and quotient rule of freecad/jet_eval.py against their written-out expressions, the
iso-line test of freecad/jet_exact.py against the array test, and the cached spread index
of freecad/jets.py against its cumulative sum; seeded random data."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad_polarfill.freecad import jet_eval, jet_exact, jet_fit, jets  # noqa: E402
ISO_RTOL = jet_exact.ISO_RTOL


def _horner_plain(c, x, n):
    """jet_eval._horner as it was: every step a new array, d_j x + d_(j-1)."""
    p = c.shape[0] - 1
    d = [c[p]] + [None] * (n - 1)
    for b in range(p - 1, -1, -1):
        for j in range(min(n - 1, p - b), 0, -1):
            d[j] = d[j - 1] if d[j] is None else d[j] * x + d[j - 1]
        d[0] = d[0] * x + c[b]
    if n > 2 and d[2] is not None:
        d[2] = d[2] * 2.0
    return d


def _quotient_plain(h):
    """jet_eval._quotient2_cm as it was, the expressions written out."""
    a, w = h[:, :3], h[:, 3]
    iw = 1.0 / w[0]
    out = np.empty(a.shape)
    s = out[0] = a[0] * iw
    if h.shape[0] > 1:
        su = out[1] = (a[1] - w[1] * s) * iw
        sv = out[2] = (a[2] - w[2] * s) * iw
    if h.shape[0] > 3:
        out[3] = (a[3] - 2 * w[1] * su - w[3] * s) * iw
        out[4] = (a[4] - w[1] * sv - w[2] * su - w[4] * s) * iw
        out[5] = (a[5] - 2 * w[2] * sv - w[5] * s) * iw
    return out


@pytest.mark.parametrize("seed", range(6))
def test_in_place_horner_is_the_plain_scheme(seed):
    """Degrees 0-4, 1-3 derivatives, coefficient rows of two shapes: the same numbers bit
    for bit, None at the same places, and the coefficients left as they were."""
    rng = np.random.default_rng(seed)
    m = int(rng.integers(1, 60))
    x = rng.uniform(-0.3, 1.3, m)
    for p in range(5):
        for shape in ((p + 1, m), (p + 1, 4, 3, m)):
            c = rng.normal(size=shape)
            keep = c.copy()
            for n in (1, 2, 3):
                got, want = jet_eval._horner(c, x, n), _horner_plain(c, x, n)
                assert len(got) == len(want) == n
                for g, w in zip(got, want):
                    assert (g is None) == (w is None)
                    if w is not None:
                        assert g.shape == w.shape and np.array_equal(g.view(np.int64),
                                                                       w.view(np.int64))
                assert np.array_equal(c, keep)


@pytest.mark.parametrize("seed", range(4))
def test_in_place_quotient_is_the_plain_rule(seed):
    """Homogeneous jets of 1, 3 and 6 partials with positive weights: the rational partials
    bit for bit those of the written-out quotient rule."""
    rng = np.random.default_rng(10 + seed)
    m = int(rng.integers(1, 80))
    for jets_n in (1, 3, 6):
        h = rng.normal(size=(jets_n, 4, m))
        h[0, 3] = rng.uniform(0.3, 3.0, m)
        got, want = jet_eval._quotient2_cm(h), _quotient_plain(h)
        assert got.shape == want.shape and np.array_equal(got.view(np.int64),
                                                          want.view(np.int64))


_iso_array = jet_exact._iso_by_arrays        # the array test (the non-finite fallback)


@pytest.mark.parametrize("seed", range(8))
def test_iso_test_by_extremes_is_the_array_test(seed):
    """Random pole sets, some on (or within rounding of) an iso-line, some with a
    non-finite coordinate: the answer of the array test."""
    rng = np.random.default_rng(20 + seed)
    for _ in range(60):
        pts = rng.normal(size=(int(rng.integers(2, 20)), 2)) * 10.0 ** rng.integers(-3, 4)
        kind = rng.integers(0, 5)
        if kind < 2:                               # an iso-line, maybe off by rounding
            pts[:, kind] = pts[0, kind] * (1 + rng.uniform(-1, 1, len(pts)) * 3 * ISO_RTOL)
        elif kind == 2:
            pts[rng.integers(len(pts)), rng.integers(2)] = rng.choice([np.nan, np.inf])
        assert jet_exact._iso_of_array(pts) == _iso_array(pts), pts


def test_spread_index_is_the_cumulative_sum():
    """First grids of several sizes: the cached index is cumsum(sampled rows) - 1, and the
    spread samples are those of :func:`jets._spread`."""
    rng = np.random.default_rng(3)
    for spans in (1, 4, 12, 31):
        size = jet_fit._SUBSTEPS.size * spans + 1
        rows = jet_fit.sampled_rows(size)
        idx = jets._spread_index(size)
        assert np.array_equal(idx, np.cumsum(rows) - 1) and not idx.flags.writeable
        assert jets._spread_index(size) is idx
        y = rng.normal(size=(int(rows.sum()), 9))
        assert np.array_equal(y.take(idx, axis=0), jets._spread(y, rows))
