"""The polar engine's gathers by ``ndarray.take`` (and a non-rational TaylorSet's own
table of Cartesian rows) against the fancy indexing they replace: the same numbers,
bit for bit (they are copies), on seeded random data."""
import numpy as np
import pytest

from freecad_polarfill.methods.polar import predict, space
from freecad_polarfill.methods.polar.space import periodic_knots
from freecad_polarfill.methods.polar.taylor import TaylorSet, _synthetic_division
from freecad_polarfill.nurbs import Curve


def _curves(rng, rational):
    out = []
    for deg, nc in [(3, 9), (5, 12), (2, 7), (5, 8)]:
        kn = np.r_[np.zeros(deg), np.linspace(0, 1, nc - deg + 1), np.ones(deg)]
        w = rng.uniform(0.5, 2.0, nc) if rational else None
        out.append(Curve(deg, kn, rng.normal(size=(nc, 3)), weights=w))
    return out


@pytest.mark.parametrize("rational", [False, True])
def test_taylor_cartesian_rows_equal_the_homogeneous_gather(rational):
    rng = np.random.default_rng(31 + rational)
    ts = TaylorSet.from_curves(_curves(rng, rational))
    k = rng.integers(0, 4, 300)
    t = rng.uniform(0, 1, 300)
    i, x = ts._locate(k, t)
    nd = ts.coef_cm.shape[1] - (0 if rational else 1)
    assert np.array_equal(ts._gather(i, nd), ts.coef_cm[:, :, i][:, :nd])
    full = ts.taylor(k, t, 5)
    # the definition: the homogeneous synthetic division, scaled by span^r
    want = _synthetic_division(ts.coef_cm[:, :, i], x, 5) \
        * (ts.span[k] ** np.arange(6)[:, None])[:, None, :]
    assert np.array_equal(full, want)
    cart = ts.taylor(k, t, 5, cartesian=True)
    assert cart.shape == ((6, 4, 300) if rational else (6, 3, 300))
    assert np.array_equal(cart, full if rational else full[:, :3])


def test_banded_gram_entries_and_spline_rows_equal_fancy_indexing():
    rng = np.random.default_rng(37)
    brk = np.r_[0, np.sort(rng.uniform(0, 1, 30)), 1]
    knots = periodic_knots(brk, np.r_[1, rng.integers(1, 4, 30), 1], 6)
    m = space.n_ctrl(knots, 6)
    G = rng.normal(size=(25, 7, 7))
    iu, ju = space._triu(7)
    assert np.array_equal(space._upper(G), G[:, iu, ju])
    t = space.sample_params(knots, 6, 4)
    B, cols = space.design_rows(knots, 6, t)
    for d in (1, 2, 3, 15):
        P = rng.normal(size=(m, d))
        grp = space._grouped_rows(B, cols)
        assert np.array_equal(space.spline_values(B, cols, P),
                              np.matmul(grp[0], P[grp[1]]).reshape(t.size, -1))
    # values: the wrapped poles gathered by take, against BSpline on the fancy gather
    from scipy.interpolate import BSpline
    P = rng.normal(size=(m, 3))
    c = P[np.arange(m + 6) % m]
    for nu in (0, 1, 2):
        assert np.allclose(space.values(knots, 6, P, t, nu),
                           BSpline(knots, c, 6, extrapolate=False)(t, nu), rtol=0, atol=1e-9)


def test_bo_top_with_the_cartesian_rows_equals_the_homogeneous_formula():
    from freecad_polarfill.methods.polar.join import Boundary, HoleJets
    from polar_cases import sphere_ngon
    hole = sphere_ngon(5)
    jets = HoleJets(hole)
    O = np.array([0.0, 0.0, 2.0])
    bnd = Boundary(hole, O, 2, 0.1, jets, 2.0)
    u = np.sort(np.random.default_rng(41).uniform(0.01, 0.99, 200))
    k, tt = bnd.side_of(u)
    j = hole.n - 1 - k
    L = (bnd.breaks[1:] - bnd.breaks[:-1])[j]
    s = (u - bnd.breaks[j]) / L
    ts = bnd.jets.set
    tc = np.zeros((8, 4, u.size))
    tc[:min(7, ts.degree) + 1] = ts.taylor(k, tt, min(7, ts.degree))
    F = predict.series_quotient(tc[:, :3], tc[:, 3]) if ts.rational else tc[:, :3]
    top = predict.compose_top(F, predict.smoothstep_series(s, L))
    assert np.array_equal(predict.bo_top(bnd, u), np.sqrt(np.sum(top * top, axis=0)))
