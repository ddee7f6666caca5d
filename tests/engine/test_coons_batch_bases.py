"""Per-space quantities of a fill computed for all spaces in one pass, bit for bit:
bcross._check_points_many (the lean checks' points) and patch._bernstein_many (the cubic
blends' Bernstein bases at the Greville abscissae)."""
import numpy as np
import pytest

from freecad_polarfill.methods.coons import bcross, patch, space


def _knots(rng, p):
    k = np.sort(np.r_[rng.random(int(rng.integers(0, 12))), [0.5] * int(rng.integers(0, p))])
    return np.r_[[0.0] * (p + 1), k, [1.0] * (p + 1)]


@pytest.mark.parametrize("seed", range(5))
def test_check_points_many_are_check_points(seed):
    rng = np.random.default_rng(seed)
    knots = [_knots(rng, int(rng.integers(3, 7))) for _ in range(int(rng.integers(2, 9)))]
    for f in (bcross.CHECK_FRACTIONS, bcross.THIN_CHECK_FRACTIONS):
        got = bcross._check_points_many(knots, f)
        assert len(got) == len(knots)
        for g, U in zip(got, knots):
            np.testing.assert_array_equal(g, bcross._check_points(U, f))


def test_check_points_many_unsorted_falls_back():
    U = np.array([0.0, 0.0, 0.0, 0.0, 0.7, 0.2, 1.0, 1.0, 1.0, 1.0])
    V = np.r_[[0.0] * 4, 0.3, [1.0] * 4]
    got = bcross._check_points_many([V, U], bcross.CHECK_FRACTIONS)
    for g, W in zip(got, (V, U)):
        np.testing.assert_array_equal(g, bcross._check_points(W))


@pytest.mark.parametrize("seed", range(3))
def test_bernstein_many_is_bernstein(seed):
    rng = np.random.default_rng(10 + seed)
    space.clear_caches()
    specs = [(int(rng.integers(3, 7)), None) for _ in range(6)]
    spaces = [space.Space(p, _knots(rng, p)) for p, _ in specs]
    fresh = [space.Space(sp.degree, sp.knots) for sp in spaces]
    patch._bernstein_many(spaces + spaces[:2])            # repeated spaces: once each
    for sp, ref in zip(spaces, fresh):
        assert sp._bernstein.shape == (sp.n, 4)
        np.testing.assert_array_equal(sp._bernstein, patch._bernstein(ref))
        assert patch._bernstein(sp) is sp._bernstein      # kept, not computed again
