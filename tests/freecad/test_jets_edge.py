"""Fitted jets that follow the edge's 3D curve (freecad/jet_edge.py, jet_project.py), the
offset surface's knot lines, the two-round refinement and the ordering of ordered holes."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402
from FreeCAD import Vector as V  # noqa: E402

from bench import cases  # noqa: E402
from freecad_polarfill import api  # noqa: E402
from freecad_polarfill.freecad import (holes, jet_eval, jet_fit, jet_prior,  # noqa: E402
                                      jet_project, jet_sample, jets)
from freecad_polarfill.freecad.jet_edge import EdgeCurve  # noqa: E402
from freecad_polarfill.nurbs.tolerances import EDGE_FOLLOW_RTOL  # noqa: E402

import _hole_shapes as hs  # noqa: E402
import _robust_checks as rc  # noqa: E402

X = np.linspace(0.0, 1.0, 101)


def _inner(shape):
    return rc.inner_hole(shape)


def _vec(p):
    return np.array([p.x, p.y, p.z])


@pytest.mark.parametrize("name, follow", [("ellipsoid_hole", [True, True, True, False]),
                                          ("saddle_hole", [False] * 5),
                                          ("bumpy_hole", [False] * 6)])
def test_fitted_c_lies_on_the_edge_and_the_fill_meets_it(name, follow):
    """Sides whose pcurve image is more than EDGE_FOLLOW_RTOL x size off the 3D edge
    (ellipsoid: 3.2e-7, 1.5e-7, 5.8e-7 x size; not its fourth side, 8.7e-9) follow the
    edge: C within 1e-7 of it (measured 4.6e-8: the 3D curve's own distance from the
    surface).  The others keep the pcurve (saddle and bumpy: at most 3.6e-8 and 5.2e-8 x
    size off).  The polar fill's G0 is <= 1e-7 x size (issue 4; the ellipsoid's was
    3.5e-7 x size with the pcurves)."""
    pairs = holes.order_hole(_inner(getattr(cases, name)().shape))
    hole = jets.engine_hole(pairs)
    size = pairs[0].hole_size
    got = []
    for side, pair in zip(hole.sides, pairs):
        sm = jet_sample._Sampler(pair, 2)
        got.append(sm.edge3d is not None)
        t = sm.edge_param(X)[0]
        gamma = np.array([_vec(pair.edge.valueAt(float(x))) for x in t])
        off = np.linalg.norm(side.C(X) - gamma, axis=1).max()
        assert off < (1e-7 if got[-1] else 1.5 * EDGE_FOLLOW_RTOL * size), (side.name, off)
    assert got == follow
    r = api.fill_hole(pairs, method="polar", samples=rc.SAMPLES)
    assert r.report["g0_max"] <= 1e-7 * r.report["size"], r.report["g0_max"]


def test_pcurve_image_alone_misses_the_ellipsoid_edge(monkeypatch):
    """Without the 3D curve the same jets are 1e-6 .. 5e-6 off the edges (what G0 was)."""
    monkeypatch.setattr(jet_sample, "USE_EDGE_CURVE", False)
    pairs = holes.order_hole(_inner(cases.ellipsoid_hole().shape))
    hole = jets.engine_hole(pairs)
    worst = 0.0
    for side, pair in zip(hole.sides, pairs):
        sm = jet_sample._Sampler(pair, 2)
        t = sm.edge_param(X)[0]
        gamma = np.array([_vec(pair.edge.valueAt(float(x))) for x in t])
        worst = max(worst, np.linalg.norm(side.C(X) - gamma, axis=1).max())
    assert worst > 1e-6


def test_foot_point_jets_are_the_chain_rule_at_occ_projections():
    """D, E at x against Part: uv = Surface.parameter(Gamma(t)), uv' from Gamma' through the
    first fundamental form, D = S_u d_u + S_v d_v with d = (-v', u'), E by the chain rule."""
    pairs = holes.order_hole(_inner(cases.ellipsoid_hole().shape))
    hole = jets.engine_hole(pairs)
    followed = 0
    for side, pair in zip(hole.sides, pairs):
        sm = jet_sample._Sampler(pair, 2)
        if sm.edge3d is None:
            continue
        followed += 1
        s = pair.face.Surface
        scale = np.abs(side.D(X)).max(), np.abs(side.E(X)).max()
        for x in X[5:-5:9]:
            t, dt = (float(v[0]) for v in sm.edge_param([x]))
            g, g1 = pair.edge.valueAt(t), pair.edge.derivative1At(t) * dt
            u, v = s.parameter(g)
            su, sv = _vec(s.getDN(u, v, 1, 0)), _vec(s.getDN(u, v, 0, 1))
            jac = np.column_stack([su, sv])
            du = np.linalg.solve(jac.T @ jac, jac.T @ _vec(g1))
            d = np.array([-du[1], du[0]])
            d_ref = su * d[0] + sv * d[1]
            d_got = side.D([x])[0]
            d_ref *= np.sign(d_ref.dot(d_got))
            e_ref = (_vec(s.getDN(u, v, 2, 0)) * d[0] ** 2 + 2 * _vec(s.getDN(u, v, 1, 1))
                     * d[0] * d[1] + _vec(s.getDN(u, v, 0, 2)) * d[1] ** 2)
            if sm.geodesic:                               # the normal part only
                n = np.cross(su, sv) / np.linalg.norm(np.cross(su, sv))
                e_ref = e_ref.dot(n) * n
            assert np.linalg.norm(d_got - d_ref) < 1e-6 * scale[0], (side.name, x)
            assert np.linalg.norm(side.E([x])[0] - e_ref) < 1e-6 * scale[1], (side.name, x)
    assert followed == 3


def test_foot_points_converge_from_a_perturbed_start():
    """Gauss-Newton from uv 1e-3 off: foot points within 1e-12 of the target's own uv."""
    face = hs.bspline_face(5)
    ev = jet_eval._surface_evaluator(face)
    u0, u1, v0, v1 = face.Surface.bounds()
    rng = np.random.default_rng(2)
    uv = np.column_stack([rng.uniform(u0 + 0.1, u1 - 0.1, 30), rng.uniform(v0 + 0.1, v1 - 0.1, 30)])
    target = ev(uv)[:, 0]
    got, jets_at, moved, start = jet_project.foot_points(ev, uv + rng.normal(0, 1e-3, uv.shape),
                                                         target, np.ones(30))
    assert 0 < start.min() and start.max() < 1e-1
    assert np.abs(got - uv).max() < 1e-10
    assert np.linalg.norm(jets_at[:, 0] - target, axis=1).max() < 1e-12
    assert np.all(moved == 0.0)


@pytest.mark.parametrize("make", [
    lambda: Part.makeLine(V(1, 2, 3), V(4, -1, 2)),
    lambda: Part.makeCircle(2.0, V(1, 0, 0), V(0.3, 0.4, 1.0), 20, 200),
    lambda: _inner(cases.ellipsoid_hole().shape)[0][0],
], ids=["line", "circle", "bspline"])
def test_edge_curve_evaluation_matches_part(make):
    edge = make()
    crv = EdgeCurve.of(edge)
    assert crv is not None
    a, b = edge.ParameterRange
    t = np.linspace(a, b, 17)
    pts, der = crv.evaluate(t)
    ref = np.array([_vec(edge.valueAt(float(x))) for x in t])
    dref = np.array([_vec(edge.derivative1At(float(x))) for x in t])
    assert np.abs(pts - ref).max() < 1e-12 * max(edge.Length, 1.0)
    assert np.abs(der - dref).max() < 1e-9 * np.abs(dref).max()


def test_transformed_bspline_square_jets_follow_the_3d_curve():
    """transformGeometry leaves C^0 knots in the pcurves (multiplicity 8 of degree 8): D from
    the pcurve's derivative jumps there and could not be fitted (singular system); the 3D
    curves are smooth there, and the jets following them fit to the tolerance."""
    m = FreeCAD.Matrix()
    pairs = holes.order_hole(_inner(hs.bspline_ngon_shell(4).transformGeometry(m)))
    kinks = [k for p in pairs for k in p.pcurve()[0].getMultiplicities()[1:-1]
             if k >= p.pcurve()[0].Degree]
    assert kinks                                       # the case still has C^0 pcurves
    hole = jets.engine_hole(pairs)
    for side, pair in zip(hole.sides, pairs):
        sm = jet_sample._Sampler(pair, 2)
        assert sm.edge3d is not None
        scale = [np.ptp(side.C(X), axis=0).max(), np.abs(side.D(X)).max()]
        assert side.fit_error[0] <= 1e-7 * scale[0] and side.fit_error[1] <= 1e-7 * scale[1]


def test_offset_surface_has_its_basis_knot_lines():
    """An OffsetSurface of a bicubic sheet: the basis's simple knots are C^1 lines of the
    offset (E jumps there), so its sides take the geodesic E and fit (E error measured
    7e-8 vs tolerance ~4e-7; it was 0.066 without the lines)."""
    import test_robustness_faces as rf
    shape = rf.offset_sheet()
    pairs = holes.order_hole(_inner(shape))
    face = pairs[0].face
    assert isinstance(face.Surface, Part.OffsetSurface)
    lines = jet_eval._surface_breaks(face)
    basis = face.Surface.BasisSurface
    assert len(lines) == len(basis.getUKnots()) + len(basis.getVKnots()) - 4
    assert all(k == basis.UDegree - 2 for _, _, k in lines)          # simple knots: C^1
    hole = jets.engine_hole(pairs)
    for side, pair in zip(hole.sides, pairs):
        sm = jet_sample._Sampler(pair, 2)
        assert sm.geodesic
        e = side.E(X)
        tol = 1e-7 * (np.abs(e).max() + np.abs(side.D(X)).max() ** 2 / np.ptp(side.C(X), axis=0).max())
        assert side.fit_error[2] <= 2 * tol, (side.name, side.fit_error)


def _rounds(monkeypatch, pairs):
    count = []
    real = jets._Batch.fit

    def fit(self, xs, ys, *columns):
        count.append(len(xs))
        return real(self, xs, ys, *columns)
    monkeypatch.setattr(jets._Batch, "fit", fit)
    jets.engine_hole(pairs)
    return count


def test_refinement_takes_two_rounds(monkeypatch):
    """The nested refinement (jet_fit.NESTED_REFINE: failing intervals cut in parts from
    the h^3 law measured on OCC's intersection curves) fits the B-spline hexagon and the
    ellipsoid in two rounds, the second evaluating only the new samples (under a third
    of the first round's); re-placing all knots (the h^6 law) took three on the hexagon,
    every round sampled anew.  (Without the prior knots of jet_prior, which make
    both fit in one round: test_prior_knots_fit_in_one_round.)"""
    hexagon = [h for h in holes.find_holes(hs.bspline_ngon_shell(6)) if len(h) >= 6][0]
    ellipsoid = holes.find_holes(cases.ellipsoid_hole().shape)[0]
    monkeypatch.setattr(jet_prior, "PRIOR_KNOTS", False)
    with monkeypatch.context() as m:
        m.setattr(jet_fit, "NESTED_REFINE", False)
        assert len(_rounds(m, hexagon)) == 3
    real_sample = jets._sample_sides
    for pairs in (hexagon, ellipsoid):
        sampled, fitted, real_fit = [], [], jets._Batch.fit
        with monkeypatch.context() as m:
            m.setattr(jets, "_sample_sides", lambda sms, xs: sampled.append(
                sum(x.size for x in xs)) or real_sample(sms, xs))
            m.setattr(jets._Batch, "fit",
                      lambda self, xs, ys, *a: fitted.append(len(xs))
                      or real_fit(self, xs, ys, *a))
            hole = jets.engine_hole(pairs)
        assert len(fitted) == 2, fitted
        assert len(sampled) == 2 and sampled[1] < sampled[0] / 3, sampled
        for side in hole.sides:
            scale = [np.ptp(side.C(X), axis=0).max(), np.abs(side.D(X)).max()]
            assert side.fit_error[0] <= 1e-7 * scale[0] and side.fit_error[1] <= 1e-7 * scale[1]


def test_ordering_an_ordered_hole_classifies_nothing(monkeypatch):
    """Pairs from find_holes carry their edge senses: ordering them again (engine_hole
    does) gives the same loop without a face classification."""
    pairs = holes.find_holes(hs.sphere_ngon_shell(5))[0]
    calls = []
    real = holes.edge_sense
    monkeypatch.setattr(holes, "edge_sense", lambda *a, **k: calls.append(1) or real(*a, **k))
    again = holes.order_hole(pairs)
    assert not calls
    assert [(p.edge_name, p.sense, p.flipped) for p in again] == \
        [(p.edge_name, p.sense, p.flipped) for p in pairs]
    mixed = [(p.edge.reversed(), p.face) for p in pairs[::-1]]        # plain tuples: classified
    fresh = holes.order_hole(mixed)
    assert calls
    assert len(fresh) == len(pairs)


@pytest.mark.parametrize("name", ["ellipsoid_hole", "bumpy_hole", "saddle_hole"])
def test_batched_setup_equals_one_side_at_a_time(name):
    """setup_samplers (the follow checks and knot-line crossings of all sides, one surface
    call per face) decides as the per-side setup does, bit for bit: which sides follow their
    3D curve, the breaks (crossings located on the foot points), the geodesic E and the
    samples (the evaluators and foot points are pointwise)."""
    pairs = holes.order_hole(_inner(getattr(cases, name)().shape))
    one = [jet_sample._Sampler(pair, 2) for pair in pairs]
    cache = {}
    batch = jet_sample.setup_samplers([jet_sample._Sampler(pair, 2, cache, setup=False)
                                       for pair in pairs])
    assert any(sm.lines or sm.edge3d is not None for sm in one)     # the case exercises it
    for a, b in zip(one, batch):
        assert (a.edge3d is None) == (b.edge3d is None)
        assert a.breaks() == b.breaks() and a.geodesic == b.geodesic
        assert np.array_equal(a(X), b(X))
