"""The jets' shared and stacked evaluations (issue #3: fitted jets in a few milliseconds)
give the numbers of the one-at-a-time ones, bit for bit."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402

import _hole_shapes as hs  # noqa: E402
from freecad_polarfill.freecad import (analytic, holes, jet_fit, jet_prior,  # noqa: E402
                                      jet_sample, jets)
from freecad_polarfill.nurbs.tolerances import FIT_RTOL  # noqa: E402
from freecad_polarfill.freecad.jet_edge import EdgeCurve  # noqa: E402
from freecad_polarfill.freecad.jet_spline import FastSpline  # noqa: E402


def _surfaces():
    rng = np.random.default_rng(7)
    sphere, cyl, cone, torus = Part.Sphere(), Part.Cylinder(), Part.Cone(), Part.Toroid()
    sphere.Radius, cyl.Radius, torus.MajorRadius, torus.MinorRadius = 2.5, 1.5, 4.0, 1.0
    plane = Part.Plane(FreeCAD.Vector(*rng.normal(size=3)), FreeCAD.Vector(*rng.normal(size=3)))
    return [sphere, cyl, cone, torus, plane]


@pytest.mark.parametrize("k", range(5))
def test_analytic_order_zero_is_the_point_of_the_full_jets(k):
    """Analytic.jets(uv, 0) (the follow check's S only, no einsum) is bit for bit the S
    of the order-1 and order-2 jets, and the surface's own value."""
    surface = _surfaces()[k]
    rng = np.random.default_rng(11 + k)
    uv = rng.uniform(-3.0, 3.0, (4000, 2))
    ev = analytic.Analytic.of(surface)
    s0 = ev.jets(uv, 0)
    assert s0.shape == (uv.shape[0], 1, 3)
    assert np.array_equal(s0[:, 0], ev.jets(uv, 1)[:, 0])
    assert np.array_equal(s0[:, 0], ev.jets(uv, 2)[:, 0])
    ref = np.array([tuple(surface.value(float(u), float(v))) for u, v in uv[:50]])
    assert np.abs(s0[:50, 0] - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max())


def test_stacked_edge_points_are_each_curves_points():
    """EdgeCurve.points_stacked (the circles of the follow check in one closed form) is bit
    for bit the curves' own points, in their order, with lines and B-splines mixed in."""
    rng = np.random.default_rng(5)
    edges = []
    for _ in range(4):
        circle = Part.Circle(FreeCAD.Vector(*rng.normal(size=3)),
                             FreeCAD.Vector(*rng.normal(size=3)), float(rng.uniform(0.5, 3.0)))
        edges.append(Part.Edge(circle, 0.2, 2.5))
    edges.insert(2, Part.Edge(Part.LineSegment(FreeCAD.Vector(0, 0, 0), FreeCAD.Vector(1, 2, 3))))
    spline = Part.BSplineCurve()
    spline.interpolate([FreeCAD.Vector(*p) for p in rng.normal(size=(6, 3))])
    edges.append(spline.toShape())
    curves = [EdgeCurve.of(e) for e in edges]
    assert [c.kind for c in curves].count("circle") == 4 and None not in curves
    ts = [rng.uniform(*e.ParameterRange, size=int(rng.integers(1, 70))) for e in edges]
    got = EdgeCurve.points_stacked(curves, ts)
    assert np.array_equal(got, np.concatenate([c.points(t) for c, t in zip(curves, ts)]))
    one = EdgeCurve.points_stacked(curves[:1], ts[:1])
    assert np.array_equal(one, curves[0].points(ts[0]))


def test_fast_spline_still_rejects_bad_knots():
    """FastSpline's cheaper check (sorted knots with finite ends) still hands NaN, unsorted
    and too short knot vectors to scipy's ValueError."""
    coef = np.ones((4, 2))
    for knots in ([0, 0, 0, 0, np.nan, 1, 1, 1], [0, 0, 0, 0.6, 0.4, 1, 1, 1],
                  [0, 0, 0, 0, 1, 1, 1, np.inf], [0, 0, 1, 1]):
        with pytest.raises(ValueError):
            FastSpline(np.array(knots, dtype=float), coef, 3)
    good = FastSpline(np.array([0, 0, 0, 0, 1, 1, 1, 1], dtype=float), coef, 3)
    assert np.array_equal(good(np.array([0.0, 0.5, 1.0])), np.ones((3, 2)))


def _sides(hole):
    return [(s.C.knots, s.C.cpw, s.D.cpw, s.E.cpw, s.fit_error) for s in hole.sides]


def _unshared_first_grids(samplers, fit_rtol=FIT_RTOL):
    """jets._first_grids without the sharing: fresh knots and grid per side (with the
    prior knots of jet_prior where they apply)."""
    knots = [jet_fit._fit_knots(jet_fit.FIRST_SPANS, sm.breaks()) for sm in samplers]
    if jet_prior.PRIOR_KNOTS:
        knots = jet_prior.prior_knots(samplers, knots, fit_rtol)
    return knots, [jet_fit._grid(kn) for kn in knots]


@pytest.mark.parametrize("make, shared", [
    (lambda: holes.find_holes(hs.sphere_ngon_shell(6))[0], True),
    (lambda: hs.bench_hole("ellipsoid_hole"), False)])
def test_shared_first_grids_change_no_bit(make, shared, monkeypatch):
    """Sides with the same breaks share their first knots and grid (jets._first_grids: one
    design-row call for them), yet the hole's jets are bit for bit those with a fresh
    knot vector and grid per side (the ellipsoid's sides, all different, and its second
    round), and no two sides' curves share a knot array."""
    pairs = make()
    hole = jets.engine_hole(pairs)
    with monkeypatch.context() as m:
        m.setattr(jets, "_first_grids", _unshared_first_grids)
        ref = jets.engine_hole(pairs)
    for got, want in zip(_sides(hole), _sides(ref)):
        for a, b in zip(got, want):
            assert np.array_equal(a, b)
    knots = [s.C.knots for s in hole.sides]
    assert all(not np.shares_memory(a, b) for i, a in enumerate(knots) for b in knots[i + 1:])
    cache = {}
    samplers = [jet_sample._Sampler(p, 2, cache, p.pcurve()) for p in holes.order_hole(pairs)]
    first, grids = jets._first_grids(samplers)
    keys = [tuple(sm.breaks()) for sm in samplers]
    assert (len(set(keys)) < len(keys)) == shared    # the hexagon's sides do share
    for i in range(len(samplers)):
        for j in range(len(samplers)):
            assert (first[i] is first[j]) == (keys[i] == keys[j])
            assert (grids[i] is grids[j]) == (keys[i] == keys[j])
        assert np.array_equal(first[i], _unshared_first_grids(samplers[i:i + 1])[0][0])


def test_stacked_check_errors_are_the_per_side_errors():
    """_Batch.stacked_errors (the fit loop's one reduceat) holds the per-side errors of
    fit, in order."""
    pairs = holes.find_holes(hs.sphere_ngon_shell(5))[0]
    cache = {}
    samplers = [jet_sample._Sampler(p, 2, cache, p.pcurve()) for p in holes.order_hole(pairs)]
    knots, xs = jets._first_grids(samplers)
    ys = jet_sample._sample_sides(samplers, xs)
    batch = jet_fit._Batch(knots)
    _, errs = batch.fit(xs, ys)
    stacked, offs = batch.stacked_errors()
    assert len(offs) == len(errs) + 1
    for i, e in enumerate(errs):
        assert np.array_equal(stacked[offs[i]:offs[i + 1]], e)
    worst = np.maximum.reduceat(stacked, offs[:-1])
    assert np.array_equal(worst, np.array([e.max(axis=0) for e in errs]))
