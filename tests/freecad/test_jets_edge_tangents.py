"""The followed sides' crossing step takes the 3D curve's tangents alone
(jet_edge.EdgeCurve.tangents): the same numbers as EdgeCurve.evaluate's derivatives."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402

import FreeCAD  # noqa: E402
import Part  # noqa: E402

from freecad_polarfill.freecad.jet_edge import EdgeCurve  # noqa: E402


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
    kinds = []
    for edge in _edges():
        crv = EdgeCurve.of(edge)
        a, b = edge.ParameterRange
        t = np.linspace(a - 0.1 * (b - a), b + 0.1 * (b - a), 23)
        assert np.array_equal(crv.tangents(t), crv.evaluate(t)[1])
        kinds.append((crv.kind, crv.kind == "bspline" and crv.data[1]))
    assert kinds == [("line", False), ("circle", False), ("bspline", False), ("bspline", True)]
