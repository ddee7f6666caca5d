"""The follow check evaluates its probes and the crossings' starts in one call per curve
and S, S_u, S_v at all of them in one surface call (jet_sample._probe_starts,
jet_project.foot_points_cm(first=...)): the same numbers as separate calls; the
crossings' Newton step takes the 3D curve's tangents alone (jet_edge.EdgeCurve.tangents)."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad_polarfill.freecad import holes, jet_project, jet_sample  # noqa: E402

import _hole_shapes as hs  # noqa: E402

HOLES = hs.jet_holes("bspline", "ellipsoid")


def _samplers(name):
    cache = {}
    return [jet_sample._Sampler(p, 2, cache, p.pcurve(), setup=False)
            for p in holes.order_hole(HOLES[name]())]


@pytest.mark.parametrize("name", ["ellipsoid", "bspline"])
def test_probe_starts_are_the_separate_evaluations(name):
    """_probe_starts: the probes' and the crossings' points of each side as calls of their
    own, probes of all sides first; foot_points_cm with ``first`` as without."""
    sms = _samplers(name)
    jet_sample._locate_early(sms)
    group = [sm for sm in sms if sm.edge3d is not None]
    assert group
    x = jet_sample._probe_parameters()
    uv0, pts, cols = jet_sample._probe_starts(group, x)
    n = len(group) * x.size
    for k, sm in enumerate(group):
        t = sm._param_speed(x)[0]
        assert np.array_equal(uv0[k * x.size:(k + 1) * x.size], sm.pcurve.points(t))
        assert np.array_equal(pts[k * x.size:(k + 1) * x.size], sm.edge3d.points(t))
        found = sm._pcurve_found
        assert (cols[k] is None) == (found is None)
        if found is not None:
            a, c = cols[k]
            assert a >= n and c == found[0].size
            tc = sm.edge_param(found[0])[0]
            assert np.array_equal(uv0[a:a + c], sm.pcurve.points(tc))
            assert np.array_equal(pts[a:a + c], sm.edge3d.points(tc))
    assert uv0.shape[0] == pts.shape[0] == n + sum(c[1] for c in cols if c is not None)
    surface = jet_project.cm_evaluator(group[0].surface)
    scale = np.full(uv0.shape[0], group[0].scale)
    ref = jet_project.foot_points_cm(surface, uv0, pts.T.copy(), scale, order=1)
    got = jet_project.foot_points_cm(surface, uv0, pts.T.copy(), scale, order=1,
                                     first=surface(uv0, 1))
    assert all(np.array_equal(a, b) for a, b in zip(got, ref))


def _edges():
    """A line, a circle, a non-rational and a rational B-spline edge."""
    V = FreeCAD.Vector
    line = Part.LineSegment(V(0, 0, 0), V(1, 2, 3)).toShape()
    circle = Part.Circle(V(1, 0, 0), V(0, 0, 1), 2.0).toShape()
    bs = Part.BSplineCurve()
    bs.interpolate([V(0, 0, 0), V(1, 1, 0), V(2, 0, 1), V(3, 2, 1), V(4, 1, 0)])
    rat = Part.BSplineCurve()
    rat.buildFromPolesMultsKnots([V(0, 0, 0), V(1, 2, 0), V(2, 0, 1), V(3, 1, 0)],
                                 [4, 4], [0.0, 1.0], False, 3, [1.0, 0.6, 1.7, 1.0])
    return [line, circle, bs.toShape(), rat.toShape()]


def test_edge_tangents_are_evaluate_derivatives():
    """EdgeCurve.tangents (the crossings' step: no points of a non-rational B-spline)
    against evaluate()[1], inside and beyond the domain (clamped)."""
    from freecad_polarfill.freecad.jet_edge import EdgeCurve
    kinds = []
    for edge in _edges():
        crv = EdgeCurve.of(edge)
        a, b = edge.ParameterRange
        t = np.linspace(a - 0.1 * (b - a), b + 0.1 * (b - a), 23)
        assert np.array_equal(crv.tangents(t), crv.evaluate(t)[1])
        kinds.append((crv.kind, crv.kind == "bspline" and crv.data[1]))
    assert kinds == [("line", False), ("circle", False), ("bspline", False), ("bspline", True)]
