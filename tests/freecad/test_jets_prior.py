"""Prior knots of the jet fits (freecad/jet_prior.py): the first grid cut where the side's
curve predicts a miss, so that the fitted holes of the benchmark need one round."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402

from bench import cases  # noqa: E402
from freecad_polarfill.freecad import holes, jet_fit, jet_prior, jet_sample, jets  # noqa: E402
from freecad_polarfill.nurbs.tolerances import FIT_RTOL  # noqa: E402

import _hole_shapes as hs  # noqa: E402

HOLES = {
    "bspline": hs.bspline_hexagon_hole,
    "ellipsoid": lambda: hs.bench_hole("ellipsoid_hole"),
    "sphere": lambda: holes.find_holes(hs.sphere_ngon_shell(6))[0],
}
X = np.linspace(0.0, 1.0, 401)


def _samplers(pairs):
    cache, out = {}, []
    for pair in holes.order_hole(pairs):
        pcd = pair.pcurve()
        if jets._try_exact(pair, 2, cache, pcd) is None:
            out.append(jet_sample._Sampler(pair, 2, cache, pcd, setup=False))
    return jet_sample.setup_samplers(out)


def _first_round(sm, knots):
    """Error / tolerance per knot interval of a one-side fit on ``knots`` (max over C, D, E)."""
    x = jet_fit._grid(knots)
    y = sm(x)
    tol = jet_fit._batch_tolerances([y], FIT_RTOL)[0]
    _, errs = jet_fit._Batch([knots]).fit([x], [y])
    cells = jet_fit._distinct(knots).size - 1
    return (errs[0] / tol).reshape(cells, -1, 3).max(axis=(1, 2))


def _assert_meets_tolerance(side, sm):
    """The side's reported fit errors within its tolerance, and C, D, E within 3x it
    against fresh jets of its sampler ``sm`` at the samples X."""
    y = sm(X)
    tol = jet_fit._batch_tolerances([y], FIT_RTOL)[0]
    sigma = np.sign(np.sum(side.D(X) * y[:, 3:6]))
    err = [np.abs(side.C(X) - y[:, 0:3]).max(),
           np.abs(side.D(X) - sigma * y[:, 3:6]).max(),
           np.abs(side.E(X) - y[:, 6:9]).max()]
    assert (side.fit_error <= tol).all(), (side.name, side.fit_error, tol)
    assert (np.array(err) <= 3 * tol).all(), (side.name, err, tol)


def test_chebyshev_tail_measures_the_high_coefficients():
    """The tail of a degree <= FIT_DEGREE polynomial is zero (to rounding); that of
    3 T_7 + 2 T_6 (on the interval) is 5."""
    s = 2 * jet_prior._NODES - 1
    low = np.polynomial.chebyshev.chebval(s, [1.0, -2.0, 0.5, 3.0, 1.0, 0.25])
    high = np.polynomial.chebyshev.chebval(s, [0.0] * 6 + [2.0, 3.0])
    got = jet_prior._cheb_tail(np.stack([low, high])[:, :, None])
    assert got[0] < 1e-13
    assert got[1] == pytest.approx(5.0, rel=1e-12)


@pytest.mark.parametrize("name", ["bspline", "ellipsoid"])
def test_prior_knots_fit_in_one_round(name, monkeypatch):
    """With the prior knots the hexagon (OCC's degree-8 intersection curves, end spans
    missing by up to 700x on the uniform grid) and the ellipsoid fit in one round, and
    every side meets the tolerance (the errors measured on the check samples and on 401
    samples against fresh jets)."""
    pairs = HOLES[name]()
    fitted, real_fit = [], jets._Batch.fit
    monkeypatch.setattr(jets._Batch, "fit",
                        lambda self, xs, ys, *a: fitted.append(len(xs))
                        or real_fit(self, xs, ys, *a))
    hole = jets.engine_hole(pairs)
    assert len(fitted) == 1, fitted
    for side, sm in zip(hole.sides, _samplers(pairs)):
        _assert_meets_tolerance(side, sm)


def test_prior_predicts_the_first_round_misses():
    """On the hexagon's uniform first grid, every knot interval that misses the tolerance
    by more than 10x is predicted to miss (ratio x PRIOR_SAFETY > 1), and the prior knots
    bring each side's first fit under the tolerance."""
    missed = 0
    for sm in _samplers(HOLES["bspline"]()):
        knots = jet_fit._fit_knots(jet_fit.FIRST_SPANS, sm.breaks())
        actual = _first_round(sm, knots)
        pred = jet_prior.predicted_ratios([sm], [knots], FIT_RTOL)[0]
        assert pred is not None and pred.shape == actual.shape
        big = actual > 10
        missed += int(big.sum())
        assert (jet_prior.PRIOR_SAFETY * pred[big] > 1).all(), (actual[big], pred[big])
        better = jet_prior.prior_knots([sm], [knots], FIT_RTOL)[0]
        assert _first_round(sm, better).max() <= 1.0
    assert missed >= 3                   # the case does test something (116x, 716x, 12x)


def test_smooth_sides_keep_their_knots(monkeypatch):
    """The sphere hexagon's sides (predicted far below the tolerance) keep the uniform
    knots: the jets are bit-identical with and without the prior."""
    pairs = HOLES["sphere"]()
    with_prior = jets.engine_hole(pairs)
    monkeypatch.setattr(jet_prior, "PRIOR_KNOTS", False)
    without = jets.engine_hole(pairs)
    for a, b in zip(with_prior.sides, without.sides):
        for ca, cb in ((a.C, b.C), (a.D, b.D), (a.E, b.E)):
            assert np.array_equal(ca.knots, cb.knots)
            assert np.array_equal(ca.cpw, cb.cpw)


def test_low_degree_and_rational_curves_have_no_prior():
    """A side whose curve is of degree <= FIT_DEGREE (its derivative is fitted exactly
    up to the map) or rational gets no prediction."""
    sms = _samplers(HOLES["sphere"]()) + _samplers(HOLES["ellipsoid"]())
    knots = [jet_fit._fit_knots(jet_fit.FIRST_SPANS, sm.breaks()) for sm in sms]
    pred = jet_prior.predicted_ratios(sms, knots, FIT_RTOL)
    for sm, p in zip(sms, pred):
        fast = jet_prior._curve_spline(sm)
        assert (p is None) == (fast is None or fast.k <= jet_fit.FIT_DEGREE)
    assert any(p is not None for p in pred) and any(p is None for p in pred)


def test_coarse_knots_follow_the_error_law():
    """coarse_knots: m = max(3, ceil(12 (8 r)^(1/6))) uniform spans plus the breaks, only
    for a margin of at least 2^6 x COARSEN_SAFETY (m <= 6) and the uniform first knots."""
    breaks = [(0.5, 0)]
    first = jet_fit._fit_knots(jet_fit.FIRST_SPANS, breaks)
    got = jet_prior.coarse_knots(first, breaks, 1e-4)
    m = int(np.ceil(jet_fit.FIRST_SPANS * (jet_prior.COARSEN_SAFETY * 1e-4) ** (1 / 6)))
    assert m == 4 and np.array_equal(got, jet_fit._fit_knots(m, breaks))
    assert np.array_equal(jet_prior.coarse_knots(first, breaks, 1e-12),
                          jet_fit._fit_knots(jet_prior.COARSEN_MIN_SPANS, breaks))
    assert jet_prior.coarse_knots(first, breaks, 0.01) is None
    assert jet_prior.coarse_knots(first, breaks, float("nan")) is None
    cut = np.sort(np.concatenate([first, [0.95]]))
    assert jet_prior.coarse_knots(cut, breaks, 1e-6) is None


@pytest.mark.parametrize("n", [3, 7])
def test_coarse_sphere_sides_meet_the_tolerance(n, monkeypatch):
    """With coarsen=True (or jet_prior.COARSEN) the bench's sphere n-gons (first fits 1e-4
    of the tolerance on 12 spans) get 3 to 6 spans, still within the tolerance on the
    check samples and against fresh jets on 401 samples, with fewer coefficients than
    without coarsening."""
    pairs = holes.find_holes(cases.sphere_ngon(n).shape)[0]
    hole = jets.engine_hole(pairs, coarsen=True)
    fine = jets.engine_hole(pairs)                       # off by default
    monkeypatch.setattr(jet_prior, "COARSEN", True)
    same = jets.engine_hole(pairs)
    assert all(np.array_equal(a.C.cpw, b.C.cpw)
               for a, b in zip(hole.sides, same.sides))
    fitted = [(s, f, sm) for s, f, sm in zip(hole.sides, fine.sides, _samplers(pairs))]
    assert fitted
    for side, ref, sm in fitted:
        spans = jet_fit._distinct(np.asarray(side.C.knots)).size - 1
        assert 3 <= spans <= 6 and side.C.cpw.shape[0] < ref.C.cpw.shape[0]
        _assert_meets_tolerance(side, sm)
