"""Work the fitted jets skip because its result is known (freecad/jet_sample.py,
jet_eval.py): the follow check of sides that cannot follow their 3D curve, the weight
column of a non-rational net.  Each shortcut gives the same numbers as the full path,
bit for bit."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402
from FreeCAD import Vector as V  # noqa: E402

from bench import cases  # noqa: E402
from freecad_polarfill.freecad import holes, jet_eval, jet_sample, jets  # noqa: E402
from freecad_polarfill.freecad.jet_spline import FastSpline  # noqa: E402
from freecad_polarfill.nurbs.tolerances import EDGE_FOLLOW_RTOL  # noqa: E402

import _hole_shapes as hs  # noqa: E402


def _arrays(hole):
    return [a for s in hole.sides for c in (s.C, s.D, s.E) if c is not None
            for a in (c.cpw, c.knots)]


def _fitted_samplers(pairs, continuity=2):
    cache, out = {}, []
    for pair in holes.order_hole(pairs):
        pcd = pair.pcurve()
        if jets._try_exact(pair, continuity, cache, pcd) is None:
            out.append(jet_sample._Sampler(pair, continuity, cache, pcd, setup=False))
    return out


def _always_candidate(self):
    return jet_sample.USE_EDGE_CURVE


HOLES = {"sphere_hexagon": lambda: holes.find_holes(hs.sphere_ngon_shell(6))[0],
         "sphere_3gon": lambda: holes.find_holes(cases.sphere_ngon(3).shape)[0],
         "ellipsoid": lambda: hs.bench_hole("ellipsoid_hole"),
         "bspline_hexagon": lambda: [p for p in holes.find_holes(hs.bspline_ngon_shell(6))
                                     if len(p) >= 6][0]}


@pytest.mark.parametrize("name", sorted(HOLES))
def test_skipped_follow_check_decides_as_the_full_check(name, monkeypatch):
    """A side whose follow tolerance (2 x the edge's) is below EDGE_FOLLOW_RTOL x the size
    and whose pcurve has no C^0 knot gets no 3D curve; the full check (every side a
    candidate) keeps exactly the curves the shortcut keeps, and the jets are the same."""
    pairs = HOLES[name]()
    short = _fitted_samplers(pairs)
    jet_sample.setup_samplers(short)
    got = jets.engine_hole(pairs)
    monkeypatch.setattr(jet_sample._Sampler, "_may_follow", _always_candidate)
    full = _fitted_samplers(pairs)
    assert all(sm.edge3d is not None for sm in full)
    jet_sample.setup_samplers(full)
    ref = jets.engine_hole(pairs)
    assert [sm.edge3d is None for sm in short] == [sm.edge3d is None for sm in full]
    assert all(np.array_equal(a, b) for a, b in zip(_arrays(got), _arrays(ref)))
    skipped = [sm.follow_tol <= EDGE_FOLLOW_RTOL * sm.size for sm in short]
    if name.startswith("sphere"):          # edge tolerance 1e-7, follow_tol 2e-7 < 2.2e-7..
        assert all(skipped)
    else:                                  # intersection edges: tolerance 5e-6
        assert not any(skipped)
    if name == "ellipsoid":                # three sides follow their 3D curve (G0)
        assert sum(sm.edge3d is not None for sm in short) == 3


def test_sides_that_cannot_follow_build_no_3d_curve(monkeypatch):
    """The shortcut does not read the edge's curve at all (EdgeCurve.of not called)."""
    pairs = HOLES["sphere_hexagon"]()
    calls = []
    real = jet_sample.EdgeCurve.of
    monkeypatch.setattr(jet_sample.EdgeCurve, "of",
                        classmethod(lambda cls, e, check=True: calls.append(e)
                                    or real.__func__(cls, e, check)))
    samplers = _fitted_samplers(pairs)
    assert len(samplers) == 7 and calls == []
    assert all(sm.edge3d is None for sm in samplers)


def test_pcurve_with_c0_knot_stays_a_candidate():
    """A C^0 knot of the pcurve keeps the side a candidate whatever the tolerances (its D
    would jump there without the 3D curve)."""
    sm = _fitted_samplers(HOLES["sphere_hexagon"]())[0]
    assert not sm._may_follow()
    sm.pcurve.breaks = lambda: [(0.5, 0)]
    assert sm._may_follow()
    sm.pcurve.breaks = lambda: [(0.5, 1)]
    sm.follow_tol = 1.01 * EDGE_FOLLOW_RTOL * sm.size
    assert sm._may_follow()


def _random_net(rational, seed=11):
    rng = np.random.default_rng(seed)
    pts = [[V(float(i), float(j), float(z)) for j, z in enumerate(row)]
           for i, row in enumerate(rng.uniform(-1, 1, (7, 6)))]
    s = Part.BSplineSurface()
    weights = rng.uniform(0.5, 2.0, (7, 6)).tolist() if rational else None
    args = (pts, [4, 1, 1, 1, 4], [4, 1, 1, 4], [0, 0.2, 0.5, 0.7, 1], [0, 0.3, 0.6, 1],
            False, False, 3, 3)
    s.buildFromPolesMultsKnots(*args, weights) if rational else s.buildFromPolesMultsKnots(*args)
    return s


def _homogeneous_reference(bs, uv):
    """S, S_u, S_v, S_uu, S_uv, S_vv from the 4-column homogeneous net (the evaluator
    before the shortcut), for a non-rational net: (m, 6, 3)."""
    pu, pv, ku, kv, pw = jet_eval._net(jet_eval._open_copy(bs))
    rows = FastSpline(ku, pw.reshape(pw.shape[0], -1), pu)
    basis = FastSpline(kv, np.eye(pw.shape[1]), pv)
    u, v = np.ascontiguousarray(uv[:, 0]), np.ascontiguousarray(uv[:, 1])
    out = np.empty((uv.shape[0], 6, 4))
    for i, (k, l) in enumerate(((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2))):
        np.einsum("mj,mjc->mc", basis(v, l), rows(u, k).reshape(uv.shape[0], -1, 4),
                  out=out[:, i])
    return out


def test_non_rational_net_drops_the_weight_column():
    """A non-rational net is evaluated on its points only (3 columns a pole, not 4): the same
    jets bit for bit as with the weights' column, within 1e-9 of Part's getDN; a rational
    net keeps its 4 columns and the quotient rule."""
    bs = _random_net(False)
    ev = jet_eval._NetEvaluator(bs)
    assert ev.width == 3 and not ev.rational
    rng = np.random.default_rng(2)
    uv = rng.uniform(0.0, 1.0, (57, 2))
    fast = ev(uv)                                # the patches' power forms (degree 3)
    ev.patches = None                            # the de Boor path: bit for bit
    got = ev(uv)
    ref = _homogeneous_reference(bs, uv)
    assert np.array_equal(got, ref[:, :, :3])
    assert np.abs(fast - got).max() <= 1e-13 * np.abs(got).max()
    # the column dropped: the weights' partition of unity (1 and 0 up to rounding), unused
    assert np.abs(ref[:, 0, 3] - 1.0).max() < 1e-14 and np.abs(ref[:, 1:, 3]).max() < 1e-12
    for (u, v), jet in zip(uv[:5], got[:5]):
        occ = [bs.value(u, v)] + [bs.getDN(u, v, k, l)
                                  for k, l in ((1, 0), (0, 1), (2, 0), (1, 1), (0, 2))]
        scale = max(1.0, max(abs(c) for p in occ for c in p))
        assert np.abs(jet - np.array([[p.x, p.y, p.z] for p in occ])).max() <= 1e-9 * scale
    rat = jet_eval._NetEvaluator(_random_net(True))
    assert rat.width == 4 and rat.rational
    u, v = 0.37, 0.61
    jet = rat(np.array([[u, v]]))[0]
    s = _random_net(True)
    occ = [s.value(u, v)] + [s.getDN(u, v, k, l) for k, l in ((1, 0), (0, 1), (2, 0), (1, 1), (0, 2))]
    assert np.abs(jet - np.array([[p.x, p.y, p.z] for p in occ])).max() <= 1e-8 * max(
        1.0, max(abs(c) for p in occ for c in p))


@pytest.mark.parametrize("width", [3, 4])
def test_float_rows_is_np_array_of_the_tuples(width):
    """float_rows (one fromiter over the chained tuples) reads Part's rows of floats as
    np.array does, bit for bit: seeded random rows and the pcurves and 3D curves of the
    B-spline hexagon (poles_weights_2d and EdgeCurve read through it)."""
    from freecad_polarfill.freecad import jet_exact, jet_spline
    rng = np.random.default_rng(width)
    rows = [tuple(r) for r in rng.normal(size=(37, width)).tolist()]
    got = jet_spline.float_rows(rows, width)
    assert got.shape == (37, width) and got.dtype == np.float64 and got.flags.c_contiguous
    assert np.array_equal(got, np.array(rows, dtype=float))
    assert jet_spline.float_rows([], width).shape == (0, width)
    for pair in HOLES["bspline_hexagon"]():
        if width == 3:
            pc = pair.pcurve()[0]
            assert np.array_equal(jet_exact.poles_weights_2d(pc),
                                  np.array(pc.getPolesAndWeights(), dtype=float))
        else:
            crv = pair.edge.Curve
            assert np.array_equal(jet_spline.float_rows(crv.getPolesAndWeights(), 4),
                                  np.array(crv.getPolesAndWeights(), dtype=float))
