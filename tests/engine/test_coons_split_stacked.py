"""boundary._all_halves: curves with different knots split in one stacked Boehm insertion.

The stacked split must give the halves of :func:`boundary._halves` (spline4.split_unit
one curve at a time) bit for bit, and must be the path taken for them.
"""
import numpy as np
import pytest

from freecad_polarfill.methods.coons import boundary
from freecad_polarfill.methods.coons.spline4 import Spline


def _curve(rng, p, extra_half=0, near_half=False):
    k = rng.random(int(rng.integers(0, 9)))
    k = np.r_[k, [0.5] * extra_half]
    if near_half:
        k = np.r_[k, 0.5 + 0.3 * boundary.SPLIT_SNAP]
    k.sort()
    U = np.r_[[0.0] * (p + 1), k, [1.0] * (p + 1)]
    return Spline(p, U, rng.standard_normal((U.size - p - 1, 4)))


def _assert_same(got, want):
    for pair_g, pair_w in zip(got, want):
        for g, w in zip(pair_g, pair_w):
            assert g.degree == w.degree
            np.testing.assert_array_equal(g.knots, w.knots)
            np.testing.assert_array_equal(g.points, w.points)


@pytest.mark.parametrize("seed", range(6))
def test_stacked_halves_are_split_unit_halves(seed):
    rng = np.random.default_rng(seed)
    curves = []
    for _ in range(int(rng.integers(3, 9))):
        p = int(rng.integers(2, 6))
        curves.append(_curve(rng, p, int(rng.integers(0, p)), rng.random() < 0.3))
    _assert_same(boundary._all_halves(curves), [boundary._halves(c) for c in curves])


def test_stacked_path_is_taken(monkeypatch):
    """Four quintics with different knots, 1/2 a simple knot of each (the jets' grids):
    one stacked insertion, no split_unit call; the halves as split_unit's."""
    rng = np.random.default_rng(7)
    curves = [_curve(rng, 5, 1) for _ in range(4)]
    want = [boundary._halves(c) for c in curves]
    calls = []
    real = boundary.split_unit
    monkeypatch.setattr(boundary, "split_unit", lambda *a: calls.append(1) or real(*a))
    got = boundary._all_halves(curves)
    assert calls == []
    _assert_same(got, want)
    for (left, right), c in zip(got, curves):          # the halves are the curve's pieces
        s = np.linspace(0.0, 1.0, 7)
        np.testing.assert_allclose(left(s), c(0.5 * s), rtol=0, atol=1e-12)
        np.testing.assert_allclose(right(s), c(1.0 - 0.5 * s), rtol=0, atol=1e-12)
