"""The direct scipy de Boor calls of the Coons hot path give BSpline's numbers bit for bit."""
import numpy as np
import pytest
from scipy.interpolate import BSpline

from freecad_polarfill.methods.coons import bcross, compat
from freecad_polarfill.methods.coons.spline4 import Spline, evaluate_bs, vnorm


def _knots(rng, p, n_inner):
    return np.r_[np.zeros(p + 1), np.sort(rng.uniform(0.05, 0.95, n_inner)), np.ones(p + 1)]


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("p", [2, 3, 5])
def test_evaluate_bs_is_bspline_call(seed, p):
    rng = np.random.default_rng(seed)
    U = _knots(rng, p, 4)
    n = U.size - p - 1
    wide = rng.normal(size=(n, 12))
    x = rng.uniform(-0.1, 1.1, 37)               # extrapolating, as BSpline's default
    for coef in (wide, wide[:, 4:8], wide[:, ::3]):   # contiguous and strided poles
        for nu in range(p + 1):
            want = BSpline.construct_fast(U, coef, p)(x, nu=nu)
            got = evaluate_bs(U, coef, p, x, nu)
            assert got.shape == want.shape == (x.size, coef.shape[1])
            assert np.array_equal(got, want)
    # strided knots and abscissae: converted as BSpline does
    assert np.array_equal(evaluate_bs(np.repeat(U, 2)[::2], wide, p, np.repeat(x, 2)[::2]),
                          BSpline.construct_fast(U, wide, p)(x))


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_vnorm_is_linalg_norm(seed):
    rng = np.random.default_rng(seed)
    for d in (3, 4, 7):
        v = rng.normal(size=d) * 10.0 ** rng.integers(-8, 8)
        assert vnorm(v) == np.linalg.norm(v)
        assert vnorm(v[::-1]) == np.linalg.norm(v[::-1])
    assert vnorm(np.zeros(3)) == 0.0


def test_planes_samples_are_the_splines_values():
    rng = np.random.default_rng(7)
    p, U = 5, _knots(rng, 5, 3)
    n = U.size - p - 1
    edge = Spline(p, U, np.c_[rng.normal(size=(n, 3)), rng.uniform(0.5, 2.0, n)])
    planes = compat._Planes(edge)
    PR = rng.normal(size=(n, 8))
    t = np.linspace(0.0, 1.0, 23)
    e0, e1, f = planes.samples(p, U, PR, t)
    assert np.array_equal(e0, planes.edge(t)) and np.array_equal(e1, planes.tangent(t))
    assert np.array_equal(f, BSpline.construct_fast(U, PR, p)(t))


@pytest.mark.parametrize("same_space", [True, False])
def test_lean_samples_match_bspline(same_space):
    rng = np.random.default_rng(11)
    p, U = 5, _knots(rng, 5, 5)
    n = U.size - p - 1
    UF = U if same_space else _knots(rng, 5, 6)
    items = []
    for _ in range(3):
        H = Spline(p, U, rng.normal(size=(n, 4)))
        F = Spline(p, UF, rng.normal(size=(UF.size - p - 1, 4)))
        items.append((H, F) + (None,) * 4)
    lean = bcross.space.space_of(p, U)
    t, h, dh, f = bcross._lean_samples(items, lean, False)
    assert t.size > lean.greville.size                   # the check points too
    for q, (H, F, *_) in enumerate(items):
        assert np.array_equal(h[:, q], BSpline.construct_fast(U, H.points, p)(t))
        assert np.array_equal(dh[:, q], BSpline.construct_fast(U, H.points, p)(t, nu=1))
        assert np.array_equal(f[:, q], BSpline.construct_fast(UF, F.points, p)(t))
