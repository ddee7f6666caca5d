"""Boundary jets (freecad/jets.py) against the neighbour surfaces' own derivatives."""
import os
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import Part  # noqa: E402
from FreeCAD import Vector as V  # noqa: E402

from freecad_polarfill.errors import PolarFillError  # noqa: E402
from freecad_polarfill.freecad import holes, jets  # noqa: E402

import _hole_shapes as hs  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

T = np.linspace(0.0, 1.0, 13)


def _surface_jet(s, u, v):
    return [np.array(tuple(s.value(u, v)))] + [np.array(tuple(s.getDN(u, v, k, l)))
                                                for k, l in ((1, 0), (0, 1), (2, 0), (1, 1), (0, 2))]


def invariants(side, face):
    """Max over samples of: distance of C to S, |D.n|/|D|, G2 residual, min orientation.

    G2 residual: |E.n - II(D, D)| / max(|II(D, D)|, |D|^2 / size), II from S's getDN
    (D = a S_u + b S_v, II(D, D) = a^2 L + 2ab M + b^2 N).  Orientation:
    (C' x D) . n_face / (|C'| |D|) (must be > 0: counter-clockwise, D into the hole).
    """
    s = face.Surface
    c, d, e = side.C.evaluate(T, 1), side.D(T), side.E(T)
    size = max(np.ptp(side.C(np.linspace(0, 1, 33)), axis=0).max(), 1e-9)
    out = []
    for i in range(T.size):
        u, v = s.parameter(V(*c[i, 0]))
        p, su, sv, suu, suv, svv = _surface_jet(s, u, v)
        n = np.cross(su, sv)
        n /= np.linalg.norm(n)
        ab = np.linalg.lstsq(np.stack([su, sv], 1), d[i], rcond=None)[0]
        ii = ab[0] ** 2 * suu.dot(n) + 2 * ab[0] * ab[1] * suv.dot(n) + ab[1] ** 2 * svv.dot(n)
        dn = np.linalg.norm(d[i])
        nf = np.array(tuple(face.normalAt(u, v)))
        out.append([np.linalg.norm(p - c[i, 0]) / size, abs(d[i].dot(n)) / dn,
                    abs(e[i].dot(n) - ii) / max(abs(ii), dn ** 2 / size),
                    -np.cross(c[i, 1], d[i]).dot(nf) / (np.linalg.norm(c[i, 1]) * dn)])
    out = np.array(out)
    return out[:, 0].max(), out[:, 1].max(), out[:, 2].max(), -out[:, 3].max()


def _hole(shape_or_face, k=0):
    shape = shape_or_face if shape_or_face.ShapeType != "Face" else Part.Shell([shape_or_face])
    return holes.find_holes(shape)[k]


EXACT_CASES = {
    "fillet_cylinders": lambda: _hole(hs.fillet_corner_shell()),
    "sphere_latitude": lambda: _hole(hs.sphere_cap_shell()),
    "cylinder_trimmed": lambda: _hole(hs.trimmed_cylinder()),
    "cone_top": lambda: _hole(hs.cone_face(), 0),
    "cone_bottom": lambda: _hole(hs.cone_face(), 1),
    "torus_meridian": lambda: _hole(hs.torus_patch()),
    "bspline": lambda: _hole(hs.bspline_face(1)),
    "bspline_rational": lambda: _hole(hs.bspline_face(2, rational=True)),
}

FIT_CASES = {
    "plane_triangle": lambda: _hole(hs.plane_triangle()),
    "sphere_oblique": lambda: _hole(hs.oblique_sphere_face()),
    "sphere_pentagon": lambda: _hole(hs.sphere_ngon_shell(5)),
    "bspline_trimmed": lambda: _hole(hs.bspline_trimmed_face(4), 1),
}


@pytest.mark.parametrize("name", sorted(EXACT_CASES))
def test_exact_jets_match_the_neighbour(name):
    pairs = EXACT_CASES[name]()
    hole = jets.engine_hole(pairs)
    assert [s.exact for s in hole.sides] == [True] * len(pairs)
    for side, pair in zip(hole.sides, pairs):
        g0, g1, g2, orient = invariants(side, pair.face)
        assert g0 < 1e-9 and g1 < 1e-9 and g2 < 1e-9, (side.name, g0, g1, g2)
        assert orient > 0.05, side.name
        assert np.all(side.fit_error == 0)


@pytest.mark.parametrize("rational", [False, True])
def test_bspline_iso_jets_are_the_partial_derivatives(rational):
    """On a B-spline face C, D, E are S, +-S_x, S_xx across the edge (same parameters)."""
    face = hs.bspline_face(7, rational)
    pairs = _hole(face)
    hole = jets.engine_hole(pairs)
    s = face.Surface
    u0, u1, v0, v1 = s.bounds()
    for side in hole.sides:
        c, d, e = side.C(T), side.D(T), side.E(T)
        uv = np.array([s.parameter(V(*p)) for p in c])
        across = 0 if np.ptp(uv[:, 0]) < 1e-9 else 1         # the fixed parameter
        assert np.ptp(uv[:, across]) < 1e-9
        for i, (u, v) in enumerate(uv):
            p, su, sv, suu, _, svv = _surface_jet(s, u, v)
            first, second = (su, suu) if across == 0 else (sv, svv)
            sign = np.sign(first.dot(d[i]))
            scale = np.linalg.norm(first)
            assert np.linalg.norm(c[i] - p) < 1e-9 * 8
            assert np.linalg.norm(d[i] - sign * first) < 1e-9 * scale
            assert np.linalg.norm(e[i] - second) < 1e-9 * max(np.linalg.norm(second), scale)


@pytest.mark.parametrize("name", sorted(FIT_CASES))
def test_fitted_jets_match_the_chain_rule(name):
    """Fitted jets against S(pcurve(t(x))), the transversal d = (-v', u') t'(x) and the
    chain rule; t(x) is the sampler's edge parameter (affine, or the arc-length-like
    map of a B-spline pcurve with knots: checked in test_jets_arclength.py)."""
    pairs = FIT_CASES[name]()
    hole = jets.engine_hole(pairs)
    assert not any(s.exact for s in hole.sides)
    for side, pair in zip(hole.sides, pairs):
        pc, a, b = pair.face.curveOnSurface(pair.edge)
        sampler = jets._Sampler(pair, 2)
        h = 1e-5 * (b - a)
        scale = np.array([np.ptp(side.C(T), axis=0).max(), np.abs(side.D(T)).max(),
                          np.abs(side.E(T)).max() + np.abs(side.D(T)).max() ** 2])
        worst = np.zeros(3)
        for x in T[1:-1]:
            tau, dtau = (float(v[0]) for v in sampler.edge_param([x]))
            q0, q1, q2 = pc.value(tau), pc.value(tau + h), pc.value(tau - h)
            du = np.array([(q1.x - q2.x), (q1.y - q2.y)]) / (2 * h) * dtau
            dd = np.array([-du[1], du[0]])
            p, su, sv, suu, suv, svv = _surface_jet(pair.face.Surface, q0.x, q0.y)
            d_ref = su * dd[0] + sv * dd[1]
            d_got = side.D([x])[0]
            d_ref *= np.sign(d_ref.dot(d_got))
            e_ref = suu * dd[0] ** 2 + 2 * suv * dd[0] * dd[1] + svv * dd[1] ** 2
            got = [side.C([x])[0] - p, d_got - d_ref, side.E([x])[0] - e_ref]
            worst = np.maximum(worst, [np.linalg.norm(g) for g in got])
        assert np.all(worst <= 1e-5 * scale + 1e-12), (side.name, worst, scale)
        assert np.all(side.fit_error <= 1e-6 * scale + 1e-12)
        g0, g1, g2, orient = invariants(side, pair.face)
        assert g0 < 1e-6 and g1 < 1e-5 and g2 < 1e-4, (side.name, g0, g1, g2)
        assert orient > 0.05


def test_jets_do_not_depend_on_pair_order_or_edge_orientation():
    pairs = _hole(hs.fillet_corner_shell())
    rng = np.random.default_rng(5)
    mixed = [(e.reversed() if rng.uniform() < 0.5 else e, f) for e, f in pairs]
    mixed = [mixed[i] for i in rng.permutation(len(mixed))]
    a, b = jets.engine_hole(pairs), jets.engine_hole(mixed)
    starts = np.array([s.C([0.0])[0] for s in b.sides])
    for side in a.sides:
        k = int(np.argmin(np.linalg.norm(starts - side.C([0.0])[0], axis=1)))
        other = b.sides[k]
        for f in ("C", "D", "E"):
            assert np.abs(getattr(side, f)(T) - getattr(other, f)(T)).max() < 1e-12


def test_corner_angles_of_a_box_face_are_right_angles():
    box = Part.makeBox(3, 4, 5)
    hole = jets.engine_hole(holes.hole_from_face(box, "Face6"))
    rep = jets.corner_report(hole)
    assert hole.n == 4
    assert np.allclose(rep["corner_angles_deg"], 90.0, atol=1e-9)
    assert max(rep["corner_gaps"]) < 1e-12
    assert rep["jets_exact"] == [True] * 4


def test_fillet_corner_angles_vanish():
    hole = jets.engine_hole(_hole(hs.fillet_corner_shell()))
    assert jets.corner_report(hole)["corner_angle_max_deg"] < 1e-9


def test_continuity_one_has_no_second_derivative():
    hole = jets.engine_hole(_hole(hs.plane_triangle()), continuity=1)
    assert all(s.E is None for s in hole.sides)
    with pytest.raises(PolarFillError, match="continuity"):
        jets.engine_hole(_hole(hs.plane_triangle()), continuity=3)


@pytest.mark.parametrize("rational", [False, True])
def test_vectorised_surface_evaluator_matches_part(rational):
    """_NetEvaluator (scipy de Boor on the net + quotient rule) against Part's getDN."""
    face = hs.bspline_face(11, rational)
    s = face.Surface
    u0, u1, v0, v1 = s.bounds()
    rng = np.random.default_rng(11)
    uv = np.column_stack([rng.uniform(u0, u1, 20), rng.uniform(v0, v1, 20)])
    got = jets._surface_evaluator(face)(uv)
    for i, (u, v) in enumerate(uv):
        ref = np.array(_surface_jet(s, u, v))
        scale = np.abs(ref).max(axis=1, keepdims=True) + 1.0
        assert np.abs(got[i] - ref).max() / scale.max() < 1e-10, (i, got[i] - ref)


def test_ellipsoid_jets_are_g2_across_the_c1_equator():
    """OCC's rational ellipsoid is only C^1 at its equator (two 90-degree arcs), so
    the chain-rule E jumps there (tangentially); the sides crossing it take the
    geodesic E (normal part only), continuous, and both methods fill the hole."""
    from bench import cases
    from freecad_polarfill import api

    pairs = holes.find_holes(cases.ellipsoid_hole().shape)[0]
    hole = jets.engine_hole(pairs)
    assert hole.n == 4 and not any(s.exact for s in hole.sides)
    crossing = 0
    for side, pair in zip(hole.sides, pairs):
        g0, g1, g2, orient = invariants(side, pair.face)
        assert g0 < 1e-6 and g1 < 1e-5 and g2 < 1e-4, (side.name, g0, g1, g2)
        assert orient > 0.05
        sampler = jets._Sampler(pair, 2)
        if not sampler.geodesic:
            continue
        crossing += 1
        e = side.E(T)
        nrm = side.normal(T)
        tangential = e - np.einsum("md,md->m", e, nrm)[:, None] * nrm
        assert np.abs(tangential).max() < 1e-5 * np.abs(e).max()
        xb = [x for x, k in sampler.breaks() if k < 0]
        assert xb
        y = sampler(np.concatenate([np.subtract(xb, 1e-9), np.add(xb, 1e-9)]))
        jump = np.abs(y[:len(xb), 6:9] - y[len(xb):, 6:9]).max()
        assert jump < 1e-6 * np.abs(e).max(), jump
    assert crossing == 2
    polar = api.fill_hole(pairs, method="polar")
    assert polar.report["g1_max_deg"] < 1e-3 and polar.report["g2_max_rel"] < 5e-3, polar.report
    coons = api.fill_hole(pairs, method="coons")
    assert coons.report["g0_max"] < 1e-4 and coons.report["g1_max_deg"] < 0.5, coons.report


def _fit_inputs(seed=3):
    """Knots, grids and smooth sample data of three sides (different knot counts and breaks)."""
    rng = np.random.default_rng(seed)
    knots = [jets._fit_knots(12, []), jets._fit_knots(9, [(0.4, 0)]),
             jets._fit_knots(15, [(0.3, 2), (0.7, -1)])]
    xs = [jets._grid(k) for k in knots]
    freq = rng.uniform(1.0, 3.0, (3, 9))
    phase = rng.uniform(0.0, np.pi, (3, 9))
    ys = [np.sin(freq[i] * x[:, None] + phase[i]) for i, x in enumerate(xs)]
    return knots, xs, ys


def test_batched_fit_is_the_constrained_least_squares_fit_of_each_side():
    """One banded solve for all sides = per side, dense lstsq with both ends interpolated."""
    from scipy.interpolate import BSpline

    knots, xs, ys = _fit_inputs()
    coefs, errs = jets._Batch(knots).fit(xs, ys)
    for kn, x, y, coef, err in zip(knots, xs, ys, coefs, errs):
        n = kn.size - jets.FIT_DEGREE - 1
        basis = BSpline(kn, np.eye(n), jets.FIT_DEGREE)
        a = basis(x[0::2])
        ref = np.empty((n, 9))
        ref[0], ref[-1] = y[0], y[-1]
        rhs = y[0::2] - np.outer(a[:, 0], y[0]) - np.outer(a[:, -1], y[-1])
        ref[1:-1] = np.linalg.lstsq(a[:, 1:-1], rhs, rcond=None)[0]
        assert coef.shape == (n, 9)
        assert np.abs(coef - ref).max() < 1e-9 * np.abs(ref).max()
        # the check rows: the sub-steps CHECK_SUBSTEPS of each knot interval's 12
        check = np.zeros(x.size, dtype=bool)
        check[:-1].reshape(-1, 12)[:, list(jets.jet_fit.CHECK_SUBSTEPS)] = True
        res = (basis(x[check]) @ ref - y[check]).reshape(-1, 3, 3)
        assert np.abs(err - np.linalg.norm(res, axis=2)).max() < 1e-9
        assert 0 < err.max() < 1e-3                          # a real fit, not an interpolation


def test_design_rows_match_scipy_design_matrix():
    from scipy.interpolate import BSpline

    knots = _fit_inputs()[0][2]
    z = np.sort(np.random.default_rng(4).uniform(0.0, 1.0, 50))
    data, base = jets._design_rows(z, knots)
    dense = np.zeros((z.size, knots.size - jets.FIT_DEGREE - 1))
    rows = np.arange(z.size)[:, None]
    dense[rows, base[:, None] + np.arange(jets.FIT_DEGREE + 1)] = data
    ref = BSpline.design_matrix(z, knots, jets.FIT_DEGREE).toarray()
    assert np.abs(dense - ref).max() < 1e-14


def test_fast_fit_curve_is_the_validated_curve():
    from freecad_polarfill.nurbs import Curve

    knots = jets._fit_knots(7, [(0.5, 1)])
    pts = np.random.default_rng(6).normal(size=(knots.size - jets.FIT_DEGREE - 1, 3))
    fast, ref = jets._fit_curve(knots, pts), Curve(jets.FIT_DEGREE, knots, pts)
    assert sorted(vars(fast)) == sorted(vars(ref))
    for key, value in vars(ref).items():
        assert np.array_equal(getattr(fast, key), value), key
    assert np.abs(fast.evaluate(T, 2) - ref.evaluate(T, 2)).max() == 0.0
