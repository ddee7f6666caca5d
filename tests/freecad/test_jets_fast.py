"""The cheaper paths of the jet extraction against their plain references: the one-bincount
normal equations, the stacked sampling of all sides of a face, value-only curve evaluation,
the order-0 surface evaluator, the lazily checked 3D curve and the lazy scipy spline."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402
from FreeCAD import Vector as V  # noqa: E402
from scipy.interpolate import BSpline  # noqa: E402

from freecad_polarfill.freecad import (holes, jet_eval, jet_fit, jet_prior,  # noqa: E402
                                      jet_sample, jets)
from freecad_polarfill.freecad.jet_edge import EdgeCurve  # noqa: E402
from freecad_polarfill.freecad.jet_spline import FastSpline  # noqa: E402

import _hole_shapes as hs  # noqa: E402
import _robust_checks as rc  # noqa: E402

K = jet_fit.FIT_DEGREE


def _samplers(pairs):
    ordered = holes.order_hole(pairs)
    cache = {}
    sms = [jet_sample._Sampler(p, 2, cache, p.pcurve(), setup=False) for p in ordered]
    return ordered, jet_sample.setup_samplers(sms)


HOLES = {
    "sphere": lambda: holes.find_holes(hs.sphere_ngon_shell(5))[0],
    "bspline": lambda: rc.inner_hole(hs.bspline_ngon_shell(5)),
    "ellipsoid": lambda: hs.bench_hole("ellipsoid_hole"),
}


def test_normal_band_is_the_band_of_the_dense_normal_matrix():
    rng = np.random.default_rng(21)
    knots = [jet_fit._fit_knots(12, []), jet_fit._fit_knots(9, [(0.4, 0), (0.55, 2)])]
    batch = jet_fit._Batch(knots)
    zs = [np.sort(rng.uniform(0.0, 1.0, 90)) for _ in knots]
    data, base = batch._rows(zs)
    size = int(batch.off[-1])
    dense = np.zeros((data.shape[0], size))
    dense[np.arange(data.shape[0])[:, None], base[:, None] + np.arange(K + 1)] = data
    ata = dense.T @ dense
    ab = batch._normal_band(data, base)
    for d in range(K + 1):
        assert np.abs(ab[K - d, d:] - np.diag(ata, d)).max() < 1e-13 * np.abs(ata).max()
        assert np.all(ab[K - d, :d] == 0.0)
    assert np.all(np.diag(ata, K + 1) == 0.0)          # no coupling beyond the band


def test_fit_with_few_coefficients_matches_dense_least_squares():
    """Sides with n <= 2 FIT_DEGREE coefficients (the end rows' updates overlap)."""
    knots = [jet_fit._fit_knots(3, []), jet_fit._fit_knots(12, [])]
    xs = [jet_fit._grid(k) for k in knots]
    ys = [np.column_stack([np.sin((j + 1) * x) for j in range(9)]) for x in xs]
    coefs, _ = jet_fit._Batch(knots).fit(xs, ys)
    for kn, x, y, coef in zip(knots, xs, ys, coefs):
        n = kn.size - K - 1
        a = BSpline(kn, np.eye(n), K)(x[2:-1:2])
        rhs = y[2:-1:2] - np.outer(a[:, 0], y[0]) - np.outer(a[:, -1], y[-1])
        ref = np.linalg.lstsq(a[:, 1:-1], rhs, rcond=None)[0]
        assert np.abs(coef[1:-1] - ref).max() < 1e-9 * np.abs(ref).max()
        assert np.array_equal(coef[0], y[0]) and np.array_equal(coef[-1], y[-1])


@pytest.mark.parametrize("name", sorted(HOLES))
def test_stacked_samples_are_the_samples_of_each_side(name):
    """All sides of a face in one surface call and one chain rule = side by side."""
    _, sms = _samplers(HOLES[name]())
    rng = np.random.default_rng(5)
    xs = [np.sort(rng.uniform(0.0, 1.0, 7 + 3 * i)) for i in range(len(sms))]
    stacked = jet_sample.sample_stacked(sms, xs)
    offs = np.concatenate([[0], np.cumsum([x.size for x in xs])])
    for i, (sm, x) in enumerate(zip(sms, xs)):
        alone = jet_sample.sample_stacked([sm], [x])
        assert np.array_equal(stacked[offs[i]:offs[i + 1]], alone), sm
        uv, duv, d = jet_sample._surface_samples([sm], [x])[0]
        assert np.array_equal(sm.combine(d, duv), alone)
    if name == "ellipsoid":                 # the case has followed and geodesic sides
        assert any(sm.edge3d is not None for sm in sms)
        assert any(sm.geodesic for sm in sms) and not all(sm.geodesic for sm in sms)


@pytest.mark.parametrize("name", sorted(HOLES))
def test_value_only_evaluations_are_those_with_derivatives(name):
    ordered, sms = _samplers(HOLES[name]())
    t = np.linspace(0.0, 1.0, 23)
    for pair, sm in zip(ordered, sms):
        a, b = pair.edge.ParameterRange
        te = a + t * (b - a)
        assert np.array_equal(sm.pcurve.points(te), sm.pcurve.evaluate(te)[0])
        crv = EdgeCurve.of(pair.edge)
        if crv is not None:
            assert np.array_equal(crv.points(te), crv.evaluate(te)[0])
        ev = sm.surface
        uv = sm.pcurve.points(te)
        assert np.array_equal(ev(uv, 0)[:, 0], ev(uv, 2)[:, 0])
        assert np.array_equal(ev(uv, 1), ev(uv, 2)[:, :3])


def test_unchecked_edge_curve_is_checked_before_a_side_follows_it():
    """EdgeCurve.of(check=False) defers the valueAt check to agrees(); a side whose 3D curve
    disagrees with its edge (here: shifted by 1e-3) does not follow it, the others do."""
    good = Part.makeCircle(2.0, V(1, 0, 0), V(0, 0, 1))
    lazy = EdgeCurve.of(good, check=False)
    assert lazy.agrees() is True
    shifted = EdgeCurve.of(good, check=False)
    shifted.data = (shifted.data[0] + 1e-3,) + shifted.data[1:]
    assert shifted.agrees() is False
    ordered = holes.order_hole(HOLES["ellipsoid"]())
    follows = [sm.edge3d is not None for sm in _samplers(ordered)[1]]
    assert sum(follows) >= 2
    cache = {}
    sms = [jet_sample._Sampler(p, 2, cache, p.pcurve(), setup=False) for p in ordered]
    k = follows.index(True)
    sms[k].edge3d.fast.c2d[:, :3] += 1e-6 * sms[k].size      # a location not applied
    jet_sample.setup_samplers(sms)
    assert sms[k].edge3d is None
    assert [sm.edge3d is not None for i, sm in enumerate(sms) if i != k] == \
        [f for i, f in enumerate(follows) if i != k]


def test_fast_spline_matches_scipy_and_builds_it_lazily():
    rng = np.random.default_rng(8)
    knots = np.r_[np.zeros(4), np.sort(rng.uniform(0, 1, 5)), np.ones(4)]
    coef = rng.normal(size=(knots.size - 4, 3))
    fast = FastSpline(knots, coef, 3)
    assert fast._spline is None
    x = np.linspace(-0.1, 1.1, 31)
    ref = BSpline(knots, coef, 3)
    for nu in range(4):
        assert np.array_equal(fast(x, nu), ref(x, nu))
    assert np.all(fast(x, 4) == 0.0)
    assert np.array_equal(fast.spline(x), ref(x))
    with pytest.raises(ValueError):
        FastSpline(knots[::-1], coef, 3)                 # decreasing knots: scipy's error
    with pytest.raises(ValueError):
        FastSpline(knots, coef[:3], 3)                   # too few coefficients


def test_knot_helpers_match_numpy_unique():
    rng = np.random.default_rng(2)
    for _ in range(20):
        kn = np.sort(np.repeat(rng.uniform(0, 1, 9), rng.integers(1, 4, 9)))
        assert np.array_equal(jet_fit._distinct(kn), np.unique(kn))
        full = np.r_[np.zeros(K + 1), kn, np.ones(K + 1)]
        br = np.unique(full)
        m = 2 * (K + 1)
        ref = (br[:-1, None] + (np.arange(m) / m)[None, :] * np.diff(br)[:, None]).ravel()
        assert np.array_equal(jet_fit._grid(full), np.append(ref, 1.0))
    knots = jet_fit._with_breaks(np.linspace(0, 1, 9)[1:-1], [(0.37, 0), (0.8, 2), (0.5, -1)])
    inner = knots[K + 1:-(K + 1)]
    assert np.count_nonzero(inner == 0.37) == K and np.count_nonzero(inner == 0.8) == K - 2
    assert np.count_nonzero(inner == 0.5) == K
    assert 0.375 not in inner and 0.75 in inner        # 0.375 is too close to 0.37
    assert np.all(np.diff(knots) >= 0) and knots[0] == 0.0 and knots[-1] == 1.0


def _nested_reference(knots, x, ratio):
    """_refine_nested written out interval by interval."""
    sub = 2 * (K + 1)
    br = np.unique(knots)
    parts = []
    for i in range(br.size - 1):
        r = ratio[i * sub // 2:(i + 1) * sub // 2].max()
        parts.append(1 if r <= 1 else int(min(max(np.ceil(jet_fit.NESTED_SAFETY
                                                          * r ** (1 / jet_fit.NESTED_RATE)), 2),
                                              jet_fit.REFINE_MAX_FACTOR)))
    new = []
    for j in range(x.size - 1):
        f = parts[j // sub]
        new += [x[j] + (q / f) * (x[j + 1] - x[j]) for q in range(f)]
    new.append(x[-1])
    return parts, np.array(new)


def test_nested_refinement_cuts_failing_intervals_and_keeps_every_sample():
    rng = np.random.default_rng(13)
    knots = jet_fit._fit_knots(12, [(0.31, 0), (0.62, 2)])
    x = jet_fit._grid(knots)
    sub = 2 * (K + 1)
    for _ in range(3):                                   # nested in a nested grid too
        ratio = np.where(rng.uniform(size=x.size // 2) < 0.1, rng.uniform(1, 600, x.size // 2),
                         rng.uniform(0, 1, x.size // 2))
        new_knots, new, fresh = jet_fit._refine_nested(knots, x, ratio)
        parts, ref = _nested_reference(knots, x, ratio)
        assert np.array_equal(new, ref) and np.array_equal(new[~fresh], x)
        assert np.count_nonzero(fresh) == sub * (sum(parts) - len(parts))
        br, nbr = np.unique(knots), np.unique(new_knots)
        assert np.array_equal(nbr, new[::sub]) and (new.size - 1) % sub == 0
        assert np.array_equal(nbr[np.cumsum([0] + parts)], br)   # old knots kept, cut in
        for i, f in enumerate(parts):                             # f equal parts
            inside = nbr[sum(parts[:i]):sum(parts[:i + 1]) + 1]
            assert np.abs(np.diff(inside) - (br[i + 1] - br[i]) / f).max() < 1e-15
        count = {v: np.count_nonzero(new_knots == v) for v in nbr[1:-1]}
        assert all(count[v] == np.count_nonzero(knots == v) for v in br[1:-1])
        assert sum(count.values()) == sum(np.count_nonzero(knots == v) for v in br[1:-1]) \
            + sum(parts) - len(parts)
        assert new_knots[:K + 1].max() == 0.0 and new_knots[-(K + 1):].min() == 1.0
        knots, x = new_knots, new
    ratio = np.zeros(x.size // 2)
    ratio[3] = np.nan                                    # a fit without numbers: cut most
    _, new, fresh = jet_fit._refine_nested(knots, x, ratio)
    assert np.count_nonzero(fresh) == sub * (jet_fit.REFINE_MAX_FACTOR - 1)


def test_nested_samples_are_fresh_samples(monkeypatch):
    """The samples kept from earlier rounds are those of a fresh evaluation at the final
    grid, bit for bit (the fit of the last round is a fit of fresh samples).  (The
    hexagon without the prior knots of jet_prior, with which it takes one round.)"""
    pairs = [h for h in holes.find_holes(hs.bspline_ngon_shell(6)) if len(h) >= 6][0]
    monkeypatch.setattr(jet_prior, "PRIOR_KNOTS", False)
    seen, fits = [], []
    real_sample, real_fit = jets._sample_sides, jet_fit._Batch.fit
    monkeypatch.setattr(jets, "_sample_sides",
                        lambda sms, xs: seen.append(sms) or real_sample(sms, xs))
    monkeypatch.setattr(jet_fit._Batch, "fit",
                        lambda self, xs, ys, *a: fits.append((xs, ys))
                        or real_fit(self, xs, ys, *a))
    jets.engine_hole(pairs)
    assert len(fits) == 2 and len(fits[1][0]) < len(fits[0][0])
    xs, ys = fits[1]
    assert all(any(sm is s0 for s0 in seen[0]) for sm in seen[1])
    rows = [jet_fit.sampled_rows(x.size) for x in xs]    # the rows the fit reads
    again = real_sample(seen[1], [x[r] for x, r in zip(xs, rows)])   # round 2's sides, in order
    assert all(np.array_equal(a, b[r]) for a, b, r in zip(again, ys, rows))


def test_net_evaluator_order_zero_is_the_point():
    face = hs.bspline_face(11, True)
    s = face.Surface
    u0, u1, v0, v1 = s.bounds()
    uv = np.column_stack([np.linspace(u0, u1, 9), np.linspace(v1, v0, 9)])
    got = jet_eval._NetEvaluator(s)(uv, 0)
    assert got.shape == (9, 1, 3)
    ref = np.array([tuple(s.value(u, v)) for u, v in uv])
    assert np.abs(got[:, 0] - ref).max() < 1e-12 * np.abs(ref).max()


def test_refinement_past_max_spans_names_the_side(monkeypatch):
    """A side that would need more than MAX_SPANS intervals: HoleError naming its edge
    and saying what to do (the hexagon's worst side needs 30 intervals; refined from the
    uniform first grid, without the prior knots of jet_prior)."""
    from freecad_polarfill.errors import HoleError
    pairs = [h for h in holes.find_holes(hs.bspline_ngon_shell(6)) if len(h) >= 6][0]
    monkeypatch.setattr(jet_prior, "PRIOR_KNOTS", False)
    monkeypatch.setattr(jets, "MAX_SPANS", 20)
    with pytest.raises(HoleError, match=r"the jets of Edge\d+ \(Face\d+\) could not be fitted"
                                        r".*raise fit_rtol"):
        jets.engine_hole(pairs)
