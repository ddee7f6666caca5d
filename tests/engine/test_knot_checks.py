"""The knot-vector check of nurbs.curve without np.unique / np.allclose: the same verdicts."""
import numpy as np
import pytest

from freecad_polarfill.nurbs.curve import KernelError, _check_knots, _max_run


def test_longest_run_is_uniques_largest_count():
    rng = np.random.default_rng(11)
    for _ in range(500):
        a = np.sort(rng.integers(0, 6, size=rng.integers(1, 30)).astype(float))
        assert _max_run(a) == np.unique(a, return_counts=True)[1].max()


@pytest.mark.parametrize("mult, ok", [(5, True), (6, True), (7, False)])
def test_interior_multiplicity_bound_of_an_open_vector(mult, ok):
    knots = np.concatenate([np.zeros(6), np.full(mult, 0.5), np.ones(6)])
    n = knots.size - 6
    if ok:
        assert np.array_equal(_check_knots(knots, 5, n, False), knots)
    else:
        with pytest.raises(KernelError, match=f"multiplicity {mult} > degree 5"):
            _check_knots(knots, 5, n, False)


def test_periodic_vector_within_and_beyond_the_tolerance():
    p, n = 3, 8
    knots = np.arange(-p, n + p + 1, dtype=float)
    assert np.array_equal(_check_knots(knots, p, n, True), knots)
    near = knots.copy()
    near[-1] += 5e-13 * n                     # inside atol = 1e-12 x period
    _check_knots(near, p, n, True)
    far = knots.copy()
    far[-1] += 5e-11 * n
    with pytest.raises(KernelError, match="not periodic"):
        _check_knots(far, p, n, True)
    with pytest.raises(KernelError, match="decreasing"):
        _check_knots(knots[::-1], p, n, True)
