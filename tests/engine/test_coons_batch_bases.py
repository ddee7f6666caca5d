"""Per-space quantities of a fill computed for all spaces in one pass, bit for bit:
patch._bernstein_many (the cubic blends' Bernstein bases at the Greville abscissae)."""
import numpy as np
import pytest

from freecad_polarfill.methods.coons import patch, space


def _knots(rng, p):
    k = np.sort(np.r_[rng.random(int(rng.integers(0, 12))), [0.5] * int(rng.integers(0, p))])
    return np.r_[[0.0] * (p + 1), k, [1.0] * (p + 1)]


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
