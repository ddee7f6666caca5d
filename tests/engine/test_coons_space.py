"""Collocation changes of space (methods/coons/space.py) and the weighted twist average."""
import numpy as np
import pytest

from freecad_polarfill.methods.coons import space
from freecad_polarfill.methods.coons.compat import average_twist
from freecad_polarfill.nurbs import Curve


def _curve(rng, p, inner, d=4):
    U = np.r_[np.zeros(p + 1), np.sort(inner), np.ones(p + 1)]
    return Curve(p, U, rng.normal(size=(U.size - p - 1, d)))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_combine_is_the_exact_sum_of_products(seed):
    rng = np.random.default_rng(seed)
    a = _curve(rng, 3, [0.3, 0.5, 0.5])
    b = _curve(rng, 5, [0.3 + 1e-16, 0.7])              # 0.3 differs only in the last bits
    c = _curve(rng, 2, [0.5 - 2e-17, 0.5, 0.9])
    f = [tuple(rng.normal(size=2)), None, (0.7, 0.7)]
    s = space.combine(list(zip(f, (a, b, c))))
    t = np.sort(rng.uniform(0, 1, 101))
    lin = lambda g: (1 - t) * g[0] + t * g[1]          # noqa: E731
    want = lin(f[0])[:, None] * a(t) + b(t) + 0.7 * c(t)
    assert np.abs(s(t) - want).max() <= 1e-12 * np.abs(want).max()
    # the space: degree max(3 + 1, 5, 2) = 5; 0.3 and 0.5 each one knot
    assert s.degree == 5
    inner = s.knots[6:-6]
    assert np.unique(inner).size == 4                  # 0.3, 0.5, 0.7, 0.9


def test_compatible_shares_one_space_and_keeps_geometry():
    rng = np.random.default_rng(4)
    curves = [_curve(rng, 1, [0.25]), _curve(rng, 3, [0.25 + 3e-14, 0.6]),
              _curve(rng, 4, [])]
    sp, out = space.compatible(curves, degree=3)
    t = np.linspace(0, 1, 57)
    for c, o in zip(curves, out):
        assert o.degree == 4 and np.array_equal(o.knots, sp.knots)
        assert np.abs(o(t) - c(t)).max() <= 1e-12
    # a degree-1 curve's C0 knot keeps multiplicity 4 after the rise to degree 4
    assert np.count_nonzero(np.abs(sp.knots - 0.25) < 1e-9) == 4


def test_respace_matrix_is_knot_refinement():
    rng = np.random.default_rng(5)
    c = _curve(rng, 3, [], d=2)
    sp = space.merged_space([_curve(rng, 5, [0.2, 0.2, 0.6], d=2)])
    R = sp.matrix_from(3, c.knots)
    fine = Curve(sp.degree, sp.knots, R @ c.points)
    t = np.linspace(0, 1, 31)
    assert np.abs(fine(t) - c(t)).max() <= 1e-13


def test_twist_average_weights():
    rng = np.random.default_rng(6)
    x = rng.normal(size=4)
    y = rng.normal(size=4)
    y *= np.linalg.norm(x) / np.linalg.norm(y)
    np.testing.assert_allclose(average_twist(x, y), 0.5 * (x + y), rtol=1e-14)   # Yang's mean
    big = 100.0 * x
    t = average_twist(big, y)
    # the small (smooth) field's twist is kept to 1e-4 of the difference; the mean is 50x off
    assert np.linalg.norm(t - y) <= 1.1e-4 * np.linalg.norm(big - y)
    assert np.linalg.norm(0.5 * (big + y) - y) > 40 * np.linalg.norm(y)
