"""The B-spline evaluator's patch path (jet_eval._patch_coefficients / _horner: the net as
a polynomial on each knot-span patch, its partials by Horner's scheme per point) against its de Boor path (scipy's compiled de Boor, bit for bit the einsum definition,
test_jets_cm.py) and OCC's getDN: seeded random nets of degrees 1-3, rational or not,
with interior knots of every multiplicity (C^0 .. C^(p-1) lines), at random points, at the
knots and outside the domain (both paths extrapolate the end spans' polynomials)."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402

from freecad_polarfill.freecad import jet_eval  # noqa: E402
from freecad_polarfill.freecad.analytic import JET_ORDERS  # noqa: E402
from freecad_polarfill.freecad.jet_spline import FastSpline  # noqa: E402

V = FreeCAD.Vector


def _knots(rng, p, spans):
    """Increasing knots on [0, 1] (uneven) and multiplicities: ends p + 1, interior
    1 .. p (C^(p-1) .. C^0)."""
    inner = np.sort(rng.uniform(0.05, 0.95, spans - 1))
    knots = [0.0] + inner.tolist() + [1.0]
    mults = [p + 1] + rng.integers(1, p + 1, spans - 1).tolist() + [p + 1]
    return knots, mults


def _random_surface(seed, pu, pv, rational):
    rng = np.random.default_rng(seed)
    ku, mu = _knots(rng, pu, int(rng.integers(1, 5)))
    kv, mv = _knots(rng, pv, int(rng.integers(1, 5)))
    nu, nv = sum(mu) - pu - 1, sum(mv) - pv - 1
    z = rng.uniform(-2.0, 2.0, (nu, nv))
    pts = [[V(3.0 * i + rng.uniform(-0.5, 0.5), 2.0 * j, float(z[i, j])) for j in range(nv)]
           for i in range(nu)]
    s = Part.BSplineSurface()
    args = (pts, mu, mv, ku, kv, False, False, pu, pv)
    if rational:
        s.buildFromPolesMultsKnots(*args, rng.uniform(0.4, 2.5, (nu, nv)).tolist())
    else:
        s.buildFromPolesMultsKnots(*args)
    return s


def _points(rng, s, m):
    """Random (u, v) on [-0.2, 1.2]^2 (outside the domain too), the first rows on the
    knots of u and of v."""
    uv = rng.uniform(-0.2, 1.2, (m, 2))
    ku, kv = s.getUKnots(), s.getVKnots()
    uv[:len(ku), 0] = ku
    uv[len(ku):len(ku) + len(kv), 1] = kv
    return uv


CASES = [(seed, pu, pv, rational) for seed, (pu, pv) in enumerate(
    [(1, 1), (1, 3), (2, 2), (2, 3), (3, 1), (3, 3), (3, 2), (2, 1)]) for rational in (False, True)]


@pytest.mark.parametrize("seed,pu,pv,rational", CASES)
def test_patch_path_is_de_boor_and_occ(seed, pu, pv, rational):
    s = _random_surface(seed, pu, pv, rational)
    ev = jet_eval._NetEvaluator(s)
    assert ev.patches is not None and ev.rational == rational
    rng = np.random.default_rng(100 + seed)
    uv = _points(rng, s, 401)
    inside = ((uv >= 0.0) & (uv <= 1.0)).all(axis=1)
    for order in (0, 1, 2):
        jets = (1, 3, 6)[order]
        u, v = ev._uv_rows(uv)
        fast, ref = ev._hom_patches(u, v, order, jets), ev._hom_deboor(u, v, order, jets)
        assert fast.shape == ref.shape == (jets, ev.width, 401)
        zero = [k > pu or l > pv for k, l in JET_ORDERS[:jets]]
        assert not fast[zero].any() and not ref[zero].any()       # above the degree
        scale = np.abs(ref).max(axis=(1, 2))                  # per partial
        assert (scale[np.logical_not(zero)] > 0.1).all()
        err = np.abs(fast - ref).max(axis=(1, 2)) / np.maximum(scale, 1.0)
        assert (err <= 1e-13).all(), (order, err)
        got = ev.cm(uv, order)                                # the quotient, in the domain
        patches, ev.patches = ev.patches, None
        want = ev.cm(uv, order)
        ev.patches = patches
        assert got.flags.c_contiguous and got.shape == (jets, 3, 401)
        err = np.abs(got - want)[:, :, inside].max(axis=(1, 2)) / np.maximum(
            np.abs(want)[:, :, inside].max(axis=(1, 2)), 1.0)
        assert (err <= 1e-12).all(), (order, err)
    jets = ev(uv[:30])
    for (u, v), jet in zip(uv[:30], jets):
        if not (0.0 <= u <= 1.0 and 0.0 <= v <= 1.0):
            continue
        occ = np.array([tuple(s.value(u, v))] + [tuple(s.getDN(u, v, k, l))
                                                 for k, l in JET_ORDERS[1:]])
        assert np.abs(jet - occ).max() <= 1e-10 * max(1.0, np.abs(occ).max())


def test_span_taylor_is_the_basis():
    """The Taylor forms of the basis on each span (uneven knots, a double knot) give
    scipy's basis functions and their derivatives to 1e-14 inside the span."""
    t = np.array([0, 0, 0, 0, 0.13, 0.4, 0.4, 0.71, 1, 1, 1, 1.0])
    p, n = 3, t.size - 4
    starts, c = jet_eval._span_taylor(t, p, n)
    assert np.array_equal(starts, [0.0, 0.13, 0.4, 0.71])            # the empty span dropped
    basis = FastSpline(t, np.eye(n), p)
    rng = np.random.default_rng(5)
    for s, (a, b) in enumerate(zip(starts, [0.13, 0.4, 0.71, 1.0])):
        x = rng.uniform(a, b, 23)
        powers = (x - a)[:, None] ** np.arange(p + 1)                   # (23, p + 1)
        for k in range(p + 1):
            ck = c[s, k:] * np.array([np.prod(np.arange(i + 1.0, i + k + 1))
                                      for i in range(p + 1 - k)])[:, None]
            got = powers[:, :p + 1 - k].dot(ck)
            assert np.abs(got - basis(x, k)).max() <= 1e-14 * max(1.0, np.abs(ck).max())


@pytest.mark.parametrize("rational", [False, True])
def test_patch_path_is_pointwise(rational):
    """A point's jets do not depend on the other points of the call: subsets, single
    points, reversed and repeated points and order 0 / 1 give the same numbers bit for bit
    (the fitted jets stack sides and reuse evaluations on that promise)."""
    s = _random_surface(5, 3, 2, rational)
    ev = jet_eval._NetEvaluator(s)
    rng = np.random.default_rng(9)
    uv = _points(rng, s, 157)
    full = ev.cm(uv)
    for sub in (slice(0, 1), slice(3, 4), slice(5, 60), slice(None, None, -1), [7, 7, 2, 7]):
        assert np.array_equal(ev.cm(uv[sub]), full[:, :, sub])
    for order in (0, 1):
        got = ev.cm(uv, order)
        assert np.array_equal(got, full[:got.shape[0]])
        assert np.array_equal(ev.cm(uv[4:5], order), full[:got.shape[0], :, 4:5])


def test_high_degree_takes_de_boor():
    """Above PATCH_MAX_DEGREE the net is evaluated by scipy's de Boor (no patches)."""
    s = _random_surface(1, 3, 3, False)
    s.increaseDegree(jet_eval.PATCH_MAX_DEGREE + 1, 3)
    ev = jet_eval._NetEvaluator(s)
    assert ev.patches is None and ev.degrees == (4, 3)
    u, v = 0.37, 0.61
    occ = np.array([tuple(s.value(u, v))] + [tuple(s.getDN(u, v, k, l)) for k, l in JET_ORDERS[1:]])
    assert np.abs(ev(np.array([[u, v]]))[0] - occ).max() <= 1e-10 * np.abs(occ).max()
