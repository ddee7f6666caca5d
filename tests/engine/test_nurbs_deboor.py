"""nurbs.deboor: scipy's compiled de Boor specializations give BSpline's numbers bit for bit."""
import numpy as np
import pytest
from scipy.interpolate import BSpline

from freecad_polarfill.nurbs import deboor


def _spline(rng, p, n, d):
    inner = np.sort(rng.uniform(0, 1, n - p - 1))
    t = np.r_[np.zeros(p + 1), inner, np.ones(p + 1)]
    return t, rng.normal(size=(n, d))


@pytest.mark.parametrize("seed", range(6))
def test_evaluate_spline_is_bsplines_call(seed):
    rng = np.random.default_rng(seed)
    p = int(rng.integers(1, 8))
    t, c = _spline(rng, p, p + 1 + int(rng.integers(0, 12)), int(rng.integers(1, 9)))
    x = np.sort(rng.uniform(-0.1, 1.1, 37))
    assert deboor.evaluate_spline is not None          # scipy 1.10 of the platform has it
    for nu in range(p + 1):
        out = np.empty((x.size, c.shape[1]))
        deboor.evaluate_spline(t, c, p, x, nu, True, out)
        assert np.array_equal(out, BSpline(t, c, p)(x, nu))


@pytest.mark.parametrize("seed", range(6))
def test_make_design_matrix_is_bsplines(seed):
    rng = np.random.default_rng(seed)
    p = int(rng.integers(1, 8))
    t, _ = _spline(rng, p, p + 1 + int(rng.integers(0, 12)), 1)
    x = np.sort(rng.uniform(0, 1, 23))
    data, idx = deboor.make_design_matrix(x, t, p, False, np.empty(x.size * (p + 1), np.int32))
    ref = BSpline.design_matrix(x, t, p)
    assert np.array_equal(data, ref.data) and np.array_equal(idx, ref.indices)


def test_a_float_signature_is_used():
    from scipy.interpolate import _bspl
    sig = getattr(_bspl.evaluate_spline, "__signatures__", {})
    if "double" in sig:
        assert deboor.evaluate_spline is sig["double"]
    with pytest.raises((TypeError, ValueError)):        # the specialization takes floats only
        deboor.evaluate_spline(np.r_[0.0, 0, 1, 1], np.ones((2, 1), complex), 1,
                               np.r_[0.5], 0, True, np.empty((1, 1), complex))


@pytest.mark.parametrize("extrapolate", [False, True])
def test_design_rows_is_the_public_design_matrix_with_or_without_the_routine(extrapolate,
                                                                           monkeypatch):
    """:func:`deboor.design_rows`: BSpline.design_matrix's data and indices bit for bit,
    for contiguous and strided x, and through the public fallback where the compiled
    routine is missing (None)."""
    rng = np.random.default_rng(41)
    p = 4
    t = np.concatenate([np.zeros(p + 1), np.sort(rng.uniform(0, 1, 9)), np.ones(p + 1)])
    x = np.repeat(np.sort(rng.uniform(0, 1, 50)), 2)[::2]           # strided
    ref = BSpline.design_matrix(x, t, p, extrapolate=extrapolate)
    for routine in (deboor.make_design_matrix, None):
        monkeypatch.setattr(deboor, "make_design_matrix", routine)
        for xs in (x, np.ascontiguousarray(x)):
            data, idx = deboor.design_rows(xs, t, p, extrapolate)
            assert np.array_equal(data, ref.data) and np.array_equal(idx, ref.indices)
