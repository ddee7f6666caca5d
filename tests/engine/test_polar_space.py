"""The fast boundary fit of the polar cap: Taylor jets, data breaks, banded fit, pole."""
import numpy as np
import pytest

from freecad_polarfill.methods import get
from freecad_polarfill.methods.polar import breaks, fill, space
from freecad_polarfill.methods.polar.join import Boundary, smoothstep
from freecad_polarfill.methods.polar.taylor import PiecewiseTaylor, TaylorSet
from freecad_polarfill.nurbs.curve import Curve

from polar_cases import sphere_ngon, sphere_round


def _curves():
    w = np.sqrt(0.5)
    arc = Curve(2, [0, 0, 0, 1, 1, 1], [[1, 0, 0], [1, 1, 0], [0, 1, 0]], weights=[1, w, 1])
    rng = np.random.default_rng(3)
    spl = Curve(5, np.r_[np.zeros(6), [0.2, 0.45, 0.45, 0.7], np.ones(6)],
                rng.normal(size=(10, 3)))
    per = Curve(3, np.arange(-3, 14) / 10.0, rng.normal(size=(10, 3)), periodic=True)
    return [arc, spl, per]


def test_taylor_matches_curve_evaluation():
    rng = np.random.default_rng(5)
    t = np.r_[0.0, 0.2, 0.45, 1.0, rng.random(60)]
    for c in _curves():
        a, b = c.domain
        tt = a + (b - a) * t
        got = PiecewiseTaylor(c)(tt, 2)
        ref = c.evaluate(tt, 2).transpose(1, 0, 2)
        scale = np.abs(ref).max(axis=(1, 2), keepdims=True)
        assert np.abs(got - ref).max() / scale.max() < 1e-11


def test_taylor_set_mixes_degrees_and_rationality():
    curves = _curves()[:2]                      # rational quadratic and degree-5 spline
    ts = TaylorSet([PiecewiseTaylor(c) for c in curves])
    rng = np.random.default_rng(7)
    k = rng.integers(0, 2, 80)
    t = rng.random(80)
    got = ts(k, t, 2)
    for i, c in enumerate(curves):
        sel = k == i
        ref = c.evaluate(t[sel], 2).transpose(1, 0, 2)
        assert np.abs(got[:, sel] - ref).max() < 1e-10 * max(1.0, np.abs(ref).max())


def test_smoothstep_inverse():
    y = np.linspace(0, 1, 41)
    s = breaks.smoothstep_inverse(y)
    assert np.abs(smoothstep(s)[0] - y).max() < 1e-14
    assert np.all(np.diff(s) > 0)


def test_knots_from_pieces_multiplicities():
    u = np.array([0.0, 0.25, 0.6])
    kn = breaks.knots_from_pieces(u, np.array([4, 1, 6]), np.array([2, 3, 1]))
    base = kn[6:6 + space.n_ctrl(kn, 6)]
    vals, mult = np.unique(np.round(base, 12), return_counts=True)
    assert np.allclose(vals, [0, 0.125, 0.25, 0.25 + 0.35 / 3, 0.25 + 0.7 / 3, 0.6])
    assert list(mult) == [4, 1, 1, 1, 1, 6]
    assert space.n_ctrl(kn, 6) == 14


def test_banded_fit_equals_sparse_fit():
    u = np.array([0.0, 0.1, 0.3, 0.5, 0.7])
    kn = breaks.knots_from_pieces(u, np.full(5, 4), np.array([3, 2, 4, 1, 5]))
    t = space.sample_params(kn, 6, 9)
    rng = np.random.default_rng(1)
    vals = np.c_[np.sin(7 * t), np.cos(3 * t), t ** 2]
    idx = space.corner_poles(kn, 6, np.array([0.0, 0.3, 0.7]))
    assert idx.shape == (3, 3)
    fixed = rng.normal(size=(idx.size, 3))
    ref = space.fit_fixed(kn, 6, t, vals, idx.ravel(), fixed)
    got, at_t = space.banded_fit_fixed(kn, 6, t, vals, idx.ravel(), fixed)
    assert np.abs(got - ref).max() < 1e-10
    assert np.array_equal(got[idx.ravel()], fixed)
    assert np.abs(at_t - space.collocation(kn, 6, t)[0] @ got).max() < 1e-13


@pytest.mark.parametrize("n", [3, 6])
def test_boundary_fit_one_pass_exact_corners(n):
    hole = sphere_ngon(n, phase=0.3)
    O, N, _ = fill.estimate_pole(hole)
    bnd = Boundary(hole, O)
    knots, (bo, bv, bvv), per_side, err, _ = fill.fit_boundary(bnd)
    assert bnd.fit_passes == 1 and np.all(err <= np.array(fill.FIT_TOL))
    left, width, mult = space.span_table(knots, 6)
    assert left.size == sum(per_side)
    counts = np.clip(mult + fill.FIT_EXTRA, fill.FIT_MIN, fill.FIT_POINTS)
    assert fill.fit_params(knots).size == counts.sum()
    cu = bnd.breaks[:-1]
    mats = space.collocation(knots, 6, cu, 2)
    data = bnd(cu)
    for poles, d in zip((bo, bv, bvv), data):
        scale = np.abs(d).max()
        assert np.abs(mats[0] @ poles - d).max() < 1e-12 * scale        # corner values
        assert np.abs(mats[1] @ poles).max() < 1e-9 * scale             # zero u-speed
        assert np.abs(mats[2] @ poles).max() < 1e-7 * scale


def test_round_hole_pole_is_unbiased():
    """Boundary samples without the duplicated seam point: the round hole's pole is exact."""
    hole = sphere_round()
    O, N, _ = fill.estimate_pole(hole)
    assert np.abs(O - [0, 0, 2.0]).max() < 1e-9 and np.abs(N - [0, 0, 1]).max() < 1e-9
    (S,), rep = get("polar")(hole)
    u, v = np.meshgrid(np.linspace(0, 1, 90), np.linspace(0, 1, 30))
    dist = np.abs(np.linalg.norm(S.evaluate(u.ravel(), v.ravel()), axis=1) - 2.0).max()
    assert dist < 1e-5
    assert rep["fit_passes"] == 1 and rep["control_points"][0] <= 40


def test_control_points_stay_few():
    """Data-placed breaks: few u-poles (the earlier uniform fit used 64-128 spans a side)."""
    (S,), rep = get("polar")(sphere_ngon(3, phase=0.3))
    assert S.shape[0] <= 200 and rep["fit_passes"] == 1
    assert max(rep["fit_residuals"].values()) < 1e-6


def test_sparse_fallback_gives_the_same_cap(monkeypatch):
    """Where the banded structure does not hold, the sparse fixed-pole fit is used."""
    hole = sphere_ngon(3, phase=0.3)
    (S1,), _ = get("polar")(hole)
    class NotBanded:                     # as space.BandedFit on a structure that is not banded
        ok = False

        def __init__(self, *args):
            pass
    monkeypatch.setattr(space, "BandedFit", NotBanded)
    (S2,), _ = get("polar")(hole)
    assert S1.cpw.shape == S2.cpw.shape
    assert np.abs(S1.cpw - S2.cpw).max() < 1e-9


@pytest.mark.parametrize("m", [9, 40])
def test_cyclic_lsq_matches_dense_least_squares(m):
    """space.cyclic_lsq (interleaved banded normal equations) = dense lstsq of the
    same cyclic collocation, including rows that wrap around the period."""
    rng = np.random.default_rng(5)
    k, q = 5 * m, 7
    start = rng.integers(0, m, k)
    cols = (start[:, None] + np.arange(q)) % m
    rows = rng.uniform(0.1, 1.0, (k, q))
    r = rng.normal(size=k)
    M = np.zeros((k, m))
    np.add.at(M, (np.repeat(np.arange(k), q), cols.ravel()), rows.ravel())
    x = space.cyclic_lsq(rows, cols, r, m)
    assert np.allclose(x, np.linalg.lstsq(M, r, rcond=None)[0], atol=1e-9)


def test_taylor_set_from_curves_and_columns_match_curve_evaluation():
    """TaylorSet.from_curves (stacked de Boor per shared knot vector) gives the tables
    of the per-curve PiecewiseTaylor; columns() (component-major Horner, no quotient
    rule for non-rational sets) the same derivatives as Curve.evaluate."""
    curves = _curves()
    rng = np.random.default_rng(11)
    k = rng.integers(0, len(curves), 120)
    t = rng.random(120)
    ref = np.zeros((3, t.size, 3))
    for i, c in enumerate(curves):
        a, b = c.domain
        sel = k == i
        ref[:, sel] = c.evaluate(a + (b - a) * t[sel], 2).transpose(1, 0, 2)
    fast = TaylorSet.from_curves(curves)
    slow = TaylorSet([PiecewiseTaylor(c) for c in curves])
    assert np.abs(fast.coef - slow.coef).max() < 1e-12 * np.abs(slow.coef).max()
    scale = np.abs(ref).max(axis=(1, 2))[:, None, None]
    assert np.abs(fast(k, t, 2) - ref).max(axis=(1, 2)).max() < 1e-10 * scale.max()
    cols = fast.columns(k, t, 2).transpose(0, 2, 1)
    assert np.all(np.abs(cols - ref) <= 1e-10 * scale)
    plain = [c for c in curves if not c.rational]
    ts = TaylorSet.from_curves(plain)
    assert not ts.rational
    kp = rng.integers(0, len(plain), 50)
    tp = rng.random(50)
    assert np.allclose(ts.columns(kp, tp, 2).transpose(0, 2, 1), ts(kp, tp, 2), rtol=0,
                       atol=1e-10 * np.abs(ts(kp, tp, 2)).max())
