"""nurbs.basis.bernstein against scipy's Bernstein polynomial evaluation (BPoly)."""
import numpy as np
import pytest
from scipy.interpolate import BPoly

from freecad_polarfill.nurbs.basis import bernstein


@pytest.mark.parametrize("q", [0, 1, 3, 5, 6, 8])
def test_bernstein_matches_bpoly_and_sums_to_one(q):
    v = np.random.default_rng(q).uniform(0.0, 1.0, 17)
    B = bernstein(q, v)
    assert B.shape == (q + 1, v.size)
    for i in range(q + 1):
        c = np.zeros((q + 1, 1))
        c[i] = 1.0
        assert np.abs(B[i] - BPoly(c, [0.0, 1.0])(v)).max() < 1e-14
    assert np.abs(B.sum(axis=0) - 1.0).max() < 1e-14
